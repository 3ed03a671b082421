//! The rest of the paper's look, each against an analytic expectation or a CPU reference:
//! translucent shadows, specular shadow dimming, rim light, several lights through one
//! blur, and transmittance through thin parts. Validation clean throughout.

use crate::common;

use dermis::kernel::profile::transmittance;
use dermis::passes::final_pass::FinalVariant;
use dermis::scene::{Camera, Light, LightKind, Mesh, Scene, Translucent, Vertex};
use dermis::{FrameOptions, Renderer, Target};
use glam::{Vec2, Vec3};

/// An axis-aligned box with one UV island per face (faces laid out in a 3×2 grid of `cell`).
fn add_box(m: &mut Mesh, lo: Vec3, hi: Vec3, uv0: Vec2, cell: f32) {
    let faces: [(Vec3, [Vec3; 4]); 6] = [
        (
            Vec3::Z,
            [
                Vec3::new(lo.x, lo.y, hi.z),
                Vec3::new(hi.x, lo.y, hi.z),
                Vec3::new(hi.x, hi.y, hi.z),
                Vec3::new(lo.x, hi.y, hi.z),
            ],
        ),
        (
            Vec3::NEG_Z,
            [
                Vec3::new(hi.x, lo.y, lo.z),
                Vec3::new(lo.x, lo.y, lo.z),
                Vec3::new(lo.x, hi.y, lo.z),
                Vec3::new(hi.x, hi.y, lo.z),
            ],
        ),
        (
            Vec3::X,
            [
                Vec3::new(hi.x, lo.y, hi.z),
                Vec3::new(hi.x, lo.y, lo.z),
                Vec3::new(hi.x, hi.y, lo.z),
                Vec3::new(hi.x, hi.y, hi.z),
            ],
        ),
        (
            Vec3::NEG_X,
            [
                Vec3::new(lo.x, lo.y, lo.z),
                Vec3::new(lo.x, lo.y, hi.z),
                Vec3::new(lo.x, hi.y, hi.z),
                Vec3::new(lo.x, hi.y, lo.z),
            ],
        ),
        (
            Vec3::Y,
            [
                Vec3::new(lo.x, hi.y, hi.z),
                Vec3::new(hi.x, hi.y, hi.z),
                Vec3::new(hi.x, hi.y, lo.z),
                Vec3::new(lo.x, hi.y, lo.z),
            ],
        ),
        (
            Vec3::NEG_Y,
            [
                Vec3::new(lo.x, lo.y, lo.z),
                Vec3::new(hi.x, lo.y, lo.z),
                Vec3::new(hi.x, lo.y, hi.z),
                Vec3::new(lo.x, lo.y, hi.z),
            ],
        ),
    ];
    for (f, (n, c)) in faces.iter().enumerate() {
        let o = uv0 + Vec2::new((f % 3) as f32 * cell, (f / 3) as f32 * cell);
        let b = m.vertices.len() as u32;
        let uvs = [Vec2::new(0.05, 0.05), Vec2::new(0.95, 0.05), Vec2::new(0.95, 0.95), Vec2::new(0.05, 0.95)];
        for k in 0..4 {
            m.vertices.push(Vertex::new(c[k].into(), (*n).into(), (o + uvs[k] * cell).into()));
        }
        m.indices.extend_from_slice(&[b, b + 1, b + 2, b, b + 2, b + 3]);
    }
}

fn plane_mesh(half: f32) -> Mesh {
    let mut m = Mesh::default();
    for (x, z, u, v) in
        [(-1.0f32, 1.0f32, 0.02f32, 0.02f32), (1.0, 1.0, 0.98, 0.02), (1.0, -1.0, 0.98, 0.98), (-1.0, -1.0, 0.02, 0.98)]
    {
        m.vertices.push(Vertex::new([x * half, 0.0, z * half], [0.0, 1.0, 0.0], [u, v]));
    }
    m.indices = vec![0, 1, 2, 0, 2, 3];
    m.compute_tangents();
    m
}

fn small(mut s: Scene, light_map: u32) -> Scene {
    s.quality.light_map = light_map;
    s.quality.shadow_map = 512;
    s.quality.blur_passes = 0;
    s.output = [128, 128];
    s
}

#[test]
fn translucent_shadow_colour_behind_a_red_pane() {
    let l = Vec3::new(0.2, 1.0, 0.1).normalize();
    let mut s = small(Scene::with_mesh(plane_mesh(1.0), 45.0, vec![Light::directional(l, Vec3::ONE, true)]), 256);
    let pane = Translucent::pane(Vec3::new(0.0, 0.8, 0.0), Vec3::Y, [0.8, 0.8], Vec3::new(1.0, 0.15, 0.1), 0.85);
    let transmit = Vec3::ONE - pane.absorbance();
    s.translucent.push(pane);
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, &s).unwrap();
    r.poison_targets().unwrap();
    r.render(&s, &FrameOptions::default()).unwrap();
    let (_, _, _, lm) = r.read(Target::LightMapA).unwrap();
    let (_, _, _, ts) = r.read(Target::TranslucentShadow).unwrap();
    common::assert_finite("light map", &lm);
    common::assert_finite("translucent shadow", &ts);
    common::assert_clean(&ctx);
    let refmap = dermis_lab::reference::irradiance::light_map(&s.mesh, &s.lights, 256, &|_, _, _| 1.0);
    let (mut inside, mut outside, mut bad) = (0, 0, 0);
    for (i, t) in refmap.iter().enumerate() {
        if !t.covered || t.edge_distance < 0.5 {
            continue;
        }
        let p = Vec3::new(t.pos[0] as f32, 0.0, t.pos[2] as f32);
        let hit = p + l * (0.8 / l.y);
        let d = (hit.x.abs() - 0.4).max(hit.z.abs() - 0.4);
        if d.abs() < 0.05 {
            continue; // shadow edge (bilinear lookup)
        }
        let expect = if d < 0.0 {
            inside += 1;
            transmit
        } else {
            outside += 1;
            Vec3::ONE
        } * l.y;
        let g = Vec3::new(lm[i * 4], lm[i * 4 + 1], lm[i * 4 + 2]);
        if (g - expect).abs().max_element() > 3e-3 {
            bad += 1;
        }
    }
    println!("red pane: {inside} tinted and {outside} clear texels checked, {bad} wrong; expected tint {transmit:?}");
    assert!(inside > 1000 && outside > 10000);
    assert_eq!(bad, 0);
}

fn occluder_scene() -> (Scene, Vec3) {
    let mut m = plane_mesh(1.0);
    // A small opaque square above the plane, its own UV island (corner of the map).
    let b = m.vertices.len() as u32;
    for (x, z, u, v) in
        [(-1.0f32, 1.0f32, 0.0f32, 0.0f32), (1.0, 1.0, 0.01, 0.0), (1.0, -1.0, 0.01, 0.01), (-1.0, -1.0, 0.0, 0.01)]
    {
        m.vertices.push(Vertex::new([x * 0.3 - 0.3, 0.5, z * 0.3], [0.0, 1.0, 0.0], [u, v]));
    }
    m.indices.extend_from_slice(&[b, b + 1, b + 2, b, b + 2, b + 3]);
    m.compute_tangents();
    // The light leans toward +X, so the shadow falls at x in [-0.9, -0.3]; the camera looks
    // down from the -X side, so the occluder does not hide its own shadow.
    let l = Vec3::new(0.6, 1.0, 0.0).normalize();
    let mut s = small(Scene::with_mesh(m, 45.0, vec![Light::directional(l, Vec3::ONE, true)]), 256);
    s.camera = Camera { position: Vec3::new(-1.5, 3.0, 0.3), target: Vec3::ZERO, fov_deg: 50.0, near: 0.5, far: 10.0 };
    s.material.exponent_range = [2.0, 2.0];
    s.material.specular_scale = 4.0;
    s.material.f0 = 0.5; // a strong, easily measured highlight
    (s, l)
}

fn render_final(s: &Scene, variant: FinalVariant) -> Vec<u8> {
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, s).unwrap();
    r.poison_targets().unwrap();
    r.render(s, &FrameOptions { variant, ..FrameOptions::default() }).unwrap();
    let (_, _, px) = r.read_final_rgba8().unwrap();
    common::assert_clean(&ctx);
    px
}

#[test]
fn specular_is_dimmed_in_shadow_and_kept_in_light() {
    let (s, _) = occluder_scene();
    let only = FinalVariant { specular: true, rim: false, specular_only: true };
    let shadowed = render_final(&s, only);
    let mut open = s.clone();
    open.lights[0].shadows = false;
    let unshadowed = render_final(&open, only);
    let (w, h) = (s.output[0] as usize, s.output[1] as usize);
    image::save_buffer(
        common::out_dir("effects").join("specular_shadowed.png"),
        &shadowed,
        w as u32,
        h as u32,
        image::ColorType::Rgba8,
    )
    .unwrap();
    // Pixel classes from the unshadowed frame: where the occluder's shadow falls on the
    // plane (below the occluder, x in [-0.6, 0], z in [-0.3, 0.3]) and far from it.
    let inv = s.camera.view_proj(1.0).inverse();
    let (mut dark, mut lit, mut dimmed, mut kept) = (0, 0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let ndc = |z: f32| {
                inv.project_point3(Vec3::new(
                    (x as f32 + 0.5) / w as f32 * 2.0 - 1.0,
                    (y as f32 + 0.5) / h as f32 * 2.0 - 1.0,
                    z,
                ))
            };
            let (a, b) = (ndc(0.0), ndc(1.0));
            let p = a + (b - a) * (a.y / (a.y - b.y));
            if p.x.abs() > 0.95 || p.z.abs() > 0.95 {
                continue;
            }
            let i = (y * w + x) * 4;
            // The occluder, seen from the camera, covers x', z' in [-0.42, 0.3] of the plane.
            let behind_occluder = p.x > -0.5 && p.x < 0.4 && p.z > -0.5 && p.z < 0.4;
            let in_shadow = !behind_occluder && p.x > -0.85 && p.x < -0.55 && p.z.abs() < 0.25;
            let far = !behind_occluder && (p.x > 0.45 || p.z.abs() > 0.5) && !(p.x < -0.2 && p.z.abs() < 0.5);
            if in_shadow {
                dark += 1;
                dimmed += (shadowed[i] as i32 <= (unshadowed[i] as i32) / 4) as usize;
            } else if far {
                lit += 1;
                kept += ((shadowed[i] as i32 - unshadowed[i] as i32).abs() <= 1) as usize;
            }
        }
    }
    let bright = unshadowed.chunks_exact(4).filter(|p| p[0] > 40).count();
    println!("specular: {dimmed} of {dark} shadowed pixels dimmed, {kept} of {lit} lit pixels unchanged; {bright} bright pixels unshadowed");
    assert!(bright > 1000, "the specular image is too dark to test ({bright} bright pixels)");
    assert!(lit > 1000 && kept == lit, "lit specular changed ({kept} of {lit})");
    assert!(dark > 0 && dimmed as f64 >= 0.95 * dark as f64, "shadowed specular not dimmed ({dimmed} of {dark})");
}

#[test]
fn rim_light_only_when_backlit() {
    let head = dermis::scene::builtin::build(1);
    let mut s = small(Scene::with_mesh(head.mesh, 45.0, vec![]), 256);
    let view_dir = (s.camera.position - s.camera.target).normalize();
    let rim_on = FinalVariant { specular: false, rim: true, specular_only: false };
    let rim_off = FinalVariant { specular: false, rim: false, specular_only: false };
    let mut sum = |to_light: Vec3| {
        s.lights = vec![Light::directional(to_light, Vec3::splat(2.0), false)];
        let a = render_final(&s, rim_on);
        let b = render_final(&s, rim_off);
        let d: i64 = a.iter().zip(&b).map(|(x, y)| *x as i64 - *y as i64).sum();
        let neg = a.iter().zip(&b).filter(|(x, y)| x < y).count();
        (d, neg)
    };
    let (front, neg_f) = sum(view_dir);
    let (back, neg_b) = sum(-view_dir);
    println!("rim: summed difference {front} with the light in front, {back} backlit");
    assert_eq!(front, 0, "rim light with the light in front of the object");
    assert!(back > 10_000, "no rim light when backlit ({back})");
    assert_eq!(neg_f + neg_b, 0, "the rim light only adds");
}

#[test]
fn three_lights_equal_the_sum_of_one_each_with_the_same_blur() {
    let head = dermis::scene::builtin::build(1);
    let lights = vec![
        Light::directional(Vec3::new(-0.5, 0.4, 0.8), Vec3::new(1.0, 0.9, 0.8), true),
        Light::directional(Vec3::new(0.9, -0.1, 0.2), Vec3::new(0.2, 0.3, 0.6), false),
        Light {
            kind: LightKind::Spot {
                position: Vec3::new(0.0, 4.0, 6.0),
                axis: Vec3::new(0.0, -4.0, -6.0).normalize(),
                cos_outer: 0.9,
                cos_inner: 0.95,
            },
            radiance: Vec3::new(0.5, 0.4, 0.3),
            shadows: false,
        },
    ];
    let mut s = small(Scene::with_mesh(head.mesh, 45.0, lights.clone()), 192);
    s.quality.blur_passes = 2;
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, &s).unwrap();
    let all = r.render(&s, &FrameOptions::default()).unwrap();
    let (_, _, _, sum3) = r.read(Target::Blurred).unwrap();
    let mut acc = vec![0.0f32; sum3.len()];
    for (i, l) in lights.iter().enumerate() {
        // Keep the key light's shadow map for its own light only, as in the 3-light frame.
        let mut one = s.clone();
        one.lights = vec![*l];
        let t = r.render(&one, &FrameOptions::default()).unwrap();
        assert_eq!(
            t.passes.iter().filter(|p| p.0.starts_with("blur")).count(),
            all.passes.iter().filter(|p| p.0.starts_with("blur")).count()
        );
        let (_, _, _, m) = r.read(Target::Blurred).unwrap();
        for (a, v) in acc.iter_mut().zip(&m) {
            *a += v;
        }
        let _ = i;
    }
    common::assert_clean(&ctx);
    let blur_passes = all.passes.iter().filter(|p| p.0.starts_with("blur")).count();
    assert_eq!(blur_passes, 2, "the blur pass count does not grow with the lights");
    let (mut worst, mut n) = (0.0f32, 0);
    for i in 0..sum3.len() / 4 {
        if sum3[i * 4 + 3] >= 1.0 {
            continue;
        }
        n += 1;
        for c in 0..3 {
            worst = worst.max((sum3[i * 4 + c] - acc[i * 4 + c]).abs() / (1.0 + acc[i * 4 + c]));
        }
    }
    println!("3 lights vs sum of 1-light maps: {n} texels, worst relative difference {worst:.2e}, {blur_passes} blur passes each");
    assert!(n > 5000);
    assert!(worst < 3e-3, "3-light map differs from the sum ({worst})");
}

#[test]
fn transmittance_through_a_thin_slab_not_a_thick_block() {
    // 1 unit = 1 mm. A 2 mm slab and a 40 mm block, lit from behind (-Z); camera in front.
    let mut m = Mesh::default();
    add_box(&mut m, Vec3::new(-22.0, -10.0, 0.0), Vec3::new(-2.0, 10.0, 2.0), Vec2::new(0.0, 0.0), 0.16);
    add_box(&mut m, Vec3::new(2.0, -10.0, -38.0), Vec3::new(22.0, 10.0, 2.0), Vec2::new(0.5, 0.5), 0.16);
    m.compute_tangents();
    let radiance = Vec3::new(1.0, 0.9, 0.8);
    let mut s = small(Scene::with_mesh(m, 1.0, vec![Light::directional(Vec3::NEG_Z, radiance, true)]), 256);
    s.quality.shadow_map = 1024;
    s.material.transmittance = 1.0;
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, &s).unwrap();
    r.poison_targets().unwrap();
    r.render(&s, &FrameOptions::default()).unwrap();
    let (_, _, _, lm) = r.read(Target::LightMapA).unwrap();
    common::assert_finite("light map", &lm);
    common::assert_clean(&ctx);
    let refmap = dermis_lab::reference::irradiance::light_map(&s.mesh, &s.lights, 256, &|_, _, _| 1.0);
    let expect = transmittance(2.0);
    let (mut thin, mut thick) = (vec![], vec![]);
    for (i, t) in refmap.iter().enumerate() {
        // Front faces (z = 2), away from the edges.
        if !t.covered || (t.pos[2] - 2.0).abs() > 1e-4 || t.pos[1].abs() > 8.0 {
            continue;
        }
        let x = t.pos[0];
        if (-20.0..-4.0).contains(&x) {
            thin.push(lm[i * 4]);
        } else if (4.0..20.0).contains(&x) {
            thick.push(lm[i * 4]);
        }
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
    let (t_thin, t_thick) = (mean(&thin), mean(&thick));
    // Front faces face away from the light: the wrap term is clamp(-N·L) = 1.
    let want = radiance.x * expect[0] as f32;
    println!("transmittance: thin slab red {t_thin:.4} (reference {want:.4}), thick block red {t_thick:.2e}; {} and {} texels", thin.len(), thick.len());
    assert!(thin.len() > 500 && thick.len() > 500);
    assert!(t_thick < 1e-4, "light through 40 mm ({t_thick})");
    assert!(t_thin > 0.05, "no light through 2 mm ({t_thin})");
    assert!((t_thin - want).abs() < 0.1 * want, "thin slab {t_thin} vs reference {want}");
}

#[test]
fn no_transmittance_at_the_terminator_of_a_thick_sphere() {
    // 1 unit = 1 mm: a sphere 60 mm across, lit from behind (−Z). Near its terminator the
    // shadow map's chord toward the light is a few millimetres, but the body is 60 mm
    // thick: the geometry map's inward thickness bounds the chord below, so nothing comes
    // through (the thin slab test above shows that thin parts still transmit).
    let mut m = common::sphere(30.0, 96, 48, Vec3::new(-35.0, 0.0, 0.0));
    m.compute_tangents();
    let radiance = Vec3::new(1.0, 0.9, 0.8);
    let mut s = small(Scene::with_mesh(m, 1.0, vec![Light::directional(Vec3::NEG_Z, radiance, true)]), 256);
    s.quality.shadow_map = 1024;
    s.material.transmittance = 1.0;
    let ctx = common::ctx();
    let read = |s: &Scene| {
        let mut r = Renderer::new(&ctx, s).unwrap();
        r.poison_targets().unwrap();
        r.render(s, &FrameOptions::default()).unwrap();
        let lm = r.read(Target::LightMapA).unwrap().3;
        common::assert_finite("light map", &lm);
        lm
    };
    let with = read(&s);
    let mut off = s.clone();
    off.material.transmittance = 0.0;
    let without = read(&off);
    common::assert_clean(&ctx);
    let refmap = dermis_lab::reference::irradiance::light_map(&s.mesh, &s.lights, 256, &|_, _, _| 1.0);
    let (mut ring, mut gained, mut worst) = (0, 0.0f64, 0.0f32);
    for (i, t) in refmap.iter().enumerate() {
        if !t.covered || t.edge_distance < 0.5 {
            continue;
        }
        // The dark side's band next to the terminator: N·L in (−0.1, 0).
        let ndl = -(t.pos[2] as f32) / 30.0;
        if (-0.1..0.0).contains(&ndl) {
            ring += 1;
            let g = with[i * 4] - without[i * 4];
            gained += g as f64;
            worst = worst.max(g);
        }
    }
    // The chord toward the light at N·L = −c is 2 r c: 3 mm at c = 0.05, where the chord
    // alone gives T(3 mm) × c of the light.
    println!(
        "thick sphere: {ring} texels in the band behind the terminator, transmitted red {gained:.2e} in all, worst {worst:.2e} \
         (the chord alone: {:.1e} at N·L = -0.05)",
        radiance.x as f64 * transmittance(3.0)[0] * 0.05
    );
    assert!(ring > 500, "too few texels in the band ({ring})");
    assert!(worst < 1e-4, "light through 60 mm near the terminator ({worst})");
}

#[test]
fn rim_light_weighed_by_openness() {
    // The built-in head backlit: with the geometry map's openness at 0 the rim light is
    // gone; with the baked map it is nowhere brighter than with openness 1, and darker
    // somewhere (its creases: the ears' hollows, the nose's sides).
    let head = dermis::scene::builtin::build(1);
    let mut s = small(Scene::with_mesh(head.mesh, 45.0, vec![]), 256);
    s.output = [192, 192];
    let view_dir = (s.camera.position - s.camera.target).normalize();
    s.lights = vec![Light::directional(-view_dir + Vec3::new(0.5, 0.3, 0.0), Vec3::splat(2.0), false)];
    let rim_on = FinalVariant { specular: false, rim: true, specular_only: false };
    let rim_off = FinalVariant { specular: false, rim: false, specular_only: false };
    let base = render_final(&s, rim_off);
    let with_map = |open: Option<u8>| {
        let mut t = s.clone();
        if let Some(o) = open {
            for px in t.material.geometry_map.bytes.chunks_exact_mut(4) {
                px[1] = o;
            }
        }
        let img = render_final(&t, rim_on);
        img.iter().zip(&base).map(|(a, b)| *a as i64 - *b as i64).collect::<Vec<i64>>()
    };
    let (closed, baked, open) = (with_map(Some(0)), with_map(None), with_map(Some(255)));
    let sum = |v: &[i64]| v.iter().sum::<i64>();
    let brighter = baked.iter().zip(&open).filter(|(b, o)| **b > **o + 1).count();
    let darker = baked.iter().zip(&open).filter(|(b, o)| **b + 2 < **o).count();
    println!(
        "rim: summed gain {} with openness 0, {} baked, {} with openness 1; {darker} channel values darker than open, {brighter} brighter",
        sum(&closed),
        sum(&baked),
        sum(&open)
    );
    assert_eq!(sum(&closed), 0, "rim light where the openness is 0");
    assert!(sum(&open) > 10_000, "no rim light with openness 1");
    assert_eq!(brighter, 0, "the baked openness brightens the rim");
    assert!(darker > 20 && sum(&baked) < sum(&open), "the baked openness attenuates no crease");
}
