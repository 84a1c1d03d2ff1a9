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
    assert!(stderr.contains("step 3/3: time 3 frames each"), "{stderr}");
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

/// The quick study under validation: its CSV (one meaning a column, the
/// count printed the count written, the wall time never under the GPU's),
/// every sweep a real trade-off (`study::check`, and the shadow maps'
/// error falling with their size), the charts, and the report page, which
/// a real browser loads with every image decoded.
#[test]
fn study_writes_its_csv_charts_and_report() {
    let dir = common::temp_dir("study");
    let Some(o) = shadelab(&[
        "study",
        "--quick",
        "--frames",
        "1",
        "--validation",
        "-o",
        dir.to_str().unwrap(),
    ]) else {
        return;
    };
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let csv = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(header, shadelab::study::csv::COLUMNS.join(","));
    let points = shadelab::study::csv::parse(&csv).unwrap();
    // Off a terminal, one line a point; the count printed is the count
    // written.
    let n = points.len();
    assert!(stderr.contains(&format!("step {n}/{n}:")), "{stderr}");
    assert!(!stderr.contains(&format!("step {}/", n + 1)), "{stderr}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.starts_with(&format!("{n} points on ")), "{stdout}");
    for sweep in [
        "tessellation",
        "subdivision",
        "pixels",
        "lights",
        "shadows",
        "reflections",
        "parallax",
        "calibration",
        "mesh-lod",
        "mesh-effects",
    ] {
        assert!(points.iter().any(|p| p.sweep == sweep), "no {sweep} rows");
    }
    assert_eq!(
        shadelab::study::check::degenerate(&points),
        Vec::<String>::new()
    );
    for p in points.iter().filter(|p| p.frames > 0) {
        assert!(p.wall_ms >= p.gpu_ms, "wall under GPU time: {p:?}");
    }
    shadows_fall_with_map_size(&points);
    mesh_sweeps_hold(&csv);
    // Times not measured (the calibration rows) are empty, never NaN.
    assert!(!csv.contains("NaN"), "{csv}");
    assert!(points
        .iter()
        .filter(|p| p.sweep == "calibration")
        .all(|p| p.frames == 0 && p.gpu_ms.is_nan()));
    // Every chart the study may write, written: the quick study has every sweep.
    for chart in shadelab::chart::FILES {
        let img = image::open(dir.join(chart)).unwrap_or_else(|e| panic!("{chart}: {e}"));
        assert_eq!((img.width(), img.height()), shadelab::chart::SIZE);
    }
    report_opens_in_a_browser(&dir);
}

/// Every map series' error falls from its smallest map to its largest,
/// and the ray-cast shadow is exact.
fn shadows_fall_with_map_size(points: &[shadelab::study::Point]) {
    let shadows: Vec<_> = points.iter().filter(|p| p.sweep == "shadows").collect();
    for p in &shadows {
        if p.shadow_method == "ray-cast" {
            assert!(p.exact(), "{p:?}");
            continue;
        }
        let series: Vec<_> = shadows
            .iter()
            .filter(|q| q.series() == p.series())
            .collect();
        let smallest = series.iter().min_by_key(|q| q.shadow_map).unwrap();
        let largest = series.iter().max_by_key(|q| q.shadow_map).unwrap();
        assert!(
            largest.mean_abs < smallest.mean_abs,
            "{}: {} at {} against {} at {}",
            p.series(),
            largest.mean_abs,
            largest.shadow_map,
            smallest.mean_abs,
            smallest.shadow_map
        );
    }
}

/// `index.html` in headless Chromium: every image it names decodes (a
/// probe page beside it loads each and lists its size), and its screenshot
/// is not blank. Without Chromium the check is skipped, unless the tests
/// require everything `.ci/install-deps` installs (SHADELAB_REQUIRE_GPU=1).
fn report_opens_in_a_browser(dir: &Path) {
    let page = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(page.contains("href=\"study.csv\""));
    assert!(!page.contains("<script"), "the report needs no script");
    let images: Vec<&str> = page
        .split("<img src=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .collect();
    assert_eq!(images.len(), 10, "{images:?}");
    let Some(chromium) = common::browser() else {
        return;
    };
    let probe = format!(
        "<!DOCTYPE html><html><body><pre id=\"out\"></pre><script>\n\
         const names = {images:?};\n\
         let done = 0; const out = [];\n\
         for (const n of names) {{ const i = new Image();\n\
           i.onload = () => {{ out.push(n + ' ' + i.naturalWidth + 'x' + i.naturalHeight); finish(); }};\n\
           i.onerror = () => {{ out.push(n + ' failed'); finish(); }}; i.src = n; }}\n\
         function finish() {{ if (++done == names.length) \
           document.getElementById('out').textContent = out.sort().join('\\n') + '\\nall loaded'; }}\n\
         </script></body></html>"
    );
    std::fs::write(dir.join("probe.html"), probe).unwrap();
    let run = |args: &[&str]| {
        let o = std::process::Command::new(&chromium)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--hide-scrollbars",
            ])
            .arg("--virtual-time-budget=10000")
            .args(args)
            .output()
            .expect("run chromium");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let dom = run(&[
        "--dump-dom",
        &format!("file://{}", dir.join("probe.html").display()),
    ]);
    assert!(dom.contains("all loaded"), "{dom}");
    let (w, h) = shadelab::chart::SIZE;
    for name in &images {
        assert!(
            dom.contains(&format!("{name} {w}x{h}")),
            "{name} did not decode: {dom}"
        );
    }
    let shot = dir.join("screenshot.png");
    run(&[
        "--window-size=1280,2000",
        &format!("--screenshot={}", shot.display()),
        &format!("file://{}", dir.join("index.html").display()),
    ]);
    let img = image::open(&shot).unwrap().to_rgb8();
    let inked = img
        .pixels()
        .filter(|p| p.0.iter().any(|&c| c < 200))
        .count();
    let colored = img
        .pixels()
        .filter(|p| {
            let (lo, hi) = (p.0.iter().min().unwrap(), p.0.iter().max().unwrap());
            hi - lo > 60
        })
        .count();
    let total = (img.width() * img.height()) as usize;
    assert!(
        inked > total / 100 && colored > 500,
        "the screenshot looks blank: {inked} inked and {colored} coloured of {total} pixels"
    );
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
    let mut auto = Scene::load(Path::new("examples/materials-grid-square.toml")).unwrap();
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
        "examples/materials-grid-square.toml",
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

/// `docs/study.md` quotes the committed run: its generated block is what
/// the report makes of `docs/study/study.csv` now, and so is
/// `docs/study/summary.md`, so no figure there is copied by hand.
#[test]
fn the_docs_quote_the_committed_study() {
    let csv = Path::new("docs/study/study.csv");
    let points = shadelab::study::csv::read(csv).unwrap();
    let dir = common::temp_dir("docs-study");
    let charts = shadelab::chart::all(&points, &dir).unwrap();
    // Every chart is one of the names `study` checks before it measures.
    for c in &charts {
        assert!(shadelab::chart::FILES.contains(&c.file), "{}", c.file);
    }
    let summary = shadelab::chart::report::markdown(&points, &charts);
    let committed = std::fs::read_to_string("docs/study/summary.md").unwrap();
    assert_eq!(
        committed, summary,
        "docs/study/summary.md is not what docs/study/study.csv gives: \
         run `shadelab study --from docs/study/study.csv -o docs/study`"
    );
    let doc = std::fs::read_to_string("docs/study.md").unwrap();
    let (begin, end) = ("<!-- summary.md begins -->\n", "<!-- summary.md ends -->");
    let start = doc.find(begin).expect("the block's start marker") + begin.len();
    let stop = doc.find(end).expect("the block's end marker");
    assert_eq!(
        &doc[start..stop],
        summary,
        "docs/study.md's block is not docs/study/summary.md"
    );
    // Every chart the docs show is the committed run's.
    for c in &charts {
        assert!(
            doc.contains(&format!("study/{}", c.file)),
            "{} not shown",
            c.file
        );
        assert!(Path::new("docs/study").join(c.file).is_file());
    }
    assert!(shadelab::study::check::degenerate(&points).is_empty());
}
