//! Failure paths (the `fault-injection` feature): every GPU allocation of renderer creation
//! and the first frame, of a resize, of a quality change that re-creates the texture-space
//! targets, and of `set_material` is made to fail in turn. Each failure must come back as an
//! `Error::Alloc` naming the allocation (no panic, no abort), leave dermis's live
//! allocations as they were before the call, and the same call must then succeed on the
//! same context and renderer. The validation layer must stay silent throughout.
//!
//! A lost device at a submit is its own error, and everything drops cleanly after it.

use dermis::scene::Scene;
use dermis::{Context, Error, FrameOptions, Renderer};

use crate::common;

fn small() -> Scene {
    let mut s = Scene::builtin_default().unwrap();
    s.quality.light_map = 64;
    s.quality.shadow_map = 64;
    s.output = [64, 64];
    s
}

/// Walks N over every allocation `op` makes: `setup` builds the state before the call
/// (fresh each time), `op` is the call. Returns how many failures were walked.
fn walk<S>(what: &str, ctx: &Context, setup: impl Fn() -> S, op: impl Fn(&mut S) -> dermis::Result<()>) -> u64 {
    // How many allocations the call makes when nothing fails.
    let mut s = setup();
    let start = ctx.allocation_requests();
    op(&mut s).unwrap_or_else(|e| panic!("{what}: {e}"));
    let count = ctx.allocation_requests() - start;
    drop(s);
    assert!(count > 0, "{what}: the call allocates nothing, so the walk would test nothing");
    for n in 1..=count {
        let mut s = setup();
        let before = {
            let mut l = ctx.live_allocations();
            l.sort();
            l
        };
        ctx.fail_allocation(n);
        let e = op(&mut s).expect_err(&format!("{what}: allocation {n} of {count} was to fail"));
        match &e {
            Error::Alloc { name, .. } => assert!(name.ends_with("(injected)") && name.len() > 12, "{what}: {e}"),
            e => panic!("{what}, allocation {n}: not an allocation error: {e}"),
        }
        let mut after = ctx.live_allocations();
        after.sort();
        assert_eq!(after, before, "{what}, allocation {n} of {count} ({e}): live allocations changed");
        op(&mut s).unwrap_or_else(|e| panic!("{what}: after failing allocation {n}, the same call failed: {e}"));
        drop(s);
        common::assert_clean(ctx);
    }
    println!("{what}: {count} allocations, each failed in turn");
    count
}

#[test]
fn every_allocation_failure_is_an_error_that_leaks_nothing() {
    let ctx = common::ctx();
    let scene = small();
    let opts = FrameOptions::default();
    let mut walked = 0;

    // Renderer creation and the first frame.
    walked += walk(
        "renderer creation and the first frame",
        &ctx,
        || None::<Renderer>,
        |r| {
            // A renderer the failed call made is dropped with the error (`r` stays None).
            let mut new = Renderer::new(&ctx, &scene)?;
            new.render(&scene, &opts)?;
            *r = Some(new);
            Ok(())
        },
    );

    let ready = || {
        let mut r = Renderer::new(&ctx, &scene).unwrap();
        r.render(&scene, &opts).unwrap();
        r
    };
    // A resize of the output.
    let mut resized = scene.clone();
    resized.output = [96, 80];
    walked += walk("a resize", &ctx, ready, |r| r.render(&resized, &opts).map(|_| ()));

    // A quality change that re-creates the texture-space targets.
    let mut finer = scene.clone();
    finer.quality.light_map = 128;
    finer.quality.shadow_map = 128;
    walked += walk("a light-map and shadow-map change", &ctx, ready, |r| r.render(&finer, &opts).map(|_| ()));

    // A new material (its maps uploaded).
    let mut other = scene.material.clone();
    other.albedo = dermis::scene::TextureData::constant(dermis::scene::TexelFormat::Srgba8, [0.8, 0.5, 0.4, 1.0]);
    walked += walk("set_material", &ctx, ready, |r| r.set_material(&other));

    println!("{walked} injected allocation failures walked");
}

#[test]
fn a_lost_device_is_its_own_error_and_everything_drops() {
    let ctx = common::ctx();
    let scene = small();
    let mut r = Renderer::new(&ctx, &scene).unwrap();
    ctx.lose_device_at_submit(1);
    let e = r.render(&scene, &FrameOptions::default()).expect_err("the submit was to report a lost device");
    assert!(matches!(e, Error::DeviceLost { .. }), "{e}");
    assert!(e.to_string().contains("recreate the device"), "the message says what to do: {e}");
    // What the host does: drop the renderer, then the context. Nothing hangs or leaks.
    drop(r);
    assert!(ctx.live_allocations().is_empty(), "{:?}", ctx.live_allocations());
    common::assert_clean(&ctx);
}
