//! Submission and synchronisation: one command buffer recorded, submitted and
//! waited for at a time (`Commands`), and one small helper per barrier shape
//! the frame needs, so no barrier is spelled out by hand at its use.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use super::objects::{CommandPool, Fence};
use crate::error::{Result, VkCheck};

/// A command pool with its one primary buffer and the fence a submission
/// signals. Every submission is waited for before the next one is recorded.
pub(crate) struct Commands {
    buffer: vk::CommandBuffer,
    fence: Fence,
    /// Owns `buffer`; reset whole before each recording.
    pool: CommandPool,
    device: Arc<Device>,
}

impl Commands {
    pub(crate) fn new(device: &Arc<Device>) -> Result<Commands> {
        let pool = CommandPool::new(device)?;
        Ok(Commands {
            buffer: pool.allocate()?,
            fence: Fence::new(device)?,
            pool,
            device: device.clone(),
        })
    }

    /// Records `record` into the command buffer, submits it and waits.
    pub(crate) fn submit_once(&self, record: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
        self.pool.reset()?;
        let d = &self.device.raw;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: no submission is pending (each is waited for), so the buffer
        // may be begun; `record` only records commands.
        unsafe { d.begin_command_buffer(self.buffer, &begin) }.check("vkBeginCommandBuffer")?;
        record(self.buffer);
        // SAFETY: the buffer is in the recording state.
        unsafe { d.end_command_buffer(self.buffer) }.check("vkEndCommandBuffer")?;
        let cmds = [self.buffer];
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
}

impl Commands {
    /// Writes an image once for sampling: `write` records one transfer into
    /// `image` (its `range`, in `TRANSFER_DST_OPTIMAL`), between the layout
    /// change from undefined and the one to shader-read-only that makes the
    /// write visible to the `readers` stages; submitted and waited for.
    pub(crate) fn write_then_sample(
        &self,
        image: vk::Image,
        range: vk::ImageSubresourceRange,
        readers: vk::PipelineStageFlags,
        write: impl FnOnce(vk::CommandBuffer),
    ) -> Result<()> {
        let [to_write, to_read] = write_then_sample_barriers(image, range);
        let d = &self.device.raw;
        self.submit_once(|cmd| {
            // SAFETY: the caller's image is live and not in use; this
            // barrier orders the write after the layout change.
            unsafe {
                d.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[to_write],
                );
            }
            write(cmd);
            // SAFETY: as above; this one orders the write before any read
            // by `readers`.
            unsafe {
                d.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::TRANSFER,
                    readers,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[to_read],
                );
            }
        })
    }
}

/// The two layout changes of an image written once by a transfer and then
/// only sampled: undefined to transfer destination (before the write),
/// then to shader-read-only (the write made visible to shader reads).
fn write_then_sample_barriers(
    image: vk::Image,
    range: vk::ImageSubresourceRange,
) -> [vk::ImageMemoryBarrier<'static>; 2] {
    [
        layout_barrier(
            image,
            range,
            (vk::ImageLayout::UNDEFINED, vk::AccessFlags::empty()),
            (
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
        ),
        layout_barrier(
            image,
            range,
            (
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            (
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                vk::AccessFlags::SHADER_READ,
            ),
        ),
    ]
}

/// `range` of `image` moved from layout `old` (its `src` accesses made
/// available) to layout `new` (for `dst` accesses), on one queue family.
pub(crate) fn layout_barrier(
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    (old, src): (vk::ImageLayout, vk::AccessFlags),
    (new, dst): (vk::ImageLayout, vk::AccessFlags),
) -> vk::ImageMemoryBarrier<'static> {
    vk::ImageMemoryBarrier::default()
        .old_layout(old)
        .new_layout(new)
        .src_access_mask(src)
        .dst_access_mask(dst)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(range)
}

/// Records `barrier` (`layout_barrier`) between the `src` and `dst` stages.
///
/// # Safety
/// `cmd` is recording, outside a render pass, and the image is live.
pub(crate) unsafe fn image_barrier(
    d: &ash::Device,
    cmd: vk::CommandBuffer,
    (src, dst): (vk::PipelineStageFlags, vk::PipelineStageFlags),
    barrier: vk::ImageMemoryBarrier,
) {
    // SAFETY: per this function's contract.
    unsafe {
        d.cmd_pipeline_barrier(
            cmd,
            src,
            dst,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[barrier],
        );
    }
}

/// Makes `access`-writes of `src` stages to whole buffers visible to
/// `dst_access` in `dst` stages: one `vkCmdPipelineBarrier` for all of them.
///
/// # Safety
/// `cmd` is recording, outside a render pass, and every buffer is live.
pub(crate) unsafe fn buffer_barrier(
    d: &ash::Device,
    cmd: vk::CommandBuffer,
    (src_stage, src_access): (vk::PipelineStageFlags, vk::AccessFlags),
    dst_stage: vk::PipelineStageFlags,
    buffers: &[(vk::Buffer, vk::AccessFlags)],
) {
    let barriers: Vec<vk::BufferMemoryBarrier> = buffers
        .iter()
        .map(|&(buffer, dst_access)| {
            vk::BufferMemoryBarrier::default()
                .src_access_mask(src_access)
                .dst_access_mask(dst_access)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(buffer)
                .offset(0)
                .size(vk::WHOLE_SIZE)
        })
        .collect();
    // SAFETY: per this function's contract.
    unsafe {
        d.cmd_pipeline_barrier(
            cmd,
            src_stage,
            dst_stage,
            vk::DependencyFlags::empty(),
            &[],
            &barriers,
            &[],
        );
    }
}

/// Transfer writes to `buffers` made visible to the host's reads (readback).
///
/// # Safety
/// As for [`buffer_barrier`].
pub(crate) unsafe fn transfer_to_host(d: &ash::Device, cmd: vk::CommandBuffer, buffer: vk::Buffer) {
    // SAFETY: per this function's contract.
    unsafe {
        buffer_barrier(
            d,
            cmd,
            (
                vk::PipelineStageFlags::TRANSFER,
                vk::AccessFlags::TRANSFER_WRITE,
            ),
            vk::PipelineStageFlags::HOST,
            &[(buffer, vk::AccessFlags::HOST_READ)],
        );
    }
}
