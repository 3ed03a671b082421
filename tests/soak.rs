//! Soak: every per-frame path runs for 300 frames at 64² (light, shadow map and output) and
//! must not grow memory. After a 50-frame warm-up, each 50-frame stretch is a step: two
//! figures are read at each step's end, what malloc holds live and the resident set once
//! malloc has given its free pages back, each the least of the step's last `WINDOW`
//! frames. The growth over the 250 frames, the largest step left out, of the heap and of
//! the trimmed resident set outside it must be under `HEAP_BOUND` and `RSS_BOUND`, and the
//! largest step under `LUMP_BOUND` (each figure has a lump of its own: `check_memory`).
//! dermis's live GPU allocations (count and bytes) must be what they were after the warm-up.
//! The validation layer must say nothing.
//!
//! Why steps. A leak grows memory in every stretch of frames. lavapipe also makes one block
//! of about 8 MB per device at a moment that depends on timing, not on the frame (frame 0
//! in one run, frame 30 or 150 in the next; measured on every scenario, never twice): read
//! between two frames only, that one block is the whole bound.
//!
//! Why not the resident set as the process reads it (VmRSS, printed). A frame of the
//! built-in head makes lavapipe allocate about 28 MB for a moment (its bins hold every
//! triangle's interpolants), and where malloc puts that memory and when it gives the pages
//! back depends on the process's history: VmRSS read after a frame swings by about 30 MB
//! with nothing leaked (177.6 and 210.6 MB alternating in one scenario), and two readings
//! 250 frames apart differed by +30 MB in one run of `moving_camera` and by +0.7 MB in the
//! next (tests/common/malloc.rs).
//!
//! The bounds are far below what the driver issue this guards against adds (lavapipe grew
//! about 250 KB per relit frame: 62 MB over these 250 frames, 50 MB of it besides the largest
//! step; docs/driver-issues.md) and above the noise
//! of a clean run (measured: live heap under 1.5 MB besides its largest step, the moving
//! camera's following how much of the head it sees; the resident set under 4 MB).
//!
//! The figures are the whole process's, so the scenarios run one at a time (`SERIAL`).
//!
//! Renderers created and dropped are measured in a process of their own: `tests/soak_renderers.rs`.

mod common;

use std::sync::Mutex;

use dermis::scene::{Camera, LightKind, Scene};
use dermis::{Context, FrameOptions, Renderer};
use glam::Mat3;

/// Frames per scenario, how many of them are warm-up (pipelines, caches, the allocator's
/// first blocks), and the stretch of frames between two readings.
const FRAMES: usize = 300;
const WARM_UP: usize = 50;
const STEP: usize = 50;
/// Frames whose least reading is a step's figure. After most frames the last frame's bins are
/// still held (lavapipe frees them when the next frame starts) and malloc cannot give back
/// every page they used: of 10 readings, one step in two of the moving camera found no
/// frame where it had (its resident set 155 or 171 MB at random); of 25, every step did.
const WINDOW: usize = 25;
/// Allowed growth over the 250 frames, the largest step left out, of what malloc holds live
/// (a leak of 16 KB a frame) and of the resident set with malloc's free pages given back
/// (32 KB a frame, the bound this soak had when it read VmRSS at two frames). The resident
/// set's bound is wider because malloc cannot give back a page that one live block still
/// holds: it moved by up to 3.8 MB in a step whose live heap moved by 0.1 MB.
const HEAP_BOUND: u64 = 4 << 20;
const RSS_BOUND: u64 = 8 << 20;
/// Allowed growth of the largest step: lavapipe's one timing-dependent block (about 8 MB),
/// or a step whose window found no quiet frame (13.4 MB, once in ten scenarios), with room.
const LUMP_BOUND: u64 = 24 << 20;
const _: () = assert!(WARM_UP % STEP == 0 && FRAMES % STEP == 0 && WINDOW <= STEP);

static SERIAL: Mutex<()> = Mutex::new(());

fn small() -> Scene {
    let mut s = Scene::builtin_default().unwrap();
    s.quality.light_map = 64;
    s.quality.shadow_map = 64;
    s.output = [64, 64];
    s
}

/// What one frame leaves, read after it.
#[derive(Debug, Clone, Copy)]
struct Reading {
    /// VmRSS as read, before trimming (printed: what a host sees).
    rss: u64,
    /// VmRSS after `malloc_trim(0)`: what is live, and what is not malloc's (a driver's own
    /// mappings, code).
    trimmed: u64,
    /// What malloc holds live; `None` off glibc.
    heap: Option<u64>,
}

fn reading() -> Reading {
    let rss = common::rss_bytes();
    let trimmed = if common::malloc::trim() { common::rss_bytes() } else { rss };
    Reading { rss, trimmed, heap: common::malloc::live_bytes() }
}

/// A step's figures: the least of its window's readings, each figure on its own.
#[derive(Debug, Clone, Copy)]
struct Mark {
    frame: usize,
    rss: u64,
    trimmed: u64,
    heap: Option<u64>,
}

fn mark(frame: usize, window: &[Reading]) -> Mark {
    Mark {
        frame,
        rss: window.iter().map(|r| r.rss).min().expect("readings"),
        trimmed: window.iter().map(|r| r.trimmed).min().expect("readings"),
        heap: window.iter().map(|r| r.heap).min().expect("readings"),
    }
}

fn mb(b: u64) -> String {
    format!("{:.1}", b as f64 / 1048576.0)
}

/// One figure's steps: its growth over the 250 frames without its largest step must be
/// under `bound`, and that step under `LUMP_BOUND`; the error says which and by how much.
fn check_steps(what: &str, marks: &[u64], bound: u64) -> Result<(), String> {
    let steps: Vec<i64> = marks.windows(2).map(|w| w[1] as i64 - w[0] as i64).collect();
    let largest = steps.iter().copied().max().expect("steps").max(0);
    let rest = steps.iter().sum::<i64>() - largest;
    if rest >= bound as i64 {
        return Err(format!(
            "{what} grew by {rest} bytes over {} frames besides its largest step (readings {marks:?})",
            FRAMES - WARM_UP
        ));
    }
    if largest >= LUMP_BOUND as i64 {
        return Err(format!("{what} grew by {largest} bytes in {STEP} frames (readings {marks:?})"));
    }
    Ok(())
}

/// Both memory figures' steps: malloc's live heap, and the trimmed resident set outside it
/// (what is not malloc's, and pages malloc holds but cannot give back). Each has its own
/// timing-dependent lump (the second llvmpipe scene in the heap, a few live blocks pinning
/// pages in the rest), and one fresh-clone CI caught both in different steps of one
/// scenario: read whole, the resident set carried the heap's lump as well as its own and
/// failed with nothing leaked. A leak is caught by one rule or the other: malloc's by the
/// heap's, anything else's by the resident set's. Off glibc (no heap figure) the resident
/// set is judged whole.
fn check_memory(marks: &[Mark]) -> Result<(), String> {
    let trimmed: Vec<u64> = marks.iter().map(|m| m.trimmed).collect();
    match marks.iter().map(|m| m.heap).collect::<Option<Vec<_>>>() {
        Some(heap) => {
            check_steps("malloc's live heap", &heap, HEAP_BOUND)?;
            let outside: Vec<u64> = trimmed.iter().zip(&heap).map(|(t, h)| t.saturating_sub(*h)).collect();
            check_steps("the resident set outside malloc's live heap (its free pages given back)", &outside, RSS_BOUND)
        }
        None => check_steps("the resident set (malloc's free pages given back)", &trimmed, RSS_BOUND),
    }
}

/// Runs `frame(i)` for `FRAMES` frames, reading memory over the last `WINDOW` frames of
/// the warm-up and of every step; `at_warm_up` runs once, when the warm-up ends.
fn run(mut frame: impl FnMut(usize), mut at_warm_up: impl FnMut()) -> Vec<Mark> {
    let (mut window, mut marks) = (vec![], vec![]);
    for i in 0..FRAMES {
        frame(i);
        // Frames done, and how many more until the next step ends (steps end at multiples
        // of STEP, the warm-up's end the first).
        let end = i + 1;
        let to_mark = (STEP - end % STEP) % STEP;
        if end + WINDOW > WARM_UP && to_mark < WINDOW {
            window.push(reading());
        }
        if end >= WARM_UP && to_mark == 0 {
            marks.push(mark(end, &window));
            window.clear();
            if end == WARM_UP {
                at_warm_up();
            }
        }
    }
    marks
}

/// Runs `frame(i)` for `FRAMES` frames and checks the growth after the warm-up.
fn soak(name: &str, ctx: &Context, frame: impl FnMut(usize)) {
    let mut warm = None;
    let marks = run(frame, || warm = Some((ctx.live_allocations().len(), ctx.live_bytes(), ctx.allocated_bytes())));
    let (live, bytes, allocator) = warm.expect("warm-up mark");
    let figures =
        |f: fn(&Mark) -> String| marks.iter().map(|m| format!("{}: {}", m.frame, f(m))).collect::<Vec<_>>().join(", ");
    println!(
        "soak {name} (MB, the least of each step's last {WINDOW} frames): malloc's live heap {}; \
         resident set with malloc's free pages given back {}; as read {}; live GPU allocations {} -> {}, \
         bytes {} -> {} (gpu-allocator, with its alignment padding: {:?} -> {:?})",
        figures(|m| m.heap.map_or("-".into(), mb)),
        figures(|m| mb(m.trimmed)),
        figures(|m| mb(m.rss)),
        live,
        ctx.live_allocations().len(),
        bytes,
        ctx.live_bytes(),
        allocator,
        ctx.allocated_bytes(),
    );
    if let Err(e) = check_memory(&marks) {
        panic!("{name}: {e}");
    }
    assert_eq!(ctx.live_allocations().len(), live, "{name}: live GPU allocations changed");
    // What the live allocations asked for (`Context::live_bytes`): the same allocations give
    // the same figure wherever they land. gpu-allocator's own total counts the padding it
    // aligns each one with, which moves with the placement (16 bytes between two equal sets
    // of allocations here), so it is printed, not compared.
    assert_eq!(ctx.live_bytes(), bytes, "{name}: allocated GPU bytes changed");
    common::assert_clean(ctx);
}

/// A check that cannot fail is a bug: a host that keeps 48 KB a frame, touched (1.5 times
/// the resident set's bound, 3 times the heap's), fails: through malloc by the heap's rule,
/// in pages of its own (`mmap`, as a driver's) by the resident set's. One block of 8 MB kept
/// at frame 120 (lavapipe's lump) fails neither, nor a lump of 16 MB in the heap and another
/// outside it in two different steps (as the fresh-clone CI's run that failed the rule which
/// read the resident set whole, made larger so that the old rule fails them with room). No GPU is needed for any.
#[test]
fn the_soak_sees_a_leak_at_its_bound() {
    let _g = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut kept: Vec<Vec<u8>> = vec![];
    let leak = run(|_| kept.push(vec![1; 48 << 10]), || {});
    drop(kept);
    let err = check_memory(&leak).expect_err("48 KB a frame passed the soak");
    println!("48 KB a frame from malloc: {err}");
    assert!(err.starts_with("malloc's live heap"), "{err}");

    let mut pages = vec![];
    let leak = run(|_| pages.push(common::malloc::Pages::touched(48 << 10)), || {});
    drop(pages);
    let err = check_memory(&leak).expect_err("48 KB a frame of pages passed the soak");
    println!("48 KB a frame of pages: {err}");
    assert!(err.starts_with("the resident set outside"), "{err}");

    let mut lump = None;
    let once = run(
        |i| {
            if i == 120 {
                lump = Some(vec![1u8; 8 << 20])
            }
        },
        || {},
    );
    assert!(lump.is_some());
    check_memory(&once).expect("one 8 MB block kept failed the soak");

    let (mut heap_lump, mut page_lump) = (None, None);
    let twice = run(
        |i| {
            // 16 MB each, twice the old rule's bound, so that the resident set read whole fails
            // it with room where it carries both.
            if i == 70 {
                heap_lump = Some(vec![1u8; 16 << 20]);
            }
            if i == 170 {
                page_lump = Some(common::malloc::Pages::touched(16 << 20));
            }
        },
        || {},
    );
    assert!(heap_lump.is_some() && page_lump.is_some());
    check_memory(&twice).expect("a lump in the heap and one outside it failed the soak");
    let steps = |v: &[u64]| -> Vec<i64> { v.windows(2).map(|w| w[1] as i64 - w[0] as i64).collect() };
    let seen = 15 << 20;
    let trimmed: Vec<u64> = twice.iter().map(|m| m.trimmed).collect();
    // Both lumps were measured, each as one step: the heap's in the heap, the pages' outside it.
    if let Some(heap) = twice.iter().map(|m| m.heap).collect::<Option<Vec<u64>>>() {
        let outside: Vec<u64> = trimmed.iter().zip(&heap).map(|(t, h)| t.saturating_sub(*h)).collect();
        assert!(steps(&heap).into_iter().max() >= Some(seen), "the heap missed its lump (readings {heap:?})");
        assert!(steps(&outside).into_iter().max() >= Some(seen), "the pages' lump was missed (readings {outside:?})");
    }
    // Read whole, the resident set carries both lumps where the heap's lands on new pages,
    // and the old rule then fails them. Where malloc puts it on pages it already held (a
    // fresh-clone CI's run, after the soaks before it had freed theirs), the resident set
    // read whole shows the pages' lump only, and there is nothing to compare.
    let mut whole = steps(&trimmed);
    whole.sort_unstable();
    if whole.len() >= 2 && whole[whole.len() - 2] >= seen {
        let err = check_steps("the resident set", &trimmed, RSS_BOUND)
            .err()
            .unwrap_or_else(|| panic!("two lumps passed the whole resident set (readings {trimmed:?})"));
        println!("two lumps, the resident set read whole: {err}");
    } else {
        println!("the heap's lump landed on resident pages: the resident set read whole {trimmed:?}");
    }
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
    // fall on the fifth, so the same images are live when the GPU allocations are compared.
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
