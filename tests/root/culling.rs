//! Early-Z culling of the texture-space lighting and the blur.
//!
//! - The mask (texture-space depth) is right for synthetic cases with a known answer.
//! - The culled final image matches the unculled one over the bench's views: with the
//!   default margin (`cull_margin` 1: see `renderer::cull_reach`) the largest pixel difference is at most
//!   2/255 and the RMS difference at most 0.25/255 — below 8-bit visibility. That is the
//!   stated "indistinguishable" threshold; without the margin the difference is larger.
//! - The lighting pass lights exactly the texels the culling depth keeps.
//! - Validation (core and synchronization) is clean with the depth image shared by the
//!   lighting pass and every blur pass.

use crate::common;

use dermis::renderer::CullTests;
use dermis::scene::{Camera, Light, Mesh, Scene, View};
use dermis::{FrameOptions, Renderer, Target};
use glam::Vec3;

/// (covered texels, culled texels, mask, positions of covered texels).
fn mask(scene: &Scene, cull: CullTests) -> (usize, usize, Vec<(Vec3, bool)>) {
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, scene).unwrap();
    r.render(scene, &FrameOptions { cull, ..FrameOptions::default() }).unwrap();
    let (_, _, _, z) = r.read(Target::CullDepth).unwrap();
    common::assert_clean(&ctx);
    let size = scene.quality.light_map;
    let refmap = dermis_lab::reference::irradiance::light_map(&scene.mesh, &scene.lights, size, &|_, _, _| 1.0);
    let mut out = vec![];
    let (mut cov, mut culled) = (0, 0);
    for (i, t) in refmap.iter().enumerate() {
        if t.covered && t.edge_distance > 0.1 {
            cov += 1;
            let c = z[i] >= 0.5;
            culled += c as usize;
            out.push((Vec3::new(t.pos[0] as f32, t.pos[1] as f32, t.pos[2] as f32), c));
        }
    }
    (cov, culled, out)
}

fn synthetic(mesh: Mesh, camera: Camera) -> Scene {
    let mut s = Scene::with_mesh(mesh, 45.0, vec![Light::directional(Vec3::new(0.0, 0.3, 1.0), Vec3::ONE, false)]);
    s.camera = camera;
    s.quality.light_map = 128;
    s.quality.shadow_map = 64;
    s.quality.culling = true;
    s.quality.cull_margin = 0.0;
    s.output = [64, 64];
    s
}

#[test]
fn plane_facing_away_is_culled() {
    let cam = Camera { position: Vec3::new(0.0, 0.0, 5.0), target: Vec3::ZERO, fov_deg: 40.0, near: 0.1, far: 20.0 };
    let s = synthetic(common::plane(Vec3::ZERO, Vec3::NEG_Z, 1.0, 8), cam);
    let (cov, culled, _) = mask(&s, CullTests::default());
    assert!(cov > 5000);
    assert_eq!(culled, cov, "every texel of a plane facing away must be culled");
    let (_, culled, _) = mask(&s, CullTests { backface: false, ..CullTests::default() });
    assert_eq!(culled, 0, "with the back-face test off nothing is culled");
    let s = synthetic(common::plane(Vec3::ZERO, Vec3::Z, 1.0, 8), cam);
    let (_, culled, _) = mask(&s, CullTests::default());
    assert_eq!(culled, 0, "a plane facing the camera is kept");
}

#[test]
fn mesh_half_outside_the_frustum() {
    // The plane spans x in [-3, 3]; the camera sees x in 3 ± 1.09 (fov 40°, distance 3).
    let cam = Camera {
        position: Vec3::new(3.0, 0.0, 3.0),
        target: Vec3::new(3.0, 0.0, 0.0),
        fov_deg: 40.0,
        near: 0.1,
        far: 20.0,
    };
    let s = synthetic(common::plane(Vec3::ZERO, Vec3::Z, 3.0, 48), cam);
    let edge = 3.0 - 3.0 * 20f32.to_radians().tan();
    let (cov, culled, m) = mask(&s, CullTests::default());
    // Visible: x > edge and |y| < 3 tan 20° (the plane's top and bottom are off-screen too).
    let half = 3.0 * 20f32.to_radians().tan();
    let wrong = m
        .iter()
        .filter(|(p, c)| {
            let inside = p.x > edge + 0.15 && p.y.abs() < half - 0.15;
            let outside = p.x < edge - 0.15 || p.y.abs() > half + 0.15;
            (outside && !c) || (inside && *c)
        })
        .count();
    println!("frustum: {culled} of {cov} culled, {wrong} on the wrong side of x = {edge:.3}");
    let expect = 1.0 - (3.0 - edge) / 6.0 * (2.0 * half) / 6.0;
    assert!((culled as f32 / cov as f32 - expect).abs() < 0.03, "{culled} of {cov}, expected {expect}");
    assert_eq!(wrong, 0);
    let (_, culled, _) = mask(&s, CullTests { frustum: false, ..CullTests::default() });
    assert_eq!(culled, 0, "with the frustum test off nothing is culled");
}

#[test]
fn mesh_beyond_the_distance_threshold() {
    let cam = Camera { position: Vec3::new(0.0, 0.0, 10.0), target: Vec3::ZERO, fov_deg: 40.0, near: 0.1, far: 50.0 };
    let s = synthetic(common::plane(Vec3::ZERO, Vec3::Z, 1.0, 8), cam);
    let (cov, culled, _) = mask(&s, CullTests { max_distance: 5.0, ..CullTests::default() });
    assert_eq!(culled, cov, "a plane 10 units away is beyond a threshold of 5");
    let (_, culled, _) = mask(&s, CullTests { max_distance: 20.0, ..CullTests::default() });
    assert_eq!(culled, 0, "within a threshold of 20 it is kept");
    let (_, culled, _) = mask(&s, CullTests { max_distance: 5.0, distance: false, ..CullTests::default() });
    assert_eq!(culled, 0, "with the distance test off it is kept");
}

/// (max |diff|, rms diff) in 1/255 between the culled and unculled final images, and the
/// culled fraction.
fn image_difference(scene: &Scene) -> (f64, f64, f64) {
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, scene).unwrap();
    let mut s = scene.clone();
    s.quality.culling = false;
    r.render(&s, &FrameOptions::default()).unwrap();
    let (_, _, a) = r.read_final_rgba8().unwrap();
    s.quality.culling = true;
    r.poison_targets().unwrap();
    r.render(&s, &FrameOptions::default()).unwrap();
    let (_, _, b) = r.read_final_rgba8().unwrap();
    let (_, _, _, blurred) = r.read(Target::Blurred).unwrap();
    common::assert_finite("culled blurred light map", &blurred);
    let frac = r.culled_fraction().unwrap();
    common::assert_clean(&ctx);
    let dir = common::out_dir("culling");
    let tag = format!("{}_{:.1}", scene.camera.position.z.round().abs(), scene.quality.cull_margin);
    image::save_buffer(
        dir.join(format!("{tag}_unculled.png")),
        &a,
        scene.output[0],
        scene.output[1],
        image::ColorType::Rgba8,
    )
    .unwrap();
    image::save_buffer(
        dir.join(format!("{tag}_culled.png")),
        &b,
        scene.output[0],
        scene.output[1],
        image::ColorType::Rgba8,
    )
    .unwrap();
    let diff: Vec<u8> = a.iter().zip(&b).map(|(x, y)| ((*x as i32 - *y as i32).abs() * 16).min(255) as u8).collect();
    image::save_buffer(
        dir.join(format!("{tag}_diff16.png")),
        &diff,
        scene.output[0],
        scene.output[1],
        image::ColorType::Rgba8,
    )
    .unwrap();
    let (mut mx, mut sq) = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(&b) {
        let d = (*x as f64 - *y as f64).abs();
        mx = mx.max(d);
        sq += d * d;
    }
    (mx, (sq / a.len() as f64).sqrt(), frac)
}

fn check_views(name: &str, mut scene: Scene) {
    scene.quality.light_map = 512;
    scene.quality.shadow_map = 512;
    scene.output = [256, 256];
    let base = scene.camera;
    for view in View::ALL {
        scene.camera = base;
        scene.set_view(view);
        scene.quality.cull_margin = 0.0;
        let (mx0, rms0, f0) = image_difference(&scene);
        scene.quality.cull_margin = 1.0;
        let (mx, rms, f) = image_difference(&scene);
        println!(
            "{name} {:>7}: margin 0: culled {:5.1}%, max {mx0:.0}/255, rms {rms0:.3}/255 | margin 1 (default): culled {:5.1}%, max {mx:.0}/255, rms {rms:.3}/255",
            view.name(),
            f0 * 100.0,
            f * 100.0
        );
        assert!(mx <= 2.0 && rms <= 0.25, "{name} {}: culled image differs (max {mx}, rms {rms})", view.name());
    }
}

#[test]
fn culled_image_matches_unculled_builtin_head() {
    // The paper's uniform disc (its reach is max_radius_mm, the widest of the kernels).
    let mut s = Scene::builtin_default().unwrap();
    s.quality = dermis::scene::Quality { shadow_map: 1024, ..dermis::scene::Quality::seed_blur() };
    check_views("builtin", s);
}

/// The margin follows the kernel: with the profile-matched preset (one pass, so the blur's
/// margin is the slack alone and the lighting's one pass's reach more) the reach is its
/// farthest tap, not `max_radius_mm`. All five views: at the close-up the bottom row reads
/// texels just outside the frustum (it differed by 64/255 with no slack, and by 7/255 with a
/// frustum margin taken in NDC at the focus distance).
#[test]
fn culled_image_matches_unculled_profile_preset() {
    let mut s = Scene::builtin_default().unwrap();
    s.quality = s.quality.preset("default").unwrap();
    s.quality.shadow_map = 512;
    s.output = [256, 256];
    let base = s.camera;
    for view in View::ALL {
        s.camera = base;
        s.set_view(view);
        let (mx, rms, f) = image_difference(&s);
        println!("profile preset {:>7}: culled {:5.1}%, max {mx:.0}/255, rms {rms:.3}/255", view.name(), f * 100.0);
        assert!(mx <= 2.0 && rms <= 0.25, "{}: culled image differs (max {mx}, rms {rms})", view.name());
    }
}

#[test]
fn culled_image_matches_unculled_real_head() {
    if common::real_head().is_none() {
        return;
    }
    let p = common::root().join("assets/lee-perry-smith.toml");
    check_views("real", Scene::load(&p).unwrap());
}

/// The texture-lighting pass is culled with the blur: on a poisoned renderer at the
/// close-up (most of the map culled), every texel the culling depth fails holds `OUTSIDE`
/// (black, alpha 1: it was not lit), every texel it passes on the mesh is lit (alpha 0,
/// finite), and the same texels of an unculled frame are lit too, so the culled ones are
/// texels the lighting would have lit. The default preset blurs in one pass, so A holds
/// the lighting pass's output.
#[test]
fn lighting_is_culled_with_the_blur() {
    let ctx = common::ctx();
    let mut s = Scene::builtin_default().unwrap();
    s.quality.light_map = 256;
    s.quality.shadow_map = 512;
    s.quality.culling = true;
    s.output = [128, 128];
    s.set_view(View::Close);
    assert_eq!(s.quality.blur_passes, 1);
    let mut r = Renderer::new(&ctx, &s).unwrap();
    r.poison_targets().unwrap();
    r.render(&s, &FrameOptions::default()).unwrap();
    let (_, _, _, lit) = r.read(Target::LightMapA).unwrap();
    let (_, _, _, z) = r.read(Target::CullDepth).unwrap();
    let mut unculled = s.clone();
    unculled.quality.culling = false;
    r.poison_targets().unwrap();
    r.render(&unculled, &FrameOptions::default()).unwrap();
    let (_, _, _, full) = r.read(Target::LightMapA).unwrap();
    common::assert_clean(&ctx);
    common::assert_finite("culled light map", &lit);
    let test = dermis::passes::texture_lighting::CULL_TEST_Z;
    let (mut culled, mut kept) = (0, 0);
    for (i, &d) in z.iter().enumerate() {
        let (px, pf) = (&lit[4 * i..4 * i + 4], &full[4 * i..4 * i + 4]);
        if d > 0.0 && d < 1.0 && d >= test {
            culled += 1;
            assert_eq!(px, [0.0, 0.0, 0.0, 1.0], "culled texel {i} was written");
            assert_eq!(pf[3], 0.0, "texel {i}: culled, but not a texel the unculled lighting lights");
        } else if d < test {
            kept += 1;
            assert_eq!(px, pf, "kept texel {i} differs from the unculled lighting");
        }
    }
    println!("{culled} texels culled, {kept} lit, of {}", z.len());
    assert!(culled > z.len() / 4 && kept > z.len() / 20, "{culled} culled, {kept} kept");
}
