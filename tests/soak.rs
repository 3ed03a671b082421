//! Soak: every per-frame path runs for 300 frames at 64² (light, shadow map and output) and
//! must not grow memory. After a warm-up, the process's resident set may grow by less than
//! `RSS_BOUND` and dermis's live GPU allocations (count and bytes) must be what they were.
//! The validation layer must say nothing.
//!
//! The bound is far below what the driver issue this guards against would add (lavapipe
//! grew about 250 KB per relit frame, 62 MB over these 250 frames; docs/driver-issues.md) and far above the noise of a clean run (measured: under 1 MB).
//!
//! The resident set is the whole process's, so the scenarios run one at a time (`SERIAL`).
//!
//! Renderers created and dropped are measured in a process of their own: `tests/soak_renderers.rs`.

mod common;

use std::sync::Mutex;

use dermis::scene::{Camera, LightKind, Scene};
use dermis::{Context, FrameOptions, Renderer};
use glam::Mat3;

/// Frames per scenario, and how many of them are warm-up (pipelines, caches, the
/// allocator's first blocks).
const FRAMES: usize = 300;
const WARM_UP: usize = 50;
/// Allowed growth of the resident set after the warm-up.
const RSS_BOUND: u64 = 8 << 20;

static SERIAL: Mutex<()> = Mutex::new(());

fn small() -> Scene {
    let mut s = Scene::builtin_default().unwrap();
    s.quality.light_map = 64;
    s.quality.shadow_map = 64;
    s.output = [64, 64];
    s
}

/// What is measured at the end of the warm-up and at the end.
#[derive(Debug, PartialEq)]
struct Mark {
    rss: u64,
    live: usize,
    /// What the live allocations asked for (`Context::live_bytes`): the same allocations
    /// give the same figure wherever they land. gpu-allocator's own total counts the padding
    /// it aligns each one with, which moves with the placement (16 bytes between two equal
    /// sets of allocations here), so it is printed, not compared.
    bytes: u64,
    allocator_bytes: Option<u64>,
}

fn mark(ctx: &Context) -> Mark {
    Mark {
        rss: common::rss_bytes(),
        live: ctx.live_allocations().len(),
        bytes: ctx.live_bytes(),
        allocator_bytes: ctx.allocated_bytes(),
    }
}

/// Runs `frame(i)` for `FRAMES` frames and checks the growth after the warm-up.
fn soak(name: &str, ctx: &Context, mut frame: impl FnMut(usize)) {
    let mut warm = None;
    for i in 0..FRAMES {
        frame(i);
        if i + 1 == WARM_UP {
            warm = Some(mark(ctx));
        }
    }
    let (warm, end) = (warm.expect("warm-up mark"), mark(ctx));
    let grew = end.rss.saturating_sub(warm.rss);
    println!(
        "soak {name}: RSS {:.1} MB after {WARM_UP} frames, {:.1} MB after {FRAMES} (+{:.2} MB); \
         live allocations {} -> {}, bytes {} -> {} (gpu-allocator, with its alignment padding: {:?} -> {:?})",
        warm.rss as f64 / 1048576.0,
        end.rss as f64 / 1048576.0,
        grew as f64 / 1048576.0,
        warm.live,
        end.live,
        warm.bytes,
        end.bytes,
        warm.allocator_bytes,
        end.allocator_bytes,
    );
    assert!(grew < RSS_BOUND, "{name}: the resident set grew by {grew} bytes over {} frames", FRAMES - WARM_UP);
    assert_eq!(end.live, warm.live, "{name}: live GPU allocations changed");
    assert_eq!(end.bytes, warm.bytes, "{name}: allocated GPU bytes changed");
    common::assert_clean(ctx);
}

fn turn_key_light(s: &mut Scene, base: &Scene, i: usize) {
    let k = s.key_light().expect("the default scene has a key light");
    if let LightKind::Directional { to_light } = base.lights[k].kind {
        let t = Mat3::from_rotation_y(i as f32 * 0.02) * to_light;
        s.lights[k].kind = LightKind::Directional { to_light: t };
    }
}

#[test]
fn moving_light() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = common::ctx();
    let base = small();
    let mut s = base.clone();
    let mut r = Renderer::new(&ctx, &s).unwrap();
    soak("moving light", &ctx, |i| {
        turn_key_light(&mut s, &base, i);
        let t = r.render(&s, &FrameOptions::default()).unwrap();
        // Every frame relights (the path that leaked); a check that cannot fail is a bug.
        assert!(t.plan.lighting, "frame {i} did not relight:\n{}", t.plan);
    });
    let (_, _, px) = r.read_final_rgba8().unwrap();
    assert!(px.chunks_exact(4).filter(|p| p[0] > 40).count() > 100, "the soak rendered a black image");
}

#[test]
fn moving_light_culled() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = common::ctx();
    let mut base = small();
    base.quality.culling = true;
    let mut s = base.clone();
    let mut r = Renderer::new(&ctx, &s).unwrap();
    soak("moving light, culled blur", &ctx, |i| {
        turn_key_light(&mut s, &base, i);
        let t = r.render(&s, &FrameOptions::default()).unwrap();
        assert!(t.plan.lighting && t.plan.cull_blur(), "frame {i}:\n{}", t.plan);
    });
}

#[test]
fn moving_camera() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = common::ctx();
    let base = small();
    let mut s = base.clone();
    let mut r = Renderer::new(&ctx, &s).unwrap();
    let c = base.camera;
    soak("moving camera", &ctx, |i| {
        let rot = Mat3::from_rotation_y(i as f32 * 0.02);
        s.camera = Camera { position: c.target + rot * (c.position - c.target), ..c };
        let t = r.render(&s, &FrameOptions::default()).unwrap();
        assert_eq!(t.plan.lighting, i == 0, "frame {i}: only the first frame lights:\n{}", t.plan);
    });
}

#[test]
fn output_resized_every_10_frames() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = common::ctx();
    let mut s = small();
    let mut r = Renderer::new(&ctx, &s).unwrap();
    // Five sizes, 10 frames each: the warm-up's last frame (49) and the last (299) both
    // fall on the fifth, so the same images are live at both marks.
    const SIZES: [[u32; 2]; 5] = [[64, 64], [48, 64], [64, 40], [32, 32], [56, 48]];
    soak("output resized", &ctx, |i| {
        s.output = SIZES[(i / 10) % SIZES.len()];
        r.render(&s, &FrameOptions::default()).unwrap();
        let (w, h, _) = r.read_final_rgba8().unwrap();
        assert_eq!([w, h], s.output);
    });
}

#[test]
fn set_material_every_10_frames() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ctx = common::ctx();
    let s = small();
    let mut r = Renderer::new(&ctx, &s).unwrap();
    let mut other = s.material.clone();
    other.kernel_size_map = dermis::scene::TextureData::constant(dermis::scene::TexelFormat::R8, [0.5; 4]);
    soak("set_material", &ctx, |i| {
        // Blocks of 10 frames alternate the two materials over a cycle of 5, so the
        // warm-up's last frame (49) and the last (299) both have the scene's own.
        if i % 10 == 0 {
            r.set_material(if (i / 10) % 5 % 2 == 1 { &other } else { &s.material }).unwrap();
        }
        let t = r.render(&s, &FrameOptions::default()).unwrap();
        // A new material relights and blurs again (the kernel-size map changed).
        assert_eq!(t.plan.lighting, i % 10 == 0, "frame {i}:\n{}", t.plan);
    });
}
