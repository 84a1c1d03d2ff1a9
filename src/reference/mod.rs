//! The project's oracles and how images are compared with them:
//! - `raster`: the f64 CPU reference of the GPU pipeline ("did the GPU compute
//!   the formula right?");
//! - `analytic`: exact spheres and planes lit per pixel ("how far is this
//!   method from the ideal surface?");
//! - `compare`: the metrics, masks and diff images every image test uses.

pub mod analytic;
pub mod compare;
pub mod lighting;
pub mod raster;

use glam::DVec3;

use crate::renderer::RenderedImage;

/// A reference image, with which object (or -1, none) covers each pixel.
#[derive(Debug, Clone)]
pub struct Reference {
    pub image: RenderedImage,
    pub object: Vec<i32>,
}

impl Reference {
    /// Quantises [0, 1] colours to RGBA8 the way UNORM conversion does: round to nearest.
    pub(crate) fn from_linear(width: u32, height: u32, colour: &[DVec3], object: Vec<i32>) -> Self {
        let q = |c: f64| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
        let rgba = colour
            .iter()
            .flat_map(|c| [q(c.x), q(c.y), q(c.z), 255])
            .collect();
        Reference {
            image: RenderedImage {
                width,
                height,
                rgba,
                gpu_ms: None,
                triangles: 0,
                draws: 0,
                depth: None,
            },
            object,
        }
    }
}
