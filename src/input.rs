//! Reading input files, one way for every kind (scenes, meshes, material
//! files): only regular files are read (a FIFO would block for ever and
//! `/dev/zero` never ends), and no more than a stated limit, checked before
//! and while reading, so no input can hang the process or exhaust memory.

use std::io::Read;
use std::path::Path;

use crate::error::{Error, FileLoc, Result};

/// The largest scene file read (a scene is a few kilobytes).
pub const MAX_SCENE_BYTES: u64 = 16 << 20;
/// The largest mesh file read.
pub const MAX_MESH_BYTES: u64 = 512 << 20;
/// The largest material file (.toml or .mtl) read.
pub const MAX_MATERIAL_BYTES: u64 = 16 << 20;

/// Reads the UTF-8 text of `path`, a regular file of at most `limit` bytes;
/// `what` ("scene", "OBJ mesh", ...) names it in messages.
pub fn read_text(path: &Path, what: &str, limit: u64) -> Result<String> {
    let bytes = read_bytes(path, what, limit)?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(&e.into_bytes()[..at]).into_owned();
        Error::input(
            FileLoc::at_offset(path, &text, at),
            format!("the {what} file is not UTF-8 text"),
        )
    })
}

/// Reads the bytes of `path`, a regular file of at most `limit` bytes.
pub fn read_bytes(path: &Path, what: &str, limit: u64) -> Result<Vec<u8>> {
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file"
        };
        return Err(Error::input(
            FileLoc::file(path),
            format!("{kind}: a {what} must be a regular file"),
        ));
    }
    let too_big = || {
        Error::input(
            FileLoc::file(path),
            format!(
                "the {what} file is larger than the limit of {} MiB",
                limit >> 20
            ),
        )
    };
    if meta.len() > limit {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // The file may grow after the check: read one byte past the limit at most.
    std::fs::File::open(path)
        .map_err(io)?
        .take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(too_big());
    }
    Ok(bytes)
}

/// The largest PNG file `read_png` reads.
pub const MAX_IMAGE_BYTES: u64 = 1 << 30;

/// A PNG file as 8-bit RGBA (16-bit channels keep their high byte, grey and
/// RGB gain opaque alpha), for comparing images. Its size is checked against
/// 65536 a side before it is decoded, so a small file claiming a huge image
/// is refused rather than allocated.
pub fn read_png(path: &Path) -> Result<crate::RenderedImage> {
    let bytes = read_bytes(path, "image", MAX_IMAGE_BYTES)?;
    let bad =
        |e: image::ImageError| Error::Usage(format!("{}: not a readable PNG: {e}", path.display()));
    let mut reader =
        image::ImageReader::with_format(std::io::Cursor::new(bytes), image::ImageFormat::Png);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(65536);
    limits.max_image_height = Some(65536);
    reader.limits(limits);
    let image = reader.decode().map_err(bad)?.into_rgba8();
    let (width, height) = image.dimensions();
    Ok(crate::RenderedImage::from_rgba(
        width,
        height,
        image.into_raw(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_within_the_limit_are_read() {
        let p = crate::testing::temp_file("input.txt", "hello");
        assert_eq!(read_text(&p, "scene", 5).unwrap(), "hello");
        let e = read_text(&p, "scene", 4).unwrap_err().to_string();
        assert!(e.contains("larger than the limit"), "{e}");
        let dir = p.parent().unwrap();
        let e = read_text(dir, "scene", 100).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("a folder"), "{e}");
        let e = read_text(Path::new("/dev/zero"), "scene", 100).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }

    #[test]
    fn text_that_is_not_utf8_is_located() {
        let p = crate::testing::temp_file("bad-utf8.txt", "");
        std::fs::write(&p, b"a = 1\nb = \xff\n").unwrap();
        let e = read_text(&p, "scene", 100).unwrap_err().to_string();
        assert!(e.ends_with(":2:5: the scene file is not UTF-8 text"), "{e}");
    }
}
