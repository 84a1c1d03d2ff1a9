//! The study's charts (plotters, PNG): error against GPU time with the
//! Pareto front marked, and time against triangles, pixels and lights, all
//! on log axes. One drawing function (`draw`) takes a `Spec` of what to
//! plot; `all` says what each chart of the study plots. The legend sits
//! beside the plot, so it never covers data; exact points sit on a floor
//! labelled "exact"; each point is labelled with the setting it stands for.
//! Text uses the font bundled in epaint_default_fonts.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

pub mod report;
mod shaped;
use shaped::Shaped;

use crate::error::{Error, Result};
use crate::study::{pareto_by, Point};

/// Pixels of every chart: the plot, and the legend to its right.
pub const SIZE: (u32, u32) = (1120, 640);

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        )
        .unwrap_or_else(|_| panic!("the bundled font parses"));
    });
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Usage(format!("{}: cannot draw the chart: {e}", path.display()))
}

/// A colour for series `k`.
fn color(k: usize) -> RGBColor {
    const C: [RGBColor; 12] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(23, 190, 207),
        RGBColor(188, 189, 34),
        RGBColor(0, 0, 128),
        RGBColor(128, 0, 0),
    ];
    C[k % C.len()]
}

/// Where an axis has its ticks.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Ticks {
    /// 1, 2 and 5 times each power of ten (1 ... 9 where that gives fewer
    /// than three), the range widened to a tick at or beyond each end.
    OneTwoFive,
    /// At the values the data has (a sweep of 1, 2, 4, 8, 16 lights), the
    /// range a little wider than the data.
    Data,
}

/// How an axis's tick values are written: one format per axis.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Format {
    /// "0.002", "50", or with k and M once some tick reaches 10,000
    /// ("5k", "20k", "1M").
    Number,
    /// A square image's pixels by its side: "256²".
    Square,
    /// A percentage: "0.5%".
    Percent,
}

/// One axis of a chart (log scale).
pub struct Axis<'a> {
    pub value: &'a dyn Fn(&Point) -> f64,
    pub desc: String,
    pub ticks: Ticks,
    pub format: Format,
}

/// What a chart plots.
pub struct Spec<'a> {
    pub title: String,
    pub x: Axis<'a>,
    pub y: Axis<'a>,
    /// Which points are exact (drawn on the floor, below the y axis's
    /// lowest value, labelled "exact"); None: no point is.
    pub exact: Option<&'a dyn Fn(&Point) -> bool>,
    /// What the floor stands for, in the legend: "exact (mean |error|
    /// below 0.001)".
    pub exact_means: String,
    /// Whether the (x, y) Pareto front is drawn.
    pub pareto: bool,
    /// Whether each point is labelled with its setting (not where the x
    /// axis is that setting).
    pub label_points: bool,
}

/// Tick values over `lo..hi` for `OneTwoFive`.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let of = |mantissas: &[f64]| -> Vec<f64> {
        let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        (first..=last)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| *v >= lo * (1.0 - 1e-9) && *v <= hi * (1.0 + 1e-9))
            .collect()
    };
    let ticks = of(&[1.0, 2.0, 5.0]);
    if ticks.len() >= 3 {
        ticks
    } else {
        of(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    }
}

/// The 1-2-5 value at or below `v` (`down`), or at or above it.
fn snap(v: f64, down: bool) -> f64 {
    let k = v.log10().floor();
    let base = 10f64.powf(k);
    let steps = [1.0, 2.0, 5.0, 10.0];
    let m = v / base;
    if down {
        steps
            .iter()
            .rev()
            .find(|&&s| s <= m * (1.0 + 1e-9))
            .unwrap_or(&1.0)
            * base
    } else {
        steps
            .iter()
            .find(|&&s| s >= m * (1.0 - 1e-9))
            .unwrap_or(&10.0)
            * base
    }
}

/// An axis's range and ticks for `values` (positive, finite).
fn layout(values: &[f64], ticks: Ticks) -> (f64, f64, Vec<f64>) {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo > 0.0 {
        (lo, hi)
    } else {
        (1.0, 10.0)
    };
    match ticks {
        Ticks::OneTwoFive => {
            // A little room around the data, then out to ticks.
            let (a, b) = (snap(lo / 1.08, true), snap(hi * 1.08, false));
            let b = if b <= a { snap(a * 1.5, false) } else { b };
            (a, b, log_ticks(a, b))
        }
        Ticks::Data => {
            let mut t: Vec<f64> = values.to_vec();
            t.sort_by(f64::total_cmp);
            t.dedup();
            let pad = if hi > lo { (hi / lo).powf(0.04) } else { 1.5 };
            (lo / pad, hi * pad, t)
        }
    }
}

/// A tick label in `format`, given every tick of the axis (the format
/// chosen once for them all).
fn tick_text(v: f64, format: Format, all: &[f64]) -> String {
    match format {
        Format::Square => format!("{}²", v.sqrt().round()),
        Format::Percent => format!("{}%", decimal(v)),
        Format::Number if all.iter().any(|t| *t >= 1e4) => si(v),
        Format::Number => decimal(v),
    }
}

/// "0.002", "50", "2.5": three significant digits at most, no trailing
/// zeros.
fn decimal(v: f64) -> String {
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 8) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

/// "500", "5k", "20k", "1M".
fn si(v: f64) -> String {
    if v >= 1e6 {
        format!("{}M", decimal(v / 1e6))
    } else if v >= 1e3 {
        format!("{}k", decimal(v / 1e3))
    } else {
        decimal(v)
    }
}

/// How a legend entry is marked.
#[derive(Clone, Copy)]
enum Mark {
    /// A line through a dot, as a series is drawn.
    Series(RGBColor),
    /// A series whose every point is exact: its triangle.
    ExactSeries(RGBColor),
    /// The Pareto front: a thick black line through a ring.
    Front,
    /// What the floor's triangles mean.
    Exact,
}

/// Draws `points` as `spec` says into the PNG at `path` (atomically).
pub fn draw(points: &[&Point], spec: &Spec, path: &Path) -> Result<()> {
    crate::output::write_atomically(path, &draw_png(points, spec, path)?)
}

/// The PNG `draw` writes, drawn in memory (`path` names it in errors).
pub fn draw_png(points: &[&Point], spec: &Spec, path: &Path) -> Result<Vec<u8>> {
    let mut rgb = vec![255u8; SIZE.0 as usize * SIZE.1 as usize * 3];
    draw_into(points, spec, path, &mut rgb)?;
    let rgba = rgb
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    let image = crate::rendered::RenderedImage::from_rgba(SIZE.0, SIZE.1, rgba);
    crate::output::encode_png(path, &image)
}

fn draw_into(points: &[&Point], spec: &Spec, path: &Path, rgb: &mut [u8]) -> Result<()> {
    register_font();
    let e = |x| plot_err(path, x);
    let mut names: Vec<String> = points.iter().map(|p| p.series()).collect();
    names.sort();
    names.dedup();
    let is_exact = |p: &Point| spec.exact.is_some_and(|f| f(p));
    let xs: Vec<f64> = points.iter().map(|p| (spec.x.value)(p)).collect();
    let ys: Vec<f64> = points
        .iter()
        .filter(|p| !is_exact(p))
        .map(|p| (spec.y.value)(p))
        .collect();
    let (x0, x1, x_ticks) = layout(&xs, spec.x.ticks);
    let (mut y0, y1, mut y_ticks) = layout(&ys, spec.y.ticks);
    // The floor: one 1-2-5 step below the lowest tick, labelled "exact".
    let floor = points.iter().any(|p| is_exact(p)).then(|| {
        let f = snap(y0 / 1.01, true);
        y0 = snap(f / 1.3, true);
        f
    });
    if let Some(f) = floor {
        y_ticks.insert(0, f);
    }
    let y_of = |p: &Point| match floor {
        Some(f) if is_exact(p) => f,
        _ => (spec.y.value)(p),
    };

    let legend = legend_entries(points, &names, spec, floor.is_some());
    let side = legend
        .iter()
        .map(|(l, _)| crate::text::width(l, 16.0))
        .fold(0.0f32, f32::max)
        .clamp(120.0, 330.0) as u32
        + 80;

    let root = Shaped(BitMapBackend::with_buffer(rgb, SIZE)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    // The title at 24 px, smaller where it would not fit the width.
    let room = SIZE.0 as f32 - 40.0;
    let title_px = 24.0f32.min(24.0 * room / crate::text::width(&spec.title, 24.0).max(1.0));
    let root = root
        .titled(&spec.title, ("sans-serif", f64::from(title_px.floor())))
        .map_err(e)?;
    let (plot_area, legend_area) = root.split_horizontally(SIZE.0 - side);
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(76)
        .build_cartesian_2d(
            (x0..x1).log_scale().with_key_points(x_ticks.clone()),
            (y0..y1).log_scale().with_key_points(y_ticks.clone()),
        )
        .map_err(e)?;
    let (xf, yf) = (spec.x.format, spec.y.format);
    let y_label = |v: &f64| match floor {
        Some(f) if (*v - f).abs() <= f * 1e-9 => "exact".to_string(),
        _ => tick_text(*v, yf, &y_ticks),
    };
    chart
        .configure_mesh()
        .x_desc(spec.x.desc.as_str())
        .y_desc(spec.y.desc.as_str())
        .x_label_formatter(&|v| tick_text(*v, xf, &x_ticks))
        .y_label_formatter(&y_label)
        .light_line_style(TRANSPARENT)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(e)?;
    if let Some(f) = floor {
        chart
            .draw_series(DashedLineSeries::new(
                [(x0, f), (x1, f)],
                6,
                4,
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(e)?;
    }
    for (k, name) in names.iter().enumerate() {
        let mut of: Vec<&&Point> = points.iter().filter(|p| p.series() == *name).collect();
        // Joined in the order of the setting swept, so each line reads as
        // "more segments", "a larger map".
        of.sort_by(|a, b| a.parameter_value().total_cmp(&b.parameter_value()));
        let c = color(k);
        let line: Vec<(f64, f64)> = of.iter().map(|p| ((spec.x.value)(p), y_of(p))).collect();
        if line.len() > 1 {
            chart
                .draw_series(LineSeries::new(line, c.stroke_width(1)))
                .map_err(e)?;
        }
        for p in of {
            let at = ((spec.x.value)(p), y_of(p));
            if is_exact(p) {
                // A black edge: the colour over a larger black triangle.
                chart
                    .draw_series([
                        TriangleMarker::new(at, 10, BLACK.filled()),
                        TriangleMarker::new(at, 7, c.filled()),
                    ])
                    .map_err(e)?;
            } else {
                chart
                    .draw_series([Circle::new(at, 5, c.filled())])
                    .map_err(e)?;
            }
            // Each point labelled with the setting it stands for.
            if let Some(label) = p.parameter().filter(|_| spec.label_points) {
                let style = ("sans-serif", 13).into_font().color(&c);
                chart
                    .draw_series([EmptyElement::at(at) + Text::new(label, (7, -17), style)])
                    .map_err(e)?;
            }
        }
    }
    if spec.pareto {
        let front: Vec<(f64, f64)> = pareto_by(points, spec.x.value, spec.y.value)
            .into_iter()
            .map(|i| ((spec.x.value)(points[i]), y_of(points[i])))
            .collect();
        chart
            .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(2)))
            .map_err(e)?;
        chart
            .draw_series(
                front
                    .iter()
                    .map(|&p| Circle::new(p, 9, BLACK.stroke_width(2))),
            )
            .map_err(e)?;
    }
    draw_legend(&legend_area, &legend).map_err(|x| plot_err(path, x))?;
    root.present().map_err(e)?;
    Ok(())
}

/// The legend's entries: each series (by its triangle where every point of
/// it is exact), the Pareto front, and what the floor means.
fn legend_entries(
    points: &[&Point],
    names: &[String],
    spec: &Spec,
    floor: bool,
) -> Vec<(String, Mark)> {
    let is_exact = |p: &Point| spec.exact.is_some_and(|f| f(p));
    let mut legend: Vec<(String, Mark)> = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let mut of = points.iter().filter(|p| p.series() == *name);
            let mark = if of.all(|p| is_exact(p)) {
                Mark::ExactSeries(color(k))
            } else {
                Mark::Series(color(k))
            };
            (name.clone(), mark)
        })
        .collect();
    if spec.pareto {
        legend.push(("Pareto front".into(), Mark::Front));
    }
    if floor {
        legend.push((spec.exact_means.clone(), Mark::Exact));
    }
    legend
}

/// The legend, beside the plot: one entry a line.
fn draw_legend(
    area: &DrawingArea<Shaped, Shift>,
    entries: &[(String, Mark)],
) -> std::result::Result<(), String> {
    let io_kind = |e: DrawingAreaErrorKind<_>| e.to_string();
    let font = ("sans-serif", 16).into_font().color(&BLACK);
    let (x, mut y) = (10, 40);
    for (label, mark) in entries {
        let at = (x + 12, y);
        match *mark {
            Mark::Series(c) => {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 24, y)],
                    c.stroke_width(1),
                ))
                .map_err(io_kind)?;
                area.draw(&Circle::new(at, 5, c.filled()))
                    .map_err(io_kind)?;
            }
            Mark::ExactSeries(c) => {
                area.draw(&TriangleMarker::new(at, 10, BLACK.filled()))
                    .map_err(io_kind)?;
                area.draw(&TriangleMarker::new(at, 7, c.filled()))
                    .map_err(io_kind)?;
            }
            Mark::Front => {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 24, y)],
                    BLACK.stroke_width(2),
                ))
                .map_err(io_kind)?;
                area.draw(&Circle::new(at, 8, BLACK.stroke_width(2)))
                    .map_err(io_kind)?;
            }
            Mark::Exact => {
                area.draw(&TriangleMarker::new(at, 10, BLACK.filled()))
                    .map_err(io_kind)?;
                area.draw(&TriangleMarker::new(at, 7, WHITE.filled()))
                    .map_err(io_kind)?;
            }
        }
        // A long label wraps onto a second line.
        let lines = wrap(label, 300.0);
        for (k, line) in lines.iter().enumerate() {
            area.draw(&Text::new(
                line.clone(),
                (x + 34, y - 9 + 19 * k as i32),
                font.clone(),
            ))
            .map_err(io_kind)?;
        }
        y += 24 + 19 * (lines.len() as i32 - 1);
    }
    Ok(())
}

/// `text` in lines no wider than `width` pixels at 16 px, broken at spaces.
fn wrap(text: &str, width: f32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(l) if crate::text::width(&format!("{l} {word}"), 16.0) <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_owned()),
        }
    }
    lines
}

/// The values a sweep ran, sorted and joined: "8, 32, 128"; more than four
/// as their ends, "16 to 512" (the points are labelled with each).
fn swept(points: &[&Point], of: impl Fn(&Point) -> u32) -> String {
    let mut v: Vec<u32> = points.iter().map(|p| of(p)).filter(|v| *v > 0).collect();
    v.sort_unstable();
    v.dedup();
    match v.as_slice() {
        [first, .., last] if v.len() > 4 => format!("{first} to {last}"),
        _ => v.iter().map(u32::to_string).collect::<Vec<_>>().join(", "),
    }
}

/// A chart the study wrote: its file, the sweep (and scene) it plots, its
/// title, and the error its y axis plots (for the report's Pareto table).
#[derive(Debug, Clone)]
pub struct Chart {
    /// The PNG, drawn in memory (`write_all` writes it).
    pub png: Vec<u8>,
    pub file: &'static str,
    pub sweep: &'static str,
    pub scene: Option<&'static str>,
    pub title: String,
    pub path: PathBuf,
    pub error: fn(&Point) -> f64,
}

const FRAME_TIME: &str = "GPU time per frame (ms, log)";
const MEAN_ERROR: &str = "mean |error| vs the exact image (0..255, log)";
const EXACT: &str = "exact: mean |error| below 0.001 (0, or f32 rounding)";

fn frame_ms(p: &Point) -> f64 {
    p.frame_ms()
}
fn mean_abs(p: &Point) -> f64 {
    p.mean_abs
}
fn exact(p: &Point) -> bool {
    p.exact()
}

/// An error-against-time chart: mean error over frame time, log-log,
/// exact points on the floor, the Pareto front drawn.
fn error_vs_time(title: String) -> Spec<'static> {
    Spec {
        title,
        x: Axis {
            value: &frame_ms,
            desc: FRAME_TIME.into(),
            ticks: Ticks::OneTwoFive,
            format: Format::Number,
        },
        y: Axis {
            value: &mean_abs,
            desc: MEAN_ERROR.into(),
            ticks: Ticks::OneTwoFive,
            format: Format::Number,
        },
        exact: Some(&exact),
        exact_means: EXACT.into(),
        pareto: true,
        label_points: true,
    }
}

/// GPU time against `x` (no error, no front).
fn time_against(title: String, x: Axis<'static>) -> Spec<'static> {
    let label_points = x.ticks == Ticks::OneTwoFive;
    Spec {
        title,
        x,
        y: Axis {
            value: &frame_ms,
            desc: FRAME_TIME.into(),
            ticks: Ticks::OneTwoFive,
            format: Format::Number,
        },
        exact: None,
        exact_means: String::new(),
        pareto: false,
        label_points,
    }
}

/// The charts being written into a folder.
struct Charts<'a> {
    dir: &'a Path,
    points: &'a [Point],
    written: Vec<Chart>,
}

impl<'a> Charts<'a> {
    /// A sweep's points (of one scene, where given).
    fn of(&self, sweep: &str, scene: Option<&str>) -> Vec<&'a Point> {
        self.points
            .iter()
            .filter(|p| p.sweep == sweep && scene.is_none_or(|s| p.scene == s))
            .collect()
    }

    /// Draws `points` as `spec` says into `file`, unless there are none.
    fn put(
        &mut self,
        file: &'static str,
        sweep: &'static str,
        scene: Option<&'static str>,
        spec: Spec,
        points: &[&Point],
    ) -> Result<()> {
        if points.is_empty() {
            return Ok(());
        }
        let path = self.dir.join(file);
        let png = draw_png(points, &spec, &path)?;
        self.written.push(Chart {
            png,
            file,
            sweep,
            scene,
            title: spec.title,
            path,
            error: if sweep == "reflections" {
                |p| p.reflector_mean
            } else {
                |p| p.mean_abs
            },
        });
        Ok(())
    }
}

/// The file names the study's charts may take in their folder (a sweep
/// with no points has no chart).
pub const FILES: [&str; 10] = [
    "error_vs_time_sphere.png",
    "error_vs_time_plane.png",
    "error_vs_time_shadows.png",
    "error_vs_time_reflections_sphere.png",
    "error_vs_time_reflections_floor.png",
    "parallax_cube_map.png",
    "error_vs_time_mesh_lod.png",
    "scaling_triangles.png",
    "scaling_pixels.png",
    "scaling_lights.png",
];

/// Every chart of the study, into `dir`: all written, or none.
pub fn all(points: &[Point], dir: &Path) -> Result<Vec<Chart>> {
    let charts = render_all(points, dir)?;
    let files: Vec<(&Path, &[u8])> = charts
        .iter()
        .map(|c| (c.path.as_path(), c.png.as_slice()))
        .collect();
    crate::output::write_all_atomically(&files)?;
    Ok(charts)
}

/// Every chart of the study, drawn in memory for `dir`.
pub fn render_all(points: &[Point], dir: &Path) -> Result<Vec<Chart>> {
    let mut charts = Charts {
        dir,
        points,
        written: Vec::new(),
    };
    trade_offs(&mut charts)?;
    costs(&mut charts)?;
    Ok(charts.written)
}

/// The error-against-time charts, and the parallax chart.
fn trade_offs(c: &mut Charts) -> Result<()> {
    let tess = c.of("tessellation", None);
    c.put(
        "error_vs_time_sphere.png",
        "tessellation",
        None,
        error_vs_time(format!(
            "Sphere, sharp highlight, 256x256: each method by segments ({}); ray-cast exact",
            swept(&tess, |p| p.segments)
        )),
        &tess,
    )?;
    let sub = c.of("subdivision", None);
    c.put(
        "error_vs_time_plane.png",
        "subdivision",
        None,
        error_vs_time(format!(
            "Square under a close light, 256x256: by subdivision level ({}); Phong at level 0",
            levels(&sub)
        )),
        &sub,
    )?;
    let shadows = c.of("shadows", None);
    c.put(
        "error_vs_time_shadows.png",
        "shadows",
        None,
        error_vs_time(format!(
            "Mapped shadow of a sphere on a plane, 256x256: by map size ({} texels); rays exact",
            swept(&shadows, |p| p.shadow_map)
        )),
        &shadows,
    )?;
    for (scene, title, file) in [
        (
            "chrome sphere",
            "Chrome sphere among neighbours, under a sky",
            "error_vs_time_reflections_sphere.png",
        ),
        (
            "mirror floor",
            "Mirror floor under three spheres and a sky",
            "error_vs_time_reflections_floor.png",
        ),
    ] {
        let pts = c.of("reflections", Some(scene));
        let mut spec = error_vs_time(format!(
            "{title}: cube maps by size ({} texels), views included",
            swept(&pts, |p| p.cube_map)
        ));
        spec.y.value = &|p| p.reflector_mean;
        spec.y.desc = "mean |error| on the reflector vs the exact bounce (0..255, log)".into();
        spec.exact = Some(&|p| p.reflector_mean < crate::study::EXACT);
        spec.exact_means = "exact: mean |error| on the reflector below 0.001".into();
        c.put(file, "reflections", Some(scene), spec, &pts)?;
    }
    let parallax = c.of("parallax", None);
    c.put(
        "parallax_cube_map.png",
        "parallax",
        None,
        Spec {
            title: format!(
                "Chrome sphere, a neighbour at each distance: cube map ({} texels) against rays",
                crate::study::PARALLAX_CUBE_MAP
            ),
            x: Axis {
                value: &|p| p.distance,
                desc: "distance between the spheres' centres (radii 1 and 0.5, log)".into(),
                ticks: Ticks::Data,
                format: Format::Number,
            },
            y: Axis {
                value: &|p| 100.0 * p.reflector_over,
                desc: "mirror pixels beyond 4/255 of the exact bounce (%, log)".into(),
                ticks: Ticks::OneTwoFive,
                format: Format::Percent,
            },
            exact: Some(&|p| p.reflector_over == 0.0),
            exact_means: "exact: no mirror pixel beyond 4/255".into(),
            pareto: false,
            label_points: false,
        },
        &parallax,
    )?;
    let lod = c.of("mesh-lod", None);
    c.put(
        "error_vs_time_mesh_lod.png",
        "mesh-lod",
        None,
        error_vs_time(format!(
            "65k-triangle OBJ sphere, 256x256: by level of detail ({} of the triangles)",
            lod_levels(&lod)
        )),
        &lod,
    )?;
    Ok(())
}

/// Time against triangles, pixels and lights.
fn costs(c: &mut Charts) -> Result<()> {
    let tess = c.of("tessellation", None);
    let tris: Vec<&Point> = tess
        .iter()
        .copied()
        .filter(|p| p.specular == "blinn-phong" && p.shading != "ray-cast")
        .collect();
    c.put(
        "scaling_triangles.png",
        "tessellation",
        None,
        time_against(
            "Time against triangles: sphere, 256x256, Blinn-Phong, segments as labelled".into(),
            Axis {
                value: &|p| p.triangles as f64,
                desc: "triangles (log)".into(),
                ticks: Ticks::OneTwoFive,
                format: Format::Number,
            },
        ),
        &tris,
    )?;
    let px = c.of("pixels", None);
    c.put(
        "scaling_pixels.png",
        "pixels",
        None,
        time_against(
            "Time against pixels: sphere of 64 segments in each shading, and ray-cast".into(),
            Axis {
                value: &|p| f64::from(p.width) * f64::from(p.height),
                desc: "pixels (square images, log)".into(),
                ticks: Ticks::Data,
                format: Format::Square,
            },
        ),
        &px,
    )?;
    let lights = c.of("lights", None);
    c.put(
        "scaling_lights.png",
        "lights",
        None,
        time_against(
            "Time against lights: Phong-shaded sphere of 64 segments, 256x256".into(),
            Axis {
                value: &|p| p.lights as f64,
                desc: "point lights (log)".into(),
                ticks: Ticks::Data,
                format: Format::Number,
            },
        ),
        &lights,
    )?;
    Ok(())
}

/// The subdivision levels swept, 0 included: "0, 3".
fn levels(points: &[&Point]) -> String {
    let mut v: Vec<u32> = points.iter().map(|p| p.subdivide).collect();
    v.sort_unstable();
    v.dedup();
    match v.as_slice() {
        [first, .., last] if v.len() > 4 => format!("{first} to {last}"),
        _ => v.iter().map(u32::to_string).collect::<Vec<_>>().join(", "),
    }
}

/// "1/1 ... 1/128" of a LOD sweep.
fn lod_levels(points: &[&Point]) -> String {
    let (finest, coarsest) = points
        .iter()
        .fold((u32::MAX, 0), |(f, c), p| (f.min(p.lod), c.max(p.lod)));
    format!("1/{finest} to 1/{coarsest}")
}

#[cfg(test)]
mod tests;
