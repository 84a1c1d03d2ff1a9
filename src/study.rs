//! The speed/accuracy study: each method (flat, Gouraud, Phong shading;
//! Phong and Blinn-Phong specular; sphere tessellation and plane subdivision)
//! timed on the GPU (median of N frames) and measured against the analytic
//! reference, on a sphere with a small sharp highlight and on a large flat
//! polygon under a close light; plus scaling sweeps over pixels and lights
//! (with and without specialised pipelines), and the calibration of the
//! `quality = "auto"` error model over the lecture's 24 materials.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::quality::CALIBRATION_SEGMENTS;
use crate::reference::{analytic, compare, Reference};
use crate::rendered::RenderedImage;
use crate::renderer::Renderer;
use crate::scene::{MeshSource, Scene, Shading, SpecularModel, Surface};
use crate::{bench, material, mesh};

pub mod meshes;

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
pub const SHADOWED: &str = "[output]\nwidth = 256\nheight = 256\n\
    [camera]\neye = [0.0, 6.0, 8.0]\ntarget = [0.0, 0.0, 0.0]\n\
    [[light]]\nLIGHT\nshadow = true\n\
    [[object]]\nmesh = \"plane\"\nscale = [4.0, 1.0, 4.0]\n\
    [[object]]\nmesh = \"sphere\"\nsurface = \"ray-cast\"\ntranslate = [0.0, 1.0, 0.0]\nmaterial = \"ruby\"\n";

/// The reflection sweep's scene (`scenes/mirror.toml`'s, 256 x 192): a
/// sphere of material `SPHERE` between a ruby and an emerald sphere over a
/// floor of material `FLOOR`, under a shadow-casting point light.
pub const REFLECTING: &str = "[output]\nwidth = 256\nheight = 192\nbackground = [0.25, 0.35, 0.55]\n\
    [camera]\neye = [0.0, 2.2, 6.5]\ntarget = [0.0, 0.6, 0.0]\nfov_y = 40.0\n\
    [environment]\ncolor = [0.25, 0.35, 0.55]\n\
    [[light]]\ntype = \"point\"\nposition = [3.0, 5.0, 4.0]\nshadow = true\n\
    [[object]]\nmesh = \"plane\"\nscale = [5.0, 1.0, 5.0]\nmaterial = FLOOR\n\
    [[object]]\nsurface = \"ray-cast\"\ntranslate = [0.0, 1.0, 0.0]\nmaterial = SPHERE\n\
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
        &[64, 256]
    } else {
        &[32, 64, 128, 256, 512, 1024]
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

const SHADOW_FILTERS: [crate::scene::schema::ShadowFilter; 2] = [
    crate::scene::schema::ShadowFilter::Pcf,
    crate::scene::schema::ShadowFilter::None,
];

/// The shadow sweep's map sizes, texels a side.
fn shadow_sizes(quick: bool) -> &'static [u32] {
    if quick {
        &[256, 1024]
    } else {
        &[256, 512, 1024, 2048, 4096, 8192]
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// tessellation | subdivision | pixels | lights | calibration | shadows
    /// (where `shading` is the light's kind and `model` the shadow filter)
    pub sweep: String,
    pub scene: String,
    pub material: String,
    pub shading: String,
    pub model: String,
    pub segments: u32,
    pub subdivide: u32,
    pub lights: usize,
    pub specialized: bool,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    pub gpu_ms: f64,
    pub wall_ms: f64,
    pub mean_abs: f64,
    pub p99: f64,
    pub max_abs: f64,
    pub flip_mean: f64,
    pub pixels_compared: usize,
    /// Texels a side of the shadow maps (the shadow sweep; 0 elsewhere).
    pub shadow_map: u32,
    /// Texels a side of each cube-map face (cube-mapped points of the
    /// reflection and parallax sweeps; 0 elsewhere).
    pub cube_map: u32,
    /// The parallax sweep's distance from the mirror's centre to its
    /// neighbour's (NaN elsewhere).
    pub distance: f64,
    /// The share of the reflector's pixels beyond 4/255 of the analytic
    /// reference (the reflection and parallax sweeps; NaN elsewhere).
    pub reflector_over: f64,
    /// The mesh file's level of detail, as a divisor of its triangles (1:
    /// the full mesh; the mesh sweeps; 0 elsewhere).
    pub lod: u32,
    /// What the mesh-effects sweep changed from the scene as written
    /// (`meshes::VARIANTS`; empty elsewhere).
    pub variant: String,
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

impl Point {
    /// A point of no sweep, 1 ms and error 0, for tests to change.
    #[cfg(test)]
    pub(crate) fn sample() -> Point {
        Point {
            sweep: String::new(),
            scene: String::new(),
            material: String::new(),
            shading: String::new(),
            model: String::new(),
            segments: 0,
            subdivide: 0,
            lights: 1,
            specialized: true,
            width: 1,
            height: 1,
            triangles: 0,
            gpu_ms: 1.0,
            wall_ms: 1.0,
            mean_abs: 0.0,
            p99: 0.0,
            max_abs: 0.0,
            flip_mean: 0.0,
            pixels_compared: 1,
            shadow_map: 0,
            cube_map: 0,
            distance: f64::NAN,
            reflector_over: f64::NAN,
            lod: 0,
            variant: String::new(),
        }
    }

    /// "Phong shading, Blinn-Phong": one series in the charts.
    pub fn method(&self) -> String {
        format!("{} / {}", self.shading, self.model)
    }
}

pub struct Options {
    /// Frames timed per point (after 2 warm-up frames).
    pub frames: usize,
    /// Fewer points (for tests).
    pub quick: bool,
}

fn parse(name: &str, text: &str) -> Scene {
    Scene::parse(Path::new(name), text).expect("the study's scenes are valid")
}

struct Study<'a> {
    renderer: &'a mut Renderer,
    frames: usize,
    references: HashMap<String, Reference>,
    points: Vec<Point>,
    /// The shadow sweep's light (an index into `SHADOW_LIGHTS`).
    shadow_light: usize,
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
        let Case {
            sweep,
            name,
            material: material_name,
            scene,
            ..
        } = *case;
        let o = &scene.objects[0];
        // The analytic image depends on all but the shading, tessellation
        // and methods.
        let placed: Vec<_> = scene
            .objects
            .iter()
            .map(|o| (o.material, o.transform))
            .collect();
        let key = format!(
            "{name} {:?} {placed:?} {}x{} {:?}",
            o.model, scene.output.width, scene.output.height, scene.lights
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
        let (gpu_ms, wall_ms) = if case.timed {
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
            (b.gpu_ms.median + views, b.wall_ms.median)
        } else {
            (f64::NAN, f64::NAN)
        };
        let image = self.renderer.render_with_depth(scene, meshes)?;
        let m = compare::against(&image, reference, 2.0).0;
        let (segments, subdivide) = match o.mesh {
            // A ray-cast sphere has no tessellation.
            _ if o.surface == Surface::RayCast => (0, 0),
            MeshSource::Sphere { segments } => (segments, o.subdivide),
            _ => (0, o.subdivide),
        };
        let optics = sweep == "reflections" || sweep == "parallax";
        let (shading, model) = if optics {
            let method = crate::optics::methods(scene)
                .into_iter()
                .flatten()
                .next()
                .map_or("none", crate::optics::Method::name);
            (method.to_string(), name.to_string())
        } else if sweep == "shadows" {
            // A series per light kind and filter.
            let (kind, _) = SHADOW_LIGHTS[self.shadow_light];
            let filter = match scene.lighting.shadow_filter {
                crate::scene::schema::ShadowFilter::Pcf => "pcf",
                crate::scene::schema::ShadowFilter::None => "none",
            };
            (kind.to_string(), filter.to_string())
        } else {
            let shading = match o.surface {
                Surface::RayCast => Surface::RayCast.name().into(),
                Surface::Mesh => o.shading.name().into(),
            };
            (shading, o.model.name().into())
        };
        self.points.push(Point {
            sweep: sweep.into(),
            scene: name.into(),
            material: material_name.into(),
            shading,
            model,
            segments,
            subdivide,
            lights: scene.lights.len(),
            specialized: scene.lighting.specialize,
            width: scene.output.width,
            height: scene.output.height,
            triangles: image.triangles,
            gpu_ms,
            wall_ms,
            mean_abs: m.mean_abs,
            p99: m.p99,
            max_abs: m.max_abs,
            flip_mean: m.flip_mean,
            pixels_compared: m.pixels_compared,
            shadow_map: if scene.lights.iter().any(|l| l.shadow) {
                scene.lighting.shadow_map
            } else {
                0
            },
            cube_map: if optics && cube_mapped(scene) {
                scene.lighting.cube_map
            } else {
                0
            },
            distance: f64::NAN,
            lod: case.lod,
            variant: case.variant.into(),
            reflector_over: if optics {
                reflector_over(&image, reference, scene)
            } else {
                f64::NAN
            },
        });
        Ok(())
    }

    /// The reflection sweep: a chrome sphere (ray-cast or cube-mapped) and a
    /// mirror floor (ray-cast, planar or cube-mapped), each cube map at
    /// every size.
    fn reflection_sweep(&mut self, sizes: &[u32], step: &mut dyn FnMut(String)) -> Result<()> {
        use crate::scene::schema::ReflectionMethod as M;
        let scenes = [
            (
                "chrome sphere",
                "chrome",
                "\"pearl\"",
                CHROME,
                &[M::RayCast, M::CubeMap][..],
            ),
            (
                "mirror floor",
                "mirror",
                MIRROR_FLOOR,
                "\"gold\"",
                &[M::RayCast, M::Planar, M::CubeMap][..],
            ),
        ];
        for (name, reflector, floor, sphere, methods) in scenes {
            for &method in methods {
                let sizes = if method == M::CubeMap {
                    sizes
                } else {
                    &sizes[..1]
                };
                for &size in sizes {
                    let text = REFLECTING.replace("FLOOR", floor).replace("SPHERE", sphere);
                    let mut scene = parse("reflecting", &text);
                    scene.lighting.reflection_method = method;
                    scene.lighting.cube_map = size;
                    step(format!("reflection {name} {} {size}", method.name()));
                    self.measure("reflections", name, reflector, &scene, true)?;
                }
            }
        }
        Ok(())
    }

    /// The parallax sweep: the chrome sphere's error with a neighbour at each
    /// distance, cube-mapped (256 texels) and ray-cast.
    fn parallax_sweep(&mut self, distances: &[f64], step: &mut dyn FnMut(String)) -> Result<()> {
        use crate::scene::schema::ReflectionMethod as M;
        for &d in distances {
            for method in [M::RayCast, M::CubeMap] {
                let text = PARALLAX
                    .replace("CHROME", CHROME)
                    .replace("NEIGHBOUR_X", &format!("{:.4}", 0.8 * d))
                    .replace("NEIGHBOUR_Z", &format!("{:.4}", 0.6 * d));
                let mut scene = parse("parallax", &text);
                scene.lighting.reflection_method = method;
                step(format!("parallax {d} {}", method.name()));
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

    /// The shadow sweep: each light kind, filter and map size.
    fn shadow_sweep(&mut self, sizes: &[u32], step: &mut dyn FnMut(String)) -> Result<()> {
        for (k, (kind, keys)) in SHADOW_LIGHTS.iter().enumerate() {
            self.shadow_light = k;
            for filter in SHADOW_FILTERS {
                for &size in sizes {
                    let mut scene = parse("shadowed", &SHADOWED.replace("LIGHT", keys));
                    scene.lighting.shadow_map = size;
                    scene.lighting.shadow_filter = filter;
                    step(format!("shadow {kind} {filter:?} {size}"));
                    self.measure("shadows", "sphere on a plane", "ruby", &scene, true)?;
                }
            }
        }
        Ok(())
    }
}

/// Whether `scene`'s reflectors are cube-mapped.
fn cube_mapped(scene: &Scene) -> bool {
    crate::optics::methods(scene).contains(&Some(crate::optics::Method::CubeMap))
}

/// The share of the first reflecting object's pixels (in `reference`)
/// where `image` is beyond 4/255 in a channel.
fn reflector_over(image: &RenderedImage, reference: &Reference, scene: &Scene) -> f64 {
    let Some(k) = scene.objects.iter().position(crate::scene::Object::optical) else {
        return f64::NAN;
    };
    let (mut pixels, mut over) = (0usize, 0usize);
    for (i, &o) in reference.object.iter().enumerate() {
        if o == k as i32 {
            pixels += 1;
            let beyond =
                (0..3).any(|c| image.rgba[4 * i + c].abs_diff(reference.image.rgba[4 * i + c]) > 4);
            over += usize::from(beyond);
        }
    }
    over as f64 / pixels.max(1) as f64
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

/// Runs every sweep; `progress` is told each point's description and the total.
pub fn run(
    renderer: &mut Renderer,
    options: &Options,
    mut progress: impl FnMut(&str, usize),
) -> Result<Vec<Point>> {
    let segments: &[u32] = if options.quick {
        &[8, 32, 128]
    } else {
        &[8, 16, 32, 64, 128, 256]
    };
    let levels: &[u32] = if options.quick {
        &[0, 3]
    } else {
        &[0, 1, 2, 3, 4, 5, 6]
    };
    let sizes: &[u32] = if options.quick {
        &[128, 256]
    } else {
        &[128, 256, 512, 1024]
    };
    let light_counts: &[usize] = if options.quick {
        &[1, 4]
    } else {
        &[1, 2, 4, 8, 16]
    };
    let materials: Vec<&material::TableEntry> = if options.quick {
        material::TABLE.iter().step_by(8).collect()
    } else {
        material::TABLE.iter().collect()
    };
    let calibration_segments: &[u32] = if options.quick {
        &[8, 64]
    } else {
        &CALIBRATION_SEGMENTS
    };
    let models = [SpecularModel::BlinnPhong, SpecularModel::Phong];
    let total = SHADOW_LIGHTS.len() * SHADOW_FILTERS.len() * shadow_sizes(options.quick).len()
        + Shading::ALL.len() * models.len() * (segments.len() + levels.len())
        + sizes.len() * Shading::ALL.len()
        + light_counts.len() * 2
        + materials.len() * Shading::ALL.len() * calibration_segments.len()
        // The ray-cast sphere: per model, per size, per material.
        + models.len() + sizes.len() + materials.len()
        // Reflections: the chrome sphere's 1 + cubes, the floor's 2 + cubes;
        // parallax: two methods a distance.
        + 3 + 2 * cube_sizes(options.quick).len() + 2 * parallax_distances(options.quick).len()
        + meshes::steps(options.quick);
    let mut study = Study {
        renderer,
        frames: options.frames,
        references: HashMap::new(),
        points: Vec::new(),
        shadow_light: 0,
    };
    let mut step = |what: String| progress(&what, total);

    for shading in Shading::ALL {
        for model in models {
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
                study.measure("tessellation", "sphere", "sharp highlight", &scene, true)?;
            }
            if shading == Shading::Phong {
                let mut scene = parse("sphere", SPHERE);
                scene.set_model(model);
                scene.objects[0].surface = Surface::RayCast;
                step(format!("sphere ray-cast {}", model.name()));
                study.measure("tessellation", "sphere", "sharp highlight", &scene, true)?;
            }
            for &level in levels {
                let mut scene = parse("plane", PLANE);
                scene.set_shading(shading);
                scene.set_model(model);
                scene.objects[0].subdivide = level;
                step(format!(
                    "plane {} {} subdivide {level}",
                    shading.name(),
                    model.name()
                ));
                study.measure("subdivision", "plane", "white plastic", &scene, true)?;
            }
        }
    }
    for &size in sizes {
        for shading in Shading::ALL {
            let mut scene = parse("sphere", SPHERE);
            scene.set_shading(shading);
            scene.set_size(Some(size), Some(size))?;
            step(format!("sphere {} at {size}x{size}", shading.name()));
            study.measure("pixels", "sphere", "sharp highlight", &scene, true)?;
        }
        let mut scene = parse("sphere", SPHERE);
        scene.objects[0].surface = Surface::RayCast;
        scene.set_size(Some(size), Some(size))?;
        step(format!("sphere ray-cast at {size}x{size}"));
        study.measure("pixels", "sphere", "sharp highlight", &scene, true)?;
    }
    study.lights_sweep(light_counts, &mut step)?;
    study.shadow_sweep(shadow_sizes(options.quick), &mut step)?;
    study.reflection_sweep(cube_sizes(options.quick), &mut step)?;
    study.parallax_sweep(parallax_distances(options.quick), &mut step)?;
    study.mesh_sweeps(options.quick, &mut step)?;
    for entry in &materials {
        for shading in Shading::ALL {
            for &s in calibration_segments {
                let mut scene = parse("sphere", SPHERE);
                scene.set_size(Some(128), Some(128))?;
                scene.objects[0].material = entry.material();
                scene.set_shading(shading);
                scene.set_segments(s)?;
                step(format!("calibration {} {} {s}", entry.name, shading.name()));
                study.measure("calibration", "sphere", entry.name, &scene, false)?;
            }
        }
        let mut scene = parse("sphere", SPHERE);
        scene.set_size(Some(128), Some(128))?;
        scene.objects[0].material = entry.material();
        scene.objects[0].surface = Surface::RayCast;
        step(format!("calibration {} ray-cast", entry.name));
        study.measure("calibration", "sphere", entry.name, &scene, false)?;
    }
    Ok(study.points)
}

/// Writes the points as CSV, one row each.
/// Writes every point as a row. A time not measured (the calibration sweep
/// renders for error only; a device without timestamps has no GPU time) is
/// an empty cell, never "NaN".
pub fn write_csv(points: &[Point], path: &Path) -> Result<()> {
    let ms = |v: f64| {
        if v.is_finite() {
            format!("{v:.4}")
        } else {
            String::new()
        }
    };
    let mut out = String::from(
        "sweep,scene,material,shading,model,segments,subdivide,lights,specialized,width,height,triangles,gpu_ms,wall_ms,mean_abs,p99,max_abs,flip_mean,pixels_compared,shadow_map,cube_map,distance,reflector_over,lod,variant\n",
    );
    for p in points {
        out += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.4},{},{},{:.5},{},{},{},{},{},{},{}\n",
            p.sweep,
            p.scene,
            p.material,
            p.shading,
            p.model,
            p.segments,
            p.subdivide,
            p.lights,
            p.specialized,
            p.width,
            p.height,
            p.triangles,
            ms(p.gpu_ms),
            ms(p.wall_ms),
            p.mean_abs,
            p.p99,
            p.max_abs,
            p.flip_mean,
            p.pixels_compared,
            p.shadow_map,
            p.cube_map,
            ms(p.distance),
            ms(p.reflector_over),
            p.lod,
            p.variant
        );
    }
    crate::output::write_atomically(path, out.as_bytes())
}

/// The points on the Pareto front of (time, error): no other point is both
/// faster and more accurate. Sorted by time.
pub fn pareto(points: &[&Point]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len()).collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .gpu_ms
            .total_cmp(&points[b].gpu_ms)
            .then(points[a].mean_abs.total_cmp(&points[b].mean_abs))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if points[i].mean_abs < best {
            best = points[i].mean_abs;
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
        ];
        let refs: Vec<&Point> = p.iter().collect();
        // (0.5, 9) fastest; (1, 5) better; (2, 6) dominated; (3, 1) best error; (4, 1) dominated.
        assert_eq!(pareto(&refs), vec![3, 0, 2]);
    }
}
