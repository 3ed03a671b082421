//! Choosing a physical device: what dermis needs of one, and why each is rejected.

use std::ffi::{c_char, CStr};

use ash::vk;

use super::required_device_extensions;
use crate::error::{Error, Result, VkResultExt};

/// A device that was considered, and why it was rejected (empty when accepted).
#[derive(Clone, Debug)]
pub struct DeviceCandidate {
    /// Index in `vkEnumeratePhysicalDevices` order.
    pub index: usize,
    /// The device's name.
    pub name: String,
    /// Its type.
    pub kind: vk::PhysicalDeviceType,
    /// Why it cannot be used; empty if it can.
    pub rejected: Vec<String>,
}

pub(super) fn cstr_name(raw: &[c_char]) -> String {
    // SAFETY: Vulkan fills these fixed arrays with NUL-terminated strings.
    unsafe { CStr::from_ptr(raw.as_ptr()) }.to_string_lossy().into_owned()
}

/// Checks one physical device against dermis's needs.
///
/// # Safety
/// `pd` must be a physical device enumerated from `instance`.
pub(super) unsafe fn check_device(
    instance: &ash::Instance,
    index: usize,
    pd: vk::PhysicalDevice,
    extra_extensions: &[&CStr],
) -> (DeviceCandidate, Option<u32>) {
    // SAFETY: `pd` was enumerated from `instance` (this function's contract).
    let props = unsafe { instance.get_physical_device_properties(pd) };
    let mut c =
        DeviceCandidate { index, name: cstr_name(&props.device_name), kind: props.device_type, rejected: vec![] };
    if props.api_version < vk::API_VERSION_1_3 {
        c.rejected.push(format!(
            "Vulkan {}.{} < 1.3",
            vk::api_version_major(props.api_version),
            vk::api_version_minor(props.api_version)
        ));
    }
    // SAFETY: as above.
    let exts = unsafe { instance.enumerate_device_extension_properties(pd) }.unwrap_or_default();
    for need in required_device_extensions().iter().chain(extra_extensions) {
        if !exts.iter().any(|e| e.extension_name_as_c_str().ok() == Some(*need)) {
            c.rejected.push(format!("missing {}", need.to_string_lossy()));
        }
    }
    if props.api_version >= vk::API_VERSION_1_3 {
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
        // SAFETY: as above; `f2` chains only structs this 1.3 device knows.
        unsafe { instance.get_physical_device_features2(pd, &mut f2) };
        if f13.dynamic_rendering == 0 {
            c.rejected.push("no dynamicRendering".into());
        }
        if f13.synchronization2 == 0 {
            c.rejected.push("no synchronization2".into());
        }
    }
    // SAFETY: as above.
    let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
    let family = families
        .iter()
        .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS) && f.timestamp_valid_bits > 0)
        .map(|i| i as u32);
    if family.is_none() {
        c.rejected.push("no graphics queue with timestamps".into());
    }
    (c, family)
}

pub(super) fn type_score(kind: vk::PhysicalDeviceType) -> u32 {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => 4,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 3,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 1,
        _ => 0,
    }
}

/// Lists every physical device and why it qualifies or not.
///
/// # Safety
/// `instance` must be a valid instance.
pub(super) unsafe fn candidates(
    instance: &ash::Instance,
    extra_extensions: &[&CStr],
) -> Result<Vec<(DeviceCandidate, vk::PhysicalDevice, Option<u32>)>> {
    // SAFETY: `instance` is valid (this function's contract).
    let pds = unsafe { instance.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    Ok(pds
        .into_iter()
        .enumerate()
        .map(|(i, pd)| {
            // SAFETY: `pd` was just enumerated from `instance`.
            let (c, f) = unsafe { check_device(instance, i, pd, extra_extensions) };
            (c, pd, f)
        })
        .collect())
}

/// Enumerates devices for `dermis info`: every device with its rejection reasons.
pub fn list_devices() -> Result<Vec<DeviceCandidate>> {
    // SAFETY: loads the system's Vulkan loader; its functions are used only through ash.
    let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::Loader(e.to_string()))?;
    let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_3);
    let info = vk::InstanceCreateInfo::default().application_info(&app);
    // SAFETY: a plain instance, destroyed below.
    let instance = unsafe { entry.create_instance(&info, None) }.vk("vkCreateInstance")?;
    // SAFETY: `instance` was just created.
    let r = unsafe { candidates(&instance, &[]) }.map(|v| v.into_iter().map(|(c, _, _)| c).collect());
    // SAFETY: nothing made from it outlives this function.
    unsafe { instance.destroy_instance(None) };
    r
}
