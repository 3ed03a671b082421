//! Images, buffers and samplers. Each holds a [`Context`] clone, is named through debug
//! utils, owns one gpu-allocator allocation and frees it in `Drop`.
//!
//! Ownership rule: a resource is destroyed when its wrapper is dropped. The caller must
//! make sure the GPU has finished with it first; the renderer does so by dropping frame
//! resources only after their frame's fence (see `renderer::Retired`).

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::{Access, Context};
use crate::error::{Result, VkResultExt};

/// What an image is for: decides usage flags, aspect and view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageKind {
    /// Colour render target that is also sampled and read back.
    ColorTarget,
    /// Depth attachment; also sampled (shadow maps) and read back.
    Depth,
    /// Sampled texture uploaded from the host.
    Texture,
}

/// A 2-D image with one mip level and one view.
pub struct Image {
    ctx: Context,
    raw: vk::Image,
    view: vk::ImageView,
    allocation: Option<(u64, Allocation)>,
    // Read-only outside the crate ([`Image::format`] and so on): copies and views are
    // recorded from them, so safe code must not be able to change them.
    pub(crate) format: vk::Format,
    pub(crate) extent: vk::Extent2D,
    pub(crate) aspect: vk::ImageAspectFlags,
    name: String,
    /// The use the last recorded barrier left it in (see [`Image::state`]).
    state: std::sync::Mutex<Access>,
}

impl Image {
    /// Creates an image in device memory.
    pub fn new(
        ctx: &Context,
        name: &str,
        kind: ImageKind,
        format: vk::Format,
        width: u32,
        height: u32,
    ) -> Result<Self> {
        let limit = ctx.properties().limits.max_image_dimension2_d;
        if width == 0 || height == 0 || width > limit || height > limit {
            return Err(crate::Error::invalid(
                "image size",
                format!("{name}: {width}x{height} is outside 1..={limit} (the device's maxImageDimension2D)"),
            ));
        }
        let (usage, aspect) = match kind {
            ImageKind::ColorTarget => (
                vk::ImageUsageFlags::COLOR_ATTACHMENT
                    | vk::ImageUsageFlags::SAMPLED
                    | vk::ImageUsageFlags::TRANSFER_SRC
                    | vk::ImageUsageFlags::TRANSFER_DST,
                vk::ImageAspectFlags::COLOR,
            ),
            ImageKind::Depth => (
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                    | vk::ImageUsageFlags::SAMPLED
                    | vk::ImageUsageFlags::TRANSFER_SRC
                    | vk::ImageUsageFlags::TRANSFER_DST,
                vk::ImageAspectFlags::DEPTH,
            ),
            ImageKind::Texture => (
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
                vk::ImageAspectFlags::COLOR,
            ),
        };
        let d = ctx.device();
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D { width, height, depth: 1 })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info.
        let raw = unsafe { d.create_image(&info, None) }.vk("vkCreateImage")?;
        let mut img = Image {
            ctx: ctx.clone(),
            raw,
            view: vk::ImageView::null(),
            allocation: None,
            format,
            extent: vk::Extent2D { width, height },
            aspect,
            name: name.to_string(),
            state: std::sync::Mutex::new(Access::Undefined),
        };
        // SAFETY: `raw` was just created on this device.
        let req = unsafe { d.get_image_memory_requirements(raw) };
        let (id, alloc) = ctx.allocate(&AllocationCreateDesc {
            name,
            requirements: req,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the memory fits the image's requirements; both are fresh.
        let bound = unsafe { d.bind_image_memory(raw, alloc.memory(), alloc.offset()) };
        img.allocation = Some((id, alloc));
        bound.vk("vkBindImageMemory")?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(subresource(aspect));
        // SAFETY: the image is bound to memory and `view_info` describes a view of all of it.
        img.view = unsafe { d.create_image_view(&view_info, None) }.vk("vkCreateImageView")?;
        ctx.name(raw, name);
        ctx.name(img.view, &format!("{name}.view"));
        Ok(img)
    }

    /// The raw handle (for hosts that sample dermis's images).
    pub fn raw(&self) -> vk::Image {
        self.raw
    }
    /// The image view.
    pub fn view(&self) -> vk::ImageView {
        self.view
    }
    /// The debug name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Pixel format.
    pub fn format(&self) -> vk::Format {
        self.format
    }
    /// Size in texels.
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }
    /// Colour or depth.
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        self.aspect
    }

    /// The use the last barrier recorded through a [`super::Cmd`] left this image in
    /// ([`Access::Undefined`] when new). Barriers take it as their source, so no caller
    /// states an image's previous use. It is the *recorded* state: command buffers must
    /// execute in the order they were recorded, on the one queue dermis was given.
    pub fn state(&self) -> Access {
        *self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn set_state(&self, to: Access) {
        *self.state.lock().unwrap_or_else(|e| e.into_inner()) = to;
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        let d = self.ctx.device();
        // SAFETY: the ownership rule above guarantees the GPU is done with the image.
        unsafe {
            if self.view != vk::ImageView::null() {
                d.destroy_image_view(self.view, None);
            }
            d.destroy_image(self.raw, None);
        }
        if let Some((id, a)) = self.allocation.take() {
            self.ctx.free(id, a);
        }
    }
}

/// An image the host owns (embedding): its handle, a view, format and size. dermis records
/// barriers and rendering on it and never creates or destroys it. Made only by the unsafe
/// [`HostImage::from_raw`], where the host vouches for the handles; after that, recording
/// with it is safe.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HostImage {
    raw: vk::Image,
    view: vk::ImageView,
    format: vk::Format,
    aspect: vk::ImageAspectFlags,
    extent: vk::Extent2D,
}

impl HostImage {
    /// Wraps a host's 2-D image and view. The aspect barriers use follows from `format`:
    /// depth for a depth-only format, depth and stencil for a combined one, colour otherwise.
    ///
    /// # Safety
    /// - `image` is a valid 2-D image of the device of every [`super::Context`] this is
    ///   recorded with, with one mip level and one array layer, of `format` and `extent`,
    ///   and created with the usage of every use dermis is told about (a colour or
    ///   depth/stencil attachment at least).
    /// - `view` is a valid 2-D view of all of `image`, of `format`.
    /// - Both stay valid, and are not destroyed, until every command buffer recorded with
    ///   this `HostImage` (or a copy) has finished executing.
    pub unsafe fn from_raw(image: vk::Image, view: vk::ImageView, format: vk::Format, extent: vk::Extent2D) -> Self {
        HostImage { raw: image, view, format, aspect: aspect_of(format), extent }
    }

    /// The image.
    pub fn raw(&self) -> vk::Image {
        self.raw
    }
    /// Its view.
    pub fn view(&self) -> vk::ImageView {
        self.view
    }
    /// Its format.
    pub fn format(&self) -> vk::Format {
        self.format
    }
    /// The aspect its barriers cover.
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        self.aspect
    }
    /// Its size.
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }
}

/// The aspect a whole-image barrier on an image of `format` covers.
pub fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    use vk::Format as F;
    match format {
        F::D16_UNORM | F::X8_D24_UNORM_PACK32 | F::D32_SFLOAT => vk::ImageAspectFlags::DEPTH,
        F::D16_UNORM_S8_UINT | F::D24_UNORM_S8_UINT | F::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        F::S8_UINT => vk::ImageAspectFlags::STENCIL,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// How a colour format stores values: sRGB-encoded by the hardware on write (`*_SRGB`),
/// floating point (`*_SFLOAT`, `*_UFLOAT_*`), or plain normalized/integer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FormatClass {
    /// The attachment encodes to sRGB on write.
    Srgb,
    /// Floating-point channels (unbounded, linear).
    Float,
    /// Anything else (UNORM and the like).
    Plain,
}

/// The [`FormatClass`] of a colour format.
pub fn format_class(format: vk::Format) -> FormatClass {
    use vk::Format as F;
    match format {
        F::R8_SRGB
        | F::R8G8_SRGB
        | F::R8G8B8_SRGB
        | F::B8G8R8_SRGB
        | F::R8G8B8A8_SRGB
        | F::B8G8R8A8_SRGB
        | F::A8B8G8R8_SRGB_PACK32 => FormatClass::Srgb,
        F::R16_SFLOAT
        | F::R16G16_SFLOAT
        | F::R16G16B16_SFLOAT
        | F::R16G16B16A16_SFLOAT
        | F::R32_SFLOAT
        | F::R32G32_SFLOAT
        | F::R32G32B32_SFLOAT
        | F::R32G32B32A32_SFLOAT
        | F::B10G11R11_UFLOAT_PACK32
        | F::E5B9G9R9_UFLOAT_PACK32 => FormatClass::Float,
        _ => FormatClass::Plain,
    }
}

/// An attachment for [`super::Cmd::begin_rendering_views`]: one of dermis's images or a
/// host's. Both carry the lifetime or the promise that keeps their handles valid.
#[derive(Clone, Copy)]
pub enum Attachment<'b> {
    /// dermis's own.
    Image(&'b Image),
    /// The host's.
    Host(&'b HostImage),
}

impl Attachment<'_> {
    /// The view rendered to.
    pub fn view(&self) -> vk::ImageView {
        match self {
            Attachment::Image(i) => i.view(),
            Attachment::Host(h) => h.view(),
        }
    }
    /// Its format.
    pub fn format(&self) -> vk::Format {
        match self {
            Attachment::Image(i) => i.format,
            Attachment::Host(h) => h.format(),
        }
    }
    /// Its size.
    pub fn extent(&self) -> vk::Extent2D {
        match self {
            Attachment::Image(i) => i.extent,
            Attachment::Host(h) => h.extent(),
        }
    }
}

impl<'b> From<&'b Image> for Attachment<'b> {
    fn from(i: &'b Image) -> Self {
        Attachment::Image(i)
    }
}

impl<'b> From<&'b HostImage> for Attachment<'b> {
    fn from(h: &'b HostImage) -> Self {
        Attachment::Host(h)
    }
}

pub(crate) fn subresource(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// A buffer with its allocation. Host-visible buffers are persistently mapped.
pub struct Buffer {
    ctx: Context,
    raw: vk::Buffer,
    allocation: Option<(u64, Allocation)>,
    // Read-only outside the crate ([`Buffer::size`]): the mapping is sliced by it.
    pub(crate) size: u64,
}

impl Buffer {
    /// Creates a buffer. `location` decides host visibility.
    pub fn new(
        ctx: &Context,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Self> {
        if size == 0 {
            return Err(crate::Error::invalid("buffer size", format!("{name}: zero bytes")));
        }
        let d = ctx.device();
        let info = vk::BufferCreateInfo::default().size(size).usage(usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let raw = unsafe { d.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        let mut buf = Buffer { ctx: ctx.clone(), raw, allocation: None, size };
        // SAFETY: `raw` was just created on this device.
        let req = unsafe { d.get_buffer_memory_requirements(raw) };
        let (id, alloc) = ctx.allocate(&AllocationCreateDesc {
            name,
            requirements: req,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the allocation meets `raw`'s requirements and nothing else is bound to it.
        let bound = unsafe { d.bind_buffer_memory(raw, alloc.memory(), alloc.offset()) };
        buf.allocation = Some((id, alloc));
        bound.vk("vkBindBufferMemory")?;
        ctx.name(raw, name);
        Ok(buf)
    }

    /// A device-local buffer filled with `data` through a staging copy.
    pub fn with_data(ctx: &Context, name: &str, usage: vk::BufferUsageFlags, data: &[u8]) -> Result<Self> {
        let mut staging = Buffer::new(
            ctx,
            &format!("{name}.staging"),
            data.len() as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        staging.write(0, data)?;
        let buf = Buffer::new(
            ctx,
            name,
            data.len() as u64,
            usage | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        ctx.one_shot(|cmd| {
            cmd.copy_buffer(&staging, &buf, data.len() as u64);
            Ok(())
        })?;
        Ok(buf)
    }

    /// Writes bytes into a host-visible buffer. `&mut self`: no slice from
    /// [`Buffer::read`] can be alive meanwhile.
    pub fn write(&mut self, offset: u64, data: &[u8]) -> Result<()> {
        let size = self.size;
        let slice = self.mapped_mut()?;
        let start = offset as usize;
        let end = start.checked_add(data.len()).filter(|e| *e <= slice.len()).ok_or_else(|| {
            crate::Error::invalid("buffer write", format!("{} bytes at {offset} overflow {size} bytes", data.len()))
        })?;
        slice[start..end].copy_from_slice(data);
        Ok(())
    }

    /// Size in bytes.
    pub fn size(&self) -> u64 {
        self.size
    }

    /// Reads a host-visible buffer.
    pub fn read(&self) -> Result<&[u8]> {
        let (_, a) = self.allocation.as_ref().expect("allocated");
        let size = self.size as usize;
        a.mapped_slice()
            .map(|s| &s[..size])
            .ok_or_else(|| crate::Error::invalid("buffer read", "buffer is not host-visible"))
    }

    fn mapped_mut(&mut self) -> Result<&mut [u8]> {
        let (_, a) = self.allocation.as_ref().expect("allocated");
        let ptr = a.mapped_ptr().ok_or_else(|| crate::Error::invalid("buffer write", "buffer is not host-visible"))?;
        // SAFETY: the mapping is `size` bytes long and lives as long as the allocation; the
        // `&mut self` borrow makes this the only reference into it. gpu-allocator maps host
        // memory coherent; callers write only to regions the GPU is not reading (per-frame
        // slot buffers after the slot's fence, staging before submit).
        Ok(unsafe { std::slice::from_raw_parts_mut(ptr.as_ptr() as *mut u8, self.size as usize) })
    }

    /// The raw handle.
    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: see the module's ownership rule.
        unsafe { self.ctx.device().destroy_buffer(self.raw, None) };
        if let Some((id, a)) = self.allocation.take() {
            self.ctx.free(id, a);
        }
    }
}

/// Filtering for a [`Sampler`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    /// Bilinear, clamp to edge.
    Linear,
    /// Nearest, clamp to edge.
    Nearest,
    /// Raw depths for PCF by `textureGather` (the shader compares them), nearest (a depth
    /// format need not filter; a gather takes the bilinear footprint whatever the filter),
    /// clamp to a white (unshadowed) border.
    ShadowDepth,
    /// Bilinear, repeat (material textures).
    LinearRepeat,
}

/// A sampler.
pub struct Sampler {
    ctx: Context,
    raw: vk::Sampler,
}

impl Sampler {
    /// Creates a sampler.
    pub fn new(ctx: &Context, name: &str, filter: Filter) -> Result<Self> {
        let (f, mode) = match filter {
            Filter::Linear => (vk::Filter::LINEAR, vk::SamplerAddressMode::CLAMP_TO_EDGE),
            Filter::Nearest | Filter::ShadowDepth => (vk::Filter::NEAREST, vk::SamplerAddressMode::CLAMP_TO_EDGE),
            Filter::LinearRepeat => (vk::Filter::LINEAR, vk::SamplerAddressMode::REPEAT),
        };
        let mut info = vk::SamplerCreateInfo::default()
            .mag_filter(f)
            .min_filter(f)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(mode)
            .address_mode_v(mode)
            .address_mode_w(mode)
            .max_lod(0.0);
        if filter == Filter::ShadowDepth {
            info = info
                .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_BORDER)
                .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_BORDER)
                .border_color(vk::BorderColor::FLOAT_OPAQUE_WHITE);
        }
        // SAFETY: valid device and create info.
        let raw = unsafe { ctx.device().create_sampler(&info, None) }.vk("vkCreateSampler")?;
        ctx.name(raw, name);
        Ok(Sampler { ctx: ctx.clone(), raw })
    }
    /// The raw handle.
    pub fn raw(&self) -> vk::Sampler {
        self.raw
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: see the module's ownership rule.
        unsafe { self.ctx.device().destroy_sampler(self.raw, None) };
    }
}
