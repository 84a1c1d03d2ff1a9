//! The `shadelab` command line: parses arguments, hands each command to its
//! module under `cli/`, and maps errors to exit codes (2 for bad input, 1
//! for Vulkan and machine failures, 3 for a failed `compare --fail-over`).

mod cli;

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};
use shadelab::Error;

#[derive(Parser)]
#[command(
    name = "shadelab",
    version,
    about = "Renders the classic lighting pipeline with Vulkan, headless to PNG"
)]
#[command(arg_required_else_help = true)]
struct Cli {
    /// Print no warnings, progress or summaries on stderr: only errors
    /// (and what --explain, --timings and --validation ask for).
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to a PNG.
    Render(cli::render::Args),
    /// Render a scene on the GPU and with a reference (or read two PNGs), and print how far apart they are.
    Compare(cli::compare::Args),
    /// Render the lecture's materials as a labelled grid of lit spheres.
    Gallery(cli::gallery::Args),
    /// Convert a color between models: R,G,B (0..1), #rrggbb, #rgb, a CSS name, rgb(255,0,0), hsv(H,S,V), hsl(H,S%,L%), cmyk(C,M,Y,K).
    Color(cli::color::Args),
    /// Time a scene's frames: median, min and max GPU and wall ms per frame.
    Bench(cli::bench::Args),
    /// Sweep the methods for time and error against the exact reference;
    /// write study.csv, the charts and a report page (index.html).
    Study(cli::study::Args),
    /// List the Vulkan devices, and why any cannot be used.
    Devices(cli::devices::Args),
    /// Print the lecture's material table with the exponents used.
    Materials(cli::materials::Args),
    /// Render scenes in every shading mode under the validation layers and
    /// count the messages; exit status 0 only when there are none.
    ///
    /// On lavapipe, shaders are compiled without LLVM's optimisation passes
    /// (GALLIVM_PERF=nopt) unless GALLIVM_PERF is set: each pipeline draws
    /// once, so the compile is the cost (docs/validation.md).
    Validate(cli::validate::Args),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell to complete for.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff), e.g. `shadelab man > shadelab.1`.
    Man,
}

fn main() -> ExitCode {
    // Process-wide: the binary owns the process, so it tunes glibc's malloc
    // for lavapipe's per-frame allocations (see the function's docs).
    shadelab::keep_large_allocations();
    // clap's whole message: the argument at fault, "did you mean", the valid
    // values, and where to find the usage (exit status 2; help and version 0).
    let cli = Cli::try_parse().unwrap_or_else(|e| e.exit());
    cli::set_quiet(cli.quiet);
    let result = match cli.command {
        Command::Render(args) => cli::render::run(args),
        Command::Compare(args) => cli::compare::run(args),
        Command::Gallery(args) => cli::gallery::run(args),
        Command::Color(args) => cli::color::run(args),
        Command::Bench(args) => cli::bench::run(args),
        Command::Study(args) => cli::study::run(args),
        Command::Devices(args) => cli::devices::run(args),
        Command::Materials(args) => cli::materials::run(args),
        Command::Validate(args) => cli::validate::run(args),
        Command::Completions { shell } => completions(shell),
        Command::Man => man_page(),
    };
    let result = result.and_then(|()| Ok(cli::flush_stdout()?));
    match result {
        Ok(()) => {
            cli::flush_warnings();
            ExitCode::SUCCESS
        }
        Err(e) => report(&e),
    }
}

/// The completion script for `shell`, from clap_complete, on stdout.
fn completions(shell: clap_complete::Shell) -> anyhow::Result<()> {
    let mut out = Vec::new();
    clap_complete::generate(shell, &mut Cli::command(), "shadelab", &mut out);
    write_all_stdout(&out)
}

/// The manual page, from clap_mangen, on stdout: the commands and every
/// option with its help text.
fn man_page() -> anyhow::Result<()> {
    let mut out = Vec::new();
    let command = Cli::command();
    clap_mangen::Man::new(command.clone()).render(&mut out)?;
    // Each command's own section: what it does, then its arguments and options.
    for sub in command.get_subcommands() {
        let about = sub
            .get_long_about()
            .or(sub.get_about())
            .map(ToString::to_string)
            .unwrap_or_default();
        out.extend(
            format!(
                ".SH \"SHADELAB {}\"\n{about}\n",
                sub.get_name().to_uppercase()
            )
            .bytes(),
        );
        clap_mangen::Man::new(sub.clone()).render_options_section(&mut out)?;
    }
    write_all_stdout(&out)
}

fn write_all_stdout(bytes: &[u8]) -> anyhow::Result<()> {
    use std::io::Write as _;
    std::io::stdout()
        .lock()
        .write_all(bytes)
        .map_err(|e| cli::StdoutError(e).into())
}

/// Prints a command's error as one `error:` line and chooses the exit status.
fn report(e: &anyhow::Error) -> ExitCode {
    if let Some(cli::StdoutError(io)) = e.downcast_ref() {
        // The reader went away (`shadelab materials | head -1`): nothing to say.
        if io.kind() == std::io::ErrorKind::BrokenPipe {
            return ExitCode::SUCCESS;
        }
    }
    if let Some(cli::GateFailed(why)) = e.downcast_ref() {
        eprintln!("failed: {why}");
        return ExitCode::from(3);
    }
    eprintln!("error: {}", cli::error_text(e));
    let input = e.downcast_ref::<Error>().is_some_and(Error::is_input);
    ExitCode::from(if input { 2 } else { 1 })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every command, argument and option says what it is for, in `--help`,
    /// the man page and the completions.
    #[test]
    fn every_argument_has_help_text() {
        fn walk(c: &clap::Command, path: &str, missing: &mut Vec<String>) {
            if c.get_about().is_none() {
                missing.push(path.to_owned());
            }
            for a in c.get_arguments() {
                let id = a.get_id().as_str();
                if a.get_help().is_none() && id != "help" && id != "version" {
                    missing.push(format!("{path} {id}"));
                }
            }
            for s in c.get_subcommands() {
                walk(s, &format!("{path} {}", s.get_name()), missing);
            }
        }
        let command = Cli::command();
        command.clone().debug_assert();
        let mut missing = Vec::new();
        walk(&command, "shadelab", &mut missing);
        assert!(missing.is_empty(), "no help text: {missing:#?}");
    }
}
