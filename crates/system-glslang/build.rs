//! Emits the link lines described in `src/lib.rs`.
//!
//! Where the archives are, in this order:
//! 1. `SHADERC_LIB_DIR`, the variable `shaderc-sys` reads too (it overrides everything);
//! 2. pkg-config's `libdir` of `glslang` (Debian's `glslang-dev` ships `glslang.pc`);
//! 3. the target's Debian multiarch folder, `/usr/lib/<tuple>` (`cc -print-multiarch`, or the
//!    tuple Debian uses for the target's architecture).
use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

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

/// The Debian packages that hold them (and shaderc's own archive).
const PACKAGES: &str = "libshaderc-dev glslang-dev spirv-tools";

fn has_archives(dir: &Path) -> bool {
    ARCHIVES.iter().all(|a| dir.join(format!("lib{a}.a")).is_file())
}

fn run(cmd: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(cmd).args(args).output().ok()?;
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !s.is_empty()).then_some(s)
}

/// Debian's multiarch tuple for the target (this crate is a build dependency, so the target
/// is the machine the build script runs on).
fn multiarch() -> Option<String> {
    if let Some(t) = run("cc", &["-print-multiarch"]) {
        return Some(t);
    }
    let arch = env::var("CARGO_CFG_TARGET_ARCH").ok()?;
    Some(match arch.as_str() {
        "x86" => "i386-linux-gnu".into(),
        "arm" => "arm-linux-gnueabihf".into(),
        "mips64" => "mips64el-linux-gnuabi64".into(),
        "powerpc64" => "powerpc64le-linux-gnu".into(),
        a => format!("{a}-linux-gnu"),
    })
}

fn main() {
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
    let mut tried: Vec<(String, PathBuf)> = vec![];
    if let Ok(dir) = env::var("SHADERC_LIB_DIR") {
        tried.push(("SHADERC_LIB_DIR".into(), dir.into()));
    } else {
        if let Some(dir) = run("pkg-config", &["--variable=libdir", "glslang"]) {
            tried.push(("pkg-config glslang".into(), dir.into()));
        }
        if let Some(t) = multiarch() {
            tried.push((format!("the multiarch folder of {t}"), format!("/usr/lib/{t}").into()));
        }
        tried.push(("/usr/lib".into(), "/usr/lib".into()));
    }
    let Some((_, dir)) = tried.iter().find(|(_, d)| has_archives(d)) else {
        let list: Vec<String> = tried.iter().map(|(how, d)| format!("{} ({how})", d.display())).collect();
        panic!(
            "system-glslang: the static glslang and SPIRV-Tools archives (lib{}.a, …) are in none of: {}. \
             Install Debian's `{PACKAGES}` (apt-get install {PACKAGES}), or point SHADERC_LIB_DIR at the \
             folder that holds them.",
            ARCHIVES[0],
            list.join(", ")
        );
    };
    println!("cargo:rustc-link-search=native={}", dir.display());
    for name in ARCHIVES {
        println!("cargo:rustc-link-lib=static:-bundle={name}");
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
    println!("cargo:rustc-link-lib=dylib=pthread");
}
