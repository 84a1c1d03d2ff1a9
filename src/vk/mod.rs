//! Everything that touches Vulkan, and the one place `unsafe` is allowed.
//! One file per phase, as wgpu-hal splits its Vulkan backend:
//!
//! - `instance`: the instance and its debug messenger (the validation log);
//! - `device`: device choice (with the reason each device was rejected) and
//!   the logical device;
//! - `memory`: buffers and images with their allocations; `objects`: the
//!   RAII wrappers of the other handles;
//! - `pipeline`: render pass, layouts, the vertex layout, the
//!   specialization constants and the graphics pipelines;
//! - `command`: submission and the barrier helpers;
//! - `upload`: staging and the buffers a frame keeps resident; `shadow`: its
//!   shadow maps;
//! - `target`: render targets and readback; `resolve`: the multisample
//!   resolve, a subpass of the main render pass;
//! - `conv`: format conversion and texel decoding;
//! - `frame`: the recording of one frame;
//! - `present`: a window's surface and swapchain (`shadelab view`).

mod command;
pub(crate) mod conv;
mod device;
#[cfg(feature = "fault-injection")]
mod fault;
mod frame;
mod instance;
mod memory;
mod objects;
mod pipeline;
pub mod present;
mod resolve;
mod shadow;
mod target;
mod texture;
mod upload;

/// Colour formats are chosen outside `vk` (by the output's colour depth).
pub use ash::vk::Format;
pub use device::{choose, enumerate, version_string, Device, DeviceInfo};
#[cfg(feature = "fault-injection")]
pub use fault::Fault;
pub(crate) use frame::Gpu;
pub use instance::{keep_large_allocations, Instance, Message, MessageLog, Severity, Validation};
pub use pipeline::ResolveMethod;
pub(crate) use pipeline::{ConstantLight, OpticsPath, PipelineKey, Vertex};
pub(crate) use texture::MaterialTextureData;
pub(crate) use upload::{Draw, FrameInput, Resident, ShadowDraw};
