//! Format conversion, in one place: the Vulkan format each output format
//! renders to, bytes per texel, and the decoding of read-back colour and
//! depth texels into the host's image (`RenderedImage`).

use ash::vk;
use glam::DVec3;

use crate::modes::OutputFormat;
use crate::quantize::{self, expand_to_8};
use crate::rendered::RenderedImage;

/// Bytes per texel of the colour formats shadelab renders to.
pub fn texel_size(format: vk::Format) -> u64 {
    match format {
        vk::Format::R5G6B5_UNORM_PACK16 | vk::Format::R5G5B5A1_UNORM_PACK16 => 2,
        vk::Format::R16G16B16A16_UNORM => 8,
        _ => 4,
    }
}

/// Bytes per texel of a depth format, as copied to a buffer.
pub fn depth_texel_size(format: vk::Format) -> u64 {
    if format == vk::Format::D16_UNORM {
        2
    } else {
        4
    }
}

/// Depth values in 0..1 from texels of `format` copied to a buffer
/// (D24 keeps its value in the low 24 bits of each 32-bit word).
pub fn decode_depth(format: vk::Format, bytes: &[u8]) -> Vec<f32> {
    match format {
        vk::Format::D16_UNORM => bytes
            .chunks_exact(2)
            .map(|b| f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0)
            .collect(),
        vk::Format::D32_SFLOAT => bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect(),
        _ => bytes
            .chunks_exact(4)
            .map(|b| {
                (u32::from_le_bytes([b[0], b[1], b[2], b[3]]) & 0xFF_FFFF) as f32 / 16_777_215.0
            })
            .collect(),
    }
}

/// The alpha (0..1) of each pixel of a resolved multisampled target: the
/// fraction of its samples drawn (the clear alpha is 0 and every draw
/// writes 1).
pub fn resolved_alpha(format: vk::Format, texels: &[u8]) -> Vec<f64> {
    match format {
        vk::Format::R8G8B8A8_UNORM => texels
            .chunks_exact(4)
            .map(|t| f64::from(t[3]) / 255.0)
            .collect(),
        vk::Format::R16G16B16A16_UNORM => texels
            .chunks_exact(8)
            .map(|t| f64::from(u16::from_le_bytes([t[6], t[7]])) / 65535.0)
            .collect(),
        other => unreachable!("multisampled targets have alpha; {other:?} does not"),
    }
}

/// The Vulkan format each output format renders to.
pub fn vk_format(format: OutputFormat) -> vk::Format {
    use vk::Format;
    match format {
        OutputFormat::Rgba8 => Format::R8G8B8A8_UNORM,
        OutputFormat::Rgb565 => Format::R5G6B5_UNORM_PACK16,
        OutputFormat::Rgb5a1 => Format::R5G5B5A1_UNORM_PACK16,
        OutputFormat::Rgba16 => Format::R16G16B16A16_UNORM,
    }
}

/// Fills `image.rgba` (8 bits, low depths expanded by bit replication) and,
/// for 16-bit output, `image.rgba16`, from the target's texels. A 16-bit
/// target standing in for an unsupported format is quantised here, dithering
/// covered pixels as the shader would.
pub fn decode(image: &mut RenderedImage, target: vk::Format, texels: &[u8], dither: bool) {
    use vk::Format;
    let bits = image.format.bits();
    let pixel = |levels: [u32; 3]| {
        [
            expand_to_8(levels[0], bits[0]),
            expand_to_8(levels[1], bits[1]),
            expand_to_8(levels[2], bits[2]),
            255,
        ]
    };
    let halves = || {
        texels
            .chunks_exact(2)
            .map(|b| u32::from(u16::from_le_bytes([b[0], b[1]])))
    };
    image.rgba = match target {
        Format::R8G8B8A8_UNORM => texels.to_vec(),
        Format::R5G6B5_UNORM_PACK16 => halves()
            .flat_map(|v| pixel([v >> 11, (v >> 5) & 63, v & 31]))
            .collect(),
        Format::R5G5B5A1_UNORM_PACK16 => halves()
            .flat_map(|v| pixel([v >> 11, (v >> 6) & 31, (v >> 1) & 31]))
            .collect(),
        _ => {
            let wide: Vec<u16> = halves().map(|v| v as u16).collect();
            let width = image.width as usize;
            let covered = image.coverage();
            let out = wide
                .chunks_exact(4)
                .enumerate()
                .flat_map(|(i, p)| {
                    if image.format == OutputFormat::Rgba16 {
                        return pixel([p[0], p[1], p[2]].map(u32::from));
                    }
                    let c = DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) / 65535.0;
                    let d = dither && covered.as_ref().is_some_and(|c| c[i]);
                    pixel(quantize::quantize(c, i % width, i / width, image.format, d))
                })
                .collect();
            if image.format == OutputFormat::Rgba16 {
                image.rgba16 = Some(wide);
            }
            out
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A device that cannot render rgb565 renders 16 bits a channel; the host
    /// quantises by the shader's rule, so both paths agree.
    #[test]
    fn the_host_fallback_quantizes_like_the_shader() {
        let values = [0.0, 0.1234, 0.5, 0.77, 1.0];
        let mut texels = Vec::new();
        for v in values {
            for _ in 0..3 {
                texels.extend_from_slice(&((v * 65535.0f64).round() as u16).to_le_bytes());
            }
            texels.extend_from_slice(&u16::MAX.to_le_bytes());
        }
        let mut image = RenderedImage::from_rgba(5, 1, vec![0; 20]);
        image.format = OutputFormat::Rgb565;
        decode(&mut image, vk::Format::R16G16B16A16_UNORM, &texels, false);
        for (i, v) in values.iter().enumerate() {
            let levels = quantize::quantize(DVec3::splat(*v), i, 0, OutputFormat::Rgb565, false);
            assert_eq!(image.rgba[i * 4], expand_to_8(levels[0], 5), "{v}");
            assert_eq!(image.rgba[i * 4 + 1], expand_to_8(levels[1], 6), "{v}");
        }
        assert!(image.rgba16.is_none(), "only rgba16 output keeps 16 bits");
    }

    #[test]
    fn packed_texels_decode_by_their_bit_layouts() {
        // R5G6B5: r = 31, g = 0, b = 16; R5G5B5A1: r = 0, g = 31, b = 1, a = 1.
        let r565: u16 = (31 << 11) | 16;
        let r5551: u16 = (31 << 6) | (1 << 1) | 1;
        let mut image = RenderedImage::from_rgba(1, 1, vec![0; 4]);
        image.format = OutputFormat::Rgb565;
        decode(
            &mut image,
            vk::Format::R5G6B5_UNORM_PACK16,
            &r565.to_le_bytes(),
            false,
        );
        assert_eq!(image.rgba, [255, 0, expand_to_8(16, 5), 255]);
        image.format = OutputFormat::Rgb5a1;
        decode(
            &mut image,
            vk::Format::R5G5B5A1_UNORM_PACK16,
            &r5551.to_le_bytes(),
            false,
        );
        assert_eq!(image.rgba, [0, 255, expand_to_8(1, 5), 255]);
    }
}
