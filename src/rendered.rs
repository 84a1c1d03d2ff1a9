//! The image a frame produces (`RenderedImage`): 8-bit RGBA pixels, top row
//! first, with the 16-bit values, depth and frame statistics where they were
//! asked for. The GPU renderer and the CPU references both produce one;
//! `output` writes it to a file and `reference::compare` measures two.

use crate::modes::OutputFormat;

/// A rendered image with what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedImage {
    pub width: u32,
    pub height: u32,
    /// RGBA8, top row first.
    pub rgba: Vec<u8>,
    /// GPU time of the render pass, from the timestamp pair around it.
    pub gpu_ms: Option<f64>,
    pub triangles: usize,
    /// Draw calls recorded (all in one command buffer and one render pass).
    pub draws: usize,
    /// Depth per pixel (1.0: nothing drawn), when asked for (`render_with_depth`).
    pub depth: Option<Vec<f32>>,
    /// The colour depth `rgba` was quantised to.
    pub format: OutputFormat,
    /// The 16-bit values, for `OutputFormat::Rgba16`.
    pub rgba16: Option<Vec<u16>>,
    /// The device could not render to `format`: a 16-bit target was quantised on the host.
    pub quantized_on_host: bool,
    /// Alpha is coverage (0 where nothing was drawn) and is written out.
    pub alpha: bool,
    /// Which pixels geometry covers, where depth was not read back
    /// (multisampling: any sample covered).
    pub covered: Option<Vec<bool>>,
}

impl RenderedImage {
    /// An 8-bit image of `rgba` (tightly packed, top row first) with no frame statistics.
    pub fn from_rgba(width: u32, height: u32, rgba: Vec<u8>) -> Self {
        assert_eq!(rgba.len(), width as usize * height as usize * 4);
        RenderedImage {
            width,
            height,
            rgba,
            gpu_ms: None,
            triangles: 0,
            draws: 0,
            depth: None,
            format: OutputFormat::Rgba8,
            rgba16: None,
            quantized_on_host: false,
            alpha: false,
            covered: None,
        }
    }

    /// Which pixels geometry covers, from the depth buffer.
    pub fn coverage(&self) -> Option<Vec<bool>> {
        if let Some(c) = &self.covered {
            return Some(c.clone());
        }
        self.depth
            .as_ref()
            .map(|d| d.iter().map(|z| *z < 1.0).collect())
    }

    /// Alpha from the depth buffer: opaque where geometry was drawn, 0
    /// elsewhere (in `rgba` and, for 16-bit output, `rgba16`).
    pub fn set_alpha_from_coverage(&mut self) {
        let covered = self.coverage().expect("rendered with depth");
        for (p, &c) in self.rgba.chunks_exact_mut(4).zip(&covered) {
            p[3] = if c { 255 } else { 0 };
        }
        if let Some(wide) = &mut self.rgba16 {
            for (p, &c) in wide.chunks_exact_mut(4).zip(&covered) {
                p[3] = if c { 65535 } else { 0 };
            }
        }
        self.alpha = true;
    }

    /// After a multisample resolve, whose alpha is each pixel's coverage
    /// (0 outside, 1 inside, between at edges): with `alpha`, straight
    /// alpha, the background the resolve mixed into edge pixels taken out
    /// again (c = (r - (1 - a) b) / a); without, opaque.
    pub fn finish_resolved(&mut self, coverage: &[f64], alpha: bool, background: [f64; 3]) {
        fn unmix(r: f64, a: f64, b: f64) -> f64 {
            if a > 0.0 {
                ((r - (1.0 - a) * b) / a).clamp(0.0, 1.0)
            } else {
                r
            }
        }
        self.alpha = alpha;
        for (p, &a) in self.rgba.chunks_exact_mut(4).zip(coverage) {
            if alpha {
                for (c, b) in p[..3].iter_mut().zip(background) {
                    *c = (unmix(f64::from(*c) / 255.0, a, b) * 255.0).round() as u8;
                }
                p[3] = (a * 255.0).round() as u8;
            } else {
                p[3] = 255;
            }
        }
        if let Some(wide) = &mut self.rgba16 {
            for (p, &a) in wide.chunks_exact_mut(4).zip(coverage) {
                if alpha {
                    for (c, b) in p[..3].iter_mut().zip(background) {
                        *c = (unmix(f64::from(*c) / 65535.0, a, b) * 65535.0).round() as u16;
                    }
                    p[3] = (a * 65535.0).round() as u16;
                } else {
                    p[3] = 65535;
                }
            }
        }
    }

    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        self.rgba[i..i + 4].try_into().unwrap()
    }
}
