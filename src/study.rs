//! The speed/accuracy study: each method (flat, Gouraud, Phong shading;
//! Phong and Blinn-Phong specular; sphere tessellation and plane subdivision;
//! shadow maps and shadow rays; cube-mapped, planar and ray-cast reflections;
//! a mesh file's levels of detail) timed on the GPU (median of N frames) and
//! measured against the exact reference, plus scaling sweeps over pixels and
//! lights and the calibration of the `quality = "auto"` error model over the
//! lecture's 24 materials. Its points go to `csv` (one row each), and with
//! the `cli` feature to the charts and the report (`crate::chart`); `check`
//! refuses a sweep that measured nothing.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::quality::CALIBRATION_SEGMENTS;
use crate::reference::{analytic, compare, Reference};
use crate::rendered::RenderedImage;
use crate::renderer::Renderer;
use crate::scene::schema::{ReflectionMethod, ShadowFilter, ShadowMethod};
use crate::scene::{MeshSource, Scene, Shading, SpecularModel, Surface};
use crate::{bench, material, mesh};

pub mod check;
pub mod csv;
pub mod meshes;

use meshes::Files;

/// A sphere with a small, sharp highlight (exponent 100) under a point light.
pub const SPHERE: &str = "[output]\nwidth = 256\nheight = 256\n\
    [camera]\nprojection = \"orthographic\"\nheight = 2.4\n\
    [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
    [[object]]\nsegments = 64\n\
    material = { ambient = [0.1, 0.02, 0.02], diffuse = [0.6, 0.1, 0.1], specular = [1.0, 1.0, 1.0], shininess = 100.0 }\n";

/// A large square of two triangles under a close light: Gouraud's failure case.
pub const PLANE: &str = "[output]\nwidth = 256\nheight = 256\n\
    [camera]\neye = [0.0, 4.0, 4.0]\nfov_y = 45.0\n\
    [lighting]\nglobal_ambient = [0.1, 0.1, 0.1]\n\
    [[light]]\ntype = \"point\"\nposition = [0.0, 0.8, 0.0]\nattenuation = [1.0, 0.0, 0.3]\n\
    [[object]]\nmesh = \"plane\"\nsubdivisions = 1\nscale = [2.0, 1.0, 2.0]\nmaterial = \"white plastic\"\n";

/// A ray-cast unit sphere resting on a plane, lit by one shadow-casting
/// light (`LIGHT` in the text, set per point): the shadow sweep's scene.
/// The sweep forces its shadow into maps (`shadow_method = "map"`), whose
/// edge the analytic reference's exact shadow rays measure.
pub const SHADOWED: &str = "[output]\nwidth = 256\nheight = 256\n\
    [camera]\neye = [0.0, 6.0, 8.0]\ntarget = [0.0, 0.0, 0.0]\n\
    [[light]]\nLIGHT\nshadow = true\n\
    [[object]]\nmesh = \"plane\"\nscale = [4.0, 1.0, 4.0]\n\
    [[object]]\nmesh = \"sphere\"\nsurface = \"ray-cast\"\ntranslate = [0.0, 1.0, 0.0]\nmaterial = \"ruby\"\n";

/// The reflection sweep's scene (`scenes/mirror.toml`'s, 256 x 192, under
/// `scenes/sky.png`): a sphere of material `SPHERE` at `CENTRE` between a
/// ruby and an emerald sphere over a floor of material `FLOOR`, under a
/// shadow-casting point light. The sky is what a cube map's size resolves;
/// the neighbours and the floor are what its single centre of projection
/// gets wrong.
pub const REFLECTING: &str = "[output]\nwidth = 256\nheight = 192\nbackground = [0.25, 0.35, 0.55]\n\
    [camera]\neye = [0.0, 2.2, 6.5]\ntarget = [0.0, 0.6, 0.0]\nfov_y = 40.0\n\
    [environment]\ncolor = [0.25, 0.35, 0.55]\nimage = \"sky.png\"\n\
    [[light]]\ntype = \"point\"\nposition = [3.0, 5.0, 4.0]\nshadow = true\n\
    [[object]]\nmesh = \"plane\"\nscale = [5.0, 1.0, 5.0]\nmaterial = FLOOR\n\
    [[object]]\nsurface = \"ray-cast\"\ntranslate = CENTRE\nmaterial = SPHERE\n\
    [[object]]\nsurface = \"ray-cast\"\ntranslate = [-2.2, 0.7, 0.6]\nscale = [0.7, 0.7, 0.7]\nmaterial = \"ruby\"\n\
    [[object]]\nsurface = \"ray-cast\"\ntranslate = [2.2, 0.7, 0.6]\nscale = [0.7, 0.7, 0.7]\nmaterial = \"emerald\"\n";

/// `scenes/mirror.toml`'s chrome.
const CHROME: &str = "{ ambient = [0.05, 0.05, 0.05], diffuse = [0.1, 0.1, 0.1], \
    specular = [0.8, 0.8, 0.8], shininess = 100.0, reflect = 0.8 }";

/// A floor that mirrors.
const MIRROR_FLOOR: &str =
    "{ diffuse = [0.3, 0.3, 0.3], specular = [0.5, 0.5, 0.5], shininess = 60.0, reflect = 0.6 }";

/// The parallax sweep's scene: a chrome sphere at the origin and a ruby
/// sphere of radius 0.5 at (`NEIGHBOUR_X`, 0, `NEIGHBOUR_Z`).
pub const PARALLAX: &str = "[output]\nwidth = 192\nheight = 192\nbackground = [0.25, 0.35, 0.55]\n\
    [camera]\neye = [0.0, 0.0, 7.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y = 30.0\n\
    [environment]\ncolor = [0.25, 0.35, 0.55]\n\
    [[light]]\ntype = \"point\"\nposition = [3.0, 5.0, 4.0]\nshadow = true\n\
    [[object]]\nsurface = \"ray-cast\"\nmaterial = CHROME\n\
    [[object]]\nsurface = \"ray-cast\"\ntranslate = [NEIGHBOUR_X, 0.0, NEIGHBOUR_Z]\nscale = [0.5, 0.5, 0.5]\nmaterial = \"ruby\"\n";

/// The cube-map size of the parallax sweep, texels a side.
pub const PARALLAX_CUBE_MAP: u32 = 256;

/// The parallax sweep's distances from the mirror's centre to the
/// neighbour's.
fn parallax_distances(quick: bool) -> &'static [f64] {
    if quick {
        &[2.0, 8.0]
    } else {
        &[1.6, 2.0, 2.5, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0]
    }
}

/// The reflection sweep's cube-map sizes, texels a side.
fn cube_sizes(quick: bool) -> &'static [u32] {
    if quick {
        &[16, 128]
    } else {
        &[16, 32, 64, 128, 256, 512]
    }
}

/// The shadow sweep's lights: (kind, its keys).
const SHADOW_LIGHTS: [(&str, &str); 3] = [
    (
        "directional",
        "type = \"directional\"\nto_light = [0.4, 1.0, 0.3]",
    ),
    ("point", "type = \"point\"\nposition = [1.5, 4.0, 1.0]"),
    (
        "spot",
        "type = \"spot\"\nposition = [0.0, 5.0, 1.0]\ndirection = [0.0, -5.0, -1.0]\ncutoff = 40.0",
    ),
];

const SHADOW_FILTERS: [ShadowFilter; 2] = [ShadowFilter::Pcf, ShadowFilter::None];

/// The shadow sweep's map sizes, texels a side.
fn shadow_sizes(quick: bool) -> &'static [u32] {
    if quick {
        &[256, 1024]
    } else {
        &[256, 512, 1024, 2048, 4096]
    }
}

/// One measured configuration: a row of `study.csv`. Each column means one
/// thing in every sweep; a setting a sweep does not have is 0, empty or NaN
/// here and an empty cell in the CSV (`csv`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// tessellation | subdivision | pixels | lights | shadows | reflections |
    /// parallax | mesh-lod | mesh-effects | calibration
    pub sweep: String,
    pub scene: String,
    /// The measured object's material (or a description of the materials).
    pub material: String,
    /// The measured object's surface: flat | gouraud | phong (a mesh shaded
    /// so) or ray-cast (the exact shape, traced per fragment).
    pub shading: String,
    /// The specular term: phong | blinn-phong.
    pub specular: String,
    /// The lights' kind: directional | point | spot.
    pub light: String,
    pub lights: usize,
    /// Whether one-light draws had specialised pipelines.
    pub specialized: bool,
    /// The sphere's tessellation (0: no tessellation, as ray-cast).
    pub segments: u32,
    /// The plane's subdivision level (the subdivision sweep; 0 elsewhere).
    pub subdivide: u32,
    /// The mesh file's level of detail as a divisor of its triangles (1:
    /// the full mesh; 0: not a mesh-file sweep).
    pub lod: u32,
    /// How the shadows were made: map | ray-cast (empty: no shadows).
    pub shadow_method: String,
    /// The shadow maps' filter: pcf | none (empty: no maps).
    pub shadow_filter: String,
    /// Texels a side of the shadow maps (0: no maps).
    pub shadow_map: u32,
    /// How the reflector's rays see: ray-cast | cube-map | planar (empty:
    /// nothing reflects).
    pub reflection_method: String,
    /// Texels a side of each cube-map face (0: not cube-mapped).
    pub cube_map: u32,
    /// The parallax sweep's distance from the mirror's centre to its
    /// neighbour's (NaN elsewhere).
    pub distance: f64,
    /// What the mesh-effects sweep changed from the scene as written
    /// (`meshes::VARIANTS`; empty elsewhere).
    pub variant: String,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    /// Frames timed (0: not timed; the calibration and parallax sweeps
    /// render for error only).
    pub frames: usize,
    /// GPU time of one frame (its shadow passes and main pass), median.
    pub gpu_ms: f64,
    /// GPU time of the views cube maps and planar mirrors are drawn from,
    /// which a frame whose camera moves draws again (0 without them).
    pub views_gpu_ms: f64,
    /// Host time of one frame (record, submit, wait), median: it holds the
    /// GPU's frame, so never less than `gpu_ms`; the views are not in it.
    pub wall_ms: f64,
    pub mean_abs: f64,
    pub p99: f64,
    pub max_abs: f64,
    pub flip_mean: f64,
    pub pixels_compared: usize,
    /// Mean |d| over the reflector's pixels (the reflection and parallax
    /// sweeps; NaN elsewhere).
    pub reflector_mean: f64,
    /// The share of the reflector's pixels beyond 4/255 of the reference
    /// in a channel (the reflection and parallax sweeps; NaN elsewhere).
    pub reflector_over: f64,
    /// A digest of the rendered pixels (FNV-1a, 64 bits), so that a sweep
    /// whose parameter changed nothing can be told (`check`).
    pub image: u64,
    /// The device that ran it.
    pub device: String,
}

/// Mean |d| below this is exact: 0, or f32 rounding.
pub const EXACT: f64 = 1e-3;

impl Point {
    /// A point of no sweep, 1 ms and error 0, for tests to change.
    #[cfg(test)]
    pub(crate) fn sample() -> Point {
        Point {
            sweep: String::new(),
            scene: String::new(),
            material: String::new(),
            shading: "phong".into(),
            specular: "blinn-phong".into(),
            light: "point".into(),
            lights: 1,
            specialized: true,
            segments: 0,
            subdivide: 0,
            lod: 0,
            shadow_method: String::new(),
            shadow_filter: String::new(),
            shadow_map: 0,
            reflection_method: String::new(),
            cube_map: 0,
            distance: f64::NAN,
            variant: String::new(),
            width: 1,
            height: 1,
            triangles: 0,
            frames: 1,
            gpu_ms: 1.0,
            views_gpu_ms: 0.0,
            wall_ms: 1.0,
            mean_abs: 0.0,
            p99: 0.0,
            max_abs: 0.0,
            flip_mean: 0.0,
            pixels_compared: 1,
            reflector_mean: f64::NAN,
            reflector_over: f64::NAN,
            image: 0,
            device: String::new(),
        }
    }

    /// The series this point belongs to in its sweep's chart: the method,
    /// every setting but the one the sweep varies.
    pub fn series(&self) -> String {
        match self.sweep.as_str() {
            "shadows" if self.shadow_method == "map" => {
                format!("{} light, {} filter", self.light, self.shadow_filter)
            }
            "shadows" => format!("{} light, {}", self.light, self.shadow_method),
            "reflections" | "parallax" => self.reflection_method.clone(),
            "lights" if self.specialized => "specialised pipeline".into(),
            "lights" => "general pipeline".into(),
            "pixels" | "mesh-lod" => self.shading.clone(),
            "mesh-effects" => self.variant.clone(),
            _ => format!("{} / {}", self.shading, self.specular),
        }
    }

    /// The value the sweep varies along a series, as its chart labels it:
    /// "32" segments, "3" subdivisions, "1/16" of the triangles, "1024"
    /// texels; None for a point that stands alone (ray-cast).
    pub fn parameter(&self) -> Option<String> {
        let some = |v: u32| (v > 0).then(|| v.to_string());
        match self.sweep.as_str() {
            "tessellation" | "calibration" => some(self.segments),
            "subdivision" if self.shading == "phong" => None,
            "subdivision" => Some(self.subdivide.to_string()),
            "shadows" => some(self.shadow_map),
            "reflections" => some(self.cube_map),
            "mesh-lod" => (self.lod > 0).then(|| format!("1/{}", self.lod)),
            "pixels" => Some(format!("{}x{}", self.width, self.height)),
            "lights" => Some(self.lights.to_string()),
            "parallax" => self
                .distance
                .is_finite()
                .then(|| format!("{}", self.distance)),
            _ => None,
        }
    }

    /// The value the sweep varies, as a number to order a series by.
    pub fn parameter_value(&self) -> f64 {
        match self.sweep.as_str() {
            "tessellation" | "calibration" => f64::from(self.segments),
            "subdivision" => f64::from(self.subdivide),
            "shadows" => f64::from(self.shadow_map),
            "reflections" => f64::from(self.cube_map),
            "mesh-lod" => f64::from(self.lod),
            "pixels" => f64::from(self.width) * f64::from(self.height),
            "lights" => self.lights as f64,
            "parallax" => self.distance,
            _ => 0.0,
        }
    }

    /// What the parameter is called: "segments", "texels", ...
    pub fn parameter_name(&self) -> &'static str {
        match self.sweep.as_str() {
            "tessellation" | "calibration" => "segments",
            "subdivision" => "subdivisions",
            "shadows" | "reflections" => "texels",
            "mesh-lod" => "of the triangles",
            "pixels" => "pixels",
            "lights" => "lights",
            "parallax" => "apart",
            _ => "",
        }
    }

    /// The GPU time a frame costs, views included (what the error-against-
    /// time charts plot).
    pub fn frame_ms(&self) -> f64 {
        self.gpu_ms + self.views_gpu_ms
    }

    pub fn exact(&self) -> bool {
        self.mean_abs < EXACT
    }
}

pub struct Options {
    /// Frames timed per point (after 2 warm-up frames).
    pub frames: usize,
    /// Fewer points (for tests).
    pub quick: bool,
}

/// One configuration to time and measure.
struct Case<'s> {
    sweep: &'s str,
    name: &'s str,
    material: &'s str,
    scene: &'s Scene,
    /// The scene the analytic reference renders: `scene` itself, or the same
    /// with built-in spheres where `scene` draws a mesh file of a sphere.
    exact: &'s Scene,
    /// `scene`'s meshes where they are built already (in an order of their
    /// own); else they are built here, in vertex-cache order.
    meshes: Option<&'s [mesh::Mesh]>,
    variant: &'s str,
    lod: u32,
    timed: bool,
}

fn parse(name: &str, text: &str) -> Scene {
    Scene::parse(Path::new(name), text).expect("the study's scenes are valid")
}

struct Study<'a> {
    renderer: &'a mut Renderer,
    frames: usize,
    references: HashMap<String, Reference>,
    points: Vec<Point>,
    files: Files,
    device: String,
}

impl Study<'_> {
    /// Times and measures one configuration of a scene of built-in shapes.
    fn measure(
        &mut self,
        sweep: &str,
        name: &str,
        material: &str,
        scene: &Scene,
        timed: bool,
    ) -> Result<()> {
        self.measure_case(&Case {
            sweep,
            name,
            material,
            scene,
            exact: scene,
            meshes: None,
            variant: "",
            lod: 0,
            timed,
        })
    }

    /// Times and measures one configuration.
    fn measure_case(&mut self, case: &Case) -> Result<()> {
        let scene = case.scene;
        // The analytic image depends on all but the shading, tessellation
        // and methods.
        let placed: Vec<_> = scene
            .objects
            .iter()
            .map(|o| (o.material, o.transform))
            .collect();
        let key = format!(
            "{} {} {:?} {placed:?} {}x{} {:?}",
            case.name,
            scene.path.display(),
            scene.objects[0].model,
            scene.output.width,
            scene.output.height,
            scene.lights
        );
        if !self.references.contains_key(&key) {
            self.references
                .insert(key.clone(), analytic::render(case.exact)?);
        }
        let reference = &self.references[&key];
        let built;
        let meshes = match case.meshes {
            Some(m) => m,
            None => {
                built = mesh::build_all(scene)?;
                &built
            }
        };
        let (frames, gpu_ms, wall_ms, views_gpu_ms) = if case.timed {
            let b = bench::run(self.renderer, scene, meshes, self.frames, 2)?;
            // A reflector's views are drawn again for each frame that moves:
            // their GPU time (the median of three preparations, the first
            // one's compiling aside) is the frame's too.
            let views = if b.views_gpu_ms > 0.0 {
                let mut ms = Vec::new();
                for _ in 0..3 {
                    ms.push(self.renderer.prepare(scene, meshes)?.views_gpu_ms);
                }
                bench::Stats::of(&ms).median
            } else {
                0.0
            };
            (b.frames, b.gpu_ms.median, b.wall_ms.median, views)
        } else {
            (0, f64::NAN, f64::NAN, 0.0)
        };
        // The point records what its plan decided and the GPU drew.
        let plan = self.renderer.plan(scene, meshes)?;
        let optics: Vec<_> = plan.objects.iter().map(|o| o.optics).collect();
        let mapped = !plan.shadows.layers.is_empty();
        let shadowed = plan.lights.iter().any(|l| l.casts);
        let image = self.renderer.render_plan(plan, meshes, true)?;
        let m = compare::against(&image, reference, 2.0).0;
        // The measured object: the reflector where one is, else the first.
        let measured = optics.iter().position(Option::is_some).unwrap_or(0);
        let o = &scene.objects[measured];
        let segments = match o.mesh {
            // A ray-cast sphere has no tessellation.
            _ if o.surface == Surface::RayCast => 0,
            MeshSource::Sphere { segments } => segments,
            _ => 0,
        };
        let shading = match o.surface {
            Surface::RayCast => Surface::RayCast.name(),
            Surface::Mesh => o.shading.name(),
        };
        let shadow_method = match (shadowed, mapped) {
            (false, _) => "",
            (true, true) => "map",
            (true, false) => "ray-cast",
        };
        let method = optics.iter().flatten().next().copied();
        let cube_mapped = method == Some(crate::optics::Method::CubeMap);
        let (reflector_mean, reflector_over) = match method {
            Some(_) => reflector_error(&image, reference, measured),
            None => (f64::NAN, f64::NAN),
        };
        self.points.push(Point {
            sweep: case.sweep.into(),
            scene: case.name.into(),
            material: case.material.into(),
            shading: shading.into(),
            specular: o.model.name().into(),
            light: light_kind(scene).into(),
            lights: scene.lights.len(),
            specialized: scene.lighting.specialize,
            segments,
            subdivide: o.subdivide,
            lod: case.lod,
            shadow_method: shadow_method.into(),
            shadow_filter: if mapped {
                filter_name(scene.lighting.shadow_filter).into()
            } else {
                String::new()
            },
            shadow_map: if mapped { scene.lighting.shadow_map } else { 0 },
            reflection_method: method.map_or("", crate::optics::Method::name).into(),
            cube_map: if cube_mapped {
                scene.lighting.cube_map
            } else {
                0
            },
            distance: f64::NAN,
            variant: case.variant.into(),
            width: scene.output.width,
            height: scene.output.height,
            triangles: image.triangles,
            frames,
            gpu_ms,
            views_gpu_ms,
            wall_ms,
            mean_abs: m.mean_abs,
            p99: m.p99,
            max_abs: m.max_abs,
            flip_mean: m.flip_mean,
            pixels_compared: m.pixels_compared,
            reflector_mean,
            reflector_over,
            image: digest(&image.rgba),
            device: self.device.clone(),
        });
        Ok(())
    }

    /// The sphere and the plane, each method at each tessellation or
    /// subdivision, and the ray-cast sphere. Phong shading lights the plane
    /// exactly without subdivision, so it is measured at level 0 alone.
    fn method_sweeps(
        &mut self,
        segments: &[u32],
        levels: &[u32],
        step: &mut dyn FnMut(String),
    ) -> Result<()> {
        for shading in Shading::ALL {
            for model in [SpecularModel::BlinnPhong, SpecularModel::Phong] {
                for &s in segments {
                    let mut scene = parse("sphere", SPHERE);
                    scene.set_shading(shading);
                    scene.set_model(model);
                    scene.set_segments(s)?;
                    step(format!(
                        "sphere {} {} {s} segments",
                        shading.name(),
                        model.name()
                    ));
                    self.measure("tessellation", "sphere", "sharp highlight", &scene, true)?;
                }
                if shading == Shading::Phong {
                    let mut scene = parse("sphere", SPHERE);
                    scene.set_model(model);
                    scene.objects[0].surface = Surface::RayCast;
                    step(format!("sphere ray-cast {}", model.name()));
                    self.measure("tessellation", "sphere", "sharp highlight", &scene, true)?;
                }
                for &level in plane_levels(shading, levels) {
                    let mut scene = parse("plane", PLANE);
                    scene.set_shading(shading);
                    scene.set_model(model);
                    scene.objects[0].subdivide = level;
                    step(format!(
                        "plane {} {} subdivide {level}",
                        shading.name(),
                        model.name()
                    ));
                    self.measure("subdivision", "plane", "white plastic", &scene, true)?;
                }
            }
        }
        Ok(())
    }

    /// The pixels sweep: each shading and the ray-cast sphere at each size.
    fn pixels_sweep(&mut self, sizes: &[u32], step: &mut dyn FnMut(String)) -> Result<()> {
        for &size in sizes {
            for shading in Shading::ALL {
                let mut scene = parse("sphere", SPHERE);
                scene.set_shading(shading);
                scene.set_size(Some(size), Some(size))?;
                step(format!("sphere {} at {size}x{size}", shading.name()));
                self.measure("pixels", "sphere", "sharp highlight", &scene, true)?;
            }
            let mut scene = parse("sphere", SPHERE);
            scene.objects[0].surface = Surface::RayCast;
            scene.set_size(Some(size), Some(size))?;
            step(format!("sphere ray-cast at {size}x{size}"));
            self.measure("pixels", "sphere", "sharp highlight", &scene, true)?;
        }
        Ok(())
    }

    /// The reflection sweep: a chrome sphere (ray-cast or cube-mapped) and a
    /// mirror floor (ray-cast, planar or cube-mapped), each cube map at
    /// every size.
    fn reflection_sweep(&mut self, sizes: &[u32], step: &mut dyn FnMut(String)) -> Result<()> {
        use ReflectionMethod as M;
        // The chrome sphere floats half a radius above the floor; the gold
        // sphere stands behind the floor's centre, where its cube map is
        // taken from (standing on it, it would fill the map).
        let scenes = [
            (
                "chrome sphere",
                "chrome",
                "\"pearl\"",
                CHROME,
                "[0.0, 1.5, 0.0]",
                &[M::RayCast, M::CubeMap][..],
            ),
            (
                "mirror floor",
                "mirror",
                MIRROR_FLOOR,
                "\"gold\"",
                "[0.0, 1.0, -1.5]",
                &[M::RayCast, M::Planar, M::CubeMap][..],
            ),
        ];
        for (name, reflector, floor, sphere, centre, methods) in scenes {
            for &method in methods {
                let sizes = if method == M::CubeMap {
                    sizes
                } else {
                    &sizes[..1]
                };
                for &size in sizes {
                    let text = REFLECTING
                        .replace("FLOOR", floor)
                        .replace("SPHERE", sphere)
                        .replace("CENTRE", centre);
                    let mut scene = self.files.parse(&text);
                    scene.lighting.reflection_method = method;
                    scene.lighting.cube_map = size;
                    let what = match method {
                        M::CubeMap => format!("{} {size}", method.name()),
                        _ => method.name().to_string(),
                    };
                    step(format!("reflection: {name}, {what}"));
                    self.measure("reflections", name, reflector, &scene, true)?;
                }
            }
        }
        Ok(())
    }

    /// The parallax sweep: the chrome sphere's error with a neighbour at each
    /// distance, cube-mapped and ray-cast.
    fn parallax_sweep(&mut self, distances: &[f64], step: &mut dyn FnMut(String)) -> Result<()> {
        for &d in distances {
            for method in [ReflectionMethod::RayCast, ReflectionMethod::CubeMap] {
                let text = PARALLAX
                    .replace("CHROME", CHROME)
                    .replace("NEIGHBOUR_X", &format!("{:.4}", 0.8 * d))
                    .replace("NEIGHBOUR_Z", &format!("{:.4}", 0.6 * d));
                let mut scene = parse("parallax", &text);
                scene.lighting.reflection_method = method;
                scene.lighting.cube_map = PARALLAX_CUBE_MAP;
                step(format!("parallax: {d} apart, {}", method.name()));
                self.measure(
                    "parallax",
                    "chrome sphere and a neighbour",
                    "chrome",
                    &scene,
                    false,
                )?;
                if let Some(p) = self.points.last_mut() {
                    p.distance = d;
                }
            }
        }
        Ok(())
    }

    /// The lights sweep: Phong lit by 1 to 16 point lights, with and
    /// without specialised pipelines.
    fn lights_sweep(&mut self, counts: &[usize], step: &mut dyn FnMut(String)) -> Result<()> {
        for &n in counts {
            for specialize in [true, false] {
                let mut scene = parse("sphere", SPHERE);
                scene.set_shading(Shading::Phong);
                let light = scene.lights[0];
                scene.lights = (0..n)
                    .map(|k| {
                        let mut l = light;
                        let a = k as f64 / n as f64 * std::f64::consts::TAU;
                        l.kind = crate::light::LightKind::Point {
                            position: glam::DVec3::new(3.0 * a.cos(), 3.0 * a.sin(), 4.0),
                        };
                        l.diffuse = glam::DVec3::splat(1.0 / n as f64);
                        l.specular = l.diffuse;
                        l
                    })
                    .collect();
                scene.lighting.specialize = specialize;
                step(format!("sphere with {n} lights, specialised {specialize}"));
                self.measure("lights", "sphere", "sharp highlight", &scene, true)?;
            }
        }
        Ok(())
    }

    /// The shadow sweep: for each light kind, the sphere's shadow mapped
    /// (forced: auto would cast its exact rays) with each filter at each
    /// map size, and cast by rays, exact, as its own point.
    fn shadow_sweep(&mut self, sizes: &[u32], step: &mut dyn FnMut(String)) -> Result<()> {
        for (kind, keys) in SHADOW_LIGHTS {
            for filter in SHADOW_FILTERS {
                for &size in sizes {
                    let mut scene = parse("shadowed", &SHADOWED.replace("LIGHT", keys));
                    scene.lighting.shadow_method = ShadowMethod::Map;
                    scene.lighting.shadow_map = size;
                    scene.lighting.shadow_filter = filter;
                    step(format!(
                        "shadow: {kind} light, {} filter, {size} texels",
                        filter_name(filter)
                    ));
                    self.measure("shadows", "sphere on a plane", "ruby", &scene, true)?;
                }
            }
            let mut scene = parse("shadowed", &SHADOWED.replace("LIGHT", keys));
            scene.lighting.shadow_method = ShadowMethod::RayCast;
            step(format!("shadow: {kind} light, ray-cast"));
            self.measure("shadows", "sphere on a plane", "ruby", &scene, true)?;
        }
        Ok(())
    }

    /// The calibration of `quality = "auto"`'s error model: each material,
    /// in each shading at each tessellation and ray-cast, at 128 x 128.
    fn calibration_sweep(
        &mut self,
        materials: &[&material::TableEntry],
        segments: &[u32],
        step: &mut dyn FnMut(String),
    ) -> Result<()> {
        for entry in materials {
            for shading in Shading::ALL {
                for &s in segments {
                    let mut scene = parse("sphere", SPHERE);
                    scene.set_size(Some(128), Some(128))?;
                    scene.objects[0].material = entry.material();
                    scene.set_shading(shading);
                    scene.set_segments(s)?;
                    step(format!("calibration {} {} {s}", entry.name, shading.name()));
                    self.measure("calibration", "sphere", entry.name, &scene, false)?;
                }
            }
            let mut scene = parse("sphere", SPHERE);
            scene.set_size(Some(128), Some(128))?;
            scene.objects[0].material = entry.material();
            scene.objects[0].surface = Surface::RayCast;
            step(format!("calibration {} ray-cast", entry.name));
            self.measure("calibration", "sphere", entry.name, &scene, false)?;
        }
        Ok(())
    }
}

/// The subdivision levels the plane is measured at in `shading`.
fn plane_levels(shading: Shading, levels: &[u32]) -> &[u32] {
    if shading == Shading::Phong {
        &levels[..1]
    } else {
        levels
    }
}

fn filter_name(filter: ShadowFilter) -> &'static str {
    match filter {
        ShadowFilter::Pcf => "pcf",
        ShadowFilter::None => "none",
    }
}

/// The kind of `scene`'s lights (the first one's; every study scene's
/// lights are of one kind).
fn light_kind(scene: &Scene) -> &'static str {
    match scene.lights.first().map(|l| l.kind) {
        Some(crate::light::LightKind::Directional { .. }) => "directional",
        Some(crate::light::LightKind::Spot { .. }) => "spot",
        _ => "point",
    }
}

/// FNV-1a of `bytes`.
pub fn digest(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Over the pixels object `k` covers in `reference`: the mean |d| of
/// their channels, and the share beyond 4/255 in some channel.
fn reflector_error(image: &RenderedImage, reference: &Reference, k: usize) -> (f64, f64) {
    let (mut pixels, mut over, mut sum) = (0usize, 0usize, 0u64);
    for (i, &o) in reference.object.iter().enumerate() {
        if o == k as i32 {
            pixels += 1;
            let d = (0..3).map(|c| image.rgba[4 * i + c].abs_diff(reference.image.rgba[4 * i + c]));
            let d: Vec<u8> = d.collect();
            sum += d.iter().map(|&v| u64::from(v)).sum::<u64>();
            over += usize::from(d.iter().any(|&v| v > 4));
        }
    }
    let n = pixels.max(1) as f64;
    (sum as f64 / (3.0 * n), over as f64 / n)
}

/// Renders `scene` on the GPU and measures it against the analytic reference
/// (threshold 2/255 for `frac_over`); returns the metrics and the GPU image.
pub fn gpu_against_analytic(
    renderer: &mut Renderer,
    scene: &Scene,
) -> Result<(compare::Metrics, RenderedImage)> {
    let exact = analytic::render(scene)?;
    let gpu = renderer.render_with_depth(scene, &mesh::build_all(scene)?)?;
    Ok((compare::against(&gpu, &exact, 2.0).0, gpu))
}

/// The values each sweep runs, full or quick.
struct Plan {
    segments: &'static [u32],
    levels: &'static [u32],
    sizes: &'static [u32],
    light_counts: &'static [usize],
    materials: Vec<&'static material::TableEntry>,
    calibration_segments: &'static [u32],
}

impl Plan {
    fn new(quick: bool) -> Plan {
        if quick {
            Plan {
                segments: &[8, 32, 128],
                levels: &[0, 3],
                sizes: &[128, 256],
                light_counts: &[1, 4],
                materials: material::TABLE.iter().step_by(8).collect(),
                calibration_segments: &[8, 64],
            }
        } else {
            Plan {
                segments: &[8, 16, 32, 64, 128, 256],
                levels: &[0, 1, 2, 3, 4, 5, 6],
                sizes: &[128, 256, 512, 1024],
                light_counts: &[1, 2, 4, 8, 16],
                materials: material::TABLE.iter().collect(),
                calibration_segments: &CALIBRATION_SEGMENTS,
            }
        }
    }

    /// The points the study will measure: one progress step each.
    fn points(&self, quick: bool) -> usize {
        let models = 2;
        let shadings = Shading::ALL.len();
        let plane = self.levels.len() * (shadings - 1) + 1;
        models * (shadings * self.segments.len() + 1 + plane)
            + self.sizes.len() * (shadings + 1)
            + self.light_counts.len() * 2
            + SHADOW_LIGHTS.len() * (SHADOW_FILTERS.len() * shadow_sizes(quick).len() + 1)
            // The chrome sphere's ray-cast and cubes, the floor's ray-cast,
            // planar and cubes; parallax: two methods a distance.
            + 3 + 2 * cube_sizes(quick).len()
            + 2 * parallax_distances(quick).len()
            + meshes::points(quick)
            + self.materials.len() * (shadings * self.calibration_segments.len() + 1)
    }
}

/// Runs every sweep; `progress` is told each point's description and the
/// total, one call a point.
pub fn run(
    renderer: &mut Renderer,
    options: &Options,
    mut progress: impl FnMut(&str, usize),
) -> Result<Vec<Point>> {
    let plan = Plan::new(options.quick);
    let total = plan.points(options.quick);
    let device = renderer.device_info().name.clone();
    let mut study = Study {
        renderer,
        frames: options.frames,
        references: HashMap::new(),
        points: Vec::new(),
        files: Files::new()?,
        device,
    };
    let mut step = |what: String| progress(&what, total);
    study.method_sweeps(plan.segments, plan.levels, &mut step)?;
    study.pixels_sweep(plan.sizes, &mut step)?;
    study.lights_sweep(plan.light_counts, &mut step)?;
    study.shadow_sweep(shadow_sizes(options.quick), &mut step)?;
    study.reflection_sweep(cube_sizes(options.quick), &mut step)?;
    study.parallax_sweep(parallax_distances(options.quick), &mut step)?;
    study.mesh_sweeps(options.quick, &mut step)?;
    study.calibration_sweep(&plan.materials, plan.calibration_segments, &mut step)?;
    debug_assert_eq!(study.points.len(), total, "Plan::points counts every point");
    Ok(study.points)
}

/// The points on the Pareto front of (frame time, mean error): no other
/// point is both faster and more accurate. Sorted by time.
pub fn pareto(points: &[&Point]) -> Vec<usize> {
    pareto_by(points, &Point::frame_ms, &|p| p.mean_abs)
}

/// The Pareto front of (`time`, `error`), sorted by time; points without
/// a time are on none.
pub fn pareto_by(
    points: &[&Point],
    time: &dyn Fn(&Point) -> f64,
    error: &dyn Fn(&Point) -> f64,
) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len())
        .filter(|&i| time(points[i]).is_finite())
        .collect();
    idx.sort_by(|&a, &b| {
        time(points[a])
            .total_cmp(&time(points[b]))
            .then(error(points[a]).total_cmp(&error(points[b])))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if error(points[i]) < best {
            best = error(points[i]);
            front.push(i);
        }
    }
    front
}

pub fn output_dir(dir: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    Ok(dir.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(gpu_ms: f64, mean_abs: f64) -> Point {
        Point {
            gpu_ms,
            wall_ms: gpu_ms,
            mean_abs,
            ..Point::sample()
        }
    }

    #[test]
    fn pareto_front_by_hand() {
        let p = [
            point(1.0, 5.0),
            point(2.0, 6.0),
            point(3.0, 1.0),
            point(0.5, 9.0),
            point(4.0, 1.0),
            // Not timed: on no front.
            point(f64::NAN, 0.0),
        ];
        let refs: Vec<&Point> = p.iter().collect();
        // (0.5, 9) fastest; (1, 5) better; (2, 6) dominated; (3, 1) best error; (4, 1) dominated.
        assert_eq!(pareto(&refs), vec![3, 0, 2]);
    }

    /// A view's time counts in the frame's: a cube map's 2 ms frame with
    /// 3 ms of views is slower than a 4 ms ray-cast frame.
    #[test]
    fn the_front_counts_the_views() {
        let cube = Point {
            views_gpu_ms: 3.0,
            ..point(2.0, 1.0)
        };
        let rays = point(4.0, 0.0);
        assert_eq!(pareto(&[&cube, &rays]), vec![1]);
    }

    #[test]
    fn digests_tell_images_apart() {
        assert_eq!(digest(b""), 0xcbf2_9ce4_8422_2325);
        assert_ne!(digest(&[1, 2, 3]), digest(&[1, 2, 4]));
    }

    /// The plan's count is the points `run` measures: the quick plan by
    /// hand.
    #[test]
    fn the_quick_plan_counts_its_points() {
        let plan = Plan::new(true);
        // Methods: 2 models x (3 shadings x 3 segments + ray-cast + plane
        // levels: 2 shadings x 2 + Phong's 1) = 2 x 15; pixels 2 x 4;
        // lights 2 x 2; shadows 3 x (2 x 2 + 1); reflections 3 + 2 x 2;
        // parallax 2 x 2; meshes; calibration 3 x (3 x 2 + 1).
        let by_hand = 30 + 8 + 4 + 15 + 7 + 4 + meshes::points(true) + 21;
        assert_eq!(plan.points(true), by_hand);
    }
}
