//! [`Cmd`]: safe recording into a command buffer. Its methods take dermis's own wrapper
//! objects, whose lifetimes guarantee the handles are valid while recorded, or a host's
//! [`HostImage`], whose handles the host vouched for in the unsafe [`HostImage::from_raw`].
//! No method takes a raw handle: a null or stale handle cannot reach Vulkan from safe code.
//!
//! Every object recorded must outlive the command buffer's execution: dermis keeps its own
//! until the slot's fence (deferred deletion, `renderer::Retired`), a host keeps its images
//! (the contract of [`HostImage::from_raw`]).

use ash::vk;

use super::barrier::{image_barrier, Access};
use super::pipeline::{BindingKind, Pipeline};
use super::query::TimestampPool;
use super::resources::{Attachment, Buffer, HostImage, Image, Sampler};
use super::Context;

/// A command buffer in the recording state.
pub struct Cmd<'a> {
    pub(crate) ctx: &'a Context,
    pub(crate) raw: vk::CommandBuffer,
}

/// How an attachment starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Load {
    /// Clear to a colour.
    Clear([f32; 4]),
    /// Clear depth to a value.
    ClearDepth(f32),
    /// Keep the contents.
    Load,
}

/// One descriptor for [`Cmd::push_bindings`]: binding number is its index.
pub enum Bind<'b> {
    /// An image and its sampler, in `SHADER_READ_ONLY_OPTIMAL`.
    Sampled(&'b Image, &'b Sampler),
    /// A uniform buffer (whole range).
    Uniform(&'b Buffer),
    /// A storage buffer (whole range).
    Storage(&'b Buffer),
}

/// An image barrier request: `image` goes from `from` to `to`.
pub struct Transition<'b> {
    /// The image.
    pub image: &'b Image,
    /// Its last use.
    pub from: Access,
    /// Its next use.
    pub to: Access,
}

impl<'a> Cmd<'a> {
    /// Wraps a host's command buffer.
    ///
    /// # Safety
    /// `raw` must be a primary command buffer of `ctx`'s device in the recording state, from a
    /// pool of `ctx.queue_family()`, and not recorded into by anyone else while this `Cmd`
    /// lives. Every object recorded through it must outlive the buffer's execution.
    pub unsafe fn from_raw(ctx: &'a Context, raw: vk::CommandBuffer) -> Self {
        Cmd { ctx, raw }
    }

    /// The raw handle.
    pub fn raw(&self) -> vk::CommandBuffer {
        self.raw
    }

    fn d(&self) -> &ash::Device {
        self.ctx.device()
    }

    /// Records image barriers for a batch of transitions.
    pub fn barriers(&self, transitions: &[Transition<'_>]) {
        let b: Vec<_> = transitions
            .iter()
            .map(|t| {
                t.image.set_state(t.to);
                image_barrier(t.image.raw(), t.image.aspect, t.from, t.to)
            })
            .collect();
        self.raw_image_barriers(&b);
    }

    /// Moves each image from the use its tracked state says ([`Image::state`]) to `to`,
    /// keeping its contents, and records the new state. Passes call this for every image
    /// they read or write: it is their declaration of what they use and how. A read followed
    /// by the same read in the same layout needs no barrier and gets none.
    pub fn transition(&self, images: &[(&Image, Access)]) {
        self.tracked(images, false);
    }

    /// As [`Cmd::transition`] for images about to be overwritten whole: the old contents
    /// are dropped (old layout UNDEFINED), after their last use has finished.
    pub fn discard(&self, images: &[(&Image, Access)]) {
        self.tracked(images, true);
    }

    fn tracked(&self, images: &[(&Image, Access)], discard: bool) {
        let b: Vec<_> = images
            .iter()
            .filter_map(|&(img, to)| {
                let from = img.state();
                img.set_state(to);
                if !discard && from == to && !from.writes() {
                    return None;
                }
                let mut b = image_barrier(img.raw(), img.aspect, from, to);
                if discard {
                    b = b.old_layout(vk::ImageLayout::UNDEFINED);
                }
                Some(b)
            })
            .collect();
        self.raw_image_barriers(&b);
    }

    /// Barrier on a host image (embedding) between two uses the host stated: a host's
    /// images have no tracked state in dermis.
    pub fn host_image_barrier(&self, image: &HostImage, from: Access, to: Access) {
        self.raw_image_barriers(&[image_barrier(image.raw(), image.aspect(), from, to)]);
    }

    fn raw_image_barriers(&self, b: &[vk::ImageMemoryBarrier2<'_>]) {
        if b.is_empty() {
            return;
        }
        let dep = vk::DependencyInfo::default().image_memory_barriers(b);
        // SAFETY: `self.raw` is recording (the contract of `Cmd`); the images are dermis's,
        // borrowed for the call and kept to the fence, or `HostImage`s the host vouched for.
        unsafe { self.d().cmd_pipeline_barrier2(self.raw, &dep) };
    }

    /// A global memory barrier between two stage/access sets (buffers).
    pub fn memory_barrier(
        &self,
        src: (vk::PipelineStageFlags2, vk::AccessFlags2),
        dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
    ) {
        let mb = [vk::MemoryBarrier2::default()
            .src_stage_mask(src.0)
            .src_access_mask(src.1)
            .dst_stage_mask(dst.0)
            .dst_access_mask(dst.1)];
        let dep = vk::DependencyInfo::default().memory_barriers(&mb);
        // SAFETY: `self.raw` is recording; a memory barrier names no object.
        unsafe { self.d().cmd_pipeline_barrier2(self.raw, &dep) };
    }

    /// Begins dynamic rendering on dermis images. Sets viewport and scissor to the extent.
    pub fn begin_rendering(&self, colors: &[(&Image, Load)], depth: Option<(&Image, Load, bool)>) {
        let extent = colors.first().map(|c| c.0.extent).or(depth.map(|d| d.0.extent)).expect("an attachment");
        let c: Vec<_> = colors.iter().map(|(img, l)| (Attachment::Image(img), *l)).collect();
        let dd = depth.map(|(img, l, store)| (Attachment::Image(img), l, store));
        self.begin_rendering_views(extent, &c, dd);
    }

    /// Begins dynamic rendering on attachments that may be the host's (render targets).
    /// Layouts are the attachment-optimal ones of [`Access::ColorAttachment`] /
    /// [`Access::DepthAttachment`] (the depth one read-only when it is not stored).
    pub fn begin_rendering_views(
        &self,
        extent: vk::Extent2D,
        colors: &[(Attachment<'_>, Load)],
        depth: Option<(Attachment<'_>, Load, bool)>,
    ) {
        let color_infos: Vec<_> = colors
            .iter()
            .map(|(view, l)| {
                let (op, clear) = match l {
                    Load::Clear(c) => (vk::AttachmentLoadOp::CLEAR, *c),
                    _ => (vk::AttachmentLoadOp::LOAD, [0.0; 4]),
                };
                vk::RenderingAttachmentInfo::default()
                    .image_view(view.view())
                    .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                    .load_op(op)
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: clear } })
            })
            .collect();
        let depth_info = depth.map(|(view, l, store)| {
            let (op, clear, layout) = match l {
                Load::ClearDepth(z) => (vk::AttachmentLoadOp::CLEAR, z, vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL),
                _ if !store => (vk::AttachmentLoadOp::LOAD, 0.0, vk::ImageLayout::DEPTH_READ_ONLY_OPTIMAL),
                _ => (vk::AttachmentLoadOp::LOAD, 0.0, vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL),
            };
            vk::RenderingAttachmentInfo::default()
                .image_view(view.view())
                .image_layout(layout)
                .load_op(op)
                .store_op(if store { vk::AttachmentStoreOp::STORE } else { vk::AttachmentStoreOp::NONE })
                .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: clear, stencil: 0 } })
        });
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
        let mut info = vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&color_infos);
        if let Some(d) = depth_info.as_ref() {
            info = info.depth_attachment(d);
        }
        // SAFETY: `self.raw` is recording; the views are dermis's (borrowed) or a host's
        // (vouched for); their layouts are the ones the barriers before this left them in.
        unsafe {
            self.d().cmd_begin_rendering(self.raw, &info);
            self.d().cmd_set_viewport(
                self.raw,
                0,
                &[vk::Viewport {
                    x: 0.0,
                    y: 0.0,
                    width: extent.width as f32,
                    height: extent.height as f32,
                    min_depth: 0.0,
                    max_depth: 1.0,
                }],
            );
            self.d().cmd_set_scissor(self.raw, 0, &[area]);
        }
    }

    /// Ends dynamic rendering.
    pub fn end_rendering(&self) {
        // SAFETY: `self.raw` is recording, inside a rendering begun through this `Cmd`.
        unsafe { self.d().cmd_end_rendering(self.raw) };
    }

    /// Binds a graphics pipeline.
    pub fn bind_pipeline(&self, p: &Pipeline) {
        // SAFETY: `self.raw` is recording; the pipeline is borrowed and kept to the fence.
        unsafe { self.d().cmd_bind_pipeline(self.raw, vk::PipelineBindPoint::GRAPHICS, p.raw) };
    }

    /// Pushes constants (must match the pipeline's push-constant size).
    pub fn push_constants(&self, p: &Pipeline, data: &[u8]) {
        assert!(data.len() as u32 <= p.push_constant_size, "push constants larger than the pipeline's range");
        // SAFETY: `self.raw` is recording; the size fits the layout's range (asserted above).
        unsafe {
            self.d().cmd_push_constants(
                self.raw,
                p.layout,
                vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                0,
                data,
            )
        };
    }

    /// Pushes the pipeline's descriptors. `binds[i]` goes to binding `i`.
    pub fn push_bindings(&self, p: &Pipeline, binds: &[Bind<'_>]) {
        assert_eq!(binds.len(), p.bindings.len(), "binding count must match the pipeline");
        let mut images = Vec::with_capacity(binds.len());
        let mut buffers = Vec::with_capacity(binds.len());
        for b in binds {
            match b {
                Bind::Sampled(img, s) => images.push(
                    vk::DescriptorImageInfo::default()
                        .image_view(img.view())
                        .sampler(s.raw())
                        .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
                ),
                Bind::Uniform(b) | Bind::Storage(b) => {
                    buffers.push(vk::DescriptorBufferInfo::default().buffer(b.raw()).offset(0).range(vk::WHOLE_SIZE))
                }
            }
        }
        let (mut ii, mut bi) = (0, 0);
        let writes: Vec<_> = binds
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let w = vk::WriteDescriptorSet::default().dst_binding(i as u32).descriptor_count(1);
                match (b, p.bindings[i]) {
                    (Bind::Sampled(..), BindingKind::SampledImage) => {
                        ii += 1;
                        w.descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                            .image_info(std::slice::from_ref(&images[ii - 1]))
                    }
                    (Bind::Uniform(_), BindingKind::Uniform) => {
                        bi += 1;
                        w.descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                            .buffer_info(std::slice::from_ref(&buffers[bi - 1]))
                    }
                    (Bind::Storage(_), BindingKind::Storage) => {
                        bi += 1;
                        w.descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                            .buffer_info(std::slice::from_ref(&buffers[bi - 1]))
                    }
                    _ => panic!("binding {i} does not match the pipeline's layout"),
                }
            })
            .collect();
        // SAFETY: `self.raw` is recording; the writes match the pipeline's layout (checked
        // above) and name resources borrowed for the call, kept to the fence (ownership rule).
        unsafe {
            self.ctx.0.push_descriptor.cmd_push_descriptor_set(
                self.raw,
                vk::PipelineBindPoint::GRAPHICS,
                p.layout,
                0,
                &writes,
            )
        };
    }

    /// Binds a vertex buffer at binding 0 and a u32 index buffer.
    pub fn bind_mesh(&self, vertices: &Buffer, indices: &Buffer) {
        // SAFETY: `self.raw` is recording; the buffers are borrowed and kept to the fence.
        unsafe {
            self.d().cmd_bind_vertex_buffers(self.raw, 0, &[vertices.raw()], &[0]);
            self.d().cmd_bind_index_buffer(self.raw, indices.raw(), 0, vk::IndexType::UINT32);
        }
    }

    /// Sets the dynamic depth bias.
    pub fn set_depth_bias(&self, constant: f32, slope: f32) {
        // SAFETY: `self.raw` is recording; plain state, no object.
        unsafe { self.d().cmd_set_depth_bias(self.raw, constant, 0.0, slope) };
    }

    /// Restricts drawing to `rect` (viewport and scissor), inside a rendering begun with
    /// [`Cmd::begin_rendering_views`].
    pub fn set_viewport_scissor(&self, rect: vk::Rect2D) {
        let vp = vk::Viewport {
            x: rect.offset.x as f32,
            y: rect.offset.y as f32,
            width: rect.extent.width as f32,
            height: rect.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        // SAFETY: dynamic viewport/scissor state is set on every dermis pipeline.
        unsafe {
            self.d().cmd_set_viewport(self.raw, 0, &[vp]);
            self.d().cmd_set_scissor(self.raw, 0, &[rect]);
        }
    }

    /// Non-indexed draw.
    pub fn draw(&self, vertices: u32) {
        // SAFETY: `self.raw` is recording; what the draw reads was bound through this `Cmd`.
        unsafe { self.d().cmd_draw(self.raw, vertices, 1, 0, 0) };
    }

    /// Indexed draw.
    pub fn draw_indexed(&self, indices: u32) {
        // SAFETY: `self.raw` is recording; what the draw reads was bound through this `Cmd`.
        unsafe { self.d().cmd_draw_indexed(self.raw, indices, 1, 0, 0, 0) };
    }

    /// Copies bytes between buffers.
    pub fn copy_buffer(&self, src: &Buffer, dst: &Buffer, size: u64) {
        assert!(size <= src.size && size <= dst.size, "copy larger than its buffers");
        // SAFETY: `self.raw` is recording; both buffers are borrowed, kept to the fence, and
        // hold `size` bytes (asserted above).
        unsafe {
            self.d().cmd_copy_buffer(
                self.raw,
                src.raw(),
                dst.raw(),
                &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size }],
            )
        };
    }

    /// Copies an image in `TRANSFER_SRC_OPTIMAL` to a buffer, tightly packed.
    pub fn copy_image_to_buffer(&self, src: &Image, dst: &Buffer) {
        let region = image_region(src);
        assert!(image_bytes(src) <= dst.size, "{} does not fit its readback buffer", src.name());
        // SAFETY: `self.raw` is recording; both objects are borrowed and kept to the fence, and
        // the buffer holds the whole image (asserted above).
        unsafe {
            self.d().cmd_copy_image_to_buffer(
                self.raw,
                src.raw(),
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst.raw(),
                &[region],
            )
        };
    }

    /// Copies a tightly packed buffer into an image in `TRANSFER_DST_OPTIMAL`.
    pub fn copy_buffer_to_image(&self, src: &Buffer, dst: &Image) {
        let region = image_region(dst);
        assert!(image_bytes(dst) <= src.size, "the upload buffer is smaller than {}", dst.name());
        // SAFETY: `self.raw` is recording; both objects are borrowed and kept to the fence, and
        // the buffer holds the whole image (asserted above).
        unsafe {
            self.d().cmd_copy_buffer_to_image(
                self.raw,
                src.raw(),
                dst.raw(),
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
    }

    /// Copies all of `src` (in `TRANSFER_SRC_OPTIMAL`) into `dst` (in `TRANSFER_DST_OPTIMAL`),
    /// two images of the same size and format.
    pub fn copy_image(&self, src: &Image, dst: &Image) {
        assert!(
            src.extent == dst.extent && src.format == dst.format && src.aspect == dst.aspect,
            "{} and {} differ in size or format",
            src.name(),
            dst.name()
        );
        let layers =
            vk::ImageSubresourceLayers { aspect_mask: src.aspect, mip_level: 0, base_array_layer: 0, layer_count: 1 };
        let region = vk::ImageCopy {
            src_subresource: layers,
            src_offset: vk::Offset3D::default(),
            dst_subresource: layers,
            dst_offset: vk::Offset3D::default(),
            extent: vk::Extent3D { width: src.extent.width, height: src.extent.height, depth: 1 },
        };
        // SAFETY: `self.raw` is recording; both images are borrowed and kept to the fence, and
        // they have the same size, format and aspect (asserted above).
        unsafe {
            self.d().cmd_copy_image(
                self.raw,
                src.raw(),
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst.raw(),
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
    }

    /// Clears a colour image in `TRANSFER_DST_OPTIMAL` (used to poison outputs in tests).
    pub fn clear_color(&self, img: &Image, value: [f32; 4]) {
        let c = vk::ClearColorValue { float32: value };
        // SAFETY: `self.raw` is recording; the image is borrowed and kept to the fence.
        unsafe {
            self.d().cmd_clear_color_image(
                self.raw,
                img.raw(),
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &c,
                &[super::resources::subresource(img.aspect)],
            )
        };
    }

    /// Clears a depth image in `TRANSFER_DST_OPTIMAL`.
    pub fn clear_depth(&self, img: &Image, depth: f32) {
        let c = vk::ClearDepthStencilValue { depth, stencil: 0 };
        // SAFETY: `self.raw` is recording; the image is borrowed and kept to the fence.
        unsafe {
            self.d().cmd_clear_depth_stencil_image(
                self.raw,
                img.raw(),
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &c,
                &[super::resources::subresource(img.aspect)],
            )
        };
    }

    /// Resets a range of timestamp queries.
    pub fn reset_queries(&self, pool: &TimestampPool, first: u32, count: u32) {
        pool.check_range(first, count);
        // SAFETY: `self.raw` is recording; the pool is borrowed and kept to the fence, and the
        // range is inside it (checked above).
        unsafe { self.d().cmd_reset_query_pool(self.raw, pool.raw, first, count) };
    }

    /// Writes a timestamp after all prior work reaches `stage`.
    pub fn timestamp(&self, pool: &TimestampPool, index: u32, stage: vk::PipelineStageFlags2) {
        pool.check_range(index, 1);
        // SAFETY: `self.raw` is recording; the pool is borrowed and kept to the fence, and the
        // query is inside it (checked above).
        unsafe { self.d().cmd_write_timestamp2(self.raw, stage, pool.raw, index) };
    }

    /// Opens a debug-utils label region (no-op without debug utils).
    pub fn begin_label(&self, name: &str) {
        if let Some(dd) = &self.ctx.0.debug_device {
            let Ok(n) = std::ffi::CString::new(name) else { return };
            let l = vk::DebugUtilsLabelEXT::default().label_name(&n);
            // SAFETY: `self.raw` is recording; the label's string lives for the call.
            unsafe { dd.cmd_begin_debug_utils_label(self.raw, &l) };
        }
    }

    /// Closes the label region opened by [`Cmd::begin_label`].
    pub fn end_label(&self) {
        if let Some(dd) = &self.ctx.0.debug_device {
            // SAFETY: `self.raw` is recording; the caller opened the region it closes.
            unsafe { dd.cmd_end_debug_utils_label(self.raw) };
        }
    }
}

/// Bytes of a tightly packed copy of `img` (a format dermis does not know: panics, as no
/// copy of it could be checked).
fn image_bytes(img: &Image) -> u64 {
    let (texel, _) = super::format_info(img.format).expect("a format dermis knows the texel size of");
    texel as u64 * img.extent.width as u64 * img.extent.height as u64
}

fn image_region(img: &Image) -> vk::BufferImageCopy {
    vk::BufferImageCopy {
        buffer_offset: 0,
        buffer_row_length: 0,
        buffer_image_height: 0,
        image_subresource: vk::ImageSubresourceLayers {
            aspect_mask: img.aspect,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        },
        image_offset: vk::Offset3D::default(),
        image_extent: vk::Extent3D { width: img.extent.width, height: img.extent.height, depth: 1 },
    }
}
