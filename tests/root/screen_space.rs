//! The screen-space diffusion (`quality.diffusion = "screen"`, Jimenez et al. 2015's
//! technique from d'Eon's profile), validated, against CPU references.
//!
//! Tolerances:
//! - Step edge: on a plane facing the camera (1 unit = 1 mm, 0.209 mm per pixel, 256²),
//!   lit through a straight-edged occluder, the GPU's blurred irradiance across the edge
//!   is within 5 % of the edge's height at its worst pixel and 0.3 % on average over the
//!   row (per channel; measured: max 3.6 / 4.6 / 3.9 % in R / G / B, at the pixels next to
//!   the edge) of the reference 1-D convolution of the GPU's own unblurred row with the
//!   profile's marginal K, integrated exactly over each pixel. What is left is the kernel's
//!   quadrature: 25 taps read at the nearest pixel, so the sub-pixel taps of the narrow
//!   Gaussians (green and blue) land on the centre pixel instead of sharing its neighbours.
//! - On the built-in head at 128² (silhouettes, the ears, depth steps), the GPU's output is
//!   within 4e-3 relative L2 per channel (skin pixels) of `reference::screen_space`, the
//!   shader in float64 on the GPU's own G-buffer, with and without the follow-surface
//!   weighting (the rest is fp16 storage and fp32 arithmetic), and the follow-surface
//!   weighting changes the image by more than that (the check can fail).
//! - The background test: every pixel the mesh covers ran both passes (alpha ≥ 0), every
//!   pixel it does not was culled (alpha −1, the clear): no skin pixel is culled.
//! - Without scattering (a kernel of 1/255 size), the screen path's composite equals the
//!   texture path's final pass within 2/255 (max) and 0.25/255 (mean) over the image.
//! - Every target read back is finite; targets are poisoned with NaN first; any validation
//!   message fails.

use crate::common;

use dermis::kernel::profile::marginal_interval;
use dermis::kernel::taps::separable_kernel;
use dermis::renderer::screen_push;
use dermis::scene::{Camera, Diffusion, Light, Scene, TexelFormat, TextureData, Vertex};
use dermis::{FrameOptions, Renderer, Target};
use dermis_lab::reference::screen_space::{screen_space, ScreenInput};
use glam::Vec3;

const SIZE: u32 = 256;

/// A 120 mm plane at z = 0 facing the camera at z = 100 mm, lit from (1, 0, 1) through an
/// occluder at z = 30 mm over x ≥ 30 mm (outside the view): shadowed for x > 0, lit for
/// x < 0, the edge straight along y through the image's centre.
fn step_scene() -> Scene {
    let mut m = common::plane(Vec3::ZERO, Vec3::Z, 60.0, 8);
    let b = m.vertices.len() as u32;
    for (x, y) in [(30.0f32, -150.0f32), (150.0, -150.0), (150.0, 150.0), (30.0, 150.0)] {
        m.vertices.push(Vertex::new([x, y, 30.0], [0.0, 0.0, 1.0], [0.01, 0.01]));
    }
    m.indices.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
    m.compute_tangents();
    let mut s = Scene::with_mesh(m, 1.0, vec![Light::directional(Vec3::new(1.0, 0.0, 1.0), Vec3::ONE, true)]);
    s.material.kernel_size_map = TextureData::constant(TexelFormat::R8, [1.0; 4]);
    s.material.transmittance = 0.0;
    s.material.rim = 0.0;
    s.quality.light_map = SIZE;
    s.quality.shadow_map = 4096;
    s.quality.pcf_radius = 0.0;
    s.quality.pcf_grid = 1;
    s.quality.blur_passes = 1;
    s.quality.diffusion = Diffusion::Screen;
    s.camera =
        Camera { position: Vec3::new(0.0, 0.0, 100.0), target: Vec3::ZERO, fov_deg: 30.0, near: 1.0, far: 400.0 };
    s.output = [SIZE, SIZE];
    s
}

/// Renders `scene` twice (the second frame after poisoning every target) and returns the
/// renderer.
fn render_poisoned(ctx: &dermis::Context, scene: &Scene) -> Renderer {
    let mut r = Renderer::new(ctx, scene).expect("renderer");
    r.render(scene, &FrameOptions::default()).expect("first frame");
    r.poison_targets().expect("poison");
    r.render(scene, &FrameOptions::default()).expect("frame");
    r
}

fn read(r: &Renderer, t: Target) -> Vec<f32> {
    let (_, _, _, d) = r.read(t).expect("read");
    common::assert_finite(&format!("{t:?}"), &d);
    d
}

#[test]
fn step_edge_matches_the_profiles_convolution() {
    let ctx = common::ctx();
    let scene = step_scene();
    let r = render_poisoned(&ctx, &scene);
    let (e, out, depth) =
        (read(&r, Target::ScreenDiffuse), read(&r, Target::ScreenBlurred), read(&r, Target::ScreenDepth));
    let w = SIZE as usize;
    assert!(depth.iter().all(|z| *z > 0.0), "the plane fills the image");
    let y = w / 2;
    let z = depth[y * w + w / 2] as f64;
    assert!((z - 100.0).abs() < 1e-3, "view depth {z}");
    let push = screen_push(&scene, [SIZE, SIZE]);
    let mm_per_px = z * scene.mm_per_unit as f64 / push.proj_scale as f64;
    let row = |img: &[f32], x: usize, c: usize| img[(y * w + x) * 4 + c] as f64;
    let mut worst = [0.0f64; 3];
    let mut mean = [0.0f64; 3];
    let mut lines = vec![];
    for c in 0..3 {
        let (lo, hi) = (0..w).fold((f64::MAX, 0.0f64), |(a, b), x| (a.min(row(&e, x, c)), b.max(row(&e, x, c))));
        assert!(hi - lo > 0.5, "channel {c}: the step is {lo}..{hi}");
        // Away from the image's edges by more than the kernel's reach (10.9 mm = 52 px).
        for x in 60..w - 60 {
            let reference: f64 = (0..w)
                .map(|q| {
                    let d = (x as f64 - q as f64) * mm_per_px;
                    row(&e, q, c) * marginal_interval(d - 0.5 * mm_per_px, d + 0.5 * mm_per_px)[c]
                })
                .sum();
            let err = (row(&out, x, c) - reference).abs() / (hi - lo);
            worst[c] = worst[c].max(err);
            mean[c] += err / (w - 120) as f64;
            if c == 0 && x % 8 == 0 {
                lines.push(format!("x {x}: E {:.4} gpu {:.4} ref {:.4}", row(&e, x, c), row(&out, x, c), reference));
            }
        }
    }
    println!("{}", lines.join("\n"));
    println!("step edge: max error / step height R {:.4} G {:.4} B {:.4}", worst[0], worst[1], worst[2]);
    println!("step edge: mean error / step height R {:.5} G {:.5} B {:.5}", mean[0], mean[1], mean[2]);
    for c in 0..3 {
        assert!(worst[c] < 0.05, "channel {c}: max {:.4} of the step height", worst[c]);
        assert!(mean[c] < 0.003, "channel {c}: mean {:.4} of the step height", mean[c]);
    }
    common::assert_clean(&ctx);
}

#[test]
fn gpu_matches_the_float64_shader_on_the_head() {
    let ctx = common::ctx();
    let mut images = vec![];
    for follow in [true, false] {
        let mut scene = Scene::builtin_default().expect("built-in head");
        scene.output = [128, 128];
        scene.quality.diffusion = Diffusion::Screen;
        scene.quality.screen_follow_surface = follow;
        let r = render_poisoned(&ctx, &scene);
        let (e, out, depth) =
            (read(&r, Target::ScreenDiffuse), read(&r, Target::ScreenBlurred), read(&r, Target::ScreenDepth));
        let push = screen_push(&scene, [128, 128]);
        let taps = separable_kernel(scene.quality.screen_taps as usize);
        let want = screen_space(&ScreenInput {
            irradiance: &e,
            depth: &depth,
            width: 128,
            height: 128,
            proj_scale: push.proj_scale as f64,
            mm_per_unit: scene.mm_per_unit as f64,
            taps: &taps,
            follow_surface: follow,
        });
        let skin: Vec<usize> = (0..depth.len()).filter(|i| depth[*i] > 0.0).collect();
        assert!(skin.len() > 2000, "{} skin pixels", skin.len());
        for c in 0..3 {
            let (mut num, mut den) = (0.0f64, 0.0f64);
            for &i in &skin {
                num += (out[i * 4 + c] as f64 - want[i * 4 + c]).powi(2);
                den += want[i * 4 + c].powi(2);
            }
            let l2 = (num / den).sqrt();
            println!("follow {follow}: channel {c}: GPU against float64 rel. L2 {l2:.2e}");
            assert!(l2 < 4e-3, "follow {follow}, channel {c}: {l2}");
        }
        images.push((skin, out));
    }
    // The follow-surface weighting matters on a head (silhouettes, ears, the nose).
    let (skin, a) = &images[0];
    let b = &images[1].1;
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for &i in skin {
        for c in 0..3 {
            num += (a[i * 4 + c] as f64 - b[i * 4 + c] as f64).powi(2);
            den += (a[i * 4 + c] as f64).powi(2);
        }
    }
    let d = (num / den).sqrt();
    println!("follow-surface on against off: rel. L2 {d:.2e}");
    assert!(d > 4e-3, "follow-surface weighting changes the image by only {d}");
    common::assert_clean(&ctx);
}

#[test]
fn the_background_test_culls_no_skin_pixel() {
    let ctx = common::ctx();
    let mut scene = Scene::builtin_default().expect("built-in head");
    scene.output = [160, 128];
    scene.quality.diffusion = Diffusion::Screen;
    let mut r = render_poisoned(&ctx, &scene);
    let depth = read(&r, Target::ScreenDepth);
    let final_depth = read(&r, Target::FinalDepth);
    let (mut skin, mut culled) = (0, 0);
    for t in [Target::ScreenPing, Target::ScreenBlurred] {
        let img = read(&r, t);
        for i in 0..depth.len() {
            // The G-buffer's skin is where the final pass drew the mesh.
            assert_eq!(
                depth[i] > 0.0,
                final_depth[i] < 1.0,
                "pixel {i}: screen depth {} final {}",
                depth[i],
                final_depth[i]
            );
            if depth[i] > 0.0 {
                assert!(img[i * 4 + 3] >= 0.0, "{t:?}: skin pixel {i} was culled (alpha {})", img[i * 4 + 3]);
                skin += 1;
            } else {
                assert_eq!(img[i * 4 + 3], -1.0, "{t:?}: background pixel {i} ran the pass");
                culled += 1;
            }
        }
    }
    println!("{skin} skin pixel-passes ran, {culled} background pixel-passes culled");
    assert!(skin > 0 && culled > 0);
    // The plan says what runs; a static second frame reuses the light map, not the image.
    let t = r.render(&scene, &FrameOptions::default()).expect("frame");
    assert!(t.plan.screen && t.plan.blur_passes() == 0 && !t.plan.lighting, "{}", t.plan);
    let names: Vec<&str> = t.passes.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(names, ["final", "screen.blur.h", "screen.blur.v", "screen.composite"]);
    common::assert_clean(&ctx);
}

#[test]
fn unscattered_composite_equals_the_final_pass() {
    let ctx = common::ctx();
    let mut frames = vec![];
    for diffusion in [Diffusion::Texture, Diffusion::Screen] {
        let mut scene = Scene::builtin_default().expect("built-in head");
        scene.output = [128, 128];
        scene.material.kernel_size_map = TextureData::constant(TexelFormat::R8, [1.0 / 255.0; 4]);
        scene.quality.diffusion = diffusion;
        let r = render_poisoned(&ctx, &scene);
        frames.push(read(&r, Target::Final));
        let p = common::out_dir("screen_space").join(format!("unscattered_{}.png", diffusion.name()));
        r.save_final_png(&p).expect("png");
    }
    let (mut max, mut sum) = (0.0f32, 0.0f64);
    for (a, b) in frames[0].iter().zip(&frames[1]) {
        let d = (a - b).abs() * 255.0;
        max = max.max(d);
        sum += d as f64;
    }
    let mean = sum / frames[0].len() as f64;
    println!("texture against screen, no scattering: max {max:.2}/255, mean {mean:.3}/255");
    assert!(max <= 2.0 + 1e-3 && mean < 0.25, "max {max}/255, mean {mean}/255");
    common::assert_clean(&ctx);
}

/// A quality problem is an error, not a read past the tap table.
#[test]
fn screen_taps_are_checked() {
    let mut q = dermis::scene::Quality { screen_taps: 24, ..Default::default() };
    assert!(!q.validate().is_empty());
    q.screen_taps = 65;
    assert!(!q.validate().is_empty());
    q.screen_taps = 17;
    assert!(q.validate().is_empty());
}
