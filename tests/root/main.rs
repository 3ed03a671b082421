//! dermis's integration tests, one binary with a module a topic (as wgpu's `tests/root`),
//! so that the library links once. The tests that measure this process's own memory
//! (`soak.rs`, `soak_renderers.rs`) are binaries of their own; those that run the `dermis`
//! binary are in `crates/dermis-cli/tests`.
//!
//! Every Vulkan test runs with the validation layers and fails on any message
//! ([`common::assert_clean`]).

#[path = "../common/mod.rs"]
mod common;

mod accuracy;
mod any_head;
mod backlit;
mod bad_input;
mod blur;
mod builtin_head;
mod culling;
mod effects;
mod embed;
mod faults;
mod final_pass;
mod gltf;
mod hard_cases;
mod interface;
mod plan;
mod scene;
mod scene_defaults;
mod screen_space;
mod shadow;
mod spirv;
mod sum_of_gaussians;
mod texture_lighting;
mod truth;
mod units;
mod unsafe_audit;
mod validation_gate;
mod wgpu_host;
