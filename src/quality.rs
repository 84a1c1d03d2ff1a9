//! `quality = "auto"`: model no more than a scene needs. For each object,
//! pick the cheapest shading method and tessellation whose estimated P99
//! error against the analytic reference stays within the tolerance, from a
//! model calibrated by `shadelab study`:
//!
//! - error: the worst P99 |d| (0..255) over the lecture's 24 materials, by
//!   exponent bucket, shading method and sphere segments (the study's
//!   "calibration" sweep, 128x128, one point light; `CALIBRATION` below);
//! - cost: GPU ms = 0.22 us per triangle + a per-pixel cost of 8.6 ns (flat),
//!   8.1 ns (Gouraud) or 27.3 ns (Phong), fitted to the study's tessellation
//!   and pixel sweeps on lavapipe.
//!
//! A plane is exact under Phong shading with no subdivision (its normal is
//! constant and positions interpolate exactly), so that is its choice. Other
//! meshes have no analytic model: they get Phong shading and keep their
//! tessellation.

use std::fmt;

use crate::mesh;
use crate::scene::camera::Lens;
use crate::scene::{MeshSource, Object, Scene, Shading, Surface};

/// Sphere segments the study's calibration sweep measures, and so the
/// tessellations `quality = "auto"` chooses among.
pub const CALIBRATION_SEGMENTS: [u32; 11] = [8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256];

/// The default tolerance: one level of 8-bit output.
pub const DEFAULT_TOLERANCE: f64 = 1.0 / 255.0;

/// Upper bounds of the exponent buckets; beyond the last, the last bucket's
/// figures are used (no lecture material is sharper than 76.8).
const BUCKETS: [f64; 3] = [16.0, 40.0, 80.0];

/// Worst P99 |d| (0..255) by bucket, then flat, Gouraud, Phong, then
/// `CALIBRATION_SEGMENTS` (8 ... 256). From `shadelab study`'s study.csv.
const CALIBRATION: [[[f64; 11]; 3]; 3] = [
    [
        [
            125.0, 90.0, 76.0, 57.0, 43.0, 29.0, 22.0, 15.0, 11.0, 7.0, 6.0,
        ],
        [117.0, 79.0, 47.0, 28.0, 17.0, 8.0, 6.0, 3.0, 2.0, 1.0, 1.0],
        [60.0, 31.0, 15.0, 7.0, 4.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    ],
    [
        [
            122.0, 177.0, 131.0, 84.0, 67.0, 46.0, 36.0, 23.0, 18.0, 12.0, 9.0,
        ],
        [
            167.0, 143.0, 102.0, 48.0, 37.0, 21.0, 14.0, 7.0, 5.0, 2.0, 1.0,
        ],
        [57.0, 28.0, 13.0, 6.0, 4.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    ],
    [
        [
            90.0, 163.0, 136.0, 77.0, 62.0, 41.0, 31.0, 21.0, 16.0, 10.0, 8.0,
        ],
        [
            127.0, 116.0, 101.0, 46.0, 38.0, 20.0, 12.0, 7.0, 4.0, 2.0, 1.0,
        ],
        [49.0, 24.0, 13.0, 6.0, 3.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    ],
];

const TRIANGLE_MS: f64 = 0.22e-3;

/// Worst P99 |d| (0..255) of a ray-cast sphere over the lecture's materials
/// (the study's calibration sweep): it is exact up to f32 rounding.
const RAY_CAST_P99: f64 = 0.0;

/// A ray-cast sphere's cost per pixel the sphere covers, as a multiple of
/// Phong shading's: its bounding polyhedron covers 6.4% more, the ray costs
/// a little, and writing depth from the shader ends early depth tests.
/// Measured side by side on the 24-sphere grid at 1024x1024 (lavapipe):
/// 12.5 ms ray-cast against 9.5 ms for Phong on 8-segment spheres, whose
/// outline covers 0.9 of the sphere's, so 1.32 x 0.9 = 1.19.
const RAY_CAST_PIXEL_FACTOR: f64 = 1.19;

fn pixel_ms(shading: Shading) -> f64 {
    match shading {
        Shading::Flat => 8.6e-6,
        Shading::Gouraud => 8.1e-6,
        Shading::Phong => 27.3e-6,
    }
}

/// The estimated P99 |d| (0..255) of a sphere of this exponent.
pub fn sphere_error(shininess: f64, shading: Shading, segments: u32) -> Option<f64> {
    let bucket = BUCKETS
        .iter()
        .position(|&b| shininess <= b)
        .unwrap_or(BUCKETS.len() - 1);
    let s = CALIBRATION_SEGMENTS.iter().position(|&c| c == segments)?;
    let m = Shading::ALL
        .iter()
        .position(|&x| x == shading)
        .expect("three methods");
    Some(CALIBRATION[bucket][m][s])
}

/// Triangles of a UV sphere of `segments` (see `mesh::primitives::sphere`).
pub fn sphere_triangles(segments: u32) -> f64 {
    let stacks = (segments / 2).max(2);
    f64::from(2 * segments * (stacks - 1))
}

/// Pixels per object-space unit at the object's centre, along its longest
/// axis: how large the object is drawn.
fn pixels_per_unit(scene: &Scene, o: &Object) -> f64 {
    let scale = o
        .transform
        .x_axis
        .truncate()
        .length()
        .max(o.transform.y_axis.truncate().length())
        .max(o.transform.z_axis.truncate().length());
    let height = f64::from(o.viewport_in(scene.output.width, scene.output.height)[3]);
    match scene.camera.lens {
        Lens::Orthographic { height: h } => scale * height / h,
        Lens::Perspective { fov_y } => {
            let centre = o.transform.w_axis.truncate();
            let d = (centre - scene.camera.eye).length().max(1e-9);
            scale * height / 2.0 / (d * (fov_y.to_radians() / 2.0).tan())
        }
    }
}

/// The area in pixels an object's unit bounding sphere covers, roughly.
fn covered_pixels(scene: &Scene, o: &Object) -> f64 {
    let radius = pixels_per_unit(scene, o);
    std::f64::consts::PI * radius * radius
}

/// What was chosen for one object, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    pub object: usize,
    pub shading: Shading,
    pub surface: Surface,
    pub segments: Option<u32>,
    /// A mesh file's level of detail: the triangles of the level chosen, of
    /// the full mesh's.
    pub triangles: Option<(usize, usize)>,
    /// The target that level was simplified towards (`Object::simplify`);
    /// `None` for the full mesh.
    pub simplify: Option<usize>,
    /// Estimated P99 |d| (0..255); `None` where there is no model.
    pub error: Option<f64>,
    pub cost_ms: Option<f64>,
    pub why: String,
}

impl Choice {
    fn because(self, why: &str) -> Choice {
        Choice {
            why: why.to_owned(),
            ..self
        }
    }
}

impl fmt::Display for Choice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.surface {
            Surface::RayCast => write!(f, "object {}: ray-cast", self.object + 1)?,
            Surface::Mesh => write!(f, "object {}: {}", self.object + 1, self.shading.name())?,
        }
        if let Some(s) = self.segments {
            write!(f, ", {s} segments")?;
        }
        if let Some((level, full)) = self.triangles {
            write!(f, ", {level} of {full} triangles")?;
        }
        if let (Some(e), Some(c)) = (self.error, self.cost_ms) {
            write!(f, " (estimated P99 {e}/255, {c:.2} ms)")?;
        }
        write!(f, ": {}", self.why)
    }
}

/// The pass a command runs on a parsed scene: first mesh files' own
/// materials (an object per material, `mesh::split_by_file_material`), then
/// the framing (`[camera] fit` or `--fit` places the camera around the
/// objects, so sizes on screen are known), then the quality choice for
/// every object marked `quality = "auto"` (or given `--tolerance`) within
/// the scene's tolerance, applied, with what it chose and why.
pub fn resolve(scene: &mut Scene) -> crate::error::Result<Vec<Choice>> {
    mesh::split_by_file_material(scene)?;
    if scene.fit_camera {
        // A mesh that cannot be built is reported when the command builds
        // the meshes it draws; the camera is then left as it is.
        if let Ok(meshes) = mesh::build_all(scene) {
            mesh::fit_camera(scene, &meshes);
            mesh::check_eye_reach(
                scene,
                &mesh::boxes(&meshes),
                "the camera fitted to the objects",
            )?;
        }
    }
    let tolerance = scene.lighting.tolerance;
    let choices = apply(scene, tolerance, false);
    if !choices.is_empty() {
        auto_shadows(&mut scene.lighting);
    }
    Ok(choices)
}

/// With an object auto: shadow maps read with one comparison (the exact
/// shadow is hard: PCF's softened edge is further from it, as the study's
/// shadow sweep measures) and sized by measuring when prepared (the
/// smallest whose error is within the tolerance: `Renderer::plan`),
/// where the scene gives neither itself.
pub fn auto_shadows(lighting: &mut crate::scene::Lighting) {
    if !lighting.shadow_filter_given {
        lighting.shadow_filter = crate::scene::schema::ShadowFilter::None;
    }
    if !lighting.shadow_map_given {
        lighting.shadow_map_auto = true;
    }
}

/// Chooses shading and tessellation for every object marked auto (or all,
/// with `all`), within `tolerance` (a fraction of full scale), and applies it.
pub fn apply(scene: &mut Scene, tolerance: f64, all: bool) -> Vec<Choice> {
    let budget = tolerance * 255.0;
    let mut choices = Vec::new();
    let mut levels = LevelCache::default();
    for i in 0..scene.objects.len() {
        if !(all || scene.objects[i].auto_quality) {
            continue;
        }
        let choice = choose(scene, i, budget, &mut levels);
        let o = &mut scene.objects[i];
        o.shading = choice.shading;
        o.surface = choice.surface;
        if let (Some(s), MeshSource::Sphere { segments }) = (choice.segments, &mut o.mesh) {
            *segments = s;
        }
        if matches!(o.mesh, MeshSource::Plane { .. }) {
            o.subdivide = 0;
        }
        if choice.triangles.is_some() {
            o.simplify = choice.simplify;
        }
        choices.push(choice);
    }
    choices
}

fn choose(scene: &Scene, i: usize, budget: f64, levels: &mut LevelCache) -> Choice {
    let o = &scene.objects[i];
    match o.mesh {
        MeshSource::Sphere { .. } => {
            let pixels = covered_pixels(scene, o);
            let mut best: Option<(f64, Shading, u32, f64)> = None;
            let mut per_method = Vec::new();
            for shading in Shading::ALL {
                let fit = CALIBRATION_SEGMENTS.iter().copied().find(|&s| {
                    sphere_error(o.material.shininess, shading, s).is_some_and(|e| e <= budget)
                });
                match fit {
                    Some(s) => {
                        let cost = sphere_triangles(s) * TRIANGLE_MS + pixels * pixel_ms(shading);
                        let error = sphere_error(o.material.shininess, shading, s).unwrap();
                        per_method.push(format!(
                            "{} needs {s} segments ({cost:.2} ms)",
                            shading.name()
                        ));
                        if best.is_none_or(|b| cost < b.0) {
                            best = Some((cost, shading, s, error));
                        }
                    }
                    None => per_method.push(format!("{} cannot meet it", shading.name())),
                }
            }
            // A ray-cast sphere has no texture coordinates.
            if mesh::sphere_bound_within_depth_range(scene, o) && o.texture.is_none() {
                let cost = mesh::sphere_bound_triangles() * TRIANGLE_MS
                    + pixels * pixel_ms(Shading::Phong) * RAY_CAST_PIXEL_FACTOR;
                per_method.push(format!("ray-cast is exact ({cost:.2} ms)"));
                if RAY_CAST_P99 <= budget && best.is_none_or(|b| cost < b.0) {
                    return Choice {
                        object: i,
                        shading: Shading::Phong,
                        surface: Surface::RayCast,
                        segments: None,
                        triangles: None,
                        simplify: None,
                        error: Some(RAY_CAST_P99),
                        cost_ms: Some(cost),
                        why: format!(
                            "the cheapest within {budget:.2}/255 for exponent {}: {}",
                            o.material.shininess,
                            per_method.join("; ")
                        ),
                    };
                }
            } else {
                per_method.push(
                    "ray-cast does not fit (its bound is not wholly between near and far)".into(),
                );
            }
            match best {
                Some((cost, shading, s, error)) => Choice {
                    object: i,
                    shading,
                    surface: Surface::Mesh,
                    segments: Some(s),
                    triangles: None,
                    simplify: None,
                    error: Some(error),
                    cost_ms: Some(cost),
                    why: format!(
                        "the cheapest within {budget:.2}/255 for exponent {}: {}",
                        o.material.shininess,
                        per_method.join("; ")
                    ),
                },
                None => {
                    let s = *CALIBRATION_SEGMENTS.last().unwrap();
                    Choice {
                        object: i,
                        shading: Shading::Phong,
                        surface: Surface::Mesh,
                        segments: Some(s),
                        triangles: None,
                        simplify: None,
                        error: sphere_error(o.material.shininess, Shading::Phong, s),
                        cost_ms: Some(
                            sphere_triangles(s) * TRIANGLE_MS + pixels * pixel_ms(Shading::Phong),
                        ),
                        why: format!(
                            "no method meets {budget:.2}/255; the most accurate one modelled"
                        ),
                    }
                }
            }
        }
        MeshSource::Plane { .. } => Choice {
            error: Some(0.0),
            ..no_model(i, o)
        }
        .because("a plane is exact under Phong shading with no subdivision"),
        MeshSource::File { .. } => {
            choose_level(scene, i, budget, levels).unwrap_or_else(|| no_model(i, o))
        }
        _ => no_model(i, o),
    }
}

/// Meshes without a model keep their tessellation, lit per fragment.
fn no_model(i: usize, o: &Object) -> Choice {
    Choice {
        object: i,
        shading: Shading::Phong,
        surface: Surface::Mesh,
        segments: None,
        triangles: None,
        simplify: None,
        error: None,
        cost_ms: None,
        why: format!(
            "{} has no error model: Phong shading, its own tessellation",
            o.mesh.describe()
        ),
    }
}

/// How far a level may move the surface, in pixels: within the 1-pixel
/// band at silhouettes that the accuracy figures set aside.
const LEVEL_MAX_SHIFT_PX: f64 = 0.5;

/// The levels tried: the full mesh's triangles divided by these.
const LEVEL_DIVISORS: [usize; 8] = [1, 2, 4, 8, 16, 32, 64, 128];

/// Each mesh's levels (`mesh::lod::levels`), by `mesh::build_key`; `None`
/// where the mesh cannot be built. The meshes are built with one cache, so
/// a file of many material parts is read and prepared once, not once a part.
#[derive(Default)]
struct LevelCache {
    levels: std::collections::HashMap<String, Option<std::rc::Rc<mesh::lod::Levels>>>,
    meshes: mesh::BuildCache,
}

/// `mesh::lod::sphere_turn_p99` of each calibrated sphere, computed once.
fn calibration_turns() -> &'static [f64; CALIBRATION_SEGMENTS.len()] {
    static TURNS: std::sync::OnceLock<[f64; CALIBRATION_SEGMENTS.len()]> =
        std::sync::OnceLock::new();
    TURNS.get_or_init(|| CALIBRATION_SEGMENTS.map(mesh::lod::sphere_turn_p99))
}

/// A mesh file's level of detail and shading, from the sphere calibration:
/// a level whose normals turn along (99% of) its edges by no more than the
/// calibration's sphere of N segments turns is given that sphere's error (the largest calibrated N
/// it reaches, so rounding is towards more error), provided no point moved
/// more than `LEVEL_MAX_SHIFT_PX`. The cheapest level and method within the
/// budget wins. `None` (no model) when the mesh cannot be built here (the
/// mesh stage reports why) or even the full mesh is too coarse for the
/// calibration.
fn choose_level(scene: &Scene, i: usize, budget: f64, cache: &mut LevelCache) -> Option<Choice> {
    let o = &scene.objects[i];
    // The levels depend on the mesh alone: judged once per mesh, however
    // many objects draw it (the material grid of OBJ spheres draws one file 24 times).
    let mut smooth = o.clone();
    smooth.shading = Shading::Phong;
    smooth.simplify = None;
    let key = mesh::build_key(&smooth)?;
    let meshes = &mut cache.meshes;
    let levels = cache
        .levels
        .entry(key)
        .or_insert_with(|| {
            mesh::build_cached(&smooth, meshes)
                .ok()
                .map(|full| std::rc::Rc::new(mesh::lod::levels(&full, &LEVEL_DIVISORS)))
        })
        .clone()?;
    let full_triangles = levels.full_triangles;
    let px_per_unit = pixels_per_unit(scene, o);
    let radius_px = levels.radius * px_per_unit;
    let pixels = std::f64::consts::PI * radius_px * radius_px;
    let shininess = o.material.shininess;
    // (cost, method, triangles, error, the target simplified towards)
    let mut best: Option<(f64, Shading, usize, f64, Option<usize>)> = None;
    let mut tried = Vec::new();
    for level in &levels.levels {
        let triangles = level.triangles;
        let shift_px = level.shift * px_per_unit;
        let segments = CALIBRATION_SEGMENTS
            .iter()
            .zip(calibration_turns())
            .rev()
            .find(|&(_, &sphere_turn)| sphere_turn >= level.turn)
            .map(|(&n, _)| n);
        let Some(segments) = segments.filter(|_| shift_px <= LEVEL_MAX_SHIFT_PX) else {
            tried.push(format!(
                "{triangles} triangles move {shift_px:.2} px or turn too far"
            ));
            continue;
        };
        for shading in [Shading::Gouraud, Shading::Phong] {
            let error = sphere_error(shininess, shading, segments).expect("a calibrated N");
            if error > budget {
                continue;
            }
            let cost = triangles as f64 * TRIANGLE_MS + pixels * pixel_ms(shading);
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, shading, triangles, error, level.target));
            }
        }
        tried.push(format!(
            "{triangles} triangles turn as a {segments}-segment sphere"
        ));
    }
    let (cost, shading, triangles, error, simplify) = best?;
    Some(Choice {
        object: i,
        shading,
        surface: Surface::Mesh,
        segments: None,
        triangles: Some((triangles, full_triangles)),
        simplify,
        error: Some(error),
        cost_ms: Some(cost),
        why: format!(
            "the cheapest level and method within {budget:.2}/255 for exponent {shininess} at {radius_px:.0} px: {}",
            tried.join("; ")
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_default_tolerance_ray_casts_spheres_and_lights_planes_per_pixel() {
        let mut s = Scene::parse(Path::new("t.toml"), "[[object]]\nmaterial = \"chrome\"\n[[object]]\nmaterial = \"black rubber\"\n[[object]]\nmesh = \"plane\"\nsubdivide = 3\nshading = \"gouraud\"\n").unwrap();
        let choices = apply(&mut s, DEFAULT_TOLERANCE, true);
        assert_eq!(choices.len(), 3);
        for (choice, object) in choices.iter().zip(&s.objects).take(2) {
            assert_eq!(choice.surface, Surface::RayCast, "{choice}");
            assert_eq!(object.surface, Surface::RayCast);
            assert_eq!(object.shading, Shading::Phong);
        }
        assert_eq!(choices[2].shading, Shading::Phong);
        assert_eq!(choices[2].surface, Surface::Mesh);
        assert_eq!(s.objects[2].subdivide, 0);
    }

    #[test]
    fn a_sphere_whose_bound_crosses_the_near_plane_is_tessellated() {
        // The eye (z = 5) is inside the sphere's bound (centre z = 4.5), so
        // the bound cannot be ray-cast whole.
        let mut s = Scene::parse(
            Path::new("t.toml"),
            "[camera]\neye = [0.0, 0.0, 5.0]\n[[object]]\nmaterial = \"chrome\"\ntranslate = [0.0, 0.0, 4.5]\n",
        )
        .unwrap();
        let choice = apply(&mut s, DEFAULT_TOLERANCE, true)[0].clone();
        assert_eq!(choice.surface, Surface::Mesh, "{choice}");
        assert_eq!(s.objects[0].surface, Surface::Mesh);
        assert!(choice.why.contains("ray-cast does not fit"), "{choice}");
    }

    #[test]
    fn a_very_large_sphere_is_cheaper_tessellated_than_ray_cast() {
        // Filling a 4096-pixel-square image, the bound's extra pixels cost
        // more than 64-segment Phong's triangles.
        let mut s = Scene::parse(
            Path::new("t.toml"),
            "[output]\nwidth = 4096\nheight = 4096\n[camera]\nprojection = \"orthographic\"\nheight = 2.2\n[[object]]\nmaterial = \"chrome\"\n",
        )
        .unwrap();
        let choice = apply(&mut s, DEFAULT_TOLERANCE, true)[0].clone();
        assert_eq!(choice.surface, Surface::Mesh, "{choice}");
        assert!(choice.why.contains("ray-cast is exact"), "{choice}");
    }

    #[test]
    fn a_looser_tolerance_buys_cheaper_methods() {
        let mut s = Scene::parse(Path::new("t.toml"), "[[object]]\nmaterial = \"jade\"\n").unwrap();
        let strict = apply(&mut s.clone(), DEFAULT_TOLERANCE, true)[0]
            .cost_ms
            .unwrap();
        let loose = apply(&mut s, 20.0 / 255.0, true)[0].clone();
        assert!(loose.cost_ms.unwrap() < strict, "{loose}");
        assert!(loose.error.unwrap() <= 20.0);
    }

    #[test]
    fn error_estimates_fall_with_tessellation() {
        for shading in Shading::ALL {
            let e: Vec<f64> = CALIBRATION_SEGMENTS
                .iter()
                .map(|&s| sphere_error(76.8, shading, s).unwrap())
                .collect();
            assert!(e.last() < e.first(), "{shading:?}: {e:?}");
        }
    }
}
