//! The validation net itself: deliberate misuse is caught (and would pass
//! unnoticed without the net), leaks are reported when the device is
//! destroyed, synchronization validation is really on, a missing layer gives a
//! clear message, and every bundled scene validates clean in every mode with
//! best practices on.

mod common;

use std::path::Path;

use shadelab::{Fault, Message, Severity, Validation};

fn ids(messages: &[Message]) -> Vec<&str> {
    messages.iter().map(|m| m.id_name.as_str()).collect()
}

#[test]
fn a_wrong_image_layout_is_caught() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    r.inject_fault(Fault::WrongImageLayout).unwrap();
    let messages = r.finish();
    assert!(
        messages
            .iter()
            .any(|m| m.severity == Severity::Error && m.text.contains("VK_IMAGE_LAYOUT_UNDEFINED")),
        "expected an image-layout error, got {:?}",
        ids(&messages)
    );
}

#[test]
#[should_panic(expected = "validation message")]
fn the_test_harness_fails_a_test_on_any_message() {
    let Some(mut r) = common::renderer() else {
        panic!("no device: the net cannot be shown (validation message check skipped)");
    };
    r.inject_fault(Fault::WrongImageLayout).unwrap();
    // Dropping `r` here must panic: that is what fails a GPU test.
}

#[test]
fn without_the_net_the_same_misuse_goes_unseen() {
    // The same mistake with validation off reports nothing: only the net catches it.
    let Some(mut r) = common::renderer_with(Validation::OFF) else {
        return;
    };
    r.inject_fault(Fault::WrongImageLayout).unwrap();
    assert!(r.finish().is_empty());
}

#[test]
fn write_after_write_hazards_need_synchronization_validation() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    r.inject_fault(Fault::UnsynchronizedWrites).unwrap();
    let messages = r.finish();
    assert!(
        ids(&messages)
            .iter()
            .any(|id| id.starts_with("SYNC-HAZARD-WRITE-AFTER-WRITE")),
        "{:?}",
        ids(&messages)
    );
    // With core validation only, the hazard is invisible: the tests' default
    // (Validation::STANDARD) is what turns synchronization validation on.
    let core_only = Validation {
        synchronization: false,
        ..Validation::STANDARD
    };
    let Some(mut r) = common::renderer_with(core_only) else {
        return;
    };
    r.inject_fault(Fault::UnsynchronizedWrites).unwrap();
    assert!(r.finish().is_empty());
}

#[test]
fn objects_leaked_at_device_destruction_are_reported() {
    let Some(mut r) = common::renderer() else {
        return;
    };
    r.inject_fault(Fault::LeakBuffer).unwrap();
    // Nothing is wrong until the device is destroyed.
    assert!(r.log().snapshot().is_empty());
    let messages = r.finish();
    assert!(
        messages
            .iter()
            .any(|m| m.id_name == "VUID-vkDestroyDevice-device-00378"
                && m.objects.iter().any(|o| o.starts_with("BUFFER"))),
        "{:?}",
        ids(&messages)
    );
}

#[test]
fn a_missing_validation_layer_says_what_to_install() {
    let dir = common::temp_dir("no-layers");
    let out = dir.join("out.png");
    let o = common::shadelab_command()
        .args([
            "render",
            "scenes/ambient-only.toml",
            "-o",
            out.to_str().unwrap(),
            "--validation",
        ])
        .env("VK_LAYER_PATH", &dir)
        .env_remove("VK_ADD_LAYER_PATH")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("apt-get install vulkan-validationlayers"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn every_scene_validates_clean_with_best_practices() {
    let paths = shadelab::validate::scene_paths(&["scenes".into()]).unwrap();
    let validation = Validation {
        best_practices: true,
        ..Validation::STANDARD
    };
    let (rows, _) = match shadelab::validate::run(&paths, validation, None, |row| {
        eprintln!(
            "{} {}: {} errors, {} warnings, {} performance, {} allowed, {:.1} ms",
            row.scene,
            row.mode,
            row.errors,
            row.warnings,
            row.performance_warnings,
            row.allowed,
            row.ms
        )
    }) {
        Ok(rows) => rows,
        Err(e) if !common::require_gpu() => return eprintln!("skipped: {e}"),
        Err(e) => panic!("{e}"),
    };
    // Three shading modes each, and the scene as written where it ray-casts.
    let ray_cast = rows.iter().filter(|r| r.mode == "ray-cast").count();
    assert!(ray_cast >= 1, "scenes/ray-cast.toml runs as written");
    assert_eq!(
        rows.len(),
        paths.len() * 3 + ray_cast,
        "no teardown rows: nothing reported at destruction"
    );
    for row in &rows {
        let unexpected: Vec<String> = row
            .messages
            .iter()
            .filter(|m| shadelab::validate::allowed_reason(m).is_none())
            .map(|m| m.to_string())
            .collect();
        assert!(row.clean(), "{} {}: {unexpected:#?}", row.scene, row.mode);
    }
}

#[test]
fn validate_exits_zero_and_prints_json_when_clean() {
    let Some(o) = common::shadelab_gpu(&["validate", "scenes/flat-gouraud-phong.toml", "--json"])
    else {
        return;
    };
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["clean"], true);
    assert_eq!(v["synchronization"], true);
    let modes: Vec<&str> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["mode"].as_str().unwrap())
        .collect();
    assert_eq!(modes, ["flat", "gouraud", "phong"]);
}

/// `validate` runs llvmpipe without LLVM's optimisation passes unless the
/// user has set GALLIVM_PERF (empty keeps llvmpipe's defaults), and says
/// which in its time split.
#[test]
fn validate_skips_llvms_passes_only_where_the_user_did_not_choose() {
    let run = |perf: Option<&str>| {
        let mut command = common::shadelab_command();
        command.args(["validate", "scenes/flat-gouraud-phong.toml", "--timings"]);
        match perf {
            Some(value) => command.env("GALLIVM_PERF", value),
            None => command.env_remove("GALLIVM_PERF"),
        };
        let o = command.output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        if o.status.code() == Some(1) && stderr.contains("no Vulkan") && !common::require_gpu() {
            eprintln!("skipped: {}", stderr.trim());
            return None;
        }
        assert!(o.status.success(), "{stderr}");
        Some(stderr)
    };
    let note = "GALLIVM_PERF=nopt set";
    let Some(unset) = run(None) else {
        return;
    };
    assert!(unset.contains(note), "{unset}");
    for chosen in ["", "no_quad_lod"] {
        let stderr = run(Some(chosen)).expect("a device, as the first run had");
        assert!(stderr.contains("timings: total"), "{stderr}");
        assert!(!stderr.contains(note), "GALLIVM_PERF={chosen:?}: {stderr}");
    }
}

#[test]
fn validate_rejects_a_bad_scene_with_status_2() {
    let dir = common::temp_dir("validate-bad");
    std::fs::write(dir.join("bad.toml"), "[[object]]\nmaterial = \"rubyy\"\n").unwrap();
    let o = common::shadelab_command()
        .arg("validate")
        .arg(&dir)
        .output()
        .unwrap();
    // The bad scene is a row with its error; the exit status says so.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stdout.contains("bad.toml:2:12: unknown material \"rubyy\"; did you mean \"ruby\"?"),
        "{stdout}"
    );
    assert!(
        stderr.contains("1 of 1 scene could not be validated"),
        "{stderr}"
    );
}

/// Every command that renders gets its renderer one way, which drains the
/// validation log after the work and fails the command on any message, so
/// `compare` and `bench` report what they see, as `render` and `gallery` do,
/// and write nothing. The misuse is injected into the binary's renderer
/// (`SHADELAB_INJECT_FAULT`, in builds with the `fault-injection` feature).
#[test]
fn every_rendering_command_reports_validation_messages() {
    let dir = common::temp_dir("cli-log");
    let out = dir.join("out.png");
    let out = out.to_str().unwrap();
    let scene = "scenes/light-point.toml";
    let small = ["--width", "32", "--height", "32"];
    let commands: [Vec<&str>; 5] = [
        [&["render", scene, "-o", out][..], &small].concat(),
        [&["compare", scene, "--diff", out][..], &small].concat(),
        [
            &["bench", scene, "--frames", "2", "--warmup", "0"][..],
            &small,
        ]
        .concat(),
        [
            &[
                "bench",
                scene,
                "--frames",
                "2",
                "--warmup",
                "0",
                "--against-general",
            ][..],
            &small,
        ]
        .concat(),
        vec!["gallery", "-o", out, "--cell", "16", "--no-labels"],
    ];
    for args in &commands {
        let run = |validation: bool| {
            let mut all = args.clone();
            if validation {
                all.push("--validation");
            }
            common::shadelab_command()
                .args(&all)
                .env("SHADELAB_INJECT_FAULT", "wrong-image-layout")
                .output()
                .unwrap()
        };
        let o = run(true);
        let stderr = String::from_utf8_lossy(&o.stderr);
        if o.status.code() == Some(1) && stderr.contains("no Vulkan") && !common::require_gpu() {
            eprintln!("skipped: {stderr}");
            return;
        }
        assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains("validation: ") && stderr.contains("VK_IMAGE_LAYOUT_UNDEFINED"),
            "{args:?} must print the message: {stderr}"
        );
        assert!(
            stderr.contains("validation message; no image written")
                || stderr.contains("validation messages; no image written"),
            "{args:?}: {stderr}"
        );
        assert!(
            !Path::new(out).exists(),
            "{args:?} wrote {out} despite the message"
        );
        // Without the net the same misuse goes unseen: the command succeeds.
        let o = run(false);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let _ = std::fs::remove_file(out);
    }
}
