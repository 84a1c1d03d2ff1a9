//! Deliberate API misuse, for tests that prove the validation net catches it.
//! Not part of the renderer: nothing else calls these.

use ash::vk;

use super::frame::Gpu;
use super::memory::{Buffer, Image, MemoryLocation};
use crate::error::{Result, VkCheck};

/// A mistake to make on purpose.
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// Copy from an image as if it were in TRANSFER_SRC_OPTIMAL layout while it
    /// is still UNDEFINED (core validation).
    WrongImageLayout,
    /// Two transfer writes to one buffer with no barrier between them
    /// (synchronization validation only).
    UnsynchronizedWrites,
    /// Create a buffer and never destroy it (reported when the device is destroyed).
    LeakBuffer,
    /// Copy each frame into the acquired swapchain image with no barrier
    /// out of its UNDEFINED layout (core validation; `Presenter` only: a
    /// renderer has nothing to do for it).
    PresentUntransitioned,
}

impl Gpu {
    #[doc(hidden)]
    pub fn inject_fault(&mut self, fault: Fault) -> Result<()> {
        let device = self.device.clone();
        let d = &device.raw;
        match fault {
            Fault::PresentUntransitioned => Ok(()),
            Fault::LeakBuffer => {
                let info = vk::BufferCreateInfo::default()
                    .size(256)
                    .usage(vk::BufferUsageFlags::TRANSFER_DST);
                // SAFETY: a valid create info; the handle is leaked on purpose
                // and never used, so no memory needs binding.
                unsafe { d.create_buffer(&info, None) }.check("vkCreateBuffer")?;
                Ok(())
            }
            Fault::WrongImageLayout | Fault::UnsynchronizedWrites => {
                let extent = vk::Extent2D {
                    width: 4,
                    height: 4,
                };
                let image = Image::new(
                    &device,
                    "fault image",
                    vk::Format::R8G8B8A8_UNORM,
                    extent,
                    vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::COLOR_ATTACHMENT,
                    vk::ImageAspectFlags::COLOR,
                )?;
                let buffer = Buffer::new(
                    &device,
                    "fault buffer",
                    64,
                    vk::BufferUsageFlags::TRANSFER_DST,
                    MemoryLocation::GpuToCpu,
                )?;
                self.submit_once(|cmd| {
                    // SAFETY: valid handles recorded into a buffer in the
                    // recording state; the misuse is only in what the layers check.
                    unsafe {
                        if fault == Fault::WrongImageLayout {
                            let region = vk::BufferImageCopy {
                                image_subresource: vk::ImageSubresourceLayers {
                                    aspect_mask: vk::ImageAspectFlags::COLOR,
                                    mip_level: 0,
                                    base_array_layer: 0,
                                    layer_count: 1,
                                },
                                image_extent: vk::Extent3D {
                                    width: 4,
                                    height: 4,
                                    depth: 1,
                                },
                                ..Default::default()
                            };
                            d.cmd_copy_image_to_buffer(
                                cmd,
                                image.raw,
                                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                                buffer.raw,
                                &[region],
                            );
                        } else {
                            d.cmd_fill_buffer(cmd, buffer.raw, 0, 64, 1);
                            d.cmd_fill_buffer(cmd, buffer.raw, 0, 64, 2);
                        }
                    }
                })
            }
        }
    }
}

impl super::present::Presenter {
    /// Makes `fault` in every frame presented from now on, where it is a
    /// presentation fault (the others are the renderer's).
    #[doc(hidden)]
    pub fn inject_fault(&mut self, fault: Fault) {
        if fault == Fault::PresentUntransitioned {
            self.untransitioned = true;
        }
    }
}
