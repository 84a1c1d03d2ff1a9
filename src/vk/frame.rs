//! One frame: upload through staging into device-local buffers, one render
//! pass with one draw per object, a timestamp pair around the pass, and the
//! copy of the colour target to a host buffer, read back row by row at the
//! buffer's row pitch. `Gpu` owns everything that lives across frames.

use std::collections::HashMap;
use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::memory::{Buffer, Image, MemoryLocation};
use super::objects::{
    CommandPool, DescriptorPool, DescriptorSetLayout, Fence, Framebuffer, Pipeline, PipelineLayout,
    QueryPool, RenderPass,
};
use super::pipeline::{self, PipelineKey};
use crate::error::{Result, VkCheck};
use crate::material::GpuDraw;

/// One draw call: a range of the frame's indices with its pipeline and material.
#[derive(Debug, Clone, Copy)]
pub struct Draw {
    pub key: PipelineKey,
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
    /// Index into the objects buffer (also in the push constants).
    pub object: u32,
    pub constants: GpuDraw,
    /// The viewport (and scissor) x, y, width, height in pixels.
    pub viewport: [u32; 4],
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
}

/// Bytes per texel of the colour formats shadelab renders to.
pub fn texel_size(format: vk::Format) -> u64 {
    match format {
        vk::Format::R5G6B5_UNORM_PACK16 | vk::Format::R5G5B5A1_UNORM_PACK16 => 2,
        vk::Format::R16G16B16A16_UNORM => 8,
        _ => 4,
    }
}

pub struct FrameOutput {
    /// The colour target's texels in its format, rows top to bottom, tightly packed.
    pub colour: Vec<u8>,
    /// Time between the timestamps around the render pass.
    pub gpu_ns: Option<f64>,
    /// Depth per pixel, 1.0 where nothing was drawn, when asked for.
    pub depth: Option<Vec<f32>>,
}

/// A host buffer an image is copied into, rows padded to the device's
/// preferred pitch, and read back row by row at that pitch.
struct Readback {
    buffer: Buffer,
    texel: u64,
    row_pitch: u64,
    width: u32,
    height: u32,
}

impl Readback {
    fn new(
        device: &Arc<Device>,
        name: &str,
        texel: u64,
        (width, height): (u32, u32),
    ) -> Result<Readback> {
        let align = device
            .limits
            .optimal_buffer_copy_row_pitch_alignment
            .max(texel);
        let row_pitch = (u64::from(width) * texel).div_ceil(align) * align;
        let buffer = Buffer::new(
            device,
            name,
            row_pitch * u64::from(height),
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        Ok(Readback {
            buffer,
            texel,
            row_pitch,
            width,
            height,
        })
    }

    /// Records the copy of `image` (in TRANSFER_SRC_OPTIMAL) and the barrier
    /// that makes it visible to the host.
    ///
    /// # Safety
    /// `cmd` is recording, outside a render pass, and `image` matches this readback's extent.
    unsafe fn record(
        &self,
        d: &ash::Device,
        cmd: vk::CommandBuffer,
        image: vk::Image,
        aspect: vk::ImageAspectFlags,
    ) {
        let region = [vk::BufferImageCopy {
            buffer_offset: 0,
            buffer_row_length: (self.row_pitch / self.texel) as u32,
            buffer_image_height: 0,
            image_subresource: vk::ImageSubresourceLayers {
                aspect_mask: aspect,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            },
            image_offset: vk::Offset3D::default(),
            image_extent: vk::Extent3D {
                width: self.width,
                height: self.height,
                depth: 1,
            },
        }];
        let to_host = [vk::BufferMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(self.buffer.raw)
            .offset(0)
            .size(vk::WHOLE_SIZE)];
        // SAFETY: per this function's contract.
        unsafe {
            d.cmd_copy_image_to_buffer(
                cmd,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.buffer.raw,
                &region,
            );
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[],
                &to_host,
                &[],
            );
        }
    }

    /// The copied rows, tightly packed (after the submission has completed).
    fn rows(&mut self) -> Vec<u8> {
        let row = (u64::from(self.width) * self.texel) as usize;
        let pitch = self.row_pitch as usize;
        let bytes = self.buffer.mapped_mut();
        (0..self.height as usize)
            .flat_map(|y| bytes[y * pitch..y * pitch + row].iter().copied())
            .collect()
    }
}

/// A frame's data resident on the device, ready to be drawn (again).
pub struct Resident {
    width: u32,
    height: u32,
    format: vk::Format,
    clear: [f32; 4],
    draws: Vec<Draw>,
    has_geometry: bool,
    index_type: vk::IndexType,
    set: vk::DescriptorSet,
    /// Owns `set`.
    _pool: DescriptorPool,
    vertices: Buffer,
    indices: Buffer,
    _frame_ubo: Buffer,
    _objects: Buffer,
}

struct Targets {
    extent: vk::Extent2D,
    format: vk::Format,
    framebuffer: Framebuffer,
    colour: Image,
    depth: Image,
}

pub struct Gpu {
    pipelines: HashMap<PipelineKey, Pipeline>,
    targets: Option<Targets>,
    queries: QueryPool,
    fence: Fence,
    command_buffer: vk::CommandBuffer,
    /// Owns `command_buffer`; reset whole before each frame.
    command_pool: CommandPool,
    pipeline_layout: PipelineLayout,
    set_layout: DescriptorSetLayout,
    /// One render pass per colour format.
    render_passes: HashMap<vk::Format, RenderPass>,
    pub(crate) device: Arc<Device>,
}

impl Gpu {
    pub fn new(device: Arc<Device>) -> Result<Gpu> {
        let (set_layout, pipeline_layout) = pipeline::layouts(&device)?;
        let command_pool = CommandPool::new(&device)?;
        let command_buffer = command_pool.allocate()?;
        Ok(Gpu {
            pipelines: HashMap::new(),
            targets: None,
            queries: QueryPool::timestamps(&device, 2)?,
            fence: Fence::new(&device)?,
            command_buffer,
            command_pool,
            pipeline_layout,
            set_layout,
            render_passes: HashMap::new(),
            device,
        })
    }

    fn render_pass(&mut self, format: vk::Format) -> Result<vk::RenderPass> {
        if !self.render_passes.contains_key(&format) {
            let pass = pipeline::render_pass(&self.device, format, self.device.depth_format())?;
            self.render_passes.insert(format, pass);
        }
        Ok(self.render_passes[&format].raw)
    }

    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    fn targets(&mut self, extent: vk::Extent2D, format: vk::Format) -> Result<&Targets> {
        if self
            .targets
            .as_ref()
            .is_none_or(|t| t.extent != extent || t.format != format)
        {
            self.targets = None;
            let render_pass = self.render_pass(format)?;
            let d = &self.device;
            let colour = Image::new(
                d,
                "colour target",
                format,
                extent,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageAspectFlags::COLOR,
            )?;
            let depth = Image::new(
                d,
                "depth target",
                d.depth_format(),
                extent,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageAspectFlags::DEPTH,
            )?;
            let views = [colour.view, depth.view];
            let info = vk::FramebufferCreateInfo::default()
                .render_pass(render_pass)
                .attachments(&views)
                .width(extent.width)
                .height(extent.height)
                .layers(1);
            // SAFETY: the views match the render pass's attachments and extent.
            let raw =
                unsafe { d.raw.create_framebuffer(&info, None) }.check("vkCreateFramebuffer")?;
            self.targets = Some(Targets {
                extent,
                format,
                framebuffer: Framebuffer::from_raw(d, raw),
                colour,
                depth,
            });
        }
        Ok(self.targets.as_ref().unwrap())
    }

    fn ensure_pipelines(&mut self, draws: &[Draw]) -> Result<()> {
        for d in draws {
            if !self.pipelines.contains_key(&d.key) {
                let render_pass = self.render_pass(d.key.format)?;
                let p = pipeline::graphics_pipeline(
                    &self.device,
                    &self.pipeline_layout,
                    render_pass,
                    &d.key,
                )?;
                self.pipelines.insert(d.key, p);
            }
        }
        Ok(())
    }

    /// Uploads a frame's data (through staging into device-local buffers) and
    /// makes its pipelines and targets, so it can be drawn again and again.
    pub fn upload(&mut self, input: &FrameInput) -> Result<Resident> {
        self.ensure_pipelines(input.draws)?;
        let extent = vk::Extent2D {
            width: input.width,
            height: input.height,
        };
        self.targets(extent, input.format)?;
        let device = self.device.clone();
        let d = &device.raw;

        let staging_vertices = Buffer::with_data(
            &device,
            "vertex staging",
            input.vertices,
            vk::BufferUsageFlags::TRANSFER_SRC,
        )?;
        // Indices are local to each draw (its vertex offset is separate), so
        // 16 bits do whenever no mesh has more than 65536 vertices: less to fetch.
        let short = input.indices.iter().all(|&i| i <= u32::from(u16::MAX));
        let index_bytes: Vec<u8> = if short {
            input
                .indices
                .iter()
                .flat_map(|&i| (i as u16).to_ne_bytes())
                .collect()
        } else {
            bytemuck::cast_slice(input.indices).to_vec()
        };
        let staging_indices = Buffer::with_data(
            &device,
            "index staging",
            &index_bytes,
            vk::BufferUsageFlags::TRANSFER_SRC,
        )?;
        let vertices = Buffer::new(
            &device,
            "vertices",
            input.vertices.len() as u64,
            vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        let indices = Buffer::new(
            &device,
            "indices",
            staging_indices.size,
            vk::BufferUsageFlags::INDEX_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        // Uniforms are small and written once: host-visible is right.
        let frame_ubo = Buffer::with_data(
            &device,
            "frame uniforms",
            input.frame,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
        )?;
        let objects = Buffer::with_data(
            &device,
            "objects",
            input.objects,
            vk::BufferUsageFlags::STORAGE_BUFFER,
        )?;

        let pool_sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: 1,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::STORAGE_BUFFER,
                descriptor_count: 1,
            },
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&pool_sizes);
        // SAFETY: a valid create info on a live device.
        let pool = DescriptorPool::from_raw(
            &device,
            unsafe { d.create_descriptor_pool(&pool_info, None) }
                .check("vkCreateDescriptorPool")?,
        );
        let set_layouts = [self.set_layout.raw];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool.raw)
            .set_layouts(&set_layouts);
        // SAFETY: the pool has room for exactly this set.
        let set =
            unsafe { d.allocate_descriptor_sets(&alloc) }.check("vkAllocateDescriptorSets")?[0];
        let ubo_info = [vk::DescriptorBufferInfo {
            buffer: frame_ubo.raw,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let object_info = [vk::DescriptorBufferInfo {
            buffer: objects.raw,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let writes = [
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

        if !input.indices.is_empty() {
            // SAFETY: both copies fit their buffers; the barrier makes the
            // copies visible to vertex input before any draw.
            self.submit_once(|cmd| unsafe {
                let copy = |src: &Buffer, dst: &Buffer| {
                    let region = [vk::BufferCopy {
                        src_offset: 0,
                        dst_offset: 0,
                        size: src.size,
                    }];
                    d.cmd_copy_buffer(cmd, src.raw, dst.raw, &region);
                };
                copy(&staging_vertices, &vertices);
                copy(&staging_indices, &indices);
                let barriers = [
                    (&vertices, vk::AccessFlags::VERTEX_ATTRIBUTE_READ),
                    (&indices, vk::AccessFlags::INDEX_READ),
                ]
                .map(|(b, access)| {
                    vk::BufferMemoryBarrier::default()
                        .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                        .dst_access_mask(access)
                        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .buffer(b.raw)
                        .offset(0)
                        .size(vk::WHOLE_SIZE)
                });
                d.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::VERTEX_INPUT,
                    vk::DependencyFlags::empty(),
                    &[],
                    &barriers,
                    &[],
                );
            })?;
        }
        Ok(Resident {
            width: input.width,
            height: input.height,
            format: input.format,
            clear: input.clear,
            draws: input.draws.to_vec(),
            has_geometry: !input.indices.is_empty(),
            index_type: if short {
                vk::IndexType::UINT16
            } else {
                vk::IndexType::UINT32
            },
            set,
            _pool: pool,
            vertices,
            indices,
            _frame_ubo: frame_ubo,
            _objects: objects,
        })
    }

    /// Renders an uploaded frame: one render pass between a timestamp pair,
    /// then, if asked, the copies of colour (and depth) to the host. Blocks
    /// until the GPU is done.
    pub fn draw(&mut self, r: &Resident, read_back: bool, read_depth: bool) -> Result<FrameOutput> {
        let extent = vk::Extent2D {
            width: r.width,
            height: r.height,
        };
        self.targets(extent, r.format)?;
        let render_pass = self.render_pass(r.format)?;
        let device = self.device.clone();
        let d = &device.raw;
        let size = (r.width, r.height);
        let mut colour_readback = match read_back {
            true => Some(Readback::new(
                &device,
                "colour readback",
                texel_size(r.format),
                size,
            )?),
            false => None,
        };
        let depth_texel = if device.depth_format() == vk::Format::D16_UNORM {
            2
        } else {
            4
        };
        let mut depth_readback = match read_depth {
            true => Some(Readback::new(&device, "depth readback", depth_texel, size)?),
            false => None,
        };
        let targets = self.targets.as_ref().unwrap();
        // SAFETY: every object recorded stays alive until submit_once has
        // waited for the GPU; the commands are valid for the render pass,
        // pipelines and buffers made by `upload`.
        self.submit_once(|cmd| unsafe {
            d.cmd_reset_query_pool(cmd, self.queries.raw, 0, 2);
            d.cmd_write_timestamp(
                cmd,
                vk::PipelineStageFlags::TOP_OF_PIPE,
                self.queries.raw,
                0,
            );
            let clear = [
                vk::ClearValue {
                    color: vk::ClearColorValue { float32: r.clear },
                },
                vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: 0,
                    },
                },
            ];
            let area = vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent,
            };
            let pass = vk::RenderPassBeginInfo::default()
                .render_pass(render_pass)
                .framebuffer(targets.framebuffer.raw)
                .render_area(area)
                .clear_values(&clear);
            d.cmd_begin_render_pass(cmd, &pass, vk::SubpassContents::INLINE);
            if r.has_geometry {
                d.cmd_bind_vertex_buffers(cmd, 0, &[r.vertices.raw], &[0]);
                d.cmd_bind_index_buffer(cmd, r.indices.raw, 0, r.index_type);
                d.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    self.pipeline_layout.raw,
                    0,
                    &[r.set],
                    &[],
                );
                let mut bound = None;
                let mut bound_viewport = None;
                for draw in &r.draws {
                    if bound_viewport != Some(draw.viewport) {
                        let [x, y, w, h] = draw.viewport;
                        let viewport = vk::Viewport {
                            x: x as f32,
                            y: y as f32,
                            width: w as f32,
                            height: h as f32,
                            min_depth: 0.0,
                            max_depth: 1.0,
                        };
                        let scissor = vk::Rect2D {
                            offset: vk::Offset2D {
                                x: x as i32,
                                y: y as i32,
                            },
                            extent: vk::Extent2D {
                                width: w,
                                height: h,
                            },
                        };
                        d.cmd_set_viewport(cmd, 0, &[viewport]);
                        d.cmd_set_scissor(cmd, 0, &[scissor]);
                        bound_viewport = Some(draw.viewport);
                    }
                    if bound != Some(draw.key) {
                        d.cmd_bind_pipeline(
                            cmd,
                            vk::PipelineBindPoint::GRAPHICS,
                            self.pipelines[&draw.key].raw,
                        );
                        bound = Some(draw.key);
                    }
                    d.cmd_push_constants(
                        cmd,
                        self.pipeline_layout.raw,
                        vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                        0,
                        bytemuck::bytes_of(&draw.constants),
                    );
                    d.cmd_draw_indexed(
                        cmd,
                        draw.index_count,
                        1,
                        draw.first_index,
                        draw.vertex_offset,
                        0,
                    );
                }
            }
            d.cmd_end_render_pass(cmd);
            d.cmd_write_timestamp(
                cmd,
                vk::PipelineStageFlags::BOTTOM_OF_PIPE,
                self.queries.raw,
                1,
            );
            if let Some(rb) = &colour_readback {
                rb.record(d, cmd, targets.colour.raw, vk::ImageAspectFlags::COLOR);
            }
            if let Some(rb) = &depth_readback {
                rb.record(d, cmd, targets.depth.raw, vk::ImageAspectFlags::DEPTH);
            }
        })?;

        let mut stamps = [0u64; 2];
        // SAFETY: both queries were written by the completed submission.
        let gpu_ns = unsafe {
            d.get_query_pool_results(
                self.queries.raw,
                0,
                &mut stamps,
                vk::QueryResultFlags::TYPE_64,
            )
        }
        .ok()
        .map(|_| stamps[1].saturating_sub(stamps[0]) as f64 * device.timestamp_period());
        let colour = colour_readback
            .as_mut()
            .map(Readback::rows)
            .unwrap_or_default();
        let depth = depth_readback.as_mut().map(|rb| {
            let bytes = rb.rows();
            match depth_texel {
                2 => bytes
                    .chunks_exact(2)
                    .map(|b| f32::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0)
                    .collect(),
                _ if device.depth_format() == vk::Format::D32_SFLOAT => bytes
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                    .collect(),
                _ => bytes
                    .chunks_exact(4)
                    .map(|b| {
                        (u32::from_le_bytes([b[0], b[1], b[2], b[3]]) & 0xFF_FFFF) as f32
                            / 16_777_215.0
                    })
                    .collect(),
            }
        });
        Ok(FrameOutput {
            colour,
            depth,
            gpu_ns,
        })
    }
}

impl Gpu {
    /// Submits the recorded command buffer and waits for it to finish.
    fn submit_and_wait(&self) -> Result<()> {
        let d = &self.device.raw;
        let cmds = [self.command_buffer];
        let submit = [vk::SubmitInfo::default().command_buffers(&cmds)];
        // SAFETY: the command buffer is fully recorded and not pending; the
        // fence is unsignalled (reset after every wait).
        unsafe {
            d.queue_submit(self.device.queue, &submit, self.fence.raw)
                .check("vkQueueSubmit")?;
            d.wait_for_fences(&[self.fence.raw], true, u64::MAX)
                .check("vkWaitForFences")?;
            d.reset_fences(&[self.fence.raw]).check("vkResetFences")
        }
    }

    /// Records `record` into the command buffer, submits it and waits.
    pub(crate) fn submit_once(&self, record: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
        self.command_pool.reset()?;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: no submission is pending (each is waited for), so the buffer
        // may be begun; `record` only records commands.
        unsafe {
            self.device
                .raw
                .begin_command_buffer(self.command_buffer, &begin)
        }
        .check("vkBeginCommandBuffer")?;
        record(self.command_buffer);
        // SAFETY: the buffer is in the recording state.
        unsafe { self.device.raw.end_command_buffer(self.command_buffer) }
            .check("vkEndCommandBuffer")?;
        self.submit_and_wait()
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        // SAFETY: waiting for the queue so nothing dropped below is in use.
        unsafe {
            let _ = self.device.raw.queue_wait_idle(self.device.queue);
        }
    }
}
