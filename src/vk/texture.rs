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
        copy_then_sample(device, commands, (&staging, &image), range, &[region])?;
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

/// Copies `regions` of `staging` into `image` (`range` of it), then makes
/// them visible to fragment shaders, waiting for the copy.
fn copy_then_sample(
    device: &Arc<Device>,
    commands: &Commands,
    (staging, image): (&Buffer, &LayeredImage),
    range: vk::ImageSubresourceRange,
    regions: &[vk::BufferImageCopy],
) -> Result<()> {
    commands.write_then_sample(
        image.raw,
        range,
        vk::PipelineStageFlags::FRAGMENT_SHADER,
        |cmd| {
            // SAFETY: the callers' staging buffers hold every texel the
            // regions name, at their offsets; the image is in the layout
            // the copy names.
            unsafe {
                device.raw.cmd_copy_buffer_to_image(
                    cmd,
                    staging.raw,
                    image.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    regions,
                );
            }
        },
    )
}

/// A material texture as the frame uploads it: its mip levels (RGBA8,
/// `crate::texture::Mips`), decoded from sRGB when read or not, and its
/// sampler.
pub struct MaterialTextureData<'a> {
    pub levels: &'a [crate::texture::Level],
    pub srgb: bool,
    pub sampler: crate::texture::Sampler,
    /// The most anisotropic samples (1: isotropic), within the device's.
    pub anisotropy: f32,
}

/// The texture maps a frame's draws modulate their materials with: each
/// image once, and a set 1 for each combination draws use (its diffuse,
/// specular and emission maps at bindings 0, 1 and 2; a white 1 x 1
/// stand-in where a draw has no map of the kind).
pub struct MaterialTextures {
    pub(crate) sets: Vec<vk::DescriptorSet>,
    _textures: Vec<Texture>,
    /// Owns `sets`.
    _pool: Option<super::objects::DescriptorPool>,
}

fn filter(f: crate::texture::Filter) -> vk::Filter {
    match f {
        crate::texture::Filter::Nearest => vk::Filter::NEAREST,
        crate::texture::Filter::Linear => vk::Filter::LINEAR,
    }
}

fn address(w: crate::texture::Wrap) -> vk::SamplerAddressMode {
    match w {
        crate::texture::Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        crate::texture::Wrap::Clamp => vk::SamplerAddressMode::CLAMP_TO_EDGE,
        crate::texture::Wrap::Mirror => vk::SamplerAddressMode::MIRRORED_REPEAT,
    }
}

impl MaterialTextures {
    /// None at all, for a frame whose draws have neither textures nor
    /// vertex colours (their shaders have no set 1 to bind).
    pub fn none() -> MaterialTextures {
        MaterialTextures {
            sets: Vec::new(),
            _textures: Vec::new(),
            _pool: None,
        }
    }

    /// The images of `data`, and a set for each of `sets` (each map's
    /// entry in `data`, or none).
    pub fn new(
        device: &Arc<Device>,
        commands: &Commands,
        layout: &super::objects::DescriptorSetLayout,
        data: &[MaterialTextureData],
        sets: &[[Option<usize>; 3]],
    ) -> Result<MaterialTextures> {
        let white = [crate::texture::Level {
            width: 1,
            height: 1,
            rgba: vec![255; 4],
        }];
        let stand_in = MaterialTextureData {
            levels: &white,
            srgb: false,
            sampler: crate::texture::Sampler::default(),
            anisotropy: 1.0,
        };
        let mut textures = vec![material_texture(device, commands, &stand_in)?];
        for d in data {
            textures.push(material_texture(device, commands, d)?);
        }
        let count = sets.len().max(1) as u32;
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            descriptor_count: 3 * count,
        }];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(count)
            .pool_sizes(&sizes);
        let d = &device.raw;
        // SAFETY: a valid create info on a live device.
        let pool = super::objects::DescriptorPool::from_raw(
            device,
            unsafe { d.create_descriptor_pool(&info, None) }.check("vkCreateDescriptorPool")?,
        );
        let layouts = vec![layout.raw; sets.len()];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool.raw)
            .set_layouts(&layouts);
        let raw_sets = if sets.is_empty() {
            Vec::new()
        } else {
            // SAFETY: the pool has room for exactly these sets.
            unsafe { d.allocate_descriptor_sets(&alloc) }.check("vkAllocateDescriptorSets")?
        };
        // Each set's three maps: the image's texture, or the stand-in (0).
        let infos: Vec<[vk::DescriptorImageInfo; 1]> = sets
            .iter()
            .flatten()
            .map(|m| {
                let t = &textures[m.map_or(0, |i| i + 1)];
                [vk::DescriptorImageInfo {
                    sampler: t.sampler.raw,
                    image_view: t.image.layer_views[0],
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                }]
            })
            .collect();
        let writes: Vec<vk::WriteDescriptorSet> = infos
            .iter()
            .enumerate()
            .map(|(k, info)| {
                vk::WriteDescriptorSet::default()
                    .dst_set(raw_sets[k / 3])
                    .dst_binding((k % 3) as u32)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(info)
            })
            .collect();
        // SAFETY: the sets, views and samplers are live and not in use.
        unsafe { d.update_descriptor_sets(&writes, &[]) };
        Ok(MaterialTextures {
            sets: raw_sets,
            _textures: textures,
            _pool: Some(pool),
        })
    }
}

/// One material texture: every level through one staging buffer, then its
/// sampler (the file's wrap and filters, levels as built).
fn material_texture(
    device: &Arc<Device>,
    commands: &Commands,
    data: &MaterialTextureData,
) -> Result<Texture> {
    let format = if data.srgb {
        vk::Format::R8G8B8A8_SRGB
    } else {
        vk::Format::R8G8B8A8_UNORM
    };
    let levels = data.levels.len() as u32;
    let top = &data.levels[0];
    let image = LayeredImage::with_levels(
        device,
        "material texture",
        format,
        (
            vk::Extent2D {
                width: top.width,
                height: top.height,
            },
            levels,
        ),
        1,
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        vk::ImageAspectFlags::COLOR,
    )?;
    let bytes: Vec<u8> = data
        .levels
        .iter()
        .flat_map(|l| l.rgba.iter().copied())
        .collect();
    let staging = Buffer::with_data(
        device,
        "material texture",
        &bytes,
        vk::BufferUsageFlags::TRANSFER_SRC,
    )?;
    let mut offset = 0u64;
    let regions: Vec<vk::BufferImageCopy> = data
        .levels
        .iter()
        .enumerate()
        .map(|(k, l)| {
            let region = vk::BufferImageCopy::default()
                .buffer_offset(offset)
                .image_subresource(vk::ImageSubresourceLayers {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    mip_level: k as u32,
                    base_array_layer: 0,
                    layer_count: 1,
                })
                .image_extent(vk::Extent3D {
                    width: l.width,
                    height: l.height,
                    depth: 1,
                });
            offset += l.rgba.len() as u64;
            region
        })
        .collect();
    let range = vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: levels,
        base_array_layer: 0,
        layer_count: 1,
    };
    copy_then_sample(device, commands, (&staging, &image), range, &regions)?;
    let s = &data.sampler;
    let mip = s.mip.unwrap_or(crate::texture::Filter::Nearest);
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter(s.mag))
        .min_filter(filter(s.min))
        .mipmap_mode(match mip {
            crate::texture::Filter::Nearest => vk::SamplerMipmapMode::NEAREST,
            crate::texture::Filter::Linear => vk::SamplerMipmapMode::LINEAR,
        })
        .address_mode_u(address(s.wrap[0]))
        .address_mode_v(address(s.wrap[1]))
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .min_lod(0.0)
        .max_lod(if s.mip.is_some() {
            (levels - 1) as f32
        } else {
            0.0
        });
    // Anisotropic where asked and the device filters so (its feature was
    // enabled with the device), within its limit.
    let anisotropy = data.anisotropy.min(device.max_anisotropy);
    let info = if anisotropy > 1.0 {
        info.anisotropy_enable(true).max_anisotropy(anisotropy)
    } else {
        info
    };
    // SAFETY: a valid create info on a live device.
    let sampler = Sampler::from_raw(
        device,
        unsafe { device.raw.create_sampler(&info, None) }.check("vkCreateSampler")?,
    );
    Ok(Texture { image, sampler })
}
