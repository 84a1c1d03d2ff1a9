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

/// Text without the UTF-8 byte-order mark some editors write first
/// (Notepad, some exporters): it is no part of the first line.
pub fn skip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// `skip_bom` for bytes that may be text (a PLY header).
pub fn skip_bom_bytes(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes)
}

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
            format!("{kind}: {} {what} must be a regular file", article(what)),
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

/// "a" or "an", as `word` begins.
fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// The most pixels a PNG read may have: an environment image's largest,
/// 16384 a side (renders larger than that are written, not read back).
pub const MAX_PNG_PIXELS: u64 = 16384 * 16384;

/// A PNG file as 8-bit RGBA (16-bit channels keep their high byte, grey and
/// RGB gain opaque alpha), for comparing images and as environments. Its
/// size is checked against 65536 a side and `MAX_PNG_PIXELS` before it is
/// decoded, so a small file claiming a huge image is refused rather than
/// allocated.
pub fn read_png(path: &Path) -> Result<crate::RenderedImage> {
    read_as(path, Some(image::ImageFormat::Png))
}

/// A PNG or JPEG file (by its content), as `read_png` reads a PNG: what
/// texture maps are stored as.
pub fn read_image(path: &Path) -> Result<crate::RenderedImage> {
    read_as(path, None)
}

/// An image of `format`, or (`None`) a PNG or JPEG as its first bytes say.
fn read_as(path: &Path, format: Option<image::ImageFormat>) -> Result<crate::RenderedImage> {
    decode_image(path, read_bytes(path, "image", MAX_IMAGE_BYTES)?, format)
}

/// `bytes` (of `path`, or held in it) decoded as `read_as` reads a file.
pub fn decode_image(
    path: &Path,
    bytes: Vec<u8>,
    format: Option<image::ImageFormat>,
) -> Result<crate::RenderedImage> {
    let what = if format.is_some() {
        "PNG"
    } else {
        "PNG or JPEG"
    };
    let bad = |e: image::ImageError| {
        Error::Usage(format!("{}: not a readable {what}: {e}", path.display()))
    };
    let format = match format {
        Some(f) => f,
        None => match image::guess_format(&bytes) {
            Ok(f @ (image::ImageFormat::Png | image::ImageFormat::Jpeg)) => f,
            Ok(f) => {
                return Err(Error::Usage(format!(
                    "{}: a {f:?} image; textures are read from PNG and JPEG files",
                    path.display()
                )))
            }
            Err(e) => return Err(bad(e)),
        },
    };
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(bytes), format);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(65536);
    limits.max_image_height = Some(65536);
    // At most MAX_PNG_PIXELS, read from the header before anything is
    // decoded; the decoder may then take what that many 16-bit RGBA pixels
    // need (2 GiB), and the RGBA8 copy 1 GiB more.
    limits.max_alloc = Some(MAX_PNG_PIXELS * 8);
    reader.limits(limits);
    let decoder = reader.into_decoder().map_err(bad)?;
    let (width, height) = image::ImageDecoder::dimensions(&decoder);
    if u64::from(width) * u64::from(height) > MAX_PNG_PIXELS {
        return Err(Error::Usage(format!(
            "{}: {width}x{height} pixels is more than the {MAX_PNG_PIXELS} (16384 x 16384) \
             shadelab reads",
            path.display()
        )));
    }
    let image = image::DynamicImage::from_decoder(decoder)
        .map_err(bad)?
        .into_rgba8();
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
        let e = read_bytes(dir, "image", 100).unwrap_err().to_string();
        assert!(
            e.ends_with("a folder: an image must be a regular file"),
            "{e}"
        );
        let e = read_text(Path::new("/dev/zero"), "scene", 100).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }

    /// The PNG chunk checksum (CRC-32, ISO 3309).
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for b in bytes {
            crc ^= u32::from(*b);
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    /// Images larger than the image crate's default 512 MiB decode (a sweep
    /// found a 16384 x 16384 RGB environment image refused).
    #[test]
    fn pngs_over_half_a_gibibyte_decoded_are_read() {
        let (width, height) = (16384u32, 10923u32); // 537 MB of RGB
        let p = crate::testing::temp_file("big.png", "");
        let file = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
        let mut encoder = png::Encoder::new(file, width, height);
        encoder.set_color(png::ColorType::Rgb);
        let mut writer = encoder.write_header().unwrap();
        let row = vec![7u8; 3 * width as usize];
        let mut stream = writer.stream_writer().unwrap();
        for _ in 0..height {
            std::io::Write::write_all(&mut stream, &row).unwrap();
        }
        stream.finish().unwrap();
        writer.finish().unwrap();
        let image = read_png(&p).unwrap();
        assert_eq!((image.width, image.height), (width, height));
        assert_eq!(&image.rgba[..4], &[7, 7, 7, 255]);
        std::fs::remove_file(&p).unwrap();
        // A small file claiming 65536 x 32768 grey pixels (2 GiB to decode,
        // 8 GiB as RGBA) is refused from its header: a 1 x 1 PNG with its
        // header's size (bytes 16..24) and checksum written anew.
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, 1, 1);
        encoder.set_color(png::ColorType::Grayscale);
        encoder
            .write_header()
            .unwrap()
            .write_image_data(&[0])
            .unwrap();
        bytes[16..20].copy_from_slice(&65536u32.to_be_bytes());
        bytes[20..24].copy_from_slice(&32768u32.to_be_bytes());
        let crc = crc32(&bytes[12..29]);
        bytes[29..33].copy_from_slice(&crc.to_be_bytes());
        let p = crate::testing::temp_file("claims.png", "");
        std::fs::write(&p, &bytes).unwrap();
        let e = read_png(&p).unwrap_err().to_string();
        assert!(e.contains("65536x32768 pixels is more than"), "{e}");
    }

    #[test]
    fn text_that_is_not_utf8_is_located() {
        let p = crate::testing::temp_file("bad-utf8.txt", "");
        std::fs::write(&p, b"a = 1\nb = \xff\n").unwrap();
        let e = read_text(&p, "scene", 100).unwrap_err().to_string();
        assert!(e.ends_with(":2:5: the scene file is not UTF-8 text"), "{e}");
    }
}
