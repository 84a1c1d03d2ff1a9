//! Image comparison: per-pixel differences on the 0..255 scale over a mask of
//! the pixels both images cover, with silhouettes eroded away (there
//! rasterisers may legally differ), summarised as max |d|, the fraction of
//! pixels over a threshold, mean, P99, PSNR and FLIP mean.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::Reference;
use crate::error::Result;
use crate::output;
use crate::rendered::RenderedImage;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// Largest |d| of any channel of any compared pixel.
    pub max_abs: f64,
    /// Fraction of compared pixels whose largest channel |d| exceeds `threshold`.
    pub frac_over: f64,
    pub threshold: f64,
    /// Mean |d| over the compared pixels' channels.
    pub mean_abs: f64,
    /// 99th percentile of the compared pixels' largest channel |d|.
    pub p99: f64,
    /// Peak signal-to-noise ratio in dB (infinite, shown as null, for equal images).
    pub psnr: f64,
    /// Mean FLIP error (0..1) over the compared pixels; NaN (null in JSON)
    /// for images over `MAX_FLIP_PIXELS`.
    pub flip_mean: f64,
    pub pixels_compared: usize,
    /// Pixels inside an object of the reference (away from its silhouette)
    /// that the GPU did not draw at all: an object that vanished shows here,
    /// not as a perfect score over no pixels.
    pub pixels_missing: usize,
}

impl std::fmt::Display for Metrics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "max |d| {:.0}, over {}: {:.4}%, mean {:.3}, P99 {:.0}, PSNR {:.1} dB, FLIP {}, {} pixels",
            self.max_abs,
            self.threshold,
            self.frac_over * 100.0,
            self.mean_abs,
            self.p99,
            self.psnr,
            if self.flip_mean.is_nan() {
                format!("n/a (over {MAX_FLIP_PIXELS} pixels)")
            } else {
                format!("{:.4}", self.flip_mean)
            },
            self.pixels_compared
        )?;
        if self.pixels_missing > 0 {
            write!(f, ", {} not drawn", self.pixels_missing)?;
        }
        Ok(())
    }
}

/// The pixels to compare: covered in both images, and not on a silhouette:
/// a pixel is kept only if its 8 neighbours are covered by the same object in
/// the reference and covered on the GPU too (a 1-pixel erosion).
pub fn interior_mask(
    width: u32,
    height: u32,
    gpu_covered: &[bool],
    reference_object: &[i32],
) -> Vec<bool> {
    let (w, h) = (width as i64, height as i64);
    let mut mask = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let id = reference_object[i];
            if id < 0 || !gpu_covered[i] {
                continue;
            }
            let interior = (-1..=1).all(|dy| {
                (-1..=1).all(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w || ny >= h {
                        return true;
                    }
                    let j = (ny * w + nx) as usize;
                    reference_object[j] == id && gpu_covered[j]
                })
            });
            mask[i] = interior;
        }
    }
    mask
}

/// Compares a GPU image rendered with depth (`Renderer::render_with_depth`)
/// with a reference over their interior mask; returns the metrics and the mask.
pub fn against(gpu: &RenderedImage, reference: &Reference, threshold: f64) -> (Metrics, Vec<bool>) {
    let covered = gpu
        .coverage()
        .expect("the GPU image was rendered with depth");
    let mask = interior_mask(gpu.width, gpu.height, &covered, &reference.object);
    let all_drawn = vec![true; covered.len()];
    let reference_interior = interior_mask(gpu.width, gpu.height, &all_drawn, &reference.object);
    let mut metrics = compare(gpu, &reference.image, &mask, threshold);
    metrics.pixels_missing = reference_interior
        .iter()
        .zip(&covered)
        .filter(|(inside, drawn)| **inside && !**drawn)
        .count();
    (metrics, mask)
}

/// Every pixel (for images with no coverage information).
pub fn full_mask(image: &RenderedImage) -> Vec<bool> {
    vec![true; (image.width * image.height) as usize]
}

fn rgb(image: &RenderedImage) -> Vec<u8> {
    image
        .rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// Most pixels FLIP is computed for: its filters hold several float planes
/// a pixel, so past this (2048 x 2048) its time and memory dwarf the rest of
/// a comparison, and `flip_mean` is NaN (shown as n/a, null in JSON).
pub const MAX_FLIP_PIXELS: u64 = 1 << 22;

/// Compares `actual` with `expected` over `mask` in R, G and B;
/// `threshold` is in 0..255 units.
pub fn compare(
    actual: &RenderedImage,
    expected: &RenderedImage,
    mask: &[bool],
    threshold: f64,
) -> Metrics {
    compare_channels(actual, expected, mask, threshold, false)
}

/// `compare`, with `alpha` the alpha channel's difference counted in each
/// pixel's worst (max |d|, P99, the share over the threshold), as two image
/// files are compared; the mean and PSNR stay R, G and B's. Time linear in
/// the pixels, memory constant beside FLIP's: the per-pixel worst
/// differences are integers 0..255, counted in a histogram for the P99.
pub fn compare_channels(
    actual: &RenderedImage,
    expected: &RenderedImage,
    mask: &[bool],
    threshold: f64,
    alpha: bool,
) -> Metrics {
    assert_eq!(
        (actual.width, actual.height),
        (expected.width, expected.height),
        "image sizes differ"
    );
    let pixels = u64::from(actual.width) * u64::from(actual.height);
    let flip = (pixels <= MAX_FLIP_PIXELS).then(|| {
        nv_flip::flip(
            nv_flip::FlipImageRgb8::with_data(expected.width, expected.height, &rgb(expected)),
            nv_flip::FlipImageRgb8::with_data(actual.width, actual.height, &rgb(actual)),
            nv_flip::DEFAULT_PIXELS_PER_DEGREE,
        )
        .to_vec()
    });
    let mut histogram = [0u64; 256];
    let (mut sum, mut sum_sq, mut flip_sum) = (0.0, 0.0, 0.0);
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let (a, e) = (
            &actual.rgba[i * 4..i * 4 + 4],
            &expected.rgba[i * 4..i * 4 + 4],
        );
        let mut worst = if alpha { a[3].abs_diff(e[3]) } else { 0 };
        for c in 0..3 {
            let d = a[c].abs_diff(e[c]);
            worst = worst.max(d);
            sum += f64::from(d);
            sum_sq += f64::from(d) * f64::from(d);
        }
        histogram[usize::from(worst)] += 1;
        if let Some(f) = &flip {
            flip_sum += f64::from(f[i]);
        }
    }
    let n: u64 = histogram.iter().sum();
    if n == 0 {
        return Metrics {
            max_abs: 0.0,
            frac_over: 0.0,
            threshold,
            mean_abs: 0.0,
            p99: 0.0,
            psnr: f64::INFINITY,
            flip_mean: 0.0,
            pixels_compared: 0,
            pixels_missing: 0,
        };
    }
    // The smallest value at or under which 99% of the pixels lie.
    let rank = ((n as f64 * 0.99).ceil() as u64).clamp(1, n);
    let mut seen = 0;
    let p99 = histogram
        .iter()
        .position(|&count| {
            seen += count;
            seen >= rank
        })
        .unwrap_or(255);
    let max_abs = histogram.iter().rposition(|&c| c > 0).unwrap_or(0);
    let over: u64 = histogram
        .iter()
        .enumerate()
        .filter(|(d, _)| *d as f64 > threshold)
        .map(|(_, c)| c)
        .sum();
    let samples = (3 * n) as f64;
    let mse = sum_sq / samples;
    Metrics {
        max_abs: max_abs as f64,
        frac_over: over as f64 / n as f64,
        threshold,
        mean_abs: sum / samples,
        p99: p99 as f64,
        psnr: if mse == 0.0 {
            f64::INFINITY
        } else {
            10.0 * (255.0 * 255.0 / mse).log10()
        },
        flip_mean: if flip.is_some() {
            flip_sum / n as f64
        } else {
            f64::NAN
        },
        pixels_compared: n as usize,
        pixels_missing: 0,
    }
}

/// |actual - expected| magnified 8 times; pixels outside the mask are dark blue.
pub fn diff_image(
    actual: &RenderedImage,
    expected: &RenderedImage,
    mask: &[bool],
) -> RenderedImage {
    let mut rgba = Vec::with_capacity(actual.rgba.len());
    for (i, m) in mask.iter().enumerate() {
        if *m {
            for c in 0..3 {
                let d =
                    i32::from(actual.rgba[i * 4 + c]).abs_diff(i32::from(expected.rgba[i * 4 + c]));
                rgba.push((d * 8).min(255) as u8);
            }
        } else {
            rgba.extend_from_slice(&[0, 0, 40]);
        }
        rgba.push(255);
    }
    RenderedImage {
        rgba,
        depth: None,
        ..actual.clone()
    }
}

/// Writes `NAME-actual.png`, `NAME-expected.png` and `NAME-diff.png` to `dir`.
pub fn write_failure_images(
    dir: &Path,
    name: &str,
    actual: &RenderedImage,
    expected: &RenderedImage,
    mask: &[bool],
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|source| crate::Error::Io {
        path: dir.to_owned(),
        source,
    })?;
    let mut written = Vec::new();
    for (suffix, image) in [
        ("actual", actual.clone()),
        ("expected", expected.clone()),
        ("diff", diff_image(actual, expected, mask)),
    ] {
        let path = dir.join(format!("{name}-{suffix}.png"));
        output::write_png(&path, &image)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> RenderedImage {
        let mut rgba = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let [r, g, b] = f(x, y);
                rgba.extend_from_slice(&[r, g, b, 255]);
            }
        }
        RenderedImage::from_rgba(w, h, rgba)
    }

    #[test]
    fn metrics_by_hand() {
        let a = image(10, 10, |_, _| [100, 100, 100]);
        // One pixel off by 10 in red, the rest equal.
        let b = image(10, 10, |x, y| {
            if (x, y) == (3, 3) {
                [110, 100, 100]
            } else {
                [100, 100, 100]
            }
        });
        let m = compare(&a, &b, &full_mask(&a), 2.0);
        assert_eq!(m.max_abs, 10.0);
        assert_eq!(m.pixels_compared, 100);
        assert!((m.frac_over - 0.01).abs() < 1e-12);
        assert!((m.mean_abs - 10.0 / 300.0).abs() < 1e-12);
        assert_eq!(m.p99, 0.0, "99 of 100 pixels are exact");
        // MSE = 100 / 300; PSNR = 10 log10(255^2 * 3).
        assert!((m.psnr - 10.0 * (255.0f64 * 255.0 * 3.0).log10()).abs() < 1e-9);
        assert!(m.flip_mean > 0.0 && m.flip_mean < 0.05);
        let same = compare(&a, &a, &full_mask(&a), 2.0);
        assert_eq!((same.max_abs, same.flip_mean), (0.0, 0.0));
        assert!(same.psnr.is_infinite());
    }

    #[test]
    fn erosion_drops_silhouettes_and_object_boundaries() {
        // A 6x6 image: object 0 in columns 0..3, object 1 in columns 3..6, all covered.
        let ids: Vec<i32> = (0..36).map(|i| if i % 6 < 3 { 0 } else { 1 }).collect();
        let covered = vec![true; 36];
        let mask = interior_mask(6, 6, &covered, &ids);
        let kept: Vec<usize> = (0..36).filter(|&i| mask[i]).map(|i| i % 6).collect();
        // Columns 2 and 3 touch the other object; 0 and 5 are interior (the image border is not an edge).
        assert!(
            kept.iter().all(|&x| x == 0 || x == 1 || x == 4 || x == 5),
            "{kept:?}"
        );
        assert_eq!(kept.len(), 24);
        // A pixel the GPU did not cover removes itself and its neighbours.
        let mut covered = covered;
        covered[6 * 3] = false; // (0, 3)
        let mask = interior_mask(6, 6, &covered, &ids);
        assert!(!mask[6 * 3] && !mask[6 * 2] && !mask[6 * 4 + 1]);
    }
}
