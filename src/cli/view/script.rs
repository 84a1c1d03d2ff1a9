//! `view --script FILE`: events for the viewer to run in place of a
//! person's, one a line, each after the frame before it is on the screen.
//! `#` starts a comment.
//!
//! ```text
//! orbit 30 10        # degrees of azimuth and elevation, as a drag
//! pan 20 -5          # pixels, as a shift-drag
//! zoom 2             # wheel steps (negative: out)
//! point 160 120      # the cursor to this pixel (what `n` and `p` change)
//! key 2              # a key, as typed: see `view --help`
//! resize 320 240     # the window's size in pixels
//! reload             # read the scene and its files again, as after an edit
//! wait-reload        # wait (up to 20 s) until a change to a file reloads it
//! grab window.png    # the window's pixels as presented, to a PNG
//! quit
//! ```

use std::path::{Path, PathBuf};

use shadelab::error::FileLoc;
use shadelab::Error;

#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    Orbit(f64, f64),
    Pan(f64, f64),
    Zoom(f64),
    Point(f64, f64),
    Key(String),
    Resize(u32, u32),
    Reload,
    WaitReload,
    Grab(PathBuf),
    Quit,
}

/// The keys a script may press: those the viewer answers.
pub const KEYS: &[&str] = &[
    "1", "2", "3", "b", "m", "h", "e", "n", "p", "i", "s", "f", "r", "q", "Escape",
];

/// Reads a script; a bad line is an error naming the file, line and column.
pub fn read(path: &Path) -> shadelab::Result<Vec<Step>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut steps = Vec::new();
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        // Each word with its offset in the file.
        let words: Vec<(usize, &str)> = code
            .split_whitespace()
            .map(|w| (start + (w.as_ptr() as usize - line.as_ptr() as usize), w))
            .collect();
        start += line.len();
        let Some(&(offset, verb)) = words.first() else {
            continue;
        };
        let step = parse(verb, &words[1..], path).map_err(|(at, m)| {
            Error::input(FileLoc::at_offset(path, &text, at.unwrap_or(offset)), m)
        })?;
        steps.push(step);
    }
    Ok(steps)
}

/// One line's step from its verb and arguments (each with its column);
/// on failure, the offset at fault (the verb's when `None`) and why.
fn parse(verb: &str, args: &[(usize, &str)], path: &Path) -> Result<Step, (Option<usize>, String)> {
    let want = |n: usize| {
        if args.len() == n {
            Ok(())
        } else {
            Err((
                None,
                format!(
                    "`{verb}` takes {n} argument{}, found {}",
                    if n == 1 { "" } else { "s" },
                    args.len()
                ),
            ))
        }
    };
    let number = |i: usize| -> Result<f64, (Option<usize>, String)> {
        let (c, w) = args[i];
        w.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or((Some(c), format!("expected a number, found `{w}`")))
    };
    let side = |i: usize| -> Result<u32, (Option<usize>, String)> {
        let (c, w) = args[i];
        w.parse::<u32>()
            .ok()
            .filter(|n| (1..=shadelab::scene::MAX_IMAGE_SIDE).contains(n))
            .ok_or((
                Some(c),
                format!(
                    "expected a size from 1 to {} pixels, found `{w}`",
                    shadelab::scene::MAX_IMAGE_SIDE
                ),
            ))
    };
    Ok(match verb {
        "orbit" => {
            want(2)?;
            Step::Orbit(number(0)?, number(1)?)
        }
        "pan" => {
            want(2)?;
            Step::Pan(number(0)?, number(1)?)
        }
        "zoom" => {
            want(1)?;
            Step::Zoom(number(0)?)
        }
        "point" => {
            want(2)?;
            Step::Point(number(0)?, number(1)?)
        }
        "key" => {
            want(1)?;
            let (c, k) = args[0];
            if !KEYS.contains(&k) {
                return Err((Some(c), format!("no key `{k}`; the keys are {}", KEYS.join(" "))));
            }
            Step::Key(k.to_owned())
        }
        "resize" => {
            want(2)?;
            Step::Resize(side(0)?, side(1)?)
        }
        "reload" => {
            want(0)?;
            Step::Reload
        }
        "wait-reload" => {
            want(0)?;
            Step::WaitReload
        }
        "grab" => {
            want(1)?;
            let file = PathBuf::from(args[0].1);
            // Relative to the script, as a scene's files are to the scene.
            let file = match path.parent() {
                Some(dir) if file.is_relative() => dir.join(file),
                _ => file,
            };
            Step::Grab(file)
        }
        "quit" => {
            want(0)?;
            Step::Quit
        }
        _ => {
            return Err((
                None,
                format!(
                    "unknown step `{verb}`; the steps are orbit, pan, zoom, point, key, resize, reload, wait-reload, grab and quit"
                ),
            ))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_text(text: &str) -> shadelab::Result<Vec<Step>> {
        let dir = std::env::temp_dir().join(format!("shadelab-script-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("s{}.txt", text.len()));
        std::fs::write(&path, text).unwrap();
        let steps = read(&path);
        let _ = std::fs::remove_file(&path);
        steps
    }

    #[test]
    fn steps_are_read_with_comments_and_blank_lines() {
        let steps = read_text(
            "# a test\norbit 30 -10\n\nzoom 2 # nearer\nkey Escape\nresize 64 48\nquit\n",
        )
        .unwrap();
        assert_eq!(
            steps,
            vec![
                Step::Orbit(30.0, -10.0),
                Step::Zoom(2.0),
                Step::Key("Escape".into()),
                Step::Resize(64, 48),
                Step::Quit
            ]
        );
    }

    #[test]
    fn a_bad_line_is_located() {
        let e = read_text("orbit 30 10\n  zoom far\n")
            .unwrap_err()
            .to_string();
        assert!(e.ends_with(":2:8: expected a number, found `far`"), "{e}");
        let e = read_text("spin 3\n").unwrap_err().to_string();
        assert!(e.contains(":1:1: unknown step `spin`"), "{e}");
        let e = read_text("key x\n").unwrap_err().to_string();
        assert!(e.contains(":1:5: no key `x`"), "{e}");
        let e = read_text("resize 0 10\n").unwrap_err().to_string();
        assert!(e.contains(":1:8: expected a size"), "{e}");
        let e = read_text("quit now\n").unwrap_err().to_string();
        assert!(e.contains(":1:1: `quit` takes 0 arguments, found 1"), "{e}");
    }
}
