//! `shadelab bench`, `shadelab study` and `quality = "auto"` end to end.
//! These check shapes and accuracy, never speed: speed is for benchmarks.

mod common;

use std::path::Path;

use shadelab::scene::Shading;
use shadelab::Scene;

use common::shadelab_gpu as shadelab;

#[test]
fn bench_prints_the_documented_json() {
    let Some(o) = shadelab(&[
        "bench",
        "scenes/flat-gouraud-phong.toml",
        "--frames",
        "3",
        "--warmup",
        "1",
        "--json",
        "--width",
        "90",
        "--height",
        "30",
    ]) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Off a terminal, the phases are logged one line each on stderr.
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("step 3/3: time 3 frame(s) each"),
        "{stderr}"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["gpu_ms", "wall_ms"] {
        for stat in ["median", "min", "max"] {
            assert!(
                v[key][stat].as_f64().is_some_and(|x| x >= 0.0),
                "{key}.{stat} in {v}"
            );
        }
        assert!(v[key]["min"].as_f64() <= v[key]["median"].as_f64());
    }
    assert_eq!(v["frames"], 3);
    assert_eq!(v["pixels"], 90 * 30);
    assert_eq!(
        v["triangles"],
        3 * (2 * 16 * 7),
        "three 16-segment spheres (flat's own vertices, same triangles)"
    );
    // Culled spheres under a fixed camera: the host leaves their back faces
    // (and any triangle that covers no pixel centre) out.
    let sent = v["triangles_sent"].as_u64().unwrap();
    assert!(sent > 0 && sent < 3 * (2 * 16 * 7), "{sent} sent");
    let both = shadelab(&[
        "bench",
        "scenes/ambient-only.toml",
        "--frames",
        "2",
        "--against-general",
        "--json",
        "--width",
        "32",
        "--height",
        "16",
    ])
    .unwrap();
    assert!(both.status.success());
    let v: serde_json::Value = serde_json::from_slice(&both.stdout).unwrap();
    assert!(v["speedup"].as_f64().is_some() && v["general"]["gpu_ms"]["median"].is_number());
}

#[test]
fn study_writes_its_csv_and_charts() {
    let dir = common::temp_dir("study");
    let Some(o) = shadelab(&[
        "study",
        "--quick",
        "--frames",
        "1",
        "-o",
        dir.to_str().unwrap(),
    ]) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Off a terminal, one line a point.
    assert!(String::from_utf8_lossy(&o.stderr).contains("step 1/"));
    let csv = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("sweep,scene,material,shading,model,segments,subdivide,lights"));
    for sweep in [
        "tessellation",
        "subdivision",
        "pixels",
        "lights",
        "calibration",
        "mesh-lod",
        "mesh-effects",
    ] {
        assert!(csv.lines().any(|l| l.starts_with(sweep)), "no {sweep} rows");
    }
    mesh_sweeps_hold(&csv);
    // Times not measured (the calibration rows) are empty, never NaN.
    assert!(!csv.contains("NaN"), "{csv}");
    assert!(csv
        .lines()
        .filter(|l| l.starts_with("calibration"))
        .all(|l| l.contains(",,")));
    for chart in [
        "error_vs_time_sphere.png",
        "error_vs_time_plane.png",
        "scaling_triangles.png",
        "scaling_pixels.png",
        "scaling_lights.png",
        "error_vs_time_mesh_lod.png",
    ] {
        let img = image::open(dir.join(chart)).unwrap_or_else(|e| panic!("{chart}: {e}"));
        assert_eq!((img.width(), img.height()), (960, 640));
    }
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("Pareto front"), "{stdout}");
}

/// The mesh sweeps' rows say what they measured: the full OBJ sphere lit
/// per fragment is within 1/255 (P99) of the exact sphere and a coarser
/// level has fewer triangles; every effect undone but the floor draws the
/// very image the frame as written does (the same error to the last digit),
/// and the floor (one constant colour) does not.
fn mesh_sweeps_hold(csv: &str) {
    type Row<'a> = std::collections::HashMap<&'a str, &'a str>;
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Row> = lines
        .map(|l| header.iter().copied().zip(l.split(',')).collect())
        .collect();
    let of = |sweep: &str| -> Vec<&Row> { rows.iter().filter(|r| r["sweep"] == sweep).collect() };
    let phong_lod = |lod: &str| -> &Row {
        of("mesh-lod")
            .into_iter()
            .find(|r| r["shading"] == "phong" && r["lod"] == lod)
            .unwrap_or_else(|| panic!("no Phong row at lod {lod}"))
    };
    let (full, coarse) = (phong_lod("1"), phong_lod("16"));
    assert!(full["p99"].parse::<f64>().unwrap() <= 1.0, "{full:?}");
    let triangles = |r: &Row| r["triangles"].parse::<usize>().unwrap();
    assert!(
        triangles(coarse) * 8 < triangles(full),
        "{coarse:?} {full:?}"
    );
    let error = |r: &Row| [r["mean_abs"], r["p99"], r["max_abs"]].map(str::to_owned);
    let effects = of("mesh-effects");
    let written = effects
        .iter()
        .find(|r| r["variant"] == "as written")
        .unwrap();
    let variants: Vec<&str> = effects.iter().map(|r| r["variant"]).collect();
    assert_eq!(variants, shadelab::study::meshes::VARIANTS);
    for r in &effects {
        if r["variant"] == "floor" {
            assert_ne!(error(r), error(written), "{r:?}");
        } else {
            assert_eq!(error(r), error(written), "{r:?}");
        }
    }
}

/// The performance bar's scene with `--tolerance 1/255`: P99 within one
/// level of the analytic spheres, with far fewer triangles than brute
/// tessellation, which is also less accurate.
#[test]
fn auto_quality_meets_its_tolerance_with_less_than_brute_tessellation() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    let measure = |r: &mut shadelab::Renderer, s: &Scene| {
        let (metrics, gpu) = shadelab::study::gpu_against_analytic(r, s).unwrap();
        (metrics, gpu.triangles)
    };
    let mut auto = Scene::load(Path::new("scenes/materials-grid.toml")).unwrap();
    auto.set_size(Some(512), Some(512)).unwrap();
    let mut brute = auto.clone();
    auto.set_auto_quality(1.0 / 255.0).unwrap();
    for c in &shadelab::quality::resolve(&mut auto).unwrap() {
        eprintln!("{c}");
    }
    let (a, a_tris) = measure(&mut r, &auto);
    brute.set_shading(Shading::Gouraud);
    brute.set_segments(256).unwrap();
    let (b, b_tris) = measure(&mut r, &brute);
    eprintln!(
        "auto:  {a_tris} triangles, {a}\nbrute: {b_tris} triangles (Gouraud, 256 segments), {b}"
    );
    assert!(a.p99 <= 1.0, "auto misses its tolerance: {a}");
    assert!(
        a_tris * 10 < b_tris && a.p99 <= b.p99,
        "auto should beat brute tessellation on both axes"
    );
}

/// `bench --floor` times the scene, the same triangles in one constant
/// colour, and the empty frame, under validation; the floor draws the same
/// triangles and costs no more than the lit scene, give or take noise.
#[test]
fn bench_floor_times_the_scene_against_its_constant_color_frame() {
    let Some(o) = shadelab(&[
        "bench",
        "scenes/materials-grid.toml",
        "--floor",
        "--frames",
        "3",
        "--warmup",
        "1",
        "--json",
        "--width",
        "128",
        "--height",
        "128",
        "--validation",
    ]) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["scene_frame"]["triangles"],
        v["constant_color"]["triangles"]
    );
    // The floor draws the very triangles the scene does.
    assert_eq!(
        v["scene_frame"]["triangles_sent"],
        v["constant_color"]["triangles_sent"]
    );
    assert_eq!(v["empty"]["triangles"], 0);
    for key in ["over_constant_color_gpu", "over_constant_color_wall"] {
        assert!(v[key].as_f64().is_some_and(|r| r > 0.0), "{key} in {v}");
    }
}
