//! Everything that touches Vulkan, and the one place `unsafe` is allowed.
//! Split as the spec's chapters are: instance and debug messenger, device
//! choice, memory, pipelines, and frame recording with readback.

mod device;
mod fault;
mod frame;
mod instance;
mod memory;
mod objects;
mod pipeline;

/// Colour formats are chosen outside `vk` (by the output's colour depth).
pub use ash::vk::Format;
pub use device::{choose, enumerate, version_string, Device, DeviceInfo};
#[doc(hidden)]
pub use fault::Fault;
pub use frame::{Draw, FrameInput, FrameOutput, Gpu, Resident};
pub use instance::{Instance, Message, MessageLog, Severity, Validation};
pub use pipeline::PipelineKey;
