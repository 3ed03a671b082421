//! The plugin in a headless Bevy app on lavapipe, wgpu's validation and dermis's messenger
//! on: any message fails a test.
use bevy::math::Vec3;
use bevy_dermis::headless::{run, Cube, Options, Report, HEAD_SCALE};

const SIZE: [u32; 2] = [192, 192];

fn opts() -> Options {
    Options { size: SIZE, frames: 2, validation: true, ..Default::default() }
}

fn clean(r: &Report) {
    assert!(r.messages.is_empty(), "messages: {:#?}", r.messages);
    assert!(r.status.stood_aside.is_none(), "stood aside: {:?}", r.status.stood_aside);
    assert!(r.status.frames > 0, "dermis drew no frame");
    assert_eq!(r.status.leaked_after_drop.as_deref(), Some(&[][..]), "dermis allocations left after the app closed");
}

/// dermis's own render of the scene the app was built from, at the same size: RGBA8, and the
/// mask of the head's pixels (those not the clear colour).
fn reference(r: &Report) -> (Vec<u8>, Vec<bool>) {
    let ctx = dermis::Context::new(&dermis::ContextDesc { validation: true, ..Default::default() }).expect("a context");
    let mut scene = r.scene.clone();
    scene.output = SIZE;
    let mut renderer = dermis::Renderer::new(&ctx, &scene).expect("a renderer");
    renderer.render(&scene, &Default::default()).expect("a frame");
    let (_, _, img) = renderer.read_final_rgba8().expect("the final image");
    assert!(ctx.validation_log().take().is_empty());
    // The own target is UNORM, cleared to CLEAR_COLOR as stored values.
    let clear = dermis::renderer::CLEAR_COLOR.map(|c| (c * 255.0).round() as u8);
    let mask = img.chunks_exact(4).map(|p| p[..3].iter().zip(&clear).any(|(a, b)| a.abs_diff(*b) > 1)).collect();
    (img, mask)
}

/// (largest channel difference, mean channel difference, share of pixels with a channel off by
/// more than `tol`) over the masked pixels.
fn diff(a: &[u8], b: &[u8], mask: &[bool], tol: u8) -> (u8, f64, f64) {
    let (mut worst, mut sum, mut n, mut over) = (0u8, 0u64, 0u64, 0u64);
    for ((pa, pb), &m) in a.chunks_exact(4).zip(b.chunks_exact(4)).zip(mask) {
        if !m {
            continue;
        }
        let d = (0..3).map(|c| pa[c].abs_diff(pb[c])).max().unwrap();
        worst = worst.max(d);
        sum += d as u64;
        n += 1;
        over += (d > tol) as u64;
    }
    assert!(n > 1000, "only {n} head pixels");
    (worst, sum as f64 / n as f64, over as f64 / n as f64)
}

fn save(name: &str, px: &[u8]) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/bevy_dermis/tests");
    std::fs::create_dir_all(&dir).unwrap();
    image::save_buffer(dir.join(name), px, SIZE[0], SIZE[1], image::ExtendedColorType::Rgba8).unwrap();
}

#[test]
fn the_head_in_a_bevy_frame_is_dermis_s_own_render() {
    let r = run(&opts());
    clean(&r);
    assert!(r.status.live_allocations > 0);
    let (want, mask) = reference(&r);
    let got = r.frames.last().expect("a frame");
    save("bevy.png", got);
    save("dermis.png", &want);
    let (worst, mean, over) = diff(got, &want, &mask, 2);
    println!(
        "head pixels: largest difference {worst}/255, mean {mean:.3}/255, {:.3} % off by more than 2/255",
        over * 100.0
    );
    // The same renderer and scene; what differs is Bevy's path: the mesh through Bevy's
    // attributes (UVs flipped twice, tangents recomputed), Bevy's infinite reverse-Z
    // projection (the same x and y), the hardware's sRGB encoding of the Rgba8UnormSrgb
    // target against dermis's shader encoding, and Bevy's blit to the image.
    assert!(mean < 0.5, "mean difference {mean}/255");
    assert!(over < 0.005, "{over} of the head's pixels are off by more than 2/255");
}

fn srgb_decode(b: u8) -> f64 {
    let c = b as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn srgb_encode(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    255.0 * if c <= 0.0031308 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

/// dermis's tone map (`aces_filmic` in glsl/common.glsl).
fn aces(x: f64) -> f64 {
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

#[test]
fn into_bevy_s_hdr_target_dermis_writes_linear_values() {
    // Bevy's HDR main texture, no tone map: the frame holds dermis's exposed linear values,
    // clamped and sRGB-encoded. Tone-mapped on the CPU as dermis's final pass does, they must
    // give dermis's own render.
    let r = run(&Options { hdr: true, bevy_tonemapping: false, ..opts() });
    clean(&r);
    let (want, mask) = reference(&r);
    let got = r.frames.last().unwrap();
    save("hdr_linear.png", got);
    let (mut n, mut sum, mut worst) = (0u64, 0.0f64, 0.0f64);
    for ((g, w), &m) in got.chunks_exact(4).zip(want.chunks_exact(4)).zip(&mask) {
        // Skip the clamped pixels: their linear value is lost.
        if !m || g[..3].contains(&255) {
            continue;
        }
        for c in 0..3 {
            let d = (srgb_encode(aces(srgb_decode(g[c]))) - w[c] as f64).abs();
            sum += d;
            worst = worst.max(d);
        }
        n += 3;
    }
    let mean = sum / n as f64;
    println!("{} channels: tone-mapped on the CPU against dermis's own, mean {mean:.3}/255, largest {worst:.2}/255", n);
    assert!(n > 3000, "only {n} unclamped channels");
    // The 8-bit quantization of the linear value (the tone map's slope is below 1 over skin's
    // range, so it shrinks) and the Rgba16Float main texture's rounding.
    assert!(mean < 0.75 && worst < 4.0, "mean {mean}/255, largest {worst}/255");
}

#[test]
fn bevy_geometry_in_front_hides_the_head_and_the_head_hides_what_is_behind() {
    let plain = run(&opts());
    clean(&plain);
    let (_, mask) = reference(&plain);
    let s = &plain.scene;
    let eye = Vec3::from_array(s.camera.position.to_array()) * HEAD_SCALE;
    let look = Vec3::from_array(s.camera.target.to_array()) * HEAD_SCALE;
    let (_, radius) = s.mesh.bounding_sphere();
    // A small red cube just outside the head's bounding sphere toward the eye (past the near
    // plane), over the face, drawn before dermis (Bevy's opaque pass); a wide green one well
    // behind the head, drawn after dermis (the transparent pass): only dermis's depth hides it.
    let front = look + (eye - look).normalize() * radius * HEAD_SCALE * 1.05;
    assert!((front - eye).length() > (s.camera.near * HEAD_SCALE) + 0.01, "the red cube is before the near plane");
    let behind = look + (look - eye).normalize() * radius * HEAD_SCALE * 2.0;
    let cubes = vec![
        Cube { centre: front, size: 0.01, color: [1.0, 0.0, 0.0], blend: false },
        Cube { centre: behind, size: radius * HEAD_SCALE * 3.0, color: [0.0, 1.0, 0.0], blend: true },
    ];
    let r = run(&Options { cubes, ..opts() });
    clean(&r);
    let got = r.frames.last().unwrap();
    save("cubes.png", got);
    let px = |x: u32, y: u32| &got[((y * SIZE[0] + x) * 4) as usize..][..3];
    // The front cube is at the centre of the frame, over the face.
    let c = px(SIZE[0] / 2, SIZE[1] / 2);
    assert!(mask[(SIZE[1] / 2 * SIZE[0] + SIZE[0] / 2) as usize], "the centre is not on the head");
    assert_eq!(c, [255, 0, 0], "the red cube in front does not hide the head");
    // Where the head is (away from the red cube), it is as without the cubes; around it, green.
    let (mut head_same, mut head_n, mut green_n, mut bg_n) = (0, 0, 0, 0);
    for y in 0..SIZE[1] {
        for x in 0..SIZE[0] {
            let i = (y * SIZE[0] + x) as usize;
            let near_centre = (x as i32 - SIZE[0] as i32 / 2).abs() < 40 && (y as i32 - SIZE[1] as i32 / 2).abs() < 40;
            let p = px(x, y);
            if mask[i] && !near_centre {
                head_n += 1;
                let q = &plain.frames.last().unwrap()[i * 4..][..3];
                head_same += (p.iter().zip(q).all(|(a, b)| a.abs_diff(*b) <= 1)) as u32;
            } else if !mask[i] {
                bg_n += 1;
                green_n += (p == [0, 255, 0]) as u32;
            }
        }
    }
    println!("head pixels unchanged: {head_same} of {head_n}; background pixels green: {green_n} of {bg_n}");
    assert!(head_same as f64 > 0.99 * head_n as f64, "the cube behind shows through the head");
    assert!(green_n as f64 > 0.5 * bg_n as f64, "the cube behind the head is not drawn around it");
}

#[test]
fn moving_the_bevy_light_relights_the_skin() {
    let r = run(&Options { frames: 3, light_turn: 0.4, ..opts() });
    clean(&r);
    let (_, mask) = reference(&r);
    let (a, b) = (&r.frames[0], &r.frames[2]);
    save("light0.png", a);
    save("light2.png", b);
    let (worst, mean, _) = diff(a, b, &mask, 2);
    println!("two frames 0.8 rad of light apart: largest difference {worst}/255, mean {mean:.2}/255");
    assert!(mean > 4.0, "the skin did not change with the light (mean {mean}/255)");
    let plan = r.status.plan.expect("a plan");
    assert!(plan.lighting && plan.shadow, "the last frame did not relight: {:?}", plan.reasons);
}

#[test]
fn hundreds_of_frames_hold_their_memory() {
    let r = run(&Options { frames: 200, light_turn: 0.05, size: [128, 128], ..opts() });
    clean(&r);
    let rss = &r.rss_kib;
    let settled = rss[rss.len() / 4];
    let last = *rss.last().unwrap();
    println!(
        "{} updates; resident {} MiB after a quarter of them, {} MiB at the end",
        rss.len(),
        settled / 1024,
        last / 1024
    );
    assert!(last < settled + 48 * 1024, "resident memory grew from {settled} to {last} KiB");
}

#[test]
fn a_plugin_added_too_late_stands_aside_and_the_app_runs_on() {
    let r = run(&Options { plugin_late: true, ..opts() });
    assert!(r.status.stood_aside.as_deref().is_some_and(|w| w.contains("before DefaultPlugins")), "{:?}", r.status);
    assert_eq!(r.status.frames, 0);
    assert!(r.frames.len() >= 2, "the app stopped rendering");
    assert!(r.messages.iter().all(|m| m.contains("bevy_dermis")), "{:#?}", r.messages);
}

#[test]
fn without_validation_the_plugin_draws_all_the_same() {
    // A release app's instance has no VK_EXT_debug_utils: dermis must not try to install its
    // messenger there (it did, and panicked, in the window example).
    let r = run(&Options { validation: false, ..opts() });
    clean(&r);
    let (want, mask) = reference(&r);
    let (worst, mean, _) = diff(r.frames.last().unwrap(), &want, &mask, 2);
    assert!(mean < 0.5, "mean difference {mean}/255 (largest {worst})");
}
