//! Emits the link lines described in `src/lib.rs`.
use std::env;
use std::path::PathBuf;

/// Static archives Debian ships in `glslang-dev` and `spirv-tools`, in dependency order
/// (each may use only the ones after it).
const ARCHIVES: &[&str] = &[
    "glslang",
    "glslang-default-resource-limits",
    "SPIRV",
    "MachineIndependent",
    "OSDependent",
    "GenericCodeGen",
    "OGLCompiler",
    "SPIRV-Tools-opt",
    "SPIRV-Tools",
];

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    let dir = env::var("SHADERC_LIB_DIR").unwrap_or_else(|_| "/usr/lib/x86_64-linux-gnu".into());
    let dir = PathBuf::from(dir);
    for name in ARCHIVES {
        let file = dir.join(format!("lib{name}.a"));
        if !file.exists() {
            panic!(
                "system-glslang: {} is missing. Install Debian's `libshaderc-dev glslang-dev spirv-tools` \
                 or point SHADERC_LIB_DIR at the folder that holds the static glslang archives.",
                file.display()
            );
        }
    }
    println!("cargo:rustc-link-search=native={}", dir.display());
    for name in ARCHIVES {
        println!("cargo:rustc-link-lib=static:-bundle={name}");
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
    println!("cargo:rustc-link-lib=dylib=pthread");
}
