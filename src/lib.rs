//! dermis: real-time human skin on raw Vulkan, after *Real-time skin rendering on graphics
//! hardware* (Sander, Gosselin, Mitchell, SIGGRAPH 2004): shadows fitted to the mesh's
//! bounding sphere with coloured translucent shadows, the light of every light gathered in
//! texture space, a Poisson-disc blur grown by a `kernel_size_map` with `dilate` at seams and
//! early-Z culling, and a final pass with bump-mapped specular and a `rim_light`.
//!
//! This crate is what an engine compiles: [`gpu`] (raw Vulkan, the only `unsafe`),
//! [`passes`] (one module a stage of the paper), [`renderer`] (the frame plan and the
//! recording), [`scene`] (the scene, its file format, import, UVs, bakes and the built-in
//! head) and [`kernel`] (the skin profile and tap tables) below them. It has no default
//! features. `lab` adds the study's hooks (reading any target back, poisoning, timing the
//! blur alone), which the `dermis-lab` crate turns on; `present` adds a swapchain and a text
//! overlay for `dermis-viewer`.
//!
//! # Rendering on dermis's own device
//!
//! ```no_run
//! use dermis::{Context, ContextDesc, FrameOptions, Renderer, Scene};
//!
//! # fn main() -> dermis::Result<()> {
//! let ctx = Context::new(&ContextDesc::default())?;
//! let scene = Scene::builtin_default()?; // or Scene::load("head.toml".as_ref())?
//! let mut renderer = Renderer::new(&ctx, &scene)?;
//! let timings = renderer.render(&scene, &FrameOptions::default())?;
//! println!("{:.1} ms on the GPU", timings.total_ms());
//! renderer.save_final_png("dermis.png".as_ref())?;
//! # Ok(())
//! # }
//! ```
//!
//! # Recording into an engine's frame
//!
//! The host owns the instance, the device, the queue, the command buffers, the fences and
//! the target; dermis records and never submits. The host creates its device with
//! [`required_device_extensions`] and [`gpu::required_features_13`], and waits for a slot's
//! fence before recording into that slot again (`docs/embedding.md` has the whole contract).
//!
//! ```no_run
//! use dermis::gpu::{vk, Cmd, HostHandles};
//! use dermis::renderer::{HostFrame, HostTarget};
//! use dermis::{Context, FrameOptions, Renderer, Scene};
//!
//! /// Once, after the host made its device.
//! fn attach(host: HostHandles, scene: &Scene) -> dermis::Result<(Context, Renderer)> {
//!     // SAFETY: `host` holds the host's live entry, instance, physical device, device and
//!     // queue, the device created with dermis's extensions and features; they outlive `ctx`.
//!     let ctx = unsafe { Context::from_raw(host, false)? };
//!     let renderer = Renderer::with_slots(&ctx, scene, 2)?; // two frames in flight
//!     Ok((ctx, renderer))
//! }
//!
//! /// Each frame, into the host's command buffer (recording) and target.
//! fn frame(
//!     ctx: &Context,
//!     renderer: &mut Renderer,
//!     scene: &Scene,
//!     slot: usize,
//!     host_cmd: vk::CommandBuffer,
//!     target: HostTarget,
//! ) -> dermis::Result<()> {
//!     // SAFETY: `host_cmd` is a primary command buffer of `ctx`'s device in the recording
//!     // state, and the host waited for the fence of the last frame recorded in `slot`.
//!     let cmd = unsafe { Cmd::from_raw(ctx, host_cmd) };
//!     let plan = renderer.record(&cmd, &HostFrame { scene, options: FrameOptions::default(), slot, target, camera: None })?;
//!     log::debug!("{plan}");
//!     // The host ends `host_cmd`, submits it with its fence, and after that fence may read
//!     // `renderer.timings(slot)`.
//!     Ok(())
//! }
//! ```
#![warn(missing_docs)]
// Raw Vulkan stays in `gpu`: elsewhere `unsafe` is refused (the `unsafe` in the examples
// above is the host's side, in its own crate). Each `unsafe` block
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
pub mod renderer;
pub mod scene;
/// Constants the shaders share with the Rust side, passed to glslang by `build.rs`.
pub mod shader_constants;
/// Every uniform and push-constant block, written once in Rust; `build.rs` writes their GLSL
/// from the same definitions (see the file's opening comment).
pub mod shader_interface;
pub mod shaders;

pub use error::{Error, Result};
pub use gpu::{required_device_extensions, Context, ContextDesc};
#[cfg(feature = "lab")]
pub use renderer::Target;
pub use renderer::{FrameOptions, FrameTimings, Renderer};
pub use scene::Scene;
