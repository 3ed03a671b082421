//! The Vulkan context: instance, device, queue, allocator and the validation gate.
//!
//! # Ownership
//! A [`Context`] either *owns* its instance and device ([`Context::new`]) or *borrows* a
//! host's ([`Context::from_raw`]). It destroys exactly what it created: its own command
//! pool, its debug messenger and, when it owns them, the device and instance. Every
//! resource dermis creates holds a clone of the `Context`, so the device outlives all of
//! them; the last clone dropped tears the context down.

use std::collections::BTreeMap;
use std::ffi::{c_char, CStr, CString};
use std::sync::atomic::AtomicU64;
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

mod adapter;
mod memory;
mod submit;

use adapter::{candidates, check_device, cstr_name, type_score};
pub use adapter::{list_devices, DeviceCandidate};
pub(crate) use submit::OneShot;
#[cfg(feature = "fault-injection")]
mod faults;

use super::debug::{messenger_callback, validation_requested, ValidationLog};
use crate::error::{Error, Result, VkResultExt};

/// Device extensions dermis needs. A host that creates its own device must enable these.
pub fn required_device_extensions() -> &'static [&'static CStr] {
    &[ash::khr::push_descriptor::NAME]
}

/// Vulkan 1.3 features dermis needs: dynamic rendering and synchronization2.
pub fn required_features_13() -> vk::PhysicalDeviceVulkan13Features<'static> {
    vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(true).synchronization2(true)
}

/// How to create an owned context.
#[derive(Clone, Debug)]
pub struct ContextDesc {
    /// Enable `VK_LAYER_KHRONOS_validation` with synchronization validation.
    /// Defaults to the `DERMIS_VALIDATION` environment variable.
    pub validation: bool,
    /// Pick the device whose index or name contains this string.
    /// Defaults to the `DERMIS_DEVICE` environment variable.
    pub device: Option<String>,
    /// Instance extensions to enable besides debug utils (a window system's surface
    /// extensions, for presenting). Instance creation fails if one is missing.
    pub instance_extensions: Vec<&'static CStr>,
    /// Enable `VK_KHR_swapchain` and choose only devices that have it (for a window).
    pub present: bool,
}

impl Default for ContextDesc {
    fn default() -> Self {
        Self {
            validation: validation_requested(),
            device: std::env::var("DERMIS_DEVICE").ok(),
            instance_extensions: vec![],
            present: false,
        }
    }
}

/// `VK_KHR_swapchain`, added to the device extensions when [`ContextDesc::present`] is set.
const PRESENT_EXTENSIONS: &[&CStr] = &[ash::khr::swapchain::NAME];

/// A host's Vulkan objects, for [`Context::from_raw`].
pub struct HostHandles {
    /// The loader entry the host used.
    pub entry: ash::Entry,
    /// The host's instance.
    pub instance: ash::Instance,
    /// The physical device behind `device`.
    pub physical_device: vk::PhysicalDevice,
    /// The host's device, created with [`required_device_extensions`] and [`required_features_13`].
    pub device: ash::Device,
    /// A queue family with graphics support.
    pub queue_family: u32,
    /// The queue dermis may use for its own one-shot uploads.
    pub queue: vk::Queue,
    /// The host's allocator; `None` makes dermis create its own on the host's device.
    pub allocator: Option<Arc<Mutex<Allocator>>>,
}

// One per context: the owned allocator's size does not matter, boxing it would only add a hop.
#[allow(clippy::large_enum_variant)]
enum AllocatorSlot {
    Owned(Mutex<Option<Allocator>>),
    Host(Arc<Mutex<Allocator>>),
}

pub(crate) struct Shared {
    /// Kept alive for the loader's lifetime; surfaces are created through it.
    #[cfg_attr(not(feature = "present"), allow(dead_code))]
    pub(crate) entry: ash::Entry,
    pub(crate) instance: ash::Instance,
    pub(crate) physical: vk::PhysicalDevice,
    pub(crate) device: ash::Device,
    pub(crate) queue: vk::Queue,
    /// Serialises one-shot submits on `queue`.
    queue_lock: Mutex<()>,
    pub(crate) queue_family: u32,
    pub(crate) push_descriptor: ash::khr::push_descriptor::Device,
    debug_instance: Option<ash::ext::debug_utils::Instance>,
    pub(crate) debug_device: Option<ash::ext::debug_utils::Device>,
    messenger: vk::DebugUtilsMessengerEXT,
    log: Arc<ValidationLog>,
    allocator: AllocatorSlot,
    /// Every live allocation: its name and the bytes it asked for.
    live: Mutex<BTreeMap<u64, (String, u64)>>,
    next_id: AtomicU64,
    #[cfg(feature = "fault-injection")]
    pub(crate) faults: faults::Faults,
    pub(crate) one_shot: Mutex<OneShot>,
    pub(crate) properties: vk::PhysicalDeviceProperties,
    owns_device: bool,
    owns_instance: bool,
    validation: bool,
}

/// A cheap, clonable handle on the Vulkan context. See the module docs for ownership.
#[derive(Clone)]
pub struct Context(pub(crate) Arc<Shared>);

impl Context {
    /// Creates a headless instance and device of dermis's own.
    ///
    /// Device choice: a device named by `desc.device` (index or part of the name), else the
    /// best qualifying one, discrete GPUs first. Rejections are logged and, when nothing
    /// qualifies, returned in the error.
    pub fn new(desc: &ContextDesc) -> Result<Self> {
        // SAFETY: loading the system loader; its functions are used only through ash.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::Loader(e.to_string()))?;
        let layers_avail =
            // SAFETY: the entry is loaded; enumeration has no other precondition.
            unsafe { entry.enumerate_instance_layer_properties() }.vk("vkEnumerateInstanceLayerProperties")?;
        // SAFETY: as above.
        let inst_exts = unsafe { entry.enumerate_instance_extension_properties(None) }
            .vk("vkEnumerateInstanceExtensionProperties")?;
        let has_ext = |n: &CStr| inst_exts.iter().any(|e| e.extension_name_as_c_str().ok() == Some(n));
        let validation_layer = c"VK_LAYER_KHRONOS_validation";
        if desc.validation && !layers_avail.iter().any(|l| l.layer_name_as_c_str().ok() == Some(validation_layer)) {
            return Err(Error::Unsupported(
                "VK_LAYER_KHRONOS_validation (install Debian's vulkan-validationlayers)".into(),
            ));
        }
        let debug_utils = has_ext(ash::ext::debug_utils::NAME);
        let mut ext_names: Vec<*const c_char> = vec![];
        if debug_utils {
            ext_names.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        for e in &desc.instance_extensions {
            if !has_ext(e) {
                return Err(Error::Unsupported(format!("instance extension {}", e.to_string_lossy())));
            }
            ext_names.push(e.as_ptr());
        }
        let layer_names: Vec<*const c_char> = if desc.validation { vec![validation_layer.as_ptr()] } else { vec![] };
        let app_name = CString::new("dermis").unwrap();
        let app = vk::ApplicationInfo::default()
            .application_name(&app_name)
            .engine_name(&app_name)
            .api_version(vk::API_VERSION_1_3);
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let log = Arc::new(ValidationLog::default());
        let mut early_messenger = messenger_info(&log);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_extension_names(&ext_names)
            .enabled_layer_names(&layer_names);
        if desc.validation {
            info = info.push_next(&mut features);
        }
        if debug_utils {
            // Catches messages from vkCreateInstance/vkDestroyInstance themselves.
            info = info.push_next(&mut early_messenger);
        }
        // SAFETY: every pointer in `info` refers to locals alive for the call.
        let instance = unsafe { entry.create_instance(&info, None) }.vk("vkCreateInstance")?;
        let (debug_instance, messenger) = if debug_utils {
            let di = ash::ext::debug_utils::Instance::new(&entry, &instance);
            // SAFETY: the instance was just created with debug utils enabled; the log outlives the
            // messenger (destroyed first in `Drop`).
            let m = unsafe { di.create_debug_utils_messenger(&messenger_info(&log), None) };
            match m {
                Ok(m) => (Some(di), m),
                Err(e) => {
                    // SAFETY: nothing was created from the instance yet.
                    unsafe { instance.destroy_instance(None) };
                    return Err(Error::from_vk("vkCreateDebugUtilsMessengerEXT", e));
                }
            }
        } else {
            (None, vk::DebugUtilsMessengerEXT::null())
        };
        // SAFETY: called only on failure paths, before anything else made from the instance exists.
        let destroy_instance = |instance: &ash::Instance| unsafe {
            if let Some(di) = &debug_instance {
                di.destroy_debug_utils_messenger(messenger, None);
            }
            instance.destroy_instance(None);
        };

        let extra: &[&CStr] = if desc.present { PRESENT_EXTENSIONS } else { &[] };
        // SAFETY: `instance` is valid (created above).
        let picked = unsafe { pick_device(&instance, desc.device.as_deref(), extra) };
        let (physical, family) = match picked {
            Ok(p) => p,
            Err(e) => {
                destroy_instance(&instance);
                return Err(e);
            }
        };
        let priorities = [1.0f32];
        let queue_info =
            [vk::DeviceQueueCreateInfo::default().queue_family_index(family).queue_priorities(&priorities)];
        let dev_exts: Vec<*const c_char> =
            required_device_extensions().iter().chain(extra).map(|e| e.as_ptr()).collect();
        let mut f13 = required_features_13();
        let dev_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&dev_exts)
            .push_next(&mut f13);
        // SAFETY: `physical` came from this instance and supports the extensions and features asked
        // for (`check_device`).
        let device = match unsafe { instance.create_device(physical, &dev_info, None) } {
            Ok(d) => d,
            Err(e) => {
                destroy_instance(&instance);
                return Err(Error::from_vk("vkCreateDevice", e));
            }
        };
        // SAFETY: family `family` was requested with one queue in `dev_info`.
        let queue = unsafe { device.get_device_queue(family, 0) };
        let allocator = match Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        }) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing was created from the device yet.
                unsafe { device.destroy_device(None) };
                destroy_instance(&instance);
                return Err(Error::Alloc { name: "allocator".into(), source: e });
            }
        };
        // SAFETY: all handles were just created from each other.
        unsafe {
            Self::assemble(
                entry,
                instance,
                physical,
                device,
                family,
                queue,
                AllocatorSlot::Owned(Mutex::new(Some(allocator))),
                debug_instance,
                messenger,
                log,
                true,
                desc.validation,
            )
        }
    }

    /// Wraps a host application's instance and device. dermis never destroys them; it
    /// destroys only the objects it creates itself (its command pool and resources, and
    /// its own allocator when `host.allocator` is `None`).
    ///
    /// Validation messages are recorded only if the host enabled `VK_EXT_debug_utils`;
    /// dermis then installs a messenger of its own on the host's instance (with
    /// `enable_debug_utils_messenger`; without the extension, it installs none and says so in
    /// the log).
    ///
    /// # Safety
    /// - All handles in `host` must be valid and belong together: `device` created from
    ///   `physical_device` of `instance`, with [`required_device_extensions`] and
    ///   [`required_features_13`] enabled, and `queue` from `queue_family` of `device`.
    /// - They must stay valid until the returned context and every object made from it are
    ///   dropped.
    /// - The host must not use `queue` from another thread while dermis submits on it
    ///   (dermis only submits in its one-shot upload/readback helpers).
    pub unsafe fn from_raw(host: HostHandles, enable_debug_utils_messenger: bool) -> Result<Self> {
        let HostHandles { entry, instance, physical_device, device, queue_family, queue, allocator } = host;
        // SAFETY: the caller guarantees `physical_device` belongs to `instance` (this function's
        // contract).
        let (missing, _) = unsafe { check_device(&instance, 0, physical_device, &[]) };
        if !missing.rejected.is_empty() {
            return Err(Error::Unsupported(missing.rejected.join(", ")));
        }
        let log = Arc::new(ValidationLog::default());
        // The messenger needs VK_EXT_debug_utils on the host's instance; where the host did not
        // enable it (a release build of a wgpu or Bevy app), there is nothing to install, and
        // loading the entry point would fail.
        // SAFETY: the instance is valid (contract); the name is a NUL-terminated literal.
        let has_debug_utils = unsafe {
            entry.get_instance_proc_addr(instance.handle(), c"vkCreateDebugUtilsMessengerEXT".as_ptr()).is_some()
        };
        if enable_debug_utils_messenger && !has_debug_utils {
            log::info!("the host's instance has no VK_EXT_debug_utils: dermis installs no validation messenger");
        }
        let (debug_instance, messenger) = if enable_debug_utils_messenger && has_debug_utils {
            let di = ash::ext::debug_utils::Instance::new(&entry, &instance);
            // SAFETY: the host's instance is valid (contract); the log outlives the messenger,
            // which `Drop` destroys first.
            let m = unsafe { di.create_debug_utils_messenger(&messenger_info(&log), None) }
                .vk("vkCreateDebugUtilsMessengerEXT")?;
            (Some(di), m)
        } else {
            (None, vk::DebugUtilsMessengerEXT::null())
        };
        let slot = match allocator {
            Some(a) => AllocatorSlot::Host(a),
            None => AllocatorSlot::Owned(Mutex::new(Some(
                Allocator::new(&AllocatorCreateDesc {
                    instance: instance.clone(),
                    device: device.clone(),
                    physical_device,
                    debug_settings: Default::default(),
                    buffer_device_address: false,
                    allocation_sizes: Default::default(),
                })
                .map_err(|e| Error::Alloc { name: "allocator".into(), source: e })?,
            ))),
        };
        // SAFETY: the handles are valid and belong together (this function's contract, passed on).
        unsafe {
            Self::assemble(
                entry,
                instance,
                physical_device,
                device,
                queue_family,
                queue,
                slot,
                debug_instance,
                messenger,
                log,
                false,
                enable_debug_utils_messenger,
            )
        }
    }

    /// # Safety
    /// The handles must be valid and belong together; see [`Context::from_raw`].
    #[allow(clippy::too_many_arguments)]
    unsafe fn assemble(
        entry: ash::Entry,
        instance: ash::Instance,
        physical: vk::PhysicalDevice,
        device: ash::Device,
        queue_family: u32,
        queue: vk::Queue,
        allocator: AllocatorSlot,
        debug_instance: Option<ash::ext::debug_utils::Instance>,
        messenger: vk::DebugUtilsMessengerEXT,
        log: Arc<ValidationLog>,
        owns: bool,
        validation: bool,
    ) -> Result<Self> {
        // SAFETY: `physical` belongs to `instance` (the caller's contract).
        let properties = unsafe { instance.get_physical_device_properties(physical) };
        let push_descriptor = ash::khr::push_descriptor::Device::new(&instance, &device);
        let debug_device = debug_instance.as_ref().map(|_| ash::ext::debug_utils::Device::new(&instance, &device));
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT | vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: the device is valid and `queue_family` one of its families (the caller's
        // contract).
        let pool = unsafe { device.create_command_pool(&pool_info, None) }.vk("vkCreateCommandPool")?;
        let ctx = Context(Arc::new(Shared {
            entry,
            instance,
            physical,
            device,
            queue,
            queue_lock: Mutex::new(()),
            queue_family,
            push_descriptor,
            debug_instance,
            debug_device,
            messenger,
            log,
            allocator,
            live: Mutex::new(BTreeMap::new()),
            next_id: AtomicU64::new(1),
            #[cfg(feature = "fault-injection")]
            faults: faults::Faults::from_env(),
            one_shot: Mutex::new(OneShot { pool, cb: vk::CommandBuffer::null(), fence: vk::Fence::null() }),
            properties,
            owns_device: owns,
            owns_instance: owns,
            validation,
        }));
        ctx.name(pool, "dermis.one_shot_pool");
        Ok(ctx)
    }

    /// The raw device, for code inside `src/gpu`.
    pub(crate) fn device(&self) -> &ash::Device {
        &self.0.device
    }

    /// The device's name.
    pub fn device_name(&self) -> String {
        cstr_name(&self.0.properties.device_name)
    }

    /// Physical-device properties (limits, driver version, timestamp period).
    pub fn properties(&self) -> &vk::PhysicalDeviceProperties {
        &self.0.properties
    }

    /// The queue family dermis records for.
    pub fn queue_family(&self) -> u32 {
        self.0.queue_family
    }

    /// The driver's name and info string (VkPhysicalDeviceDriverProperties).
    pub fn driver_info(&self) -> (String, String) {
        let driver = self.driver_properties();
        (cstr_name(&driver.driver_name), cstr_name(&driver.driver_info))
    }

    /// The device's `VkPhysicalDeviceDriverProperties` (its `pNext` left null).
    fn driver_properties(&self) -> vk::PhysicalDeviceDriverProperties<'static> {
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut p2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
        // SAFETY: valid physical device; the chain lives on the stack for the call.
        unsafe { self.0.instance.get_physical_device_properties2(self.0.physical, &mut p2) };
        // The values copied into a fresh struct, which borrows nothing of `p2`'s chain.
        vk::PhysicalDeviceDriverProperties {
            driver_id: driver.driver_id,
            driver_name: driver.driver_name,
            driver_info: driver.driver_info,
            conformance_version: driver.conformance_version,
            ..Default::default()
        }
    }

    /// Whether the driver honours `invariant gl_Position` as glslang writes it (a decoration
    /// on a member of the `gl_PerVertex` block). Mesa's SPIR-V front end before 24 drops it
    /// with a warning ("Decoration not allowed on struct members: SpvDecorationInvariant",
    /// seen on lavapipe 22.3.6); those drivers get the plain module, whose position they
    /// compute as the invariant one would be (tests/root/final_pass.rs compares the images).
    pub fn honours_invariant_position(&self) -> bool {
        invariant_position_honoured(self.driver_properties().driver_id, self.0.properties.driver_version)
    }

    /// True when the validation layer is on.
    pub fn validation_enabled(&self) -> bool {
        self.0.validation
    }

    /// The log the messenger writes to. Keep a clone to read messages emitted while the
    /// context itself is destroyed (the object tracker reports leaks at `vkDestroyDevice`).
    pub fn validation_log(&self) -> Arc<ValidationLog> {
        self.0.log.clone()
    }

    /// Names a Vulkan object through debug utils (no-op when debug utils is off).
    pub fn name<H: vk::Handle>(&self, handle: H, name: &str) {
        if let Some(dd) = &self.0.debug_device {
            let Ok(name) = CString::new(name) else { return };
            let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&name);
            // SAFETY: `handle` is a live object of this device; naming is advisory.
            let _ = unsafe { dd.set_debug_utils_object_name(&info) };
        }
    }
}

fn messenger_info(log: &Arc<ValidationLog>) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(messenger_callback))
        .user_data(Arc::as_ptr(log) as *mut std::ffi::c_void)
}

/// # Safety
/// `instance` must be a valid instance.
unsafe fn pick_device(
    instance: &ash::Instance,
    forced: Option<&str>,
    extra_extensions: &[&CStr],
) -> Result<(vk::PhysicalDevice, u32)> {
    // SAFETY: `instance` is valid (this function's contract).
    let mut all = unsafe { candidates(instance, extra_extensions) }?;
    if let Some(f) = forced {
        for (c, _, _) in all.iter_mut() {
            let hit = f.parse::<usize>().map(|i| i == c.index).unwrap_or(false)
                || c.name.to_lowercase().contains(&f.to_lowercase());
            if !hit {
                c.rejected.push(format!("not the device DERMIS_DEVICE={f} names"));
            }
        }
    }
    for (c, _, _) in &all {
        if c.rejected.is_empty() {
            log::info!("device {} '{}' ({:?}) qualifies", c.index, c.name, c.kind);
        } else {
            log::info!("device {} '{}' rejected: {}", c.index, c.name, c.rejected.join(", "));
        }
    }
    let best = all
        .iter()
        .filter(|(c, _, f)| c.rejected.is_empty() && f.is_some())
        .max_by_key(|(c, _, _)| (type_score(c.kind), std::cmp::Reverse(c.index)));
    match best {
        Some((_, pd, Some(f))) => Ok((*pd, *f)),
        _ => Err(Error::NoDevice(if all.is_empty() {
            "no Vulkan devices (install Debian's mesa-vulkan-drivers for lavapipe)".into()
        } else {
            all.iter()
                .map(|(c, _, _)| format!("{} '{}': {}", c.index, c.name, c.rejected.join(", ")))
                .collect::<Vec<_>>()
                .join("; ")
        })),
    }
}

/// [`Context::honours_invariant_position`] for a driver and its `driverVersion` (Mesa's
/// drivers encode their Mesa release there, as `VK_MAKE_VERSION`).
pub(crate) fn invariant_position_honoured(driver: vk::DriverId, driver_version: u32) -> bool {
    const MESA: [vk::DriverId; 9] = [
        vk::DriverId::MESA_LLVMPIPE,
        vk::DriverId::MESA_RADV,
        vk::DriverId::INTEL_OPEN_SOURCE_MESA,
        vk::DriverId::MESA_TURNIP,
        vk::DriverId::MESA_V3DV,
        vk::DriverId::MESA_PANVK,
        vk::DriverId::MESA_VENUS,
        vk::DriverId::MESA_DOZEN,
        vk::DriverId::MESA_NVK,
    ];
    !(MESA.contains(&driver) && vk::api_version_major(driver_version) < 24)
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: this is the last reference; every dermis object holding a Context is gone.
        unsafe {
            let _ = self.device.device_wait_idle();
            let one_shot = self.one_shot.get_mut().unwrap_or_else(|e| e.into_inner());
            // Null handles are ignored; destroying the pool frees its command buffer.
            self.device.destroy_fence(one_shot.fence, None);
            self.device.destroy_command_pool(one_shot.pool, None);
        }
        let live = self.live.get_mut().unwrap_or_else(|e| e.into_inner());
        if !live.is_empty() {
            let names: Vec<_> = live.values().map(|(n, _)| n.clone()).collect();
            log::error!("dermis leaked {} GPU allocations: {}", names.len(), names.join(", "));
            self.log.push(format!("dermis leak: {} GPU allocations still live: {}", names.len(), names.join(", ")));
        }
        if let AllocatorSlot::Owned(m) = &mut self.allocator {
            let alloc = m.get_mut().unwrap_or_else(|e| e.into_inner()).take();
            if let Some(a) = alloc {
                let report = a.generate_report();
                if !report.allocations.is_empty() {
                    self.log.push(format!("gpu-allocator reports {} leaked allocations", report.allocations.len()));
                }
                drop(a);
            }
        }
        // SAFETY: every object dermis made from the device is gone (their wrappers hold a `Context`
        // clone, so this runs last); the device and instance are destroyed only if dermis created
        // them, and the messenger is the one it made.
        unsafe {
            if self.owns_device {
                self.device.destroy_device(None);
            }
            if let Some(di) = &self.debug_instance {
                di.destroy_debug_utils_messenger(self.messenger, None);
            }
            if self.owns_instance {
                self.instance.destroy_instance(None);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invariance_is_trusted_outside_old_mesa() {
        let mesa = |major: u32| vk::make_api_version(0, major, 0, 0);
        assert!(!invariant_position_honoured(vk::DriverId::MESA_LLVMPIPE, vk::make_api_version(0, 22, 3, 6)));
        assert!(!invariant_position_honoured(vk::DriverId::MESA_RADV, mesa(23)));
        assert!(invariant_position_honoured(vk::DriverId::MESA_RADV, mesa(24)));
        assert!(invariant_position_honoured(vk::DriverId::NVIDIA_PROPRIETARY, vk::make_api_version(0, 1, 0, 0)));
    }
}
