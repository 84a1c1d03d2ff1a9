//! Benchmark of the references: a 512x512 one-sphere scene (64 segments, the
//! lecture's ruby under one point light) in each shading mode through the
//! f64 CPU reference, and through the analytic reference. Prints the median,
//! min and max of several runs. Run with `cargo bench --bench reference`.

use std::path::Path;
use std::time::Instant;

use shadelab::reference::{analytic, raster};
use shadelab::scene::Shading;
use shadelab::{mesh, Scene};

const RUNS: usize = 7;

fn time(mut f: impl FnMut()) -> (f64, f64, f64) {
    f(); // warm-up
    let mut ms: Vec<f64> = (0..RUNS)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    (ms[RUNS / 2], ms[0], ms[RUNS - 1])
}

fn main() {
    let text = "[output]\nwidth = 512\nheight = 512\n[camera]\nprojection = \"orthographic\"\nheight = 2.4\n\
                [[light]]\ntype = \"point\"\nposition = [2.0, 3.0, 4.0]\n\
                [[object]]\nsegments = 64\nmaterial = \"ruby\"\n";
    let mut scene = Scene::parse(Path::new("bench.toml"), text).unwrap();
    println!("reference renders of a 512x512 one-sphere scene, {RUNS} runs each (ms)");
    for shading in Shading::ALL {
        scene.set_shading(shading);
        let meshes = mesh::build_all(&scene).unwrap();
        let (median, min, max) = time(|| {
            std::hint::black_box(raster::render(&scene, &meshes));
        });
        println!(
            "cpu reference, {:<8} median {median:8.1}  min {min:8.1}  max {max:8.1}",
            shading.name()
        );
    }
    let (median, min, max) = time(|| {
        std::hint::black_box(analytic::render(&scene).unwrap());
    });
    println!("analytic reference         median {median:8.1}  min {min:8.1}  max {max:8.1}");
}
