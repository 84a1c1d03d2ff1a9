//! What makes a sweep a measurement: along each series of a trade-off
//! sweep the parameter changes the image somewhere, and some point of it
//! is not exact. A series whose images are all the same, or all exact,
//! measured nothing (a shadow map no caster uses, a cube map of a scene its
//! rays never leave): that is an error of the study, not a result.

use std::collections::BTreeMap;

use super::Point;

/// The sweeps whose series trade time for error along a parameter.
/// (`lights`, `pixels` and `mesh-effects` measure cost, where the same
/// image is the point; `calibration` fits a model.)
const TRADE_OFFS: [&str; 6] = [
    "tessellation",
    "subdivision",
    "shadows",
    "reflections",
    "parallax",
    "mesh-lod",
];

/// Methods exact by construction, measured as their sweep's reference
/// points (ray-cast surfaces, shadows and reflections; planar mirrors):
/// their series may be exact throughout.
pub fn exact_by_design(p: &Point) -> bool {
    p.shading == "ray-cast" && p.reflection_method.is_empty() && p.shadow_method.is_empty()
        || p.shadow_method == "ray-cast"
        || matches!(p.reflection_method.as_str(), "ray-cast" | "planar")
}

/// Each degenerate series of `points`, said in a line.
pub fn degenerate(points: &[Point]) -> Vec<String> {
    let mut series: BTreeMap<(String, String, String), Vec<&Point>> = BTreeMap::new();
    for p in points
        .iter()
        .filter(|p| TRADE_OFFS.contains(&p.sweep.as_str()))
    {
        series
            .entry((p.sweep.clone(), p.scene.clone(), p.series()))
            .or_default()
            .push(p);
    }
    let mut found = Vec::new();
    for ((sweep, scene, name), of) in &series {
        if of.len() < 2 {
            continue;
        }
        let what = format!(
            "sweep {sweep}, {scene}, {name} ({} points, {} {})",
            of.len(),
            of[0].parameter_name(),
            of.iter()
                .filter_map(|p| p.parameter())
                .collect::<Vec<_>>()
                .join(", ")
        );
        if of.iter().all(|p| p.image == of[0].image) {
            found.push(format!("{what}: every point drew the same image"));
        } else if !of.iter().any(|p| exact_by_design(p)) && of.iter().all(|p| p.exact()) {
            found.push(format!("{what}: every point is exact"));
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shadow(size: u32, image: u64, mean_abs: f64) -> Point {
        Point {
            sweep: "shadows".into(),
            scene: "sphere on a plane".into(),
            shadow_method: "map".into(),
            shadow_filter: "pcf".into(),
            shadow_map: size,
            image,
            mean_abs,
            ..Point::sample()
        }
    }

    #[test]
    fn a_parameter_that_changes_nothing_is_found() {
        let flat = [shadow(256, 7, 0.2), shadow(1024, 7, 0.2)];
        let found = degenerate(&flat);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(
            found[0].contains("texels 256, 1024") && found[0].contains("same image"),
            "{found:?}"
        );
    }

    #[test]
    fn a_series_exact_throughout_is_found_unless_exact_by_design() {
        let exact = [shadow(256, 1, 0.0), shadow(1024, 2, 0.0)];
        assert_eq!(degenerate(&exact).len(), 1);
        let rays: Vec<Point> = [1, 2]
            .map(|image| Point {
                sweep: "parallax".into(),
                reflection_method: "ray-cast".into(),
                image,
                ..Point::sample()
            })
            .into();
        assert!(degenerate(&rays).is_empty());
    }

    #[test]
    fn a_falling_series_passes() {
        let falling = [shadow(256, 1, 0.4), shadow(1024, 2, 0.1)];
        assert!(degenerate(&falling).is_empty());
        // One point is no series.
        assert!(degenerate(&[shadow(256, 1, 0.0)]).is_empty());
        // Cost sweeps draw the same image on purpose.
        let lights = [1, 2].map(|lights| Point {
            sweep: "mesh-effects".into(),
            lights,
            ..Point::sample()
        });
        assert!(degenerate(&lights).is_empty());
    }
}
