//! Print the Vulkan devices, the one dermis picks, its driver and the limits dermis uses.

use super::prelude::*;

/// Runs the command.
pub fn run() -> Result<()> {
    for d in dermis::gpu::list_devices()? {
        let status =
            if d.rejected.is_empty() { "usable".to_string() } else { format!("rejected: {}", d.rejected.join(", ")) };
        println!("device {}: {} ({:?}) {}", d.index, d.name, d.kind, status);
    }
    let ctx = Context::new(&ContextDesc::default())?;
    let p = ctx.properties();
    let (driver, info) = ctx.driver_info();
    println!("picked: {}", ctx.device_name());
    println!("driver: {driver} {info}");
    println!(
        "api: {}.{}.{}",
        dermis::gpu::vk::api_version_major(p.api_version),
        dermis::gpu::vk::api_version_minor(p.api_version),
        dermis::gpu::vk::api_version_patch(p.api_version)
    );
    let l = &p.limits;
    println!("maxImageDimension2D: {}", l.max_image_dimension2_d);
    println!("maxPushConstantsSize: {}", l.max_push_constants_size);
    println!("maxUniformBufferRange: {}", l.max_uniform_buffer_range);
    println!("maxColorAttachments: {}", l.max_color_attachments);
    println!("timestampPeriod: {} ns", l.timestamp_period);
    println!("validation: {}", if ctx.validation_enabled() { "on" } else { "off (DERMIS_VALIDATION=1 turns it on)" });
    Ok(())
}
