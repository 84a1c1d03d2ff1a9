//! `render --watch`: render, then render again whenever the scene or any
//! file it reads changes (`mesh::inputs`), printing the time and the result
//! or the error, and keeping the last good image when an edit breaks the
//! scene.
//!
//! Folders are watched, not files, so an editor that replaces a file (a new
//! file renamed over the old) is seen like one that rewrites it in place.
//! A half-written file is not rendered: after the last change a render
//! waits until the files have been still for `QUIET`, and an image is
//! written only if no input changed while it was being made. Only changes
//! to the inputs count: a viewer reading the output beside them, or other
//! files changing in their folders, neither renders again nor holds a
//! render off. A folder deleted and made again (a checkout, a build step)
//! is watched again: every `POLL` each watched folder's identity is
//! compared, and the inputs' sizes and times, so nothing is missed.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant, SystemTime};

use notify::Watcher;
use shadelab::{mesh, output, Renderer};

use super::{DeviceArgs, Overrides};

/// How long the inputs must be unchanged before a render.
pub(super) const QUIET: Duration = Duration::from_millis(150);

/// How often the watched folders and the inputs are looked at again, for
/// what the watcher cannot report (a folder made again after it was
/// deleted, whose old watch is gone).
pub(super) const POLL: Duration = Duration::from_millis(500);

/// A folder's identity (device and inode), `None` while it is missing.
fn identity(folder: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(folder).ok().map(|m| (m.dev(), m.ino()))
}

/// The folders the inputs are in, each watched while it exists.
pub(super) struct Folders {
    pub(super) watched: std::collections::HashMap<PathBuf, Option<(u64, u64)>>,
}

impl Folders {
    /// Watches the folders of `inputs` not watched yet.
    pub(super) fn add(
        &mut self,
        watcher: &mut impl Watcher,
        inputs: &[PathBuf],
    ) -> anyhow::Result<()> {
        for p in inputs {
            let folder = p.parent().unwrap_or(Path::new("/")).to_path_buf();
            if let std::collections::hash_map::Entry::Vacant(slot) = self.watched.entry(folder) {
                let id = identity(slot.key());
                if id.is_some() {
                    watcher.watch(slot.key(), notify::RecursiveMode::NonRecursive)?;
                }
                slot.insert(id);
            }
        }
        Ok(())
    }

    /// Watches again each folder that was deleted and made again (or made
    /// since it was missing); whether any was.
    pub(super) fn refresh(&mut self, watcher: &mut impl Watcher) -> bool {
        let mut changed = false;
        for (folder, id) in &mut self.watched {
            let now = identity(folder);
            if now != *id {
                let _ = watcher.unwatch(folder);
                if now.is_some()
                    && watcher
                        .watch(folder, notify::RecursiveMode::NonRecursive)
                        .is_err()
                {
                    continue;
                }
                *id = now;
                changed = true;
            }
        }
        changed
    }
}

/// Each input's size and modification time (`None`: missing), compared to
/// see whether anything moved.
pub(super) type Stamps = Vec<Option<(u64, SystemTime)>>;

pub(super) fn stamps(inputs: &[PathBuf]) -> Stamps {
    inputs
        .iter()
        .map(|p| {
            let m = std::fs::metadata(p).ok()?;
            Some((m.len(), m.modified().ok()?))
        })
        .collect()
}

/// Wall-clock time of day, UTC, for the log lines.
fn now() -> String {
    let s = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!("{:02}:{:02}:{:02}Z", s / 3600 % 24, s / 60 % 60, s % 60)
}

/// How one render went.
enum Outcome {
    /// The image was written, after this long.
    Written(Duration),
    Failed(anyhow::Error),
    /// An input changed while it was read: nothing written, render again.
    Moved,
}

/// What `render --watch` was asked.
pub struct Watch<'a> {
    pub scene: &'a Path,
    pub out: &'a Path,
    pub overrides: &'a Overrides,
    pub device: &'a DeviceArgs,
    /// Stop after this many renders (for tests).
    pub exit_after: Option<u32>,
}

/// One render of the scene as it is on disk; the files it read (what the
/// last good scene read as well, when this one does not parse) and their
/// stamps from before they were read.
fn render_once(
    args: &Watch,
    renderer: &mut Renderer,
    previous: &[PathBuf],
) -> (Outcome, Vec<PathBuf>, Stamps) {
    let start = Instant::now();
    // Keep waiting on what the last good scene read, too, if this fails.
    let mut fallback = previous.to_vec();
    if !fallback.iter().any(|p| p == args.scene) {
        fallback.insert(0, args.scene.to_path_buf());
    }
    let early = stamps(&fallback);
    let scene = match args.overrides.load(args.scene) {
        Ok(s) => s,
        Err(e) => return (Outcome::Failed(e.into()), fallback, early),
    };
    let inputs = mesh::inputs(&scene);
    // (a file first read just now is stamped after the scene was: a
    // change in between is seen when the render compares again below)
    let mut before = stamps(&inputs);
    // The scene file was read before that: its stamp from before it was
    // read, so an edit made while it was parsed is seen as a change.
    if let (Some(i), Some(j)) = (
        inputs.iter().position(|p| p == args.scene),
        fallback.iter().position(|p| p == args.scene),
    ) {
        before[i] = early[j];
    }
    let result = (|| {
        super::check_not_an_input(args.out, &scene)?;
        let meshes = mesh::build_all(&scene)?;
        let log = renderer.log();
        let image = renderer.render(&scene, &meshes)?;
        super::check_log(&log)?;
        if stamps(&inputs) != before {
            return Ok(Outcome::Moved);
        }
        let provenance = super::provenance(Some(args.scene), scene.output.color_space);
        output::write_png_with(args.out, &image, &provenance)?;
        Ok(Outcome::Written(start.elapsed()))
    })();
    (result.unwrap_or_else(Outcome::Failed), inputs, before)
}

/// Whether an event is a change (reading a file is an event too).
pub(super) fn changes(e: &notify::Event) -> bool {
    !matches!(e.kind, notify::EventKind::Access(_))
}

/// The absolute form of a path, as the watcher reports it.
pub(super) fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

pub fn run(args: &Watch) -> anyhow::Result<()> {
    let mut renderer = Renderer::new(&args.device.options(shadelab::ResolveMethod::Subpass))?;
    let (tx, rx) = mpsc::channel();
    let mut watcher = notify::recommended_watcher(move |event| {
        // The receiver outlives the watcher; a send cannot fail but at exit.
        let _ = tx.send(event);
    })?;
    let mut folders = Folders {
        watched: std::collections::HashMap::new(),
    };
    let mut inputs: Vec<PathBuf> = vec![args.scene.to_path_buf()];
    let mut renders = 0u32;
    loop {
        let (result, read, seen) = render_once(args, &mut renderer, &inputs);
        inputs = read;
        renders += 1;
        // Watch before reporting, and look again once watching: a change
        // made since the files were read would otherwise be missed.
        let wanted: Vec<PathBuf> = inputs.iter().map(|p| absolute(p)).collect();
        folders.add(&mut watcher, &wanted)?;
        let moved_since = stamps(&inputs) != seen;
        let moved_while = match &result {
            Outcome::Written(took) => {
                super::flush_warnings();
                errln!(
                    "[{}] rendered {} in {} ms",
                    now(),
                    args.out.display(),
                    took.as_millis()
                );
                false
            }
            Outcome::Failed(e) => {
                super::drop_warnings();
                errln!("[{}] error: {}", now(), super::error_text(e));
                false
            }
            Outcome::Moved => {
                errln!(
                    "[{}] an input changed while it was read; rendering again",
                    now()
                );
                true
            }
        };
        let retry = moved_while || moved_since;
        if args.exit_after.is_some_and(|n| renders >= n) {
            return Ok(());
        }
        let relevant = |event: &notify::Result<notify::Event>| {
            event
                .as_ref()
                .is_ok_and(|e| changes(e) && e.paths.iter().any(|p| wanted.contains(p)))
        };
        if !retry {
            // Wait for a change to one of the inputs.
            // Events that are no change to an input (a viewer reading the
            // output beside them) do not put the poll off: it runs every
            // POLL whatever arrives. The poll compares with the inputs as
            // they were read for the render: an edit made since (before a
            // new folder's watch was set up, so with no event) is seen.
            let mut poll_at = Instant::now() + POLL;
            loop {
                let left = poll_at.saturating_duration_since(Instant::now());
                match rx.recv_timeout(left) {
                    Ok(event) if relevant(&event) => break,
                    Ok(_) if Instant::now() < poll_at => {}
                    Ok(_) | Err(mpsc::RecvTimeoutError::Timeout) => {
                        if folders.refresh(&mut watcher) || stamps(&inputs) != seen {
                            break;
                        }
                        poll_at = Instant::now() + POLL;
                    }
                    Err(e) => return Err(e.into()),
                }
            }
        }
        // Then for the inputs to be still: no change to them for QUIET, and
        // the same sizes and times on both sides of it.
        loop {
            let before = stamps(&inputs);
            let mut quiet_from = Instant::now();
            while let Some(left) = QUIET.checked_sub(quiet_from.elapsed()) {
                match rx.recv_timeout(left) {
                    Ok(event) if relevant(&event) => quiet_from = Instant::now(),
                    Ok(_) => {}
                    Err(mpsc::RecvTimeoutError::Timeout) => break,
                    Err(e) => return Err(e.into()),
                }
            }
            folders.refresh(&mut watcher);
            if stamps(&inputs) == before {
                break;
            }
        }
    }
}
