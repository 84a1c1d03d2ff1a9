//! Frame recording: one render pass with one draw per object between a
//! timestamp pair, then the copies of colour (and depth) for readback.
//! `Gpu` owns everything that lives across frames; uploads are in
//! `upload.rs`, targets and readback in `target.rs`, submission in
//! `command.rs`, texel decoding in `conv.rs`.

use std::collections::HashMap;
use std::sync::Arc;

use ash::vk;

use super::command::Commands;
use super::conv;
use super::device::Device;
use super::objects::{DescriptorSetLayout, Pipeline, PipelineLayout, QueryPool, RenderPass};
use super::pipeline::ResolveMethod;
use super::pipeline::{self, PipelineKey};
use super::target::{Readback, TargetCache};
use super::upload::{self, Draw, FrameInput, Resident};
use crate::error::Result;

pub struct FrameOutput {
    /// The colour target's texels in its format, rows top to bottom, tightly packed.
    pub color: Vec<u8>,
    /// Time between the timestamps around the render pass.
    pub gpu_ns: Option<f64>,
    /// Depth per pixel, 1.0 where nothing was drawn, when asked for.
    pub depth: Option<Vec<f32>>,
}

pub struct Gpu {
    pipelines: HashMap<PipelineKey, Pipeline>,
    /// The shadow pass's render pass and pipeline, made when a frame first
    /// has shadows.
    shadow: Option<(RenderPass, Pipeline)>,
    targets: TargetCache,
    queries: QueryPool,
    commands: Commands,
    /// Host ms spent making pipelines so far (the renderer's time split).
    pub(crate) pipeline_ms: f64,
    pipeline_layout: PipelineLayout,
    set_layout: DescriptorSetLayout,
    /// Set 1: a draw's material texture.
    texture_layout: DescriptorSetLayout,
    pub(crate) device: Arc<Device>,
}

impl Gpu {
    pub fn new(device: Arc<Device>, resolve: ResolveMethod) -> Result<Gpu> {
        let (set_layout, texture_layout, pipeline_layout) = pipeline::layouts(&device)?;
        Ok(Gpu {
            pipelines: HashMap::new(),
            shadow: None,
            targets: TargetCache::new(&device, resolve),
            queries: QueryPool::timestamps(&device, 2)?,
            commands: Commands::new(&device)?,
            pipeline_ms: 0.0,
            pipeline_layout,
            set_layout,
            texture_layout,
            device,
        })
    }

    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// Records `record` into the command buffer, submits it and waits.
    pub(crate) fn submit_once(&self, record: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
        self.commands.submit_once(record)
    }

    fn ensure_pipelines(&mut self, draws: &[Draw]) -> Result<()> {
        for d in draws {
            if !self.pipelines.contains_key(&d.key) {
                let render_pass = self.targets.render_pass(d.key.format, d.key.samples)?;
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

    /// A resident frame seen anew: its uniforms and matrices rewritten in
    /// place and its draws replaced (the same index ranges; pipelines made
    /// for new keys); vertices and indices stay as uploaded. Every draw has
    /// finished by then: each submission waits for its fence.
    pub fn set_view(
        &mut self,
        r: &mut Resident,
        frame: &[u8],
        objects: &[u8],
        shadows: &[u8],
        traced: &[u8],
        draws: &[Draw],
    ) -> Result<()> {
        assert!(
            shadows.len() as u64 <= r.shadows.size,
            "shadow layers' size"
        );
        assert!(
            frame.len() as u64 <= r.frame_ubo.size,
            "frame uniforms' size"
        );
        assert!(objects.len() as u64 <= r.objects.size, "objects' size");
        assert!(traced.len() as u64 <= r.traced.size, "traced objects' size");
        assert_eq!(draws.len(), r.draws.len(), "one draw per draw");
        for (new, old) in draws.iter().zip(&r.draws) {
            assert_eq!(
                (new.first_index, new.index_count, new.vertex_offset),
                (old.first_index, old.index_count, old.vertex_offset),
                "a new view draws the same ranges"
            );
        }
        self.ensure_pipelines(draws)?;
        r.frame_ubo.mapped_mut()[..frame.len()].copy_from_slice(frame);
        r.objects.mapped_mut()[..objects.len()].copy_from_slice(objects);
        r.shadows.mapped_mut()[..shadows.len()].copy_from_slice(shadows);
        r.traced.mapped_mut()[..traced.len()].copy_from_slice(traced);
        r.draws = draws.to_vec();
        Ok(())
    }

    /// Uploads a frame's data and makes its pipelines and targets, so it can
    /// be drawn again and again.
    pub fn upload(&mut self, input: &FrameInput) -> Result<Resident> {
        let start = std::time::Instant::now();
        self.ensure_pipelines(input.draws)?;
        self.pipeline_ms += start.elapsed().as_secs_f64() * 1e3;
        let extent = vk::Extent2D {
            width: input.width,
            height: input.height,
        };
        self.targets.get(extent, input.format, input.samples)?;
        let shadow_pass = if input.shadow_layers > 0 {
            if self.shadow.is_none() {
                let pass = pipeline::shadow_render_pass(&self.device, self.device.depth_format())?;
                let p = pipeline::shadow_pipeline(&self.device, &self.pipeline_layout, pass.raw)?;
                self.shadow = Some((pass, p));
            }
            self.shadow
                .as_ref()
                .map_or(vk::RenderPass::null(), |(pass, _)| pass.raw)
        } else {
            vk::RenderPass::null()
        };
        upload::upload(
            &self.device,
            &self.commands,
            [&self.set_layout, &self.texture_layout],
            shadow_pass,
            input,
        )
    }

    /// Renders an uploaded frame: one render pass between a timestamp pair,
    /// then, if asked, the copies of colour (and depth) to the host. Blocks
    /// until the GPU is done.
    pub fn draw(&mut self, r: &Resident, read_back: bool, read_depth: bool) -> Result<FrameOutput> {
        let extent = vk::Extent2D {
            width: r.width,
            height: r.height,
        };
        let render_pass = self.targets.render_pass(r.format, r.samples)?;
        // Multisampled depth is not read back (coverage comes from alpha).
        let read_depth = read_depth && r.samples == 1;
        let device = self.device.clone();
        let size = (r.width, r.height);
        let depth_format = device.depth_format();
        let mut color_readback = read_back
            .then(|| Readback::new(&device, "colour readback", conv::texel_size(r.format), size))
            .transpose()?;
        let depth_texel = conv::depth_texel_size(depth_format);
        let mut depth_readback = read_depth
            .then(|| Readback::new(&device, "depth readback", depth_texel, size))
            .transpose()?;
        self.targets.get(extent, r.format, r.samples)?;
        let targets = self.targets.current().expect("made above");
        let (framebuffer, color, depth) = (
            targets.framebuffer.raw,
            targets.color.raw,
            targets.depth.raw,
        );
        // SAFETY: every object recorded stays alive until submit_once has
        // waited for the GPU; the commands are valid for the render pass,
        // pipelines and buffers made by `upload`.
        self.submit_once(|cmd| unsafe {
            self.record_pass(cmd, r, (render_pass, framebuffer), targets.resolve.as_ref());
            let d = &device.raw;
            if let Some(rb) = &color_readback {
                rb.record(d, cmd, color, vk::ImageAspectFlags::COLOR);
            }
            if let Some(rb) = &depth_readback {
                rb.record(d, cmd, depth, vk::ImageAspectFlags::DEPTH);
            }
        })?;
        Ok(FrameOutput {
            color: color_readback
                .as_mut()
                .map(Readback::rows)
                .unwrap_or_default(),
            depth: depth_readback
                .as_mut()
                .map(|rb| conv::decode_depth(depth_format, &rb.rows())),
            gpu_ns: self.pass_time_ns(),
        })
    }

    /// The time between the pass's timestamps, once its submission is done.
    fn pass_time_ns(&self) -> Option<f64> {
        if !self.device.has_timestamps() {
            return None;
        }
        let mut stamps = [0u64; 2];
        // SAFETY: both queries were written by the completed submission.
        unsafe {
            self.device.raw.get_query_pool_results(
                self.queries.raw,
                0,
                &mut stamps,
                vk::QueryResultFlags::TYPE_64,
            )
        }
        .ok()
        .map(|_| {
            self.device.ticks_between(stamps[0], stamps[1]) as f64 * self.device.timestamp_period()
        })
    }

    /// Records the render pass of `r` between the timestamp pair.
    ///
    /// # Safety
    /// `cmd` is recording, outside a render pass; `render_pass` and
    /// `framebuffer` are this frame's targets, made for `r`'s format and
    /// extent, and `resolve` (with samples) is bound to them.
    unsafe fn record_pass(
        &self,
        cmd: vk::CommandBuffer,
        r: &Resident,
        (render_pass, framebuffer): (vk::RenderPass, vk::Framebuffer),
        resolve: Option<&super::resolve::Bound>,
    ) {
        let d = &self.device.raw;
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
            extent: vk::Extent2D {
                width: r.width,
                height: r.height,
            },
        };
        let pass = vk::RenderPassBeginInfo::default()
            .render_pass(render_pass)
            .framebuffer(framebuffer)
            .render_area(area)
            .clear_values(&clear);
        let stamp = self.queries.raw;
        // SAFETY: per this function's contract.
        unsafe {
            // A queue without timestamps (timestampValidBits = 0) must not
            // be asked for them.
            let timed = self.device.has_timestamps();
            if timed {
                d.cmd_reset_query_pool(cmd, stamp, 0, 2);
                d.cmd_write_timestamp(cmd, vk::PipelineStageFlags::TOP_OF_PIPE, stamp, 0);
            }
            if !r.shadow_maps.framebuffers.is_empty() {
                self.record_shadow_passes(cmd, r);
            }
            d.cmd_begin_render_pass(cmd, &pass, vk::SubpassContents::INLINE);
            if r.has_geometry {
                self.record_draws(cmd, r);
            }
            if let Some(resolve) = resolve {
                resolve.record(d, cmd, area.extent);
            }
            d.cmd_end_render_pass(cmd);
            if timed {
                d.cmd_write_timestamp(cmd, vk::PipelineStageFlags::BOTTOM_OF_PIPE, stamp, 1);
            }
        }
    }

    /// Records one depth pass per shadow-map layer, each drawing every
    /// caster with the layer's matrix.
    ///
    /// # Safety
    /// `cmd` is recording, outside a render pass; `r` was uploaded with
    /// shadow layers, so the shadow pass and pipeline exist.
    unsafe fn record_shadow_passes(&self, cmd: vk::CommandBuffer, r: &Resident) {
        let d = &self.device.raw;
        let layout = self.pipeline_layout.raw;
        let (pass, pipeline) = self.shadow.as_ref().expect("made at upload");
        let size = r.shadow_maps.size;
        let clear = [vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        }];
        let (viewport, scissor) = viewport_and_scissor([0, 0, size, size]);
        // SAFETY: per this function's contract; the framebuffers, buffers and
        // set belong to `r`, alive until the submission is waited for.
        unsafe {
            for (layer, framebuffer) in r.shadow_maps.framebuffers.iter().enumerate() {
                let begin = vk::RenderPassBeginInfo::default()
                    .render_pass(pass.raw)
                    .framebuffer(framebuffer.raw)
                    .render_area(scissor)
                    .clear_values(&clear);
                d.cmd_begin_render_pass(cmd, &begin, vk::SubpassContents::INLINE);
                d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw);
                d.cmd_set_viewport(cmd, 0, &[viewport]);
                d.cmd_set_scissor(cmd, 0, &[scissor]);
                d.cmd_bind_vertex_buffers(cmd, 0, &[r.vertices.raw], &[0]);
                d.cmd_bind_index_buffer(cmd, r.indices.raw, 0, r.index_type);
                d.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    layout,
                    0,
                    &[r.set],
                    &[],
                );
                for s in r.shadow_draws.iter().filter(|s| s.layers >> layer & 1 == 1) {
                    let constants = crate::material::GpuDraw {
                        lights: [0, 0, s.object, layer as u32],
                        ..bytemuck::Zeroable::zeroed()
                    };
                    d.cmd_push_constants(
                        cmd,
                        layout,
                        vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                        0,
                        bytemuck::bytes_of(&constants),
                    );
                    d.cmd_draw_indexed(cmd, s.index_count, 1, s.first_index, s.vertex_offset, 0);
                }
                d.cmd_end_render_pass(cmd);
            }
        }
    }

    /// Binds `r`'s buffers and records its draws, setting the viewport and
    /// pipeline only where they change.
    ///
    /// # Safety
    /// `cmd` is recording inside the render pass `r`'s pipelines were made for.
    unsafe fn record_draws(&self, cmd: vk::CommandBuffer, r: &Resident) {
        let d = &self.device.raw;
        let layout = self.pipeline_layout.raw;
        // SAFETY: per this function's contract; `upload` made every pipeline
        // `r.draws` names and the buffers and set bound here.
        unsafe {
            d.cmd_bind_vertex_buffers(cmd, 0, &[r.vertices.raw], &[0]);
            d.cmd_bind_index_buffer(cmd, r.indices.raw, 0, r.index_type);
            let sets = [r.set];
            d.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, layout, 0, &sets, &[]);
            let mut bound = None;
            let mut bound_viewport = None;
            let mut bound_texture = None;
            for draw in &r.draws {
                let mapped = draw.key.mapped();
                if mapped && bound_texture != Some(draw.texture) {
                    let set = [r.material_textures.sets[draw.texture as usize]];
                    d.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::GRAPHICS,
                        layout,
                        1,
                        &set,
                        &[],
                    );
                    bound_texture = Some(draw.texture);
                }
                if bound_viewport != Some(draw.viewport) {
                    let (viewport, scissor) = viewport_and_scissor(draw.viewport);
                    d.cmd_set_viewport(cmd, 0, &[viewport]);
                    d.cmd_set_scissor(cmd, 0, &[scissor]);
                    bound_viewport = Some(draw.viewport);
                }
                if bound != Some(draw.key) {
                    let pipeline = self.pipelines[&draw.key].raw;
                    d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
                    bound = Some(draw.key);
                }
                d.cmd_push_constants(
                    cmd,
                    layout,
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
    }
}

/// The viewport (depth 0..1) and the scissor of the same pixel rectangle.
fn viewport_and_scissor([x, y, w, h]: [u32; 4]) -> (vk::Viewport, vk::Rect2D) {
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
    (viewport, scissor)
}

impl Drop for Gpu {
    fn drop(&mut self) {
        // SAFETY: waiting for the queue so nothing dropped below is in use.
        unsafe {
            let _ = self.device.raw.queue_wait_idle(self.device.queue);
        }
    }
}
