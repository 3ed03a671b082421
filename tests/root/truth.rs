//! Checks of the ground truth itself (src/truth) on scenes with analytic answers, its
//! convergence on the built-in head, and the GPU path's error where the answer is known.

use crate::common;

use dermis::kernel::profile::DEON_GAUSSIANS;
use dermis::scene::{Light, Scene, TexelFormat, TextureData, Translucent};
use dermis::Renderer;
use dermis_lab::reference::convolution::erf;
use dermis_lab::truth::diffusion::Diffusion;
use dermis_lab::truth::surface::{Lighting, Point, Surface};
use dermis_lab::truth::{self, TruthSettings};
use glam::{DVec3, Vec2, Vec3};

/// Where the occluder's edge crosses y = 0: off the triangles' edges on purpose.
const EDGE_X: f64 = 0.37;

/// The edge's unit normal (toward the lit side) at `angle` degrees from the x axis.
fn edge_normal(angle: f64) -> DVec3 {
    DVec3::new(angle.to_radians().cos(), angle.to_radians().sin(), 0.0)
}

/// The plane (mm) under a light from +Z, the part behind the line through (EDGE_X, 0) at
/// `angle` degrees to the y axis shadowed by an opaque black caster, kernel size 1
/// (d'Eon's profile itself).
fn edge_scene_at(occluder: bool, angle: f64) -> Scene {
    let mut s = Scene::with_mesh(
        common::plane(Vec3::ZERO, Vec3::Z, 40.0, 40),
        1.0,
        vec![Light::directional(Vec3::Z, Vec3::ONE, true)],
    );
    s.material.kernel_size_map = TextureData::constant(TexelFormat::R8, [1.0; 4]);
    s.material.rim = 0.0;
    if occluder {
        let c = Vec3::new(EDGE_X as f32 - 50.0, 0.0, 20.0);
        let mut pane = Translucent::pane(c, Vec3::Z, [100.0, 200.0], Vec3::ZERO, 1.0);
        // Rotate it about the edge's point on y = 0.
        let rot = glam::Mat2::from_angle(angle.to_radians() as f32);
        for v in &mut pane.mesh.vertices {
            let q =
                rot * (Vec2::new(v.pos[0], v.pos[1]) - Vec2::new(EDGE_X as f32, 0.0)) + Vec2::new(EDGE_X as f32, 0.0);
            v.pos[0] = q.x;
            v.pos[1] = q.y;
        }
        s.translucent.push(pane);
    }
    s
}

fn edge_scene(occluder: bool) -> Scene {
    edge_scene_at(occluder, 0.0)
}

/// Φ(x/σ): the 1-D marginal of a 2-D Gaussian of variance v across a straight edge.
fn phi(x: f64, v: f64) -> f64 {
    0.5 * (1.0 + erf(x / (2.0 * v).sqrt()))
}

fn point(x: f64, y: f64) -> Point {
    Point { pos: DVec3::new(x, y, 0.0), normal: DVec3::Z, face_normal: DVec3::Z, shadow_origin: DVec3::new(x, y, 0.0) }
}

/// M along a line across the edge, against Σ wᵢ Φ(d/σᵢ) with d the signed distance to the
/// edge; returns the relative L2 error per channel (relative to the lit side's M = 1).
fn edge_error(spacing: f64, angle: f64) -> [f64; 3] {
    let scene = edge_scene_at(true, angle);
    let n = edge_normal(angle);
    let surface = Surface::new(&scene);
    let lighting = Lighting::new(&scene, &surface);
    let d = Diffusion::new(&surface, &lighting, spacing);
    let mut s = d.scratch();
    let (mut num, mut den) = ([0.0; 3], [0.0; 3]);
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for i in 0..=60 {
        // Points along the edge's normal, through (EDGE_X, 0.29), denser near the edge.
        let t = -1.0 + 2.0 * i as f64 / 60.0;
        let dist = 6.0 * t * t * t.signum() + 0.013;
        let p = point(EDGE_X + n.x * dist + 0.29 * -n.y, n.y * dist + 0.29 * n.x);
        let m = d.exitance(p.pos, 1.0, || lighting.irradiance(&p), &mut s);
        for c in 0..3 {
            let want: f64 = DEON_GAUSSIANS.iter().map(|(v, w)| w[c] * phi(dist, *v)).sum();
            num[c] += (m[c] - want).powi(2);
            den[c] += 1.0;
        }
        lo = lo.min(m.x);
        hi = hi.max(m.x);
    }
    // Not a flat answer: the edge is there, from shadow to light.
    assert!(lo < 0.1 && hi > 0.9, "red M spans {lo}..{hi}: the shadow edge is missing");
    [0, 1, 2].map(|c| (num[c] / den[c]).sqrt())
}

#[test]
fn straight_shadow_edge_matches_the_profiles_marginal() {
    // An edge at 17° to the triangles (shadow edges on a head are at any angle to them).
    let e = edge_error(0.5, 17.0);
    let fine = edge_error(0.25, 17.0);
    // An edge parallel to the triangles' edges: the midpoint rule's worst case.
    let aligned = edge_error(0.5, 0.0);
    let f = |v: [f64; 3]| format!("{:.2e}/{:.2e}/{:.2e}", v[0], v[1], v[2]);
    println!(
        "truth vs Σ wᵢ Φ(d/σᵢ) across a straight edge, rel. L2 (R/G/B): at 17°: spacing 0.5 σ {}, 0.25 σ {}; \
         parallel to the triangles, 0.5 σ: {}",
        f(e),
        f(fine),
        f(aligned)
    );
    for c in 0..3 {
        assert!(e[c] < 1e-3, "channel {c}: {:.3e} over 0.1 %", e[c]);
        assert!(fine[c] < 1e-3, "channel {c} at the finer spacing: {:.3e}", fine[c]);
        assert!(aligned[c] < 5e-3, "channel {c}, aligned edge: {:.3e}", aligned[c]);
    }
}

#[test]
fn uniform_light_on_a_plane_conserves_energy() {
    let scene = edge_scene(false);
    let surface = Surface::new(&scene);
    let lighting = Lighting::new(&scene, &surface);
    let d = Diffusion::new(&surface, &lighting, 0.5);
    let mut s = d.scratch();
    let mut worst = 0.0f64;
    for i in 0..40 {
        // Points up to 20 mm from the centre: more than a reach from the border at 40 mm.
        let (x, y) = (-20.0 + i as f64 + 0.31, (i as f64 * 0.77) % 20.0 - 10.0);
        let p = point(x, y);
        let e = lighting.irradiance(&p);
        assert!((e - DVec3::ONE).abs().max_element() < 1e-12, "E = {e} under a unit light");
        let m = d.exitance(p.pos, 1.0, || e, &mut s);
        worst = worst.max((m - e).abs().max_element());
    }
    println!("uniform plane: max |M − E| = {worst:.2e}");
    assert!(worst < 1e-3, "M differs from E by {worst:.3e} (energy not conserved)");
    // And near the border it must lose energy (no renormalisation): the check can fail.
    let p = point(39.5, 0.0);
    let m = d.exitance(p.pos, 1.0, || lighting.irradiance(&p), &mut s);
    assert!(m.x < 0.9, "at the border red M = {} (expected a loss)", m.x);
}

#[test]
fn sphere_irradiance_is_n_dot_l_and_its_shadow_is_exact() {
    let l = Vec3::new(0.3, 0.8, 0.52).normalize();
    // A sphere, and a small sphere between it and the light casting a shadow on it.
    let mut mesh = common::sphere(50.0, 96, 48, Vec3::ZERO);
    let small = common::sphere(10.0, 24, 12, l * 120.0);
    let base = mesh.vertices.len() as u32;
    mesh.vertices.extend(small.vertices);
    mesh.indices.extend(small.indices.iter().map(|i| i + base));
    let scene = Scene::with_mesh(mesh, 1.0, vec![Light::directional(l, Vec3::new(1.0, 0.8, 0.6), true)]);
    let surface = Surface::new(&scene);
    let lighting = Lighting::new(&scene, &surface);
    let (mut lit, mut shadowed, mut dark) = (0, 0, 0);
    for t in 0..surface.tris.len() {
        // Triangle centroids of the big sphere; the true normal is the direction.
        let p = surface.point(t, [1.0 / 3.0; 3]);
        if p.pos.length() > 60.0 {
            continue;
        }
        let e = lighting.irradiance(&p);
        let ndl = p.normal.dot(l.as_dvec3());
        // The small sphere's shadow: the ray toward the light passes within 10 mm of its
        // centre (a 1 mm band either side is left out: the small sphere is faceted).
        let centre = l.as_dvec3() * 120.0;
        let along = (centre - p.pos).dot(l.as_dvec3());
        let miss = ((centre - p.pos) - l.as_dvec3() * along).length();
        let want = if along > 0.0 && miss < 9.0 {
            shadowed += 1;
            0.0
        } else if along > 0.0 && miss < 11.0 {
            continue;
        } else {
            ndl.max(0.0)
        };
        if ndl < 0.05 && ndl > -0.05 {
            continue; // the terminator of a faceted sphere
        }
        if want > 0.0 {
            lit += 1;
        } else {
            dark += 1;
        }
        let want = DVec3::new(1.0, 0.8, 0.6) * want;
        assert!((e - want).abs().max_element() < 1e-6, "triangle {t}: E {e}, analytic {want}");
    }
    println!("sphere: {lit} lit, {shadowed} in the small sphere's shadow, {dark} dark triangles match N·L");
    assert!(lit > 1000 && shadowed > 20 && dark > 1000);
}

#[test]
fn halving_the_spacing_changes_the_truth_by_under_a_tenth_of_a_percent() {
    let mut scene = Scene::builtin_default().unwrap();
    scene.output = [40, 40];
    let t = |spacing: f64| truth::render(&scene, &TruthSettings { spacing, threads: 0 }, &|_, _| {}).unwrap();
    let (a, b) = (t(0.5), t(0.25));
    let (mut num, mut den) = (0.0, 0.0);
    let mut skin = 0;
    for i in 0..a.skin.len() {
        assert_eq!(a.skin[i], b.skin[i]);
        if a.skin[i] {
            skin += 1;
            for c in 0..3 {
                assert!(a.diffuse[i][c].is_finite() && a.full[i][c].is_finite());
                num += (a.diffuse[i][c] as f64 - b.diffuse[i][c] as f64).powi(2);
                den += (b.diffuse[i][c] as f64).powi(2);
            }
        }
    }
    let rel = (num / den).sqrt();
    println!(
        "built-in head, {skin} skin pixels: spacing 0.5 σ ({:.1} s) vs 0.25 σ ({:.1} s): rel. L2 {rel:.2e}",
        a.seconds, b.seconds
    );
    assert!(skin > 400, "only {skin} skin pixels");
    assert!(den > 0.0);
    assert!(rel < 1e-3, "halving the spacing changed M by {rel:.3e}");
}

#[test]
fn gpu_error_across_a_straight_shadow_edge() {
    // The GPU path on the edge scene, against the truth: stated for the paper's blur and
    // the default preset, and bounded loosely so that a broken path fails.
    let mut scene = edge_scene_at(true, 17.0);
    scene.camera = dermis::scene::Camera {
        position: Vec3::new(0.0, 0.0, 60.0),
        target: Vec3::ZERO,
        fov_deg: 30.0,
        near: 10.0,
        far: 200.0,
    };
    scene.output = [64, 64];
    scene.material.specular_scale = 0.0;
    let t = truth::render(&scene, &TruthSettings::default(), &|_, _| {}).unwrap();
    let ctx = common::ctx();
    let dir = common::out_dir("truth_edge");
    let mut errors = vec![];
    for (name, q) in
        [("paper (uniform disc)", dermis::scene::Quality::seed_blur()), ("default preset", Default::default())]
    {
        scene.quality = dermis::scene::Quality { light_map: 256, shadow_map: 256, ..q };
        let mut r = Renderer::new(&ctx, &scene).unwrap();
        let c = dermis_lab::study::compare_with_truth(&mut r, &scene, &t).unwrap();
        common::assert_clean(&ctx);
        let e = c.error;
        println!(
            "GPU path across a straight shadow edge, {name} at light map 256, shadow map 256: rel. L2 {:.4}, p99 {:.3}, FLIP {:.4} over {} px",
            e.rel_l2_all,
            e.p99,
            e.flip.unwrap_or(f64::NAN),
            e.pixels
        );
        let file = format!("gpu_{}.png", if name.starts_with("paper") { "paper" } else { "default" });
        dermis::image_io::save_png_atomic(&dir.join(file), 64, 64, image::ColorType::Rgb8, &c.gpu_rgb8).unwrap();
        dermis::image_io::save_png_atomic(&dir.join("truth.png"), 64, 64, image::ColorType::Rgb8, &c.truth_rgb8)
            .unwrap();
        assert!(e.pixels > 3000, "{} skin pixels", e.pixels);
        errors.push(e.rel_l2_all);
    }
    // The profile-matched kernel is the closer of the two; neither is far off.
    assert!(errors[1] < errors[0], "default {} vs paper {}", errors[1], errors[0]);
    assert!(errors[1] > 0.0 && errors[1] < 0.1, "default preset rel. L2 {}", errors[1]);
}

#[test]
fn a_truth_past_the_limit_is_refused_with_the_limit_named() {
    // Too many skin pixels: the head fills most of an 8192² close-up, ~40 M pixels.
    let mut scene = Scene::builtin_default().unwrap();
    scene.set_view(dermis::scene::View::Close);
    scene.output = [8192, 8192];
    let skin = truth::estimate_skin_pixels(&scene, &truth::surface::Surface::new(&scene).tracer);
    assert!(skin > truth::MAX_TRUTH_SKIN_PIXELS, "{skin}");
    let e = truth::render(&scene, &TruthSettings::default(), &|_, _| {}).unwrap_err().to_string();
    assert!(e.contains("limit") && e.contains("skin pixels"), "{e}");
    // The far view at 2048² covers a few per cent of the image: it is taken (estimated only
    // here; the far view's truth at 2048² is in bench/paths).
    scene.set_view(dermis::scene::View::Far);
    scene.output = [2048, 2048];
    truth::check_size(&scene).unwrap();
    // Too many triangles at any size: refused before anything is built.
    let mut big = Scene::builtin_default().unwrap();
    big.output = [8, 8];
    while big.mesh.triangle_count() <= truth::MAX_TRUTH_TRIANGLES {
        big.mesh = big.mesh.subdivided();
    }
    let e = truth::render(&big, &TruthSettings::default(), &|_, _| {}).unwrap_err().to_string();
    assert!(e.contains("triangles, past the limit"), "{e}");
}
