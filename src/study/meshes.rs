//! The mesh sweeps: what "model no more than a scene needs" does to a mesh
//! file a user brings, measured like every other method.
//!
//! - `mesh-lod`: a 65,024-triangle OBJ UV sphere (the study's sharp
//!   highlight, 256x256) at each level of detail `quality = "auto"` chooses
//!   from (meshoptimizer's simplifier, 1/1 ... 1/128 of the triangles), in
//!   each shading, timed and measured against the exact sphere.
//! - `mesh-effects`: the material grid's frames (24 OBJ UV spheres on a 6x4 grid, one
//!   point light, Blinn-Phong) as written, and with each measure that makes
//!   them cheap undone in turn (`VARIANTS`), plus their cost floor; every
//!   variant but the floor draws the same image.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{Case, Study, SPHERE};
use crate::bench;
use crate::error::{Error, Result};
use crate::material::TableEntry;
use crate::mesh::{self, Order};
use crate::scene::{Cull, Scene, Shading};

/// The effects sweep's variants: the scene as written, each measure undone
/// in turn, and the floor (every draw one constant colour, unlit).
pub const VARIANTS: [&str; 7] = [
    "as written",
    "coverless triangles sent",
    "culled by the GPU only",
    "no culling",
    "order as built",
    "light from the buffer",
    "floor",
];

/// The LOD sweep's levels, as divisors of the full mesh's triangles.
fn lod_divisors(quick: bool) -> &'static [u32] {
    if quick {
        &[1, 16]
    } else {
        &[1, 2, 4, 8, 16, 32, 64, 128]
    }
}

/// The effects sweep's frames: (UV sphere segments, shading, image size).
fn effect_frames(quick: bool) -> &'static [(u32, Shading, u32)] {
    if quick {
        &[(64, Shading::Gouraud, 256)]
    } else {
        &[
            (64, Shading::Gouraud, 1024),
            (64, Shading::Phong, 1024),
            (256, Shading::Gouraud, 1024),
        ]
    }
}

/// The points of the mesh sweeps.
pub fn points(quick: bool) -> usize {
    (lod_divisors(quick).len() * Shading::ALL.len()) + effect_frames(quick).len() * VARIANTS.len()
}

/// The grid's sphere centres (x, y), in the material table's order.
pub fn grid_positions() -> impl Iterator<Item = (f64, f64, &'static TableEntry)> {
    crate::material::TABLE.iter().enumerate().map(|(k, entry)| {
        let (col, row) = (k % 6, k / 6);
        (-5.0 + 2.0 * col as f64, 3.0 - 2.0 * row as f64, entry)
    })
}

/// The material grid's frame as a scene: the 24 materials, each a sphere drawn from
/// `mesh` (a mesh file, or "sphere" for the built-in one), `size` pixels
/// square, orthographic, one point light, Blinn-Phong.
pub fn grid(mesh: &str, shading: &str, size: u32) -> String {
    let mut text = format!(
        "[output]\nwidth = {size}\nheight = {size}\n\
         [camera]\nprojection = \"orthographic\"\nheight = 12.4\n\
         [lighting]\nshading = \"{shading}\"\nmodel = \"blinn-phong\"\n\
         [[light]]\ntype = \"point\"\nposition = [4.0, 6.0, 10.0]\n"
    );
    for (x, y, entry) in grid_positions() {
        // Writing to a String cannot fail.
        let _ = writeln!(
            text,
            "[[object]]\nmesh = \"{mesh}\"\ntranslate = [{x}, {y}, 0.0]\nmaterial = \"{}\"",
            entry.name
        );
    }
    text
}

/// A folder of its own for the files the sweeps' scenes read (the mesh
/// sweeps' OBJ spheres, the reflection sweep's sky), removed when dropped.
pub(super) struct Files(PathBuf);

/// `scenes/sky.png`: the reflection sweep's environment.
const SKY: &[u8] = include_bytes!("../../scenes/sky.png");

impl Files {
    pub(super) fn new() -> Result<Files> {
        // A folder of its own, made new (never one planted before), and
        // each file written through an exclusive temporary file.
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let dir =
            std::env::temp_dir().join(format!("shadelab-study-{}-{nanos:09}", std::process::id()));
        std::fs::create_dir(&dir).map_err(|e| Error::Usage(format!("{}: {e}", dir.display())))?;
        let made = Files(dir);
        let write = |path: PathBuf, bytes: &[u8]| crate::output::write_atomically(&path, bytes);
        for segments in [64, 256] {
            write(
                made.obj(segments),
                mesh::exported_uv_sphere(segments).as_bytes(),
            )?;
        }
        write(made.0.join("sky.png"), SKY)?;
        Ok(made)
    }

    fn obj(&self, segments: u32) -> PathBuf {
        self.0.join(format!("uv{segments}.obj"))
    }

    /// A scene of the study's, its relative paths read from this folder.
    pub(super) fn parse(&self, text: &str) -> Scene {
        Scene::parse(&self.0.join("scene.toml"), text).expect("the study's scenes are valid")
    }
}

impl Drop for Files {
    fn drop(&mut self) {
        // A folder left in the temporary directory is harmless.
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn name(path: &Path) -> String {
    path.file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

impl Study<'_> {
    /// Both mesh sweeps.
    pub(super) fn mesh_sweeps(&mut self, quick: bool, step: &mut dyn FnMut(String)) -> Result<()> {
        self.lod_sweep(quick, step)?;
        self.effects_sweep(quick, step)
    }

    /// The OBJ sphere at each level of detail, in each shading.
    fn lod_sweep(&mut self, quick: bool, step: &mut dyn FnMut(String)) -> Result<()> {
        let dir = &self.files;
        let text = SPHERE.replace(
            "segments = 64",
            &format!("mesh = \"{}\"", name(&dir.obj(256))),
        );
        let exact = dir.parse(SPHERE);
        let written = dir.parse(&text);
        let full = mesh::build(&written.objects[0])?.triangle_count();
        for shading in Shading::ALL {
            for &d in lod_divisors(quick) {
                let mut scene = written.clone();
                scene.set_shading(shading);
                scene.objects[0].simplify = (d > 1).then(|| full / d as usize);
                step(format!("mesh LOD 1/{d} {}", shading.name()));
                self.measure_case(&Case {
                    sweep: "mesh-lod",
                    name: "OBJ sphere",
                    material: "sharp highlight",
                    scene: &scene,
                    exact: &exact,
                    meshes: None,
                    variant: "",
                    lod: d,
                    timed: true,
                })?;
            }
        }
        Ok(())
    }

    /// The material grid's frames with each measure undone in turn, the variants of
    /// a frame timed interleaved (frame by frame in turn), as they are
    /// compared with each other.
    fn effects_sweep(&mut self, quick: bool, step: &mut dyn FnMut(String)) -> Result<()> {
        for &(segments, shading, size) in effect_frames(quick) {
            let frame = format!("uv{segments} {} {size}x{size}", shading.name());
            let dir = &self.files;
            let written = dir.parse(&grid(&name(&dir.obj(segments)), shading.name(), size));
            let exact = dir.parse(&grid("sphere", shading.name(), size));
            let variants: Vec<(Scene, Order)> = VARIANTS
                .iter()
                .map(|&variant| undone(&written, variant))
                .collect();
            let meshes = variants
                .iter()
                .map(|(scene, order)| mesh::build_all_as(scene, *order))
                .collect::<Result<Vec<_>>>()?;
            let timed: Vec<(&Scene, &[mesh::Mesh])> = variants
                .iter()
                .zip(&meshes)
                .map(|((scene, _), m)| (scene, m.as_slice()))
                .collect();
            step(format!(
                "mesh effects: {frame}, the {} variants timed interleaved",
                VARIANTS.len()
            ));
            // Three times the frames: these ratios are the point of the sweep.
            let benches = bench::interleaved(self.renderer, &timed, 3 * self.frames, 2)?;
            let measured = VARIANTS.iter().zip(&variants).zip(&meshes).zip(benches);
            for (k, (((variant, (scene, _)), meshes), b)) in measured.enumerate() {
                if k > 0 {
                    step(format!("mesh effects: {frame}, {variant}"));
                }
                self.measure_case(&Case {
                    sweep: "mesh-effects",
                    name: &format!("grid of uv{segments} OBJ spheres"),
                    material: "the 24 materials",
                    scene,
                    exact: &exact,
                    meshes: Some(meshes),
                    variant,
                    lod: 1,
                    timed: false,
                })?;
                if let Some(p) = self.points.last_mut() {
                    p.frames = b.frames;
                    p.gpu_ms = b.gpu_ms.median;
                    p.wall_ms = b.wall_ms.median;
                }
            }
        }
        Ok(())
    }
}

/// `written` with one measure undone (`VARIANTS`), and the order to build
/// its meshes in.
fn undone(written: &Scene, variant: &str) -> (Scene, Order) {
    let mut scene = written.clone();
    let mut order = Order::VertexCache;
    match variant {
        // Triangles that cover no pixel centre sent to the GPU; then every
        // triangle sent, back faces culled by the GPU.
        "coverless triangles sent" => scene.lighting.coverless_on_host = false,
        "culled by the GPU only" => scene.lighting.cull_on_host = false,
        // No back faces culled (triangles that cover no centre are still
        // left out).
        "no culling" => {
            for o in &mut scene.objects {
                o.cull = Cull::None;
            }
        }
        "order as built" => order = Order::AsBuilt,
        "light from the buffer" => scene.lighting.constant_lights = false,
        "floor" => scene.lighting.floor = true,
        _ => {}
    }
    (scene, order)
}
