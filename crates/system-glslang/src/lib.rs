//! Link helper for the build script of `dermis`.
//!
//! Debian's `libshaderc_combined.a` (package `libshaderc-dev`) is built against the
//! system glslang and SPIRV-Tools, so unlike upstream's "combined" archive it does not
//! contain them. `shaderc-sys` with `prefer-static-linking` links only that archive, and
//! the link of `dermis`'s build script then fails with undefined glslang symbols.
//!
//! This crate's build script adds the missing static archives (from `glslang-dev` and
//! `spirv-tools`) and `libstdc++`. They are marked `-bundle`, which makes rustc place them
//! after every rlib on the linker line, so they come after `shaderc_combined` as a
//! single-pass static link requires. Depend on it and `use system_glslang as _;`.
//!
//! Nothing here is needed at run time: shaders are compiled at build time only.
