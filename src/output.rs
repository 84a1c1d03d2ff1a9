//! Image files. A PNG is encoded in memory, written to a temporary file beside
//! the target and renamed over it, so a failed or interrupted run never leaves
//! a partial file.

use std::io::Write;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::modes::ColorSpace;
use crate::rendered::RenderedImage;

/// Checks, before any rendering is done, that `path` names a PNG file in
/// a folder that exists and can be written, and that it is none of the
/// files the run reads (`inputs`: `render s.png -o s.png` must not replace
/// the scene).
pub fn check_png_path(path: &Path, inputs: &[&Path]) -> Result<()> {
    let is_png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(Error::Usage(format!(
            "{}: output must be a .png file",
            path.display()
        )));
    }
    check_writable(path)?;
    check_not_input(path, inputs)
}

/// Refuses an output that is one of the run's inputs (the same file under
/// any name, hard links included).
pub fn check_not_input(path: &Path, inputs: &[&Path]) -> Result<()> {
    if inputs.iter().any(|input| same_file(path, input)) {
        return Err(Error::Usage(format!(
            "{}: the output would replace an input of this run",
            path.display()
        )));
    }
    Ok(())
}

/// Whether writing `a` and `b` would write one file: the same existing
/// file, or the same name in the same folder (for files not made yet). A
/// folder not made yet is placed from its nearest existing ancestor, its
/// `.` and `..` taken as written (as `create_dir_all` will make it).
pub fn same_destination(a: &Path, b: &Path) -> bool {
    let place = |p: &Path| Some((folder_place(p.parent()?)?, p.file_name()?.to_owned()));
    same_file(a, b) || place(a).is_some_and(|x| Some(x) == place(b))
}

/// Where folder `f` is or will be: its canonical path, or its nearest
/// existing ancestor's with the rest joined on as written.
fn folder_place(f: &Path) -> Option<std::path::PathBuf> {
    let f = if f.as_os_str().is_empty() {
        Path::new(".")
    } else {
        f
    };
    if let Ok(found) = std::fs::canonicalize(f) {
        return Some(found);
    }
    let mut place = folder_place(f.parent()?)?;
    match f.components().next_back()? {
        std::path::Component::Normal(name) => place.push(name),
        std::path::Component::ParentDir => {
            place.pop();
        }
        _ => {}
    }
    Some(place)
}

/// Whether two paths name one existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// The folder `path` will be written in: it must exist, and a file can be
/// created there (tried with a temporary file, removed again); and `path`
/// must not be a folder, which the final rename could not replace (a run
/// that writes several files would have replaced the others by then).
pub fn check_writable(path: &Path) -> Result<()> {
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(Error::Usage(format!(
            "{}: is a folder, not a file to write",
            path.display()
        )));
    }
    let dir = folder_of(path);
    if !dir.is_dir() {
        return Err(Error::Usage(format!(
            "{}: the folder {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    let (temp, file) = create_temp(dir).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    drop(file);
    let _ = std::fs::remove_file(temp);
    Ok(())
}

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Creates a new file of a random, short name in `dir`: exclusively, so an
/// existing file or a planted symbolic link is never opened, and short, so
/// a valid long output name still leaves room for it.
fn create_temp(dir: &Path) -> std::io::Result<(PathBuf, std::fs::File)> {
    use std::hash::{BuildHasher, Hasher};
    use std::os::unix::fs::OpenOptionsExt;
    let mut last = None;
    for attempt in 0u32..16 {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u32(std::process::id());
        h.write_u32(attempt);
        if let Ok(t) = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
            h.write_u128(t.as_nanos());
        }
        let temp = dir.join(format!(".shadelab-{:016x}.tmp", h.finish()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW)
            .mode(0o644)
            .open(&temp)
        {
            Ok(f) => return Ok((temp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.expect("sixteen attempts"))
}

/// Writes an RGB PNG (the alpha channel is always 1) atomically: 16 bits a
/// channel for 16-bit output, else 8 (low depths already expanded by bit replication).
pub fn write_png(path: &Path, image: &RenderedImage) -> Result<()> {
    write_atomically(path, &encode_png(path, image)?)
}

/// `write_png` with the image's provenance in it.
pub fn write_png_with(path: &Path, image: &RenderedImage, provenance: &Provenance) -> Result<()> {
    write_atomically(path, &encode_png_with(path, image, provenance)?)
}

/// Writes `bytes` to a new temporary file in `path`'s folder, then renames
/// it to `path`, so a failed run never leaves a partial file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_all_atomically(&[(path, bytes)])
}

/// Writes several files, all or none: each goes to a temporary file first,
/// and only when every one is complete are they renamed into place.
pub fn write_all_atomically(files: &[(&Path, &[u8])]) -> Result<()> {
    let mut temps: Vec<PathBuf> = Vec::new();
    let result = (|| {
        for (path, bytes) in files {
            let io = |source| Error::Io {
                path: path.to_path_buf(),
                source,
            };
            if path.file_name().is_none() {
                return Err(Error::Usage(format!("{}: not a file name", path.display())));
            }
            let (temp, mut f) = create_temp(folder_of(path)).map_err(io)?;
            temps.push(temp);
            f.write_all(bytes).and_then(|()| f.sync_all()).map_err(io)?;
        }
        for ((path, _), temp) in files.iter().zip(&temps) {
            std::fs::rename(temp, path).map_err(|source| Error::Io {
                path: path.to_path_buf(),
                source,
            })?;
        }
        Ok(())
    })();
    if result.is_err() {
        for temp in &temps {
            let _ = std::fs::remove_file(temp);
        }
    }
    result
}

/// The encoded PNG of an image (see `write_png`).
pub fn encode_png(path: &Path, image: &RenderedImage) -> Result<Vec<u8>> {
    encode_png_with(path, image, &Provenance::default())
}

/// How an image was made, written into it as PNG text (iTXt) chunks.
#[derive(Debug, Clone, Default)]
pub struct Provenance {
    /// How the lighting result was stored (`None` for an image that is not
    /// one, such as a difference image).
    pub color_space: Option<ColorSpace>,
    /// The scene file (the PNG `Source` keyword).
    pub scene: Option<String>,
    /// The command line that made it (the PNG `Comment` keyword).
    pub options: Option<String>,
}

impl Provenance {
    fn chunks(&self) -> Vec<(&'static str, String)> {
        let mut chunks = vec![(
            "Software",
            format!("shadelab {}", env!("CARGO_PKG_VERSION")),
        )];
        if let Some(c) = self.color_space {
            let text = match c {
                ColorSpace::Linear => {
                    "linear: the lighting result stored as is, as legacy OpenGL sent it to the display"
                }
                ColorSpace::Srgb => "srgb: the lighting result encoded with the sRGB transfer function",
            };
            chunks.push(("shadelab:color-space", text.to_owned()));
        }
        if let Some(s) = &self.scene {
            chunks.push(("Source", s.clone()));
        }
        if let Some(o) = &self.options {
            chunks.push(("Comment", o.clone()));
        }
        chunks
    }
}

/// Encodes an image as PNG: 8 or 16 bits a channel (`rgba16`), RGB, with an
/// sRGB chunk (both colour spaces are meant to be shown as sRGB values; no
/// gAMA 1.0, which would make viewers brighten a linear image) and the
/// provenance as text chunks.
pub fn encode_png_with(
    path: &Path,
    image: &RenderedImage,
    provenance: &Provenance,
) -> Result<Vec<u8>> {
    // RGB, or RGBA where alpha was asked for.
    let channels = if image.alpha { 4 } else { 3 };
    let (bytes, depth) = match &image.rgba16 {
        Some(wide) => (
            wide.chunks_exact(4)
                .flat_map(|p| p[..channels].iter().flat_map(|v| v.to_be_bytes()))
                .collect::<Vec<u8>>(),
            png::BitDepth::Sixteen,
        ),
        None => (
            image
                .rgba
                .chunks_exact(4)
                .flat_map(|p| p[..channels].iter().copied())
                .collect(),
            png::BitDepth::Eight,
        ),
    };
    let bad =
        |e: png::EncodingError| Error::Usage(format!("{}: cannot encode PNG: {e}", path.display()));
    let mut encoded = Vec::new();
    let mut encoder = png::Encoder::new(&mut encoded, image.width, image.height);
    encoder.set_color(if image.alpha {
        png::ColorType::Rgba
    } else {
        png::ColorType::Rgb
    });
    encoder.set_depth(depth);
    // What the image crate's encoder chose before: fast deflate, adaptive filters.
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Adaptive);
    encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    for (keyword, text) in provenance.chunks() {
        encoder
            .add_itxt_chunk(keyword.to_owned(), text)
            .map_err(bad)?;
    }
    let mut writer = encoder.write_header().map_err(bad)?;
    writer.write_image_data(&bytes).map_err(bad)?;
    writer.finish().map_err(bad)?;
    Ok(encoded)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_destination_is_placed_through_folders_not_made_yet() {
        let file = crate::testing::temp_file("grid.png", "");
        let dir = file.parent().unwrap();
        assert!(same_destination(
            &dir.join("grid.png"),
            &dir.join("./grid.png")
        ));
        // `new` does not exist: new/.. is `dir` once made.
        assert!(same_destination(&dir.join("new/../grid.png"), &file));
        assert!(same_destination(
            &dir.join("new/../cell.png"),
            &dir.join("cell.png")
        ));
        assert!(!same_destination(&dir.join("new/grid.png"), &file));
        assert!(!same_destination(&dir.join("cell.png"), &file));
    }
}
