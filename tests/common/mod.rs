//! Shared test helpers: a validated context, the validation gate, assets, outputs.
#![allow(dead_code)]

use std::path::PathBuf;

use dermis::{Context, ContextDesc};

/// A context with the Khronos validation layer and synchronization validation on,
/// whatever the environment says: every Vulkan test runs validated.
pub fn ctx() -> Context {
    let desc = ContextDesc { validation: true, ..ContextDesc::default() };
    Context::new(&desc)
        .expect("Vulkan context with validation (install mesa-vulkan-drivers and vulkan-validationlayers)")
}

/// The validation gate: fails the test on any warning or error recorded so far.
pub fn assert_clean(ctx: &Context) {
    let msgs = ctx.validation_log().take();
    assert!(msgs.is_empty(), "{} validation message(s):\n{}", msgs.len(), msgs.join("\n"));
}

/// The real head's OBJ, or `None` with a printed reason (the test then skips).
pub fn real_head() -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/assets/lee-perry-smith/LeePerrySmith.obj");
    if p.exists() {
        Some(p)
    } else {
        eprintln!("SKIP: {} is not here (the CC BY 3.0 scan lives outside the repository)", p.display());
        None
    }
}

/// Folder for PNGs tests write, to be looked at.
pub fn out_dir(test: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-output").join(test);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Asserts every value is finite.
pub fn assert_finite(what: &str, data: &[f32]) {
    let bad = data.iter().filter(|v| !v.is_finite()).count();
    assert_eq!(bad, 0, "{what}: {bad} NaN/Inf values of {}", data.len());
}

/// This process's resident set in bytes.
pub fn rss_bytes() -> u64 {
    dermis::process::resident_set_bytes().expect("VmRSS in /proc/self/status")
}
