//! The frame plan: for each rule, a scene where the effect is absent (the plan omits the
//! pass, and the image equals a forced full pipeline's — bit for bit unless a tolerance is
//! stated at the rule) and one where it is present (the plan runs it and the image differs).
//! Skipped passes are absent from the timestamps. Validation clean.

use crate::common;

use dermis::scene::{Light, Scene, TexelFormat, TextureData, Translucent};
use dermis::{Context, FrameOptions, FrameTimings, Renderer, Target};
use glam::Vec3;

fn base() -> Scene {
    let mut s = Scene::builtin_default().unwrap();
    s.quality.light_map = 256;
    s.quality.shadow_map = 256;
    s.output = [128, 128];
    s
}

/// Renders `s` planned and forced-full in fresh renderers; returns both images, timings.
fn planned_vs_full(ctx: &Context, s: &Scene) -> (Vec<u8>, Vec<u8>, FrameTimings, FrameTimings) {
    let mut r = Renderer::new(ctx, s).unwrap();
    let tp = r.render(s, &FrameOptions::default()).unwrap();
    let (_, _, a) = r.read_final_rgba8().unwrap();
    let mut r = Renderer::new(ctx, s).unwrap();
    let tf = r.render(s, &FrameOptions { force_full: true, ..FrameOptions::default() }).unwrap();
    let (_, _, b) = r.read_final_rgba8().unwrap();
    (a, b, tp, tf)
}

fn max_diff(a: &[u8], b: &[u8]) -> i32 {
    a.iter().zip(b).map(|(x, y)| (*x as i32 - *y as i32).abs()).max().unwrap_or(0)
}

fn ran(t: &FrameTimings, pass: &str) -> bool {
    t.passes.iter().any(|p| p.0.starts_with(pass))
}

fn not_black(img: &[u8]) {
    let lit = img.chunks_exact(4).filter(|p| p[0] > 40).count();
    assert!(lit > 500, "image is (nearly) black: {lit} lit pixels");
}

#[test]
fn no_shadow_casting_light_no_shadow_pass() {
    let ctx = common::ctx();
    let mut s = base();
    for l in &mut s.lights {
        l.shadows = false;
    }
    let (a, b, tp, tf) = planned_vs_full(&ctx, &s);
    assert!(!tp.plan.shadow && !ran(&tp, "shadow"), "{}", tp.plan);
    assert!(ran(&tf, "shadow"));
    not_black(&a);
    assert_eq!(max_diff(&a, &b), 0, "skipping the shadow pass changed the image");
    // Present: the default key light casts shadows, and they show.
    let (c, _, tc, _) = planned_vs_full(&ctx, &base());
    assert!(tc.plan.shadow && ran(&tc, "shadow"));
    assert!(max_diff(&a, &c) > 20, "shadows should change the image");
    common::assert_clean(&ctx);
}

#[test]
fn translucent_caster_only_when_between_light_and_mesh() {
    let ctx = common::ctx();
    let key = match base().lights[0].kind {
        dermis::scene::LightKind::Directional { to_light } => to_light,
        _ => unreachable!(),
    };
    let red = |centre: Vec3| Translucent::pane(centre, key, [2.0, 2.0], Vec3::new(1.0, 0.1, 0.1), 0.9);
    // Behind the head, seen from the light: it cannot shadow the head.
    let mut s = base();
    s.translucent.push(red(-key * 6.0));
    let (a, b, tp, _) = planned_vs_full(&ctx, &s);
    assert!(!tp.plan.translucent_shadow && !tp.plan.lighting_variant.translucent_shadow, "{}", tp.plan);
    not_black(&a);
    assert_eq!(max_diff(&a, &b), 0, "skipping a caster behind the mesh changed the image");
    // None at all: the same plan and the same image as the full pipeline.
    let (a0, _, t0, _) = planned_vs_full(&ctx, &base());
    assert!(!t0.plan.translucent_shadow);
    // Present: between the key light and the head, it tints it.
    let mut s = base();
    s.translucent.push(red(key * 4.0));
    let (c, d, tc, _) = planned_vs_full(&ctx, &s);
    assert!(tc.plan.translucent_shadow && tc.plan.lighting_variant.translucent_shadow, "{}", tc.plan);
    assert_eq!(max_diff(&c, &d), 0);
    assert!(max_diff(&a0, &c) > 20, "the red pane should tint the head");
    common::assert_clean(&ctx);
}

#[test]
fn rim_only_when_backlit() {
    let ctx = common::ctx();
    let mut s = base();
    let to_cam = (s.camera.position - s.camera.target).normalize();
    s.lights = vec![Light::directional(to_cam + Vec3::Y * 0.3, Vec3::splat(1.5), true)];
    let (a, b, tp, _) = planned_vs_full(&ctx, &s);
    assert!(!tp.plan.final_variant.rim, "{}", tp.plan);
    not_black(&a);
    assert_eq!(max_diff(&a, &b), 0, "dropping the rim light changed a front-lit image");
    s.lights = vec![Light::directional(-to_cam + Vec3::Y * 0.3, Vec3::splat(1.5), true)];
    let (c, d, tc, _) = planned_vs_full(&ctx, &s);
    assert!(tc.plan.final_variant.rim, "{}", tc.plan);
    assert_eq!(max_diff(&c, &d), 0);
    common::assert_clean(&ctx);
}

#[test]
fn transmittance_only_when_the_scene_asks() {
    let ctx = common::ctx();
    let mut s = base();
    s.material.transmittance = 0.0;
    let (a, b, tp, _) = planned_vs_full(&ctx, &s);
    assert!(!tp.plan.lighting_variant.transmittance, "{}", tp.plan);
    assert_eq!(max_diff(&a, &b), 0, "dropping transmittance at scale 0 changed the image");
    s.material.transmittance = 1.0;
    let (_, _, tc, _) = planned_vs_full(&ctx, &s);
    assert!(tc.plan.lighting_variant.transmittance);
    // Lit from the front the thin parts pass little light on to the camera; from behind
    // (the key light toward the camera, over the head), the ear and the alae glow.
    let to_cam = (s.camera.position - s.camera.target).normalize();
    s.lights = vec![Light::directional(-to_cam + Vec3::Y * 0.3, Vec3::splat(1.5), true)];
    s.material.transmittance = 0.0;
    let (a, _, _, _) = planned_vs_full(&ctx, &s);
    s.material.transmittance = 1.0;
    let (c, _, _, _) = planned_vs_full(&ctx, &s);
    assert!(max_diff(&a, &c) > 3, "transmittance should light the thin parts");
    common::assert_clean(&ctx);
}

/// Tolerance: 1/255 (a zero-radius blur multiplies each texel by the sum of the tap
/// weights, which is 1 up to rounding in fp16).
#[test]
fn zero_kernel_or_no_blur_no_blur_passes() {
    let ctx = common::ctx();
    let mut s = base();
    s.material.kernel_size_map = TextureData::constant(TexelFormat::R8, [0.0; 4]);
    let (a, b, tp, tf) = planned_vs_full(&ctx, &s);
    assert_eq!(tp.plan.blur_passes(), 0, "{}", tp.plan);
    assert!(!ran(&tp, "blur") && ran(&tf, "blur"));
    not_black(&a);
    let d = max_diff(&a, &b);
    println!("zero kernel: planned vs full differ by at most {d}/255");
    assert!(d <= 1);
    let mut s = base();
    s.quality.blur_passes = 0;
    let (_, _, tp, _) = planned_vs_full(&ctx, &s);
    assert!(!ran(&tp, "blur"));
    let (c, _, tc, _) = planned_vs_full(&ctx, &base());
    assert_eq!(tc.plan.blur_passes(), base().quality.blur_passes);
    assert!(tc.plan.blur_passes() > 0);
    assert!(max_diff(&a, &c) > 5, "the blur should change the image");
    common::assert_clean(&ctx);
}

#[test]
fn mesh_out_of_view_only_the_clear() {
    let ctx = common::ctx();
    for (name, pos, target) in [
        ("beside", Vec3::new(40.0, 0.0, 10.0), Vec3::new(40.0, 0.0, 0.0)),
        ("behind the camera", Vec3::new(0.0, 0.0, 15.0), Vec3::new(0.0, 0.0, 30.0)),
    ] {
        let mut s = base();
        s.camera.position = pos;
        s.camera.target = target;
        let (a, b, tp, _) = planned_vs_full(&ctx, &s);
        assert!(!tp.plan.draw && tp.passes.len() == 1 && tp.passes[0].0 == "final", "{name}: {}", tp.plan);
        assert_eq!(max_diff(&a, &b), 0, "{name}");
        let bg = (dermis::renderer::CLEAR_COLOR[0] * 255.0).round() as u8;
        assert!(a.chunks_exact(4).all(|p| p[0] == bg), "{name}: not just the clear");
    }
    let (_, _, tp, _) = planned_vs_full(&ctx, &base());
    assert!(tp.plan.draw && ran(&tp, "texture_lighting"));
    common::assert_clean(&ctx);
}

#[test]
fn static_scene_reuses_the_light_map_and_camera_moves_blur_the_whole_map_once() {
    let ctx = common::ctx();
    for culling in [false, true] {
        let mut s = base();
        s.quality.culling = culling;
        let mut r = Renderer::new(&ctx, &s).unwrap();
        let t1 = r.render(&s, &FrameOptions::default()).unwrap();
        let (_, _, first) = r.read_final_rgba8().unwrap();
        let t2 = r.render(&s, &FrameOptions::default()).unwrap();
        let (_, _, second) = r.read_final_rgba8().unwrap();
        assert!(ran(&t1, "texture_lighting"));
        assert!(!ran(&t2, "shadow") && !ran(&t2, "texture_lighting") && !ran(&t2, "blur"), "{}", t2.plan);
        assert_eq!(max_diff(&first, &second), 0, "reusing the light map changed the image");
        // The camera moves; the lights do not.
        let mut moved = s.clone();
        moved.camera.position += Vec3::new(-2.0, 0.5, 0.0);
        let t3 = r.render(&moved, &FrameOptions::default()).unwrap();
        let (_, _, third) = r.read_final_rgba8().unwrap();
        assert!(!ran(&t3, "shadow"), "culling {culling}: {}", t3.plan);
        // Without culling the blurred map serves any camera. After a culled blur it does
        // not (culled texels were never blurred): relight and blur the whole map once.
        assert_eq!(ran(&t3, "texture_lighting"), culling, "culling {culling}: {}", t3.plan);
        assert!(!t3.plan.cull_blur(), "culling {culling}: {}", t3.plan);
        // Either way the image is exactly the unculled full pipeline's.
        let unculled_full = |scene: &Scene| {
            let mut plain = scene.clone();
            plain.quality.culling = false;
            let mut fresh = Renderer::new(&ctx, &plain).unwrap();
            fresh.render(&plain, &FrameOptions { force_full: true, ..FrameOptions::default() }).unwrap();
            fresh.read_final_rgba8().unwrap().2
        };
        assert_eq!(max_diff(&third, &unculled_full(&moved)), 0, "culling {culling}: the moved camera's image");
        // Once the whole map is blurred, further camera moves run nothing but the final pass.
        let mut again = moved.clone();
        again.camera.position += Vec3::new(1.0, -0.3, 0.5);
        let t5 = r.render(&again, &FrameOptions::default()).unwrap();
        let (_, _, fifth) = r.read_final_rgba8().unwrap();
        assert!(!ran(&t5, "texture_lighting") && !ran(&t5, "blur"), "culling {culling}: {}", t5.plan);
        assert_eq!(max_diff(&fifth, &unculled_full(&again)), 0, "culling {culling}: the second move's image");
        // A light moves: everything runs again, and the blur is culled when the scene asks.
        let mut lit = again.clone();
        lit.lights[0].radiance *= 0.5;
        let t4 = r.render(&lit, &FrameOptions::default()).unwrap();
        assert!(ran(&t4, "shadow") && ran(&t4, "texture_lighting") && ran(&t4, "blur"));
        assert_eq!(t4.plan.cull_blur(), culling, "{}", t4.plan);
    }
    common::assert_clean(&ctx);
}

#[test]
fn uv_stretch_is_drawn_once_per_mesh_and_light_map_size() {
    let ctx = common::ctx();
    let mut s = base();
    let opts = FrameOptions::default();
    let mut r = Renderer::new(&ctx, &s).unwrap();
    let t = r.render(&s, &opts).unwrap();
    assert!(t.plan.stretch && ran(&t, "uv_stretch"), "the first frame draws the stretch map:\n{}", t.plan);
    let (_, _, _, first) = r.read(Target::Stretch).unwrap();
    common::assert_finite("stretch map", &first);
    assert!(first.iter().filter(|v| **v > 0.0).count() > 1000, "the stretch map is empty");
    // A moving light relights and blurs every frame; the stretch map stays as it was drawn.
    for i in 1..4 {
        s.lights[0].radiance *= 1.05;
        let t = r.render(&s, &opts).unwrap();
        assert!(t.plan.lighting && !t.plan.stretch && !ran(&t, "uv_stretch"), "frame {i}:\n{}", t.plan);
    }
    let (_, _, _, later) = r.read(Target::Stretch).unwrap();
    assert!(first.iter().zip(&later).all(|(a, b)| a.to_bits() == b.to_bits()), "the stretch map changed");
    // ... and the relit image equals that of a renderer that draws the map in the same frame.
    let (_, _, relit) = r.read_final_rgba8().unwrap();
    let mut fresh = Renderer::new(&ctx, &s).unwrap();
    let t = fresh.render(&s, &opts).unwrap();
    assert!(t.plan.stretch);
    let (_, _, drawn) = fresh.read_final_rgba8().unwrap();
    not_black(&relit);
    assert_eq!(max_diff(&relit, &drawn), 0, "reusing the stretch map changed the image");
    // A new light-map size makes new targets: the map is drawn again, at the new size.
    s.quality.light_map = 128;
    let t = r.render(&s, &opts).unwrap();
    assert!(t.plan.stretch && ran(&t, "uv_stretch"), "{}", t.plan);
    let (w, h, _, resized) = r.read(Target::Stretch).unwrap();
    assert_eq!((w, h), (128, 128));
    common::assert_finite("stretch map at 128", &resized);
    assert!(resized.iter().filter(|v| **v > 0.0).count() > 250, "the resized stretch map is empty");
    common::assert_clean(&ctx);
}

#[test]
fn culling_depth_is_drawn_when_the_camera_moves_not_when_a_light_does() {
    let ctx = common::ctx();
    let mut s = base();
    s.quality.culling = true;
    let opts = FrameOptions::default();
    let test = dermis::passes::texture_lighting::CULL_TEST_Z;
    let depth = |r: &Renderer| r.read(Target::CullDepth).unwrap().3;
    let mut r = Renderer::new(&ctx, &s).unwrap();
    let t = r.render(&s, &opts).unwrap();
    assert!(t.plan.lighting && t.plan.cull_depth, "the first frame draws the culling depth:\n{}", t.plan);
    let first = depth(&r);
    common::assert_finite("culling depth", &first);
    let kept = first.iter().filter(|z| **z > 0.0 && **z < test).count();
    let culled = first.iter().filter(|z| **z >= test && **z < 1.0).count();
    assert!(kept > 1000 && culled > 1000, "the culling depth is degenerate: {kept} kept, {culled} culled");
    // A moving light relights and blurs (culled) every frame; the depth stays as drawn.
    for i in 1..4 {
        s.lights[0].radiance *= 1.05;
        let t = r.render(&s, &opts).unwrap();
        assert!(t.plan.lighting && t.plan.cull_blur() && !t.plan.cull_depth, "frame {i}:\n{}", t.plan);
    }
    let later = depth(&r);
    assert!(first.iter().zip(&later).all(|(a, b)| a.to_bits() == b.to_bits()), "the culling depth changed");
    // ... and the relit image equals that of a renderer that draws the depth in the same frame.
    let (_, _, relit) = r.read_final_rgba8().unwrap();
    let mut fresh = Renderer::new(&ctx, &s).unwrap();
    assert!(fresh.render(&s, &opts).unwrap().plan.cull_depth);
    not_black(&relit);
    assert_eq!(
        max_diff(&relit, &fresh.read_final_rgba8().unwrap().2),
        0,
        "keeping the culling depth changed the image"
    );
    // The camera moves with the light: the depth is drawn again, as a fresh renderer draws it.
    s.camera.position += Vec3::new(-2.0, 0.5, 0.0);
    s.lights[0].radiance *= 1.05;
    let t = r.render(&s, &opts).unwrap();
    assert!(t.plan.lighting && t.plan.cull_depth, "{}", t.plan);
    let moved = depth(&r);
    let changed = first.iter().zip(&moved).filter(|(a, b)| a.to_bits() != b.to_bits()).count();
    assert!(changed > 1000, "the moved camera's culling depth: only {changed} texels changed");
    let mut fresh = Renderer::new(&ctx, &s).unwrap();
    fresh.render(&s, &opts).unwrap();
    let expected = depth(&fresh);
    assert!(moved.iter().zip(&expected).all(|(a, b)| a.to_bits() == b.to_bits()), "the redrawn depth differs");
    // Other culling tests under the same camera: drawn again.
    s.lights[0].radiance *= 1.05;
    let off =
        FrameOptions { cull: dermis::renderer::uniforms::CullTests { backface: false, ..Default::default() }, ..opts };
    let t = r.render(&s, &off).unwrap();
    assert!(t.plan.cull_depth, "{}", t.plan);
    common::assert_clean(&ctx);
}
