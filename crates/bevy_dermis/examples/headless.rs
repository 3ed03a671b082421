//! The skin head in a headless Bevy app: a few frames of Bevy's scene (floor, two cubes, the
//! key light turning) with dermis's head in it, as PNGs.
//!
//! `cargo run --release -p bevy_dermis --example headless [out_dir] [--ldr]`
//! (default `target/bevy_dermis/`; `--ldr` for an Rgba8UnormSrgb main texture, tone-mapped by
//! dermis, instead of Bevy's HDR one, tone-mapped by Bevy).
use bevy::math::Vec3;
use bevy_dermis::headless::{run, Cube, Options};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = std::path::PathBuf::from(args.iter().find(|a| !a.starts_with("--")).map_or("target/bevy_dermis", |s| s));
    std::fs::create_dir_all(&out).expect("output folder");
    let opts = Options {
        size: [384, 384],
        frames: 4,
        hdr: !args.iter().any(|a| a == "--ldr"),
        light_turn: 0.35,
        floor: true,
        cubes: vec![
            Cube { centre: Vec3::new(-0.09, -0.02, 0.12), size: 0.05, color: [0.2, 0.45, 0.8], blend: false },
            Cube { centre: Vec3::new(0.12, 0.04, -0.15), size: 0.12, color: [0.8, 0.6, 0.2], blend: true },
        ],
        ..Default::default()
    };
    let r = run(&opts);
    for (i, f) in r.frames.iter().enumerate() {
        let p = out.join(format!("frame{i}.png"));
        image::save_buffer(&p, f, opts.size[0], opts.size[1], image::ExtendedColorType::Rgba8).expect("png");
        println!("{}", p.display());
    }
    println!("status: {:?}", r.status.stood_aside);
    println!("frames recorded: {}, plan of the last: {:?}", r.status.frames, r.status.plan.map(|p| p.reasons));
    if let Some(t) = &r.status.timings {
        println!("dermis GPU time of a frame: {:.1} ms ({:?})", t.total_ms(), t.passes);
    }
    println!("leaked after drop: {:?}", r.status.leaked_after_drop);
    for m in &r.messages {
        println!("message: {m}");
    }
    if !r.messages.is_empty() || r.frames.len() < opts.frames {
        std::process::exit(1);
    }
}
