//! Owning wrappers for device objects that need nothing but the device to be
//! destroyed, and the few constructors the renderer uses. Each owns one
//! handle (`raw`) and an `Arc` of the device, and destroys it in `Drop`.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use crate::error::{Result, VkCheck};

macro_rules! device_object {
    ($(#[$doc:meta])* $name:ident, $handle:ty, $destroy:ident) => {
        $(#[$doc])*
        pub struct $name {
            pub(crate) raw: $handle,
            device: Arc<Device>,
        }

        impl $name {
            /// Takes ownership of `raw`, which must have been created from `device`.
            pub(crate) fn from_raw(device: &Arc<Device>, raw: $handle) -> Self {
                Self { raw, device: device.clone() }
            }
        }

        impl Drop for $name {
            fn drop(&mut self) {
                // SAFETY: `raw` was created from this device, is owned only
                // here, and its users wait for the GPU before dropping it.
                unsafe { self.device.raw.$destroy(self.raw, None) };
            }
        }
    };
}

device_object!(RenderPass, vk::RenderPass, destroy_render_pass);
device_object!(Framebuffer, vk::Framebuffer, destroy_framebuffer);
device_object!(ShaderModule, vk::ShaderModule, destroy_shader_module);
device_object!(
    DescriptorSetLayout,
    vk::DescriptorSetLayout,
    destroy_descriptor_set_layout
);
device_object!(
    /// Destroying the pool frees its sets.
    DescriptorPool,
    vk::DescriptorPool,
    destroy_descriptor_pool
);
device_object!(PipelineLayout, vk::PipelineLayout, destroy_pipeline_layout);
device_object!(Pipeline, vk::Pipeline, destroy_pipeline);
device_object!(
    /// Destroying the pool frees its command buffers.
    CommandPool,
    vk::CommandPool,
    destroy_command_pool
);
device_object!(Fence, vk::Fence, destroy_fence);
device_object!(Semaphore, vk::Semaphore, destroy_semaphore);
device_object!(Sampler, vk::Sampler, destroy_sampler);
device_object!(QueryPool, vk::QueryPool, destroy_query_pool);

impl ShaderModule {
    pub fn new(device: &Arc<Device>, spirv: &[u8]) -> Result<ShaderModule> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
            .expect("build.rs emits valid SPIR-V");
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V compiled by build.rs for Vulkan 1.1.
        let raw = unsafe { device.raw.create_shader_module(&info, None) }
            .check("vkCreateShaderModule")?;
        Ok(ShaderModule::from_raw(device, raw))
    }
}

impl CommandPool {
    pub fn new(device: &Arc<Device>) -> Result<CommandPool> {
        // Buffers are not reset one by one: the whole pool is reset per frame.
        let info =
            vk::CommandPoolCreateInfo::default().queue_family_index(device.info.queue_family);
        // SAFETY: the queue family exists on this device.
        let raw =
            unsafe { device.raw.create_command_pool(&info, None) }.check("vkCreateCommandPool")?;
        Ok(CommandPool::from_raw(device, raw))
    }

    /// Resets every command buffer of the pool; none may be pending.
    pub fn reset(&self) -> Result<()> {
        // SAFETY: callers wait for each submission before the next reset.
        unsafe {
            self.device
                .raw
                .reset_command_pool(self.raw, vk::CommandPoolResetFlags::empty())
        }
        .check("vkResetCommandPool")
    }

    pub fn allocate(&self) -> Result<vk::CommandBuffer> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.raw)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is live; the buffer is freed with the pool.
        let buffers = unsafe { self.device.raw.allocate_command_buffers(&info) }
            .check("vkAllocateCommandBuffers")?;
        Ok(buffers[0])
    }
}

impl Fence {
    pub fn new(device: &Arc<Device>) -> Result<Fence> {
        Self::with_flags(device, vk::FenceCreateFlags::empty())
    }

    /// A fence made signalled: the first wait on it returns at once.
    pub fn signalled(device: &Arc<Device>) -> Result<Fence> {
        Self::with_flags(device, vk::FenceCreateFlags::SIGNALED)
    }

    fn with_flags(device: &Arc<Device>, flags: vk::FenceCreateFlags) -> Result<Fence> {
        let info = vk::FenceCreateInfo::default().flags(flags);
        // SAFETY: a valid create info on a live device.
        let raw = unsafe { device.raw.create_fence(&info, None) }.check("vkCreateFence")?;
        Ok(Fence::from_raw(device, raw))
    }
}

impl Semaphore {
    pub fn new(device: &Arc<Device>) -> Result<Semaphore> {
        // SAFETY: a default create info on a live device.
        let raw = unsafe {
            device
                .raw
                .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
        }
        .check("vkCreateSemaphore")?;
        Ok(Semaphore::from_raw(device, raw))
    }
}

impl QueryPool {
    pub fn timestamps(device: &Arc<Device>, count: u32) -> Result<QueryPool> {
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(count);
        // SAFETY: a valid create info on a live device.
        let raw =
            unsafe { device.raw.create_query_pool(&info, None) }.check("vkCreateQueryPool")?;
        Ok(QueryPool::from_raw(device, raw))
    }
}
