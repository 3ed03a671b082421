//! Where the final pass spends its time, against one blur pass, all rows in one run.
//! `cargo run --release --example final_cost [-- --real] [--paper]` (`--paper`: the quality
//! of `cargo bench`'s whole-frame table, the paper's blur at a 1024² light map).
//!
//! Each row renders a static frame of a scene with the light map kept (the plan reuses it,
//! so the final pass is most of the frame), alternating the row's options with the
//! default's so that drift on a noisy machine hits both alike, and reports the medians of
//! the final pass's GPU time (timestamps) and its ratio to one blur pass of a relit frame of
//! the same scene. The rows take the pass apart: with and without the depth pre-pass, with
//! the specular and rim terms compiled out, and at a quarter of the pixels.

use std::path::Path;

use dermis::passes::final_pass::FinalVariant;
use dermis::{Context, ContextDesc, FrameOptions, Renderer, Scene};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Medians of (final pass, one blur pass) of `s` under `opts`, over `n` frames, interleaved
/// with the same frames under `FrameOptions::default()`; returns (row, default, blur).
fn time(ctx: &Context, s: &Scene, opts: &FrameOptions, n: usize) -> dermis::Result<(f64, f64, f64)> {
    let mut r = Renderer::new(ctx, s)?;
    let mut s = s.clone();
    let base = s.lights[0].radiance;
    let (mut row, mut def, mut blur) = (vec![], vec![], vec![]);
    for i in 0..=n {
        // A relit frame (the light nudged) for the blur's time, then a static frame each way.
        s.lights[0].radiance = base * if i % 2 == 0 { 1.0 } else { 1.0 + 1e-6 };
        let t = r.render(&s, &FrameOptions::default())?;
        let b = t.sum("blur") / t.plan.blur_passes().max(1) as f64;
        let a = r.render(&s, opts)?;
        let d = r.render(&s, &FrameOptions::default())?;
        assert!(!a.plan.lighting && !d.plan.lighting, "static frames reuse the light map");
        if i > 0 {
            row.push(a.sum("final"));
            def.push(d.sum("final"));
            blur.push(b);
        }
    }
    Ok((median(row), median(def), median(blur)))
}

type Edit = fn(&mut Scene);

fn main() -> dermis::Result<()> {
    let real = std::env::args().any(|a| a == "--real");
    let paper = std::env::args().any(|a| a == "--paper");
    let ctx = Context::new(&ContextDesc::default())?;
    let mut base =
        if real { Scene::load(Path::new("assets/lee-perry-smith.toml"))? } else { Scene::builtin_default()? };
    if paper {
        // cargo bench's whole-frame table: the paper's blur (16-tap disc, 2 passes, 1024²).
        base.quality = dermis::scene::Quality { shadow_map: 1024, ..dermis::scene::Quality::seed_blur() };
    }
    let d = FrameOptions::default();
    let no_pre = FrameOptions { depth_prepass: false, ..d };
    let no_spec = FrameOptions { variant: FinalVariant { specular: false, ..d.variant }, ..d };
    let bare = FrameOptions { variant: FinalVariant { specular: false, rim: false, specular_only: false }, ..d };
    let bare_no_pre = FrameOptions { depth_prepass: false, ..bare };
    let rows: [(&str, Edit, &FrameOptions); 7] = [
        ("default (depth pre-pass)", |_| {}, &d),
        ("no depth pre-pass", |_| {}, &no_pre),
        ("no specular", |_| {}, &no_spec),
        ("no specular, no rim (albedo × light map)", |_| {}, &bare),
        ("no specular, no rim, no depth pre-pass", |_| {}, &bare_no_pre),
        ("output at half the side", |s| s.output = [s.output[0] / 2, s.output[1] / 2], &d),
        ("output at an eighth of the side", |s| s.output = [s.output[0] / 8, s.output[1] / 8], &d),
    ];
    println!(
        "{} at {}×{}, light map {}²:\n",
        if real { "real head" } else { "built-in head" },
        base.output[0],
        base.output[1],
        base.quality.light_map
    );
    println!(
        "| row | final ms | default's final ms (same run) | row / default | one blur pass ms | final / blur pass |"
    );
    println!("|---|---:|---:|---:|---:|---:|");
    for (name, edit, opts) in rows {
        let mut s = base.clone();
        edit(&mut s);
        let (f, def, b) = time(&ctx, &s, opts, 9)?;
        println!("| {name} | {f:.1} | {def:.1} | {:.2} | {b:.1} | {:.2} |", f / def, f / b);
    }
    Ok(())
}
