//! Texture maps, in the fixed-function pipeline's terms: an image that
//! modulates a material's ambient and diffuse colours (GL_MODULATE with a
//! separate specular colour), read through a sampler (wrap and filter as
//! the file says), with a mip chain built at load.
//!
//! The mip chain and the sampling below are the CPU reference's: the GPU
//! receives the same levels (`Mips::levels`), so the two differ only in
//! the precision of their filtering and level of detail.
//!
//! Colour textures are sRGB-encoded images. With `color_space = "linear"`
//! (legacy OpenGL, which writes lighting values as they are) a texel is
//! used as stored, as OpenGL without sRGB textures uses it; with
//! `color_space = "srgb"` it is decoded to linear light before it is
//! filtered (the GPU's `_SRGB` formats), and the levels are averaged in
//! linear light.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DVec2, DVec3};

use crate::color::{srgb_decode, srgb_encode};
use crate::error::{Error, Result};

/// How texture coordinates outside 0..1 are read (`VkSamplerAddressMode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Wrap {
    #[default]
    Repeat,
    Clamp,
    Mirror,
}

impl Wrap {
    pub fn name(self) -> &'static str {
        match self {
            Wrap::Repeat => "repeat",
            Wrap::Clamp => "clamp",
            Wrap::Mirror => "mirror",
        }
    }
}

/// Nearest texel or bilinear (`VkFilter`, `VkSamplerMipmapMode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

impl Filter {
    pub fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Linear => "linear",
        }
    }
}

/// A sampler: wrap along u and v, the magnification and minification
/// filters, and the filter between mip levels (`None`: level 0 only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Sampler {
    pub wrap: [Wrap; 2],
    pub mag: Filter,
    pub min: Filter,
    pub mip: Option<Filter>,
}

impl Default for Sampler {
    /// Repeating and trilinear, as glTF leaves an unspecified sampler and
    /// viewers draw it.
    fn default() -> Self {
        Sampler {
            wrap: [Wrap::Repeat; 2],
            mag: Filter::Linear,
            min: Filter::Linear,
            mip: Some(Filter::Linear),
        }
    }
}

/// The largest side a texture may have (every Vulkan 1.3 device samples
/// 4096; lavapipe 16384).
pub const MAX_SIDE: u32 = 8192;

/// A texture image as read: RGBA, 8 bits a channel, rows from the top.
#[derive(Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

impl std::fmt::Debug for Image {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "Image({}x{})", self.width, self.height)
    }
}

impl Image {
    /// A PNG or JPEG file, at most `MAX_SIDE` a side.
    pub fn read(path: &Path) -> Result<Image> {
        Self::checked(path, crate::input::read_image(path)?)
    }

    /// A PNG or JPEG held in `bytes` (a glTF file's, named by `path`).
    pub fn decode(path: &Path, bytes: Vec<u8>) -> Result<Image> {
        Self::checked(path, crate::input::decode_image(path, bytes, None)?)
    }

    fn checked(path: &Path, image: crate::RenderedImage) -> Result<Image> {
        if image.width > MAX_SIDE || image.height > MAX_SIDE {
            return Err(Error::Usage(format!(
                "{} is {}x{}: a texture has at most {MAX_SIDE} texels a side",
                path.display(),
                image.width,
                image.height
            )));
        }
        Ok(Image {
            width: image.width,
            height: image.height,
            rgba: image.rgba,
        })
    }
}

/// Where a texture's image is: a file of its own, or inside a glTF file
/// (its `images[index]`, in a buffer or a data: URI).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Source {
    File(PathBuf),
    Embedded { file: PathBuf, image: usize },
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Source::File(p) => write!(f, "{}", p.display()),
            Source::Embedded { file, image } => write!(f, "{} images[{image}]", file.display()),
        }
    }
}

/// A texture a mesh file's material names, before its image is read.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureRef {
    pub source: Source,
    pub sampler: Sampler,
}

/// A material's texture: where its image is, how it is sampled, and the image.
#[derive(Debug, Clone)]
pub struct Texture {
    pub source: Source,
    pub sampler: Sampler,
    pub image: Arc<Image>,
}

impl PartialEq for Texture {
    fn eq(&self, other: &Self) -> bool {
        self.source == other.source
            && self.sampler == other.sampler
            && Arc::ptr_eq(&self.image, &other.image)
    }
}

impl Texture {
    pub fn read(path: &Path, sampler: Sampler) -> Result<Texture> {
        Ok(Texture {
            source: Source::File(path.to_owned()),
            sampler,
            image: Arc::new(Image::read(path)?),
        })
    }

    /// The bytes its mip chain takes on the device (4 a texel).
    pub fn device_bytes(&self) -> u64 {
        level_sizes(
            self.image.width,
            self.image.height,
            self.sampler.mip.is_some(),
        )
        .map(|(w, h)| 4 * u64::from(w) * u64::from(h))
        .sum()
    }
}

/// The sizes of a mip chain from `width` x `height` down to 1 x 1 (each
/// level half the last, rounded down, at least 1), or level 0 alone.
pub fn level_sizes(width: u32, height: u32, mips: bool) -> impl Iterator<Item = (u32, u32)> {
    let count = if mips {
        32 - width.max(height).max(1).leading_zeros()
    } else {
        1
    };
    (0..count).map(move |k| ((width >> k).max(1), (height >> k).max(1)))
}

/// One mip level: RGBA8 texels as the GPU stores them.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// A texture's mip chain, built once at load for one colour space.
#[derive(Debug, Clone, PartialEq)]
pub struct Mips {
    pub levels: Vec<Level>,
    /// Texels are sRGB-encoded and decoded when read (`color_space = "srgb"`).
    pub srgb: bool,
}

impl Mips {
    /// Level 0 is the image; each next level averages the texels of the
    /// last that its texel covers (2 x 2, or 3 along an odd side's last
    /// texel), in linear light when `srgb`. Alpha is not kept: every
    /// surface is opaque.
    pub fn build(texture: &Texture, srgb: bool) -> Mips {
        let image = &texture.image;
        let mut levels = vec![Level {
            width: image.width,
            height: image.height,
            rgba: image
                .rgba
                .chunks_exact(4)
                .flat_map(|t| [t[0], t[1], t[2], 255])
                .collect(),
        }];
        let decode = |v: u8| {
            let x = f64::from(v) / 255.0;
            if srgb {
                srgb_decode(x)
            } else {
                x
            }
        };
        let encode = |x: f64| {
            let y = if srgb { srgb_encode(x) } else { x };
            (y.clamp(0.0, 1.0) * 255.0).round() as u8
        };
        for (w, h) in level_sizes(image.width, image.height, texture.sampler.mip.is_some()).skip(1)
        {
            let last = levels.last().unwrap();
            let span = |i: u32, from: u32, to: u32| {
                let a = (u64::from(i) * u64::from(from) / u64::from(to)) as u32;
                let b = (u64::from(i + 1) * u64::from(from) / u64::from(to)) as u32;
                a..b.max(a + 1)
            };
            let mut rgba = Vec::with_capacity(4 * w as usize * h as usize);
            for y in 0..h {
                for x in 0..w {
                    let mut sum = DVec3::ZERO;
                    let mut n = 0.0;
                    for sy in span(y, last.height, h) {
                        for sx in span(x, last.width, w) {
                            let i = 4 * (sy as usize * last.width as usize + sx as usize);
                            let t = &last.rgba[i..i + 3];
                            sum += DVec3::new(decode(t[0]), decode(t[1]), decode(t[2]));
                            n += 1.0;
                        }
                    }
                    let c = sum / n;
                    rgba.extend_from_slice(&[encode(c.x), encode(c.y), encode(c.z), 255]);
                }
            }
            levels.push(Level {
                width: w,
                height: h,
                rgba,
            });
        }
        Mips { levels, srgb }
    }

    /// The texel (x, y) of level `k`, decoded, after wrapping.
    fn texel(&self, k: usize, [x, y]: [i64; 2], wrap: [Wrap; 2]) -> DVec3 {
        let level = &self.levels[k];
        let x = wrapped(x, level.width, wrap[0]);
        let y = wrapped(y, level.height, wrap[1]);
        let i = 4 * (y as usize * level.width as usize + x as usize);
        let t = &level.rgba[i..i + 3];
        let d = |v: u8| {
            let x = f64::from(v) / 255.0;
            if self.srgb {
                srgb_decode(x)
            } else {
                x
            }
        };
        DVec3::new(d(t[0]), d(t[1]), d(t[2]))
    }

    /// Level `k` at `uv` with `filter` (Vulkan's texel selection: nearest
    /// takes floor(u w); linear weighs the four texels around u w - 1/2).
    fn filtered(&self, k: usize, uv: DVec2, filter: Filter, wrap: [Wrap; 2]) -> DVec3 {
        let level = &self.levels[k];
        let p = uv * DVec2::new(f64::from(level.width), f64::from(level.height));
        match filter {
            Filter::Nearest => self.texel(k, [p.x.floor() as i64, p.y.floor() as i64], wrap),
            Filter::Linear => {
                let q = p - 0.5;
                let (i, j) = (q.x.floor(), q.y.floor());
                let (a, b) = (q.x - i, q.y - j);
                let (i, j) = (i as i64, j as i64);
                let t = |di, dj| self.texel(k, [i + di, j + dj], wrap);
                (t(0, 0) * (1.0 - a) + t(1, 0) * a) * (1.0 - b)
                    + (t(0, 1) * (1.0 - a) + t(1, 1) * a) * b
            }
        }
    }

    /// The texture at `uv`, where moving one pixel right and down moves
    /// the coordinate by `dx` and `dy`: the level of detail as Vulkan
    /// defines it (the longer of the two derivatives, in level-0 texels),
    /// magnified or minified, within a level or between two.
    pub fn sample(&self, sampler: &Sampler, uv: DVec2, dx: DVec2, dy: DVec2) -> DVec3 {
        if !uv.is_finite() {
            return DVec3::ZERO;
        }
        let base = &self.levels[0];
        let size = DVec2::new(f64::from(base.width), f64::from(base.height));
        let lod = lod(dx * size, dy * size);
        if lod <= 0.0 || self.levels.len() == 1 || sampler.mip.is_none() {
            let filter = if lod <= 0.0 { sampler.mag } else { sampler.min };
            return self.filtered(0, uv, filter, sampler.wrap);
        }
        let top = (self.levels.len() - 1) as f64;
        let lod = lod.min(top);
        match sampler.mip {
            Some(Filter::Nearest) => {
                // The nearest level: ceil(lod + 1/2) - 1.
                let k = ((lod + 0.5).ceil() - 1.0).max(0.0) as usize;
                self.filtered(k, uv, sampler.min, sampler.wrap)
            }
            _ => {
                let k = lod.floor();
                let f = lod - k;
                let lo = self.filtered(k as usize, uv, sampler.min, sampler.wrap);
                if f == 0.0 {
                    return lo;
                }
                let hi = self.filtered(k as usize + 1, uv, sampler.min, sampler.wrap);
                lo * (1.0 - f) + hi * f
            }
        }
    }
}

/// Vulkan's level of detail from the texel-space derivatives: log2 of the
/// longer of the two (the specification's exact rho).
pub fn lod(dx: DVec2, dy: DVec2) -> f64 {
    let rho = dx.length().max(dy.length());
    if rho > 0.0 {
        rho.log2()
    } else {
        f64::NEG_INFINITY
    }
}

/// Texel index `i` of a side of `n` after `wrap` (Vulkan's address modes).
fn wrapped(i: i64, n: u32, wrap: Wrap) -> u32 {
    let n = i64::from(n);
    let i = match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::Clamp => i.clamp(0, n - 1),
        Wrap::Mirror => {
            let m = i.rem_euclid(2 * n);
            if m < n {
                m
            } else {
                2 * n - 1 - m
            }
        }
    };
    i as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texture(width: u32, height: u32, texels: &[[u8; 3]], sampler: Sampler) -> Texture {
        Texture {
            source: Source::File(PathBuf::from("test.png")),
            sampler,
            image: Arc::new(Image {
                width,
                height,
                rgba: texels
                    .iter()
                    .flat_map(|t| [t[0], t[1], t[2], 255])
                    .collect(),
            }),
        }
    }

    #[test]
    fn wrap_modes_by_hand() {
        let n = 4;
        let repeat: Vec<u32> = (-5..6).map(|i| wrapped(i, n, Wrap::Repeat)).collect();
        assert_eq!(repeat, [3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1]);
        let clamp: Vec<u32> = (-2..6).map(|i| wrapped(i, n, Wrap::Clamp)).collect();
        assert_eq!(clamp, [0, 0, 0, 1, 2, 3, 3, 3]);
        let mirror: Vec<u32> = (-5..9).map(|i| wrapped(i, n, Wrap::Mirror)).collect();
        assert_eq!(mirror, [3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0]);
    }

    #[test]
    fn a_two_by_two_checker_filters_as_computed_by_hand() {
        let (b, w) = ([0, 0, 0], [255, 255, 255]);
        let t = texture(2, 2, &[b, w, w, b], Sampler::default());
        let mips = Mips::build(&t, false);
        assert_eq!(mips.levels.len(), 2);
        // The 1 x 1 level is the mean: 127.5 rounds to 128.
        assert_eq!(&mips.levels[1].rgba[..3], &[128, 128, 128]);
        let none = DVec2::ZERO;
        // Texel centres read exactly; the middle is the mean of four.
        let c = mips.sample(&t.sampler, DVec2::new(0.25, 0.25), none, none);
        assert_eq!(c, DVec3::ZERO);
        let c = mips.sample(&t.sampler, DVec2::new(0.5, 0.5), none, none);
        assert!((c - DVec3::splat(0.5)).abs().max_element() < 1e-12, "{c}");
        // A quarter texel right of the first centre: 3/4 black, 1/4 white.
        let c = mips.sample(&t.sampler, DVec2::new(0.375, 0.25), none, none);
        assert!((c.x - 0.25).abs() < 1e-12, "{c}");
        // Repeat: u = 1.25 is u = 0.25.
        let c = mips.sample(&t.sampler, DVec2::new(1.25, 0.25), none, none);
        assert_eq!(c, DVec3::ZERO);
        // One pixel covering two texels (lod 1): the last level alone.
        let dx = DVec2::new(1.0, 0.0);
        let c = mips.sample(&t.sampler, DVec2::new(0.25, 0.25), dx, DVec2::ZERO);
        assert!((c.x - 128.0 / 255.0).abs() < 1e-12, "{c}");
        // Half way between the levels (lod 1/2): the mean of the two.
        let dx = DVec2::new(2f64.sqrt() / 2.0, 0.0);
        let c = mips.sample(&t.sampler, DVec2::new(0.25, 0.25), dx, DVec2::ZERO);
        assert!((c.x - 64.0 / 255.0).abs() < 1e-9, "{c}");
    }

    #[test]
    fn srgb_levels_average_linear_light() {
        let (b, w) = ([0, 0, 0], [255, 255, 255]);
        let t = texture(2, 1, &[b, w], Sampler::default());
        let linear = Mips::build(&t, false);
        let srgb = Mips::build(&t, true);
        assert_eq!(linear.levels[1].rgba[0], 128);
        // Half of white's light is sRGB 0.7354 (188 of 255).
        assert_eq!(srgb.levels[1].rgba[0], 188);
        assert_eq!(
            level_sizes(5, 3, true).collect::<Vec<_>>(),
            [(5, 3), (2, 1), (1, 1)]
        );
    }

    #[test]
    fn nearest_reads_the_texel_under_the_coordinate() {
        let texels = [[10, 0, 0], [20, 0, 0], [30, 0, 0], [40, 0, 0]];
        let sampler = Sampler {
            wrap: [Wrap::Clamp, Wrap::Mirror],
            mag: Filter::Nearest,
            min: Filter::Nearest,
            mip: None,
        };
        let t = texture(4, 1, &texels, sampler);
        let mips = Mips::build(&t, false);
        assert_eq!(mips.levels.len(), 1);
        let at = |u: f64| {
            (mips
                .sample(&sampler, DVec2::new(u, 0.5), DVec2::ZERO, DVec2::ZERO)
                .x
                * 255.0)
                .round()
        };
        assert_eq!(
            [at(0.1), at(0.3), at(0.74), at(0.76), at(7.0), at(-3.0)],
            [10.0, 20.0, 30.0, 40.0, 40.0, 10.0]
        );
    }
}
