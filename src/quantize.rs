//! Colour depth on the CPU side: the sRGB encoding, ordered dithering and
//! quantisation rules the fragment shader applies (`glsl/output.glsl`), used
//! by the references and by the host fallback for devices that cannot render
//! to a format; and the bit replication that expands low-depth values to 8
//! bits for PNG files.

use glam::DVec3;

use crate::color;
use crate::modes::{ColorSpace, OutputFormat};

/// The 4x4 Bayer matrix: an ordered-dither threshold in (0, 1) for pixel (x, y).
pub fn bayer4(x: usize, y: usize) -> f64 {
    const M: [[u8; 4]; 4] = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];
    (f64::from(M[y & 3][x & 3]) + 0.5) / 16.0
}

/// The stored value of lighting result `c` (0..1): encoded as the colour space says.
pub fn encode(c: DVec3, space: ColorSpace) -> DVec3 {
    match space {
        ColorSpace::Linear => c,
        ColorSpace::Srgb => color::linear_to_srgb(c),
    }
}

/// The levels `c` (already encoded) is stored as in `format` at pixel (x, y):
/// round to nearest, after a Bayer offset of up to half a level either way when dithering.
pub fn quantize(c: DVec3, x: usize, y: usize, format: OutputFormat, dither: bool) -> [u32; 3] {
    let offset = if dither { bayer4(x, y) - 0.5 } else { 0.0 };
    let levels = format.levels();
    let v = [c.x, c.y, c.z];
    std::array::from_fn(|k| {
        let l = f64::from(levels[k]);
        ((v[k] + offset / l).clamp(0.0, 1.0) * l).round() as u32
    })
}

/// A `bits`-bit level as 16 bits, exactly where it can be (level x 65535
/// / (2^bits - 1), rounded): 8-bit 255 is 65535, 5-bit 16 is 33825.
pub fn expand_to_16(level: u32, bits: u32) -> u16 {
    if bits >= 16 {
        return level as u16;
    }
    ((f64::from(level) * 65535.0 / f64::from((1u32 << bits) - 1)).round()) as u16
}

/// A `bits`-bit level as 8 bits: bit replication for fewer than 8 bits
/// (so 0 stays 0 and the top level becomes 255), rounding for more.
pub fn expand_to_8(level: u32, bits: u32) -> u8 {
    match bits {
        8 => level as u8,
        b if b < 8 => {
            let mut v = level << (8 - b);
            let mut shift = b;
            while shift < 8 {
                v |= v >> shift;
                shift *= 2;
            }
            (v & 0xFF) as u8
        }
        b => ((f64::from(level) * 255.0 / f64::from((1u32 << b) - 1)).round()) as u8,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bit_replication_expands_levels_to_the_full_range() {
        assert_eq!(expand_to_8(0, 5), 0);
        assert_eq!(expand_to_8(31, 5), 255);
        assert_eq!(expand_to_8(16, 5), 0b1000_0100);
        assert_eq!(expand_to_8(63, 6), 255);
        assert_eq!(expand_to_8(32, 6), 0b1000_0010);
        assert_eq!(expand_to_8(65535, 16), 255);
        // Replication keeps levels distinct and ordered.
        let v: Vec<u8> = (0..32).map(|l| expand_to_8(l, 5)).collect();
        assert!(v.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn quantisation_rounds_to_the_nearest_level_and_dither_averages_out() {
        let c = DVec3::new(0.5, 0.5, 0.5);
        assert_eq!(quantize(c, 0, 0, OutputFormat::Rgb565, false), [16, 32, 16]);
        assert_eq!(
            quantize(DVec3::ONE, 3, 1, OutputFormat::Rgb565, true),
            [31, 63, 31]
        );
        // A value a quarter of the way between two 5-bit levels dithers to the
        // upper level in a quarter of a 4x4 tile.
        let v = (10.0 + 0.25) / 31.0;
        let upper = (0..16)
            .filter(|i| {
                quantize(DVec3::splat(v), i % 4, i / 4, OutputFormat::Rgb5a1, true)[0] == 11
            })
            .count();
        assert_eq!(upper, 4);
        let mean: f64 = (0..16)
            .map(|i| {
                f64::from(quantize(DVec3::splat(v), i % 4, i / 4, OutputFormat::Rgb5a1, true)[0])
            })
            .sum::<f64>()
            / 16.0;
        assert!((mean - 10.25).abs() < 1e-12);
    }
}
