//! `shadelab validate`: scenes rendered in every shading mode under the
//! validation layers, the messages counted; exit status 0 only when there
//! are none.

use std::path::PathBuf;

use shadelab::validate::{self, Row};
use shadelab::Validation;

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
    #[arg(long, value_name = "N|NAME")]
    device: Option<String>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let paths = if args.paths.is_empty() {
        vec![PathBuf::from("scenes")]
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
    if !json {
        outln!(
            "{:<44} {:<9} {:>6} {:>8} {:>11} {:>9}",
            "scene",
            "mode",
            "errors",
            "warnings",
            "performance",
            "time ms"
        )?;
    }
    let mut write_error = None;
    let rows = validate::run(&paths, validation, args.device.as_deref(), |row| {
        if !json && write_error.is_none() {
            write_error = outln!(
                "{:<44} {:<9} {:>6} {:>8} {:>11} {:>9.1}",
                row.scene,
                row.mode,
                row.errors,
                row.warnings,
                row.performance_warnings,
                row.ms
            )
            .err();
        }
    })?;
    if let Some(e) = write_error {
        return Err(e.into());
    }
    let clean = rows.iter().all(Row::clean);
    if json {
        let out = serde_json::json!({
            "best_practices": args.best_practices,
            "gpu_assisted": args.gpu_assisted,
            "synchronization": true,
            "clean": clean,
            "rows": rows,
        });
        outln!("{}", serde_json::to_string_pretty(&out)?)?;
    } else {
        print_summary(&rows)?;
    }
    if !clean {
        anyhow::bail!("validation messages were reported");
    }
    Ok(())
}

/// Every message not allowed (see README, Validation), then the counts.
fn print_summary(rows: &[Row]) -> anyhow::Result<()> {
    let mut allowed = 0;
    for row in rows {
        for m in &row.messages {
            if validate::allowed_reason(m).is_some() {
                allowed += 1;
            } else {
                eprintln!("{} [{}]: {m}", row.scene, row.mode);
            }
        }
    }
    let counted: usize = rows
        .iter()
        .map(|r| r.errors + r.warnings + r.performance_warnings)
        .sum();
    outln!(
        "{} runs, {counted} messages ({allowed} allowed: see README, Validation)",
        rows.len()
    )?;
    Ok(())
}
