//! A small "host engine" that embeds dermis (shared by `examples/embed/main.rs` and
//! `tests/embed.rs`). It is not dermis's own context: it creates its instance, device,
//! queue, allocator, images, command buffers and fences its own way, runs its own frame
//! loop with 2 frames in flight, draws its own background and floor into its colour and
//! depth target, and calls dermis to record the head into the same command buffer and
//! target. It then reads frames back as PNGs.
//!
//! Raw Vulkan lives here because this is the host's code, not dermis's.
#![allow(dead_code)]

use std::ffi::{c_void, CStr};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use ash::vk;
use dermis::gpu::{Access, Cmd, HostHandles};
use dermis::renderer::{HostFrame, HostTarget};
use dermis::{Context, FrameOptions, Renderer, Scene};
use glam::{Mat4, Vec3};
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc};
use gpu_allocator::MemoryLocation;

/// How to run the host.
pub struct Options {
    /// Frames to render.
    pub frames: usize,
    /// Write these frames (indices) as PNGs into `out_dir`.
    pub save: Vec<usize>,
    /// Where PNGs go.
    pub out_dir: Option<PathBuf>,
    /// Give dermis the host's allocator (else dermis makes its own on the host's device).
    pub share_allocator: bool,
    /// Validation layer with synchronization validation.
    pub validation: bool,
    /// Target size.
    pub size: (u32, u32),
    /// Early-Z culling of the blur.
    pub culling: bool,
    /// Turn the key light a little every frame: the light map is then relit and blurred
    /// every frame (culled, with `culling`); with a still light only the camera moves and
    /// dermis reuses the blurred map.
    pub moving_light: bool,
}

/// What happened.
pub struct Report {
    /// Every validation message the host's messenger saw, during and after dermis.
    pub validation: Vec<String>,
    /// PNGs written.
    pub pngs: Vec<PathBuf>,
    /// Last frame's pixels (RGBA8).
    pub last_frame: Vec<u8>,
    /// A frame the host drew alone after dermis was dropped (RGBA8).
    pub after_drop: Vec<u8>,
    /// Allocations dermis still held right before its renderer was dropped, and after.
    pub dermis_live_before_drop: usize,
    /// After the renderer and context were dropped (host allocator: dermis's share).
    pub dermis_live_after_drop: usize,
    /// Frame-plan summaries (passes that ran), one per frame.
    pub passes: Vec<String>,
}

unsafe extern "system" fn host_messenger(
    _severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    let log = unsafe { &*(user as *const Mutex<Vec<String>>) };
    let msg = unsafe { CStr::from_ptr((*data).p_message) }.to_string_lossy().into_owned();
    log.lock().unwrap().push(msg);
    vk::FALSE
}

struct HostImage {
    image: vk::Image,
    view: vk::ImageView,
    alloc: Option<Allocation>,
}

/// Runs the host. Panics on Vulkan errors (it is an example).
pub fn run(opts: &Options) -> Report {
    unsafe { run_inner(opts) }
}

unsafe fn run_inner(opts: &Options) -> Report {
    let (w, h) = opts.size;
    // --- The host's own instance and device -------------------------------------------
    let entry = unsafe { ash::Entry::load() }.expect("Vulkan loader");
    let app = vk::ApplicationInfo::default().application_name(c"host-engine").api_version(vk::API_VERSION_1_3);
    let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
    let exts = [ash::ext::debug_utils::NAME.as_ptr()];
    let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
    let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
    let mut info = vk::InstanceCreateInfo::default().application_info(&app).enabled_extension_names(&exts);
    if opts.validation {
        info = info.enabled_layer_names(&layers).push_next(&mut features);
    }
    let instance = unsafe { entry.create_instance(&info, None) }.expect("instance");
    let log: Box<Mutex<Vec<String>>> = Box::new(Mutex::new(vec![]));
    let debug = ash::ext::debug_utils::Instance::new(&entry, &instance);
    let messenger = unsafe {
        debug.create_debug_utils_messenger(
            &vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(host_messenger))
                .user_data(&*log as *const _ as *mut c_void),
            None,
        )
    }
    .expect("messenger");
    let pd = unsafe { instance.enumerate_physical_devices() }.expect("devices")[0];
    let family = unsafe { instance.get_physical_device_queue_family_properties(pd) }
        .iter()
        .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
        .expect("graphics queue") as u32;
    // What dermis needs, enabled by the host.
    let dev_exts: Vec<*const i8> = dermis::required_device_extensions().iter().map(|e| e.as_ptr()).collect();
    let mut f13 = dermis::gpu::required_features_13();
    let prio = [1.0f32];
    let qinfo = [vk::DeviceQueueCreateInfo::default().queue_family_index(family).queue_priorities(&prio)];
    let dinfo = vk::DeviceCreateInfo::default()
        .queue_create_infos(&qinfo)
        .enabled_extension_names(&dev_exts)
        .push_next(&mut f13);
    let device = unsafe { instance.create_device(pd, &dinfo, None) }.expect("device");
    let queue = unsafe { device.get_device_queue(family, 0) };
    let allocator = Arc::new(Mutex::new(
        Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: pd,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .expect("allocator"),
    ));

    // --- The host's target, readback buffers, pipeline, command buffers, fences ----------
    let color_format = vk::Format::R8G8B8A8_UNORM;
    let depth_format = vk::Format::D32_SFLOAT;
    let make_image = |format, usage, aspect, name: &str| -> HostImage {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D { width: w, height: h, depth: 1 })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage);
        let image = unsafe { device.create_image(&info, None) }.unwrap();
        let req = unsafe { device.get_image_memory_requirements(image) };
        let alloc = allocator
            .lock()
            .unwrap()
            .allocate(&AllocationCreateDesc {
                name,
                requirements: req,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .unwrap();
        unsafe { device.bind_image_memory(image, alloc.memory(), alloc.offset()) }.unwrap();
        let view = unsafe {
            device.create_image_view(
                &vk::ImageViewCreateInfo::default()
                    .image(image)
                    .view_type(vk::ImageViewType::TYPE_2D)
                    .format(format)
                    .subresource_range(range(aspect)),
                None,
            )
        }
        .unwrap();
        HostImage { image, view, alloc: Some(alloc) }
    };
    let mut color = make_image(
        color_format,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        vk::ImageAspectFlags::COLOR,
        "host.color",
    );
    let mut depth = make_image(
        depth_format,
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
        vk::ImageAspectFlags::DEPTH,
        "host.depth",
    );
    let bytes = (w * h * 4) as u64;
    let mut readback: Vec<(vk::Buffer, Option<Allocation>)> = (0..2)
        .map(|i| {
            let b = unsafe {
                device.create_buffer(
                    &vk::BufferCreateInfo::default().size(bytes).usage(vk::BufferUsageFlags::TRANSFER_DST),
                    None,
                )
            }
            .unwrap();
            let req = unsafe { device.get_buffer_memory_requirements(b) };
            let a = allocator
                .lock()
                .unwrap()
                .allocate(&AllocationCreateDesc {
                    name: &format!("host.readback{i}"),
                    requirements: req,
                    location: MemoryLocation::GpuToCpu,
                    linear: true,
                    allocation_scheme: AllocationScheme::GpuAllocatorManaged,
                })
                .unwrap();
            unsafe { device.bind_buffer_memory(b, a.memory(), a.offset()) }.unwrap();
            (b, Some(a))
        })
        .collect();
    let module = |bytes: &[u8]| {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(bytes)).unwrap();
        unsafe { device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None) }.unwrap()
    };
    // The host's shaders (borrowed from dermis's build for brevity; any SPIR-V would do).
    let (vs, fs) = (module(dermis::shaders::HOST_EXAMPLE_VERT), module(dermis::shaders::HOST_EXAMPLE_FRAG));
    let pc_range = [vk::PushConstantRange::default()
        .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT)
        .size(80)];
    let layout = unsafe {
        device.create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&pc_range), None)
    }
    .unwrap();
    let stages = [
        vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::VERTEX).module(vs).name(c"main"),
        vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::FRAGMENT).module(fs).name(c"main"),
    ];
    let vi = vk::PipelineVertexInputStateCreateInfo::default();
    let ia = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let vp = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
    let rs = vk::PipelineRasterizationStateCreateInfo::default().polygon_mode(vk::PolygonMode::FILL).line_width(1.0);
    let ms = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let ds = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(vk::CompareOp::LESS);
    let att = [vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA)];
    let cb = vk::PipelineColorBlendStateCreateInfo::default().attachments(&att);
    let dyns = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dy = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dyns);
    let cfs = [color_format];
    let mut ri =
        vk::PipelineRenderingCreateInfo::default().color_attachment_formats(&cfs).depth_attachment_format(depth_format);
    let pinfo = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vi)
        .input_assembly_state(&ia)
        .viewport_state(&vp)
        .rasterization_state(&rs)
        .multisample_state(&ms)
        .depth_stencil_state(&ds)
        .color_blend_state(&cb)
        .dynamic_state(&dy)
        .layout(layout)
        .push_next(&mut ri);
    let pipeline = unsafe { device.create_graphics_pipelines(vk::PipelineCache::null(), &[pinfo], None) }.unwrap()[0];
    unsafe {
        device.destroy_shader_module(vs, None);
        device.destroy_shader_module(fs, None);
    }
    let pool = unsafe {
        device.create_command_pool(
            &vk::CommandPoolCreateInfo::default()
                .queue_family_index(family)
                .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
            None,
        )
    }
    .unwrap();
    let cmds = unsafe {
        device.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default().command_pool(pool).command_buffer_count(2),
        )
    }
    .unwrap();
    let fences: Vec<vk::Fence> = (0..2)
        .map(|_| {
            unsafe { device.create_fence(&vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED), None) }
                .unwrap()
        })
        .collect();

    // --- dermis, on the host's objects ------------------------------------------------
    let ctx = unsafe {
        Context::from_raw(
            HostHandles {
                entry: entry.clone(),
                instance: instance.clone(),
                physical_device: pd,
                device: device.clone(),
                queue_family: family,
                queue,
                allocator: opts.share_allocator.then(|| allocator.clone()),
            },
            false,
        )
    }
    .expect("dermis on the host's device");
    let mut scene = Scene::builtin_default().expect("scene");
    scene.quality.light_map = 256;
    scene.quality.shadow_map = 256;
    scene.output = [w, h];
    scene.quality.culling = opts.culling;
    let mut renderer = Renderer::with_slots(&ctx, &scene, 2).expect("renderer");
    let target0 = scene.camera;

    let mut report = Report {
        validation: vec![],
        pngs: vec![],
        last_frame: vec![],
        after_drop: vec![],
        dermis_live_before_drop: 0,
        dermis_live_after_drop: 0,
        passes: vec![],
    };
    let mut pending: [Option<usize>; 2] = [None, None];
    let mut color_state = vk::ImageLayout::UNDEFINED;
    let floor_y = -2.2f32;
    let read = |slot: usize| -> Vec<u8> {
        readback[slot].1.as_ref().unwrap().mapped_slice().unwrap()[..bytes as usize].to_vec()
    };
    let save = |frame: usize, px: &[u8], report: &mut Report| {
        if let Some(dir) = &opts.out_dir {
            if opts.save.contains(&frame) {
                std::fs::create_dir_all(dir).unwrap();
                let p = dir.join(format!("embed_frame{frame:02}.png"));
                image::save_buffer(&p, px, w, h, image::ColorType::Rgba8).unwrap();
                report.pngs.push(p);
            }
        }
    };

    // One host frame: background and floor, then (optionally) dermis's head, then a copy.
    let record_frame = |slot: usize,
                        dermis: Option<(&Context, &Scene, &mut Renderer)>,
                        color_state: &mut vk::ImageLayout|
     -> Option<String> {
        let scene = dermis.as_ref().map(|d| d.1);
        let cmd = cmds[slot];
        unsafe {
            device
                .begin_command_buffer(
                    cmd,
                    &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .unwrap();
            barrier(
                &device,
                cmd,
                color.image,
                vk::ImageAspectFlags::COLOR,
                *color_state,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::NONE),
                (vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE),
            );
            barrier(
                &device,
                cmd,
                depth.image,
                vk::ImageAspectFlags::DEPTH,
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                (
                    vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                    vk::AccessFlags2::NONE,
                ),
                (
                    vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                    vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
                ),
            );
            let ca = [vk::RenderingAttachmentInfo::default()
                .image_view(color.view)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0, 0.0, 0.0, 1.0] } })];
            let da = vk::RenderingAttachmentInfo::default()
                .image_view(depth.view)
                .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 } });
            let area = vk::Rect2D { offset: vk::Offset2D::default(), extent: vk::Extent2D { width: w, height: h } };
            device.cmd_begin_rendering(
                cmd,
                &vk::RenderingInfo::default()
                    .render_area(area)
                    .layer_count(1)
                    .color_attachments(&ca)
                    .depth_attachment(&da),
            );
            device.cmd_set_viewport(
                cmd,
                0,
                &[vk::Viewport { x: 0.0, y: 0.0, width: w as f32, height: h as f32, min_depth: 0.0, max_depth: 1.0 }],
            );
            device.cmd_set_scissor(cmd, 0, &[area]);
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
            let cam = scene.map(|s| s.camera).unwrap_or(target0);
            let vp_m: Mat4 = cam.view_proj(w as f32 / h as f32);
            for kind in [0.0f32, 1.0] {
                let mut pc = [0f32; 20];
                pc[..16].copy_from_slice(&vp_m.to_cols_array());
                pc[16..].copy_from_slice(&[kind, floor_y, 12.0, 0.0]);
                device.cmd_push_constants(
                    cmd,
                    layout,
                    vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                    0,
                    bytemuck::cast_slice(&pc),
                );
                device.cmd_draw(cmd, 6, 1, 0, 0);
            }
            device.cmd_end_rendering(cmd);
        }
        let mut passes = None;
        if let Some((ctx, s, r)) = dermis {
            // dermis records the head into the same target, depth-tested against the floor.
            // SAFETY: `cmd` is the host's primary buffer in the recording state, from a pool of
            // the queue family dermis was given; every object recorded outlives its fence.
            let dcmd = unsafe { Cmd::from_raw(ctx, cmd) };
            let plan = r
                .record(
                    &dcmd,
                    &HostFrame {
                        scene: s,
                        options: FrameOptions::default(),
                        slot,
                        // SAFETY: the host's images and views, of these formats and this size,
                        // live until after the last fence (destroyed at the end of `run`).
                        target: unsafe {
                            let extent = vk::Extent2D { width: w, height: h };
                            HostTarget::new(
                                dermis::gpu::HostImage::from_raw(color.image, color.view, color_format, extent),
                                dermis::gpu::HostImage::from_raw(depth.image, depth.view, depth_format, extent),
                            )
                        }
                        .expect("a colour and a depth image of one size")
                        .color_uses(Access::ColorAttachment, Access::TransferSrc)
                        .depth_uses(Access::DepthAttachment, Access::DepthAttachment),
                        camera: None,
                    },
                )
                .expect("dermis records");
            passes = Some(format!(
                "shadow={} lighting={} blur={} cull={}",
                plan.shadow,
                plan.lighting,
                plan.blur_passes(),
                plan.cull_blur()
            ));
        } else {
            unsafe {
                barrier(
                    &device,
                    cmd,
                    color.image,
                    vk::ImageAspectFlags::COLOR,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    (vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE),
                    (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_READ),
                );
            }
        }
        unsafe {
            let region = vk::BufferImageCopy {
                image_subresource: vk::ImageSubresourceLayers {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    mip_level: 0,
                    base_array_layer: 0,
                    layer_count: 1,
                },
                image_extent: vk::Extent3D { width: w, height: h, depth: 1 },
                ..Default::default()
            };
            device.cmd_copy_image_to_buffer(
                cmd,
                color.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                readback[slot].0,
                &[region],
            );
            let mb = [vk::MemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)];
            device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&mb));
            device.end_command_buffer(cmd).unwrap();
            let cbi = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            device
                .queue_submit2(queue, &[vk::SubmitInfo2::default().command_buffer_infos(&cbi)], fences[slot])
                .unwrap();
        }
        *color_state = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
        passes
    };

    // --- The frame loop: 2 frames in flight, the camera orbiting -------------------------
    for frame in 0..opts.frames {
        let slot = frame % 2;
        unsafe {
            device.wait_for_fences(&[fences[slot]], true, u64::MAX).unwrap();
            device.reset_fences(&[fences[slot]]).unwrap();
        }
        if let Some(done) = pending[slot].take() {
            let px = read(slot);
            save(done, &px, &mut report);
        }
        let angle = (frame as f32 * 9.0).to_radians();
        let off = target0.position - target0.target;
        scene.camera.position = target0.target
            + Vec3::new(off.x * angle.cos() + off.z * angle.sin(), off.y, -off.x * angle.sin() + off.z * angle.cos());
        if opts.moving_light {
            if let Some(dermis::scene::LightKind::Directional { to_light }) =
                scene.lights.first_mut().map(|l| &mut l.kind)
            {
                *to_light = glam::Quat::from_rotation_y(0.05) * *to_light;
            }
        }
        let passes = record_frame(slot, Some((&ctx, &scene, &mut renderer)), &mut color_state);
        report.passes.push(passes.unwrap_or_default());
        pending[slot] = Some(frame);
    }
    unsafe { device.wait_for_fences(&fences, true, u64::MAX) }.unwrap();
    for (slot, pending) in pending.iter_mut().enumerate() {
        if let Some(done) = pending.take() {
            let px = read(slot);
            if done + 1 == opts.frames {
                report.last_frame = px.clone();
            }
            save(done, &px, &mut report);
        }
    }
    // --- dermis goes; the host's device and objects stay ------------------------------
    report.dermis_live_before_drop = ctx.live_allocations().len();
    let dermis_log = ctx.validation_log();
    drop(renderer);
    report.dermis_live_after_drop = ctx.live_allocations().len();
    drop(ctx);
    report.validation.extend(dermis_log.take());
    // The host draws once more on its own objects.
    unsafe {
        device.wait_for_fences(&[fences[0]], true, u64::MAX).unwrap();
        device.reset_fences(&[fences[0]]).unwrap();
    }
    record_frame(0, None, &mut color_state);
    unsafe { device.wait_for_fences(&[fences[0]], true, u64::MAX) }.unwrap();
    report.after_drop = read(0);

    // --- The host tears down what it created --------------------------------------------
    unsafe {
        device.device_wait_idle().unwrap();
        for f in fences {
            device.destroy_fence(f, None);
        }
        device.destroy_command_pool(pool, None);
        device.destroy_pipeline(pipeline, None);
        device.destroy_pipeline_layout(layout, None);
        let mut a = allocator.lock().unwrap();
        for (b, alloc) in readback.iter_mut() {
            device.destroy_buffer(*b, None);
            a.free(alloc.take().unwrap()).unwrap();
        }
        for img in [&mut color, &mut depth] {
            device.destroy_image_view(img.view, None);
            device.destroy_image(img.image, None);
            a.free(img.alloc.take().unwrap()).unwrap();
        }
    }
    drop(allocator);
    unsafe {
        device.destroy_device(None);
        report.validation.extend(log.lock().unwrap().drain(..));
        debug.destroy_debug_utils_messenger(messenger, None);
        instance.destroy_instance(None);
    }
    report
}

fn range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

#[allow(clippy::too_many_arguments)]
unsafe fn barrier(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    old: vk::ImageLayout,
    new: vk::ImageLayout,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    let b = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(range(aspect))];
    unsafe { device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&b)) };
}
