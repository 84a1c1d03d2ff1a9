//! Image files. A PNG is encoded in memory, written to a temporary file beside
//! the target and renamed over it, so a failed or interrupted run never leaves
//! a partial file.

use std::io::Write;

use image::ImageEncoder;
use std::path::Path;

use crate::error::{Error, Result};
use crate::rendered::RenderedImage;

/// Checks that `path` names a PNG file, before any rendering is done.
pub fn check_png_path(path: &Path) -> Result<()> {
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
    Ok(())
}

/// Writes an RGB PNG (the alpha channel is always 1) atomically: 16 bits a
/// channel for 16-bit output, else 8 (low depths already expanded by bit replication).
pub fn write_png(path: &Path, image: &RenderedImage) -> Result<()> {
    let (bytes, color_type) = match &image.rgba16 {
        Some(wide) => {
            let rgb: Vec<u16> = wide
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            (
                bytemuck::cast_slice(&rgb).to_vec(),
                image::ExtendedColorType::Rgb16,
            )
        }
        None => {
            let rgb: Vec<u8> = image
                .rgba
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            (rgb, image::ExtendedColorType::Rgb8)
        }
    };
    let mut encoded = Vec::new();
    image::codecs::png::PngEncoder::new(&mut encoded)
        .write_image(&bytes, image.width, image.height, color_type)
        .map_err(|e| Error::Usage(format!("{}: cannot encode PNG: {e}", path.display())))?;
    write_atomically(path, &encoded)
}

/// Writes `bytes` to a temporary file in `path`'s folder, then renames it to `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| Error::Usage(format!("{}: not a file name", path.display())))?;
    let temp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&temp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&temp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result.map_err(io)
}
