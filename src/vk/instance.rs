//! The Vulkan instance and its debug messenger. The messenger is chained into
//! instance creation, so messages from creating and destroying the instance are
//! caught too, and it is destroyed last, after every device. Messages go to a
//! `MessageLog` owned by this instance (never a process-wide static), which
//! tests and `shadelab validate` read.

use std::ffi::{c_void, CStr, CString};
use std::sync::{Arc, Mutex};

use ash::vk;

use crate::error::{Error, Result, VkCheck};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Which validation to run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Validation {
    pub enabled: bool,
    /// Synchronization validation (hazards between commands).
    pub synchronization: bool,
    pub best_practices: bool,
    pub gpu_assisted: bool,
}

impl Validation {
    pub const OFF: Validation = Validation {
        enabled: false,
        synchronization: false,
        best_practices: false,
        gpu_assisted: false,
    };

    /// The core checks plus synchronization validation: what every test runs.
    pub const STANDARD: Validation = Validation {
        enabled: true,
        synchronization: true,
        best_practices: false,
        gpu_assisted: false,
    };
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Verbose,
    Info,
    Warning,
    Error,
}

/// One message from the validation layers (or the loader).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Message {
    pub severity: Severity,
    /// The message was about performance (VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE).
    pub performance: bool,
    pub id_name: String,
    pub id_number: i32,
    pub text: String,
    /// "TYPE 0xHANDLE (name)" for each object the message names.
    pub objects: Vec<String>,
}

impl std::fmt::Display for Message {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "[{:?}] {} ({:#x}): {}",
            self.severity, self.id_name, self.id_number, self.text
        )?;
        if !self.objects.is_empty() {
            write!(f, " [objects: {}]", self.objects.join(", "))?;
        }
        Ok(())
    }
}

/// The messages one instance has received.
#[derive(Debug, Default)]
pub struct MessageLog {
    messages: Mutex<Vec<Message>>,
}

impl MessageLog {
    pub fn snapshot(&self) -> Vec<Message> {
        self.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    pub fn take(&self) -> Vec<Message> {
        std::mem::take(&mut *self.messages.lock().unwrap_or_else(|e| e.into_inner()))
    }

    fn push(&self, m: Message) {
        self.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(m);
    }
}

pub struct Instance {
    /// Keeps the loader library loaded while the instance lives.
    pub(crate) entry: ash::Entry,
    pub(crate) raw: ash::Instance,
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    log: Arc<MessageLog>,
}

/// What to install when the loader or a layer is missing.
pub const INSTALL_HINT: &str =
    "install a Vulkan driver and loader (Debian: apt-get install mesa-vulkan-drivers libvulkan1)";

/// Software Vulkan (lavapipe) allocates each frame's geometry bins with
/// malloc and frees them after; with glibc's defaults those large blocks are
/// mapped and unmapped every frame, and the page faults cost about a quarter
/// of a frame (measured with perf on the 24-sphere benchmark). Keep them in the
/// heap instead. Harmless for GPU drivers; done once per process.
///
/// This changes glibc's malloc for the whole host process, so the library
/// never calls it by itself: a program opts in (the `shadelab` binary does,
/// first thing in `main`).
pub fn keep_large_allocations() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            // SAFETY: mallopt only changes glibc's allocation thresholds; it is
            // called before any Vulkan allocation, from one thread (Once).
            unsafe {
                libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
                libc::mallopt(libc::M_TRIM_THRESHOLD, 512 << 20);
            }
        });
    }
}

impl Instance {
    pub fn new(validation: Validation) -> Result<Arc<Instance>> {
        Self::with_extensions(validation, &[])
    }

    /// `new` with more instance extensions enabled: a window's surface
    /// extensions (`present::surface_extensions`), which headless
    /// instances leave out.
    pub fn with_extensions(
        validation: Validation,
        wanted: &[*const std::ffi::c_char],
    ) -> Result<Arc<Instance>> {
        // SAFETY: loading the system Vulkan loader runs its initialisers; the
        // library is kept loaded by `entry` for as long as the instance lives.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| {
            Error::NoVulkan(format!(
                "cannot load the Vulkan loader ({e}): {INSTALL_HINT}"
            ))
        })?;

        let mut layers = Vec::new();
        let mut extensions = wanted.to_vec();
        if validation.enabled {
            // SAFETY: a plain query with no external pointers.
            let available = unsafe { entry.enumerate_instance_layer_properties() }
                .check("vkEnumerateInstanceLayerProperties")?;
            let found = available
                .iter()
                .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
            if !found {
                return Err(Error::NoVulkan(
                    "validation was requested but VK_LAYER_KHRONOS_validation is not installed \
                     (Debian: apt-get install vulkan-validationlayers)"
                        .into(),
                ));
            }
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
            extensions.push(ash::ext::validation_features::NAME.as_ptr());
        }

        let app_name = CString::new("shadelab").unwrap();
        let app = vk::ApplicationInfo::default()
            .application_name(&app_name)
            .application_version(1)
            .engine_name(&app_name)
            .api_version(vk::API_VERSION_1_1);

        let log = Arc::new(MessageLog::default());
        let mut enables = Vec::new();
        if validation.synchronization {
            enables.push(vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION);
        }
        if validation.best_practices {
            enables.push(vk::ValidationFeatureEnableEXT::BEST_PRACTICES);
        }
        if validation.gpu_assisted {
            enables.push(vk::ValidationFeatureEnableEXT::GPU_ASSISTED);
            enables.push(vk::ValidationFeatureEnableEXT::GPU_ASSISTED_RESERVE_BINDING_SLOT);
        }
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let mut messenger_info = messenger_create_info(&log);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if validation.enabled {
            info = info.push_next(&mut messenger_info).push_next(&mut features);
        }
        // SAFETY: every pointer in `info` refers to locals that outlive the call;
        // the messenger's user data is `log`, which the instance keeps alive.
        let raw = unsafe { entry.create_instance(&info, None) }.map_err(|result| match result {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER | vk::Result::ERROR_INITIALIZATION_FAILED => {
                Error::NoVulkan(format!(
                    "vkCreateInstance failed ({result}): no Vulkan driver found; {INSTALL_HINT}"
                ))
            }
            result => Error::Vulkan {
                call: "vkCreateInstance",
                result,
            },
        })?;

        let debug = if validation.enabled {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &raw);
            let info = messenger_create_info(&log);
            // SAFETY: the instance is live and `log` outlives the messenger.
            match unsafe { loader.create_debug_utils_messenger(&info, None) } {
                Ok(messenger) => Some((loader, messenger)),
                Err(result) => {
                    // SAFETY: nothing was created from this instance yet.
                    unsafe { raw.destroy_instance(None) };
                    return Err(Error::Vulkan {
                        call: "vkCreateDebugUtilsMessengerEXT",
                        result,
                    });
                }
            }
        } else {
            None
        };
        Ok(Arc::new(Instance {
            entry,
            raw,
            debug,
            log,
        }))
    }

    /// The messages received so far. Shared, so they can be read after the
    /// instance itself is gone (messages from its destruction included).
    pub fn log(&self) -> Arc<MessageLog> {
        self.log.clone()
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: every device holds an Arc of this instance, so all are
        // destroyed by now; the messenger goes last but for the instance itself,
        // whose destruction the chained create-info messenger still reports.
        unsafe {
            if let Some((loader, messenger)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.raw.destroy_instance(None);
        }
    }
}

fn messenger_create_info(log: &Arc<MessageLog>) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(on_message))
        .user_data(Arc::as_ptr(log) as *mut c_void)
}

unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: `user` is the `MessageLog` the owning instance keeps alive, and
    // the layer passes a valid callback-data struct for the call's duration.
    let (log, data) = unsafe { (&*(user as *const MessageLog), &*data) };
    let text = |p: *const std::ffi::c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-null strings from the layer are NUL-terminated.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let objects = if data.object_count == 0 || data.p_objects.is_null() {
        Vec::new()
    } else {
        // SAFETY: the layer provides `object_count` entries at `p_objects`.
        unsafe { std::slice::from_raw_parts(data.p_objects, data.object_count as usize) }
            .iter()
            .map(|o| {
                let name = text(o.p_object_name);
                let mut s = format!("{:?} {:#x}", o.object_type, o.object_handle);
                if !name.is_empty() {
                    s.push_str(&format!(" ({name})"));
                }
                s
            })
            .collect()
    };
    let severity = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        Severity::Error
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        Severity::Warning
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::INFO) {
        Severity::Info
    } else {
        Severity::Verbose
    };
    log.push(Message {
        severity,
        performance: kind.contains(vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE),
        id_name: text(data.p_message_id_name),
        id_number: data.message_id_number,
        text: text(data.p_message),
        objects,
    });
    vk::FALSE
}
