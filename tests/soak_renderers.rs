//! Soak: 50 renderers created, rendered once and dropped, in a process of their own. dermis's
//! live GPU allocations must be none after each, and the resident set must not grow: its
//! floor (the least of ten readings) over renderers 40-50 against 10-20, by less than the
//! rate of `tests/soak.rs`'s bound (8 MB over 40 renderers). The validation layer must say
//! nothing.
//!
//! Why a process of its own. Alone, the floor moves by under 1 MB (four runs; the readings
//! swing by about 9 MB from one renderer to the next, so two single readings cannot be
//! compared). After `tests/soak.rs`'s five 300-frame scenarios in the same process it rose
//! by 8-11 MB over the 30 renderers (three runs: twice in the tree, once in a fresh-clone
//! `.ci/run`, one with `MALLOC_ARENA_MAX=1`), while dermis's GPU allocations stayed at zero.
//! That growth is not
//! traced (README, "Known driver issues": lavapipe's own memory is the candidate); this test
//! measures dermis's renderers on a process that has done nothing else.

mod common;

use dermis::scene::Scene;
use dermis::{FrameOptions, Renderer};

/// Allowed growth of the resident set's floor over 40 renderers (`tests/soak.rs`'s bound).
const RSS_BOUND: u64 = 8 << 20;

fn small() -> Scene {
    let mut s = Scene::builtin_default().unwrap();
    s.quality.light_map = 64;
    s.quality.shadow_map = 64;
    s.output = [64, 64];
    s
}

#[test]
fn renderer_created_and_dropped_50_times() {
    let ctx = common::ctx();
    let s = small();
    let mut rss = vec![];
    for i in 0..50 {
        let mut r = Renderer::new(&ctx, &s).unwrap();
        r.render(&s, &FrameOptions::default()).unwrap();
        drop(r);
        assert!(ctx.live_allocations().is_empty(), "renderer {i} left {:?}", ctx.live_allocations());
        assert_eq!(ctx.allocated_bytes(), Some(0), "renderer {i} left GPU bytes allocated");
        rss.push(common::rss_bytes());
    }
    // The resident set swings by about 9 MB between renderers (measured: 155 and 164 MB
    // alternate, in either order), so two single readings can differ by that much with
    // nothing leaked. A leak raises the floor: compare the least reading of renderers 10-20
    // with that of 40-50, 30 renderers apart, against the bound's rate (8 MB over 40).
    let floor = |r: &[u64]| r.iter().copied().min().expect("readings");
    let (early, late) = (floor(&rss[10..20]), floor(&rss[40..50]));
    let grew = late.saturating_sub(early);
    let bound = RSS_BOUND / 40 * 30;
    println!(
        "soak 50 renderers: RSS floor {:.1} MB over renderers 10-20, {:.1} MB over 40-50 (+{:.2} MB; readings {:.1}-{:.1} MB)",
        early as f64 / 1048576.0,
        late as f64 / 1048576.0,
        grew as f64 / 1048576.0,
        floor(&rss[10..]) as f64 / 1048576.0,
        rss[10..].iter().copied().max().unwrap_or(0) as f64 / 1048576.0
    );
    assert!(grew < bound, "30 renderers raised the resident set's floor by {grew} bytes (bound {bound})");
    common::assert_clean(&ctx);
}
