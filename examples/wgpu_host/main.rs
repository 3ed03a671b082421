//! dermis inside a wgpu app: see `host.rs` (the recipe is in its header and docs/embedding.md).
//!
//! `cargo run --release --example wgpu_host [out_dir]` renders 12 frames, 2 in flight, with
//! wgpu's validation and the Khronos layer on, and writes frames 0, 5 and 11 as PNGs
//! (default folder: `target/wgpu_host`). It exits non-zero on any validation message.

mod host;
mod support;

fn main() {
    let out = std::env::args().nth(1).map(std::path::PathBuf::from).unwrap_or_else(|| "target/wgpu_host".into());
    let report = host::run(&host::Options {
        frames: 12,
        save: vec![0, 5, 11],
        out_dir: Some(out),
        size: (256, 192),
        scenery: true,
        orbit: true,
        wrong_after: false,
    });
    println!("device extensions: {}", report.extensions.join(" "));
    for p in &report.pngs {
        println!("wrote {}", p.display());
    }
    for (i, p) in report.passes.iter().enumerate() {
        println!("frame {i:2}: {p}");
    }
    println!(
        "dermis allocations: {} before its renderer was dropped, {} after",
        report.dermis_live_before_drop, report.dermis_live_after_drop
    );
    if !report.messages.is_empty() {
        eprintln!("{} validation messages:", report.messages.len());
        for m in &report.messages {
            eprintln!("  {m}");
        }
        std::process::exit(1);
    }
}
