//! `shadelab validate`: scenes rendered in every shading mode under the
//! validation layers, the messages counted; exit status 0 only when there
//! are none.

use std::path::PathBuf;

use shadelab::validate::{self, Row};
use shadelab::{Error, Validation};

#[derive(clap::Args)]
pub struct Args {
    /// Scene files or folders of them (default: scenes/).
    #[arg(value_name = "SCENE_OR_DIR")]
    paths: Vec<PathBuf>,
    /// Also run the best-practices checks.
    #[arg(long)]
    best_practices: bool,
    /// Also run GPU-assisted validation (shader instrumentation).
    #[arg(long)]
    gpu_assisted: bool,
    /// Device to use: its index or part of its name (see `shadelab devices`).
    #[arg(long, value_name = "N|NAME")]
    device: Option<String>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
    /// Print where the time went, summed over the scenes (instance, device,
    /// pipelines, upload, draw, readback, and the rest), on stderr.
    #[arg(long)]
    timings: bool,
}

/// The driver variable that tells llvmpipe (lavapipe's compiler) which of
/// its speed trade-offs to make, and the value `validate` sets when it is
/// unset.
const LLVMPIPE_PERF: (&str, &str) = ("GALLIVM_PERF", "nopt");

pub fn run(args: Args) -> anyhow::Result<()> {
    // Llvmpipe compiles a pipeline's shaders with LLVM at its first draw, and
    // validate draws each pipeline once, so on a cold Mesa shader cache that
    // compile is most of the run. `nopt` skips LLVM's optimisation passes:
    // measured, the cold draw phase about half of what it is without, the
    // warm run unchanged, the images the same to the byte
    // (docs/performance.md). Mesa keys its shader cache on this variable, so the
    // unoptimised code is never reused by other runs. Other drivers do not
    // read it; a value the user set (an empty one keeps llvmpipe's
    // defaults) is left alone.
    let (perf_var, perf_value) = LLVMPIPE_PERF;
    let set_perf = std::env::var_os(perf_var).is_none();
    if set_perf {
        // Before any Vulkan library is loaded, on the only thread there is.
        std::env::set_var(perf_var, perf_value);
    }
    let paths = if args.paths.is_empty() {
        let here = PathBuf::from("scenes");
        if !here.is_dir() {
            return Err(Error::Usage(
                "no scene given, and there is no scenes/ folder here: \
                 name scene files or folders (shadelab validate SCENE_OR_DIR ...)"
                    .into(),
            )
            .into());
        }
        vec![here]
    } else {
        args.paths
    };
    let paths = validate::scene_paths(&paths)?;
    let validation = Validation {
        best_practices: args.best_practices,
        gpu_assisted: args.gpu_assisted,
        ..Validation::STANDARD
    };
    let json = args.json;
    // The scene column fits the longest name.
    let width = paths
        .iter()
        .map(|p| p.display().to_string().chars().count())
        .max()
        .unwrap_or(0)
        .max("scene".len());
    if !json {
        outln!(
            "{:<width$} {:<9} {:>6} {:>8} {:>11} {:>9}",
            "scene",
            "mode",
            "errors",
            "warnings",
            "performance",
            "time ms"
        )?;
    }
    let mut write_error = None;
    let progress = super::Steps::new(paths.len(), "scenes");
    let mut last_scene = String::new();
    let start = std::time::Instant::now();
    let (rows, timings) = validate::run(&paths, validation, args.device.as_deref(), |row| {
        if row.scene != last_scene {
            last_scene.clone_from(&row.scene);
            progress.step(&row.scene);
        }
        if json || write_error.is_some() {
            return;
        }
        // The bar steps aside while a row prints, so it never draws over one.
        write_error = progress.suspend(|| print_row(row, width)).err();
    })?;
    progress.finish();
    if let Some(e) = write_error {
        return Err(e.into());
    }
    let mut rows = rows;
    let presentation = match presentation(&paths, &rows, validation, args.device.clone()) {
        Ok(row) => {
            if !json {
                print_row(&row, width)?;
            }
            let ran = match &row.error {
                Some(e) => format!("failed: {e}"),
                None => "ran".to_owned(),
            };
            rows.push(row);
            ran
        }
        Err(skipped) => {
            if !json {
                errln!("presentation: skipped: {skipped}");
            }
            format!("skipped: {skipped}")
        }
    };
    if args.timings {
        // Summed over the scenes' renderers; "other" is the rest of the wall
        // time (loading scenes, building meshes, teardown).
        let total = start.elapsed().as_secs_f64() * 1e3;
        let phases = timings.phases();
        for (what, ms) in phases {
            errln!("timings: {what:<10} {ms:9.1} ms");
        }
        let other = total - phases.iter().map(|(_, ms)| ms).sum::<f64>();
        errln!("timings: {:<10} {other:9.1} ms", "other");
        errln!("timings: {:<10} {total:9.1} ms", "total");
        if set_perf {
            errln!(
                "timings: {perf_var}={perf_value} set (read by llvmpipe only: \
                 LLVM's optimisation passes skipped; set {perf_var} to choose)"
            );
        }
    }
    let clean = rows.iter().all(Row::clean);
    if json {
        let out = serde_json::json!({
            "best_practices": args.best_practices,
            "gpu_assisted": args.gpu_assisted,
            "synchronization": true,
            "clean": clean,
            "presentation": presentation,
            "rows": rows,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?)?;
    } else {
        print_summary(&rows)?;
    }
    // A window that could not be opened or presented to is the machine's
    // failure, not the scene's (exit 1).
    if let Some(e) = rows
        .iter()
        .filter(|r| r.mode == "present")
        .find_map(|r| r.error.as_ref())
    {
        anyhow::bail!("the presentation path could not be validated: {e}");
    }
    let failed = rows.iter().filter(|r| r.error.is_some()).count();
    if failed > 0 {
        return Err(Error::Usage(format!(
            "{failed} of {} could not be validated (see their rows)",
            super::count(paths.len() as u64, "scene")
        ))
        .into());
    }
    if !clean {
        anyhow::bail!("validation messages were reported");
    }
    Ok(())
}

/// One row of the table.
fn print_row(row: &Row, width: usize) -> Result<(), super::StdoutError> {
    match &row.error {
        Some(e) => outln!("{:<width$} {:<9} error: {e}", row.scene, row.mode),
        None => outln!(
            "{:<width$} {:<9} {:>6} {:>8} {:>11} {:>9.1}",
            row.scene,
            row.mode,
            row.errors,
            row.warnings,
            row.performance_warnings,
            row.ms
        ),
    }
}

/// The presentation path: the first scene that could be validated, in a
/// window, through a swapchain (`view::validate_presentation`), as a row of
/// its own (mode `present`); or why it was skipped (no display).
fn presentation(
    paths: &[PathBuf],
    rows: &[Row],
    validation: Validation,
    device: Option<String>,
) -> Result<Row, String> {
    let readable = |p: &PathBuf| {
        let name = p.display().to_string();
        rows.iter()
            .filter(|r| r.scene == name)
            .all(|r| r.error.is_none())
    };
    let Some(scene) = paths.iter().find(|p| readable(p)) else {
        return Err("no scene could be validated".into());
    };
    if !super::view::has_display() {
        return Err(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset); the swapchain is validated \
             where one is, such as under Xvfb"
                .into(),
        );
    }
    let start = std::time::Instant::now();
    Ok(
        match super::view::validate_presentation(scene, validation, device) {
            Ok(messages) => Row::new(
                scene,
                "present",
                start.elapsed().as_secs_f64() * 1e3,
                messages,
            ),
            Err(e) => Row {
                mode: "present".into(),
                ..Row::failed(scene, &super::error_text(&e))
            },
        },
    )
}

/// Every message not allowed (docs/validation.md), then the counts.
fn print_summary(rows: &[Row]) -> anyhow::Result<()> {
    let mut allowed = 0;
    for row in rows {
        for m in &row.messages {
            if validate::allowed_reason(m).is_some() {
                allowed += 1;
            } else {
                errln!("{} [{}]: {m}", row.scene, row.mode);
            }
        }
    }
    let counted: usize = rows
        .iter()
        .map(|r| r.errors + r.warnings + r.performance_warnings)
        .sum();
    let runs = rows.iter().filter(|r| r.error.is_none()).count();
    outln!(
        "{}, {} ({allowed} allowed: see docs/validation.md)",
        super::count(runs as u64, "run"),
        super::count(counted as u64, "message")
    )?;
    Ok(())
}
