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
use crate::modes::{Interpolation, Shading};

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
    /// Samples a pixel: 1, or 2, 4 or 8 for multisampling.
    pub samples: u32,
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
    /// A ray-cast sphere whose bound the near or far plane cuts: its back
    /// faces are drawn instead, which cover the sphere wherever it is visible.
    pub ray_cast_back: bool,
    /// The draw's one light, as constants (specialized pipelines of draws
    /// lit by a single light).
    pub constant_light: Option<ConstantLight>,
    /// The cost floor: transform only and one constant colour (`bench --floor`).
    pub floor: bool,
    /// The camera is orthographic (sets the ray-cast rays' origin and direction).
    pub orthographic: bool,
    /// Some light casts shadows: draws that receive them look up the maps.
    pub shadows: bool,
    /// Shadow maps are read with percentage-closer filtering.
    pub shadow_pcf: bool,
    /// Some light has shadow maps (without, their lookups are compiled out).
    pub shadow_maps: bool,
    /// The shapes ray-cast shadows are tested against, a bit each
    /// (`crate::shadows::Shape`); the others' tests are compiled out.
    pub shadow_shapes: u32,
    /// The draw reflects or refracts: it traces rays (`glsl/optics.glsl`).
    pub optics: bool,
    /// How the draw's rays find what they see (`glsl/optics.glsl`
    /// OPTICS_PATH); the other methods' code is compiled out.
    pub optics_path: OpticsPath,
    /// The draw refracts (without, the refracted ray's code is compiled out).
    pub refracts: bool,
    /// Round spheres' shadow-ray tests compiled in (`glsl/shadows.glsl`
    /// SPEC_RAYS): how many, and their constants 100.. in order.
    pub spec_rays: u32,
    pub spec_ray_values: [u32; crate::shadows::SPEC_RAY_VALUES],
    /// A diffuse map modulates the material's ambient and diffuse (set 1).
    pub textured: bool,
    /// Vertex colours replace the material's ambient and diffuse.
    pub vertex_colors: bool,
    /// A specular map modulates its specular colour, an emission map its
    /// emission (set 1).
    pub specular_mapped: bool,
    pub emission_mapped: bool,
}

impl PipelineKey {
    /// Texture maps or vertex colours colour the draw: its shaders are the
    /// MAPPED variants, which read set 1 and every vertex attribute.
    pub fn mapped(&self) -> bool {
        self.textured || self.vertex_colors || self.specular_mapped || self.emission_mapped
    }
}

/// How a reflecting or refracting draw's rays find what they see, as the
/// shader's OPTICS_PATH: one method compiled in, or (`Any`: the general
/// pipeline, and draws without optics) the one `GpuDraw::optics` names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OpticsPath {
    Any = 0,
    RayCast = 1,
    CubeMap = 2,
    Planar = 3,
}

/// A light compiled into a pipeline: its values (as f32 bits, so the key
/// can be hashed) in `SpecConstants::light` order, and which terms it needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ConstantLight {
    pub values: [u32; 21],
    /// The attenuation is not 1 everywhere (kl or kq nonzero, or kc > 1).
    pub attenuated: bool,
    /// The light's ambient term is not zero.
    pub ambient: bool,
}

/// How a multisampled frame's colour is resolved into the image the host
/// reads (`super::resolve` has the subpass). Both give the same pixels (`tests/render.rs` checks); they
/// differ in cost. On lavapipe here (1024x1024, 4 samples) the subpass
/// saves about 70 ms of a cold process's first frame and costs about 2 ms
/// more on every later one (steady medians 14.6 against 12.8 ms empty, 38.9
/// against 36.7 ms for the ray-cast grid), so commands that draw a scene
/// once (render, gallery, compare, validate, watch) take the subpass, and
/// those that draw it many times (bench, study, turntables) the attachment.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum ResolveMethod {
    /// The render pass's second subpass, with this module's shader.
    #[default]
    Subpass,
    /// The subpass's resolve attachment: the driver's own resolve.
    Attachment,
}

/// Colour and depth, both cleared, kept and left ready for the copy to the
/// host (depth gives the coverage the image comparisons need); one subpass.
/// With `samples` > 1 both are multisampled and only resolved into a
/// single-sample image for the copy (attachment 2), the samples themselves
/// not kept, and depth not read back (coverage then comes from the resolved
/// alpha). `resolve` says how: by the subpass's resolve attachment, or by a
/// second subpass that reads the samples as an input attachment
/// (`super::resolve`).
pub fn render_pass(
    device: &Arc<Device>,
    color_format: vk::Format,
    depth_format: vk::Format,
    samples: u32,
    resolve: ResolveMethod,
) -> Result<RenderPass> {
    let multisampled = samples > 1;
    let by_subpass = multisampled && resolve == ResolveMethod::Subpass;
    let count = vk::SampleCountFlags::from_raw(samples);
    let (store, final_layout) = if multisampled {
        (
            vk::AttachmentStoreOp::DONT_CARE,
            if by_subpass {
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
            } else {
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL
            },
        )
    } else {
        (
            vk::AttachmentStoreOp::STORE,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        )
    };
    let mut attachments = vec![
        vk::AttachmentDescription::default()
            .format(color_format)
            .samples(count)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(store)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(final_layout),
        vk::AttachmentDescription::default()
            .format(depth_format)
            .samples(count)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(store)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(if multisampled {
                vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
            } else {
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL
            }),
    ];
    if multisampled {
        attachments.push(
            vk::AttachmentDescription::default()
                .format(color_format)
                .samples(vk::SampleCountFlags::TYPE_1)
                .load_op(vk::AttachmentLoadOp::DONT_CARE)
                .store_op(vk::AttachmentStoreOp::STORE)
                .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
                .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
                .initial_layout(vk::ImageLayout::UNDEFINED)
                .final_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
        );
    }
    let color_ref = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let depth_ref = vk::AttachmentReference {
        attachment: 1,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let samples_ref = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    }];
    let resolved_ref = [vk::AttachmentReference {
        attachment: 2,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let mut first = vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_ref)
        .depth_stencil_attachment(&depth_ref);
    if multisampled && !by_subpass {
        first = first.resolve_attachments(&resolved_ref);
    }
    let mut subpasses = vec![first];
    if by_subpass {
        subpasses.push(
            vk::SubpassDescription::default()
                .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
                .input_attachments(&samples_ref)
                .color_attachments(&resolved_ref),
        );
    }
    let dependencies = main_pass_dependencies(subpasses.len() as u32 - 1, by_subpass);
    create_render_pass(device, &attachments, &subpasses, &dependencies)
}

/// A render pass of these attachments, subpasses and dependencies.
fn create_render_pass(
    device: &Arc<Device>,
    attachments: &[vk::AttachmentDescription],
    subpasses: &[vk::SubpassDescription],
    dependencies: &[vk::SubpassDependency],
) -> Result<RenderPass> {
    let info = vk::RenderPassCreateInfo::default()
        .attachments(attachments)
        .subpasses(subpasses)
        .dependencies(dependencies);
    // SAFETY: the create info points only at the caller's slices, live for the call.
    let raw = unsafe { device.raw.create_render_pass(&info, None) }.check("vkCreateRenderPass")?;
    Ok(RenderPass::from_raw(device, raw))
}

/// The main render pass's dependencies: with the frame before and the copy
/// after, and with the resolve subpass (`by_subpass`) between the two
/// subpasses; `last` is the last subpass.
fn main_pass_dependencies(last: u32, by_subpass: bool) -> Vec<vk::SubpassDependency> {
    let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
        | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let mut dependencies = vec![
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
        // Colour (resolved, with samples) and depth are written before they
        // are copied to host buffers.
        vk::SubpassDependency::default()
            .src_subpass(last)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(attachment_stages)
            .dst_stage_mask(vk::PipelineStageFlags::TRANSFER)
            .src_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            )
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ),
    ];
    if by_subpass {
        dependencies.extend([
            // The previous frame's copy of the resolved image finishes
            // before the resolve writes it again.
            vk::SubpassDependency::default()
                .src_subpass(vk::SUBPASS_EXTERNAL)
                .dst_subpass(1)
                .src_stage_mask(vk::PipelineStageFlags::TRANSFER)
                .dst_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
                .src_access_mask(vk::AccessFlags::TRANSFER_READ)
                .dst_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE),
            // Every sample is written before the resolve reads its pixel's.
            vk::SubpassDependency::default()
                .src_subpass(0)
                .dst_subpass(1)
                .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
                .dst_stage_mask(vk::PipelineStageFlags::FRAGMENT_SHADER)
                .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
                .dst_access_mask(vk::AccessFlags::INPUT_ATTACHMENT_READ)
                .dependency_flags(vk::DependencyFlags::BY_REGION),
        ]);
    }
    dependencies
}

/// Set 0's bindings, one descriptor each: (binding, type, stages). The
/// layout (`layouts`) and the descriptor pool (`upload::descriptor_set`)
/// are both made from it.
pub const SET_0: [(u32, vk::DescriptorType, vk::ShaderStageFlags); 8] = {
    use vk::DescriptorType as T;
    let both = vk::ShaderStageFlags::from_raw(
        vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
    );
    let fragment = vk::ShaderStageFlags::FRAGMENT;
    [
        (0, T::UNIFORM_BUFFER, both),             // the frame's lights
        (1, T::STORAGE_BUFFER, both),             // the objects' matrices
        (2, T::UNIFORM_BUFFER, both),             // the shadow layers and ray tests
        (3, T::COMBINED_IMAGE_SAMPLER, both),     // the shadow maps
        (4, T::UNIFORM_BUFFER, fragment),         // the objects traced rays meet
        (5, T::COMBINED_IMAGE_SAMPLER, fragment), // the environment image
        (6, T::COMBINED_IMAGE_SAMPLER, fragment), // the cube-map faces
        (7, T::COMBINED_IMAGE_SAMPLER, fragment), // the planar views
    ]
};

/// Set 0: binding 0 the frame's lights (uniform), binding 1 the objects'
/// matrices (storage, indexed by the push constants), binding 2 the shadow
/// layers and ray-cast casters (uniform: lavapipe reads storage buffers a
/// lane at a time, and every shadowed fragment reads these), binding 3 the
/// shadow maps, binding 4 the objects as traced rays see them (uniform),
/// binding 5 the environment image, 6 the cube-map faces (bilinear), 7 the
/// planar reflectors' views (2D arrays, `vk::texture`).
/// Push constants: `GpuDraw`.
/// Set 1, bound per draw: bindings 0, 1 and 2 the draw's diffuse, specular
/// and emission maps (`vk::texture::MaterialTextures`).
pub fn layouts(
    device: &Arc<Device>,
) -> Result<(DescriptorSetLayout, DescriptorSetLayout, PipelineLayout)> {
    let bindings = SET_0.map(|(binding, ty, stages)| {
        vk::DescriptorSetLayoutBinding::default()
            .binding(binding)
            .descriptor_type(ty)
            .descriptor_count(1)
            .stage_flags(stages)
    });
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
    // SAFETY: the create info points only at locals.
    let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
        .check("vkCreateDescriptorSetLayout")?;
    let set_layout = DescriptorSetLayout::from_raw(device, raw);
    let texture_binding = [0, 1, 2].map(|binding| {
        vk::DescriptorSetLayoutBinding::default()
            .binding(binding)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)
    });
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&texture_binding);
    // SAFETY: the create info points only at locals.
    let raw = unsafe { device.raw.create_descriptor_set_layout(&info, None) }
        .check("vkCreateDescriptorSetLayout")?;
    let texture_layout = DescriptorSetLayout::from_raw(device, raw);
    let push = [vk::PushConstantRange {
        stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
        offset: 0,
        size: std::mem::size_of::<GpuDraw>() as u32,
    }];
    let set_layouts = [set_layout.raw, texture_layout.raw];
    let info = vk::PipelineLayoutCreateInfo::default()
        .set_layouts(&set_layouts)
        .push_constant_ranges(&push);
    // SAFETY: the set layouts are live.
    let raw = unsafe { device.raw.create_pipeline_layout(&info, None) }
        .check("vkCreatePipelineLayout")?;
    Ok((
        set_layout,
        texture_layout,
        PipelineLayout::from_raw(device, raw),
    ))
}

/// One vertex as `renderer` uploads it and `glsl/mesh.vert` reads it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    /// RGB and an unused alpha, 8-bit UNORM.
    pub color: [u8; 4],
}

impl Vertex {
    /// (location, the GLSL input's name, format, offset) of each field.
    pub const FIELDS: [(u32, &'static str, vk::Format, usize); 4] = [
        (
            0,
            "in_position",
            vk::Format::R32G32B32_SFLOAT,
            std::mem::offset_of!(Vertex, position),
        ),
        (
            1,
            "in_normal",
            vk::Format::R32G32B32_SFLOAT,
            std::mem::offset_of!(Vertex, normal),
        ),
        (
            2,
            "in_uv",
            vk::Format::R32G32_SFLOAT,
            std::mem::offset_of!(Vertex, uv),
        ),
        (
            3,
            "in_color",
            vk::Format::R8G8B8A8_UNORM,
            std::mem::offset_of!(Vertex, color),
        ),
    ];

    fn attributes() -> [vk::VertexInputAttributeDescription; 4] {
        Self::FIELDS.map(
            |(location, _, format, offset)| vk::VertexInputAttributeDescription {
                location,
                binding: 0,
                format,
                offset: offset as u32,
            },
        )
    }
}

/// The specialization constants of the mesh shaders, in `constant_id`
/// order, 4 bytes each (booleans as VkBool32): ids 0-2, 8-11 and 14-37 are
/// `glsl/lighting.glsl`'s, 3-7 `glsl/output.glsl`'s, 12-13 `glsl/objects.glsl`'s,
/// 38-41 and 43 `glsl/shadows.glsl`'s, 42 and 44-45 `glsl/optics.glsl`'s; then
/// ids 100.. the round spheres' shadow-ray tests (`PipelineKey::spec_ray_values`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SpecConstants {
    pub light_count: u32,
    pub specular_phong: u32,
    pub local_viewer: u32,
    pub encode_srgb: u32,
    pub dither: u32,
    pub levels_r: f32,
    pub levels_g: f32,
    pub levels_b: f32,
    pub general: u32,
    pub any_positional: u32,
    pub any_spot: u32,
    pub first_light: u32,
    pub orthographic: u32,
    pub cull_back: u32,
    pub const_light: u32,
    pub attenuated: u32,
    pub light_ambient: u32,
    /// The constant light's position, ambient, diffuse, specular, spot
    /// and attenuation, as `GpuLight` has them (less the unused w's).
    pub light: [f32; 21],
    pub shadows: u32,
    pub shadow_pcf: u32,
    pub shadow_maps: u32,
    pub shadow_shapes: u32,
    pub optics: u32,
    pub spec_rays: u32,
    pub optics_path: u32,
    pub refracts: u32,
    pub textured: u32,
    pub vertex_colors: u32,
    pub specular_mapped: u32,
    pub emission_mapped: u32,
}

impl SpecConstants {
    /// (constant_id, the GLSL constant's name and type, offset) of each field.
    pub const FIELDS: [(u32, &'static str, &'static str, usize); 50] = {
        use std::mem::offset_of;
        [
            (0, "LIGHT_COUNT", "int", offset_of!(Self, light_count)),
            (
                1,
                "SPECULAR_PHONG",
                "bool",
                offset_of!(Self, specular_phong),
            ),
            (2, "LOCAL_VIEWER", "bool", offset_of!(Self, local_viewer)),
            (3, "ENCODE_SRGB", "bool", offset_of!(Self, encode_srgb)),
            (4, "DITHER", "bool", offset_of!(Self, dither)),
            (5, "LEVELS_R", "float", offset_of!(Self, levels_r)),
            (6, "LEVELS_G", "float", offset_of!(Self, levels_g)),
            (7, "LEVELS_B", "float", offset_of!(Self, levels_b)),
            (8, "GENERAL", "bool", offset_of!(Self, general)),
            (
                9,
                "ANY_POSITIONAL",
                "bool",
                offset_of!(Self, any_positional),
            ),
            (10, "ANY_SPOT", "bool", offset_of!(Self, any_spot)),
            (11, "FIRST_LIGHT", "int", offset_of!(Self, first_light)),
            (12, "ORTHOGRAPHIC", "bool", offset_of!(Self, orthographic)),
            (13, "CULL_BACK", "bool", offset_of!(Self, cull_back)),
            (14, "CONST_LIGHT", "bool", offset_of!(Self, const_light)),
            (15, "ATTENUATED", "bool", offset_of!(Self, attenuated)),
            (16, "LIGHT_AMBIENT", "bool", offset_of!(Self, light_ambient)),
            (17, "L_POS_X", "float", offset_of!(Self, light)),
            (18, "L_POS_Y", "float", offset_of!(Self, light) + 4),
            (19, "L_POS_Z", "float", offset_of!(Self, light) + 8),
            (20, "L_POS_W", "float", offset_of!(Self, light) + 12),
            (21, "L_AMBIENT_R", "float", offset_of!(Self, light) + 16),
            (22, "L_AMBIENT_G", "float", offset_of!(Self, light) + 20),
            (23, "L_AMBIENT_B", "float", offset_of!(Self, light) + 24),
            (24, "L_DIFFUSE_R", "float", offset_of!(Self, light) + 28),
            (25, "L_DIFFUSE_G", "float", offset_of!(Self, light) + 32),
            (26, "L_DIFFUSE_B", "float", offset_of!(Self, light) + 36),
            (27, "L_SPECULAR_R", "float", offset_of!(Self, light) + 40),
            (28, "L_SPECULAR_G", "float", offset_of!(Self, light) + 44),
            (29, "L_SPECULAR_B", "float", offset_of!(Self, light) + 48),
            (30, "L_SPOT_X", "float", offset_of!(Self, light) + 52),
            (31, "L_SPOT_Y", "float", offset_of!(Self, light) + 56),
            (32, "L_SPOT_Z", "float", offset_of!(Self, light) + 60),
            (33, "L_SPOT_W", "float", offset_of!(Self, light) + 64),
            (34, "L_ATT_C", "float", offset_of!(Self, light) + 68),
            (35, "L_ATT_L", "float", offset_of!(Self, light) + 72),
            (36, "L_ATT_Q", "float", offset_of!(Self, light) + 76),
            (37, "L_ATT_E", "float", offset_of!(Self, light) + 80),
            (38, "SHADOWS", "bool", offset_of!(Self, shadows)),
            (39, "SHADOW_PCF", "bool", offset_of!(Self, shadow_pcf)),
            (40, "SHADOW_MAPS", "bool", offset_of!(Self, shadow_maps)),
            (41, "SHADOW_SHAPES", "int", offset_of!(Self, shadow_shapes)),
            (42, "OPTICS", "bool", offset_of!(Self, optics)),
            (43, "SPEC_RAYS", "int", offset_of!(Self, spec_rays)),
            (44, "OPTICS_PATH", "int", offset_of!(Self, optics_path)),
            (45, "REFRACTS", "bool", offset_of!(Self, refracts)),
            (46, "TEXTURED", "bool", offset_of!(Self, textured)),
            (47, "VERTEX_COLORS", "bool", offset_of!(Self, vertex_colors)),
            (
                48,
                "SPECULAR_MAPPED",
                "bool",
                offset_of!(Self, specular_mapped),
            ),
            (
                49,
                "EMISSION_MAPPED",
                "bool",
                offset_of!(Self, emission_mapped),
            ),
        ]
    };

    pub fn of(key: &PipelineKey) -> Self {
        SpecConstants {
            light_count: key.light_count,
            specular_phong: key.specular_phong.into(),
            local_viewer: key.local_viewer.into(),
            encode_srgb: key.encode_srgb.into(),
            dither: key.dither.into(),
            levels_r: key.levels[0] as f32,
            levels_g: key.levels[1] as f32,
            levels_b: key.levels[2] as f32,
            general: key.general.into(),
            any_positional: key.any_positional.into(),
            any_spot: key.any_spot.into(),
            first_light: key.first_light,
            orthographic: key.orthographic.into(),
            cull_back: key.cull_back.into(),
            const_light: key.constant_light.is_some().into(),
            attenuated: key.constant_light.is_none_or(|l| l.attenuated).into(),
            light_ambient: key.constant_light.is_none_or(|l| l.ambient).into(),
            light: key
                .constant_light
                .map_or([0.0; 21], |l| l.values.map(f32::from_bits)),
            shadows: key.shadows.into(),
            shadow_pcf: key.shadow_pcf.into(),
            shadow_maps: key.shadow_maps.into(),
            shadow_shapes: key.shadow_shapes,
            optics: key.optics.into(),
            spec_rays: key.spec_rays,
            optics_path: key.optics_path as u32,
            refracts: key.refracts.into(),
            textured: key.textured.into(),
            vertex_colors: key.vertex_colors.into(),
            specular_mapped: key.specular_mapped.into(),
            emission_mapped: key.emission_mapped.into(),
        }
    }

    fn map_entries() -> [vk::SpecializationMapEntry; 50] {
        Self::FIELDS.map(|(constant_id, _, _, offset)| vk::SpecializationMapEntry {
            constant_id,
            offset: offset as u32,
            size: 4,
        })
    }
}

pub fn graphics_pipeline(
    device: &Arc<Device>,
    layout: &PipelineLayout,
    render_pass: vk::RenderPass,
    key: &PipelineKey,
) -> Result<Pipeline> {
    let (vert_spv, frag_spv) = if key.floor {
        crate::shaders::floor()
    } else if key.ray_cast {
        crate::shaders::mesh(
            key.shading,
            key.interpolation,
            Some(key.ray_cast_back),
            (key.shadows || key.optics, key.optics),
            false,
        )
    } else {
        // Flat and Gouraud draws that shadows fall on or that trace rays
        // carry the fragment's point and normal (the SHADOWED variants).
        crate::shaders::mesh(
            key.shading,
            key.interpolation,
            None,
            (key.shadows || key.optics, key.optics),
            key.mapped(),
        )
    };
    let vert = ShaderModule::new(device, vert_spv)?;
    let frag = ShaderModule::new(device, frag_spv)?;

    let constants = SpecConstants::of(key);
    let mut entries = SpecConstants::map_entries().to_vec();
    let base = std::mem::size_of::<SpecConstants>();
    entries.extend(
        (0..key.spec_ray_values.len()).map(|j| vk::SpecializationMapEntry {
            constant_id: 100 + j as u32,
            offset: (base + 4 * j) as u32,
            size: 4,
        }),
    );
    let mut data = bytemuck::bytes_of(&constants).to_vec();
    data.extend_from_slice(bytemuck::cast_slice(&key.spec_ray_values));
    let spec = vk::SpecializationInfo::default()
        .map_entries(&entries)
        .data(&data);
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
        stride: std::mem::size_of::<Vertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attributes = Vertex::attributes();
    // A ray-cast sphere finds its normals per pixel, and the cost floor needs
    // none: their shaders read positions only. Texture coordinates and
    // colours are read by the MAPPED variants only.
    let used = if key.ray_cast || key.floor {
        1
    } else if key.mapped() {
        4
    } else {
        2
    };
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes[..used]);
    // Vulkan decides facing in framebuffer coordinates, whose Y points down;
    // the projection negates Y to match, and its sign convention for "counter-
    // clockwise" (the spec's area formula) then agrees with OpenGL's.
    let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(if key.ray_cast_back {
            vk::CullModeFlags::FRONT
        } else if key.cull_back {
            vk::CullModeFlags::BACK
        } else {
            vk::CullModeFlags::NONE
        })
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let output = Output {
        render_pass,
        subpass: 0,
        samples: key.samples,
        color: true,
        depth: true,
    };
    create(
        device,
        layout,
        &output,
        &stages,
        &vertex_input,
        &rasterization,
    )
}

/// What a pipeline draws into: a subpass of a render pass, its sample
/// count, and whether it writes one colour attachment and tests and writes
/// depth.
pub(super) struct Output {
    pub render_pass: vk::RenderPass,
    pub subpass: u32,
    pub samples: u32,
    pub color: bool,
    pub depth: bool,
}

/// A triangle-list pipeline with the viewport and scissor dynamic; with
/// `output.depth` a depth test and write (less), with `output.color` one
/// colour attachment written.
pub(super) fn create(
    device: &Arc<Device>,
    layout: &PipelineLayout,
    output: &Output,
    stages: &[vk::PipelineShaderStageCreateInfo],
    vertex_input: &vk::PipelineVertexInputStateCreateInfo,
    rasterization: &vk::PipelineRasterizationStateCreateInfo,
) -> Result<Pipeline> {
    let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::from_raw(output.samples));
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(vk::CompareOp::LESS);
    let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA)];
    let blend = if output.color {
        vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments)
    } else {
        vk::PipelineColorBlendStateCreateInfo::default()
    };
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let mut info = vk::GraphicsPipelineCreateInfo::default()
        .stages(stages)
        .vertex_input_state(vertex_input)
        .input_assembly_state(&input_assembly)
        .viewport_state(&viewport)
        .rasterization_state(rasterization)
        .multisample_state(&multisample)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout.raw)
        .render_pass(output.render_pass)
        .subpass(output.subpass);
    if output.depth {
        info = info.depth_stencil_state(&depth);
    }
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

/// The shadow pass's render pass: one depth attachment (a shadow-map layer),
/// cleared, written, and left for the main pass's shaders to sample.
pub fn shadow_render_pass(device: &Arc<Device>, format: vk::Format) -> Result<RenderPass> {
    let attachments = [vk::AttachmentDescription::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)];
    let depth_ref = vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let subpasses = [vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .depth_stencil_attachment(&depth_ref)];
    let tests =
        vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let shaders = vk::PipelineStageFlags::VERTEX_SHADER | vk::PipelineStageFlags::FRAGMENT_SHADER;
    let dependencies = [
        // The previous frame's lookups finish before the layer is cleared.
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(shaders)
            .dst_stage_mask(tests)
            .src_access_mask(vk::AccessFlags::SHADER_READ)
            .dst_access_mask(
                vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
        // The depths are written before the main pass samples them.
        vk::SubpassDependency::default()
            .src_subpass(0)
            .dst_subpass(vk::SUBPASS_EXTERNAL)
            .src_stage_mask(tests)
            .dst_stage_mask(shaders)
            .src_access_mask(vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE)
            .dst_access_mask(vk::AccessFlags::SHADER_READ),
    ];
    create_render_pass(device, &attachments, &subpasses, &dependencies)
}

/// The shadow pass's pipeline: positions only, depth test and write, no
/// culling (either side of a caster may face the light), no colour.
pub fn shadow_pipeline(
    device: &Arc<Device>,
    layout: &PipelineLayout,
    render_pass: vk::RenderPass,
) -> Result<Pipeline> {
    let vert = ShaderModule::new(device, crate::shaders::shadow())?;
    let stages = [vk::PipelineShaderStageCreateInfo::default()
        .stage(vk::ShaderStageFlags::VERTEX)
        .module(vert.raw)
        .name(c"main")];
    let bindings = [vk::VertexInputBindingDescription {
        binding: 0,
        stride: std::mem::size_of::<Vertex>() as u32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attributes = Vertex::attributes();
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes[..1]);
    let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let output = Output {
        render_pass,
        subpass: 0,
        samples: 1,
        color: false,
        depth: true,
    };
    create(
        device,
        layout,
        &output,
        &stages,
        &vertex_input,
        &rasterization,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The GLSL declarations matching `pattern` ("constant_id" or
    /// "location"): (number, type, name), from every file in `glsl/`.
    fn declarations(file_filter: &str, pattern: &str) -> Vec<(u32, String, String)> {
        let mut found = Vec::new();
        for entry in std::fs::read_dir("glsl").unwrap() {
            let path = entry.unwrap().path();
            if !path.to_string_lossy().contains(file_filter) {
                continue;
            }
            for line in std::fs::read_to_string(&path).unwrap().lines() {
                let Some(rest) = line.trim().strip_prefix(&format!("layout({pattern} = ")) else {
                    continue;
                };
                let (number, decl) = rest.split_once(')').unwrap();
                let words: Vec<&str> = decl
                    .split(|c: char| c.is_whitespace() || c == ';' || c == '=')
                    .filter(|w| !w.is_empty())
                    .collect();
                // `const TYPE NAME ...` or `in TYPE NAME`.
                let (ty, name) = (words[1], words[2]);
                found.push((
                    number.trim().parse().unwrap(),
                    ty.to_owned(),
                    name.to_owned(),
                ));
            }
        }
        found.sort();
        found
    }

    #[test]
    fn the_vertex_layout_matches_the_vertex_shader() {
        let inputs = declarations("mesh.vert", "location");
        let ours: Vec<(u32, String, String)> = Vertex::FIELDS
            .iter()
            .map(|(location, name, format, _)| {
                let ty = match *format {
                    vk::Format::R32G32B32_SFLOAT => "vec3",
                    vk::Format::R32G32_SFLOAT => "vec2",
                    // Normalised: the shader reads floats.
                    vk::Format::R8G8B8A8_UNORM => "vec4",
                    f => panic!("{f:?}"),
                };
                (*location, ty.to_owned(), (*name).to_owned())
            })
            .collect();
        assert_eq!(ours, inputs);
        assert_eq!(std::mem::size_of::<Vertex>(), 36);
        assert_eq!(Vertex::FIELDS.map(|f| f.3), [0, 12, 24, 32]);
    }

    #[test]
    fn the_specialization_constants_match_the_shaders() {
        let declared = declarations(".glsl", "constant_id");
        let ours: Vec<(u32, String, String)> = SpecConstants::FIELDS
            .iter()
            .map(|(id, name, ty, _)| (*id, (*ty).to_owned(), (*name).to_owned()))
            .collect();
        assert_eq!(ours, declared);
        for (i, (id, _, _, offset)) in SpecConstants::FIELDS.iter().enumerate() {
            assert_eq!(*id as usize, i);
            assert_eq!(
                *offset,
                i * 4,
                "constant {id} is 4 bytes after the one before"
            );
        }
        assert_eq!(std::mem::size_of::<SpecConstants>(), 50 * 4);
    }

    #[test]
    fn the_compiled_in_ray_tests_match_the_shaders() {
        let glsl = std::fs::read_to_string("glsl/shadows.glsl").unwrap();
        let max = crate::shadows::MAX_SPEC_RAYS;
        assert!(glsl.contains(&format!("#define MAX_SPEC_RAYS {max} ")));
        // Each test's constants declared, and listed in order in both arrays.
        let declared: Vec<String> = glsl
            .lines()
            .filter_map(|l| l.strip_prefix("SPEC_RAY_CONSTANTS("))
            .map(|rest| rest.trim_end_matches(')').to_owned())
            .collect();
        let numbers: Vec<String> = (0..max).map(|k| k.to_string()).collect();
        assert_eq!(declared, numbers);
        // The macro's lines: its first, and each after a line ending in `\`.
        let listed = |array: &str, item: &str| -> Vec<String> {
            let start = glsl.find(&format!("#define {array} ")).unwrap();
            let mut body = String::new();
            for line in glsl[start..].lines() {
                body.push_str(line);
                if !line.ends_with('\\') {
                    break;
                }
            }
            let items = &body[body.find("[](").unwrap() + 3..];
            items
                .split(item)
                .skip(1)
                .map(|rest| {
                    rest.chars()
                        .take_while(|c| c.is_ascii_digit())
                        .collect::<String>()
                })
                .collect()
        };
        assert_eq!(listed("SR_BALLS", "SR_BALL("), numbers);
        assert_eq!(listed("SR_IDS", "SR_ID"), numbers);
    }
}
