//! A host engine's target and frame for [`Renderer::record`].
use ash::vk;
use glam::{Mat4, Vec3};

use super::FrameOptions;
use crate::error::{Error, Result};
use crate::gpu::{Access, HostImage};
pub use crate::passes::final_pass::{DepthConvention, OutputEncoding};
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
    encoding: OutputEncoding,
    depth_convention: DepthConvention,
}

impl HostTarget {
    /// A target on a host's colour image (any colour-attachment format) and depth image (a
    /// depth-only format such as D32_SFLOAT; the host's geometry and the head share it), of
    /// one size.
    ///
    /// Both start stated as attachments before and after ([`Access::ColorAttachment`],
    /// [`Access::DepthAttachment`]) and are drawn over, not cleared; see
    /// [`HostTarget::color_uses`], [`HostTarget::depth_uses`] and [`HostTarget::clear`].
    /// The colour encoding follows the format ([`OutputEncoding::for_format`]: display
    /// values into UNORM, tone-mapped linear into `*_SRGB`, exposed linear radiance into
    /// floating point) and depth is standard (near 0); see [`HostTarget::encoding`] and
    /// [`HostTarget::depth_convention`].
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
            encoding: OutputEncoding::for_format(color.format()),
            depth_convention: DepthConvention::Standard,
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

    /// Clear both first to this colour and the far depth (`Some`), or draw over what the
    /// host drew (`None`).
    pub fn clear(mut self, clear: Option<[f32; 4]>) -> Self {
        self.clear = clear;
        self
    }

    /// What the colour image gets, when the format's default is not what the host wants.
    pub fn encoding(mut self, encoding: OutputEncoding) -> Self {
        self.encoding = encoding;
        self
    }

    /// Which way the host's depth runs ([`DepthConvention::Reverse`] for reverse-Z): the
    /// head is tested against the host's depth, and writes its own, that way. The
    /// projection must agree ([`HostCamera`]).
    pub fn depth_convention(mut self, convention: DepthConvention) -> Self {
        self.depth_convention = convention;
        self
    }

    /// The colour encoding.
    pub fn output_encoding(&self) -> OutputEncoding {
        self.encoding
    }
    /// The depth convention.
    pub fn convention(&self) -> DepthConvention {
        self.depth_convention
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

/// A host's camera as its own matrices, for a host whose pixels and depth must line up with
/// its own geometry: an engine's projection (an infinite reverse-Z one, say) that the
/// scene's [`Camera`](crate::scene::Camera) (a look-at and a field of view) cannot state.
/// It replaces the scene's camera for the frame: the final pass draws with it, and the
/// culling tests and the plan use its eye and its frustum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HostCamera {
    view: Mat4,
    projection: Mat4,
}

impl HostCamera {
    /// `view` takes world (the scene's mesh units) to view space (right-handed, looking
    /// down -Z); `projection` takes view space to Vulkan's clip space: framebuffer y down,
    /// depth 0..1 in the target's [`DepthConvention`].
    pub fn new(view: Mat4, projection: Mat4) -> Result<Self> {
        if !view.is_finite() || !projection.is_finite() {
            return Err(Error::invalid("host camera", "a matrix has a NaN or an infinite element"));
        }
        let det = view.determinant();
        // Written so that a NaN determinant is refused too.
        if det.abs().partial_cmp(&1e-20) != Some(std::cmp::Ordering::Greater) {
            return Err(Error::invalid("host camera", format!("the view matrix is singular (determinant {det})")));
        }
        if projection.z_axis.w.abs() < 1e-20 && projection.w_axis.w.abs() < 1e-20 {
            return Err(Error::invalid("host camera", "the projection gives w = 0 everywhere"));
        }
        Ok(HostCamera { view, projection })
    }

    /// As [`HostCamera::new`], from a projection whose clip space has y up (wgpu's, GL's
    /// and Bevy's: wgpu flips the viewport instead). The y row is negated here.
    pub fn from_y_up(view: Mat4, projection: Mat4) -> Result<Self> {
        let flip = Mat4::from_diagonal(glam::Vec4::new(1.0, -1.0, 1.0, 1.0));
        Self::new(view, flip * projection)
    }

    /// World to clip.
    pub fn view_proj(&self) -> Mat4 {
        self.projection * self.view
    }
    /// The eye, in world space.
    pub fn eye(&self) -> Vec3 {
        self.view.inverse().w_axis.truncate()
    }
    /// The view-to-clip matrix.
    pub fn projection(&self) -> Mat4 {
        self.projection
    }
    /// The world-to-view matrix.
    pub fn view(&self) -> Mat4 {
        self.view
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
    /// The host's camera, or `None` for the scene's.
    pub camera: Option<HostCamera>,
}
