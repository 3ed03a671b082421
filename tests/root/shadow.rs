//! The shadow map and its PCF lookup in the lighting pass, against exact visibility on a
//! small case: a square occluder above a receiver plane, lit from above at an angle.
//! Away from the penumbra (PCF footprint + normal offset + 2 shadow texels) the light map
//! must be N·L where the ray to the light is free and 0 where the occluder blocks it,
//! within 2e-3; no lit texel of the receiver may show acne.

use crate::common;

use dermis::scene::{Light, Mesh, Scene, Vertex};
use dermis::{FrameOptions, Renderer, Target};
use glam::{Vec2, Vec3};

fn quad(mesh: &mut Mesh, centre: Vec3, half: f32, uv0: Vec2, uv1: Vec2) {
    let b = mesh.vertices.len() as u32;
    for (dx, dz, u, v) in
        [(-1.0, 1.0, uv0.x, uv0.y), (1.0, 1.0, uv1.x, uv0.y), (1.0, -1.0, uv1.x, uv1.y), (-1.0, -1.0, uv0.x, uv1.y)]
    {
        mesh.vertices.push(Vertex::new(
            (centre + Vec3::new(dx * half, 0.0, dz * half)).into(),
            [0.0, 1.0, 0.0],
            [u, v],
        ));
    }
    // Counter-clockwise seen from +Y.
    mesh.indices.extend_from_slice(&[b, b + 1, b + 2, b, b + 2, b + 3]);
}

#[test]
fn occluder_shadow_matches_visibility() {
    let mut mesh = Mesh::default();
    quad(&mut mesh, Vec3::ZERO, 1.0, Vec2::new(0.02, 0.02), Vec2::new(0.62, 0.98));
    let (oc, oh) = (Vec3::new(0.1, 0.6, -0.1), 0.3);
    quad(&mut mesh, oc, oh, Vec2::new(0.7, 0.3), Vec2::new(0.98, 0.7));
    mesh.compute_tangents();
    let l = Vec3::new(0.35, 1.0, 0.25).normalize();
    let ctx = common::ctx();
    let mut scene = Scene::with_mesh(mesh, 45.0, vec![Light::directional(l, Vec3::ONE, true)]);
    let size = 256;
    scene.quality.light_map = size;
    scene.quality.shadow_map = 512;
    scene.quality.blur_passes = 0;
    scene.output = [64, 64];
    let mut r = Renderer::new(&ctx, &scene).unwrap();
    r.poison_targets().unwrap();
    r.render(&scene, &FrameOptions::default()).unwrap();
    let (_, _, _, gpu) = r.read(Target::LightMapA).unwrap();
    let (_, _, _, sm) = r.read(Target::ShadowMap).unwrap();
    common::assert_finite("light map", &gpu);
    common::assert_finite("shadow map", &sm);
    assert!(sm.iter().any(|d| *d < 1.0), "the shadow map is empty");
    common::assert_clean(&ctx);
    let px: Vec<u8> =
        gpu.chunks_exact(4).flat_map(|t| [t[0], t[1], t[2]].map(|v| (v.clamp(0.0, 1.0) * 255.0) as u8)).collect();
    image::save_buffer(
        common::out_dir("shadow").join("occluder_light_map.png"),
        &px,
        size,
        size,
        image::ColorType::Rgb8,
    )
    .unwrap();

    let (_, radius) = scene.mesh.bounding_sphere();
    let shadow_texel = 2.0 * radius / 512.0;
    let margin = (scene.quality.pcf_radius + 1.5 + 2.0) * shadow_texel * 1.5;
    let reference = dermis_lab::reference::irradiance::light_map(&scene.mesh, &scene.lights, size, &|_, _, _| 1.0);
    let (mut lit, mut dark, mut bad) = (0, 0, 0);
    for (i, t) in reference.iter().enumerate() {
        if !t.covered || t.edge_distance < 0.1 || t.pos[1].abs() > 1e-6 {
            continue; // only the receiver
        }
        let p = Vec3::new(t.pos[0] as f32, 0.0, t.pos[2] as f32);
        // Where the ray toward the light crosses the occluder's plane.
        let hit = p + l * ((oc.y - p.y) / l.y);
        let dx = (hit.x - oc.x).abs() - oh;
        let dz = (hit.z - oc.z).abs() - oh;
        let inside = dx < 0.0 && dz < 0.0;
        let dist = if inside { (-dx).min(-dz) } else { dx.max(dz) };
        if dist < margin {
            continue; // penumbra
        }
        let expect = if inside { 0.0 } else { l.y as f64 };
        let g = gpu[i * 4] as f64;
        if (g - expect).abs() > 2e-3 {
            if bad < 8 {
                println!("texel {i} at {p:?}: gpu {g:.4}, expected {expect:.4} (inside {inside}, dist {dist:.3})");
            }
            bad += 1;
        }
        if inside {
            dark += 1
        } else {
            lit += 1
        }
    }
    println!("receiver: {lit} lit and {dark} shadowed texels checked, {bad} wrong");
    assert!(lit > 5000 && dark > 500, "too few texels checked ({lit} lit, {dark} dark)");
    assert_eq!(bad, 0, "{bad} texels disagree with exact visibility");
}
