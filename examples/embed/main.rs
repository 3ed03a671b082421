//! Embedding dermis in an existing Vulkan engine: see `host.rs`.
//!
//! `cargo run --release --example embed [out_dir]` renders 12 frames with 2 in flight and
//! writes frames 0, 5 and 11 as PNGs (default folder: `target/embed`).

mod host;
use host as embed_host;

fn main() {
    let out = std::env::args().nth(1).map(std::path::PathBuf::from).unwrap_or_else(|| "target/embed".into());
    let report = embed_host::run(&embed_host::Options {
        frames: 12,
        save: vec![0, 5, 11],
        out_dir: Some(out),
        share_allocator: std::env::var_os("EMBED_OWN_ALLOCATOR").is_none(),
        validation: dermis::gpu::validation_requested(),
        size: (512, 384),
        culling: std::env::var_os("EMBED_CULLING").is_some(),
        moving_light: std::env::var_os("EMBED_MOVING_LIGHT").is_some(),
    });
    for p in &report.pngs {
        println!("wrote {}", p.display());
    }
    for (i, p) in report.passes.iter().enumerate() {
        println!("frame {i:2}: {p}");
    }
    if !report.validation.is_empty() {
        eprintln!("{} validation messages:", report.validation.len());
        for m in &report.validation {
            eprintln!("  {m}");
        }
        std::process::exit(1);
    }
}
