//! The environment image a frame's reflected and refracted rays see where
//! they meet nothing (`glsl/optics.glsl` `environment_seen`): an RGBA8
//! UNORM image, uploaded once through a staging buffer and read texel by
//! texel (`texelFetch`, so the sampler's filter never applies). A frame
//! without one gets a 1 x 1 stand-in, so the descriptor is always valid.

use std::sync::Arc;

use ash::vk;

use super::command::Commands;
use super::device::Device;
use super::memory::{subresource_range, Buffer, Image};
use super::objects::Sampler;
use crate::error::{Result, VkCheck};

pub struct EnvironmentMap {
    pub(crate) image: Image,
    pub(crate) sampler: Sampler,
}

impl EnvironmentMap {
    /// `width` x `height` texels of `rgba` (the stand-in when empty).
    pub fn new(
        device: &Arc<Device>,
        commands: &Commands,
        width: u32,
        height: u32,
        rgba: &[u8],
    ) -> Result<EnvironmentMap> {
        let (width, height, rgba) = if rgba.is_empty() {
            (1, 1, &[0u8; 4][..])
        } else {
            (width, height, rgba)
        };
        assert_eq!(rgba.len(), 4 * width as usize * height as usize);
        let image = Image::new(
            device,
            "environment image",
            vk::Format::R8G8B8A8_UNORM,
            vk::Extent2D { width, height },
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            vk::ImageAspectFlags::COLOR,
        )?;
        let staging = Buffer::with_data(
            device,
            "environment staging",
            rgba,
            vk::BufferUsageFlags::TRANSFER_SRC,
        )?;
        let range = subresource_range(vk::ImageAspectFlags::COLOR);
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            });
        commands.write_then_sample(
            image.raw,
            range,
            vk::PipelineStageFlags::FRAGMENT_SHADER,
            |cmd| {
                // SAFETY: the staging buffer is live and holds every texel;
                // the image is in the layout the copy names.
                unsafe {
                    device.raw.cmd_copy_buffer_to_image(
                        cmd,
                        staging.raw,
                        image.raw,
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        &[region],
                    );
                }
            },
        )?;
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        // SAFETY: a valid create info on a live device.
        let sampler = Sampler::from_raw(
            device,
            unsafe { device.raw.create_sampler(&info, None) }.check("vkCreateSampler")?,
        );
        Ok(EnvironmentMap { image, sampler })
    }
}
