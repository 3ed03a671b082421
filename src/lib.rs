#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// Raw Vulkan stays in `gpu`: elsewhere `unsafe` is refused, but for the one constructor that
// hands a host's handles through (`renderer::HostTarget::from_raw`). Each `unsafe` block
// says why it is sound, each `unsafe fn` what its caller must uphold.
#![deny(unsafe_code, clippy::undocumented_unsafe_blocks, clippy::missing_safety_doc)]
// Loops over a triangle's corners or a texel's channels index several parallel arrays at
// once; written as indices they read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod cache;
pub mod color;
pub mod error;
#[allow(unsafe_code)]
pub mod gpu;
pub mod image_io;
pub mod kernel;
pub mod passes;
pub mod process;
pub mod reference;
pub mod renderer;
pub mod scaling;
pub mod scene;
/// Constants the shaders share with the Rust side, passed to glslang by `build.rs`.
pub mod shader_constants;
pub mod shaders;
pub mod study;
pub mod truth;
#[cfg(feature = "viewer")]
pub mod viewer;

pub use error::{Error, Result};
pub use gpu::{required_device_extensions, Context, ContextDesc};
pub use renderer::{FrameOptions, FrameTimings, Renderer, Target};
pub use scene::Scene;
