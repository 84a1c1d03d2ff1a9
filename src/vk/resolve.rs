//! The multisample resolve, as the main render pass's second subpass: one
//! triangle over the viewport whose fragment shader reads the pixel's
//! samples as an input attachment and writes their mean, rounded to the
//! nearest of the format's levels, into the single-sample image the host
//! reads (`glsl/resolve.frag`).
//!
//! Why not the render pass's own resolve attachment: lavapipe (Mesa 22.3)
//! carries that out with its internal blitter, whose shaders are compiled
//! again in every process, outside Mesa's shader cache. Measured in cold
//! processes (`bench --frames 1 --warmup 0 --resolve ...`, six each,
//! interleaved), the first frame at 1024x1024 and 4 samples took 125-137 ms
//! empty and 150-178 ms for the 24 ray-cast spheres with the attachment,
//! against 56-78 and 93-113 ms with this subpass. This shader is one of
//! ours, compiled once and then taken from Mesa's cache. The mean is what a
//! resolve computes anyway; rounding it here (to the nearest level, ties to
//! even) makes the result the same on every driver, where Vulkan leaves the
//! conversion's rounding to the implementation.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::objects::{DescriptorPool, DescriptorSetLayout, Pipeline, PipelineLayout, ShaderModule};
use super::pipeline;
use crate::error::{Result, VkCheck};

/// The resolve's pipeline for one colour format and sample count.
pub(crate) struct Resolve {
    pipeline: Pipeline,
    layout: PipelineLayout,
    set_layout: DescriptorSetLayout,
    device: Arc<Device>,
}

/// A resolve bound to one set of targets: the descriptor set that reads
/// their samples, and the pipeline's handles (the `Resolve` outlives it:
/// `TargetCache` keeps every resolve it makes).
pub(crate) struct Bound {
    _pool: DescriptorPool,
    set: vk::DescriptorSet,
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
}

/// The largest value of each channel of `format` (2^bits - 1).
fn levels(format: vk::Format) -> [f32; 4] {
    match format {
        vk::Format::R16G16B16A16_UNORM => [65535.0; 4],
        vk::Format::R5G6B5_UNORM_PACK16 => [31.0, 63.0, 31.0, 1.0],
        vk::Format::R5G5B5A1_UNORM_PACK16 => [31.0, 31.0, 31.0, 1.0],
        _ => [255.0; 4],
    }
}

impl Resolve {
    /// The pipeline for subpass 1 of `render_pass` (`pipeline::render_pass`
    /// with `samples` > 1) and its layout: one input attachment, no vertices.
    pub(crate) fn new(
        device: &Arc<Device>,
        render_pass: vk::RenderPass,
        format: vk::Format,
        samples: u32,
    ) -> Result<Resolve> {
        let d = &device.raw;
        let binding = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::INPUT_ATTACHMENT)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&binding);
        // SAFETY: the create info points only at locals.
        let set_layout = DescriptorSetLayout::from_raw(
            device,
            unsafe { d.create_descriptor_set_layout(&info, None) }
                .check("vkCreateDescriptorSetLayout")?,
        );
        let set_layouts = [set_layout.raw];
        let info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        // SAFETY: the set layout is live.
        let layout = PipelineLayout::from_raw(
            device,
            unsafe { d.create_pipeline_layout(&info, None) }.check("vkCreatePipelineLayout")?,
        );
        let (vert_spv, frag_spv) = crate::shaders::resolve();
        let vert = ShaderModule::new(device, vert_spv)?;
        let frag = ShaderModule::new(device, frag_spv)?;
        let [r, g, b, a] = levels(format);
        let data: [u32; 5] = [samples, r.to_bits(), g.to_bits(), b.to_bits(), a.to_bits()];
        let entries: [vk::SpecializationMapEntry; 5] =
            std::array::from_fn(|i| vk::SpecializationMapEntry {
                constant_id: i as u32,
                offset: 4 * i as u32,
                size: 4,
            });
        let spec = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(bytemuck::cast_slice(&data));
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vert.raw)
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(frag.raw)
                .name(c"main")
                .specialization_info(&spec),
        ];
        let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .line_width(1.0);
        // Subpass 1 has no depth attachment.
        let output = pipeline::Output {
            render_pass,
            subpass: 1,
            samples: 1,
            color: true,
            depth: false,
        };
        let pipeline = pipeline::create(
            device,
            &layout,
            &output,
            &stages,
            &vk::PipelineVertexInputStateCreateInfo::default(),
            &rasterization,
        )?;
        Ok(Resolve {
            pipeline,
            layout,
            set_layout,
            device: device.clone(),
        })
    }

    /// A descriptor set that reads `samples`, the multisampled colour's view.
    pub(crate) fn bind(&self, samples: vk::ImageView) -> Result<Bound> {
        let d = &self.device.raw;
        let sizes = [vk::DescriptorPoolSize {
            ty: vk::DescriptorType::INPUT_ATTACHMENT,
            descriptor_count: 1,
        }];
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: a valid create info on a live device.
        let pool = DescriptorPool::from_raw(
            &self.device,
            unsafe { d.create_descriptor_pool(&info, None) }.check("vkCreateDescriptorPool")?,
        );
        let set_layouts = [self.set_layout.raw];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool.raw)
            .set_layouts(&set_layouts);
        // SAFETY: the pool has room for exactly this set.
        let set =
            unsafe { d.allocate_descriptor_sets(&alloc) }.check("vkAllocateDescriptorSets")?[0];
        let image = [vk::DescriptorImageInfo {
            sampler: vk::Sampler::null(),
            image_view: samples,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::INPUT_ATTACHMENT)
            .image_info(&image);
        // SAFETY: the set and the view are live; nothing uses the set yet.
        unsafe { d.update_descriptor_sets(&[write], &[]) };
        Ok(Bound {
            _pool: pool,
            set,
            pipeline: self.pipeline.raw,
            layout: self.layout.raw,
        })
    }
}

impl Bound {
    /// Records the resolve: the next subpass and its one draw.
    ///
    /// # Safety
    /// `cmd` is recording subpass 0 of the render pass this resolve was made
    /// for, on the framebuffer whose samples it reads, of `extent`.
    pub(crate) unsafe fn record(
        &self,
        d: &ash::Device,
        cmd: vk::CommandBuffer,
        extent: vk::Extent2D,
    ) {
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let scissor = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        };
        // SAFETY: per this function's contract.
        unsafe {
            d.cmd_next_subpass(cmd, vk::SubpassContents::INLINE);
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
            d.cmd_set_viewport(cmd, 0, &[viewport]);
            d.cmd_set_scissor(cmd, 0, &[scissor]);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout,
                0,
                &[self.set],
                &[],
            );
            d.cmd_draw(cmd, 3, 1, 0, 0);
        }
    }
}
