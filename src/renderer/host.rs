//! A host engine's target and frame for [`Renderer::record`].
use ash::vk;

use super::FrameOptions;
use crate::error::{Error, Result};
use crate::gpu::{Access, HostImage};
use crate::scene::Scene;

/// Where a frame's final pass renders.
#[derive(Clone, Copy)]
pub(super) enum Output<'a> {
    /// The renderer's own colour and depth images.
    Own,
    /// The host's.
    Host(&'a HostTarget),
}

/// A host's render target for [`Renderer::record`](crate::Renderer::record): its colour and depth images, the uses
/// (layouts, as [`Access`]) they are in before the frame and must be left in after, and
/// whether dermis clears them. dermis records the transitions; it never creates, owns or
/// destroys the images.
///
/// The images enter only as [`HostImage`]s, made by the unsafe [`HostImage::from_raw`]
/// (in `gpu`, with the rest of raw Vulkan): that is where the host vouches
/// for its handles. The uses are statements about them, set safely: a wrong one is a layout
/// or synchronization error the validation layer reports, as with any barrier.
#[derive(Clone, Copy, Debug)]
pub struct HostTarget {
    color: HostImage,
    depth: HostImage,
    color_before: Access,
    color_after: Access,
    depth_before: Access,
    depth_after: Access,
    clear: Option<[f32; 4]>,
}

impl HostTarget {
    /// A target on a host's colour image (any colour-attachment format; the final pass
    /// writes sRGB-encoded values, so use a UNORM format) and depth image (a depth-only
    /// format such as D32_SFLOAT; the host's geometry and the head share it), of one size.
    ///
    /// Both start stated as attachments before and after ([`Access::ColorAttachment`],
    /// [`Access::DepthAttachment`]) and are drawn over, not cleared; see
    /// [`HostTarget::color_uses`], [`HostTarget::depth_uses`] and [`HostTarget::clear`].
    pub fn new(color: HostImage, depth: HostImage) -> Result<Self> {
        if color.aspect() != vk::ImageAspectFlags::COLOR {
            return Err(Error::invalid("host target", format!("colour image of format {:?}", color.format())));
        }
        if depth.aspect() != vk::ImageAspectFlags::DEPTH {
            return Err(Error::invalid(
                "host target",
                format!("depth image of format {:?} (a depth-only format is needed)", depth.format()),
            ));
        }
        if color.extent() != depth.extent() {
            return Err(Error::invalid(
                "host target",
                format!("colour {:?} and depth {:?} differ in size", color.extent(), depth.extent()),
            ));
        }
        Ok(HostTarget {
            color,
            depth,
            color_before: Access::ColorAttachment,
            color_after: Access::ColorAttachment,
            depth_before: Access::DepthAttachment,
            depth_after: Access::DepthAttachment,
            clear: None,
        })
    }

    /// The colour image's use before the frame (its layout then), and the use it is left
    /// ready for.
    pub fn color_uses(mut self, before: Access, after: Access) -> Self {
        (self.color_before, self.color_after) = (before, after);
        self
    }

    /// The depth image's use before the frame, and after.
    pub fn depth_uses(mut self, before: Access, after: Access) -> Self {
        (self.depth_before, self.depth_after) = (before, after);
        self
    }

    /// Clear both first to this colour and depth 1 (`Some`), or draw over what the host drew
    /// (`None`).
    pub fn clear(mut self, clear: Option<[f32; 4]>) -> Self {
        self.clear = clear;
        self
    }

    /// The colour image.
    pub fn color(&self) -> &HostImage {
        &self.color
    }
    /// The depth image.
    pub fn depth(&self) -> &HostImage {
        &self.depth
    }
    /// Size of both.
    pub fn extent(&self) -> vk::Extent2D {
        self.color.extent()
    }
    /// The colour image's (before, after) uses.
    pub fn color_states(&self) -> (Access, Access) {
        (self.color_before, self.color_after)
    }
    /// The depth image's (before, after) uses.
    pub fn depth_states(&self) -> (Access, Access) {
        (self.depth_before, self.depth_after)
    }
    /// The clear colour, if dermis clears.
    pub fn clear_color(&self) -> Option<[f32; 4]> {
        self.clear
    }
}

/// One frame for [`Renderer::record`](crate::Renderer::record).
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
