//! A host engine's target and frame for [`Renderer::record`].
use ash::vk;

use super::FrameOptions;
use crate::gpu::Access;
use crate::scene::Scene;

/// Where a frame's final pass renders.
#[derive(Clone, Copy)]
pub(super) enum Output<'a> {
    /// The renderer's own colour and depth images.
    Own,
    /// The host's.
    Host(&'a HostTarget),
}

/// A host's render target for [`Renderer::record`]: its colour and depth images, the
/// layouts (as accesses) they are in before and must be in after, and whether dermis
/// clears them. dermis records the transitions; it never creates, owns or destroys them.
#[derive(Clone, Copy, Debug)]
pub struct HostTarget {
    /// Colour image.
    pub color: vk::Image,
    /// A 2-D view of it.
    pub color_view: vk::ImageView,
    /// Its format (any colour-attachment format; the final pass writes sRGB-encoded values,
    /// so use a UNORM format).
    pub color_format: vk::Format,
    /// Depth image (the host's geometry and the head share it).
    pub depth: vk::Image,
    /// A 2-D view of it.
    pub depth_view: vk::ImageView,
    /// Its format (a depth-only format such as D32_SFLOAT).
    pub depth_format: vk::Format,
    /// Size of both.
    pub extent: vk::Extent2D,
    /// The colour image's use before this frame (its layout then) ...
    pub color_before: Access,
    /// ... and the use it is left ready for.
    pub color_after: Access,
    /// The depth image's use before ...
    pub depth_before: Access,
    /// ... and after.
    pub depth_after: Access,
    /// Clear both first (Some) or draw over what the host drew (None).
    pub clear: Option<[f32; 4]>,
}

/// One frame for [`Renderer::record`].
pub struct HostFrame<'a> {
    /// The scene as it is this frame (camera, lights, quality may change every frame).
    pub scene: &'a Scene,
    /// Effects and culling tests.
    pub options: FrameOptions,
    /// The frame-in-flight slot, `< Renderer::slots()`. The host must have waited for the
    /// fence of the last frame recorded in this slot.
    pub slot: usize,
    /// Where to draw.
    pub target: HostTarget,
}
