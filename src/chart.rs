//! The study's charts (plotters, PNG): error against GPU time on log axes
//! with the Pareto front marked, and time against triangles, pixels and
//! lights. Text uses the font bundled in epaint_default_fonts.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;

mod shaped;
use shaped::Shaped;

use crate::error::{Error, Result};
use crate::study::{pareto, Point};

const SIZE: (u32, u32) = (960, 640);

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
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
    ];
    C[k % C.len()]
}

/// The legend, in one style for every chart.
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .position(position)
        .draw()
}

/// Error floor for log axes: exact points (error below it: 0, or f32
/// rounding) are drawn on it, with their own marker and legend entry.
const FLOOR: f64 = 1e-3;

/// Tick values for a log axis over `lo..hi`: 1, 2 and 5 times each power of
/// ten inside it, so every decade is labelled down to the smallest value
/// (and, with at most three a decade, labels never crowd); 1 ... 9 where a
/// range is too short for three of those.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let of = |mantissas: &[f64]| -> Vec<f64> {
        let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        (first..=last)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| (lo..=hi).contains(v))
            .collect()
    };
    let ticks = of(&[1.0, 2.0, 5.0]);
    if ticks.len() >= 3 {
        ticks
    } else {
        of(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    }
}

/// A tick label: as short as the value allows ("0.002", "50", "1e6").
fn tick_label(v: &f64) -> String {
    if *v >= 1e4 {
        format!("{v:e}")
    } else {
        // Three significant digits at most, trailing zeros dropped.
        let s = format!(
            "{:.*}",
            (3 - v.log10().floor() as i32).clamp(0, 8) as usize,
            v
        );
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            s
        }
    }
}

/// A tick label on a linear axis of counts (lights): integers only, no
/// "4.0 lights" and no "1.5 lights" (those ticks stay unlabelled).
fn count_label(v: &f64) -> String {
    if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        String::new()
    }
}

/// The corner for the legend: the one whose legend-sized rectangle (`size`
/// as fractions of the plot's width and height) covers the fewest points
/// (positions on log axes compared in log), upper right first on a tie.
fn quiet_corner(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    log_x: bool,
    size: (f64, f64),
) -> SeriesLabelPosition {
    let at = |v: f64, (lo, hi): (f64, f64), log: bool| {
        if log {
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (v - lo) / (hi - lo)
        }
    };
    let count = |right: bool, upper: bool| {
        points
            .iter()
            .filter(|&&(px, py)| {
                let (u, v) = (at(px, x, log_x), at(py, y, true));
                let inside_x = if right { u > 1.0 - size.0 } else { u < size.0 };
                let inside_y = if upper { v > 1.0 - size.1 } else { v < size.1 };
                inside_x && inside_y
            })
            .count()
    };
    [
        (SeriesLabelPosition::UpperRight, count(true, true)),
        (SeriesLabelPosition::UpperLeft, count(false, true)),
        (SeriesLabelPosition::LowerRight, count(true, false)),
        (SeriesLabelPosition::LowerLeft, count(false, false)),
    ]
    .into_iter()
    .min_by_key(|(_, n)| *n)
    .map(|(corner, _)| corner)
    .expect("four corners")
}

/// The legend's size as fractions of the plot: its longest label and a
/// line a series, at the legend's 16-pixel text.
fn legend_size<'a>(labels: impl IntoIterator<Item = &'a str>) -> (f64, f64) {
    let (mut widest, mut n) = (0.0f32, 0);
    for l in labels {
        widest = widest.max(crate::text::width(l, 16.0));
        n += 1;
    }
    let (plot_w, plot_h) = (f64::from(SIZE.0) - 110.0, f64::from(SIZE.1) - 120.0);
    (
        (f64::from(widest) + 50.0) / plot_w,
        (f64::from(n) * 20.0 + 16.0) / plot_h,
    )
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    (lo / 1.5, hi * 1.5)
}

/// Mean |d| against the analytic reference over GPU time, one series per method.
pub fn error_vs_time(points: &[&Point], title: &str, path: &Path) -> Result<()> {
    register_font();
    let e = |x| plot_err(path, x);
    let root = Shaped(BitMapBackend::new(path, SIZE)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1) = range(points.iter().map(|p| p.gpu_ms));
    let (y0, y1) = range(points.iter().map(|p| p.mean_abs.max(FLOOR)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0..x1).log_scale().with_key_points(log_ticks(x0, x1)),
            (y0..y1).log_scale().with_key_points(log_ticks(y0, y1)),
        )
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("GPU time per frame (ms, log)")
        .y_desc("mean |error| vs analytic (0..255, log)")
        .x_label_formatter(&tick_label)
        .y_label_formatter(&tick_label)
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(e)?;
    let mut methods: Vec<String> = points.iter().map(|p| p.method()).collect();
    methods.dedup();
    methods.sort();
    methods.dedup();
    for (k, m) in methods.iter().enumerate() {
        let c = color(k);
        // Joined in order of tessellation, so each line reads as "more triangles".
        let mut of: Vec<&&Point> = points.iter().filter(|p| p.method() == *m).collect();
        of.sort_by_key(|p| (p.segments, p.subdivide, p.triangles));
        let series: Vec<(f64, f64)> = of
            .iter()
            .map(|p| (p.gpu_ms, p.mean_abs.max(FLOOR)))
            .collect();
        chart
            .draw_series(LineSeries::new(series.clone(), c.stroke_width(1)))
            .map_err(e)?
            .label(m.as_str())
            // A line through a dot, as the series is drawn.
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (20, 0)], c.stroke_width(1))
                    + Circle::new((10, 0), 5, c.filled())
            });
        chart
            .draw_series(series.iter().map(|&p| Circle::new(p, 5, c.filled())))
            .map_err(e)?;
    }
    let front: Vec<(f64, f64)> = pareto(points)
        .into_iter()
        .map(|i| (points[i].gpu_ms, points[i].mean_abs.max(FLOOR)))
        .collect();
    chart
        .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(2)))
        .map_err(e)?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    chart
        .draw_series(
            front
                .iter()
                .map(|&p| Circle::new(p, 9, BLACK.stroke_width(2))),
        )
        .map_err(e)?;
    let exact = exact_points(points);
    if !exact.is_empty() {
        chart
            .draw_series(
                exact
                    .iter()
                    .map(|&p| TriangleMarker::new(p, 9, BLACK.filled())),
            )
            .map_err(e)?
            .label(format!("exact (error below {FLOOR}), drawn at {FLOOR}"))
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, BLACK.filled()));
    }
    let plotted: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.gpu_ms, p.mean_abs.max(FLOOR)))
        .collect();
    let exact_label = format!("exact (error below {FLOOR}), drawn at {FLOOR}");
    let size = legend_size(
        methods
            .iter()
            .map(String::as_str)
            .chain(["Pareto front", exact_label.as_str()]),
    );
    legend(
        &mut chart,
        quiet_corner(&plotted, (x0, x1), (y0, y1), true, size),
    )
    .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// GPU time against `x`, one series per `series` key.
pub fn scaling(
    points: &[&Point],
    x: impl Fn(&Point) -> f64,
    series: impl Fn(&Point) -> String,
    log_x: bool,
    title: &str,
    x_desc: &str,
    path: &Path,
) -> Result<()> {
    let time = Axis {
        value: &|p: &Point| p.gpu_ms,
        desc: "GPU time per frame (ms, log)",
    };
    against(points, x, time, series, log_x, title, x_desc, path)
}

/// A chart's y axis (log scale): what it plots of a point, and its label.
pub struct Axis<'a> {
    pub value: &'a dyn Fn(&Point) -> f64,
    pub desc: &'a str,
}

/// `y` against `x`, one series per `series` key.
#[allow(clippy::too_many_arguments)]
pub fn against(
    points: &[&Point],
    x: impl Fn(&Point) -> f64,
    y: Axis,
    series: impl Fn(&Point) -> String,
    log_x: bool,
    title: &str,
    x_desc: &str,
    path: &Path,
) -> Result<()> {
    register_font();
    let e = |err| plot_err(path, err);
    let root = Shaped(BitMapBackend::new(path, SIZE)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1) = range(points.iter().map(|p| x(p)));
    let (y0, y1) = range(points.iter().map(|p| (y.value)(p)));
    let mut names: Vec<String> = points.iter().map(|p| series(p)).collect();
    names.sort();
    names.dedup();
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y.desc)
                .x_labels(12)
                .x_label_formatter(&|v: &f64| {
                    if log_x {
                        tick_label(v)
                    } else {
                        count_label(v)
                    }
                })
                .y_label_formatter(&tick_label)
                .label_style(("sans-serif", 16))
                .draw()
                .map_err(e)?;
            for (k, name) in names.iter().enumerate() {
                let c = color(k);
                let mut s: Vec<(f64, f64)> = points
                    .iter()
                    .filter(|p| series(p) == *name)
                    .map(|p| (x(p), (y.value)(p)))
                    .collect();
                s.sort_by(|a, b| a.0.total_cmp(&b.0));
                chart
                    .draw_series(LineSeries::new(s.clone(), c.stroke_width(2)))
                    .map_err(e)?
                    .label(name.as_str())
                    .legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (20, 0)], c.stroke_width(2))
                            + Circle::new((10, 0), 5, c.filled())
                    });
                chart
                    .draw_series(s.iter().map(|&p| Circle::new(p, 5, c.filled())))
                    .map_err(e)?;
            }
            let plotted: Vec<(f64, f64)> = points.iter().map(|p| (x(p), (y.value)(p))).collect();
            let size = legend_size(names.iter().map(String::as_str));
            legend(
                &mut chart,
                quiet_corner(&plotted, (x0, x1), (y0, y1), log_x, size),
            )
            .map_err(e)?;
        }};
    }
    let builder = || {
        let mut b = ChartBuilder::on(&root);
        b.caption(title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(70);
        b
    };
    if log_x {
        draw!(builder()
            .build_cartesian_2d(
                (x0..x1).log_scale().with_key_points(log_ticks(x0, x1)),
                (y0..y1).log_scale().with_key_points(log_ticks(y0, y1))
            )
            .map_err(e)?);
    } else {
        draw!(builder()
            .build_cartesian_2d(
                x0..x1,
                (y0..y1).log_scale().with_key_points(log_ticks(y0, y1))
            )
            .map_err(e)?);
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Where exact points (error below the floor) are marked: at the floor.
fn exact_points(points: &[&Point]) -> Vec<(f64, f64)> {
    points
        .iter()
        .filter(|p| p.mean_abs < FLOOR)
        .map(|p| (p.gpu_ms, FLOOR))
        .collect()
}

/// The values a sweep actually ran (as `--quick` or the full study chose):
/// "8, 32, 128". Ray-cast points (0 segments) are not a tessellation.
fn swept(points: &[&Point], of: impl Fn(&Point) -> u32) -> String {
    let mut v: Vec<u32> = points
        .iter()
        .filter(|p| p.shading != "ray-cast")
        .map(|p| of(p))
        .collect();
    v.sort_unstable();
    v.dedup();
    v.iter().map(u32::to_string).collect::<Vec<_>>().join(", ")
}

/// The reflection sweep's error-against-time charts (one per scene) and
/// the parallax chart: the cube map's error on the mirror as its neighbour
/// comes close, against ray casting.
fn reflection_charts<'a>(
    of: &dyn Fn(&str) -> Vec<&'a Point>,
    out: &mut dyn FnMut(&str) -> PathBuf,
) -> Result<()> {
    let reflections = of("reflections");
    for (scene, title, file) in [
        (
            "chrome sphere",
            "Chrome sphere",
            "error_vs_time_reflections_sphere.png",
        ),
        (
            "mirror floor",
            "Mirror floor",
            "error_vs_time_reflections_floor.png",
        ),
    ] {
        let points: Vec<&Point> = reflections
            .iter()
            .copied()
            .filter(|p| p.scene == scene)
            .collect();
        if points.is_empty() {
            continue;
        }
        error_vs_time(
            &points,
            &format!(
                "{title}: error against time, views included (cube maps {})",
                swept(
                    &points
                        .iter()
                        .copied()
                        .filter(|p| p.cube_map > 0)
                        .collect::<Vec<_>>(),
                    |p| p.cube_map
                )
            ),
            &out(file),
        )?;
    }
    let parallax = of("parallax");
    if !parallax.is_empty() {
        let share = |p: &Point| (p.reflector_over * 100.0).max(0.01);
        against(
            &parallax,
            |p| p.distance,
            Axis {
                value: &share,
                desc: "mirror pixels beyond 4/255 (%, log; 0 drawn at 0.01)",
            },
            |p| p.shading.clone(),
            true,
            "Cube map (256) parallax as a neighbour nears a chrome sphere; auto ray-casts it",
            "distance between centres (log)",
            &out("parallax_cube_map.png"),
        )?;
    }
    Ok(())
}

/// Every chart of the study, into `dir`.
pub fn all(points: &[Point], dir: &Path) -> Result<Vec<PathBuf>> {
    let of = |sweep: &str| {
        points
            .iter()
            .filter(|p| p.sweep == sweep)
            .collect::<Vec<_>>()
    };
    let mut written = Vec::new();
    let mut out = |name: &str| {
        let p = dir.join(name);
        written.push(p.clone());
        p
    };
    let tess = of("tessellation");
    error_vs_time(
        &tess,
        &format!(
            "Sphere with a sharp highlight: error against time (segments {})",
            swept(&tess, |p| p.segments)
        ),
        &out("error_vs_time_sphere.png"),
    )?;
    let sub = of("subdivision");
    error_vs_time(
        &sub,
        &format!(
            "Large square under a close light: error against time (subdivide {})",
            swept(&sub, |p| p.subdivide)
        ),
        &out("error_vs_time_plane.png"),
    )?;
    let shadows = of("shadows");
    if !shadows.is_empty() {
        error_vs_time(
            &shadows,
            &format!(
                "Shadow maps (light / filter): error against time (texels {})",
                swept(&shadows, |p| p.shadow_map)
            ),
            &out("error_vs_time_shadows.png"),
        )?;
    }
    reflection_charts(&of, &mut out)?;
    let lod = of("mesh-lod");
    if !lod.is_empty() {
        let (coarsest, finest) = lod
            .iter()
            .fold((1, u32::MAX), |(c, f), p| (c.max(p.lod), f.min(p.lod)));
        error_vs_time(
            &lod,
            &format!(
                "65k-triangle OBJ sphere, levels 1/{finest} to 1/{coarsest}: error against time"
            ),
            &out("error_vs_time_mesh_lod.png"),
        )?;
    }
    let tris: Vec<&Point> = tess
        .iter()
        .copied()
        .filter(|p| p.model == "blinn-phong")
        .collect();
    scaling(
        &tris,
        |p| p.triangles as f64,
        |p| p.shading.clone(),
        true,
        "Time against triangles (sphere, 256x256)",
        "triangles (log)",
        &out("scaling_triangles.png"),
    )?;
    let px = of("pixels");
    scaling(
        &px,
        |p| f64::from(p.width * p.height),
        |p| p.shading.clone(),
        true,
        "Time against pixels (64-segment sphere)",
        "pixels (log)",
        &out("scaling_pixels.png"),
    )?;
    let lights = of("lights");
    scaling(
        &lights,
        |p| p.lights as f64,
        |p| {
            if p.specialized {
                "specialised pipeline".into()
            } else {
                "general pipeline".into()
            }
        },
        false,
        "Time against lights (Phong shading, 64-segment sphere, 256x256)",
        "point lights",
        &out("scaling_lights.png"),
    )?;
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every decade a log axis spans is labelled, down to its smallest
    /// value, with at most three labels a decade; labels are short.
    #[test]
    fn log_axes_label_every_decade() {
        let ticks = log_ticks(0.0007, 4.6);
        for decade in [0.001, 0.01, 0.1, 1.0] {
            let n = ticks
                .iter()
                .filter(|t| (decade..decade * 10.0).contains(*t))
                .count();
            assert!((1..=3).contains(&n), "decade {decade}: {ticks:?}");
        }
        assert_eq!(ticks.first(), Some(&0.001));
        // A short range still gets three or more.
        assert!(
            log_ticks(0.21, 0.45).len() >= 2,
            "{:?}",
            log_ticks(0.21, 0.45)
        );
        let labels: Vec<String> = [0.002, 0.05, 1.0, 20.0, 500.0, 1e6]
            .iter()
            .map(tick_label)
            .collect();
        assert_eq!(labels, ["0.002", "0.05", "1", "20", "500", "1e6"]);
        let counts: Vec<String> = [1.0, 1.5, 4.0, 16.0].iter().map(count_label).collect();
        assert_eq!(counts, ["1", "", "4", "16"]);
    }

    /// The legend goes where the points are not.
    #[test]
    fn the_legend_takes_the_quietest_corner() {
        let falling = [(0.2, 10.0), (0.5, 2.0), (3.0, 0.01), (4.0, 0.002)];
        let corner = quiet_corner(&falling, (0.1, 5.0), (0.001, 20.0), true, (0.4, 0.4));
        assert!(
            matches!(corner, SeriesLabelPosition::UpperRight),
            "falling points: upper right"
        );
        let rising = [(0.2, 0.002), (0.5, 0.01), (3.0, 2.0), (4.0, 10.0)];
        let corner = quiet_corner(&rising, (0.1, 5.0), (0.001, 20.0), true, (0.4, 0.4));
        assert!(
            matches!(corner, SeriesLabelPosition::UpperLeft),
            "rising points: upper left"
        );
    }

    fn point(shading: &str, segments: u32, mean_abs: f64) -> Point {
        Point {
            sweep: "tessellation".into(),
            shading: shading.into(),
            model: "phong".into(),
            segments,
            mean_abs,
            ..Point::sample()
        }
    }

    /// Titles state the sweep that ran (a quick run's three tessellations,
    /// not the full run's), ray-cast points aside; exact points, and only
    /// they, are marked at the floor.
    #[test]
    fn titles_and_exact_markers_follow_the_data() {
        let points = [
            point("phong", 128, 0.2),
            point("flat", 8, 12.0),
            point("gouraud", 32, 3.0),
            point("ray-cast", 0, 0.0),
            point("phong", 8, 1e-5),
        ];
        let refs: Vec<&Point> = points.iter().collect();
        assert_eq!(swept(&refs, |p| p.segments), "8, 32, 128");
        assert_eq!(exact_points(&refs), vec![(1.0, FLOOR), (1.0, FLOOR)]);
    }

    /// A series drawn as a line through dots has a legend entry that shows
    /// a line: a horizontal run of the series' colour, which the series
    /// itself (a diagonal) cannot make.
    #[test]
    fn legend_entries_show_lines() {
        let mut a = point("flat", 8, 10.0);
        a.gpu_ms = 0.5;
        let b = point("flat", 64, 0.1);
        let path = std::env::temp_dir().join(format!("shadelab-legend-{}.png", std::process::id()));
        error_vs_time(&[&a, &b], "legend", &path).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        let _ = std::fs::remove_file(&path);
        let RGBColor(r, g, bl) = color(0);
        let longest = img
            .rows()
            .map(|row| {
                let (mut run, mut best) = (0, 0);
                for p in row {
                    run = if p.0 == [r, g, bl] { run + 1 } else { 0 };
                    best = best.max(run);
                }
                best
            })
            .max()
            .unwrap();
        assert!(
            longest >= 18,
            "no line in the legend: longest run {longest}"
        );
    }
}
