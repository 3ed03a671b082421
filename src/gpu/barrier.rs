//! Synchronization2 barriers written in terms of access, Granite/vk-sync style: say how
//! an image was last used and how it will be used next; the helper picks stages, access
//! masks and layouts.

use ash::vk;

/// One way of using an image. Each maps to (stages, access, layout).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Contents are irrelevant (first use, or about to be overwritten fully).
    Undefined,
    /// Contents are discarded, after any earlier use in a fragment shader, attachment or copy
    /// has finished (a write-after-read guard for images reused every frame).
    Discard,
    /// Written (and blended) as a colour attachment.
    ColorAttachment,
    /// Written and tested as a depth attachment.
    DepthAttachment,
    /// Tested but not written as a depth attachment (the blur's early-Z test).
    DepthTestReadOnly,
    /// Sampled in a fragment shader.
    FragmentSampled,
    /// Source of a copy.
    TransferSrc,
    /// Destination of a copy.
    TransferDst,
    /// A swapchain image just acquired: its old contents are discarded, and the submit that
    /// uses it waits for the acquire semaphore at the colour-output stage, which this barrier
    /// chains to.
    Acquired,
    /// Handed to the presentation engine (the submit's semaphore makes it visible).
    Present,
    /// A host-stated use: for images the host owns (embedding).
    Host {
        /// Pipeline stages of the use.
        stages: vk::PipelineStageFlags2,
        /// Access mask of the use.
        access: vk::AccessFlags2,
        /// Layout during the use.
        layout: vk::ImageLayout,
    },
}

impl Access {
    /// The (stages, access, layout) triple of this use.
    pub fn triple(self) -> (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout) {
        use vk::AccessFlags2 as A;
        use vk::PipelineStageFlags2 as S;
        match self {
            Access::Undefined => (S::TOP_OF_PIPE, A::NONE, vk::ImageLayout::UNDEFINED),
            Access::Discard => (
                S::FRAGMENT_SHADER
                    | S::EARLY_FRAGMENT_TESTS
                    | S::LATE_FRAGMENT_TESTS
                    | S::COLOR_ATTACHMENT_OUTPUT
                    | S::COPY,
                A::NONE,
                vk::ImageLayout::UNDEFINED,
            ),
            Access::ColorAttachment => (
                S::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_WRITE | A::COLOR_ATTACHMENT_READ,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            ),
            Access::DepthAttachment => (
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_WRITE | A::DEPTH_STENCIL_ATTACHMENT_READ,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            ),
            Access::DepthTestReadOnly => (
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ,
                vk::ImageLayout::DEPTH_READ_ONLY_OPTIMAL,
            ),
            Access::FragmentSampled => {
                (S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
            }
            Access::TransferSrc => (S::COPY, A::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            Access::TransferDst => (S::COPY | S::CLEAR, A::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
            Access::Acquired => (S::COLOR_ATTACHMENT_OUTPUT, A::NONE, vk::ImageLayout::UNDEFINED),
            Access::Present => (S::NONE, A::NONE, vk::ImageLayout::PRESENT_SRC_KHR),
            Access::Host { stages, access, layout } => (stages, access, layout),
        }
    }

    pub(crate) fn writes(self) -> bool {
        use vk::AccessFlags2 as A;
        let (_, a, _) = self.triple();
        a.intersects(
            A::COLOR_ATTACHMENT_WRITE
                | A::DEPTH_STENCIL_ATTACHMENT_WRITE
                | A::TRANSFER_WRITE
                | A::SHADER_WRITE
                | A::MEMORY_WRITE,
        )
    }
}

/// Builds the sync2 barrier for one image going from `from` to `to`.
/// A read-to-read transition in the same layout needs only an execution dependency.
pub(crate) fn image_barrier(
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    from: Access,
    to: Access,
) -> vk::ImageMemoryBarrier2<'static> {
    let (src_stage, src_access, old) = from.triple();
    let (dst_stage, dst_access, new) = to.triple();
    // Only writes need to be made available; reads only need the execution dependency.
    let src_access = if from.writes() { src_access } else { vk::AccessFlags2::NONE };
    vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src_stage)
        .src_access_mask(src_access)
        .dst_stage_mask(dst_stage)
        .dst_access_mask(dst_access)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(super::resources::subresource(aspect))
}
