//! The value types the scene, the Vulkan layer and the image writers share:
//! the colour depth, the colour space, the shading method and the
//! interpolation. Data only, below all three: `vk/`, `output`, `quantize`
//! and `rendered` take these from here and nothing from `scene`
//! (`tests/structure.rs` holds that). The scene file names them as its
//! keys do (`scene::schema` re-exports them).

use serde::Deserialize;

/// The colour depth of the image (lecture: "Color Depth").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum OutputFormat {
    /// 8 bits a channel: 24-bit colour in 32 bits (the default).
    Rgba8,
    /// 5, 6 and 5 bits: 16-bit colour.
    Rgb565,
    /// 5 bits a channel and 1 of alpha: 15-bit colour.
    Rgb5a1,
    /// 16 bits a channel, written as a 16-bit PNG.
    Rgba16,
}

impl OutputFormat {
    pub const ALL: [OutputFormat; 4] = [
        OutputFormat::Rgba8,
        OutputFormat::Rgb565,
        OutputFormat::Rgb5a1,
        OutputFormat::Rgba16,
    ];

    /// Bits of R, G and B.
    pub fn bits(self) -> [u32; 3] {
        match self {
            OutputFormat::Rgba8 => [8, 8, 8],
            OutputFormat::Rgb565 => [5, 6, 5],
            OutputFormat::Rgb5a1 => [5, 5, 5],
            OutputFormat::Rgba16 => [16, 16, 16],
        }
    }

    /// The largest value of each of R, G and B: 2^bits - 1.
    pub fn levels(self) -> [u32; 3] {
        self.bits().map(|b| (1u32 << b) - 1)
    }

    pub fn name(self) -> &'static str {
        match self {
            OutputFormat::Rgba8 => "rgba8",
            OutputFormat::Rgb565 => "rgb565",
            OutputFormat::Rgb5a1 => "rgb5a1",
            OutputFormat::Rgba16 => "rgba16",
        }
    }
}

/// How the lighting result is stored: as is (legacy OpenGL, for which the
/// material table was made), or taken as linear light and encoded as sRGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum ColorSpace {
    Linear,
    Srgb,
}

/// Flat, Gouraud or Phong shading (lecture: "Polygon Shading").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Shading {
    Flat,
    Gouraud,
    Phong,
}

impl Shading {
    pub const ALL: [Shading; 3] = [Shading::Flat, Shading::Gouraud, Shading::Phong];

    pub fn name(self) -> &'static str {
        match self {
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        }
    }
}

/// How attributes are interpolated across a triangle: perspective-correct, or
/// linearly in screen space (the lecture's scan-line interpolation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    Perspective,
    Screen,
}
