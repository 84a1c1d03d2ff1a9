//! `study.csv`: one row a point, one meaning a column (`COLUMNS`, each
//! documented on `Point`'s field of the same name). A setting a sweep does
//! not have, and a time it did not measure, is an empty cell, never 0 or
//! NaN. `read` takes the file back, so that charts, the report and the
//! documents' figures can be made again from a committed run.

use std::path::Path;

use super::Point;
use crate::error::{Error, Result};

/// The header, in order.
pub const COLUMNS: [&str; 34] = [
    "sweep",
    "scene",
    "material",
    "shading",
    "specular",
    "light",
    "lights",
    "specialized",
    "segments",
    "subdivide",
    "lod",
    "shadow_method",
    "shadow_filter",
    "shadow_map",
    "reflection_method",
    "cube_map",
    "distance",
    "variant",
    "width",
    "height",
    "triangles",
    "frames",
    "gpu_ms",
    "views_gpu_ms",
    "wall_ms",
    "mean_abs",
    "p99",
    "max_abs",
    "flip_mean",
    "pixels_compared",
    "reflector_mean",
    "reflector_over",
    "image",
    "device",
];

/// A count where 0 means "not this sweep's setting": empty then.
fn count(v: impl Into<u64>) -> String {
    match v.into() {
        0 => String::new(),
        v => v.to_string(),
    }
}

/// A measured value to `digits` decimals; empty where not measured.
fn value(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        String::new()
    }
}

/// A cell holds no comma, quote or line break (every study name is plain).
fn text(s: &str) -> String {
    s.replace([',', '"', '\n', '\r'], " ")
}

/// The row of `p`, in `COLUMNS`' order.
fn row(p: &Point) -> [String; 34] {
    let timed = p.frames > 0;
    let ms = |v: f64| if timed { value(v, 4) } else { String::new() };
    [
        text(&p.sweep),
        text(&p.scene),
        text(&p.material),
        text(&p.shading),
        text(&p.specular),
        text(&p.light),
        p.lights.to_string(),
        p.specialized.to_string(),
        count(p.segments),
        // Level 0 is a level: written wherever the plane is swept.
        if p.sweep == "subdivision" {
            p.subdivide.to_string()
        } else {
            count(p.subdivide)
        },
        count(p.lod),
        text(&p.shadow_method),
        text(&p.shadow_filter),
        count(p.shadow_map),
        text(&p.reflection_method),
        count(p.cube_map),
        value(p.distance, 4),
        text(&p.variant),
        p.width.to_string(),
        p.height.to_string(),
        p.triangles.to_string(),
        count(p.frames as u64),
        ms(p.gpu_ms),
        if p.views_gpu_ms > 0.0 {
            ms(p.views_gpu_ms)
        } else {
            String::new()
        },
        ms(p.wall_ms),
        value(p.mean_abs, 4),
        value(p.p99, 0),
        value(p.max_abs, 0),
        value(p.flip_mean, 5),
        p.pixels_compared.to_string(),
        value(p.reflector_mean, 4),
        value(p.reflector_over, 5),
        format!("{:016x}", p.image),
        text(&p.device),
    ]
}

/// The CSV text of `points`.
pub fn to_string(points: &[Point]) -> String {
    let mut out = COLUMNS.join(",");
    out.push('\n');
    for p in points {
        out += &row(p).join(",");
        out.push('\n');
    }
    out
}

/// Writes `points` to `path` (atomically: a failed write leaves what was
/// there).
pub fn write(points: &[Point], path: &Path) -> Result<()> {
    crate::output::write_atomically(path, to_string(points).as_bytes())
}

/// Reads a `study.csv` back.
pub fn read(path: &Path) -> Result<Vec<Point>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    parse(&text).map_err(|(line, e)| {
        Error::Usage(format!(
            "{}:{line}: {e} (a study.csv as `shadelab study` writes it)",
            path.display()
        ))
    })
}

/// Parses CSV text; an error names its line (1-based).
pub fn parse(text: &str) -> std::result::Result<Vec<Point>, (usize, String)> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    if header != COLUMNS {
        return Err((1, format!("the header is not `{}`", COLUMNS.join(","))));
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.is_empty())
        .map(|(k, l)| point(l).map_err(|e| (k + 2, e)))
        .collect()
}

fn point(line: &str) -> std::result::Result<Point, String> {
    let cells: Vec<&str> = line.split(',').collect();
    if cells.len() != COLUMNS.len() {
        return Err(format!(
            "{} cells where the header has {}",
            cells.len(),
            COLUMNS.len()
        ));
    }
    let cell = |name: &str| cells[COLUMNS.iter().position(|c| *c == name).expect("a column")];
    fn num<T: std::str::FromStr + Default>(name: &str, v: &str) -> std::result::Result<T, String> {
        if v.is_empty() {
            return Ok(T::default());
        }
        v.parse()
            .map_err(|_| format!("column {name}: `{v}` is not a number"))
    }
    let u = |name: &str| num::<u32>(name, cell(name));
    let n = |name: &str| num::<usize>(name, cell(name));
    let f = |name: &str| {
        let v = cell(name);
        if v.is_empty() {
            Ok(f64::NAN)
        } else {
            num::<f64>(name, v)
        }
    };
    let s = |name: &str| cell(name).to_owned();
    Ok(Point {
        sweep: s("sweep"),
        scene: s("scene"),
        material: s("material"),
        shading: s("shading"),
        specular: s("specular"),
        light: s("light"),
        lights: n("lights")?,
        specialized: cell("specialized") == "true",
        segments: u("segments")?,
        subdivide: u("subdivide")?,
        lod: u("lod")?,
        shadow_method: s("shadow_method"),
        shadow_filter: s("shadow_filter"),
        shadow_map: u("shadow_map")?,
        reflection_method: s("reflection_method"),
        cube_map: u("cube_map")?,
        distance: f("distance")?,
        variant: s("variant"),
        width: u("width")?,
        height: u("height")?,
        triangles: n("triangles")?,
        frames: n("frames")?,
        gpu_ms: f("gpu_ms")?,
        views_gpu_ms: f("views_gpu_ms").map(|v| if v.is_nan() { 0.0 } else { v })?,
        wall_ms: f("wall_ms")?,
        mean_abs: f("mean_abs")?,
        p99: f("p99")?,
        max_abs: f("max_abs")?,
        flip_mean: f("flip_mean")?,
        pixels_compared: n("pixels_compared")?,
        reflector_mean: f("reflector_mean")?,
        reflector_over: f("reflector_over")?,
        image: u64::from_str_radix(cell("image"), 16)
            .map_err(|_| format!("column image: `{}` is not a digest", cell("image")))?,
        device: s("device"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What is written is read back as it was, to the digits written;
    /// settings a sweep lacks are empty cells.
    #[test]
    fn rows_read_back() {
        let p = Point {
            sweep: "shadows".into(),
            shadow_method: "map".into(),
            shadow_filter: "pcf".into(),
            shadow_map: 1024,
            gpu_ms: 1.25,
            wall_ms: 1.5,
            mean_abs: 0.125,
            p99: 3.0,
            max_abs: 40.0,
            image: 0xdead_beef,
            device: "llvmpipe (LLVM 15.0.6, 256 bits)".into(),
            ..Point::sample()
        };
        let text = to_string(std::slice::from_ref(&p));
        let row = text.lines().nth(1).unwrap();
        assert!(row.contains(",map,pcf,1024,,,,"), "{row}");
        // The device's comma is not a column.
        assert!(row.ends_with("llvmpipe (LLVM 15.0.6  256 bits)"), "{row}");
        let back = parse(&text).unwrap().remove(0);
        let expected = Point {
            device: "llvmpipe (LLVM 15.0.6  256 bits)".into(),
            ..p
        };
        // NaN != NaN: compare the rows they write.
        assert_eq!(
            to_string(&[back]),
            to_string(std::slice::from_ref(&expected))
        );
    }

    /// An untimed point has empty times, never "NaN" or 0.
    #[test]
    fn untimed_points_have_empty_times() {
        let p = Point {
            frames: 0,
            gpu_ms: f64::NAN,
            wall_ms: f64::NAN,
            ..Point::sample()
        };
        let text = to_string(&[p]);
        assert!(!text.contains("NaN"), "{text}");
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        for column in ["frames", "gpu_ms", "views_gpu_ms", "wall_ms"] {
            let k = COLUMNS.iter().position(|c| *c == column).unwrap();
            assert_eq!(row[k], "", "{column}");
        }
    }

    #[test]
    fn a_bad_row_names_its_line() {
        let text = format!("{}\n{}\n", COLUMNS.join(","), "tessellation,x");
        assert_eq!(parse(&text).unwrap_err().0, 2);
        assert_eq!(parse("a,b\n").unwrap_err().0, 1);
    }
}
