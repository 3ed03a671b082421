//! Presenting to a window (the `viewer` feature): surface, swapchain, and the per-frame
//! objects of a windowed client: a command buffer, a fence and an acquire semaphore per
//! frame in flight, a "rendered" semaphore per swapchain image, and a depth image per frame.
//!
//! The swapchain is rebuilt when the window is resized and whenever acquire or present
//! says it is out of date or suboptimal. A [`Presenter`] records nothing of dermis's own:
//! it hands the caller a [`Frame`] (an image to draw into and a command buffer to record
//! into) and submits and presents what the caller recorded.

use std::ffi::CStr;
use std::sync::Arc;

use ash::vk;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};

use super::barrier::{image_barrier, Access};
use super::resources::{Buffer, HostImage, Image, ImageKind};
use super::{Cmd, Context, MemoryLocation};
use crate::error::{Error, Result, VkResultExt};

/// What a [`Presenter`] needs of a window: its handles, and that it can be shared.
pub trait Window: HasDisplayHandle + HasWindowHandle + Send + Sync {}
impl<T: HasDisplayHandle + HasWindowHandle + Send + Sync> Window for T {}

/// The instance extensions a surface on `display`'s window system needs; pass them in
/// [`super::ContextDesc::instance_extensions`] together with `present: true`.
pub fn surface_instance_extensions(display: &dyn HasDisplayHandle) -> Result<Vec<&'static CStr>> {
    let raw = display.display_handle().map_err(|e| Error::Unsupported(format!("display handle: {e}")))?.as_raw();
    let exts = ash_window::enumerate_required_extensions(raw).vk("ash_window::enumerate_required_extensions")?;
    // SAFETY: ash-window returns pointers to 'static NUL-terminated extension names.
    Ok(exts.iter().map(|p| unsafe { CStr::from_ptr(*p) }).collect())
}

/// How to present.
#[derive(Clone, Copy, Debug)]
pub struct PresentDesc {
    /// Frames recorded ahead of the GPU (1..=4).
    pub frames_in_flight: usize,
    /// Wait for vertical blank (FIFO). Off: MAILBOX or IMMEDIATE where the surface has them,
    /// so that the frame rate shows what rendering costs.
    pub vsync: bool,
    /// Format of the per-frame depth images.
    pub depth_format: vk::Format,
}

/// One frame being recorded. Draw into `color` — it starts in [`Access::Acquired`] and must
/// be left in [`Access::ColorAttachment`] — and into `depth`, which starts in
/// [`Access::Discard`] and may be left in any depth use.
///
/// Neither `Clone` nor `Copy`, and read-only: [`Presenter::end_frame`] takes it by value and
/// submits its slot's command buffer, which must happen once per begun frame.
#[derive(Debug)]
pub struct Frame {
    slot: usize,
    image_index: u32,
    color: HostImage,
    depth: HostImage,
}

impl Frame {
    /// The frame-in-flight slot (`< frames_in_flight`); its previous work has finished.
    pub fn slot(&self) -> usize {
        self.slot
    }
    /// The swapchain image (a UNORM format: dermis writes sRGB-encoded values).
    pub fn color(&self) -> &HostImage {
        &self.color
    }
    /// This slot's depth image.
    pub fn depth(&self) -> &HostImage {
        &self.depth
    }
    /// Size of both.
    pub fn extent(&self) -> vk::Extent2D {
        self.color.extent()
    }
}

/// A screenshot read back from a presented image: RGBA8, top row first.
pub struct Capture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA8 pixels.
    pub rgba: Vec<u8>,
}

struct Slot {
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    acquired: vk::Semaphore,
    depth: Image,
    /// Readback buffer of a screenshot, and the size and format it holds once the fence signals.
    capture: Option<(Buffer, vk::Extent2D, vk::Format, bool)>,
}

/// A window's swapchain and frames in flight.
pub struct Presenter {
    ctx: Context,
    surface_fn: ash::khr::surface::Instance,
    swapchain_fn: ash::khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    swapchain: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    views: Vec<vk::ImageView>,
    /// Signalled by the submit that renders image i, waited by its present.
    rendered: Vec<vk::Semaphore>,
    format: vk::Format,
    extent: vk::Extent2D,
    /// The window's size as last reported.
    wanted: vk::Extent2D,
    can_capture: bool,
    desc: PresentDesc,
    mode: vk::PresentModeKHR,
    pool: vk::CommandPool,
    slots: Vec<Slot>,
    next: usize,
    stale: bool,
    rebuilds: u32,
    // Declared last: dropped after the surface that refers to it is destroyed.
    _window: Arc<dyn Window>,
}

impl Presenter {
    /// Creates a surface on `window` and a swapchain of `size`. `ctx` must have been created
    /// with [`surface_instance_extensions`] of this window's display and `present: true`.
    pub fn new(ctx: &Context, window: Arc<dyn Window>, size: [u32; 2], desc: PresentDesc) -> Result<Self> {
        if desc.frames_in_flight == 0 || desc.frames_in_flight > 4 {
            return Err(Error::invalid("frames in flight", format!("{} (1..=4)", desc.frames_in_flight)));
        }
        let sh = &ctx.0;
        let display = window.display_handle().map_err(|e| Error::Unsupported(format!("display handle: {e}")))?;
        let handle = window.window_handle().map_err(|e| Error::Unsupported(format!("window handle: {e}")))?;
        // SAFETY: the instance has the window system's surface extensions (documented
        // precondition, checked by the driver), and `window` is kept alive in the Presenter
        // until after the surface is destroyed.
        let surface =
            unsafe { ash_window::create_surface(&sh.entry, &sh.instance, display.as_raw(), handle.as_raw(), None) }
                .vk("vkCreate*SurfaceKHR")?;
        let surface_fn = ash::khr::surface::Instance::new(&sh.entry, &sh.instance);
        let supported =
            // SAFETY: the surface was just created on this instance; `sh.physical` and
            // `sh.queue_family` are the context's.
            unsafe { surface_fn.get_physical_device_surface_support(sh.physical, sh.queue_family, surface) };
        if !matches!(supported, Ok(true)) {
            // SAFETY: nothing was made from the surface yet.
            unsafe { surface_fn.destroy_surface(surface, None) };
            return Err(Error::Unsupported("the device's graphics queue cannot present to this window".into()));
        }
        let swapchain_fn = ash::khr::swapchain::Device::new(&sh.instance, &sh.device);
        let d = ctx.device();
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(sh.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: the context's device is valid and `sh.queue_family` one of its families.
        let pool = match unsafe { d.create_command_pool(&pool_info, None) } {
            Ok(p) => p,
            Err(e) => {
                // SAFETY: nothing was made from the surface yet.
                unsafe { surface_fn.destroy_surface(surface, None) };
                return Err(Error::from_vk("vkCreateCommandPool", e));
            }
        };
        let wanted = vk::Extent2D { width: size[0].max(1), height: size[1].max(1) };
        let mut p = Presenter {
            ctx: ctx.clone(),
            surface_fn,
            swapchain_fn,
            surface,
            swapchain: vk::SwapchainKHR::null(),
            images: vec![],
            views: vec![],
            rendered: vec![],
            format: vk::Format::UNDEFINED,
            extent: vk::Extent2D::default(),
            wanted,
            can_capture: false,
            desc,
            mode: vk::PresentModeKHR::FIFO,
            pool,
            slots: vec![],
            next: 0,
            stale: true,
            rebuilds: 0,
            _window: window,
        };
        // The surface is an instance object: lavapipe crashes naming it through the device
        // (vkSetDebugUtilsObjectNameEXT), so it stays unnamed.
        ctx.name(pool, "dermis.present.command_pool");
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(desc.frames_in_flight as u32);
        // SAFETY: the pool is ours; from here on `p`'s Drop cleans up whatever exists.
        let cmds = unsafe { d.allocate_command_buffers(&alloc) }.vk("vkAllocateCommandBuffers")?;
        for (i, cmd) in cmds.into_iter().enumerate() {
            let fence =
                // SAFETY: `alloc` names the pool created above.
                unsafe { d.create_fence(&vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED), None) }
                    .vk("vkCreateFence")?;
            // SAFETY: the device is valid; a fence needs nothing else.
            let acquired = match unsafe { d.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) } {
                Ok(s) => s,
                Err(e) => {
                    // SAFETY: as above, for a semaphore.
                    unsafe { d.destroy_fence(fence, None) };
                    return Err(Error::from_vk("vkCreateSemaphore", e));
                }
            };
            ctx.name(cmd, &format!("dermis.present.frame{i}.cmd"));
            ctx.name(fence, &format!("dermis.present.frame{i}.fence"));
            ctx.name(acquired, &format!("dermis.present.frame{i}.acquired"));
            let depth =
                Image::new(ctx, &format!("dermis.present.frame{i}.depth"), ImageKind::Depth, desc.depth_format, 1, 1);
            let depth = match depth {
                Ok(img) => img,
                Err(e) => {
                    // SAFETY: the fence and semaphore were just created and are used by nothing
                    // yet.
                    unsafe {
                        d.destroy_fence(fence, None);
                        d.destroy_semaphore(acquired, None);
                    }
                    return Err(e);
                }
            };
            p.slots.push(Slot { cmd, fence, acquired, depth, capture: None });
        }
        p.rebuild()?;
        Ok(p)
    }

    /// The window was resized to `size` pixels: the swapchain is rebuilt before the next frame.
    pub fn resize(&mut self, size: [u32; 2]) {
        let e = vk::Extent2D { width: size[0], height: size[1] };
        if e != self.wanted {
            self.wanted = e;
            self.stale = true;
        }
    }

    /// The swapchain's current size.
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// The swapchain's format.
    pub fn format(&self) -> vk::Format {
        self.format
    }

    /// The present mode in use.
    pub fn present_mode(&self) -> vk::PresentModeKHR {
        self.mode
    }

    /// How many times the swapchain was built (1 after creation; +1 per resize or
    /// out-of-date/suboptimal rebuild).
    pub fn rebuilds(&self) -> u32 {
        self.rebuilds
    }

    /// Whether screenshots can be taken (the surface allows `TRANSFER_SRC` on its images).
    pub fn can_capture(&self) -> bool {
        self.can_capture
    }

    fn rebuild(&mut self) -> Result<()> {
        self.ctx.wait_idle()?;
        let sh = &self.ctx.0;
        // SAFETY: the surface is this presenter's, on the context's instance and physical device.
        let caps = unsafe { self.surface_fn.get_physical_device_surface_capabilities(sh.physical, self.surface) }
            .vk("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: self.wanted.width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: self.wanted.height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            // Minimised: keep the old swapchain and try again on the next frame.
            self.extent = extent;
            return Ok(());
        }
        // SAFETY: as above.
        let formats = unsafe { self.surface_fn.get_physical_device_surface_formats(sh.physical, self.surface) }
            .vk("vkGetPhysicalDeviceSurfaceFormatsKHR")?;
        // dermis's final pass writes sRGB-encoded values, so it wants a UNORM image that the
        // window system reads as sRGB.
        let format = [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM]
            .into_iter()
            .find_map(|f| {
                formats.iter().find(|s| s.format == f && s.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR).copied()
            })
            .ok_or_else(|| {
                Error::Unsupported(format!("no B8G8R8A8/R8G8B8A8 UNORM sRGB surface format among {formats:?}"))
            })?;
        // SAFETY: as above.
        let modes = unsafe { self.surface_fn.get_physical_device_surface_present_modes(sh.physical, self.surface) }
            .vk("vkGetPhysicalDeviceSurfacePresentModesKHR")?;
        let mode = if self.desc.vsync {
            vk::PresentModeKHR::FIFO
        } else {
            [vk::PresentModeKHR::MAILBOX, vk::PresentModeKHR::IMMEDIATE]
                .into_iter()
                .find(|m| modes.contains(m))
                .unwrap_or(vk::PresentModeKHR::FIFO)
        };
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        self.can_capture = caps.supported_usage_flags.contains(vk::ImageUsageFlags::TRANSFER_SRC);
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
            | if self.can_capture { vk::ImageUsageFlags::TRANSFER_SRC } else { vk::ImageUsageFlags::empty() };
        let alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|a| caps.supported_composite_alpha.contains(*a))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let old = self.swapchain;
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(mode)
            .clipped(true)
            .old_swapchain(old);
        // SAFETY: the device is idle, so nothing uses the old swapchain's images or views.
        let swapchain = unsafe { self.swapchain_fn.create_swapchain(&info, None) }.vk("vkCreateSwapchainKHR")?;
        let d = self.ctx.device();
        // SAFETY: the device is idle (waited above), so nothing uses the old views, semaphores or
        // swapchain.
        unsafe {
            for v in self.views.drain(..) {
                d.destroy_image_view(v, None);
            }
            for s in self.rendered.drain(..) {
                d.destroy_semaphore(s, None);
            }
            if old != vk::SwapchainKHR::null() {
                self.swapchain_fn.destroy_swapchain(old, None);
            }
        }
        self.swapchain = swapchain;
        self.ctx.name(swapchain, "dermis.present.swapchain");
        // SAFETY: `swapchain` was just created.
        self.images = unsafe { self.swapchain_fn.get_swapchain_images(swapchain) }.vk("vkGetSwapchainImagesKHR")?;
        for (i, &img) in self.images.iter().enumerate() {
            self.ctx.name(img, &format!("dermis.present.swapchain_image{i}"));
            let view_info = vk::ImageViewCreateInfo::default()
                .image(img)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format.format)
                .subresource_range(super::resources::subresource(vk::ImageAspectFlags::COLOR));
            // SAFETY: `img` belongs to the new swapchain; `view_info` describes a view of all of it
            // in its format.
            let view = unsafe { d.create_image_view(&view_info, None) }.vk("vkCreateImageView")?;
            self.ctx.name(view, &format!("dermis.present.swapchain_image{i}.view"));
            self.views.push(view);
            let sem =
                // SAFETY: the device is valid; a semaphore needs nothing else.
                unsafe { d.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }.vk("vkCreateSemaphore")?;
            self.ctx.name(sem, &format!("dermis.present.swapchain_image{i}.rendered"));
            self.rendered.push(sem);
        }
        if extent != self.extent || self.slots.iter().any(|s| s.depth.extent != extent) {
            for (i, s) in self.slots.iter_mut().enumerate() {
                s.depth = Image::new(
                    &self.ctx,
                    &format!("dermis.present.frame{i}.depth"),
                    ImageKind::Depth,
                    self.desc.depth_format,
                    extent.width,
                    extent.height,
                )?;
            }
        }
        self.format = format.format;
        self.extent = extent;
        self.mode = mode;
        self.stale = false;
        self.rebuilds += 1;
        log::info!("swapchain {}x{} {:?} {:?}, {} images", extent.width, extent.height, format.format, mode, count);
        Ok(())
    }

    /// Waits for the next slot's previous frame, acquires an image and begins the slot's
    /// command buffer. `None`: no frame this time (the window is minimised, or the swapchain
    /// was out of date and is rebuilt on the next call).
    pub fn begin_frame(&mut self) -> Result<Option<Frame>> {
        if self.stale {
            self.rebuild()?;
        }
        if self.stale || self.extent.width == 0 || self.extent.height == 0 {
            self.stale = true;
            return Ok(None);
        }
        let slot = self.next;
        let d = self.ctx.device();
        let s = &self.slots[slot];
        // SAFETY: the fence is ours; waiting has no other precondition.
        unsafe { d.wait_for_fences(&[s.fence], true, u64::MAX) }.vk("vkWaitForFences")?;
        let acquired =
            // SAFETY: the swapchain is current and `s.acquired` unsignalled: the slot's last
            // submit, which waited on it, has finished (the fence above).
            unsafe { self.swapchain_fn.acquire_next_image(self.swapchain, u64::MAX, s.acquired, vk::Fence::null()) };
        let index = match acquired {
            Ok((i, suboptimal)) => {
                // The image is acquired and the semaphore will signal: use it, rebuild after.
                self.stale |= suboptimal;
                i
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.stale = true;
                return Ok(None);
            }
            Err(e) => return Err(Error::from_vk("vkAcquireNextImageKHR", e)),
        };
        // SAFETY: the slot's fence signalled, so its command buffer is no longer executing.
        unsafe {
            d.reset_command_buffer(s.cmd, vk::CommandBufferResetFlags::empty()).vk("vkResetCommandBuffer")?;
            let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            d.begin_command_buffer(s.cmd, &begin).vk("vkBeginCommandBuffer")?;
        }
        // SAFETY: the swapchain image and its view live until the swapchain is rebuilt or the
        // presenter dropped, both of which wait for every slot's fence first; the depth image
        // is this slot's, replaced only after the same wait. Formats and sizes are theirs.
        let (color, depth) = unsafe {
            (
                HostImage::from_raw(self.images[index as usize], self.views[index as usize], self.format, self.extent),
                HostImage::from_raw(s.depth.raw(), s.depth.view(), self.desc.depth_format, s.depth.extent),
            )
        };
        Ok(Some(Frame { slot, image_index: index, color, depth }))
    }

    /// The command buffer of `frame`, in the recording state.
    pub fn cmd(&self, frame: &Frame) -> Cmd<'_> {
        Cmd { ctx: &self.ctx, raw: self.slots[frame.slot].cmd }
    }

    /// Ends `frame`'s command buffer (after copying the image out when `capture` is set and
    /// [`Presenter::can_capture`]), submits it and presents the image.
    pub fn end_frame(&mut self, frame: Frame, capture: bool) -> Result<()> {
        let capture = capture && self.can_capture;
        let e = frame.extent();
        if capture {
            let size = e.width as u64 * e.height as u64 * 4;
            let fits = matches!(&self.slots[frame.slot].capture, Some((b, ..)) if b.size >= size);
            if !fits {
                let name = format!("dermis.present.frame{}.capture", frame.slot);
                let b =
                    Buffer::new(&self.ctx, &name, size, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
                self.slots[frame.slot].capture = Some((b, e, frame.color.format(), false));
            }
        }
        let d = self.ctx.device();
        let s = &mut self.slots[frame.slot];
        let cmd = s.cmd;
        let aspect = vk::ImageAspectFlags::COLOR;
        let barrier = |from, to| {
            let b = [image_barrier(frame.color.raw(), aspect, from, to)];
            // SAFETY: the command buffer is recording and the image is the acquired one.
            unsafe { d.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&b)) };
        };
        if capture {
            let (buf, ..) = s.capture.as_ref().expect("made above");
            barrier(Access::ColorAttachment, Access::TransferSrc);
            let region = [vk::BufferImageCopy::default()
                .image_subresource(vk::ImageSubresourceLayers {
                    aspect_mask: aspect,
                    mip_level: 0,
                    base_array_layer: 0,
                    layer_count: 1,
                })
                .image_extent(vk::Extent3D { width: e.width, height: e.height, depth: 1 })];
            // SAFETY: `s.cmd` is recording (begun in `begin_frame`); the image is the acquired one,
            // moved to TRANSFER_SRC by the barrier above, and the buffer holds `e` RGBA8 pixels
            // (checked when it was made).
            unsafe {
                d.cmd_copy_image_to_buffer(
                    s.cmd,
                    frame.color.raw(),
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    buf.raw(),
                    &region,
                )
            };
            // The host reads the buffer after the fence: make the copy's writes host-visible.
            let mb = [vk::MemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)];
            // SAFETY: `s.cmd` is recording; a memory barrier names no object.
            unsafe { d.cmd_pipeline_barrier2(s.cmd, &vk::DependencyInfo::default().memory_barriers(&mb)) };
            barrier(Access::TransferSrc, Access::Present);
            let (_, extent, format, pending) = s.capture.as_mut().expect("made above");
            (*extent, *format, *pending) = (e, frame.color.format(), true);
        } else {
            barrier(Access::ColorAttachment, Access::Present);
        }
        // SAFETY: `s.cmd` is recording and outside any rendering.
        unsafe { d.end_command_buffer(s.cmd) }.vk("vkEndCommandBuffer")?;
        let rendered = self.rendered[frame.image_index as usize];
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(s.acquired)
            .stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)];
        let signals =
            [vk::SemaphoreSubmitInfo::default().semaphore(rendered).stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(s.cmd)];
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .command_buffer_infos(&cbs)
            .signal_semaphore_infos(&signals)];
        let swapchains = [self.swapchain];
        let indices = [frame.image_index];
        let wait_present = [rendered];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&wait_present)
            .swapchains(&swapchains)
            .image_indices(&indices);
        let presented = {
            let _q = self.ctx.lock_queue();
            // SAFETY: the fence is unsignalled only once the submit owns it; everything the
            // command buffer refers to outlives it (the caller keeps dermis's objects alive
            // until the slot comes round, and the presenter's until its fence is waited on).
            unsafe {
                d.reset_fences(&[s.fence]).vk("vkResetFences")?;
                d.queue_submit2(self.ctx.0.queue, &submit, s.fence).vk("vkQueueSubmit2")?;
                self.swapchain_fn.queue_present(self.ctx.0.queue, &present)
            }
        };
        self.next = (self.next + 1) % self.slots.len();
        match presented {
            Ok(suboptimal) => self.stale |= suboptimal,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.stale = true,
            Err(e) => return Err(Error::from_vk("vkQueuePresentKHR", e)),
        }
        Ok(())
    }

    /// The screenshot of the last frame presented with `capture`, once its GPU work is done
    /// (this waits for it). `None` if no screenshot is pending.
    pub fn take_capture(&mut self) -> Result<Option<Capture>> {
        let d = self.ctx.device();
        for s in &mut self.slots {
            let Some((buf, extent, format, pending)) = s.capture.as_mut() else { continue };
            if !*pending {
                continue;
            }
            // SAFETY: the fence is this presenter's.
            unsafe { d.wait_for_fences(&[s.fence], true, u64::MAX) }.vk("vkWaitForFences")?;
            *pending = false;
            let n = extent.width as usize * extent.height as usize * 4;
            let mut rgba = buf.read()?[..n].to_vec();
            if *format == vk::Format::B8G8R8A8_UNORM {
                for px in rgba.chunks_exact_mut(4) {
                    px.swap(0, 2);
                }
            }
            return Ok(Some(Capture { width: extent.width, height: extent.height, rgba }));
        }
        Ok(None)
    }
}

impl Drop for Presenter {
    fn drop(&mut self) {
        let _ = self.ctx.wait_idle();
        let d = self.ctx.device();
        // SAFETY: the device is idle; every object here was created by this presenter.
        unsafe {
            for s in &self.slots {
                d.destroy_fence(s.fence, None);
                d.destroy_semaphore(s.acquired, None);
            }
            d.destroy_command_pool(self.pool, None);
            for &v in &self.views {
                d.destroy_image_view(v, None);
            }
            for &s in &self.rendered {
                d.destroy_semaphore(s, None);
            }
            if self.swapchain != vk::SwapchainKHR::null() {
                self.swapchain_fn.destroy_swapchain(self.swapchain, None);
            }
            self.surface_fn.destroy_surface(self.surface, None);
        }
    }
}
