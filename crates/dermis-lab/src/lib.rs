//! dermis's lab: what measures the renderer rather than renders with it.
//!
//! - [`reference`](mod@reference): a CPU reference of every GPU stage, which the tests check the GPU against;
//! - [`truth`]: the float64 ground truth (ray-cast visibility, diffusion integrated over the
//!   surface) and the GPU image's error against it;
//! - [`study`]: the sweeps (`dermis sweep`, `--truth`, `--paths`) and the backlit study;
//! - [`scaling`]: how cost grows with work (`dermis bench-scale`);
//! - [`process`]: the process's own memory, for soaks and the viewer;
//! - [`speckle`]: the speckle figure of an image (isolated dots and cracks on the skin).
//!
//! It turns on `dermis`'s `lab` feature (readback of every target, poisoning, blur timing);
//! an engine that depends on `dermis` alone compiles none of this.
#![warn(missing_docs)]
#![forbid(unsafe_code)]
#![allow(clippy::needless_range_loop)]

pub mod process;
pub mod reference;
pub mod scaling;
pub mod speckle;
pub mod study;
pub mod truth;
