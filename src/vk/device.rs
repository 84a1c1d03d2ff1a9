//! Physical-device choice and the logical device. Choice prefers discrete >
//! integrated > virtual > CPU, and every device that is passed over gets the
//! reason (vk-bootstrap's "unsuitability reasons"). The device owns the memory
//! allocator, which it drops before it is destroyed.

use std::ffi::CStr;
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::instance::Instance;
use crate::error::{Error, Result, VkCheck};

/// Depth formats in order of preference.
const DEPTH_FORMATS: [vk::Format; 3] = [
    vk::Format::D32_SFLOAT,
    vk::Format::X8_D24_UNORM_PACK32,
    vk::Format::D16_UNORM,
];

/// One physical device and whether it can run shadelab.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    pub index: usize,
    pub name: String,
    pub(crate) kind: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub driver: String,
    /// Why the device cannot be used; empty when it can.
    pub unsuitable: Vec<String>,
    pub(crate) raw: vk::PhysicalDevice,
    pub(crate) queue_family: u32,
    /// The queue's `timestampValidBits`: 0 when it cannot write timestamps
    /// (GPU times are then not measured), else how many low bits count.
    pub(crate) timestamp_bits: u32,
    pub(crate) depth_format: vk::Format,
}

impl DeviceInfo {
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
            vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
            vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
            vk::PhysicalDeviceType::CPU => "CPU",
            _ => "other",
        }
    }

    fn rank(&self) -> u32 {
        match self.kind {
            vk::PhysicalDeviceType::DISCRETE_GPU => 0,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            vk::PhysicalDeviceType::CPU => 3,
            _ => 4,
        }
    }
}

/// Every physical device, with the reasons any is unsuitable.
pub fn enumerate(instance: &Instance) -> Result<Vec<DeviceInfo>> {
    // SAFETY: the instance is live; the queries write only to returned values.
    let physicals =
        unsafe { instance.raw.enumerate_physical_devices() }.check("vkEnumeratePhysicalDevices")?;
    let mut out = Vec::new();
    for (index, &raw) in physicals.iter().enumerate() {
        // SAFETY: `raw` came from this instance; `driver` outlives the query
        // that writes through the p_next chain, and is read only after it.
        let (props, driver_info, families) = unsafe {
            let mut driver = vk::PhysicalDeviceDriverProperties::default();
            let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
            instance
                .raw
                .get_physical_device_properties2(raw, &mut props2);
            let props = props2.properties;
            let info = driver
                .driver_info_as_c_str()
                .map(|s: &CStr| s.to_string_lossy().into_owned());
            (
                props,
                info,
                instance
                    .raw
                    .get_physical_device_queue_family_properties(raw),
            )
        };
        let name = props
            .device_name_as_c_str()
            .unwrap_or(c"?")
            .to_string_lossy()
            .into_owned();
        let driver = driver_info
            .ok()
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| version_string(props.driver_version));

        let mut unsuitable = Vec::new();
        if props.api_version < vk::API_VERSION_1_1 {
            unsuitable.push(format!(
                "supports Vulkan {} only; 1.1 is needed",
                version_string(props.api_version)
            ));
        }
        let queue_family = families
            .iter()
            .position(|f| {
                f.queue_flags.contains(vk::QueueFlags::GRAPHICS) && f.timestamp_valid_bits > 0
            })
            .or_else(|| {
                families
                    .iter()
                    .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
            });
        if queue_family.is_none() {
            unsuitable.push("has no graphics queue".into());
        }
        let supports = |format: vk::Format, feature: vk::FormatFeatureFlags| {
            // SAFETY: a query on a device of this instance.
            let p = unsafe {
                instance
                    .raw
                    .get_physical_device_format_properties(raw, format)
            };
            p.optimal_tiling_features.contains(feature)
        };
        if !supports(
            vk::Format::R8G8B8A8_UNORM,
            vk::FormatFeatureFlags::COLOR_ATTACHMENT | vk::FormatFeatureFlags::TRANSFER_SRC,
        ) {
            unsuitable.push("cannot render to R8G8B8A8_UNORM".into());
        }
        let depth_format = DEPTH_FORMATS
            .into_iter()
            .find(|&f| supports(f, vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT));
        if depth_format.is_none() {
            unsuitable.push("has no usable depth format".into());
        }
        out.push(DeviceInfo {
            index,
            name,
            kind: props.device_type,
            api_version: props.api_version,
            driver,
            unsuitable,
            raw,
            queue_family: queue_family.unwrap_or(0) as u32,
            timestamp_bits: queue_family.map_or(0, |q| families[q].timestamp_valid_bits),
            depth_format: depth_format.unwrap_or(vk::Format::UNDEFINED),
        });
    }
    Ok(out)
}

pub fn version_string(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

/// Picks a device: by `--device N|NAME` when given, else the best suitable one.
pub fn choose(devices: &[DeviceInfo], wanted: Option<&str>) -> Result<DeviceInfo> {
    let list = || {
        devices
            .iter()
            .map(|d| {
                let why = if d.unsuitable.is_empty() {
                    "suitable".to_string()
                } else {
                    d.unsuitable.join("; ")
                };
                format!("  {}: {} ({}): {why}", d.index, d.name, d.kind_name())
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    if devices.is_empty() {
        return Err(Error::NoDevice(format!(
            "no Vulkan device found; {} (lavapipe runs on the CPU)",
            super::instance::INSTALL_HINT
        )));
    }
    let chosen = match wanted {
        Some(w) => {
            let found = match w.parse::<usize>() {
                Ok(i) => devices.get(i),
                Err(_) => {
                    let w = w.to_lowercase();
                    devices.iter().find(|d| d.name.to_lowercase().contains(&w))
                }
            };
            let Some(d) = found else {
                // One line, as every input error is: the devices by ` | `
                // (a device's own reasons are joined by `; `).
                let listed = list();
                let devices: Vec<&str> = listed.lines().map(str::trim).collect();
                return Err(Error::Usage(format!(
                    "no device matches --device {w}; the devices are {}",
                    devices.join(" | ")
                )));
            };
            if !d.unsuitable.is_empty() {
                return Err(Error::NoDevice(format!(
                    "device {} ({}) cannot be used: {}",
                    d.index,
                    d.name,
                    d.unsuitable.join("; ")
                )));
            }
            d
        }
        None => devices
            .iter()
            .filter(|d| d.unsuitable.is_empty())
            .min_by_key(|d| (d.rank(), d.index))
            .ok_or_else(|| Error::NoDevice(format!("no suitable Vulkan device:\n{}", list())))?,
    };
    Ok(chosen.clone())
}

pub struct Device {
    pub(crate) raw: ash::Device,
    pub(crate) info: DeviceInfo,
    pub(crate) queue: vk::Queue,
    pub(crate) limits: vk::PhysicalDeviceLimits,
    /// The most samples a sampler may take anisotropically (1: the device
    /// does not filter so, or it was not enabled).
    pub(crate) max_anisotropy: f32,
    pub(crate) allocator: ManuallyDrop<Mutex<Allocator>>,
    pub(crate) instance: Arc<Instance>,
}

impl Device {
    pub fn new(instance: Arc<Instance>, info: DeviceInfo) -> Result<Arc<Device>> {
        Self::with_extensions(instance, info, &[])
    }

    /// `new` with device extensions enabled: `VK_KHR_swapchain` for a
    /// window (`present`), which headless devices leave out.
    pub fn with_extensions(
        instance: Arc<Instance>,
        info: DeviceInfo,
        extensions: &[*const std::ffi::c_char],
    ) -> Result<Arc<Device>> {
        let priorities = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(info.queue_family)
            .queue_priorities(&priorities)];
        // Anisotropic filtering where the device has it (an optional feature).
        // SAFETY: a plain query.
        let supported = unsafe { instance.raw.get_physical_device_features(info.raw) };
        let features = vk::PhysicalDeviceFeatures::default()
            .sampler_anisotropy(supported.sampler_anisotropy == vk::TRUE);
        let info_create = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_extension_names(extensions)
            .enabled_features(&features);
        // SAFETY: the physical device belongs to `instance`; the create info
        // points only at locals.
        let raw = unsafe { instance.raw.create_device(info.raw, &info_create, None) }
            .check("vkCreateDevice")?;
        // SAFETY: queue 0 of the family was requested above.
        let queue = unsafe { raw.get_device_queue(info.queue_family, 0) };
        // SAFETY: a plain query.
        let limits = unsafe { instance.raw.get_physical_device_properties(info.raw) }.limits;
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: info.raw,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: gpu_allocator::AllocationSizes::new(16 << 20, 16 << 20),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing else was created from the device.
                unsafe { raw.destroy_device(None) };
                return Err(Error::NoDevice(format!(
                    "cannot set up the memory allocator: {e}"
                )));
            }
        };
        let max_anisotropy = if supported.sampler_anisotropy == vk::TRUE {
            limits.max_sampler_anisotropy.max(1.0)
        } else {
            1.0
        };
        Ok(Arc::new(Device {
            raw,
            info,
            queue,
            limits,
            max_anisotropy,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            instance,
        }))
    }

    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    pub fn max_image_side(&self) -> u32 {
        self.limits
            .max_image_dimension2_d
            .min(self.limits.max_framebuffer_width)
            .min(self.limits.max_framebuffer_height)
    }

    /// The sub-pixel precision corners are snapped to, in bits, where a
    /// single-sampled pixel's sample is at its centre (the standard sample
    /// locations); `None` where it may not be.
    pub fn centre_sampled_precision(&self) -> Option<u32> {
        (self.limits.standard_sample_locations == vk::TRUE)
            .then_some(self.limits.sub_pixel_precision_bits)
    }

    /// Nanoseconds per timestamp tick.
    pub fn timestamp_period(&self) -> f64 {
        f64::from(self.limits.timestamp_period)
    }

    /// Whether the queue writes timestamps (`timestampValidBits` > 0 and a
    /// period the device reports): without them, frames are not GPU-timed.
    pub fn has_timestamps(&self) -> bool {
        self.info.timestamp_bits > 0 && self.limits.timestamp_period > 0.0
    }

    /// The ticks between two timestamps, counting only their valid bits
    /// (a counter of fewer than 64 bits wraps).
    pub fn ticks_between(&self, start: u64, end: u64) -> u64 {
        let bits = self.info.timestamp_bits;
        let mask = if bits >= 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        end.wrapping_sub(start) & mask
    }

    /// Whether `format` can be rendered to and copied from.
    pub fn supports_color_target(&self, format: vk::Format) -> bool {
        // SAFETY: a plain query on this device's physical device.
        let p = unsafe {
            self.instance
                .raw
                .get_physical_device_format_properties(self.info.raw, format)
        };
        p.optimal_tiling_features.contains(
            vk::FormatFeatureFlags::COLOR_ATTACHMENT | vk::FormatFeatureFlags::TRANSFER_SRC,
        )
    }

    /// Whether a depth `format` can be sampled with linear filtering (PCF's
    /// bilinear comparisons).
    /// Most layers an image may have.
    pub fn max_image_layers(&self) -> u32 {
        self.limits.max_image_array_layers
    }

    /// Whether images of `format` can be sampled with linear filtering.
    pub fn supports_linear_filter(&self, format: vk::Format) -> bool {
        self.supports_linear_depth_filter(format)
    }

    pub fn supports_linear_depth_filter(&self, format: vk::Format) -> bool {
        // SAFETY: a plain query on this device's physical device.
        let p = unsafe {
            self.instance
                .raw
                .get_physical_device_format_properties(self.info.raw, format)
        };
        p.optimal_tiling_features
            .contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR)
    }

    /// Whether `format` colour and the depth format can both be rendered
    /// with `samples` samples a pixel.
    pub fn supports_samples(&self, format: vk::Format, samples: u32) -> bool {
        let count = vk::SampleCountFlags::from_raw(samples);
        let query = |format, usage| {
            // SAFETY: a plain query on this device's physical device.
            unsafe {
                self.instance
                    .raw
                    .get_physical_device_image_format_properties(
                        self.info.raw,
                        format,
                        vk::ImageType::TYPE_2D,
                        vk::ImageTiling::OPTIMAL,
                        usage,
                        vk::ImageCreateFlags::empty(),
                    )
            }
            .is_ok_and(|p| p.sample_counts.contains(count))
        };
        samples == 1
            || (self.limits.framebuffer_color_sample_counts.contains(count)
                && self.limits.framebuffer_depth_sample_counts.contains(count)
                && query(format, vk::ImageUsageFlags::COLOR_ATTACHMENT)
                && query(
                    self.depth_format(),
                    vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                ))
    }

    /// The size of the largest device-local memory heap, in bytes: what one
    /// frame's buffers and images must fit in.
    pub fn device_local_bytes(&self) -> u64 {
        // SAFETY: a plain query on this device's physical device.
        let props = unsafe {
            self.instance
                .raw
                .get_physical_device_memory_properties(self.info.raw)
        };
        props.memory_heaps[..props.memory_heap_count as usize]
            .iter()
            .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|h| h.size)
            .max()
            .unwrap_or(0)
    }

    pub fn depth_format(&self) -> vk::Format {
        self.info.depth_format
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: every object made from this device holds an Arc of it, so all
        // are gone; waiting idle first makes destruction legal even if a
        // submission is somehow still running.
        unsafe {
            let _ = self.raw.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.raw.destroy_device(None);
        }
    }
}
