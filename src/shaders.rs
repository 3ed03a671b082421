//! SPIR-V modules compiled from `glsl/` by `build.rs` and embedded with `include_bytes!`.
include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
