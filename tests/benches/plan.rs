//! Benchmark of the frame plan (`shadelab::plan`), with no device
//! (`Limits::lavapipe()`): a scene of N objects (spheres, cubes and tori
//! in a grid, under two lights, one casting shadows into maps) planned
//! from scratch, and the same plan moved to a new camera (`move_to`, what
//! a turntable, `--watch` or a live window does each frame). Prints the
//! medians of interleaved runs and the ratios the frame plan promises:
//! a new camera against a first plan, and 4,000 objects against 2,000 and
//! 8,000 against 4,000 (linear: about 2; the meshes' vertices, read once
//! or twice each, outgrow the caches between 2,000 and 4,000 here). Run
//! with `cargo bench --bench plan`.

use std::path::Path;
use std::time::Instant;

use shadelab::plan::{self, Limits};
use shadelab::{mesh, Scene};

const ROUNDS: usize = 9;

/// A grid of `n` objects, a third each of spheres, cubes and tori.
fn grid(n: usize) -> String {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut text = String::from(
        "[output]\nwidth = 640\nheight = 480\n[camera]\nfit = true\neye = [0, 30, 60]\n\
         [[light]]\ntype = \"directional\"\nto_light = [1, 2, 1]\nshadow = true\n\
         [[light]]\ntype = \"point\"\nposition = [0, 20, 0]\n",
    );
    for k in 0..n {
        let (x, z) = ((k % side) as f64 * 2.5, (k / side) as f64 * 2.5);
        let mesh = ["sphere", "cube", "torus"][k % 3];
        text += &format!(
            "[[object]]\nmesh = \"{mesh}\"\nsegments = 16\ntranslate = [{x}, 0, {z}]\nmaterial = \"gold\"\n"
        );
    }
    text
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

fn main() {
    let limits = Limits::lavapipe();
    let sizes = [1000usize, 2000, 4000, 8000];
    let scenes: Vec<(Scene, Vec<mesh::Mesh>)> = sizes
        .iter()
        .map(|&n| {
            let mut s = Scene::parse(Path::new("grid.toml"), &grid(n)).unwrap();
            shadelab::quality::resolve(&mut s).unwrap();
            let meshes = mesh::build_all(&s).unwrap();
            (s, meshes)
        })
        .collect();
    let (mut first, mut moved) = (vec![Vec::new(); 4], vec![Vec::new(); 4]);
    // Round by round, every size and both kinds, so a noisy machine slows
    // them alike.
    for round in 0..=ROUNDS {
        for (k, (s, meshes)) in scenes.iter().enumerate() {
            let t = Instant::now();
            let mut p = plan::plan_views(s, meshes, &limits).unwrap();
            let planned = ms(t);
            let mut camera = s.camera;
            camera.turn(10.0 * round as f64 + 5.0);
            let t = Instant::now();
            let checked = p.check_camera(&camera, "the turned camera").unwrap();
            p.move_to(&checked).unwrap();
            let replanned = ms(t);
            std::hint::black_box(&p);
            if round > 0 {
                first[k].push(planned);
                moved[k].push(replanned);
            }
        }
    }
    println!("frame plans, {ROUNDS} interleaved rounds (median ms)");
    for (k, n) in sizes.iter().enumerate() {
        println!(
            "{n:5} objects: first plan {:8.2}  new camera {:7.3}  new camera / first plan {:.3}",
            median(first[k].clone()),
            median(moved[k].clone()),
            median(moved[k].clone()) / median(first[k].clone())
        );
    }
    for k in [2, 3] {
        println!(
            "{} objects / {}: first plan {:.2}x, new camera {:.2}x",
            sizes[k],
            sizes[k - 1],
            median(first[k].clone()) / median(first[k - 1].clone()),
            median(moved[k].clone()) / median(moved[k - 1].clone())
        );
    }
}
