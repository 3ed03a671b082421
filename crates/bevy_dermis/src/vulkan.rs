//! Every raw Vulkan handle the plugin touches, and all its `unsafe`: the device hook, dermis's
//! context on Bevy's device, the view's images, and the raw command encoder.

use ash::vk;
use bevy::render::renderer::raw_vulkan_init::{AdditionalVulkanFeatures, RawVulkanInitSettings};
use bevy::render::renderer::RenderDevice;
use dermis::gpu::{Cmd, HostHandles, HostImage};
use dermis::Context;
use wgpu::hal::api::Vulkan;

/// Recorded in Bevy's `AdditionalVulkanFeatures` when the device was opened with what dermis
/// needs.
pub struct DermisDeviceReady;

/// Why the adapter cannot take dermis, or `None` when it can.
fn unsupported(adapter: &wgpu::hal::vulkan::Adapter) -> Option<String> {
    let caps = adapter.physical_device_capabilities();
    let api = caps.properties().api_version;
    if api < vk::API_VERSION_1_3 {
        return Some(format!(
            "the device is Vulkan {}.{} (dermis needs 1.3)",
            vk::api_version_major(api),
            vk::api_version_minor(api)
        ));
    }
    if let Some(ext) = dermis::required_device_extensions().iter().find(|e| !caps.supports_extension(e)) {
        return Some(format!("the device lacks {ext:?}"));
    }
    let mut dr = vk::PhysicalDeviceDynamicRenderingFeatures::default();
    let mut s2 = vk::PhysicalDeviceSynchronization2Features::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut dr).push_next(&mut s2);
    // SAFETY: the physical device is the adapter's, of the instance it came from; the query
    // only writes the chained structs, which outlive it.
    unsafe {
        adapter.shared_instance().raw_instance().get_physical_device_features2(adapter.raw_physical_device(), &mut f2)
    };
    if dr.dynamic_rendering == vk::FALSE || s2.synchronization2 == vk::FALSE {
        return Some("the device lacks dynamicRendering or synchronization2".into());
    }
    None
}

/// Registers the device-creation hook: Bevy's device is opened with dermis's extension
/// (`VK_KHR_push_descriptor`) and its two Vulkan 1.3 features, where the adapter has them,
/// and [`DermisDeviceReady`] says so. Where it has not, the device opens as Bevy's own and
/// the reason is logged.
pub fn register_device_hook(settings: &mut RawVulkanInitSettings) {
    // SAFETY: the callback adds only extensions and features the adapter reports (checked
    // by `unsupported` first) and removes nothing, which is the hook's contract. The feature
    // structs are leaked: the callback is 'static, and the create info it extends is read by
    // vkCreateDevice after the callback returns (two small structs per device opened).
    unsafe {
        settings.add_create_device_callback(|args, adapter, features| {
            if let Some(why) = unsupported(adapter) {
                log::warn!("bevy_dermis: {why}; skin will not be drawn");
                return;
            }
            for ext in dermis::required_device_extensions() {
                if !args.extensions.contains(ext) {
                    args.extensions.push(ext);
                }
            }
            // Per-feature structs, as wgpu chains its own (never VkPhysicalDeviceVulkan13Features,
            // which Vulkan forbids mixing with them).
            let dr = Box::leak(Box::new(vk::PhysicalDeviceDynamicRenderingFeatures::default().dynamic_rendering(true)));
            let s2 = Box::leak(Box::new(vk::PhysicalDeviceSynchronization2Features::default().synchronization2(true)));
            *args.create_info = args.create_info.push_next(dr).push_next(s2);
            features.insert::<DermisDeviceReady>();
        });
    }
}

/// Whether the device hook succeeded on this device.
pub fn device_ready(features: Option<&AdditionalVulkanFeatures>) -> bool {
    features.is_some_and(|f| f.has::<DermisDeviceReady>())
}

/// dermis's context on Bevy's device: its instance, device and queue, dermis's own allocator,
/// and (with validation) dermis's messenger on Bevy's instance.
pub fn context(device: &RenderDevice) -> Result<Context, String> {
    // SAFETY: the guard is dropped at the end of this block, before wgpu is used again.
    let handles = unsafe {
        let hal = device.wgpu_device().as_hal::<Vulkan>().ok_or("Bevy's device is not a Vulkan one")?;
        let si = hal.shared_instance();
        HostHandles {
            entry: si.entry().clone(),
            instance: si.raw_instance().clone(),
            physical_device: hal.raw_physical_device(),
            device: hal.raw_device().clone(),
            queue_family: hal.queue_family_index(),
            queue: hal.raw_queue(),
            allocator: None,
        }
    };
    // SAFETY: the handles are wgpu's, opened by the device hook with dermis's extension and
    // features (`device_ready` was checked by the caller); the plugin keeps a clone of
    // wgpu's device alive until the context and everything made from it are dropped
    // (`Live`'s field order); dermis submits on the queue only from the plugin's exclusive
    // render-world system, while no other system of the render world runs.
    unsafe { Context::from_raw(handles, true) }.map_err(|e| e.to_string())
}

/// A wgpu texture and view as a dermis [`HostImage`] of `format`.
pub fn host_image(texture: &wgpu::Texture, view: &wgpu::TextureView, format: vk::Format) -> Option<HostImage> {
    // One guard per statement: each holds wgpu's snatch lock until it drops.
    // SAFETY: the texture is alive (borrowed); only its raw handle is copied out.
    let image = unsafe { texture.as_hal::<Vulkan>().map(|t| t.raw_handle()) }?;
    // SAFETY: as above, for the view.
    let raw_view = unsafe { view.as_hal::<Vulkan>().map(|v| v.raw_handle()) }?;
    let size = texture.size();
    // SAFETY: Bevy's view target and depth are 2-D, one mip and one layer, of this format
    // and size, with RENDER_ATTACHMENT usage; `view` covers all of `texture`. They outlive the
    // command buffer: Bevy keeps a view's textures while frames that use them are in flight,
    // and the plugin records them only into this frame's command buffer.
    Some(unsafe {
        HostImage::from_raw(image, raw_view, format, vk::Extent2D { width: size.width, height: size.height })
    })
}

/// The Vulkan format of a wgpu texture format on this device.
pub fn vk_format(adapter: &wgpu::Adapter, format: wgpu::TextureFormat) -> Option<vk::Format> {
    // SAFETY: the guard is dropped at the end of the statement.
    unsafe { adapter.as_hal::<Vulkan>().map(|a| a.texture_format_as_raw(format)) }
}

/// Records `f` into a fresh command encoder of Bevy's device that only ever sees raw
/// commands (wgpu panics when one encoder mixes the two) and returns it with `f`'s result.
pub fn record_raw<R>(
    device: &RenderDevice,
    ctx: &Context,
    f: impl FnOnce(&Cmd<'_>) -> R,
) -> Option<(wgpu::CommandEncoder, R)> {
    let mut encoder =
        device.wgpu_device().create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("dermis") });
    // SAFETY: the closure gets wgpu's raw command buffer, in the recording state, and neither
    // ends nor submits it; no wgpu command is recorded into this encoder.
    let r = unsafe {
        encoder.as_hal_mut::<Vulkan, _, _>(|e| {
            let e = e?;
            // SAFETY: the buffer is recording, of the device the context wraps, from the
            // queue family dermis was given; every object recorded into it outlives its
            // submission (dermis's, through its frame slots; Bevy's, per `host_image`).
            let cmd = Cmd::from_raw(ctx, e.raw_handle());
            Some(f(&cmd))
        })
    }?;
    Some((encoder, r))
}
