//! The frames of issue 13, with OBJ spheres as a user brings them: 24 UV
//! spheres on a 6x4 grid at 1024x1024, orthographic, one point light,
//! Blinn-Phong, each sphere an OBJ file with its own normals whose seam and
//! pole vertices are duplicated (closed only by position). Times the scene
//! as written (`cull = "auto"`, the default, and vertex-cache order)
//! against the same culled but in the order as built, and against
//! `cull = "none"` in the order as built (the defaults before), interleaved, median of FRAMES
//! (default 20) after 3 warm-up frames, GPU timestamps and wall time.
//!
//! The floor is the same frame with every draw one constant colour, unlit
//! (`bench --floor`): what these triangles cost before any lighting.
//!
//! `cargo bench --bench obj_grid` (FRAMES=N to change the count).

#[path = "frames.rs"]
mod frames;

use std::path::Path;

use shadelab::scene::Cull;
use shadelab::{bench, mesh, Renderer, RendererOptions, Scene};

use shadelab::study::meshes::grid_positions;

/// Issue 13's frame at 1024x1024 (the study's `mesh-effects` scene).
fn grid_text(obj: &str, shading: &str) -> String {
    shadelab::study::meshes::grid(obj, shading, 1024)
}

fn grid_scene(dir: &Path, obj: &str, shading: &str) -> Scene {
    Scene::parse(&dir.join("grid.toml"), &grid_text(obj, shading)).expect("the grid scene")
}

/// The same frame for the wgpu peer (`peers/wgpu-grid`), which has no scene
/// parser: the camera, light and materials as the scene above resolves them
/// (the default eye at z = 5, near 0.1, far 100, global ambient 0.2).
fn peer_frame(dir: &Path, obj: &str, shading: &str) -> String {
    let scene = grid_scene(dir, obj, shading);
    let objects: Vec<String> = grid_positions()
        .map(|(x, y, e)| {
            format!(
                "{{\"translate\": [{x}, {y}, 0.0], \"ambient\": {:?}, \"diffuse\": {:?}, \"specular\": {:?}, \"exponent\": {}}}",
                e.ambient, e.diffuse, e.specular, e.exponent()
            )
        })
        .collect();
    let c = &scene.camera;
    format!(
        "{{\"mesh\": {:?}, \"width\": 1024, \"height\": 1024, \"shading\": \"{shading}\", \
         \"view_height\": 12.4, \"eye\": {:?}, \"near\": {}, \"far\": {}, \
         \"light_position\": [4.0, 6.0, 10.0], \"global_ambient\": {:?},\n\"objects\": [\n{}\n]}}\n",
        dir.join(obj).display().to_string(),
        c.eye.to_array(),
        c.near,
        c.far,
        scene.lighting.global_ambient.to_array(),
        objects.join(",\n")
    )
}

/// Issue 13's three frames: (mesh file, shading).
const GRID_FRAMES: [(&str, &str); 3] = [
    ("uv64.obj", "gouraud"),
    ("uv64.obj", "phong"),
    ("uv256.obj", "gouraud"),
];

fn main() {
    shadelab::keep_large_allocations();
    let frames = frames::from_env();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("obj-grid");
    std::fs::create_dir_all(&dir).unwrap();
    for segments in [64, 256] {
        std::fs::write(
            dir.join(format!("uv{segments}.obj")),
            mesh::exported_uv_sphere(segments),
        )
        .unwrap();
    }
    // WRITE_FRAMES=DIR: write the three frames as scene files and as the wgpu
    // peer's frame descriptions, for scripts/peer-bench, and stop.
    if let Some(out) = std::env::var_os("WRITE_FRAMES") {
        let out = Path::new(&out);
        std::fs::create_dir_all(out).unwrap();
        for segments in [64, 256] {
            let name = format!("uv{segments}.obj");
            std::fs::copy(dir.join(&name), out.join(&name)).unwrap();
        }
        for (obj, shading) in GRID_FRAMES {
            let stem = format!("{}-{shading}", obj.trim_end_matches(".obj"));
            std::fs::write(out.join(format!("{stem}.toml")), grid_text(obj, shading)).unwrap();
            let frame = peer_frame(&std::fs::canonicalize(out).unwrap(), obj, shading);
            std::fs::write(out.join(format!("{stem}.json")), frame).unwrap();
        }
        // The 65k frame with `quality = "auto"`, to time against the peer's
        // full mesh.
        let auto = grid_text("uv256.obj", "gouraud").replace(
            "model = \"blinn-phong\"\n",
            "model = \"blinn-phong\"\nquality = \"auto\"\n",
        );
        std::fs::write(out.join("uv256-auto.toml"), auto).unwrap();
        println!("wrote the frames to {}", out.display());
        return;
    }
    // Each frame is drawn many times: the driver's resolve (shadelab::ResolveMethod).
    let options = RendererOptions {
        resolve: shadelab::ResolveMethod::Attachment,
        ..RendererOptions::default()
    };
    let mut renderer = Renderer::new(&options).expect("a Vulkan device");
    let device = renderer.device_info().name.clone();
    println!("{device}, {frames} frames each, interleaved (median ms)");
    println!(
        "now: cull auto, back faces and coverless triangles left out on the host, vertex-cache order, \
         the light as constants; \
         GPU-culled: the same, every triangle sent and back faces culled by the GPU only; \
         before: no culling, order as built, the light read from the uniform buffer"
    );
    println!(
        "{:<28} {:>8} {:>8} {:>10} {:>10} {:>13} {:>10} {:>11} {:>8} {:>7} {:>10}",
        "frame",
        "now gpu",
        "now wall",
        "GPU-culled",
        "unordered",
        "uniform light",
        "before gpu",
        "before wall",
        "speed-up",
        "floor",
        "over floor"
    );
    for (obj, shading) in GRID_FRAMES {
        let auto = grid_scene(&dir, obj, shading);
        let mut floor = auto.clone();
        floor.lighting.floor = true;
        let mut gpu_culled = auto.clone();
        gpu_culled.lighting.cull_on_host = false;
        let mut uniform_light = auto.clone();
        uniform_light.lighting.constant_lights = false;
        let mut none = uniform_light.clone();
        for o in &mut none.objects {
            o.cull = Cull::None;
        }
        let auto_meshes = mesh::build_all(&auto).unwrap();
        let unordered = mesh::build_all_as(&auto, mesh::Order::AsBuilt).unwrap();
        let none_meshes = mesh::build_all_as(&none, mesh::Order::AsBuilt).unwrap();
        assert!(
            auto_meshes.iter().all(|m| m.closed),
            "the UV sphere welds closed"
        );
        let both = bench::interleaved(
            &mut renderer,
            &[
                (&auto, &auto_meshes[..]),
                (&auto, &unordered[..]),
                (&uniform_light, &auto_meshes[..]),
                (&none, &none_meshes[..]),
                (&floor, &auto_meshes[..]),
                (&gpu_culled, &auto_meshes[..]),
            ],
            frames,
            3,
        )
        .unwrap();
        let triangles = auto_meshes[0].triangle_count();
        println!(
            "{:<28} {:>8.2} {:>8.2} {:>10.2} {:>10.2} {:>13.2} {:>10.2} {:>11.2} {:>7.2}x {:>7.2} {:>9.2}x",
            format!("{triangles} triangles, {shading}"),
            both[0].gpu_ms.median,
            both[0].wall_ms.median,
            both[5].wall_ms.median,
            both[1].wall_ms.median,
            both[2].wall_ms.median,
            both[3].gpu_ms.median,
            both[3].wall_ms.median,
            both[3].wall_ms.median / both[0].wall_ms.median,
            both[4].wall_ms.median,
            both[0].wall_ms.median / both[4].wall_ms.median
        );
    }
}
