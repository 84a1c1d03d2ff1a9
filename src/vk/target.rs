//! Render targets and readback: the colour and depth images a frame draws
//! into (with their framebuffer, remade only when the size or format
//! changes), the render pass per colour format, and the host buffers the
//! images are copied into and read back from, row by row at the device's
//! preferred pitch.

use std::collections::HashMap;
use std::sync::Arc;

use ash::vk;

use super::command;
use super::device::Device;
use super::memory::{Buffer, Image, MemoryLocation};
use super::objects::{Framebuffer, RenderPass};
use super::pipeline;
use super::pipeline::ResolveMethod;
use super::resolve::{self, Resolve};
use crate::error::{Result, VkCheck};

/// The images one frame renders into.
pub(crate) struct Targets {
    pub(crate) extent: vk::Extent2D,
    pub(crate) format: vk::Format,
    pub(crate) samples: u32,
    pub(crate) framebuffer: Framebuffer,
    /// The image the host reads: the colour target, or with multisampling
    /// the single-sample image it is resolved into.
    pub(crate) color: Image,
    /// Single-sample depth, read back for coverage; with multisampling the
    /// multisampled depth, never read back.
    pub(crate) depth: Image,
    /// With multisampling: the resolve subpass, bound to the samples.
    pub(crate) resolve: Option<resolve::Bound>,
    /// With multisampling: the multisampled colour target.
    _samples: Option<Image>,
}

impl Targets {
    fn new(
        d: &Arc<Device>,
        (render_pass, resolver): (vk::RenderPass, Option<&Resolve>),
        extent: vk::Extent2D,
        format: vk::Format,
        samples: u32,
    ) -> Result<Targets> {
        let (usage, multisampled) = if samples > 1 {
            // The samples live only during the pass.
            (vk::ImageUsageFlags::TRANSIENT_ATTACHMENT, true)
        } else {
            (vk::ImageUsageFlags::TRANSFER_SRC, false)
        };
        // With samples, the resolve subpass reads them as an input attachment.
        let input = if resolver.is_some() {
            vk::ImageUsageFlags::INPUT_ATTACHMENT
        } else {
            vk::ImageUsageFlags::empty()
        };
        let target = Image::multisampled(
            d,
            "colour target",
            format,
            extent,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | usage | input,
            vk::ImageAspectFlags::COLOR,
            samples,
        )?;
        let depth = Image::multisampled(
            d,
            "depth target",
            d.depth_format(),
            extent,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | usage,
            vk::ImageAspectFlags::DEPTH,
            samples,
        )?;
        let (color, samples_image) = if multisampled {
            let resolved = Image::new(
                d,
                "resolved colour",
                format,
                extent,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageAspectFlags::COLOR,
            )?;
            (resolved, Some(target))
        } else {
            (target, None)
        };
        let mut views = vec![
            samples_image.as_ref().map_or(color.view, |s| s.view),
            depth.view,
        ];
        if multisampled {
            views.push(color.view);
        }
        let info = vk::FramebufferCreateInfo::default()
            .render_pass(render_pass)
            .attachments(&views)
            .width(extent.width)
            .height(extent.height)
            .layers(1);
        // SAFETY: the views match the render pass's attachments and extent.
        let raw = unsafe { d.raw.create_framebuffer(&info, None) }.check("vkCreateFramebuffer")?;
        let resolve = match (resolver, &samples_image) {
            (Some(r), Some(s)) => Some(r.bind(s.view)?),
            _ => None,
        };
        Ok(Targets {
            extent,
            format,
            samples,
            framebuffer: Framebuffer::from_raw(d, raw),
            color,
            depth,
            resolve,
            _samples: samples_image,
        })
    }
}

/// The render pass (and with samples its resolve) per colour format and
/// sample count, and the current targets, remade only when a frame's size
/// or format differs from the last one's.
pub(crate) struct TargetCache {
    current: Option<Targets>,
    render_passes: HashMap<(vk::Format, u32), (RenderPass, Option<Resolve>)>,
    resolve: ResolveMethod,
    device: Arc<Device>,
}

impl TargetCache {
    pub(crate) fn new(device: &Arc<Device>, resolve: ResolveMethod) -> TargetCache {
        TargetCache {
            current: None,
            render_passes: HashMap::new(),
            resolve,
            device: device.clone(),
        }
    }

    /// The render pass for a colour format and sample count, made on first use.
    pub(crate) fn render_pass(
        &mut self,
        format: vk::Format,
        samples: u32,
    ) -> Result<vk::RenderPass> {
        Ok(self.pass_and_resolve(format, samples)?.0)
    }

    fn pass_and_resolve(
        &mut self,
        format: vk::Format,
        samples: u32,
    ) -> Result<(vk::RenderPass, Option<&Resolve>)> {
        let key = (format, samples);
        if !self.render_passes.contains_key(&key) {
            let pass = pipeline::render_pass(
                &self.device,
                format,
                self.device.depth_format(),
                samples,
                self.resolve,
            )?;
            let resolve = (samples > 1 && self.resolve == ResolveMethod::Subpass)
                .then(|| Resolve::new(&self.device, pass.raw, format, samples))
                .transpose()?;
            self.render_passes.insert(key, (pass, resolve));
        }
        let (pass, resolve) = &self.render_passes[&key];
        Ok((pass.raw, resolve.as_ref()))
    }

    /// The targets `get` made last.
    pub(crate) fn current(&self) -> Option<&Targets> {
        self.current.as_ref()
    }

    /// Targets of this extent, format and sample count, made (or remade)
    /// when they differ.
    pub(crate) fn get(
        &mut self,
        extent: vk::Extent2D,
        format: vk::Format,
        samples: u32,
    ) -> Result<&Targets> {
        let stale = self
            .current
            .as_ref()
            .is_none_or(|t| t.extent != extent || t.format != format || t.samples != samples);
        if stale {
            self.current = None;
            let device = self.device.clone();
            let pass = self.pass_and_resolve(format, samples)?;
            self.current = Some(Targets::new(&device, pass, extent, format, samples)?);
        }
        Ok(self.current.as_ref().expect("made above"))
    }
}

/// A host buffer an image is copied into, rows padded to the device's
/// preferred pitch, and read back row by row at that pitch.
pub(crate) struct Readback {
    buffer: Buffer,
    texel: u64,
    row_pitch: u64,
    width: u32,
    height: u32,
}

impl Readback {
    pub(crate) fn new(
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
    pub(crate) unsafe fn record(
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
        // SAFETY: per this function's contract.
        unsafe {
            d.cmd_copy_image_to_buffer(
                cmd,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.buffer.raw,
                &region,
            );
            command::transfer_to_host(d, cmd, self.buffer.raw);
        }
    }

    /// The copied rows, tightly packed (after the submission has completed).
    pub(crate) fn rows(&mut self) -> Vec<u8> {
        let row = (u64::from(self.width) * self.texel) as usize;
        let pitch = self.row_pitch as usize;
        let bytes = self.buffer.mapped_mut();
        (0..self.height as usize)
            .flat_map(|y| bytes[y * pitch..y * pitch + row].iter().copied())
            .collect()
    }
}
