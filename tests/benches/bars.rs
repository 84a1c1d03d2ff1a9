//! The performance bars of the speed/accuracy issue, side by side in one run:
//! the 24-sphere 6x4 grid at 1024x1024 (examples/materials-grid-square.toml: an
//! orthographic camera, one point light, the lecture's materials) as
//! - 64-segment spheres (3968 triangles each), Gouraud;
//! - the same, Phong;
//! - 256-segment spheres (65024 triangles each), Gouraud;
//! - built-in spheres with quality = "auto" at the default tolerance.
//!
//! Each is shown with its P99 error against the analytic reference. Frames
//! are interleaved so machine noise falls on all alike. Run with
//! `cargo bench --bench bars` (FRAMES=N to change the count).

#[path = "frames.rs"]
mod frames;

use std::path::Path;

use shadelab::scene::Shading;
use shadelab::{bench, mesh, Renderer, RendererOptions, Scene};

fn main() {
    shadelab::keep_large_allocations();
    let frames = frames::from_env();
    let base =
        Scene::load(Path::new("examples/materials-grid-square.toml")).expect("the bundled scene");
    let variant = |shading: Option<Shading>, segments: Option<u32>, auto: bool| {
        let mut s = base.clone();
        if let Some(sh) = shading {
            s.set_shading(sh);
        }
        if let Some(n) = segments {
            s.set_segments(n).unwrap();
        }
        if auto {
            s.set_auto_quality(shadelab::quality::DEFAULT_TOLERANCE)
                .unwrap();
            shadelab::quality::resolve(&mut s).unwrap();
        }
        s
    };
    let cases = [
        (
            "64 segments, Gouraud",
            variant(Some(Shading::Gouraud), Some(64), false),
            10.0,
        ),
        (
            "64 segments, Phong",
            variant(Some(Shading::Phong), Some(64), false),
            20.0,
        ),
        (
            "256 segments, Gouraud",
            variant(Some(Shading::Gouraud), Some(256), false),
            90.0,
        ),
        ("quality = auto, 1/255", variant(None, None, true), 15.0),
    ];
    let meshes: Vec<_> = cases
        .iter()
        .map(|(_, s, _)| mesh::build_all(s).unwrap())
        .collect();
    // Each frame is drawn many times: the driver's resolve (shadelab::ResolveMethod).
    let options = RendererOptions {
        resolve: shadelab::ResolveMethod::Attachment,
        ..RendererOptions::default()
    };
    let mut renderer = Renderer::new(&options).expect("a Vulkan device");
    let pairs: Vec<(&Scene, &[mesh::Mesh])> = cases
        .iter()
        .zip(&meshes)
        .map(|((_, s, _), m)| (s, &m[..]))
        .collect();
    let results = bench::interleaved(&mut renderer, &pairs, frames, 3).unwrap();
    println!(
        "{} frames each, interleaved, 1024x1024, on {}",
        frames,
        renderer.device_info().name
    );
    println!(
        "{:<24} {:>10} {:>10} {:>10} {:>10} {:>8} {:>6}",
        "case", "triangles", "gpu ms", "wall ms", "bar ms", "P99", "met"
    );
    for ((name, scene, bar), b) in cases.iter().zip(&results) {
        let (metrics, _) = shadelab::study::gpu_against_analytic(&mut renderer, scene).unwrap();
        let met = b.gpu_ms.median <= *bar && (!name.starts_with("quality") || metrics.p99 <= 1.0);
        println!(
            "{name:<24} {:>10} {:>10.2} {:>10.2} {:>10.1} {:>8} {:>6}",
            b.triangles,
            b.gpu_ms.median,
            b.wall_ms.median,
            bar,
            metrics.p99,
            if met { "yes" } else { "no" }
        );
    }
}
