//! The embedding flow of examples/embed.rs under validation (core and synchronization):
//! a host engine with its own instance, device, allocator, target and frame loop, 2 frames
//! in flight over 12 frames with the camera moving; dermis records into the host's command
//! buffers and target. The host's device outlives the renderer, dropping the renderer
//! destroys only dermis's objects, and the host draws once more afterwards.

use crate::common;

#[path = "../../examples/embed/host.rs"]
mod embed_host;

fn run(share_allocator: bool, culling: bool, moving_light: bool) -> embed_host::Report {
    let dir = common::root().join("target/test-output/embed");
    let r = embed_host::run(&embed_host::Options {
        frames: 12,
        save: vec![0, 11],
        out_dir: Some(dir.join(format!("share{}_cull{}", share_allocator as u8, culling as u8))),
        share_allocator,
        validation: true,
        size: (256, 192),
        culling,
        moving_light,
    });
    assert!(r.validation.is_empty(), "{} validation messages:\n{}", r.validation.len(), r.validation.join("\n"));
    assert_eq!(r.passes.len(), 12);
    assert!(r.dermis_live_before_drop > 0, "dermis held no allocations?");
    assert_eq!(r.dermis_live_after_drop, 0, "dropping the renderer left dermis allocations");
    // The last frame shows the host's floor and background and dermis's head; the frame the
    // host drew alone after dermis was dropped has the floor and background but no head.
    let px = |img: &[u8], x: usize, y: usize| {
        let i = (y * 256 + x) * 4;
        [img[i], img[i + 1], img[i + 2]]
    };
    let differs = r.last_frame.chunks_exact(4).zip(r.after_drop.chunks_exact(4)).filter(|(a, b)| a != b).count();
    assert!(differs > 2000, "the head is missing from the host's frame ({differs} pixels differ)");
    let corner = px(&r.after_drop, 5, 5);
    assert!(corner[2] > 15, "the host's background is missing: {corner:?}");
    let floor = px(&r.after_drop, 128, 188);
    assert!(floor.iter().any(|c| *c > 30), "the host's floor is missing: {floor:?}");
    r
}

#[test]
fn host_allocator_two_frames_in_flight() {
    let r = run(true, false, false);
    // The static light map is reused while only the camera moves (culling off).
    assert!(r.passes[1..].iter().all(|p| p.contains("lighting=false")), "{:?}", r.passes);
}

#[test]
fn dermis_allocator_with_culling() {
    // The light turns every frame: every frame relights and runs the culled blur.
    let r = run(false, true, true);
    assert!(r.passes.iter().all(|p| p.contains("lighting=true") && p.contains("cull=true")), "{:?}", r.passes);
}

#[test]
fn culling_with_a_still_light_blurs_the_whole_map_once() {
    // Only the camera moves: the first frame's blur is culled, the second blurs the whole
    // map unculled, and every later frame reuses it.
    let r = run(true, true, false);
    assert!(r.passes[0].contains("lighting=true") && r.passes[0].contains("cull=true"), "{:?}", r.passes);
    assert!(r.passes[1].contains("lighting=true") && r.passes[1].contains("cull=false"), "{:?}", r.passes);
    assert!(r.passes[2..].iter().all(|p| p.contains("lighting=false")), "{:?}", r.passes);
}
