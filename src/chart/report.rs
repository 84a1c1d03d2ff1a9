//! The study's report: `index.html` (every chart with its takeaways, the
//! Pareto fronts as tables, the device and settings, the CSV linked; one
//! page, its images beside it, no script) and `summary.md` (the same
//! takeaways and tables, which `docs/study.md` quotes). Every figure in
//! them is computed here from the run's points, so a document that quotes
//! them can be checked against the CSV they came from.

use std::fmt::Write as _;
use std::path::Path;

use super::Chart;
use crate::error::Result;
use crate::study::check::exact_by_design;
use crate::study::{pareto_by, Point};

/// "1.23", "0.0123", "45.6": three significant digits.
fn sig(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.digits$}")
}

/// "2.5x".
fn ratio(a: f64, b: f64) -> String {
    format!("{}x", sig(a / b))
}

/// A point in words: "phong / blinn-phong at 32 segments".
fn named(p: &Point) -> String {
    match p.parameter() {
        Some(v) if p.sweep == "mesh-lod" => format!("{} at {v} {}", p.series(), p.parameter_name()),
        Some(v) => format!("{} at {v} {}", p.series(), p.parameter_name()),
        None => p.series(),
    }
}

/// Its error and time: "mean 0.24, P99 4/255, in 3.3 ms".
fn measured(p: &Point) -> String {
    if p.exact() {
        format!(
            "exact (mean {}, P99 {}/255) in {} ms",
            sig(p.mean_abs),
            p.p99,
            sig(p.frame_ms())
        )
    } else {
        format!(
            "mean {}, P99 {}/255, in {} ms",
            sig(p.mean_abs),
            p.p99,
            sig(p.frame_ms())
        )
    }
}

fn fastest<'a>(points: impl Iterator<Item = &'a Point>) -> Option<&'a Point> {
    points
        .filter(|p| p.frame_ms().is_finite())
        .min_by(|a, b| a.frame_ms().total_cmp(&b.frame_ms()))
}

/// Takeaways for an error-against-time chart: the fastest point, the
/// fastest within P99 1/255 and 4/255, and each exact point.
fn trade_off(points: &[&Point]) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(p) = fastest(points.iter().copied()) {
        out.push(format!("Fastest: {}, {}.", named(p), measured(p)));
    }
    let approximate = |p: &&Point| !exact_by_design(p);
    for tolerance in [4.0, 1.0] {
        let within = |p: &&Point| p.p99 <= tolerance;
        match fastest(points.iter().copied().filter(within)) {
            Some(p) => out.push(format!(
                "Fastest within P99 {tolerance}/255: {}, {}.",
                named(p),
                measured(p)
            )),
            None => out.push(format!("No point is within P99 {tolerance}/255.")),
        }
        // Where an exact method won, the best an approximate one does.
        if fastest(points.iter().copied().filter(within)).is_some_and(exact_by_design) {
            let of = points.iter().copied().filter(within).filter(approximate);
            match fastest(of) {
                Some(p) => out.push(format!(
                    "Fastest approximate method within P99 {tolerance}/255: {}, {}.",
                    named(p),
                    measured(p)
                )),
                None => out.push(format!(
                    "No approximate method is within P99 {tolerance}/255."
                )),
            }
        }
    }
    out
}

/// A series' first and last point (in order of its parameter's value).
fn ends<'a>(points: &[&'a Point], series: &str) -> Option<(&'a Point, &'a Point)> {
    let mut of: Vec<&Point> = points
        .iter()
        .copied()
        .filter(|p| p.series() == series)
        .collect();
    of.sort_by(|a, b| a.parameter_value().total_cmp(&b.parameter_value()));
    Some((*of.first()?, *of.last()?))
}

fn series_names(points: &[&Point]) -> Vec<String> {
    let mut names: Vec<String> = points.iter().map(|p| p.series()).collect();
    names.sort();
    names.dedup();
    names
}

/// How each series of a trade-off moves from its first setting to its
/// last: "directional light, pcf filter: mean 0.40 at 256 texels to 0.026
/// at 4096 (15x less error), 1.2x the time".
fn along(points: &[&Point], error: &dyn Fn(&Point) -> f64, what: &str, unit: &str) -> Vec<String> {
    let mut out = Vec::new();
    for name in series_names(points) {
        let Some((a, b)) = ends(points, &name) else {
            continue;
        };
        if std::ptr::eq(a, b) {
            let p = a;
            out.push(format!(
                "{name}: {what} {}{unit}, in {} ms.",
                sig(error(p)),
                sig(p.frame_ms())
            ));
            continue;
        }
        let (pa, pb) = (
            a.parameter().unwrap_or_default(),
            b.parameter().unwrap_or_default(),
        );
        let change = if error(b) > 0.0 && error(a) > error(b) {
            format!(" ({} less error)", ratio(error(a), error(b)))
        } else if error(b) == 0.0 && error(a) > 0.0 {
            " (exact)".into()
        } else {
            String::new()
        };
        let time = if a.frame_ms().is_finite() {
            format!(", {} the time", ratio(b.frame_ms(), a.frame_ms()))
        } else {
            String::new()
        };
        // A series that turns back up says where it was best.
        let least = points
            .iter()
            .filter(|p| p.series() == name)
            .min_by(|p, q| error(p).total_cmp(&error(q)))
            .filter(|p| error(p) < error(b) && !std::ptr::eq(**p, a));
        let least = least.map_or(String::new(), |p| {
            format!(
                "; least {} at {}",
                sig(error(p)),
                p.parameter().unwrap_or_default()
            )
        });
        out.push(format!(
            "{name}: {what} {}{unit} at {pa} to {}{unit} at {pb} {}{change}{time}{least}.",
            sig(error(a)),
            sig(error(b)),
            a.parameter_name()
        ));
    }
    out
}

/// How time grows along each series of a cost sweep.
fn cost(points: &[&Point], x: &dyn Fn(&Point) -> f64, x_name: &str) -> Vec<String> {
    let mut out = Vec::new();
    for name in series_names(points) {
        let mut of: Vec<&Point> = points
            .iter()
            .copied()
            .filter(|p| p.series() == name)
            .collect();
        of.sort_by(|a, b| x(a).total_cmp(&x(b)));
        let (Some(a), Some(b)) = (of.first(), of.last()) else {
            continue;
        };
        out.push(format!(
            "{name}: {} ms at {} {x_name} to {} ms at {} ({} the {x_name}, {} the time).",
            sig(a.frame_ms()),
            number(x(a)),
            sig(b.frame_ms()),
            number(x(b)),
            ratio(x(b), x(a)),
            ratio(b.frame_ms(), a.frame_ms())
        ));
    }
    out
}

/// A count as it reads: "4096", "65k".
fn number(v: f64) -> String {
    if v >= 1e4 {
        format!("{}k", (v / 1e3).round())
    } else {
        format!("{v}")
    }
}

/// The takeaways of one chart, computed from `points`.
pub fn takeaways(chart: &Chart, points: &[Point]) -> Vec<String> {
    let of: Vec<&Point> = points
        .iter()
        .filter(|p| p.sweep == chart.sweep && chart.scene.is_none_or(|s| p.scene == s))
        .collect();
    let mean = |p: &Point| p.mean_abs;
    match chart.file {
        "error_vs_time_shadows.png" => {
            let mut out = along(&of, &mean, "mean", "");
            out.extend(trade_off(&of).into_iter().take(1));
            out
        }
        "error_vs_time_reflections_sphere.png" | "error_vs_time_reflections_floor.png" => {
            let mut out = along(&of, &|p| p.reflector_mean, "mean on the reflector", "");
            if let (Some(rays), Some(cube)) = (
                of.iter().find(|p| p.reflection_method == "ray-cast"),
                fastest(
                    of.iter()
                        .copied()
                        .filter(|p| p.reflection_method == "cube-map"),
                ),
            ) {
                out.push(format!(
                    "Ray-cast takes {} the time of the fastest cube map ({} texels, {} ms with its views).",
                    ratio(rays.frame_ms(), cube.frame_ms()),
                    cube.cube_map,
                    sig(cube.frame_ms())
                ));
            }
            out
        }
        "parallax_cube_map.png" => along(
            &of,
            &|p| 100.0 * p.reflector_over,
            "mirror pixels beyond 4/255",
            "%",
        ),
        "scaling_triangles.png" => {
            let tris: Vec<&Point> = of
                .into_iter()
                .filter(|p| p.specular == "blinn-phong" && p.shading != "ray-cast")
                .collect();
            cost(&tris, &|p| p.triangles as f64, "triangles")
        }
        "scaling_pixels.png" => cost(&of, &|p| f64::from(p.width) * f64::from(p.height), "pixels"),
        "scaling_lights.png" => cost(&of, &|p| p.lights as f64, "lights"),
        _ => trade_off(&of),
    }
}

/// The Pareto front of a chart's points, as rows: method, setting, frame
/// ms, mean, P99, max.
fn front_rows(chart: &Chart, points: &[Point]) -> Vec<[String; 6]> {
    if !chart.file.starts_with("error_vs_time") {
        return Vec::new();
    }
    let of: Vec<&Point> = points
        .iter()
        .filter(|p| p.sweep == chart.sweep && chart.scene.is_none_or(|s| p.scene == s))
        .collect();
    pareto_by(&of, &Point::frame_ms, &chart.error)
        .into_iter()
        .map(|i| {
            let p = of[i];
            [
                p.series(),
                p.parameter()
                    .map_or("-".into(), |v| format!("{v} {}", p.parameter_name())),
                sig(p.frame_ms()),
                sig((chart.error)(p)),
                format!("{}", p.p99),
                format!("{}", p.max_abs),
            ]
        })
        .collect()
}

const FRONT_HEADER: [&str; 6] = [
    "method",
    "setting",
    "GPU ms a frame",
    "mean error",
    "P99",
    "max",
];

/// The mesh-effects sweep: each variant's GPU time as a ratio to its frame
/// as written (timed interleaved in the same run).
fn effects_rows(points: &[Point]) -> Vec<[String; 5]> {
    let of: Vec<&Point> = points
        .iter()
        .filter(|p| p.sweep == "mesh-effects")
        .collect();
    of.iter()
        .map(|p| {
            let written = of
                .iter()
                .find(|q| q.scene == p.scene && q.shading == p.shading && q.variant == "as written")
                .map_or(f64::NAN, |q| q.gpu_ms);
            [
                format!("{}, {}, {}x{}", p.scene, p.shading, p.width, p.height),
                p.variant.clone(),
                sig(p.gpu_ms),
                ratio(p.gpu_ms, written),
                sig(p.mean_abs),
            ]
        })
        .collect()
}

const EFFECTS_HEADER: [&str; 5] = [
    "frame",
    "variant",
    "GPU ms",
    "over as written",
    "mean error",
];

/// What ran: the device, the frames a point and the points.
pub fn settings(points: &[Point]) -> String {
    let device = points.first().map_or("no device", |p| p.device.as_str());
    let mut frames: Vec<usize> = points
        .iter()
        .filter(|p| p.sweep != "mesh-effects" && p.frames > 0)
        .map(|p| p.frames)
        .collect();
    frames.sort_unstable();
    let frames = frames.get(frames.len() / 2).copied().unwrap_or(0);
    let quick = points
        .iter()
        .filter(|p| p.sweep == "tessellation" && p.segments > 0)
        .map(|p| p.segments)
        .collect::<std::collections::BTreeSet<_>>()
        .len()
        <= 3;
    format!(
        "{} points on {device}; {} run; each timed point the median of {frames} frames \
         (the mesh effects' of {}), after 2 warm-up frames",
        points.len(),
        if quick {
            "a quick (--quick)"
        } else {
            "the full"
        },
        3 * frames
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn html_table<const N: usize>(header: [&str; N], rows: &[[String; N]]) -> String {
    let mut t = String::from("<table>\n<tr>");
    for h in header {
        let _ = write!(t, "<th>{}</th>", escape(h));
    }
    t += "</tr>\n";
    for r in rows {
        t += "<tr>";
        for c in r {
            let _ = write!(t, "<td>{}</td>", escape(c));
        }
        t += "</tr>\n";
    }
    t + "</table>\n"
}

fn md_table<const N: usize>(header: [&str; N], rows: &[[String; N]]) -> String {
    let mut t = format!("| {} |\n|{}\n", header.join(" | "), "---|".repeat(N));
    for r in rows {
        t += &format!("| {} |\n", r.join(" | "));
    }
    t
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1180px;margin:2em auto;padding:0 1em;\
color:#222;line-height:1.45}img{max-width:100%;height:auto;border:1px solid #ddd}\
table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #ccc;padding:.2em .6em;\
text-align:left}th{background:#f2f2f2}section{margin-bottom:2.5em}code{background:#f4f4f4}";

/// The report page.
pub fn html(points: &[Point], charts: &[Chart]) -> String {
    let mut h = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>shadelab study</title>\n<style>{STYLE}</style>\n</head>\n<body>\n\
         <h1>shadelab study: speed against accuracy</h1>\n<p>{}. Error is measured against \
         the exact image (the analytic reference: exact surfaces, shadow rays and one exact \
         bounce), in 0..255 levels; time is the GPU's, per frame, views included. The data: \
         <a href=\"study.csv\">study.csv</a>, one row a point.</p>\n<ul>\n",
        escape(&settings(points))
    );
    for c in charts {
        let _ = writeln!(
            h,
            "<li><a href=\"#{}\">{}</a></li>",
            anchor(c.file),
            escape(&c.title)
        );
    }
    h += "<li><a href=\"#mesh-effects\">What each measure of the mesh effects buys</a></li>\n</ul>\n";
    for c in charts {
        let _ = write!(
            h,
            "<section id=\"{}\">\n<h2>{}</h2>\n<img src=\"{}\" alt=\"{}\" width=\"{}\" height=\"{}\">\n<ul>\n",
            anchor(c.file),
            escape(&c.title),
            c.file,
            escape(&c.title),
            crate::chart::SIZE.0,
            crate::chart::SIZE.1
        );
        for t in takeaways(c, points) {
            let _ = writeln!(h, "<li>{}</li>", escape(&t));
        }
        h += "</ul>\n";
        let rows = front_rows(c, points);
        if !rows.is_empty() {
            h += "<p>Pareto front (no other point is both faster and more accurate):</p>\n";
            h += &html_table(FRONT_HEADER, &rows);
        }
        h += "</section>\n";
    }
    let effects = effects_rows(points);
    if !effects.is_empty() {
        h += "<section id=\"mesh-effects\">\n<h2>What each measure of the mesh effects buys</h2>\n\
              <p>The material grid drawn from 24 OBJ spheres, as written and with each measure undone, \
              timed interleaved; every variant but the floor draws the same image.</p>\n";
        h += &html_table(EFFECTS_HEADER, &effects);
        h += "</section>\n";
    }
    h + "</body>\n</html>\n"
}

fn anchor(file: &str) -> String {
    file.trim_end_matches(".png").replace('_', "-")
}

/// The takeaways and tables as Markdown, for `docs/study.md`.
pub fn markdown(points: &[Point], charts: &[Chart]) -> String {
    let mut m = format!("{}.\n\n", settings(points));
    for c in charts {
        let _ = writeln!(m, "**{}** (`{}`)\n", c.title, c.file);
        for t in takeaways(c, points) {
            let _ = writeln!(m, "- {t}");
        }
        let rows = front_rows(c, points);
        if !rows.is_empty() {
            m += "\nPareto front:\n\n";
            m += &md_table(FRONT_HEADER, &rows);
        }
        m += "\n";
    }
    let effects = effects_rows(points);
    if !effects.is_empty() {
        m += "**Mesh effects**: each measure undone, timed interleaved\n\n";
        m += &md_table(EFFECTS_HEADER, &effects);
    }
    m
}

/// Writes `index.html` and `summary.md` into `dir`.
pub fn write(dir: &Path, points: &[Point], charts: &[Chart]) -> Result<()> {
    let files = files(dir, points, charts);
    let files: Vec<(&Path, &[u8])> = files
        .iter()
        .map(|(p, b)| (p.as_path(), b.as_slice()))
        .collect();
    crate::output::write_all_atomically(&files)
}

/// The report's files, `index.html` and `summary.md` in `dir`, in memory.
pub fn files(dir: &Path, points: &[Point], charts: &[Chart]) -> Vec<(std::path::PathBuf, Vec<u8>)> {
    vec![
        (dir.join("index.html"), html(points, charts).into_bytes()),
        (
            dir.join("summary.md"),
            markdown(points, charts).into_bytes(),
        ),
    ]
}

/// The report's file names.
pub const FILES: [&str; 2] = ["index.html", "summary.md"];

#[cfg(test)]
mod tests {
    use super::*;

    fn shadow(size: u32, ms: f64, mean_abs: f64) -> Point {
        Point {
            sweep: "shadows".into(),
            light: "directional".into(),
            shadow_method: "map".into(),
            shadow_filter: "none".into(),
            shadow_map: size,
            gpu_ms: ms,
            mean_abs,
            p99: 0.0,
            ..Point::sample()
        }
    }

    /// A takeaway's figures are the points' own.
    #[test]
    fn takeaways_quote_the_points() {
        let points = vec![shadow(256, 1.0, 0.4), shadow(4096, 3.0, 0.025)];
        let chart = Chart {
            png: Vec::new(),
            file: "error_vs_time_shadows.png",
            sweep: "shadows",
            scene: None,
            title: String::new(),
            path: "x".into(),
            error: |p| p.mean_abs,
        };
        let t = takeaways(&chart, &points);
        assert_eq!(
            t[0],
            "directional light, none filter: mean 0.400 at 256 to 0.0250 at 4096 texels \
             (16.0x less error), 3.00x the time."
        );
        assert!(
            t[1].starts_with("Fastest: directional light, none filter at 256 texels"),
            "{t:?}"
        );
    }

    #[test]
    fn html_escapes_and_links_the_csv() {
        let page = html(&[Point::sample()], &[]);
        assert!(page.contains("<a href=\"study.csv\">"));
        assert!(!page.contains("<script"));
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
