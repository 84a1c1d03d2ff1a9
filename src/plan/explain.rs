//! `--explain`: a frame plan as a reader takes it, one block per object and
//! light, then the passes and the memory; `--explain --json` gives the same
//! values as JSON. Both are made from the `Explained` value, so the text
//! and the JSON cannot say different things, and both from the plan the
//! GPU side executes.

use std::fmt;

use serde::Serialize;

use super::{Caster, FramePlan, Memory, Pass};
use crate::light::LightKind;
use crate::mesh::Mesh;
use crate::scene::schema::ShadowMethod;
use crate::scene::Interpolation;

/// A frame plan, explained.
#[derive(Debug, Clone, Serialize)]
pub struct Explained {
    /// The format drawn to, and whether the host quantises it.
    pub target: &'static str,
    pub quantized_on_host: bool,
    pub objects: Vec<ObjectBlock>,
    pub lights: Vec<LightBlock>,
    pub passes: Vec<Pass>,
    pub memory: Memory,
}

/// How one object is drawn.
#[derive(Debug, Clone, Serialize)]
pub struct ObjectBlock {
    /// 1-based, as errors number objects.
    pub object: usize,
    pub mesh: String,
    pub triangles: usize,
    pub surface: &'static str,
    pub shading: &'static str,
    pub interpolation: &'static str,
    pub specular: &'static str,
    /// The scene's lights it is lit by, 1-based.
    pub lights: Vec<usize>,
    pub pipeline: &'static str,
    pub cull: String,
    /// What the host leaves out of its triangles for this camera.
    pub left_out_on_host: Vec<&'static str>,
    pub casts_shadow: String,
    pub receives_shadows: bool,
    pub reflection: Option<String>,
    /// Its texture maps (diffuse, specular, emission) and their samplers,
    /// as the GPU is given them.
    pub textures: Vec<String>,
    /// Its vertex colours replace its ambient and diffuse.
    pub vertex_colors: bool,
    pub visible: bool,
}

/// How one light's shadows are found.
#[derive(Debug, Clone, Serialize)]
pub struct LightBlock {
    pub light: usize,
    pub kind: &'static str,
    pub shadows: Option<LightShadows>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LightShadows {
    /// `[lighting] shadow_method` as asked.
    pub method: &'static str,
    pub ray_tests_compiled_in: u32,
    pub ray_tests_from_uniforms: u32,
    pub map_layers: u32,
    /// Texels a side (none without layers).
    pub map_size: Option<u32>,
    /// Sized by measuring when prepared (`quality = "auto"`).
    pub map_size_fitted: bool,
    pub filter: &'static str,
}

pub(super) fn explain(plan: &FramePlan, meshes: &[Mesh]) -> Explained {
    let scene = &plan.scene;
    let objects = plan
        .objects
        .iter()
        .zip(&scene.objects)
        .zip(meshes)
        .enumerate()
        .map(|(i, ((p, o), mesh))| ObjectBlock {
            object: i + 1,
            mesh: o.mesh.describe(),
            triangles: mesh.triangle_count(),
            surface: p.surface.name(),
            shading: p.shading.name(),
            interpolation: match p.interpolation {
                Interpolation::Perspective => "perspective",
                Interpolation::Screen => "screen",
            },
            specular: p.model.name(),
            lights: p.lights.clone().map(|l| l + 1).collect(),
            pipeline: match (p.specialized, p.constant_light) {
                (false, _) => "general: lights read from uniforms",
                (true, false) => "specialized: its lights' count and kinds compiled in",
                (true, true) => "specialized: its one light's values compiled in",
            },
            cull: match (p.cull_back, p.cull_auto) {
                (true, Some(_)) => {
                    "back faces, by the GPU (auto: closed and wound outward once welded)".into()
                }
                (false, Some(_)) => "none (auto: open, or not wound consistently outward)".into(),
                (true, None) => "back faces, by the GPU".into(),
                (false, None) => "none".into(),
            },
            left_out_on_host: p.left_out.map_or_else(Vec::new, |l| {
                let mut v = Vec::new();
                if l.back_faces {
                    v.push("back faces");
                }
                if l.coverless.is_some() {
                    v.push("triangles that cover no pixel centre");
                }
                v
            }),
            casts_shadow: caster(p.caster),
            receives_shadows: p.receives_shadows,
            reflection: p
                .optics
                .map(|m| format!("{} ({})", m.name(), crate::optics::why(scene, m))),
            textures: p
                .textures
                .iter()
                .zip(["diffuse", "specular", "emission"])
                .filter_map(|(t, kind)| Some((kind, (*t)?)))
                .map(|(kind, t)| {
                let t = &plan.textures[t as usize];
                let s = &t.sampler;
                format!(
                    "{kind} {} ({} x {}, {} mip level(s); wrap {} x {}, mag {}, min {}, between levels {})",
                    t.source,
                    t.image.width,
                    t.image.height,
                    crate::texture::level_sizes(t.image.width, t.image.height, s.mip.is_some()).count(),
                    s.wrap[0].name(),
                    s.wrap[1].name(),
                    s.mag.name(),
                    s.min.name(),
                    s.mip.map_or("none", |m| m.name()),
                )
            })
            .collect(),
            vertex_colors: p.vertex_colors,
            visible: p.visible,
        })
        .collect();
    let lights = plan
        .lights
        .iter()
        .zip(&scene.lights)
        .enumerate()
        .map(|(i, (p, l))| LightBlock {
            light: i + 1,
            kind: match l.kind {
                LightKind::Directional { .. } => "directional",
                LightKind::Point { .. } => "point",
                LightKind::Spot { .. } => "spot",
            },
            shadows: p.casts.then(|| LightShadows {
                method: match scene.lighting.shadow_method {
                    ShadowMethod::Auto => "auto",
                    ShadowMethod::Map => "map",
                    ShadowMethod::RayCast => "ray-cast",
                },
                ray_tests_compiled_in: p.compiled_rays,
                ray_tests_from_uniforms: p.read_rays,
                map_layers: p.layers.1,
                map_size: (p.layers.1 > 0).then_some(plan.shadows.size),
                map_size_fitted: p.layers.1 > 0 && (plan.fit_shadow_map || plan.shadow_map_fitted),
                filter: if super::pcf(scene) { "pcf" } else { "none" },
            }),
        })
        .collect();
    Explained {
        target: plan.target.name(),
        quantized_on_host: !plan.on_device,
        objects,
        lights,
        passes: plan.passes.clone(),
        memory: plan.memory,
    }
}

fn caster(c: Caster) -> String {
    let layers = |mask: u128| match mask.count_ones() {
        1 => "1 layer".to_string(),
        n => format!("{n} layers"),
    };
    match c {
        Caster::None => "no".into(),
        Caster::Ray => "by shadow rays against its exact shape".into(),
        Caster::Map { layers: m } => format!("into the shadow maps ({} that see it)", layers(m)),
        Caster::MappedSphere { layers: m } => format!(
            "into the shadow maps as a 256-segment sphere ({} that see it)",
            layers(m)
        ),
    }
}

fn mib(bytes: u64) -> String {
    format!("{:.1} MiB", bytes as f64 / f64::from(1 << 20))
}

impl fmt::Display for Explained {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for o in &self.objects {
            writeln!(
                f,
                "object {} ({}, {} triangles)",
                o.object, o.mesh, o.triangles
            )?;
            if !o.visible {
                writeln!(f, "  unseen: it only casts shadows")?;
            }
            let lights = match (o.lights.first(), o.lights.last()) {
                (Some(a), Some(b)) if a == b => format!("light {a}"),
                (Some(a), Some(b)) => format!("lights {a}-{b}"),
                _ => "no lights".into(),
            };
            writeln!(
                f,
                "  surface {}, shading {}, {} interpolation, specular {}, {lights}",
                o.surface, o.shading, o.interpolation, o.specular
            )?;
            writeln!(f, "  pipeline: {}", o.pipeline)?;
            writeln!(f, "  culling: {}", o.cull)?;
            if !o.left_out_on_host.is_empty() {
                writeln!(
                    f,
                    "  left out on the host: {}",
                    o.left_out_on_host.join(", ")
                )?;
            }
            let receives = if o.receives_shadows {
                "receives them"
            } else {
                "receives none"
            };
            writeln!(f, "  shadow: casts {}; {receives}", o.casts_shadow)?;
            if let Some(r) = &o.reflection {
                writeln!(f, "  reflection: {r}")?;
            }
            for t in &o.textures {
                writeln!(f, "  texture: {t}")?;
            }
            if o.vertex_colors {
                writeln!(f, "  vertex colours: replace the ambient and diffuse")?;
            }
        }
        for l in &self.lights {
            match &l.shadows {
                None => writeln!(f, "light {} ({}): casts no shadows", l.light, l.kind)?,
                Some(s) => {
                    let maps = match s.map_size {
                        None => "no maps".to_string(),
                        Some(size) if s.map_size_fitted => format!(
                            "{} map layer(s) of {size} texels, filter {}, sized by quality = \
                             \"auto\" (the smallest whose measured error is within the tolerance)",
                            s.map_layers, s.filter
                        ),
                        Some(size) => format!(
                            "{} map layer(s) of {size} texels, filter {}",
                            s.map_layers, s.filter
                        ),
                    };
                    writeln!(
                        f,
                        "light {} ({}): shadows by method {}: {} ray test(s) compiled in, {} read \
                         from uniforms, {maps}",
                        l.light,
                        l.kind,
                        s.method,
                        s.ray_tests_compiled_in,
                        s.ray_tests_from_uniforms
                    )?;
                }
            }
        }
        let passes: Vec<String> = self.passes.iter().map(pass).collect();
        writeln!(f, "passes: {}", passes.join("; then "))?;
        let m = &self.memory;
        let host = if self.quantized_on_host {
            ", quantised on the host"
        } else {
            ""
        };
        writeln!(f, "target: {}{host}", self.target)?;
        write!(
            f,
            "device memory: {} geometry, {} images, {} reflection views, {} shadow maps; budget {}",
            mib(m.geometry),
            mib(m.images),
            mib(m.views),
            mib(m.shadow_maps),
            mib(m.budget)
        )
    }
}

fn pass(p: &Pass) -> String {
    match *p {
        Pass::ReflectionViews { cube_faces, planar } => {
            format!("reflection views ({cube_faces} cube face(s), {planar} planar view(s))")
        }
        Pass::ShadowMaps { layers, size } => {
            format!("shadow maps ({layers} layer(s) of {size} x {size})")
        }
        Pass::Scene { draws, samples } => {
            format!("the scene ({draws} draw(s), {samples} sample(s) a pixel)")
        }
        Pass::Backdrop => "the environment laid in behind (host)".into(),
        Pass::Quantize { dither: true } => "quantised with dither (host)".into(),
        Pass::Quantize { dither: false } => "quantised (host)".into(),
    }
}
