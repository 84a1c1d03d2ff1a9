//! The shadow maps a frame keeps resident: a depth array of one size (a
//! layer per directional or spot light, six per point light), a framebuffer
//! per layer for the shadow pass, and the comparison sampler the main pass
//! reads them through. A frame without shadows gets one 1 x 1 layer, left
//! ready to sample, so the descriptor the shaders declare is always valid.

use std::sync::Arc;

use ash::vk;

use super::command::Commands;
use super::device::Device;
use super::memory::LayeredImage;
use super::objects::{Framebuffer, Sampler};
use crate::error::{Result, VkCheck};

pub struct ShadowMaps {
    pub(crate) image: LayeredImage,
    /// One per layer; none for the stand-in of a frame without shadows.
    pub(crate) framebuffers: Vec<Framebuffer>,
    pub(crate) sampler: Sampler,
    pub(crate) size: u32,
}

impl ShadowMaps {
    /// `layers` maps of `size` texels a side, for `render_pass` (the shadow
    /// pass's); with no layers, the 1 x 1 stand-in.
    pub fn new(
        device: &Arc<Device>,
        commands: &Commands,
        render_pass: vk::RenderPass,
        size: u32,
        layers: u32,
    ) -> Result<ShadowMaps> {
        let format = device.depth_format();
        let real = layers > 0;
        let (size, count) = if real { (size, layers) } else { (1, 1) };
        let image = LayeredImage::depth(device, "shadow maps", format, size, count)?;
        let mut framebuffers = Vec::new();
        if real {
            for view in &image.layer_views {
                let attachments = [*view];
                let info = vk::FramebufferCreateInfo::default()
                    .render_pass(render_pass)
                    .attachments(&attachments)
                    .width(size)
                    .height(size)
                    .layers(1);
                // SAFETY: the view matches the render pass's one attachment.
                let raw = unsafe { device.raw.create_framebuffer(&info, None) }
                    .check("vkCreateFramebuffer")?;
                framebuffers.push(Framebuffer::from_raw(device, raw));
            }
        } else {
            // The stand-in is never rendered: cleared to "far" once and
            // moved to the layout it is sampled in.
            let range = vk::ImageSubresourceRange {
                aspect_mask: vk::ImageAspectFlags::DEPTH,
                base_mip_level: 0,
                level_count: 1,
                base_array_layer: 0,
                layer_count: 1,
            };
            let far = vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            };
            commands.write_then_sample(
                image.raw,
                range,
                vk::PipelineStageFlags::VERTEX_SHADER | vk::PipelineStageFlags::FRAGMENT_SHADER,
                |cmd| {
                    // SAFETY: the image is live and in the layout the clear names.
                    unsafe {
                        device.raw.cmd_clear_depth_stencil_image(
                            cmd,
                            image.raw,
                            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                            &far,
                            &[range],
                        );
                    }
                },
            )?;
        }
        // Depth comparisons, bilinear (four of them, weighted) where the
        // format allows; outside the map everything is lit.
        let linear = device.supports_linear_depth_filter(format);
        let filter = if linear {
            vk::Filter::LINEAR
        } else {
            vk::Filter::NEAREST
        };
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .border_color(vk::BorderColor::FLOAT_OPAQUE_WHITE)
            .compare_enable(true)
            .compare_op(vk::CompareOp::LESS_OR_EQUAL)
            .max_lod(0.0);
        // SAFETY: a valid create info on a live device.
        let sampler = Sampler::from_raw(
            device,
            unsafe { device.raw.create_sampler(&info, None) }.check("vkCreateSampler")?,
        );
        Ok(ShadowMaps {
            image,
            framebuffers,
            sampler,
            size,
        })
    }
}
