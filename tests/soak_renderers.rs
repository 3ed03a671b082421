//! Soak: 150 renderers created, rendered once and dropped, in a process of their own. dermis's
//! live GPU allocations must be none after each, and the resident set must not grow: its
//! floor (the least of ten readings) over the last ten renderers against 10-20, by less than the
//! rate of `tests/soak.rs`'s bound (8 MB over 40 renderers). The validation layer must say
//! nothing.
//!
//! Why a process of its own. Alone, the floor moves by under 1 MB (four runs; the readings
//! swing by about 9 MB from one renderer to the next, so two single readings cannot be
//! compared). After `tests/soak.rs`'s five 300-frame scenarios in the same process it rose
//! by 8-11 MB over the 30 renderers (three runs: twice in the tree, once in a fresh-clone
//! `.ci/run`, one with `MALLOC_ARENA_MAX=1`), while dermis's GPU allocations stayed at zero.
//! That growth is not
//! traced (docs/driver-issues.md: lavapipe's own memory is the candidate); this test
//! measures dermis's renderers on a process that has done nothing else.

mod common;

use dermis::scene::Scene;
use dermis::{FrameOptions, Renderer};

/// Allowed growth of the resident set's floor over 40 renderers (`tests/soak.rs`'s bound),
/// applied at its rate (200 KB a renderer).
const RSS_BOUND: u64 = 8 << 20;

/// Renderers made. The resident set steps by about 8 MB of anonymous memory at random (it
/// stayed up over renderers 40-50 of one fresh-clone run, and swings down and back in
/// others): 130 renderers between the floors make the bound 26 MB, three such steps, while
/// a leak at the bound's rate adds the same 26 MB.
const RENDERERS: usize = 150;

fn small() -> Scene {
    let mut s = Scene::builtin_default().unwrap();
    s.quality.light_map = 64;
    s.quality.shadow_map = 64;
    s.output = [64, 64];
    s
}

#[test]
fn renderers_created_and_dropped_150_times() {
    let ctx = common::ctx();
    let s = small();
    let mut rss = vec![];
    for i in 0..RENDERERS {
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
    // with that of the last ten, 130 renderers apart, against the bound's rate (8 MB over 40).
    let floor = |r: &[u64]| r.iter().copied().min().expect("readings");
    let (early, late) = (floor(&rss[10..20]), floor(&rss[RENDERERS - 10..]));
    let grew = late.saturating_sub(early);
    let bound = RSS_BOUND / 40 * (RENDERERS as u64 - 20);
    println!(
        "soak {RENDERERS} renderers: RSS floor {:.1} MB over renderers 10-20, {:.1} MB over the last ten (+{:.2} MB; readings {:.1}-{:.1} MB)",
        early as f64 / 1048576.0,
        late as f64 / 1048576.0,
        grew as f64 / 1048576.0,
        floor(&rss[10..]) as f64 / 1048576.0,
        rss[10..].iter().copied().max().unwrap_or(0) as f64 / 1048576.0
    );
    assert!(
        grew < bound,
        "{} renderers raised the resident set's floor by {grew} bytes (bound {bound})",
        RENDERERS - 20
    );
    common::assert_clean(&ctx);
}
