//! The Vulkan core: the only module with raw `ash` calls and `unsafe`.
//!
//! - [`Context`]: instance, device, queue, allocator, validation messenger.
//! - [`Image`], [`Buffer`], [`Sampler`]: named resources freed in `Drop`.
//! - [`Cmd`]: safe recording; [`Access`]: sync2 barriers by use.
//! - [`Pipeline`]: dynamic-rendering pipelines with push descriptors.
//! - [`TimestampPool`]: GPU timings.

mod barrier;
mod cmd;
mod context;
mod debug;
mod pipeline;
#[cfg(feature = "present")]
pub mod present;
mod query;
mod resources;
mod transfer;

pub use barrier::Access;
pub use cmd::{Bind, Cmd, Load, Transition};
pub use context::{
    list_devices, required_device_extensions, required_features_13, Context, ContextDesc, DeviceCandidate, HostHandles,
};
pub use debug::{validation_requested, ValidationLog};
pub use pipeline::{
    BindingKind, Blend, DepthState, Pipeline, PipelineCache, PipelineDesc, VertexAttribute, VertexInput,
};
pub use query::TimestampPool;
pub use resources::{
    aspect_of, format_class, Attachment, Buffer, Filter, FormatClass, HostImage, Image, ImageKind, Sampler,
};
pub use transfer::{f16_to_f32, f32_to_f16, fill, fill_depth, format_info, poison, read_image, upload_texture};

/// Re-export of the raw bindings, for hosts and for formats in public signatures.
pub use ash::vk;
pub use gpu_allocator::MemoryLocation;
