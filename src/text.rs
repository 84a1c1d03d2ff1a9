//! Text drawn into images (gallery labels and headings) with ab_glyph and a
//! font that ships inside a crate (Ubuntu Light, from epaint_default_fonts),
//! so no system font is needed.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};

use crate::rendered::RenderedImage;

fn font() -> FontRef<'static> {
    FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT).expect("the bundled font parses")
}

/// The advance width of `text` at `px` pixels.
pub fn width(text: &str, px: f32) -> f32 {
    let font = font();
    let scaled = font.as_scaled(PxScale::from(px));
    let mut w = 0.0;
    let mut previous = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            w += scaled.kern(p, id);
        }
        w += scaled.h_advance(id);
        previous = Some(id);
    }
    w
}

/// The smallest size `fit` shrinks text to, as a fraction of the size asked
/// for, before it abbreviates instead.
const MIN_SHRINK: f32 = 0.6;

/// `text` made to fit `max_width` pixels: as it is at `px` where it fits,
/// else shrunk (down to `MIN_SHRINK` of `px`), else shortened at that size
/// with a trailing "…" (down to one character and the ellipsis). Returns
/// the text and the size to draw it at.
pub fn fit(text: &str, px: f32, max_width: f32) -> (String, f32) {
    let w = width(text, px);
    if w <= max_width {
        return (text.to_owned(), px);
    }
    let shrunk = px * (max_width / w);
    if shrunk >= px * MIN_SHRINK {
        return (text.to_owned(), shrunk);
    }
    let small = px * MIN_SHRINK;
    let chars: Vec<char> = text.chars().collect();
    for keep in (1..chars.len()).rev() {
        let short: String = chars[..keep]
            .iter()
            .collect::<String>()
            .trim_end()
            .to_owned()
            + "…";
        if width(&short, small) <= max_width {
            return (short, small);
        }
    }
    let one: String = chars.iter().take(1).collect::<String>() + "…";
    let size = small.min(px * max_width / width(&one, px).max(1e-3));
    (one, size)
}

/// Calls `pixel(x, y, coverage)` for every pixel the glyphs of `text` at
/// `px` pixels cover, the pen starting at `left` on the baseline `baseline`:
/// advances, kerning and each glyph's own bearing, as the font gives them.
fn for_each_pixel(
    text: &str,
    px: f32,
    left: f32,
    baseline: f32,
    mut pixel: impl FnMut(i64, i64, f32),
) {
    let font = font();
    let scaled = font.as_scaled(PxScale::from(px));
    let mut x = left;
    let mut previous = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            x += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(PxScale::from(px), ab_glyph::point(x, baseline));
        x += scaled.h_advance(id);
        previous = Some(id);
        let Some(outline) = font.outline_glyph(glyph) else {
            continue;
        };
        let bounds = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            pixel(
                bounds.min.x as i64 + i64::from(gx),
                bounds.min.y as i64 + i64::from(gy),
                coverage.clamp(0.0, 1.0),
            );
        });
    }
}

/// Text rendered into its own box: `width` x `height` coverage values
/// (row by row), the box from the pen's start to its end and from the
/// font's ascent to its descent.
pub struct Raster {
    pub width: u32,
    pub height: u32,
    pub coverage: Vec<f32>,
}

/// Renders `text` at `px` pixels into a `Raster` (for drawing it elsewhere,
/// turned: the study's charts).
pub fn rasterize(text: &str, px: f32) -> Raster {
    let font = font();
    let scaled = font.as_scaled(PxScale::from(px));
    let (ascent, descent) = (scaled.ascent(), scaled.descent());
    let width = width(text, px).ceil().max(0.0) as u32;
    let height = (ascent - descent).ceil().max(0.0) as u32;
    let mut coverage = vec![0.0f32; (width * height) as usize];
    for_each_pixel(text, px, 0.0, ascent, |x, y, c| {
        if x >= 0 && y >= 0 && x < i64::from(width) && y < i64::from(height) {
            let i = y as usize * width as usize + x as usize;
            coverage[i] = coverage[i].max(c);
        }
    });
    Raster {
        width,
        height,
        coverage,
    }
}

/// Draws `text` centred on `centre_x`, its top at `top`, blending `colour` by coverage.
pub fn draw_centred(
    image: &mut RenderedImage,
    text: &str,
    centre_x: f32,
    top: f32,
    px: f32,
    color: [u8; 3],
) {
    let ascent = font().as_scaled(PxScale::from(px)).ascent();
    let left = centre_x - width(text, px) / 2.0;
    let (w, h) = (i64::from(image.width), i64::from(image.height));
    for_each_pixel(text, px, left, top + ascent, |px, py, a| {
        if px < 0 || py < 0 || px >= w || py >= h {
            return;
        }
        let i = (py as usize * image.width as usize + px as usize) * 4;
        for (channel, &ink) in image.rgba[i..i + 3].iter_mut().zip(&color) {
            let (under, over) = (f32::from(*channel), f32::from(ink));
            *channel = (under + (over - under) * a).round() as u8;
        }
        // A 16-bit image (the gallery's colour-depth comparison) gets the
        // same ink in its 16 bits.
        if let Some(wide) = &mut image.rgba16 {
            for (channel, &ink) in wide[i..i + 3].iter_mut().zip(&color) {
                let (under, over) = (f32::from(*channel), f32::from(ink) * 257.0);
                *channel = (under + (over - under) * a).round() as u16;
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_and_measured() {
        let mut image = RenderedImage::from_rgba(80, 20, vec![0; 80 * 20 * 4]);
        assert!(width("emerald", 14.0) > width("jade", 14.0));
        draw_centred(&mut image, "emerald", 40.0, 2.0, 14.0, [255, 255, 255]);
        let lit: Vec<u32> = (0..80 * 20)
            .filter(|i| image.rgba[*i as usize * 4] > 128)
            .collect();
        assert!(lit.len() > 20, "some pixels are inked");
        // Centred: the inked columns straddle x = 40.
        let xs: Vec<u32> = lit.iter().map(|i| i % 80).collect();
        assert!(*xs.iter().min().unwrap() < 30 && *xs.iter().max().unwrap() > 50);
    }
}
