//! Buffers and images with their memory (sub-allocated by gpu-allocator), and
//! the image views made of them. Each wrapper owns its handle and allocation
//! and frees both in `Drop`.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
pub use gpu_allocator::MemoryLocation;

use super::device::Device;
use crate::error::{Error, Result, VkCheck};

fn allocate(
    device: &Device,
    name: &str,
    requirements: vk::MemoryRequirements,
    location: MemoryLocation,
    linear: bool,
) -> Result<Allocation> {
    let mut allocator = device.allocator.lock().unwrap_or_else(|e| e.into_inner());
    allocator
        .allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })
        .map_err(|e| match e {
            gpu_allocator::AllocationError::OutOfMemory => Error::Vulkan {
                call: "vkAllocateMemory",
                result: vk::Result::ERROR_OUT_OF_DEVICE_MEMORY,
            },
            other => Error::NoDevice(format!("memory allocation for {name} failed: {other}")),
        })
}

fn free(device: &Device, allocation: Allocation) {
    let mut allocator = device.allocator.lock().unwrap_or_else(|e| e.into_inner());
    // Freeing only fails for an allocation of another allocator.
    let _ = allocator.free(allocation);
}

pub struct Buffer {
    pub(crate) raw: vk::Buffer,
    allocation: Option<Allocation>,
    pub size: vk::DeviceSize,
    device: Arc<Device>,
}

impl Buffer {
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        size: vk::DeviceSize,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Buffer> {
        let info = vk::BufferCreateInfo::default()
            .size(size.max(4))
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: a valid create info on a live device.
        let raw = unsafe { device.raw.create_buffer(&info, None) }.check("vkCreateBuffer")?;
        // SAFETY: `raw` is a buffer of this device.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let allocation = match allocate(device, name, requirements, location, true) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: the buffer is unused and unbound.
                unsafe { device.raw.destroy_buffer(raw, None) };
                return Err(e);
            }
        };
        let buffer = Buffer {
            raw,
            allocation: Some(allocation),
            size,
            device: device.clone(),
        };
        let a = buffer.allocation.as_ref().unwrap();
        // SAFETY: the allocation satisfies the buffer's requirements and is
        // bound once, before any use.
        unsafe { device.raw.bind_buffer_memory(raw, a.memory(), a.offset()) }
            .check("vkBindBufferMemory")?;
        Ok(buffer)
    }

    /// A host-visible buffer holding `data`.
    pub fn with_data(
        device: &Arc<Device>,
        name: &str,
        data: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> Result<Buffer> {
        let mut b = Buffer::new(
            device,
            name,
            data.len() as u64,
            usage,
            MemoryLocation::CpuToGpu,
        )?;
        b.mapped_mut()[..data.len()].copy_from_slice(data);
        Ok(b)
    }

    /// The mapped bytes of a host-visible buffer. No flush or invalidate is
    /// needed: gpu-allocator (0.28, `Allocator::allocate`) only places
    /// `CpuToGpu` and `GpuToCpu` allocations in memory types that are
    /// `HOST_VISIBLE | HOST_COHERENT`, and fails rather than fall back to a
    /// non-coherent type; the submission's fence wait and the host-read
    /// barrier after each copy make GPU writes visible.
    pub fn mapped_mut(&mut self) -> &mut [u8] {
        let size = self.size as usize;
        let a = self.allocation.as_mut().unwrap();
        &mut a.mapped_slice_mut().expect("buffer is host-visible")[..size]
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner waits for the GPU before dropping what it used.
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            free(&self.device, a);
        }
    }
}

/// A 2D image in device memory with one view of all of it.
pub struct Image {
    pub(crate) raw: vk::Image,
    pub(crate) view: vk::ImageView,
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

impl Image {
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        format: vk::Format,
        extent: vk::Extent2D,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> Result<Image> {
        Image::multisampled(device, name, format, extent, usage, aspect, 1)
    }

    /// An image of `samples` samples a pixel (1, 2, 4 or 8).
    pub fn multisampled(
        device: &Arc<Device>,
        name: &str,
        format: vk::Format,
        extent: vk::Extent2D,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
        samples: u32,
    ) -> Result<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::from_raw(samples))
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: a valid create info on a live device.
        let raw = unsafe { device.raw.create_image(&info, None) }.check("vkCreateImage")?;
        let mut image = Image {
            raw,
            view: vk::ImageView::null(),
            allocation: None,
            device: device.clone(),
        };
        image.allocation = Some(bind_image_memory(device, name, raw)?);
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(subresource_range(aspect));
        // SAFETY: the image is bound to memory and the view matches its format.
        image.view =
            unsafe { device.raw.create_image_view(&view_info, None) }.check("vkCreateImageView")?;
        Ok(image)
    }
}

/// Device-local memory for image `raw`, allocated and bound (freed again if
/// binding fails).
fn bind_image_memory(device: &Arc<Device>, name: &str, raw: vk::Image) -> Result<Allocation> {
    // SAFETY: `raw` is an image of this device.
    let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
    let allocation = allocate(device, name, requirements, MemoryLocation::GpuOnly, false)?;
    // SAFETY: the allocation satisfies the image's requirements; bound once.
    let bound = unsafe {
        device
            .raw
            .bind_image_memory(raw, allocation.memory(), allocation.offset())
    }
    .check("vkBindImageMemory");
    if let Err(e) = bound {
        free(device, allocation);
        return Err(e);
    }
    Ok(allocation)
}

pub fn subresource_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: the owner waits for the GPU before dropping; null handles are ignored.
        unsafe {
            self.device.raw.destroy_image_view(self.view, None);
            self.device.raw.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            free(&self.device, a);
        }
    }
}

/// A 2D array image of depth layers: one view of the whole array (to
/// sample) and one per layer (to render into).
pub struct LayeredImage {
    pub(crate) raw: vk::Image,
    pub(crate) array_view: vk::ImageView,
    pub(crate) layer_views: Vec<vk::ImageView>,
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

impl LayeredImage {
    /// `layers` depth layers of `size` x `size` texels, to render and sample.
    pub fn depth(
        device: &Arc<Device>,
        name: &str,
        format: vk::Format,
        size: u32,
        layers: u32,
    ) -> Result<LayeredImage> {
        let usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
            | vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::TRANSFER_DST;
        let extent = vk::Extent2D {
            width: size,
            height: size,
        };
        let aspect = vk::ImageAspectFlags::DEPTH;
        LayeredImage::new(device, name, format, extent, layers, usage, aspect)
    }

    /// `layers` layers of `extent` texels, with a view of them all (2D
    /// array) and one of each layer.
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        format: vk::Format,
        extent: vk::Extent2D,
        layers: u32,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> Result<LayeredImage> {
        Self::with_levels(device, name, format, (extent, 1), layers, usage, aspect)
    }

    /// `new` with `levels` mip levels, every view seeing them all.
    pub fn with_levels(
        device: &Arc<Device>,
        name: &str,
        format: vk::Format,
        (extent, levels): (vk::Extent2D, u32),
        layers: u32,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    ) -> Result<LayeredImage> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
            .mip_levels(levels)
            .array_layers(layers)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: a valid create info on a live device.
        let raw = unsafe { device.raw.create_image(&info, None) }.check("vkCreateImage")?;
        let mut image = LayeredImage {
            raw,
            array_view: vk::ImageView::null(),
            layer_views: Vec::new(),
            allocation: None,
            device: device.clone(),
        };
        image.allocation = Some(bind_image_memory(device, name, raw)?);
        let view = |view_type, base_array_layer, layer_count| {
            let info = vk::ImageViewCreateInfo::default()
                .image(raw)
                .view_type(view_type)
                .format(format)
                .subresource_range(vk::ImageSubresourceRange {
                    base_array_layer,
                    layer_count,
                    level_count: levels,
                    ..subresource_range(aspect)
                });
            // SAFETY: the image is bound and the range within its layers.
            unsafe { device.raw.create_image_view(&info, None) }.check("vkCreateImageView")
        };
        image.array_view = view(vk::ImageViewType::TYPE_2D_ARRAY, 0, layers)?;
        for layer in 0..layers {
            let v = view(vk::ImageViewType::TYPE_2D, layer, 1)?;
            image.layer_views.push(v);
        }
        Ok(image)
    }
}

impl Drop for LayeredImage {
    fn drop(&mut self) {
        // SAFETY: the owner waits for the GPU before dropping; null handles are ignored.
        unsafe {
            for v in self.layer_views.drain(..) {
                self.device.raw.destroy_image_view(v, None);
            }
            self.device.raw.destroy_image_view(self.array_view, None);
            self.device.raw.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            free(&self.device, a);
        }
    }
}
