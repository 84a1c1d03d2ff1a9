//! shadelab: an explicit Vulkan renderer of the conventional 3D lighting
//! pipeline (the lecture's "Complete OpenGL Lighting Formula"; flat, Gouraud
//! and Phong shading), rendering headless to image files.
//!
//! Data flows: scene file -> [`scene::Scene`] -> [`mesh`] -> [`Renderer`]
//! (upload, one render pass, readback) -> [`output`] image file.

#![deny(unsafe_code)]

pub mod bench;
pub mod chart;
pub mod color;
pub mod error;
pub mod gallery;
pub mod light;
pub mod material;
pub mod material_file;
pub mod mesh;
pub mod output;
pub mod quality;
pub mod quantize;
pub mod reference;
pub mod rendered;
pub mod renderer;
pub mod scene;
mod shaders;
pub mod study;
pub mod text;
pub mod validate;
#[allow(unsafe_code)]
pub mod vk;

use std::path::Path;

pub use error::{Error, Result};
pub use rendered::RenderedImage;
pub use renderer::{Renderer, RendererOptions};
pub use scene::Scene;

/// Loads a scene file, runs the quality pass on it (`quality = "auto"`),
/// builds its meshes and renders it with a new renderer.
pub fn render_file(path: &Path, options: &RendererOptions) -> Result<RenderedImage> {
    let mut scene = Scene::load(path)?;
    quality::resolve(&mut scene);
    let meshes = mesh::build_all(&scene)?;
    Renderer::new(options)?.render(&scene, &meshes)
}

/// Helpers for the unit tests.
#[cfg(test)]
pub(crate) mod testing {
    use std::path::PathBuf;

    /// Writes `text` to `name` in a temporary folder of this process's own.
    pub fn temp_file(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("shadelab-unit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}
