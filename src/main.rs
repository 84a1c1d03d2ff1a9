//! The `shadelab` command line: parses arguments, hands each command to its
//! module under `cli/`, and maps errors to exit codes (2 for bad input, 1
//! for Vulkan and machine failures, 3 for a failed `compare --fail-over`).

/// `eprintln!` that never panics: where stderr cannot be written (a full
/// disk, a closed pipe) the message is lost, and the exit status still
/// says what happened.
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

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
    /// Open a window on a scene: orbit, pan and zoom with the mouse, switch
    /// methods with keys; the scene and its files are reloaded on change.
    View(cli::view::Args),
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
        Command::View(args) => cli::view::run(args),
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
    let man = clap_mangen::Man::new(command.clone());
    man.render_title(&mut out)?;
    man.render_name_section(&mut out)?;
    man.render_synopsis_section(&mut out)?;
    man.render_description_section(&mut out)?;
    man.render_options_section(&mut out)?;
    // The commands are sections of this one page (there is no page per
    // command): a list, then each command's text and options.
    let commands: Vec<_> = command
        .get_subcommands()
        .filter(|c| c.get_name() != "help")
        .collect();
    out.extend(b".SH COMMANDS\n");
    for sub in &commands {
        let about = sub.get_about().map(ToString::to_string).unwrap_or_default();
        out.extend(
            format!(
                ".TP\n\\fBshadelab {}\\fR\n{}\n",
                sub.get_name(),
                roff(&about)
            )
            .bytes(),
        );
    }
    for sub in &commands {
        let about = sub
            .get_long_about()
            .or(sub.get_about())
            .map(ToString::to_string)
            .unwrap_or_default();
        out.extend(
            format!(
                ".SH \"SHADELAB {}\"\n{}\n",
                sub.get_name().to_uppercase(),
                roff(&about)
            )
            .bytes(),
        );
        clap_mangen::Man::new((*sub).clone()).render_options_section(&mut out)?;
    }
    out.extend(MAN_SECTIONS.bytes());
    man.render_version_section(&mut out)?;
    write_all_stdout(&out)
}

/// Text for roff: a backslash doubled, a line's leading dot or quote
/// escaped.
fn roff(text: &str) -> String {
    text.replace('\\', "\\e")
        .lines()
        .map(|l| {
            if l.starts_with('.') || l.starts_with('\'') {
                format!("\\&{l}")
            } else {
                l.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The manual's closing sections: exit status, files, examples.
const MAN_SECTIONS: &str = r#".SH "EXIT STATUS"
.TP
\fB0\fR
Success.
.TP
\fB1\fR
A Vulkan or machine failure: no device, a validation message, memory, a file that could not be written. The message says what to install or try.
.TP
\fB2\fR
Bad input: a scene, mesh, material or image file, or an option. The one \fBerror:\fR line names the file and line:column where there is one; no output file is left behind.
.TP
\fB3\fR
\fBcompare \-\-fail\-over\fR: more of the compared pixels differ than allowed.
.SH FILES
.TP
\fISCENE\fR.toml
A scene: \fB[output]\fR (width, height, background, format, colour space, samples), \fB[camera]\fR (eye, target, up, projection, fov_y or height, near, far, fit), \fB[lighting]\fR (global ambient, shading, specular model, quality, shadow and reflection methods and sizes), \fB[environment]\fR (colour, image), \fB[[light]]\fR (type directional, point or spot, colours, attenuation, shadow) and \fB[[object]]\fR (mesh: sphere, plane, cube, torus or an OBJ, PLY, STL or glTF file; transform, material, shading, surface). Materials are one of the lecture's 24 names, an inline table, or \fB[materials.NAME]\fR. Every key has a default and unknown keys are errors; docs/scene-format.md in the source lists each key with its type, default and range.
.TP
\fIMATERIALS\fR.toml, \fIMATERIALS\fR.mtl
A gallery's materials (\fBgallery \-\-materials\fR): a TOML table of materials, or an MTL library.
.SH EXAMPLES
.TP
\fBshadelab render scenes/several-lights.toml -o lights.png\fR
Render a scene.
.TP
\fBshadelab render model.obj.toml --fit --headlight --azimuth 30 -o model.png\fR
Frame a model, light it from the eye, and look from 30 degrees around.
.TP
\fBshadelab view scenes/several-lights.toml\fR
A window on a scene: drag to orbit, wheel to zoom, keys to switch methods (\fBshadelab view --help\fR lists them).
.TP
\fBshadelab compare scenes/mirror.toml --against analytic\fR
Measure the GPU's image against the exact one.
.TP
\fBshadelab gallery -o gallery.png\fR
The lecture's 24 materials as a labelled grid.
.TP
\fBshadelab validate scenes\fR
Every scene in every shading mode under the validation layers.
.TP
\fBshadelab study -o study\fR
Time and error of every method; open study/index.html.
"#;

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
        errln!("failed: {why}");
        return ExitCode::from(3);
    }
    errln!("error: {}", cli::error_text(e));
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
