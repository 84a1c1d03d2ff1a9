//! The `shadelab` command line: parses arguments, hands each command to its
//! module under `cli/`, and maps errors to exit codes (2 for bad input, 1
//! for Vulkan and machine failures).

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use shadelab::Error;

#[derive(Parser)]
#[command(
    name = "shadelab",
    version,
    about = "Renders the classic lighting pipeline with Vulkan, headless to PNG"
)]
#[command(arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to a PNG.
    Render(cli::render::Args),
    /// Render a scene on the GPU and with a reference, and print how far apart they are.
    Compare(cli::compare::Args),
    /// Render the lecture's materials as a labelled grid of lit spheres.
    Gallery(cli::gallery::Args),
    /// Convert a color between models: R,G,B (0..1), #rrggbb, hsv(H,S,V), hsl(H,S,L), cmyk(C,M,Y,K).
    Color(cli::color::Args),
    /// Time a scene's frames: median, min and max GPU and wall ms per frame.
    Bench(cli::bench::Args),
    /// Sweep the methods for time and error against the analytic reference;
    /// write study.csv and charts.
    Study(cli::study::Args),
    /// List the Vulkan devices, and why any cannot be used.
    Devices(cli::devices::Args),
    /// Print the lecture's material table with the exponents used.
    Materials,
    /// Render scenes in every shading mode under the validation layers and
    /// count the messages; exit status 0 only when there are none.
    Validate(cli::validate::Args),
}

fn main() -> ExitCode {
    // Process-wide: the binary owns the process, so it tunes glibc's malloc
    // for lavapipe's per-frame allocations (see the function's docs).
    shadelab::keep_large_allocations();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e)
            if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
                || !e.use_stderr() =>
        {
            e.exit()
        }
        Err(e) => {
            // One line, like every other error; clap's usage text follows on request.
            let text = e.to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("")
                .trim_start_matches("error: ");
            eprintln!("error: {first} (see 'shadelab --help')");
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Render(args) => cli::render::run(args),
        Command::Compare(args) => cli::compare::run(args),
        Command::Gallery(args) => cli::gallery::run(args),
        Command::Color(args) => cli::color::run(args),
        Command::Bench(args) => cli::bench::run(args),
        Command::Study(args) => cli::study::run(args),
        Command::Devices(args) => cli::devices::run(args),
        Command::Materials => cli::materials::run(),
        Command::Validate(args) => cli::validate::run(args),
    };
    let result = result.and_then(|()| Ok(cli::flush_stdout()?));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => report(&e),
    }
}

/// Prints a command's error as one `error:` line and chooses the exit status.
fn report(e: &anyhow::Error) -> ExitCode {
    if let Some(cli::StdoutError(io)) = e.downcast_ref() {
        // The reader went away (`shadelab materials | head -1`): nothing to say.
        if io.kind() == std::io::ErrorKind::BrokenPipe {
            return ExitCode::SUCCESS;
        }
    }
    // The library's errors carry their cause in their own text; printing the
    // chain as well would say an OS error twice.
    let text = match e.downcast_ref::<Error>() {
        Some(err) => err.to_string(),
        None => format!("{e:#}"),
    };
    let input = e.downcast_ref::<Error>().is_some_and(Error::is_input);
    // Input errors echo what the user gave: one line, whatever it held. (A
    // device error may list the devices, one a line.)
    let text = if input { one_line(&text) } else { text };
    eprintln!("error: {text}");
    ExitCode::from(if input { 2 } else { 1 })
}

/// Control characters (a newline, an escape sequence) in a value echoed from
/// the input are shown escaped, so an error stays one line and never reaches
/// the terminal as a command.
fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}
