//! The project's oracles and how images are compared with them:
//! - `raster`: the f64 CPU reference of the GPU pipeline ("did the GPU compute
//!   the formula right?");
//! - `analytic`: exact spheres and planes lit per pixel ("how far is this
//!   method from the ideal surface?");
//! - `compare`: the metrics, masks and diff images every image test uses.
//!
//! Both references cast exact shadow rays for lights with `shadow = true`:
//! `raster` against the casters' triangles (`occluders`), `analytic`
//! against the exact spheres and planes.

pub mod analytic;
pub mod compare;
pub mod lighting;
mod occluders;
pub mod optics;
pub mod raster;
mod traced;

use glam::DVec3;

use crate::quantize;
use crate::rendered::RenderedImage;
use crate::scene::{Output, OutputFormat};

/// A reference image, with which object (or -1, none) covers each pixel.
#[derive(Debug, Clone)]
pub struct Reference {
    pub image: RenderedImage,
    pub object: Vec<i32>,
}

impl Reference {
    /// Stores [0, 1] colours as the output says: encoded (sRGB or as is),
    /// dithered where covered if asked, rounded to the format's levels, and
    /// expanded to 8 bits by bit replication, as the GPU path does.
    pub(crate) fn from_linear(output: &Output, color: &[DVec3], object: Vec<i32>) -> Self {
        let (w, h) = (output.width, output.height);
        let bits = output.format.bits();
        let mut rgba = Vec::with_capacity(color.len() * 4);
        let mut wide = Vec::new();
        for (i, c) in color.iter().enumerate() {
            let encoded = quantize::encode(c.clamp(DVec3::ZERO, DVec3::ONE), output.color_space);
            let dither = output.dither && object[i] >= 0;
            let levels = quantize::quantize(
                encoded,
                i % w as usize,
                i / w as usize,
                output.format,
                dither,
            );
            for k in 0..3 {
                rgba.push(quantize::expand_to_8(levels[k], bits[k]));
            }
            rgba.push(255);
            if output.format == OutputFormat::Rgba16 {
                wide.extend(levels.map(|l| l as u16));
                wide.push(u16::MAX);
            }
        }
        let mut image = RenderedImage::from_rgba(w, h, rgba);
        image.format = output.format;
        image.rgba16 = (output.format == OutputFormat::Rgba16).then_some(wide);
        Reference { image, object }
    }
}

/// The visible object whose surface is nearest the eye at the centre of
/// pixel (`x`, `y`) of `scene`'s image (`output`'s size, rows from the
/// top), by an exact ray against every object's triangles: what a viewer's
/// cursor points at.
pub fn object_at(
    scene: &crate::Scene,
    meshes: &[crate::mesh::Mesh],
    x: f64,
    y: f64,
) -> Option<usize> {
    let (w, h) = (
        f64::from(scene.output.width),
        f64::from(scene.output.height),
    );
    if !(0.0..w).contains(&x) || !(0.0..h).contains(&y) {
        return None;
    }
    // The pixel's centre in Vulkan's clip space (Y down), unprojected onto
    // the near and far planes in eye space.
    let ndc = glam::DVec2::new(
        (x.floor() + 0.5) / w * 2.0 - 1.0,
        (y.floor() + 0.5) / h * 2.0 - 1.0,
    );
    let inverse = scene.camera.projection().inverse();
    let at = |z: f64| {
        let p = inverse * glam::DVec4::new(ndc.x, ndc.y, z, 1.0);
        p.truncate() / p.w
    };
    let (near, far) = (at(0.0), at(1.0));
    let occluders = occluders::Occluders::all(scene, meshes);
    occluders
        .nearest(near, far - near, 0.0, &|i| scene.objects[i].visible)
        .map(|hit| hit.object)
}
