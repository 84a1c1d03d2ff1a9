//! Presentation, for `shadelab view`: a window's surface and a swapchain
//! that shows frames the renderer has drawn and read back.
//!
//! A frame reaches the window as the bytes `render` writes to its PNG: the
//! host copies the read-back RGBA8 pixels into a staging buffer (swapping
//! red and blue for a BGRA surface) and the GPU copies that buffer into the
//! acquired swapchain image. No shader writes the swapchain, so an sRGB and
//! a UNORM surface format show the same pixels, and every output format
//! (16-bit, R5G6B5, dithered, an environment backdrop laid in on the host)
//! looks in the window as it does in the file.
//!
//! Frames in flight (`FRAMES_IN_FLIGHT`) each have their own acquire
//! semaphore, fence, command buffer and staging buffer; each swapchain
//! image has its own semaphore for present to wait on (a present's wait is
//! only known to be over once that image is acquired again). The swapchain
//! is made again on resize, after `VK_ERROR_OUT_OF_DATE_KHR` and when a
//! present or acquire says it is suboptimal; while the window has no area
//! (minimised) nothing is presented.

use std::ffi::c_char;
use std::sync::Arc;

use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

use super::command::image_barrier;
use super::device::{Device, DeviceInfo};
use super::instance::Instance;
use super::memory::{Buffer, MemoryLocation};
use super::objects::{CommandPool, Fence, Semaphore};
use crate::error::{Error, Result, VkCheck};

/// How many frames the host may record and submit before it waits for the
/// oldest to finish.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// The instance extensions a surface on `display` needs.
pub fn surface_extensions(display: RawDisplayHandle) -> Result<Vec<*const c_char>> {
    let names = ash_window::enumerate_required_extensions(display).map_err(|result| {
        Error::NoDevice(format!(
            "this window system has no Vulkan surface extension ({result}); \
             render to a file with `shadelab render` instead"
        ))
    })?;
    Ok(names.to_vec())
}

/// A window's Vulkan surface. It keeps its instance alive, and is destroyed
/// after the swapchain made on it (`Presenter` holds both).
pub struct Surface {
    pub(crate) raw: vk::SurfaceKHR,
    loader: ash::khr::surface::Instance,
    instance: Arc<Instance>,
}

impl Surface {
    /// A surface on the window `window` of `display`. The instance must have
    /// been made with `surface_extensions(display)`.
    pub fn new(
        instance: &Arc<Instance>,
        display: RawDisplayHandle,
        window: RawWindowHandle,
    ) -> Result<Surface> {
        // SAFETY: the handles come from a live window (the caller's), which
        // outlives the surface: the viewer drops its presenter first.
        let raw = unsafe {
            ash_window::create_surface(&instance.entry, &instance.raw, display, window, None)
        }
        .check("vkCreate*SurfaceKHR")?;
        Ok(Surface {
            raw,
            loader: ash::khr::surface::Instance::new(&instance.entry, &instance.raw),
            instance: instance.clone(),
        })
    }

    /// Why `device` cannot present to this surface, if it cannot: its
    /// queue family cannot present here, or it lacks `VK_KHR_swapchain`.
    pub fn unsuitable(&self, device: &DeviceInfo) -> Option<String> {
        // SAFETY: plain queries on a physical device of this instance.
        let (presents, extensions) = unsafe {
            (
                self.loader.get_physical_device_surface_support(
                    device.raw,
                    device.queue_family,
                    self.raw,
                ),
                self.instance
                    .raw
                    .enumerate_device_extension_properties(device.raw),
            )
        };
        let has_swapchain = extensions.unwrap_or_default().iter().any(|e| {
            e.extension_name_as_c_str()
                .is_ok_and(|n| n == ash::khr::swapchain::NAME)
        });
        if !has_swapchain {
            return Some("has no VK_KHR_swapchain".into());
        }
        if presents != Ok(true) {
            return Some("its graphics queue cannot present to this window".into());
        }
        None
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: the swapchain made on the surface is destroyed first
        // (`Presenter::drop`), and the instance is alive (held here).
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}

/// How frames wait for the display (`--present-mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum PresentMode {
    /// One frame a refresh, in order; every surface has it.
    #[default]
    Fifo,
    /// FIFO, but a late frame is shown at once (it may tear).
    FifoRelaxed,
    /// The newest frame at each refresh, without tearing.
    Mailbox,
    /// At once (it may tear).
    Immediate,
}

impl PresentMode {
    fn raw(self) -> vk::PresentModeKHR {
        match self {
            PresentMode::Fifo => vk::PresentModeKHR::FIFO,
            PresentMode::FifoRelaxed => vk::PresentModeKHR::FIFO_RELAXED,
            PresentMode::Mailbox => vk::PresentModeKHR::MAILBOX,
            PresentMode::Immediate => vk::PresentModeKHR::IMMEDIATE,
        }
    }

    /// `--present-mode`'s name of a mode.
    pub fn name(self) -> &'static str {
        match self {
            PresentMode::Fifo => "fifo",
            PresentMode::FifoRelaxed => "fifo-relaxed",
            PresentMode::Mailbox => "mailbox",
            PresentMode::Immediate => "immediate",
        }
    }

    fn of(raw: vk::PresentModeKHR) -> Option<PresentMode> {
        [
            PresentMode::Fifo,
            PresentMode::FifoRelaxed,
            PresentMode::Mailbox,
            PresentMode::Immediate,
        ]
        .into_iter()
        .find(|m| m.raw() == raw)
    }
}

/// What a present did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Presented {
    /// The frame is on its way to the window.
    Shown,
    /// Nothing was shown: the swapchain no longer matches the window (or
    /// the window has no area). Call `resize` and draw again.
    Stale,
    /// Nothing was shown: no image was free within `ACQUIRE_TIMEOUT_NS`
    /// (a hidden window under FIFO, say). Try again later.
    NotReady,
}

/// How long `present` waits for a swapchain image: one second, so that a
/// window the compositor does not show cannot hold the event loop.
pub const ACQUIRE_TIMEOUT_NS: u64 = 1_000_000_000;

/// One frame in flight's own objects.
struct Slot {
    /// Signalled when the image this frame copies into is acquired.
    acquired: Semaphore,
    /// Signalled when this frame's copy is done.
    done: Fence,
    pool: CommandPool,
    cmd: vk::CommandBuffer,
    /// The frame's pixels, in the swapchain's byte order.
    staging: Option<Buffer>,
}

/// The swapchain and what it takes to show frames on it.
pub struct Presenter {
    slots: Vec<Slot>,
    next: usize,
    /// One per swapchain image: signalled when the copy into the image is
    /// done, waited on by its present.
    ready: Vec<Semaphore>,
    images: Vec<vk::Image>,
    swapchain: vk::SwapchainKHR,
    loader: ash::khr::swapchain::Device,
    format: vk::SurfaceFormatKHR,
    extent: vk::Extent2D,
    mode: PresentMode,
    /// The swapchain must be made again before the next frame.
    stale: bool,
    /// The images can be read back (`present`'s `grab`).
    grabbable: bool,
    /// `Fault::PresentUntransitioned`: copy with no layout transition (for
    /// the tests of the validation net).
    pub(crate) untransitioned: bool,
    surface: Surface,
    device: Arc<Device>,
}

/// Surface formats the presenter copies bytes into: 8 bits a channel, in
/// RGBA or BGRA order, sRGB-encoded or not (the bytes are the same).
fn copyable(format: vk::Format) -> Option<bool> {
    match format {
        vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB => Some(true),
        vk::Format::R8G8B8A8_UNORM | vk::Format::R8G8B8A8_SRGB => Some(false),
        _ => None,
    }
}

impl Presenter {
    /// A swapchain on `surface` for a window of `size` pixels, presenting
    /// in `mode` (FIFO is always there; another must be offered by the
    /// surface, or the error lists those that are); `grabbable`, its
    /// images can be read back as presented (for tests).
    pub fn new(
        device: &Arc<Device>,
        surface: Surface,
        size: (u32, u32),
        mode: PresentMode,
        grabbable: bool,
    ) -> Result<Presenter> {
        // SAFETY: plain queries on the device's physical device and surface.
        let (formats, modes) = unsafe {
            (
                surface
                    .loader
                    .get_physical_device_surface_formats(device.info.raw, surface.raw)
                    .check("vkGetPhysicalDeviceSurfaceFormatsKHR")?,
                surface
                    .loader
                    .get_physical_device_surface_present_modes(device.info.raw, surface.raw)
                    .check("vkGetPhysicalDeviceSurfacePresentModesKHR")?,
            )
        };
        if !modes.contains(&mode.raw()) {
            let offered: Vec<&str> = modes
                .iter()
                .filter_map(|&m| PresentMode::of(m).map(PresentMode::name))
                .collect();
            return Err(Error::Usage(format!(
                "--present-mode {}: this window offers {}",
                mode.name(),
                offered.join(", ")
            )));
        }
        let format = formats
            .iter()
            .find(|f| {
                copyable(f.format).is_some() && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR
            })
            .copied()
            .ok_or_else(|| {
                Error::NoDevice(format!(
                    "the window offers no 8-bit RGBA or BGRA surface format (it offers {:?}); \
                     render to a file with `shadelab render` instead",
                    formats.iter().map(|f| f.format).collect::<Vec<_>>()
                ))
            })?;
        let mut slots = Vec::new();
        for _ in 0..FRAMES_IN_FLIGHT {
            let pool = CommandPool::new(device)?;
            let cmd = pool.allocate()?;
            slots.push(Slot {
                acquired: Semaphore::new(device)?,
                done: Fence::signalled(device)?,
                pool,
                cmd,
                staging: None,
            });
        }
        let mut presenter = Presenter {
            slots,
            next: 0,
            ready: Vec::new(),
            images: Vec::new(),
            swapchain: vk::SwapchainKHR::null(),
            loader: ash::khr::swapchain::Device::new(&device.instance.raw, &device.raw),
            format,
            extent: vk::Extent2D::default(),
            mode,
            stale: true,
            grabbable,
            untransitioned: false,
            surface,
            device: device.clone(),
        };
        presenter.resize(size)?;
        Ok(presenter)
    }

    /// The swapchain's size in pixels: what the next frame should be drawn
    /// at. Zero while the window has no area.
    pub fn extent(&self) -> (u32, u32) {
        (self.extent.width, self.extent.height)
    }

    /// The surface format chosen, for the viewer's report.
    pub fn format_name(&self) -> String {
        format!("{:?}", self.format.format)
    }

    pub fn mode(&self) -> PresentMode {
        self.mode
    }

    /// Whether the swapchain must be made again (`resize`) before a frame
    /// can be shown.
    pub fn is_stale(&self) -> bool {
        self.stale
    }

    /// Makes the swapchain again for a window of `size` pixels (the
    /// surface's own extent where it has one). A window with no area
    /// leaves no swapchain: `extent` is zero until the next resize.
    pub fn resize(&mut self, size: (u32, u32)) -> Result<()> {
        // Stale until a swapchain is made whole: a failure below leaves
        // nothing to present to.
        self.stale = true;
        self.wait_idle()?;
        // SAFETY: a plain query on the device's physical device and surface.
        let caps = unsafe {
            self.surface
                .loader
                .get_physical_device_surface_capabilities(self.device.info.raw, self.surface.raw)
        }
        .check("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?;
        // The surface's own extent where it has one (X11), else the
        // window's (Wayland); within the images' limits either way.
        let wanted = if caps.current_extent.width != u32::MAX {
            (caps.current_extent.width, caps.current_extent.height)
        } else {
            size
        };
        let extent = vk::Extent2D {
            width: wanted
                .0
                .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
            height: wanted
                .1
                .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
        };
        if extent.width == 0 || extent.height == 0 {
            self.destroy_swapchain();
            self.extent = vk::Extent2D::default();
            return Ok(());
        }
        // Reading an image back (`grab`) needs it as a copy's source too.
        let needed = if self.grabbable {
            vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC
        } else {
            vk::ImageUsageFlags::TRANSFER_DST
        };
        if !caps.supported_usage_flags.contains(needed) {
            return Err(Error::NoDevice(
                "the window's swapchain images cannot be copied to and from; \
                 render to a file with `shadelab render` instead"
                    .into(),
            ));
        }
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let composite = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|&c| caps.supported_composite_alpha.contains(c))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let old = self.swapchain;
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface.raw)
            .min_image_count(count)
            .image_format(self.format.format)
            .image_color_space(self.format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(needed)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(composite)
            .present_mode(self.mode.raw())
            // A grab reads every pixel, covered by another window or not.
            .clipped(!self.grabbable)
            .old_swapchain(old);
        // SAFETY: the surface is live and supported by this device (checked
        // when the device was chosen); the old swapchain is idle (waited
        // above) and is retired by this call, then destroyed.
        let made = unsafe { self.loader.create_swapchain(&info, None) };
        self.destroy_swapchain();
        self.extent = vk::Extent2D::default();
        self.swapchain = made.check("vkCreateSwapchainKHR")?;
        // SAFETY: the swapchain was just made from this device.
        self.images = unsafe { self.loader.get_swapchain_images(self.swapchain) }
            .check("vkGetSwapchainImagesKHR")?;
        self.ready = (0..self.images.len())
            .map(|_| Semaphore::new(&self.device))
            .collect::<Result<_>>()?;
        self.extent = extent;
        self.stale = false;
        Ok(())
    }

    /// Destroys the swapchain (and its images' semaphores), if there is one.
    fn destroy_swapchain(&mut self) {
        self.ready.clear();
        self.images.clear();
        if self.swapchain != vk::SwapchainKHR::null() {
            // SAFETY: every use of the swapchain has finished: callers wait
            // for the device first (`wait_idle`).
            unsafe { self.loader.destroy_swapchain(self.swapchain, None) };
            self.swapchain = vk::SwapchainKHR::null();
        }
    }

    /// Waits until the device is idle: every frame's copy and every
    /// present's semaphore wait are then over.
    fn wait_idle(&self) -> Result<()> {
        // SAFETY: the device is live; nothing is submitted meanwhile (the
        // presenter and renderer are used from one thread).
        unsafe { self.device.raw.device_wait_idle() }.check("vkDeviceWaitIdle")
    }

    /// Shows `rgba` (`width` x `height` RGBA8 pixels, rows top to bottom, as
    /// `RenderedImage::rgba`) in the window, at its top left; what it does
    /// not cover is black. With `grab` (a presenter made `grabbable`), also
    /// returns the swapchain image as it was presented, as RGBA8 (for the
    /// tests).
    pub fn present(
        &mut self,
        rgba: &[u8],
        (width, height): (u32, u32),
        grab: bool,
    ) -> Result<(Presented, Option<Vec<u8>>)> {
        assert_eq!(rgba.len(), width as usize * height as usize * 4, "RGBA8");
        if grab && !self.grabbable {
            return Err(Error::Misuse(
                "this presenter was not made grabbable; its images cannot be read back".into(),
            ));
        }
        if self.stale || self.extent.width == 0 {
            return Ok((Presented::Stale, None));
        }
        let slot = self.next;
        let done = self.slots[slot].done.raw;
        // SAFETY: the fence belongs to this device; waiting has no other effect.
        unsafe { self.device.raw.wait_for_fences(&[done], true, u64::MAX) }
            .check("vkWaitForFences")?;
        // SAFETY: the swapchain is live; the slot's semaphore is unsignalled
        // (its last wait, by the slot's submission, is over: fence above).
        let acquired = unsafe {
            self.loader.acquire_next_image(
                self.swapchain,
                ACQUIRE_TIMEOUT_NS,
                self.slots[slot].acquired.raw,
                vk::Fence::null(),
            )
        };
        let (index, suboptimal) = match acquired {
            Ok(v) => v,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.stale = true;
                return Ok((Presented::Stale, None));
            }
            // No image free in time (a hidden window under FIFO, say): the
            // semaphore was not signalled, and the caller tries again.
            Err(vk::Result::TIMEOUT | vk::Result::NOT_READY) => {
                return Ok((Presented::NotReady, None))
            }
            Err(result) => {
                return Err(Error::Vulkan {
                    call: "vkAcquireNextImageKHR",
                    result,
                })
            }
        };
        match self.copy_and_present(slot, index, rgba, (width, height), grab) {
            Ok((presented, grabbed)) => {
                if suboptimal {
                    self.stale = true;
                }
                Ok((presented, grabbed))
            }
            Err(e) => {
                // Whatever the slot's semaphore and fence hold now, they
                // are not used again, and the swapchain is made anew.
                self.abandon(slot);
                Err(e)
            }
        }
    }

    /// The part of `present` after image `index` was acquired: the copy
    /// into it, submitted, and its present.
    fn copy_and_present(
        &mut self,
        slot: usize,
        index: u32,
        rgba: &[u8],
        size: (u32, u32),
        grab: bool,
    ) -> Result<(Presented, Option<Vec<u8>>)> {
        self.fill_staging(slot, rgba, size)?;
        let grabbed = grab
            .then(|| {
                Buffer::new(
                    &self.device,
                    "window grab",
                    self.staging_size(),
                    vk::BufferUsageFlags::TRANSFER_DST,
                    MemoryLocation::GpuToCpu,
                )
            })
            .transpose()?;
        self.record(slot, index as usize, grabbed.as_ref())?;
        let s = &self.slots[slot];
        let done = s.done.raw;
        let waits = [s.acquired.raw];
        let stages = [vk::PipelineStageFlags::TRANSFER];
        let cmds = [s.cmd];
        let signals = [self.ready[index as usize].raw];
        let submit = vk::SubmitInfo::default()
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&stages)
            .command_buffers(&cmds)
            .signal_semaphores(&signals);
        // SAFETY: the fence is signalled (waited on in `present`) and is
        // reset only now that an image was acquired, so a failed acquire
        // leaves it signalled for the next wait (a failed submit is
        // `abandon`ed); the command buffer was recorded above and its
        // staging buffer lives in the slot until the fence.
        unsafe {
            self.device
                .raw
                .reset_fences(&[done])
                .check("vkResetFences")?;
            self.device
                .raw
                .queue_submit(self.device.queue, &[submit], done)
                .check("vkQueueSubmit")?;
        }
        let swapchains = [self.swapchain];
        let indices = [index];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&signals)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the image was acquired in `present` and its copy
        // submitted, signalling the semaphore present waits on.
        let shown = unsafe { self.loader.queue_present(self.device.queue, &present) };
        self.next = (slot + 1) % self.slots.len();
        let presented = match shown {
            Ok(false) => Presented::Shown,
            // Shown, but the swapchain should be made again for the next.
            Ok(true) => {
                self.stale = true;
                Presented::Shown
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.stale = true;
                Presented::Stale
            }
            Err(result) => {
                return Err(Error::Vulkan {
                    call: "vkQueuePresentKHR",
                    result,
                })
            }
        };
        // A grab is read once its copy is done; a frame never shown is not
        // grabbed.
        let grabbed = match grabbed {
            Some(mut buffer) => {
                // SAFETY: the fence belongs to this device.
                unsafe { self.device.raw.wait_for_fences(&[done], true, u64::MAX) }
                    .check("vkWaitForFences")?;
                (presented == Presented::Shown).then(|| {
                    let mut bytes = buffer.mapped_mut().to_vec();
                    if copyable(self.format.format) == Some(true) {
                        swap_red_blue(&mut bytes);
                    }
                    bytes
                })
            }
            None => None,
        };
        Ok((presented, grabbed))
    }

    /// After a failure between acquire and present: waits until the device
    /// is idle (nothing of the slot's is pending), gives the slot a new
    /// semaphore and a signalled fence (the old ones may be left signalled,
    /// or never to be), and marks the swapchain to be made again.
    fn abandon(&mut self, slot: usize) {
        let _ = self.wait_idle();
        self.stale = true;
        if let (Ok(acquired), Ok(done)) =
            (Semaphore::new(&self.device), Fence::signalled(&self.device))
        {
            let s = &mut self.slots[slot];
            s.acquired = acquired;
            s.done = done;
        }
    }

    /// Bytes in a whole swapchain image.
    fn staging_size(&self) -> u64 {
        u64::from(self.extent.width) * u64::from(self.extent.height) * 4
    }

    /// Writes `rgba` into the slot's staging buffer in the swapchain's
    /// byte order, opaque, cropped to the swapchain's size.
    fn fill_staging(
        &mut self,
        slot: usize,
        rgba: &[u8],
        (width, height): (u32, u32),
    ) -> Result<()> {
        let size = self.staging_size();
        let s = &mut self.slots[slot];
        if s.staging.as_ref().is_none_or(|b| b.size != size) {
            s.staging = Some(Buffer::new(
                &self.device,
                "window staging",
                size,
                vk::BufferUsageFlags::TRANSFER_SRC,
                MemoryLocation::CpuToGpu,
            )?);
        }
        let bgra = copyable(self.format.format) == Some(true);
        let staging = s.staging.as_mut().expect("made above").mapped_mut();
        let (w, h) = (self.extent.width as usize, self.extent.height as usize);
        let (cw, ch) = ((width as usize).min(w), (height as usize).min(h));
        for (y, row) in staging.chunks_exact_mut(w * 4).enumerate().take(h) {
            for (x, px) in row.chunks_exact_mut(4).enumerate() {
                let s: [u8; 4] = if x < cw && y < ch {
                    let i = (y * width as usize + x) * 4;
                    rgba[i..i + 4].try_into().expect("4 bytes")
                } else {
                    [0; 4]
                };
                let (r, b) = if bgra { (s[2], s[0]) } else { (s[0], s[2]) };
                px.copy_from_slice(&[r, s[1], b, 255]);
            }
        }
        Ok(())
    }

    /// Records the slot's copy of its staging buffer into swapchain image
    /// `index` (and, with `grab`, of the image into `grab`), leaving the
    /// image ready to present.
    fn record(&self, slot: usize, index: usize, grab: Option<&Buffer>) -> Result<()> {
        let s = &self.slots[slot];
        let d = &self.device.raw;
        let image = self.images[index];
        let staging = s.staging.as_ref().expect("filled before recording").raw;
        let whole = vk::ImageSubresourceRange::default()
            .aspect_mask(vk::ImageAspectFlags::COLOR)
            .level_count(1)
            .layer_count(1);
        let barrier = |from, to| super::command::layout_barrier(image, whole, from, to);
        let region = vk::BufferImageCopy::default()
            .image_subresource(
                vk::ImageSubresourceLayers::default()
                    .aspect_mask(vk::ImageAspectFlags::COLOR)
                    .layer_count(1),
            )
            .image_extent(vk::Extent3D {
                width: self.extent.width,
                height: self.extent.height,
                depth: 1,
            });
        let transfer = vk::PipelineStageFlags::TRANSFER;
        // SAFETY: the slot's fence was waited on, so its pool's buffer is not
        // pending; the image was acquired, and the acquire semaphore's wait
        // (at the transfer stage) is the first scope of the first barrier.
        // The buffers outlive the submission (the slot and the caller keep
        // them until its fence).
        unsafe {
            s.pool.reset()?;
            d.begin_command_buffer(
                s.cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .check("vkBeginCommandBuffer")?;
            let to_dst = barrier(
                (vk::ImageLayout::UNDEFINED, vk::AccessFlags::empty()),
                (
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    vk::AccessFlags::TRANSFER_WRITE,
                ),
            );
            if !self.untransitioned {
                image_barrier(d, s.cmd, (transfer, transfer), to_dst);
            }
            d.cmd_copy_buffer_to_image(
                s.cmd,
                staging,
                image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            );
            let mut now = (
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                vk::AccessFlags::TRANSFER_WRITE,
            );
            if let Some(grab) = grab {
                let to_src = (
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    vk::AccessFlags::TRANSFER_READ,
                );
                image_barrier(d, s.cmd, (transfer, transfer), barrier(now, to_src));
                d.cmd_copy_image_to_buffer(
                    s.cmd,
                    image,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    grab.raw,
                    &[region],
                );
                super::command::transfer_to_host(d, s.cmd, grab.raw);
                now = (
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    vk::AccessFlags::empty(),
                );
            }
            // Present waits on the semaphore the submission signals, which
            // makes the copy's writes available to it; the barrier only
            // moves the layout.
            let to_present = (vk::ImageLayout::PRESENT_SRC_KHR, vk::AccessFlags::empty());
            image_barrier(
                d,
                s.cmd,
                (transfer, vk::PipelineStageFlags::BOTTOM_OF_PIPE),
                barrier(now, to_present),
            );
            d.end_command_buffer(s.cmd).check("vkEndCommandBuffer")?;
        }
        Ok(())
    }
}

/// RGBA to BGRA, or back, in place.
fn swap_red_blue(bytes: &mut [u8]) {
    for px in bytes.chunks_exact_mut(4) {
        px.swap(0, 2);
    }
}

impl Drop for Presenter {
    fn drop(&mut self) {
        // Nothing may be pending when the swapchain and the slots' objects
        // go; a device that is lost has nothing pending either.
        let _ = self.wait_idle();
        self.destroy_swapchain();
    }
}
