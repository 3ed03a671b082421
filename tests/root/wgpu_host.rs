//! dermis embedded in a wgpu app (examples/wgpu_host), validated twice over: wgpu's
//! `InstanceFlags::VALIDATION | DEBUG` (the Khronos layer with synchronization validation,
//! whose messages wgpu logs) and dermis's own messenger on wgpu's instance. Any message
//! fails. The head's pixels equal `Renderer::render`'s within 1/255; wgpu's post pass reads
//! what dermis left; dermis goes before wgpu's device, which draws on.

use crate::common;
#[path = "../../examples/wgpu_host/host.rs"]
mod host;
#[path = "../../examples/wgpu_host/support.rs"]
mod support;

use dermis::renderer::Target;
use dermis::{FrameOptions, Renderer, Scene};
use host::{Options, Pixels, Report, UI_COLOR, UI_RECT};

const W: u32 = 256;
const H: u32 = 192;

fn run(frames: usize, scenery: bool, orbit: bool, wrong_after: bool, out: &str) -> Report {
    let dir = common::out_dir(&format!("wgpu_host/{out}"));
    host::run(&Options {
        frames,
        save: vec![frames - 1],
        out_dir: Some(dir),
        size: (W, H),
        scenery,
        orbit,
        wrong_after,
    })
}

fn assert_no_messages(r: &Report) {
    assert!(r.messages.is_empty(), "{} messages:\n{}", r.messages.len(), r.messages.join("\n"));
}

/// dermis's own render of `scene`, on its own validated device: RGBA8 and depth, both poisoned first.
fn reference(scene: &Scene) -> (Vec<u8>, Vec<f32>) {
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, scene).unwrap();
    r.poison_targets().unwrap();
    r.render(scene, &FrameOptions::default()).unwrap();
    let (w, h, rgba) = r.read_final_rgba8().unwrap();
    assert_eq!((w, h), (W, H));
    let (_, _, _, depth) = r.read(Target::FinalDepth).unwrap();
    common::assert_finite("reference depth", &depth);
    drop(r);
    common::assert_clean(&ctx);
    (rgba, depth)
}

/// The largest channel difference between `a` and `b` over `pixels`.
fn max_diff(a: &[u8], b: &[u8], pixels: &[usize]) -> u8 {
    pixels.iter().flat_map(|&i| (0..3).map(move |c| a[i * 4 + c].abs_diff(b[i * 4 + c]))).max().unwrap_or(0)
}

/// Pixels whose colour differs from the reference's by more than 1/255 in any channel,
/// among `pixels`.
fn mismatches(a: &[u8], b: &[u8], pixels: &[usize]) -> Vec<usize> {
    pixels.iter().copied().filter(|&i| (0..3).any(|c| a[i * 4 + c].abs_diff(b[i * 4 + c]) > 1)).collect()
}

fn in_ui(i: usize) -> bool {
    let (x, y) = ((i as u32) % W, (i as u32) / W);
    let [x0, y0, x1, y1] = UI_RECT;
    x >= x0 && x < x1 && y >= y0 && y < y1
}

/// wgpu's post pass read dermis's output: outside the panel it is the frame texel for texel;
/// inside, half the frame and half the panel colour.
fn assert_post_of(px: &Pixels, what: &str) {
    let mut inside = 0;
    for i in 0..(W * H) as usize {
        let (c, p) = (&px.color[i * 4..i * 4 + 4], &px.post[i * 4..i * 4 + 4]);
        if in_ui(i) {
            inside += 1;
            for k in 0..3 {
                let want = (c[k] as f32 / 255.0 * 0.5 + UI_COLOR[k] * 0.5) * 255.0;
                assert!((p[k] as f32 - want).abs() <= 1.0, "{what}: pixel {i} channel {k}: post {} want {want}", p[k]);
            }
        } else {
            assert_eq!(c[..3], p[..3], "{what}: pixel {i}: the post pass changed it outside the panel");
        }
    }
    assert!(inside > 100, "{what}: the panel is empty");
}

fn finite(px: &Pixels, what: &str) {
    common::assert_finite(&format!("{what}: depth"), &px.depth);
}

#[test]
fn wgpu_frame_equals_dermis_own_render_over_the_same_background() {
    // wgpu clears to dermis's clear colour and draws nothing: the whole frame must be
    // `Renderer::render`'s. 3 frames, 2 in flight, still camera.
    let r = run(3, false, false, false, "constant");
    assert_no_messages(&r);
    finite(&r.last, "last frame");
    let (want, want_depth) = reference(&r.last_scene);
    let all: Vec<usize> = (0..(W * H) as usize).collect();
    let bad = mismatches(&r.last.color, &want, &all);
    assert!(bad.is_empty(), "{} of {} pixels differ from Renderer::render by more than 1/255", bad.len(), all.len());
    let head = all.iter().filter(|&&i| want_depth[i] < 1.0).count();
    eprintln!(
        "constant background: {head} head pixels, largest difference {}/255",
        max_diff(&r.last.color, &want, &all)
    );
    assert!(head > 5000, "the head covers only {head} pixels");
    // The head's depth reached wgpu's depth texture, as dermis's own.
    let depth_bad = all.iter().filter(|&&i| (r.last.depth[i] - want_depth[i]).abs() > 1e-6).count();
    assert_eq!(depth_bad, 0, "{depth_bad} depth values differ from Renderer::render's");
    assert_post_of(&r.last, "last frame");
}

#[test]
fn wgpu_scenery_two_frames_in_flight_then_dermis_dropped() {
    let frames = 12;
    let r = run(frames, true, true, false, "scenery");
    assert_no_messages(&r);
    assert_eq!(r.passes.len(), frames);
    assert!(r.passes[1..].iter().all(|p| p.contains("lighting=false")), "the light map is reused: {:?}", r.passes);
    assert_eq!(r.overlapped, frames - 1, "each frame was recorded while the previous one was in flight");
    assert!(r.extensions.iter().any(|e| e == "VK_KHR_push_descriptor"), "{:?}", r.extensions);
    assert!(r.dermis_live_before_drop > 0, "dermis held no allocations?");
    assert_eq!(r.dermis_live_after_drop, 0, "dropping the renderer left dermis allocations");
    finite(&r.last, "last frame");
    finite(&r.after_drop, "after drop");

    // The head: where dermis's own render has it and wgpu's depth says it is in front of the
    // floor (the same depth as dermis's own), the colour is dermis's own within 1/255.
    let (want, want_depth) = reference(&r.last_scene);
    let n = (W * H) as usize;
    let head: Vec<usize> = (0..n).filter(|&i| want_depth[i] < 1.0 && r.last.depth[i] == want_depth[i]).collect();
    let covered = (0..n).filter(|&i| want_depth[i] < 1.0).count();
    assert!(head.len() > 5000 && head.len() * 10 > covered * 9, "{} head pixels visible of {covered}", head.len());
    let bad = mismatches(&r.last.color, &want, &head);
    eprintln!(
        "scenery: {} of {covered} head pixels in front of the floor, largest difference {}/255",
        head.len(),
        max_diff(&r.last.color, &want, &head)
    );
    assert!(
        bad.is_empty(),
        "{} of {} head pixels differ from Renderer::render by more than 1/255",
        bad.len(),
        head.len()
    );
    // wgpu's scenery is there: the floor (nearer than the background plane) and the background.
    let floor = (0..n).filter(|&i| want_depth[i] == 1.0 && r.last.depth[i] < 0.9999).count();
    assert!(floor > 2000, "the floor covers only {floor} pixels");
    let background = (0..n).filter(|&i| (0.9998..1.0).contains(&r.last.depth[i]) && want_depth[i] == 1.0).count();
    assert!(background > 2000, "the background covers only {background} pixels");
    assert_post_of(&r.last, "last frame");

    // After dermis is gone wgpu draws the same frame without the head: the head's pixels are
    // no longer dermis's (the comparison above can fail), everything else is unchanged.
    let gone = mismatches(&r.after_drop.color, &want, &head);
    assert!(gone.len() * 2 > head.len(), "the head is still there after dermis was dropped ({} differ)", gone.len());
    let rest: Vec<usize> = (0..n).filter(|&i| want_depth[i] == 1.0).collect();
    let changed = mismatches(&r.after_drop.color, &r.last.color, &rest);
    assert!(changed.is_empty(), "{} pixels outside the head changed once dermis was dropped", changed.len());
    assert_post_of(&r.after_drop, "after drop");
    assert!(r.pngs.iter().all(|p| p.exists()), "{:?}", r.pngs);
}

#[test]
fn a_stated_layout_wgpu_does_not_assume_is_caught() {
    // dermis is told to leave the colour texture for a copy (TRANSFER_SRC_OPTIMAL) while
    // wgpu believes it is still a colour attachment: the layer must object, or the gate
    // above proves nothing.
    let r = run(2, true, false, true, "wrong_layout");
    let caught = r.messages.iter().filter(|m| {
        m.contains("InvalidImageLayout")
            && m.contains("VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL")
            && m.contains("VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL")
    });
    assert!(caught.count() > 0, "no validation message about the layout:\n{}", r.messages.join("\n"));
}
