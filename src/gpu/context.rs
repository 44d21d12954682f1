//! The Vulkan instance, the chosen physical device, the logical device, its queue and the
//! memory allocator.
//!
//! Ownership: [`Instance`] owns the loader, the `VkInstance` and the debug messenger;
//! [`Device`] owns the `VkDevice` and the allocator, and holds an `Arc<Instance>` so the
//! instance outlives it. Every other GPU object holds an `Arc<Device>`.

use super::debug::{self, MessageLog};
use super::error::VkResultExt;
use crate::{Error, Result};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{c_void, CStr};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Where vertex data and the rendered image live, and so which upload and readback run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MemoryPath {
    /// `Host` on a CPU device (lavapipe, SwiftShader), `Staged` on every other.
    #[default]
    Auto,
    /// The GPU path: vertices and indices copied through a staging buffer into device-local
    /// buffers, rendering into an optimal-tiled target, copied out to a readback buffer.
    Staged,
    /// Vertices written in place into host-visible buffers, rendering into a linear,
    /// host-visible target read in place (where the device can render into one).
    Host,
}

impl MemoryPath {
    /// The name used on the command line, in reports and in `SHEEN_MEMORY`.
    pub fn name(self) -> &'static str {
        match self {
            MemoryPath::Auto => "auto",
            MemoryPath::Staged => "staged",
            MemoryPath::Host => "host",
        }
    }

    /// Parses `auto`, `staged` or `host`.
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Some(MemoryPath::Auto),
            "staged" => Some(MemoryPath::Staged),
            "host" => Some(MemoryPath::Host),
            _ => None,
        }
    }
}

/// How to set up Vulkan.
#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    /// Enable the Khronos validation layer (synchronization validation included) and fail
    /// renders on any warning or error it reports.
    pub validate: bool,
    /// Pick the first device whose name contains this (case-insensitive).
    pub device: Option<String>,
    /// Keep the pipeline cache on disk between runs.
    pub pipeline_cache: bool,
    /// Which memory path runs (`Auto`: by device type).
    pub memory: MemoryPath,
    /// How long a wait on the GPU may take before it fails ([`Error::GpuTimeout`]);
    /// `None` for [`DEFAULT_GPU_TIMEOUT`], zero to wait for ever.
    pub gpu_timeout: Option<Duration>,
}

/// The GPU timeout unless one is chosen: far beyond any frame sheen can draw on lavapipe
/// (a 16384² frame with MSAA 8 takes seconds), short enough that a hung device ends a job
/// instead of stalling it.
pub const DEFAULT_GPU_TIMEOUT: Duration = Duration::from_secs(120);

/// What the loader sees of one physical device.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DeviceInfo {
    /// The driver's name for it.
    pub name: String,
    /// "discrete", "integrated", "virtual", "cpu" or "other".
    pub kind: &'static str,
    /// Vulkan version it supports, as "major.minor.patch".
    pub api_version: String,
    /// Whether sheen can use it (Vulkan 1.3 and a graphics queue).
    pub usable: bool,
}

/// The loader, the instance and (with validation) the debug messenger.
pub(crate) struct Instance {
    debug: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub raw: ash::Instance,
    pub log: Arc<MessageLog>,
    // Declared last: the loader library must stay loaded until the instance is destroyed.
    pub entry: ash::Entry,
}

impl Instance {
    pub fn new(validate: bool) -> Result<Self> {
        // SAFETY: loading the system Vulkan loader runs its initialisation; sheen does so
        // once per instance and keeps the library loaded until the instance is gone.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::Loader(e.to_string()))?;
        let log = Arc::new(MessageLog::default());
        let app = vk::ApplicationInfo::default()
            .application_name(c"sheen")
            .engine_name(c"sheen")
            .api_version(vk::API_VERSION_1_3);
        let mut layers = Vec::new();
        let mut extensions = Vec::new();
        let mut validation_features = false;
        if validate {
            // SAFETY: plain enumeration call with no pointers of ours.
            let available = unsafe { entry.enumerate_instance_layer_properties() }
                .ctx("vkEnumerateInstanceLayerProperties")?;
            if !available
                .iter()
                .any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER))
            {
                return Err(Error::MissingFeature(
                    "validation was asked for but VK_LAYER_KHRONOS_validation is not installed: apt-get install vulkan-validationlayers".into(),
                ));
            }
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
            // SAFETY: enumeration of the layer's own extensions; the name is NUL-terminated.
            let layer_ext =
                unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }
                    .ctx("vkEnumerateInstanceExtensionProperties")?;
            validation_features = layer_ext
                .iter()
                .any(|e| e.extension_name_as_c_str() == Ok(ash::ext::validation_features::NAME));
            if validation_features {
                extensions.push(ash::ext::validation_features::NAME.as_ptr());
            }
        }
        let enabled = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enabled);
        let mut chained_messenger = messenger_info(&log);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if validate {
            info = info.push_next(&mut chained_messenger);
            if validation_features {
                info = info.push_next(&mut features);
            }
        }
        // SAFETY: every pointer in `info` refers to locals that outlive the call.
        let raw = unsafe { entry.create_instance(&info, None) }.map_err(|result| match result {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => Error::NoDevice(
                "no Vulkan 1.3 driver found: install mesa-vulkan-drivers (lavapipe) or your GPU's driver".into(),
            ),
            result => Error::Vulkan { call: "vkCreateInstance", result: result.into() },
        })?;
        let mut instance = Instance {
            debug: None,
            raw,
            log,
            entry,
        };
        if validate {
            let loader = ash::ext::debug_utils::Instance::new(&instance.entry, &instance.raw);
            let info = messenger_info(&instance.log);
            // SAFETY: the messenger's user data is the MessageLog this Instance keeps alive
            // until after the messenger is destroyed in Drop.
            let messenger = unsafe { loader.create_debug_utils_messenger(&info, None) }
                .ctx("vkCreateDebugUtilsMessengerEXT")?;
            instance.debug = Some((loader, messenger));
        }
        Ok(instance)
    }

    /// Every physical device, with what sheen needs from it.
    pub fn devices(&self) -> Result<Vec<(vk::PhysicalDevice, DeviceInfo, Option<u32>)>> {
        // SAFETY: enumeration on a live instance.
        let physical =
            unsafe { self.raw.enumerate_physical_devices() }.ctx("vkEnumeratePhysicalDevices")?;
        Ok(physical
            .into_iter()
            .map(|pd| {
                // SAFETY: pd came from this instance.
                let props = unsafe { self.raw.get_physical_device_properties(pd) };
                // SAFETY: as above.
                let families = unsafe { self.raw.get_physical_device_queue_family_properties(pd) };
                let queue = families
                    .iter()
                    .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
                    .map(|i| i as u32);
                let v = props.api_version;
                let info = DeviceInfo {
                    name: props
                        .device_name_as_c_str()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    kind: kind_name(props.device_type),
                    api_version: format!(
                        "{}.{}.{}",
                        vk::api_version_major(v),
                        vk::api_version_minor(v),
                        vk::api_version_patch(v)
                    ),
                    usable: queue.is_some() && v >= vk::API_VERSION_1_3,
                };
                (pd, info, queue)
            })
            .collect())
    }
}

/// Validation and performance messages of warning or error severity. The loader's own
/// (GENERAL) messages, such as a missing driver, are left out: they are not validation
/// findings, and the error that follows them says what to install.
fn messenger_info(log: &Arc<MessageLog>) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(debug::callback))
        .user_data(Arc::as_ptr(log) as *mut c_void)
}

fn kind_name(t: vk::PhysicalDeviceType) -> &'static str {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => "discrete",
        vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated",
        vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual",
        vk::PhysicalDeviceType::CPU => "cpu",
        _ => "other",
    }
}

fn rank(kind: &str) -> u32 {
    match kind {
        "discrete" => 0,
        "integrated" => 1,
        "virtual" => 2,
        "cpu" => 3,
        _ => 4,
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if let Some((loader, messenger)) = self.debug.take() {
            // SAFETY: the messenger was created from this instance and is destroyed once.
            unsafe { loader.destroy_debug_utils_messenger(messenger, None) };
        }
        // SAFETY: every child object holds an Arc to this instance, so none is left.
        unsafe { self.raw.destroy_instance(None) };
    }
}

/// The logical device, its one queue and the allocator.
///
/// Threads: the device is shared (`Arc`) by every object made from it and by every thread
/// that renders. What Vulkan requires to be externally synchronized here has one lock each:
/// the queue (`vkQueueSubmit`, [`Device::submit`]) and the allocator. Command pools are
/// never shared (see `commands`); the pipeline cache is internally synchronized.
pub(crate) struct Device {
    allocator: ManuallyDrop<Mutex<Allocator>>,
    pub raw: ash::Device,
    pub properties: vk::PhysicalDeviceProperties,
    pub info: DeviceInfo,
    /// The one queue; holding the lock is holding the right to submit.
    queue: Mutex<vk::Queue>,
    pub queue_family: u32,
    /// Whether vertices are written in place and single-sampled targets read in place
    /// (the resolved [`MemoryPath`]), rather than staged and copied.
    pub host_memory: bool,
    /// Failure points, armed by tests or `SHEEN_FAULT` ([`super::fault`]).
    pub faults: super::fault::Faults,
    /// Set when a call returned `VK_ERROR_DEVICE_LOST`: nothing more can run here, and a
    /// renderer opens a new device.
    lost: AtomicBool,
    /// Set when a frame that timed out was still running after a second wait, as its
    /// command buffer was let go: work may still run, so no object of this device is ever
    /// destroyed from then on (each `Drop` leaves its handle), nor the device itself.
    abandoned: AtomicBool,
    /// How long a fence wait may take, nanoseconds (`u64::MAX`: for ever).
    pub wait_ns: u64,
    /// The handles alive, by kind ([`super::LiveObjects`]).
    pub live: super::live::LiveCounters,
    /// The largest device-local memory heap, bytes (the host's memory for a CPU device):
    /// what one scene's targets must fit in.
    pub memory_bytes: u64,
    /// Whether the queue supports timestamp queries.
    pub timestamps: bool,
    /// Whether anisotropic filtering is enabled (the device has `samplerAnisotropy`).
    pub anisotropy: bool,
    /// Whether shaders hide uniform values from the driver's branch inlining
    /// (`super::quirks::hides_uniform_branches`).
    pub opaque_uniforms: bool,
    physical: vk::PhysicalDevice,
    // Declared last: the instance must outlive the device.
    pub instance: Arc<Instance>,
}

impl Device {
    pub fn new(options: &ContextOptions) -> Result<Arc<Self>> {
        let faults = super::fault::Faults::from_env()?;
        let instance = Arc::new(Instance::new(options.validate)?);
        let devices = instance.devices()?;
        let wanted = options
            .device
            .clone()
            .or_else(|| std::env::var("SHEEN_DEVICE").ok().filter(|s| !s.is_empty()));
        let chosen = match &wanted {
            Some(name) => {
                let lower = name.to_lowercase();
                devices
                    .iter()
                    .find(|(_, i, _)| i.name.to_lowercase().contains(&lower))
                    .ok_or_else(|| {
                        let names: Vec<&str> =
                            devices.iter().map(|(_, i, _)| i.name.as_str()).collect();
                        Error::NoDevice(format!(
                            "no Vulkan device name contains {name:?}; the loader sees: {}",
                            if names.is_empty() {
                                "none".to_string()
                            } else {
                                names.join(", ")
                            }
                        ))
                    })?
            }
            None => devices
                .iter()
                .filter(|(_, i, _)| i.usable)
                .min_by_key(|(_, i, _)| rank(i.kind))
                .ok_or_else(|| Error::NoDevice(no_device_message(&devices)))?,
        };
        let (physical, info, queue_family) = (chosen.0, chosen.1.clone(), chosen.2);
        let queue_family = match (info.usable, queue_family) {
            (true, Some(q)) => q,
            _ => {
                return Err(Error::MissingFeature(format!(
                    "{} supports Vulkan {} and sheen needs Vulkan 1.3 with a graphics queue",
                    info.name, info.api_version
                )))
            }
        };
        // SAFETY: physical came from this instance.
        let properties = unsafe { instance.raw.get_physical_device_properties(physical) };
        // Which driver it is, for what sheen does differently on one (`super::quirks`).
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut properties2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
        // SAFETY: as above; the chain points at a local that outlives the call (Vulkan 1.2
        // core, and the device has 1.3).
        unsafe {
            instance
                .raw
                .get_physical_device_properties2(physical, &mut properties2)
        };
        let opaque_uniforms = super::quirks::hides_uniform_branches(driver.driver_id);
        // SAFETY: as above.
        let families = unsafe {
            instance
                .raw
                .get_physical_device_queue_family_properties(physical)
        };
        let timestamps = families[queue_family as usize].timestamp_valid_bits > 0
            && properties.limits.timestamp_period > 0.0;
        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        // Demotion to a helper invocation is what glslang makes of a map's cut-out
        // (`discard` in texture.glsl) for Vulkan 1.3; the feature is required there.
        let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true)
            .shader_demote_to_helper_invocation(true);
        // Anisotropic filtering, where the device has it (`texture_anisotropy`).
        // SAFETY: physical is a valid handle of this instance; a plain query.
        let supported = unsafe { instance.raw.get_physical_device_features(physical) };
        let anisotropy = supported.sampler_anisotropy == vk::TRUE;
        let features = vk::PhysicalDeviceFeatures::default().sampler_anisotropy(anisotropy);
        let info_create = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_features(&features)
            .push_next(&mut features13);
        // SAFETY: every pointer in the create info refers to locals that outlive the call.
        let raw = unsafe { instance.raw.create_device(physical, &info_create, None) }
            .ctx("vkCreateDevice")?;
        // SAFETY: the family and index were requested at device creation.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing was created from the device yet.
                unsafe { raw.destroy_device(None) };
                return Err(super::error::allocation("the allocator", e));
            }
        };
        // SAFETY: a query of the physical device the device was made from.
        let memory = unsafe { instance.raw.get_physical_device_memory_properties(physical) };
        let heap = memory.memory_heaps[..memory.memory_heap_count as usize]
            .iter()
            .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|h| h.size)
            .max()
            .unwrap_or(0);
        // A CPU device's memory is the host's: lavapipe reports a 2 GiB heap whatever the
        // machine has, and allocates beyond it from the process's heap.
        let memory_bytes = if properties.device_type == vk::PhysicalDeviceType::CPU {
            heap.max(super::host::physical_memory_bytes().unwrap_or(0))
        } else {
            heap
        };
        let host_memory = match options.memory {
            MemoryPath::Auto => properties.device_type == vk::PhysicalDeviceType::CPU,
            MemoryPath::Staged => false,
            MemoryPath::Host => true,
        };
        Ok(Arc::new(Device {
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            raw,
            properties,
            info,
            queue: Mutex::new(queue),
            queue_family,
            host_memory,
            faults,
            lost: AtomicBool::new(false),
            abandoned: AtomicBool::new(false),
            wait_ns: match options.gpu_timeout.unwrap_or(DEFAULT_GPU_TIMEOUT) {
                t if t.is_zero() => u64::MAX,
                t => u64::try_from(t.as_nanos()).unwrap_or(u64::MAX),
            },
            live: Default::default(),
            memory_bytes,
            timestamps,
            anisotropy,
            opaque_uniforms,
            physical,
            instance,
        }))
    }

    /// Submits one command buffer, signalling `fence`, under the queue's lock.
    pub fn submit(&self, cb: vk::CommandBuffer, fence: vk::Fence) -> Result<()> {
        let cbs = [cb];
        let submit = [vk::SubmitInfo::default().command_buffers(&cbs)];
        // A panic while the lock was held cannot leave the queue handle inconsistent.
        let queue = self.queue.lock().unwrap_or_else(|p| p.into_inner());
        // SAFETY: the queue is externally synchronized by the lock held here; the caller
        // passes an executable command buffer and an unsignalled fence of this device.
        unsafe { self.raw.queue_submit(*queue, &submit, fence) }.ctx("vkQueueSubmit")
    }

    /// A failure point ([`super::fault`]): `Ok` unless armed.
    #[inline(always)]
    pub fn fault(&self, step: &'static str) -> Result<()> {
        // An injected timeout says this device's timeout, as a real one does.
        self.faults.check(step).map_err(|e| match e {
            Error::GpuTimeout { call, .. } => Error::GpuTimeout {
                call,
                seconds: self.wait_seconds(),
            },
            e => e,
        })
    }

    /// Marks the device lost: a renderer using it opens another.
    pub fn mark_lost(&self) {
        self.lost.store(true, Ordering::SeqCst);
    }

    /// Marks the device hung: lost, and none of its objects are destroyed from now on.
    pub fn abandon(&self) {
        self.abandoned.store(true, Ordering::SeqCst);
        self.mark_lost();
    }

    /// Whether the device was lost or hung.
    pub fn is_lost(&self) -> bool {
        self.lost.load(Ordering::SeqCst)
    }

    /// Whether the device hung: every `Drop` of its objects leaves the handle alone.
    pub fn abandoned(&self) -> bool {
        self.abandoned.load(Ordering::Relaxed)
    }

    /// The timeout of a wait, seconds, for its error.
    pub fn wait_seconds(&self) -> f64 {
        self.wait_ns as f64 / 1e9
    }

    /// Whether single-sampled colour targets of `format` should be rendered straight into
    /// host-visible linear memory and read in place, skipping the copy into a readback buffer.
    /// By default only on a CPU device (lavapipe, SwiftShader): there "device" memory is host
    /// memory and the copy is pure overhead (about 0.45 ms of a 2.6 ms 512x512 frame here),
    /// while a GPU renders far slower into linear host memory than into its own optimal
    /// tiling. `MemoryPath` overrides the choice either way.
    pub fn renders_into_host_memory(&self, format: vk::Format, usage: vk::ImageUsageFlags) -> bool {
        if !self.host_memory {
            return false;
        }
        // SAFETY: physical is this device's physical device; the query has no side effects.
        let supported = unsafe {
            self.instance
                .raw
                .get_physical_device_image_format_properties(
                    self.physical,
                    format,
                    vk::ImageType::TYPE_2D,
                    vk::ImageTiling::LINEAR,
                    usage,
                    vk::ImageCreateFlags::empty(),
                )
        };
        supported.is_ok_and(|p| p.sample_counts.contains(vk::SampleCountFlags::TYPE_1))
    }

    /// What optimally tiled images of `format` support on this device.
    pub fn optimal_features(&self, format: vk::Format) -> vk::FormatFeatureFlags {
        // SAFETY: physical is this device's physical device; the query has no side effects.
        let p = unsafe {
            self.instance
                .raw
                .get_physical_device_format_properties(self.physical, format)
        };
        p.optimal_tiling_features
    }

    /// The allocator, even if a panic poisoned its lock (its state stays consistent: every
    /// call into it completes or fails as a whole).
    pub fn allocator(&self) -> std::sync::MutexGuard<'_, Allocator> {
        match self.allocator.lock() {
            Ok(a) => a,
            Err(poisoned) => poisoned.into_inner(),
        }
    }

    /// Validation messages since the last call.
    pub fn take_messages(&self) -> Vec<String> {
        self.instance.log.take()
    }

    /// Sample counts usable for both colour and depth targets.
    pub fn sample_counts(&self) -> vk::SampleCountFlags {
        let l = &self.properties.limits;
        l.framebuffer_color_sample_counts & l.framebuffer_depth_sample_counts
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        if self.abandoned() {
            // Work may still run on it: leave the device, its memory and its instance.
            std::mem::forget(self.instance.clone());
            return;
        }
        // SAFETY: waiting for idle on a live device; an error (device lost) changes nothing
        // about what must be freed next.
        let _ = unsafe { self.raw.device_wait_idle() };
        // SAFETY: every buffer and image holds an Arc<Device> and has freed its allocation,
        // so the allocator is dropped (freeing its memory blocks) exactly once, before the
        // device it allocates from.
        unsafe { ManuallyDrop::drop(&mut self.allocator) };
        // SAFETY: no child object of the device is left (each holds an Arc<Device>).
        unsafe { self.raw.destroy_device(None) };
    }
}

fn no_device_message(devices: &[(vk::PhysicalDevice, DeviceInfo, Option<u32>)]) -> String {
    if devices.is_empty() {
        "no Vulkan device found: install mesa-vulkan-drivers (lavapipe) or your GPU's Vulkan driver"
            .into()
    } else {
        let list: Vec<String> = devices
            .iter()
            .map(|(_, i, _)| format!("{} (Vulkan {})", i.name, i.api_version))
            .collect();
        format!(
            "no device supports Vulkan 1.3 with a graphics queue; found: {}",
            list.join(", ")
        )
    }
}

/// Lists the devices the loader sees, without creating a logical device.
pub fn list_devices() -> Result<Vec<DeviceInfo>> {
    let instance = Instance::new(false)?;
    Ok(instance.devices()?.into_iter().map(|(_, i, _)| i).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The validation hook must catch a real mistake, or "validation silent" means nothing.
    #[test]
    fn validation_messages_are_caught() {
        let device = Device::new(&ContextOptions { validate: true, ..Default::default() }).expect("a Vulkan device with validation (install mesa-vulkan-drivers and vulkan-validationlayers)");
        assert!(
            device.take_messages().is_empty(),
            "clean set-up must be silent"
        );
        // A zero-sized buffer violates VUID-VkBufferCreateInfo-size-00912.
        let info = vk::BufferCreateInfo::default()
            .size(0)
            .usage(vk::BufferUsageFlags::VERTEX_BUFFER);
        // SAFETY: deliberately invalid create info; the handle, if any, is destroyed below.
        if let Ok(b) = unsafe { device.raw.create_buffer(&info, None) } {
            // SAFETY: b was created above and is not in use.
            unsafe { device.raw.destroy_buffer(b, None) };
        }
        let messages = device.take_messages();
        assert!(messages.iter().any(|m| m.contains("size")), "{messages:?}");
    }
}
