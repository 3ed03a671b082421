//! A host engine dermis did not write: a headless wgpu app (shared by
//! `examples/wgpu_host/main.rs` and `tests/root/wgpu_host.rs`; its plumbing is `support.rs`).
//!
//! wgpu owns the instance, device, queue, textures, command encoders and frame loop. The
//! recipe:
//!
//! 1. Open the device through wgpu-hal with what dermis needs: `Adapter::as_hal::<Vulkan>()`,
//!    `open_with_callback`, whose callback adds [`dermis::required_device_extensions`] to the
//!    extension list (once) and chains the dynamicRendering and synchronization2 feature
//!    structs (per feature, as wgpu chains its own: `VkPhysicalDeviceVulkan13Features` must not
//!    be mixed with them), then `Adapter::create_device_from_hal`.
//! 2. Hand the raw handles to [`Context::from_raw`].
//! 3. Each frame: encoder A draws wgpu's background and floor and `transition_resources` puts
//!    the colour and depth textures in the states dermis is told they are in; encoder B is
//!    raw (`as_hal_mut`) and only dermis records into it, into the same textures (their raw
//!    image and view), leaving them in those same states, because wgpu tracks nothing that
//!    raw commands do; encoder C samples dermis's output in a post pass (a UI panel over the
//!    frame) and copies the results out. A, B and C go in one `submit`. 2 frames in flight.
//!
//! From wgpu 28 on, one encoder cannot take both raw (`as_hal_mut`) and wgpu commands: that
//! panics ("Mixing the wgpu encoding API with the raw encoding API is not permitted"), hence
//! three encoders.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use dermis::gpu::{vk, Access, Cmd, HostHandles, HostImage};
use dermis::renderer::{HostFrame, HostTarget, CLEAR_COLOR};
use dermis::{Context, FrameOptions, Renderer, Scene};
use glam::Vec3;

use super::support::{install_logger, post_shader, ready, shader, take_log, RUNS, SCENERY};
use wgpu::hal::api::Vulkan;

/// Colour and depth formats of the host's frame (dermis writes sRGB-encoded values: UNORM).
pub const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth format.
pub const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// The post pass's UI panel: pixels `x0..x1, y0..y1` are mixed half-and-half with `UI_COLOR`.
pub const UI_RECT: [u32; 4] = [8, 8, 120, 28];
/// The panel's colour (UNORM values).
pub const UI_COLOR: [f32; 3] = [0.1, 0.6, 0.9];
/// Bytes the readback buffers are filled with before each frame: a copy that did not
/// happen shows (a depth of NaN for the depth buffer).
pub const POISON_BYTE: u8 = 0xab;

/// How to run the host.
pub struct Options {
    /// Frames to render, 2 in flight.
    pub frames: usize,
    /// Write these frames as PNGs into `out_dir` (the post-processed image).
    pub save: Vec<usize>,
    /// Where PNGs go.
    pub out_dir: Option<PathBuf>,
    /// Frame size (at most 256 wide keeps rows 256-byte aligned for copies: a multiple of 64).
    pub size: (u32, u32),
    /// wgpu's gradient background and checkered floor. Off: wgpu clears to dermis's own
    /// clear colour and draws nothing, so the frame must equal `Renderer::render`'s.
    pub scenery: bool,
    /// Orbit the camera 9° a frame (else it stays at the scene's).
    pub orbit: bool,
    /// Tell dermis to leave the colour texture in `TRANSFER_SRC_OPTIMAL`, not where wgpu
    /// believes it is (`COLOR_ATTACHMENT_OPTIMAL`): the validation layer must say so (the
    /// test that the message gate can fail).
    pub wrong_after: bool,
}

/// One frame read back.
#[derive(Clone, Default)]
pub struct Pixels {
    /// The colour texture after dermis (wgpu's scenery and dermis's head), RGBA8.
    pub color: Vec<u8>,
    /// The depth texture after dermis.
    pub depth: Vec<f32>,
    /// What wgpu's post pass made of it (the UI panel over the frame), RGBA8.
    pub post: Vec<u8>,
}

/// What happened.
pub struct Report {
    /// Every warning and error: the validation layer's (through dermis's messenger on wgpu's
    /// instance and through wgpu's own, which it logs), wgpu's validation errors, dermis's
    /// leak report. Includes the frame drawn after dermis was dropped and wgpu's teardown.
    pub messages: Vec<String>,
    /// PNGs written.
    pub pngs: Vec<PathBuf>,
    /// The last frame dermis drew into.
    pub last: Pixels,
    /// Its scene (the camera it had), for a reference render.
    pub last_scene: Scene,
    /// A frame wgpu drew alone after dermis (renderer and context) was dropped.
    pub after_drop: Pixels,
    /// dermis's live allocations right before its renderer was dropped, and after.
    pub dermis_live_before_drop: usize,
    /// After the renderer was dropped.
    pub dermis_live_after_drop: usize,
    /// Frame-plan summaries, one per frame.
    pub passes: Vec<String>,
    /// Frames whose readback was still pending when a later frame was submitted (2 in
    /// flight: every frame but the last).
    pub overlapped: usize,
    /// The device's extensions dermis needs, as enabled.
    pub extensions: Vec<String>,
}

/// Per frame in flight: wgpu's textures for the frame, its readback buffers, its uniforms,
/// and the dermis target on the same textures.
struct Slot {
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth: wgpu::Texture,
    depth_view: wgpu::TextureView,
    post: wgpu::Texture,
    post_view: wgpu::TextureView,
    post_bind: wgpu::BindGroup,
    ubo: wgpu::Buffer,
    scenery_bind: wgpu::BindGroup,
    read_color: wgpu::Buffer,
    read_depth: wgpu::Buffer,
    read_post: wgpu::Buffer,
    target: HostTarget,
    /// The frame last submitted from this slot, and its submission.
    pending: Option<(usize, wgpu::SubmissionIndex)>,
}

/// The use wgpu's `TextureUses::DEPTH_STENCIL_WRITE` stands for, in dermis's terms.
fn wgpu_depth_write() -> Access {
    Access::Host {
        stages: vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
        access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    }
}

/// Runs the host. Panics on errors (it is an example).
pub fn run(opts: &Options) -> Report {
    let _one = RUNS.lock().unwrap_or_else(|e| e.into_inner());
    install_logger();
    take_log();
    let (w, h) = opts.size;
    assert!(w % 64 == 0 && w <= 256 && h <= 256, "{w}x{h}: rows must be 256-byte aligned and the frame small");

    // --- 1. wgpu's instance and adapter; the device opened with what dermis needs --------
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::VULKAN,
        flags: wgpu::InstanceFlags::VALIDATION | wgpu::InstanceFlags::DEBUG,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let adapter = ready(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).expect("a Vulkan adapter");
    let features = wgpu::Features::empty();
    let limits = wgpu::Limits::default();
    let memory_hints = wgpu::MemoryHints::Performance;
    let mut dynamic_rendering = vk::PhysicalDeviceDynamicRenderingFeatures::default().dynamic_rendering(true);
    let mut sync2 = vk::PhysicalDeviceSynchronization2Features::default().synchronization2(true);
    let (hal_device, vk_color, vk_depth) = {
        // SAFETY: the adapter is wgpu's Vulkan adapter; the guard is dropped before wgpu
        // uses the adapter again.
        let hal = unsafe { adapter.as_hal::<Vulkan>() }.expect("wgpu's adapter is a Vulkan one");
        let caps = hal.physical_device_capabilities();
        for ext in dermis::required_device_extensions() {
            assert!(caps.supports_extension(ext), "the adapter lacks {ext:?}, which dermis needs");
        }
        let (dr, s2) = (&mut dynamic_rendering, &mut sync2);
        let add: Box<wgpu::hal::vulkan::CreateDeviceCallback<'_>> = Box::new(move |args| {
            for ext in dermis::required_device_extensions() {
                if !args.extensions.contains(ext) {
                    args.extensions.push(ext);
                }
            }
            // Core in Vulkan 1.3 (wgpu's instance asks for 1.3): the features, no extensions.
            *args.create_info = args.create_info.push_next(dr).push_next(s2);
        });
        // SAFETY: the callback only adds extensions the device has (asserted above) and turns
        // on features of Vulkan 1.3, which wgpu's instance asks for (Context::from_raw checks
        // the device has them); it removes nothing.
        let open = unsafe { hal.open_with_callback(features, &limits, &memory_hints, Some(add)) }
            .expect("a device with dermis's extension and features");
        (open, hal.texture_format_as_raw(COLOR), hal.texture_format_as_raw(DEPTH))
    };
    // SAFETY: `hal_device` was opened from this adapter with these features.
    let (device, queue) = unsafe {
        adapter.create_device_from_hal(
            hal_device,
            &wgpu::DeviceDescriptor {
                label: Some("wgpu-host"),
                required_features: features,
                required_limits: limits,
                memory_hints,
                ..Default::default()
            },
        )
    }
    .expect("wgpu device");
    let wgpu_errors = Arc::new(Mutex::new(Vec::<String>::new()));
    {
        let e = wgpu_errors.clone();
        device.on_uncaptured_error(Arc::new(move |err| e.lock().unwrap().push(format!("wgpu: {err}"))));
    }

    // --- 2. dermis on wgpu's handles ------------------------------------------------------
    let (handles, extensions) = {
        // SAFETY: the device is wgpu's Vulkan device; the guard is dropped right away.
        let hal = unsafe { device.as_hal::<Vulkan>() }.expect("wgpu's device is a Vulkan one");
        let shared = hal.shared_instance();
        let exts = hal.enabled_device_extensions().iter().map(|e| e.to_string_lossy().into_owned()).collect();
        (
            HostHandles {
                entry: shared.entry().clone(),
                instance: shared.raw_instance().clone(),
                physical_device: hal.raw_physical_device(),
                device: hal.raw_device().clone(),
                queue_family: hal.queue_family_index(),
                queue: hal.raw_queue(),
                allocator: None,
            },
            exts,
        )
    };
    // SAFETY: the handles are wgpu's, which outlive the context (dropped below, before the
    // device); the device has dermis's extension and features (opened above); dermis
    // submits on the queue only while this thread is not in wgpu (its one-shot uploads).
    let ctx = unsafe { Context::from_raw(handles, true) }.expect("dermis on wgpu's device");
    let mut scene = Scene::builtin_default().expect("scene");
    scene.quality.light_map = 256;
    scene.quality.shadow_map = 256;
    scene.output = [w, h];
    let mut renderer = Renderer::with_slots(&ctx, &scene, 2).expect("renderer");
    let camera0 = scene.camera;

    // --- wgpu's pipelines and per-slot resources ----------------------------------------
    let scenery_module = shader(&device, "scenery", SCENERY);
    let post_module = shader(&device, "post", &post_shader(UI_RECT, UI_COLOR));
    let scenery_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("scenery"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &scenery_module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &scenery_module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(COLOR.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let post_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("post"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &post_module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &post_module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(COLOR.into())],
        }),
        multiview_mask: None,
        cache: None,
    });
    let extent3 = wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 };
    let texture = |label: &str, format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: extent3,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let readback = |label: &str| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: (w * h * 4) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    };
    let mut slots: Vec<Slot> = (0..2)
        .map(|i| {
            use wgpu::TextureUsages as U;
            let color =
                texture(&format!("frame{i}.color"), COLOR, U::RENDER_ATTACHMENT | U::TEXTURE_BINDING | U::COPY_SRC);
            let depth = texture(&format!("frame{i}.depth"), DEPTH, U::RENDER_ATTACHMENT | U::COPY_SRC);
            let post = texture(&format!("frame{i}.post"), COLOR, U::RENDER_ATTACHMENT | U::COPY_SRC);
            let color_view = color.create_view(&Default::default());
            let depth_view = depth.create_view(&Default::default());
            let post_view = post.create_view(&Default::default());
            let ubo = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(&format!("frame{i}.uniforms")),
                size: 80,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let scenery_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &scenery_pipeline.get_bind_group_layout(0),
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: ubo.as_entire_binding() }],
            });
            let post_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &post_pipeline.get_bind_group_layout(0),
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&color_view),
                }],
            });
            // dermis's target: the raw image and view behind wgpu's colour and depth textures,
            // in the states `transition_resources` leaves them in, and left in them.
            let raw = |t: &wgpu::Texture, v: &wgpu::TextureView, format| {
                // SAFETY: wgpu's Vulkan texture and view; the guards are dropped at once and
                // the handles stay valid while `t` and `v` live (this function keeps both
                // until after the last submission that uses them has finished).
                unsafe {
                    let image = t.as_hal::<Vulkan>().expect("a Vulkan texture").raw_handle();
                    let view = v.as_hal::<Vulkan>().expect("a Vulkan view").raw_handle();
                    HostImage::from_raw(image, view, format, vk::Extent2D { width: w, height: h })
                }
            };
            let target = HostTarget::new(raw(&color, &color_view, vk_color), raw(&depth, &depth_view, vk_depth))
                .expect("a colour and a depth texture of one size")
                .color_uses(
                    Access::ColorAttachment,
                    if opts.wrong_after { Access::TransferSrc } else { Access::ColorAttachment },
                )
                .depth_uses(wgpu_depth_write(), wgpu_depth_write());
            Slot {
                color,
                color_view,
                depth,
                depth_view,
                post,
                post_view,
                post_bind,
                ubo,
                scenery_bind,
                read_color: readback(&format!("frame{i}.read_color")),
                read_depth: readback(&format!("frame{i}.read_depth")),
                read_post: readback(&format!("frame{i}.read_post")),
                target,
                pending: None,
            }
        })
        .collect();

    let mut report = Report {
        messages: vec![],
        pngs: vec![],
        last: Pixels::default(),
        last_scene: scene.clone(),
        after_drop: Pixels::default(),
        dermis_live_before_drop: 0,
        dermis_live_after_drop: 0,
        passes: vec![],
        overlapped: 0,
        extensions,
    };
    let floor_y = -2.2f32;
    let save = |frame: usize, px: &Pixels, report: &mut Report| {
        if let Some(dir) = &opts.out_dir {
            if opts.save.contains(&frame) {
                std::fs::create_dir_all(dir).unwrap();
                let p = dir.join(format!("wgpu_host_frame{frame:02}.png"));
                image::save_buffer(&p, &px.post, w, h, image::ColorType::Rgba8).unwrap();
                report.pngs.push(p);
            }
        }
    };

    // wgpu's part of a frame before dermis: background and floor (or the constant clear),
    // then the textures into the states dermis is told about.
    let scenery = |slot: &Slot, cam: &dermis::scene::Camera| -> wgpu::CommandBuffer {
        let mut u = [0f32; 20];
        u[..16].copy_from_slice(&cam.view_proj(w as f32 / h as f32).to_cols_array());
        u[16..].copy_from_slice(&[0.0, floor_y, 12.0, 0.0]);
        queue.write_buffer(&slot.ubo, 0, bytemuck::cast_slice(&u));
        let poison = vec![POISON_BYTE; (w * h * 4) as usize];
        let nan = bytemuck::cast_slice::<f32, u8>(&vec![f32::NAN; (w * h) as usize]).to_vec();
        queue.write_buffer(&slot.read_color, 0, &poison);
        queue.write_buffer(&slot.read_post, 0, &poison);
        queue.write_buffer(&slot.read_depth, 0, &nan);
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("scenery") });
        let [r, g, b, a] = CLEAR_COLOR.map(f64::from);
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scenery"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &slot.color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &slot.depth_view,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if opts.scenery {
                pass.set_pipeline(&scenery_pipeline);
                pass.set_bind_group(0, &slot.scenery_bind, &[]);
                pass.draw(0..6, 0..2);
            }
        }
        enc.transition_resources(
            std::iter::empty(),
            [
                wgpu::TextureTransition {
                    texture: &slot.color,
                    selector: None,
                    state: wgpu::TextureUses::COLOR_TARGET,
                },
                wgpu::TextureTransition {
                    texture: &slot.depth,
                    selector: None,
                    state: wgpu::TextureUses::DEPTH_STENCIL_WRITE,
                },
            ]
            .into_iter(),
        );
        enc.finish()
    };
    // wgpu's part after dermis: the post pass samples the colour texture, then copies.
    let post = |slot: &Slot| -> wgpu::CommandBuffer {
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("post") });
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("post"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &slot.post_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r: 1.0, g: 0.0, b: 1.0, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&post_pipeline);
            pass.set_bind_group(0, &slot.post_bind, &[]);
            pass.draw(0..3, 0..1);
        }
        for (tex, buf, aspect) in [
            (&slot.color, &slot.read_color, wgpu::TextureAspect::All),
            (&slot.post, &slot.read_post, wgpu::TextureAspect::All),
            (&slot.depth, &slot.read_depth, wgpu::TextureAspect::DepthOnly),
        ] {
            enc.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo { texture: tex, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect },
                wgpu::TexelCopyBufferInfo {
                    buffer: buf,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(w * 4),
                        rows_per_image: Some(h),
                    },
                },
                extent3,
            );
        }
        enc.finish()
    };
    // Waits for a slot's last frame and reads its buffers.
    let read = |slot: &mut Slot| -> Option<(usize, Pixels)> {
        let (frame, index) = slot.pending.take()?;
        let mapped = Arc::new(AtomicUsize::new(0));
        for b in [&slot.read_color, &slot.read_depth, &slot.read_post] {
            let m = mapped.clone();
            b.map_async(wgpu::MapMode::Read, .., move |r| {
                r.expect("map a readback buffer");
                m.fetch_add(1, Ordering::SeqCst);
            });
        }
        device.poll(wgpu::PollType::Wait { submission_index: Some(index), timeout: None }).expect("poll");
        assert_eq!(mapped.load(Ordering::SeqCst), 3, "readback buffers not mapped after their frame finished");
        let bytes = |b: &wgpu::Buffer| {
            let v = b.get_mapped_range(..).to_vec();
            b.unmap();
            v
        };
        let color = bytes(&slot.read_color);
        let depth = bytemuck::cast_slice::<u8, f32>(&bytes(&slot.read_depth)).to_vec();
        let post = bytes(&slot.read_post);
        Some((frame, Pixels { color, depth, post }))
    };

    // --- 3. The frame loop: 2 frames in flight -------------------------------------------
    for frame in 0..opts.frames {
        let i = frame % 2;
        let other_pending = slots[1 - i].pending.is_some();
        // The slot's previous frame must be done before dermis records into slot `i` again.
        if let Some((done, px)) = read(&mut slots[i]) {
            save(done, &px, &mut report);
        }
        report.overlapped += other_pending as usize;
        if opts.orbit {
            let angle = (frame as f32 * 9.0).to_radians();
            let off = camera0.position - camera0.target;
            scene.camera.position = camera0.target
                + Vec3::new(
                    off.x * angle.cos() + off.z * angle.sin(),
                    off.y,
                    -off.x * angle.sin() + off.z * angle.cos(),
                );
        }
        let slot = &slots[i];
        let a = scenery(slot, &scene.camera);
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("dermis") });
        // SAFETY: the raw command buffer is recorded only by dermis while the callback runs
        // (the encoder is not touched otherwise), never ended or freed by it; everything
        // dermis records outlives the submission (its own objects until the slot comes round,
        // wgpu's textures until the end of `run`).
        let plan = unsafe {
            enc.as_hal_mut::<Vulkan, _, _>(|hal| {
                let hal = hal.expect("wgpu's encoder is a Vulkan one");
                // SAFETY: as above: a primary command buffer of wgpu's device in the
                // recording state, from its queue family, the one dermis was given.
                let cmd = Cmd::from_raw(&ctx, hal.raw_handle());
                renderer.record(
                    &cmd,
                    &HostFrame {
                        scene: &scene,
                        options: FrameOptions::default(),
                        slot: i,
                        target: slot.target,
                        camera: None,
                    },
                )
            })
        }
        .expect("dermis records");
        report.passes.push(format!(
            "shadow={} lighting={} blur={} cull={}",
            plan.shadow,
            plan.lighting,
            plan.blur_passes(),
            plan.cull_blur()
        ));
        let b = enc.finish();
        let c = post(slot);
        let index = queue.submit([a, b, c]);
        slots[i].pending = Some((frame, index));
    }
    for i in [opts.frames % 2, (opts.frames + 1) % 2] {
        if let Some((done, px)) = read(&mut slots[i]) {
            if done + 1 == opts.frames {
                report.last = px.clone();
            }
            save(done, &px, &mut report);
        }
    }
    report.last_scene = scene.clone();

    // --- dermis goes; wgpu's device stays and draws on -----------------------------------
    report.dermis_live_before_drop = ctx.live_allocations().len();
    let dermis_log = ctx.validation_log();
    drop(renderer);
    report.dermis_live_after_drop = ctx.live_allocations().len();
    drop(ctx);
    let slot = &mut slots[0];
    let a = scenery(slot, &scene.camera);
    let c = post(slot);
    let index = queue.submit([a, c]);
    slot.pending = Some((opts.frames, index));
    report.after_drop = read(slot).expect("the frame after dermis").1;

    // --- wgpu tears down what it created --------------------------------------------------
    drop(slots);
    drop((scenery_pipeline, post_pipeline, scenery_module, post_module));
    device.poll(wgpu::PollType::wait_indefinitely()).expect("poll");
    drop(queue);
    drop(device);
    drop(adapter);
    drop(instance);
    report.messages.extend(dermis_log.take());
    report.messages.extend(wgpu_errors.lock().unwrap().drain(..));
    report.messages.extend(take_log());
    report
}
