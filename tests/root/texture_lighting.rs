//! The texture-space lighting pass against the CPU reference (`reference::irradiance`).
//!
//! Tolerance: |gpu - cpu| <= 2e-3 + 2e-3 × |cpu| per channel (fp16 storage is 2^-11
//! relative; interpolation is f32 on the GPU), at texels whose centre is more than 0.1
//! texel inside a triangle (lavapipe snaps vertices to 1/256 texel). Nearer edges the
//! rasterizers may assign a texel to different
//! triangles (top-left rule), which is a stated, allowed difference; at least 99.5 % of
//! those edge texels must still agree on coverage.

use crate::common;

use dermis::scene::{Light, Mesh, Scene};
use dermis::{FrameOptions, Renderer, Target};
use dermis_lab::reference::irradiance::light_map;
use glam::Vec3;

fn check(name: &str, mesh: Mesh, mm: f32, size: u32, lights: Vec<Light>) {
    let ctx = common::ctx();
    let mut scene = Scene::with_mesh(mesh, mm, lights);
    scene.quality.light_map = size;
    scene.quality.shadow_map = 256;
    scene.quality.blur_passes = 0;
    scene.output = [64, 64];
    let mut r = Renderer::new(&ctx, &scene).unwrap();
    r.poison_targets().unwrap();
    r.render(&scene, &FrameOptions::default()).unwrap();
    let (w, h, ch, gpu) = r.read(Target::LightMapA).unwrap();
    assert_eq!((w, h, ch), (size, size, 4));
    common::assert_finite("light map", &gpu);
    let cpu = light_map(&scene.mesh, &scene.lights, size, &|_, _, _| 1.0);

    let (mut interior, mut bad, mut edge, mut edge_cov_mismatch, mut lit) = (0, 0, 0, 0, 0);
    let mut worst = 0.0f64;
    for (i, c) in cpu.iter().enumerate() {
        let g = &gpu[i * 4..i * 4 + 4];
        let gpu_covered = g[3] < 0.5;
        if c.covered && c.edge_distance > 0.1 {
            interior += 1;
            assert!(gpu_covered, "{name}: interior texel {i} uncovered on the GPU");
            for (gk, ck) in g.iter().zip(c.rgb) {
                let d = (*gk as f64 - ck).abs();
                worst = worst.max(d);
                if d > 2e-3 + 2e-3 * ck.abs() {
                    bad += 1;
                }
            }
            if c.rgb[0] > 0.05 {
                lit += 1;
            }
        } else {
            edge += 1;
            if gpu_covered != c.covered {
                edge_cov_mismatch += 1;
            }
        }
    }
    // Write what was compared, to be looked at.
    let px: Vec<u8> = gpu
        .chunks_exact(4)
        .flat_map(
            |t| if t[3] >= 1.0 { [0, 0, 60] } else { [t[0], t[1], t[2]].map(|v| (v.clamp(0.0, 1.0) * 255.0) as u8) },
        )
        .collect();
    image::save_buffer(
        common::out_dir("texture_lighting").join(format!("{name}.png")),
        &px,
        w,
        h,
        image::ColorType::Rgb8,
    )
    .unwrap();
    println!("{name}: {interior} interior texels, {lit} lit, worst |diff| {worst:.2e}, {bad} over tolerance; {edge} edge/outside texels, {edge_cov_mismatch} coverage mismatches");
    assert!(interior > (size * size / 20) as usize, "{name}: too few covered texels ({interior})");
    assert!(lit > interior / 5, "{name}: the light map is mostly black ({lit} lit of {interior})");
    assert_eq!(bad, 0, "{name}: {bad} channel values over tolerance (worst {worst})");
    assert!(
        (edge_cov_mismatch as f64) <= 0.005 * edge as f64,
        "{name}: {edge_cov_mismatch} edge coverage mismatches of {edge}"
    );
    common::assert_clean(&ctx);
}

#[test]
fn builtin_head_matches_reference() {
    let head = dermis::scene::builtin::build(1);
    check(
        "builtin_head",
        head.mesh,
        45.0,
        256,
        vec![Light::directional(Vec3::new(-0.5, 0.4, 0.8), Vec3::new(1.0, 0.9, 0.8), false)],
    );
}

#[test]
fn builtin_head_two_lights_sum() {
    let head = dermis::scene::builtin::build(1);
    check(
        "builtin_head_two_lights",
        head.mesh,
        45.0,
        128,
        vec![
            Light::directional(Vec3::new(-0.5, 0.4, 0.8), Vec3::new(1.0, 0.9, 0.8), false),
            Light::directional(Vec3::new(0.9, -0.2, -0.3), Vec3::new(0.2, 0.3, 0.6), false),
        ],
    );
}

#[test]
fn real_head_matches_reference() {
    let Some(path) = common::real_head() else { return };
    let mesh = Mesh::load_obj(&path).unwrap();
    check("real_head", mesh, 45.0, 256, vec![Light::directional(Vec3::new(-0.5, 0.4, 0.8), Vec3::ONE, false)]);
}
