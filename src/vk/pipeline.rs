//! The render pass, descriptor and pipeline layouts, and the graphics
//! pipelines, one per `PipelineKey`: the shader variant (shading mode and
//! interpolation, compiled separately by build.rs) plus specialization
//! constants for what the lighting models (light count, specular model,
//! local viewer), so unused terms are compiled out.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::objects::{DescriptorSetLayout, Pipeline, PipelineLayout, RenderPass, ShaderModule};
use crate::error::{Result, VkCheck};
use crate::material::GpuDraw;
use crate::scene::{Interpolation, Shading};

/// Everything that selects a distinct pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    pub shading: Shading,
    pub interpolation: Interpolation,
    pub specular_phong: bool,
    pub local_viewer: bool,
    pub light_count: u32,
    pub cull_back: bool,
    /// The colour target's format (the render pass it is made for).
    pub format: vk::Format,
    pub encode_srgb: bool,
    /// Dither to `levels` (R, G, B) in the shader.
    pub dither: bool,
    pub levels: [u32; 3],
    /// The unspecialised pipeline: light count from push constants, every kind handled.
    pub general: bool,
    pub any_positional: bool,
    pub any_spot: bool,
    /// The draw's first light in the frame's (specialised pipelines only).
    pub first_light: u32,
    /// A ray-cast sphere (`Surface::RayCast`): Phong shading, perspective-correct
    /// interpolation of the bounding polyhedron's points, depth from the shader.
    pub ray_cast: bool,
    /// The camera is orthographic (sets the ray-cast rays' origin and direction).
    pub orthographic: bool,
}

/// Colour and depth, both cleared, kept and left ready for the copy to the
/// host (depth gives the coverage the image comparisons need); one subpass.
pub fn render_pass(
    device: &Arc<Device>,
    colour_format: vk::Format,
    depth_format: vk::Format,
) -> Result<RenderPass> {
    let attachments = [
        vk::AttachmentDescription::default()
            .format(colour_format)
            .samples(vk::SampleCountFlags::TYPE_1)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
        vk::AttachmentDescription::default()
            .format(depth_format)
            .samples(vk::SampleCountFlags::TYPE_1)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
    ];
    let colour_ref = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let depth_ref = vk::AttachmentReference {
        attachment: 1,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&colour_ref)
        .depth_stencil_attachment(&depth_ref)];
    let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
        | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let dependencies = [
        // Earlier use of the attachments (a previous frame's copy, its depth
        // tests) finishes before this frame clears them.
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(attachment_stages | vk::PipelineStageFlags::TRANSFER)
            .dst_stage_mask(attachment_stages)
            .src_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
                    | vk::AccessFlags::TRANSFER_READ,
            )
            .dst_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ,
            ),
        // Colour and depth are written before they are copied to host buffers.
        vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(attachment_stages)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .src_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            )
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ),
    ];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(&attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    // SAFETY: the create info points only at locals.
    let raw = unsafe { device.raw.create_render_pass(&info, None) }.check("vkCreateRenderPass")?;
    Ok(RenderPass::from_raw(device, raw))
}

/// Set 0: binding 0 the frame's lights (uniform), binding 1 the objects'
/// matrices (storage, indexed by the push constants). Push constants: `GpuDraw`.
pub fn layouts(device: &Arc<Device>) -> Result<(DescriptorSetLayout, PipelineLayout)> {
    let bindings = [
        vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT),
        vk::DescriptorSetLayoutBinding::default()
            .binding(1)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT),
    ];
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
    // SAFETY: the create info points only at locals.
    let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
        .check("vkCreateDescriptorSetLayout")?;
    let set_layout = DescriptorSetLayout::from_raw(device, raw);
    let push = [vk::PushConstantRange {
        stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
        offset: 0,
        size: std::mem::size_of::<GpuDraw>() as u32,
    }];
    let set_layouts = [set_layout.raw];
    let info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(&set_layouts)
        .push_constant_ranges(&push);
    // SAFETY: the set layout is live.
    let raw = unsafe { device.raw.create_pipeline_layout(&info, None) }
        .check("vkCreatePipelineLayout")?;
    Ok((set_layout, PipelineLayout::from_raw(device, raw)))
}

/// Position and normal, f32 each; what `renderer` uploads.
pub const VERTEX_STRIDE: u32 = 24;

pub fn graphics_pipeline(
    device: &Arc<Device>,
    layout: &PipelineLayout,
    render_pass: vk::RenderPass,
    key: &PipelineKey,
) -> Result<Pipeline> {
    let (vert_spv, frag_spv) = if key.ray_cast {
        crate::shaders::ray_cast_sphere()
    } else {
        crate::shaders::mesh(key.shading, key.interpolation)
    };
    let vert = ShaderModule::new(device, vert_spv)?;
    let frag = ShaderModule::new(device, frag_spv)?;

    // Ids 0-2 and 8-11 are glsl/lighting.glsl's, 3-7 glsl/output.glsl's
    // (floats for the levels), 12 glsl/objects.glsl's.
    let constants: [u32; 13] = [
        key.light_count,
        u32::from(key.specular_phong),
        u32::from(key.local_viewer),
        u32::from(key.encode_srgb),
        u32::from(key.dither),
        (key.levels[0] as f32).to_bits(),
        (key.levels[1] as f32).to_bits(),
        (key.levels[2] as f32).to_bits(),
        u32::from(key.general),
        u32::from(key.any_positional),
        u32::from(key.any_spot),
        key.first_light,
        u32::from(key.orthographic),
    ];
    let entries =
        std::array::from_fn::<_, 13, _>(|id| id as u32).map(|id| vk::SpecializationMapEntry {
            constant_id: id,
            offset: id * 4,
            size: 4,
        });
    let spec = vk::SpecializationInfo::default()
        .map_entries(&entries)
        .data(bytemuck::cast_slice(&constants));
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vert.raw)
            .name(c"main")
            .specialization_info(&spec),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(frag.raw)
            .name(c"main")
            .specialization_info(&spec),
    ];
    let bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: VERTEX_STRIDE,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attributes = [
        vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 0,
        },
        vk::VertexInputAttributeDescription {
            location: 1,
            binding: 0,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 12,
        },
    ];
    // A ray-cast sphere finds its normals per pixel: its shader reads positions only.
    let used = if key.ray_cast { 1 } else { 2 };
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes[..used]);
    let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    // Vulkan decides facing in framebuffer coordinates, whose Y points down;
    // the projection negates Y to match, and its sign convention for "counter-
    // clockwise" (the spec's area formula) then agrees with OpenGL's.
    let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(if key.cull_back {
            vk::CullModeFlags::BACK
        } else {
            vk::CullModeFlags::NONE
        })
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(vk::CompareOp::LESS);
    let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA)];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&input_assembly)
        .viewport_state(&viewport)
        .rasterization_state(&rasterization)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout.raw)
        .render_pass(render_pass)
        .subpass(0);
    // SAFETY: every referenced object is live for the call; the shader
    // modules may be destroyed once the pipeline exists.
    let raw = unsafe {
        device
            .raw
            .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
    }
    .map_err(|(_, r)| r)
    .check("vkCreateGraphicsPipelines")?[0];
    Ok(Pipeline::from_raw(device, raw))
}
