//! Images a frame's fragments read, uploaded once through a staging buffer:
//! the environment image reflected and refracted rays see where they meet
//! nothing (RGBA8, read texel by texel), and the views rendered for cube
//! maps and planar reflectors (RGBA16, `crate::optics::ViewImages`). Each
//! is a 2D array (the environment has one layer); a frame without one gets
//! a 1 x 1 stand-in, so the descriptor is always valid.

use std::sync::Arc;

use ash::vk;

use super::command::Commands;
use super::device::Device;
use super::memory::{Buffer, LayeredImage};
use super::objects::Sampler;
use crate::error::{Result, VkCheck};

pub struct Texture {
    pub(crate) image: LayeredImage,
    pub(crate) sampler: Sampler,
}

/// What a texture holds: `layers` layers of `width` x `height` texels of
/// `format`, tightly packed, layer after layer (empty: the stand-in).
pub struct TextureData<'a> {
    pub name: &'a str,
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
    pub layers: u32,
    pub bytes: &'a [u8],
    /// Bilinear (cube-map faces) or nearest.
    pub filter: vk::Filter,
}

impl Texture {
    pub fn new(device: &Arc<Device>, commands: &Commands, data: &TextureData) -> Result<Texture> {
        let texel = match data.format {
            vk::Format::R16G16B16A16_UNORM => 8,
            _ => 4,
        };
        let zeros = vec![0u8; texel];
        let (width, height, layers, bytes) = if data.bytes.is_empty() {
            (1, 1, 1, &zeros[..])
        } else {
            (data.width, data.height, data.layers, data.bytes)
        };
        assert_eq!(
            bytes.len(),
            texel * width as usize * height as usize * layers as usize
        );
        let image = LayeredImage::new(
            device,
            data.name,
            data.format,
            vk::Extent2D { width, height },
            layers,
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            vk::ImageAspectFlags::COLOR,
        )?;
        let staging =
            Buffer::with_data(device, data.name, bytes, vk::BufferUsageFlags::TRANSFER_SRC)?;
        let range = vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: layers,
        };
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: layers,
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
                // SAFETY: the staging buffer is live and holds every texel of
                // every layer; the image is in the layout the copy names.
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
            .mag_filter(data.filter)
            .min_filter(data.filter)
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
        Ok(Texture { image, sampler })
    }
}
