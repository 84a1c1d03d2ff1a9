//! Uploads and resident buffers: a frame's vertices and indices go through
//! staging into device-local buffers, its uniforms and per-object matrices
//! into host-visible ones, bound by one descriptor set. What stays on the
//! device (`Resident`) can be drawn any number of times.

use std::sync::Arc;

use ash::vk;

use super::command;
use super::command::Commands;
use super::device::Device;
use super::memory::{Buffer, MemoryLocation};
use super::objects::{DescriptorPool, DescriptorSetLayout};
use super::pipeline::PipelineKey;
use super::shadow::ShadowMaps;
use super::texture::{MaterialTextureData, MaterialTextures, Texture, TextureData};
use crate::error::{Result, VkCheck};
use crate::material::GpuDraw;

/// A frame's data resident on the device, ready to be drawn (again).
pub struct Resident {
    pub(crate) width: u32,
    pub(crate) height: u32,
    pub(crate) format: vk::Format,
    pub(crate) samples: u32,
    pub(crate) clear: [f32; 4],
    pub(crate) draws: Vec<Draw>,
    pub(crate) has_geometry: bool,
    pub(crate) index_type: vk::IndexType,
    pub(crate) set: vk::DescriptorSet,
    /// Owns `set`.
    _pool: DescriptorPool,
    pub(crate) vertices: Buffer,
    pub(crate) indices: Buffer,
    /// Host-visible, so a new camera is written in place (`Gpu::set_view`).
    pub(crate) frame_ubo: Buffer,
    pub(crate) objects: Buffer,
    /// The shadow layers' matrices (host-visible, as the camera moves them).
    pub(crate) shadows: Buffer,
    /// The objects traced rays meet (host-visible, as the camera moves them).
    pub(crate) traced: Buffer,
    /// The environment image, the cube-map faces and the planar views
    /// (bound in `set`, kept alive here).
    _textures: [Texture; 3],
    /// The draws' material textures, a set each (`Draw::texture`).
    pub(crate) material_textures: MaterialTextures,
    pub(crate) shadow_maps: ShadowMaps,
    /// What the shadow pass draws into every layer.
    pub(crate) shadow_draws: Vec<ShadowDraw>,
}

/// One caster in the shadow pass: a range of the frame's indices, drawn with
/// object `object`'s matrices into each layer whose view can see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadowDraw {
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
    pub object: u32,
    /// The layers it can be seen in, a bit each: it is drawn into those.
    pub layers: u128,
}

/// Indices are local to each draw (its vertex offset is separate), so 16
/// bits do whenever no mesh has more than 65536 vertices: less to fetch.
fn index_bytes(indices: &[u32]) -> (Vec<u8>, vk::IndexType) {
    if indices.iter().all(|&i| i <= u32::from(u16::MAX)) {
        let bytes = indices.iter().flat_map(|&i| (i as u16).to_ne_bytes());
        (bytes.collect(), vk::IndexType::UINT16)
    } else {
        (
            bytemuck::cast_slice(indices).to_vec(),
            vk::IndexType::UINT32,
        )
    }
}

/// A device-local buffer of `usage` and the staging buffer holding `data` for it.
fn staged(
    device: &Arc<Device>,
    name: &str,
    data: &[u8],
    usage: vk::BufferUsageFlags,
) -> Result<(Buffer, Buffer)> {
    let staging = Buffer::with_data(device, name, data, vk::BufferUsageFlags::TRANSFER_SRC)?;
    let local = Buffer::new(
        device,
        name,
        staging.size,
        usage | vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuOnly,
    )?;
    Ok((staging, local))
}

/// What a frame's descriptor set binds.
struct Bound<'a> {
    frame_ubo: &'a Buffer,
    objects: &'a Buffer,
    shadows: &'a Buffer,
    traced: &'a Buffer,
    /// Bindings 5, 6 and 7.
    textures: &'a [Texture; 3],
    maps: &'a ShadowMaps,
}

/// One descriptor set from its own pool: binding 0 the frame uniforms,
/// binding 1 the objects' storage buffer, binding 2 the shadows' uniforms,
/// binding 3 the shadow maps, binding 4 the traced objects' uniforms,
/// binding 5 the environment image, 6 the cube-map faces, 7 the planar
/// views (see `pipeline::layouts`).
fn descriptor_set(
    device: &Arc<Device>,
    layout: &DescriptorSetLayout,
    bound: Bound,
) -> Result<(DescriptorPool, vk::DescriptorSet)> {
    let Bound {
        frame_ubo,
        objects,
        shadows,
        traced,
        textures,
        maps,
    } = bound;
    let d = &device.raw;
    let pool_sizes = [
        vk::DescriptorType::UNIFORM_BUFFER,
        vk::DescriptorType::STORAGE_BUFFER,
        vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    ]
    .map(|ty| vk::DescriptorPoolSize {
        ty,
        descriptor_count: super::pipeline::SET_0
            .iter()
            .filter(|(_, t, _)| *t == ty)
            .count() as u32,
    });
    let pool_info = vk::DescriptorPoolCreateInfo::default()
        .max_sets(1)
        .pool_sizes(&pool_sizes);
    // SAFETY: a valid create info on a live device.
    let pool = DescriptorPool::from_raw(
        device,
        unsafe { d.create_descriptor_pool(&pool_info, None) }.check("vkCreateDescriptorPool")?,
    );
    let set_layouts = [layout.raw];
    let alloc = vk::DescriptorSetAllocateInfo::default()
        .descriptor_pool(pool.raw)
        .set_layouts(&set_layouts);
    // SAFETY: the pool has room for exactly this set.
    let set = unsafe { d.allocate_descriptor_sets(&alloc) }.check("vkAllocateDescriptorSets")?[0];
    let whole = |b: &Buffer| {
        [vk::DescriptorBufferInfo {
            buffer: b.raw,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }]
    };
    let (ubo_info, object_info) = (whole(frame_ubo), whole(objects));
    let shadow_info = whole(shadows);
    let traced_info = whole(traced);
    let texture_info = textures.each_ref().map(|t| {
        [vk::DescriptorImageInfo {
            sampler: t.sampler.raw,
            image_view: t.image.array_view,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }]
    });
    let map_info = [vk::DescriptorImageInfo {
        sampler: maps.sampler.raw,
        image_view: maps.image.array_view,
        image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    }];
    let writes = [
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(2)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .buffer_info(&shadow_info),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(5)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&texture_info[0]),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(6)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&texture_info[1]),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(7)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&texture_info[2]),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(4)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .buffer_info(&traced_info),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(3)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&map_info),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .buffer_info(&ubo_info),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(1)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .buffer_info(&object_info),
    ];
    // SAFETY: the set and buffers are live and not in use by the GPU.
    unsafe { d.update_descriptor_sets(&writes, &[]) };
    Ok((pool, set))
}

/// One draw call: a range of the frame's indices with its pipeline and material.
#[derive(Debug, Clone, Copy)]
pub struct Draw {
    pub key: PipelineKey,
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
    pub constants: GpuDraw,
    /// The viewport (and scissor) x, y, width, height in pixels.
    pub viewport: [u32; 4],
    /// Its set of texture maps (`FrameInput::material_sets`), where its
    /// key is `mapped`.
    pub texture: u32,
}

/// What a frame draws, already laid out for the GPU.
pub struct FrameInput<'a> {
    pub width: u32,
    pub height: u32,
    pub clear: [f32; 4],
    pub vertices: &'a [u8],
    pub indices: &'a [u32],
    /// The `Frame` uniform block.
    pub frame: &'a [u8],
    /// The `Objects` storage buffer.
    pub objects: &'a [u8],
    pub draws: &'a [Draw],
    /// The colour target's format; every draw's key names the same.
    pub format: vk::Format,
    /// Samples a pixel; every draw's key names the same.
    pub samples: u32,
    /// The `Shadows` uniform buffer (`glsl/shadows.glsl`).
    pub shadows: &'a [u8],
    /// The `Traced` uniform buffer (`glsl/optics.glsl`).
    pub traced: &'a [u8],
    /// The environment image: width, height and RGBA texels (none: empty).
    pub environment: (u32, u32, &'a [u8]),
    /// The cube-map faces and the planar views (`crate::optics::ViewImages`):
    /// width, height, layers and RGBA16 texels (none: empty).
    pub cube_faces: (u32, u32, u32, &'a [u8]),
    pub planar_views: (u32, u32, u32, &'a [u8]),
    /// Shadow-map layers (0: none) and their texels a side.
    pub shadow_layers: u32,
    pub shadow_size: u32,
    pub shadow_draws: &'a [ShadowDraw],
    /// The texture maps' images, and each set of maps draws use (its
    /// diffuse, specular and emission maps' entries in the images).
    pub material_textures: &'a [MaterialTextureData<'a>],
    pub material_sets: &'a [[Option<usize>; 3]],
}

/// The frame's sampled images: the environment (nearest), the cube-map
/// faces (bilinear where the device filters RGBA16 UNORM) and the planar
/// views (bindings 5, 6, 7).
fn textures(device: &Arc<Device>, commands: &Commands, input: &FrameInput) -> Result<[Texture; 3]> {
    let (w, h, texels) = input.environment;
    let views = |name, (width, height, layers, bytes), filter| TextureData {
        name,
        format: vk::Format::R16G16B16A16_UNORM,
        width,
        height,
        layers,
        bytes,
        filter,
    };
    let [environment, cube_faces, planar_views] = [
        TextureData {
            name: "environment image",
            format: vk::Format::R8G8B8A8_UNORM,
            width: w,
            height: h,
            layers: 1,
            bytes: texels,
            filter: vk::Filter::NEAREST,
        },
        // Bilinear where the device filters 16-bit UNORM (optional in
        // Vulkan), else nearest.
        views(
            "cube-map faces",
            input.cube_faces,
            if device.supports_linear_filter(vk::Format::R16G16B16A16_UNORM) {
                vk::Filter::LINEAR
            } else {
                vk::Filter::NEAREST
            },
        ),
        views("planar views", input.planar_views, vk::Filter::NEAREST),
    ];
    Ok([
        Texture::new(device, commands, &environment)?,
        Texture::new(device, commands, &cube_faces)?,
        Texture::new(device, commands, &planar_views)?,
    ])
}

/// Uploads a frame's data: vertices and indices through staging into
/// device-local buffers (waiting for the copies), uniforms and matrices into
/// host-visible ones, and the descriptor set that binds them.
pub(crate) fn upload(
    device: &Arc<Device>,
    commands: &Commands,
    [set_layout, texture_layout]: [&DescriptorSetLayout; 2],
    shadow_pass: vk::RenderPass,
    input: &FrameInput,
) -> Result<Resident> {
    let (index_bytes, index_type) = index_bytes(input.indices);
    let (staging_vertices, vertices) = staged(
        device,
        "vertices",
        input.vertices,
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;
    let (staging_indices, indices) = staged(
        device,
        "indices",
        &index_bytes,
        vk::BufferUsageFlags::INDEX_BUFFER,
    )?;
    // Uniforms are small and written once: host-visible is right.
    let frame_ubo = Buffer::with_data(
        device,
        "frame uniforms",
        input.frame,
        vk::BufferUsageFlags::UNIFORM_BUFFER,
    )?;
    let objects = Buffer::with_data(
        device,
        "objects",
        input.objects,
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )?;
    let shadows = Buffer::with_data(
        device,
        "shadow layers",
        input.shadows,
        vk::BufferUsageFlags::UNIFORM_BUFFER,
    )?;
    let traced = Buffer::with_data(
        device,
        "traced objects",
        input.traced,
        vk::BufferUsageFlags::UNIFORM_BUFFER,
    )?;
    let textures = textures(device, commands, input)?;
    // Set 1 is read by the draws with textures or vertex colours only.
    let mapped = input.draws.iter().any(|d| d.key.mapped());
    let material_textures = if mapped {
        MaterialTextures::new(
            device,
            commands,
            texture_layout,
            input.material_textures,
            input.material_sets,
        )?
    } else {
        MaterialTextures::none()
    };
    let shadow_maps = ShadowMaps::new(
        device,
        commands,
        shadow_pass,
        input.shadow_size,
        input.shadow_layers,
    )?;
    let (pool, set) = descriptor_set(
        device,
        set_layout,
        Bound {
            frame_ubo: &frame_ubo,
            objects: &objects,
            shadows: &shadows,
            traced: &traced,
            textures: &textures,
            maps: &shadow_maps,
        },
    )?;

    if !input.indices.is_empty() {
        let d = &device.raw;
        // SAFETY: both copies fit their buffers; the barrier makes the
        // copies visible to vertex input before any draw.
        commands.submit_once(|cmd| unsafe {
            for (src, dst) in [(&staging_vertices, &vertices), (&staging_indices, &indices)] {
                let region = [vk::BufferCopy {
                    src_offset: 0,
                    dst_offset: 0,
                    size: src.size,
                }];
                d.cmd_copy_buffer(cmd, src.raw, dst.raw, &region);
            }
            command::buffer_barrier(
                d,
                cmd,
                (
                    vk::PipelineStageFlags::TRANSFER,
                    vk::AccessFlags::TRANSFER_WRITE,
                ),
                vk::PipelineStageFlags::VERTEX_INPUT,
                &[
                    (vertices.raw, vk::AccessFlags::VERTEX_ATTRIBUTE_READ),
                    (indices.raw, vk::AccessFlags::INDEX_READ),
                ],
            );
        })?;
    }
    Ok(Resident {
        width: input.width,
        height: input.height,
        format: input.format,
        samples: input.samples,
        clear: input.clear,
        draws: input.draws.to_vec(),
        has_geometry: !input.indices.is_empty(),
        index_type,
        set,
        _pool: pool,
        vertices,
        indices,
        frame_ubo,
        objects,
        shadows,
        traced,
        _textures: textures,
        material_textures,
        shadow_maps,
        shadow_draws: input.shadow_draws.to_vec(),
    })
}
