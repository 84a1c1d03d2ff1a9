//! shadelab: an explicit Vulkan renderer of the conventional 3D lighting
//! pipeline (the lecture's "Complete OpenGL Lighting Formula"; flat, Gouraud
//! and Phong shading), rendering headless to image files.
//!
//! Data flows: scene file -> [`scene::Scene`] -> [`quality::resolve`] ->
//! [`mesh`] -> [`Renderer`] (upload, one render pass, readback) ->
//! [`RenderedImage`] -> [`output`] image file.
//!
//! The modules form layers, each using only those below it (a test,
//! `tests/structure.rs`, fails on an import cycle):
//!
//! 1. data: [`color`], [`material`], [`light`], [`error`], and [`modes`]
//!    (the colour depth, colour space, shading and interpolation the scene,
//!    the GPU side and the image writers share);
//! 2. [`scene`]: the TOML schema, parsed and validated, nothing more;
//!    [`material_file`] reads material files with the same rules;
//! 3. [`mesh`]: primitives, OBJ, normals, subdivision;
//! 4. beside each other, on a scene and its meshes: [`Renderer`] (over the
//!    private `vk` module), [`reference`](mod@reference) (the f64 CPU oracles, which need no
//!    GPU) and [`quality`] (the `quality = "auto"` policy pass);
//!    [`rendered`], [`quantize`] and [`output`] are the image they share;
//! 5. the commands' work: [`bench`](mod@bench), [`study`], [`validate`], and with the
//!    `cli` feature `gallery`, `chart` and `text`; the binary's `src/cli/`
//!    parses the options and calls them.

#![deny(unsafe_code)]

pub mod bench;
#[cfg(feature = "cli")]
pub mod chart;
pub mod color;
pub mod error;
#[cfg(feature = "cli")]
pub mod gallery;
pub mod input;
pub mod light;
pub mod material;
pub mod material_file;
pub mod mesh;
pub mod modes;
pub mod optics;
pub mod output;
pub mod plan;
pub mod quality;
pub mod quantize;
pub mod reference;
pub mod rendered;
pub mod renderer;
pub mod scene;
mod shaders;
pub mod shadows;
pub mod study;
#[cfg(feature = "cli")]
pub mod text;
pub mod texture;
pub mod validate;
#[allow(unsafe_code)]
mod vk;

use std::path::Path;

#[cfg(feature = "fault-injection")]
pub use vk::Fault;
/// The Vulkan devices and the validation layers, as a user of the library
/// sees them; the Vulkan objects themselves stay inside the crate.
pub use vk::{
    keep_large_allocations, version_string, DeviceInfo, Message, MessageLog, ResolveMethod,
    Severity, Validation,
};

pub use error::{Error, Result};
pub use rendered::RenderedImage;
pub use renderer::{Renderer, RendererOptions};
pub use scene::Scene;
/// Presentation to a window (`Renderer::for_window`).
pub use vk::present::{PresentMode, Presented, Presenter, FRAMES_IN_FLIGHT};

/// Every Vulkan device with why any cannot be used, and the index of the one
/// a renderer would choose (`None`: none is suitable).
pub fn devices(validation: Validation) -> Result<(Vec<DeviceInfo>, Option<usize>)> {
    let instance = vk::Instance::new(validation)?;
    let devices = vk::enumerate(&instance)?;
    let chosen = vk::choose(&devices, None).ok().map(|d| d.index);
    Ok((devices, chosen))
}

/// Loads a scene file, runs the quality pass on it (`quality = "auto"`),
/// builds its meshes and renders it with a new renderer.
pub fn render_file(path: &Path, options: &RendererOptions) -> Result<RenderedImage> {
    let mut scene = Scene::load(path)?;
    quality::resolve(&mut scene)?;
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
