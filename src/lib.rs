#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod error;
pub mod gpu;
pub mod passes;
pub mod reference;
pub mod renderer;
pub mod scene;
pub mod shaders;
pub mod study;
#[cfg(feature = "viewer")]
pub mod viewer;

pub use error::{Error, Result};
pub use gpu::{required_device_extensions, Context, ContextDesc};
pub use renderer::{FrameOptions, FrameTimings, Renderer, Target};
pub use scene::Scene;
