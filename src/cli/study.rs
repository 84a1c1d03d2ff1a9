//! `shadelab study`: the methods swept for time and error against the
//! exact reference; writes study.csv, the charts, index.html and
//! summary.md (`chart::report`), and fails if a sweep measured nothing (`study::check`).

use std::path::PathBuf;

use shadelab::{chart, output, study};

use super::{with_renderer_resolving, DeviceArgs, Steps};

#[derive(clap::Args)]
pub struct Args {
    /// The folder for study.csv, the charts, index.html and summary.md.
    #[arg(short, long, value_name = "DIR", default_value = "study")]
    output: PathBuf,
    /// Frames timed per point (1..=1000).
    #[arg(long, default_value_t = 7, value_parser = clap::value_parser!(u32).range(1..=1000))]
    frames: u32,
    /// A small sweep (a few points of each kind).
    #[arg(long)]
    quick: bool,
    /// Measure nothing: draw the charts and the report again from a
    /// study.csv an earlier run wrote.
    #[arg(long, value_name = "CSV", conflicts_with_all = ["frames", "quick"])]
    from: Option<PathBuf>,
    #[command(flatten)]
    device: DeviceArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // A CSV to draw from is read before the folder is made.
    let from = args.from.as_deref().map(study::csv::read).transpose()?;
    let dir = study::output_dir(&args.output)?;
    let csv = dir.join("study.csv");
    // Every destination is checked before anything is measured.
    let names = ["study.csv"]
        .into_iter()
        .chain(chart::FILES)
        .chain(chart::report::FILES);
    for name in names {
        output::check_writable(&dir.join(name))?;
    }
    let points = match from {
        Some(points) => points,
        None => measure(&args)?,
    };
    // All files or none, each through a temporary file renamed into place
    // (so a planted link is replaced, never followed).
    let charts = chart::render_all(&points, &dir)?;
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if !args
        .from
        .as_deref()
        .is_some_and(|f| output::same_destination(f, &csv))
    {
        files.push((csv.clone(), study::csv::to_string(&points).into_bytes()));
    }
    files.extend(charts.iter().map(|c| (c.path.clone(), c.png.clone())));
    files.extend(chart::report::files(&dir, &points, &charts));
    let files: Vec<(&std::path::Path, &[u8])> = files
        .iter()
        .map(|(p, b)| (p.as_path(), b.as_slice()))
        .collect();
    output::write_all_atomically(&files)?;
    outln!("{}: {}", chart::report::settings(&points), csv.display())?;
    for c in &charts {
        outln!("  {}", c.path.display())?;
    }
    outln!("  {}", dir.join("index.html").display())?;
    for c in &charts {
        outln!("{}", c.title)?;
        for t in chart::report::takeaways(c, &points) {
            outln!("  {t}")?;
        }
    }
    let degenerate = study::check::degenerate(&points);
    if !degenerate.is_empty() {
        anyhow::bail!(
            "the study measured nothing along {} series (its files are written):\n  {}",
            degenerate.len(),
            degenerate.join("\n  ")
        );
    }
    Ok(())
}

fn measure(args: &Args) -> anyhow::Result<Vec<study::Point>> {
    let options = study::Options {
        frames: args.frames as usize,
        quick: args.quick,
    };
    // Each point draws its scene many times: the driver's resolve.
    with_renderer_resolving(
        &args.device,
        shadelab::ResolveMethod::Attachment,
        |renderer| {
            let mut steps: Option<Steps> = None;
            let points = study::run(renderer, &options, |what, total| {
                steps
                    .get_or_insert_with(|| Steps::new(total, "points"))
                    .step(what);
            })?;
            if let Some(s) = steps {
                s.finish();
            }
            Ok(points)
        },
    )
}
