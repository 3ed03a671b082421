//! The shadow map and its lookup in the lighting pass, against exact visibility on small
//! cases.
//! - A square occluder above a receiver plane, lit from above at an angle: away from the
//!   penumbra (the PCF's spread, the light-map texel's footprint, the normal offset and 2
//!   shadow texels) the light map must be N·L where the ray to the light is free and 0 where
//!   the occluder blocks it, within 2e-3; no lit texel of the receiver may show acne. Both
//!   lookups: the normal offset point sampled, and the receiver plane with the footprint.
//! - A straight shadow edge at an angle to the light map's texels: each texel must hold the
//!   share of its footprint that is lit (the box-filtered edge), not a step.

use crate::common;

use dermis::scene::{Light, LightMapFilter, Mesh, Scene, Vertex};
use dermis::{FrameOptions, Renderer, Target};
use dermis_lab::reference::final_pass::light_footprint;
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

/// Renders `scene` (targets poisoned first) and returns its unblurred light map, checked
/// finite, with a non-empty shadow map and no validation message; saves it as `name`.
fn light_map(ctx: &dermis::Context, scene: &Scene, name: &str) -> Vec<f32> {
    let mut r = Renderer::new(ctx, scene).unwrap();
    r.poison_targets().unwrap();
    r.render(scene, &FrameOptions::default()).unwrap();
    let (size, _, _, gpu) = r.read(Target::LightMapA).unwrap();
    let (_, _, _, sm) = r.read(Target::ShadowMap).unwrap();
    common::assert_finite("light map", &gpu);
    common::assert_finite("shadow map", &sm);
    assert!(sm.iter().any(|d| *d < 1.0), "the shadow map is empty");
    common::assert_clean(ctx);
    let px: Vec<u8> =
        gpu.chunks_exact(4).flat_map(|t| [t[0], t[1], t[2]].map(|v| (v.clamp(0.0, 1.0) * 255.0) as u8)).collect();
    image::save_buffer(common::out_dir("shadow").join(name), &px, size, size, image::ColorType::Rgb8).unwrap();
    gpu
}

#[test]
fn occluder_shadow_matches_visibility() {
    for (footprint, receiver_plane, offset) in [(0.0, false, 1.5), (1.0, true, 0.25), (1.0, true, 0.0)] {
        occluder_case(footprint, receiver_plane, offset);
    }
}

fn occluder_case(footprint: f32, receiver_plane: bool, offset: f32) {
    println!("shadow_footprint {footprint}, receiver_plane {receiver_plane}, shadow_normal_offset {offset}");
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
    scene.quality.shadow_footprint = footprint;
    scene.quality.receiver_plane = receiver_plane;
    scene.quality.shadow_normal_offset = offset;
    scene.output = [64, 64];
    let gpu = light_map(&ctx, &scene, &format!("occluder_light_map_fp{footprint}_rp{receiver_plane}.png"));

    let (_, radius) = scene.mesh.bounding_sphere();
    let shadow_texel = 2.0 * radius / 512.0;
    // The light-map texel's side on the receiver (2 units over 0.6 and 0.96 of the map).
    let texel_side = 2.0 / (0.6 * size as f32);
    let grow = if receiver_plane { 1.0 } else { 3.0 };
    let margin = (scene.quality.pcf_radius + offset * grow + 2.0) * shadow_texel * 1.5 + footprint * texel_side * 0.75;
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

/// What [`edge_error`] measured of a straight shadow edge.
struct Edge {
    /// The mean difference, over the texels the edge crosses, between the light map's
    /// visibility and the share of each texel's footprint that is lit.
    texel_error: f64,
    /// The texels measured.
    texels: usize,
    /// The edge as the final pass reconstructs it between texels (`light_footprint`, through
    /// each filter: bilinear, then bicubic): how far the half-lit contour strays from a
    /// straight line, max - min of its offset along 200 lines across the edge, in texels.
    wobble: [f64; 2],
}

/// The half-lit contour's offsets across the edge x = `x_edge` at 200 points along it,
/// reconstructed from the light map `lm` through `filter`; `world_to_uv` maps a world
/// (x, z) to light-map UVs (v up), `texel_world` is a texel's side in world units. Returns
/// max - min of the offsets, in texels.
fn contour_wobble(
    lm: &[f64],
    size: u32,
    lit: f64,
    x_edge: f32,
    texel_world: f32,
    world_to_uv: impl Fn(f32, f32) -> Vec2,
    filter: LightMapFilter,
) -> f64 {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for k in 0..200 {
        let z = -0.6 + 1.2 * k as f32 / 199.0;
        let vis = |x: f32| {
            let uv = world_to_uv(x, z);
            let s = light_footprint(lm, size, size, uv.x as f64, 1.0 - uv.y as f64, filter);
            s[0] / (1.0 - s[3]).max(1e-3) / lit
        };
        // Walk across the edge from the shadow (x < x_edge) to the light, 1/64 texel a step,
        // to the first sample past half lit.
        let step = texel_world / 64.0;
        let mut x = x_edge - 3.0 * texel_world;
        let mut prev = vis(x);
        let cross = loop {
            let next = vis(x + step);
            if next >= 0.5 {
                let t = ((0.5 - prev) / (next - prev).max(1e-12)).clamp(0.0, 1.0) as f32;
                break x + t * step;
            }
            x += step;
            prev = next;
            assert!(x < x_edge + 3.0 * texel_world, "no half-lit point across the edge at z = {z}");
        };
        let off = ((cross - x_edge) / texel_world) as f64;
        lo = lo.min(off);
        hi = hi.max(off);
    }
    hi - lo
}

/// A straight shadow edge across the light map's texels at 25 degrees, lit through
/// `footprint` and `receiver_plane`: what [`Edge`] says.
fn edge_error(footprint: f32, receiver_plane: bool) -> Edge {
    // A receiver plane whose light-map UVs are turned 25 degrees against the world, so that
    // the shadow of an occluder's straight (world-aligned) edge crosses the light map's
    // texels at an angle.
    let size = 64u32;
    let turn = 25f32.to_radians();
    let (c, s) = (turn.cos(), turn.sin());
    let uv_of = |x: f32, z: f32| Vec2::new(0.5 + 0.4 * (c * x - s * z), 0.5 + 0.4 * (s * x + c * z));
    let mut mesh = Mesh::default();
    let b = 0;
    for (x, z) in [(-1.0, 1.0), (1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
        mesh.vertices.push(Vertex::new([x, 0.0, z], [0.0, 1.0, 0.0], uv_of(x, z).into()));
    }
    mesh.indices.extend_from_slice(&[b, b + 1, b + 2, b, b + 2, b + 3]);
    // The occluder: x in [-2, 0] at height 0.3, its UVs apart in a corner of the map.
    quad(&mut mesh, Vec3::new(-1.0, 0.3, 0.0), 1.0, Vec2::new(0.0, 0.0), Vec2::new(0.02, 0.02));
    mesh.compute_tangents();
    let l = Vec3::new(0.2, 1.0, 0.0).normalize();
    let x_edge = -0.3 * l.x / l.y;
    let ctx = common::ctx();
    let mut scene = Scene::with_mesh(mesh, 45.0, vec![Light::directional(l, Vec3::ONE, true)]);
    scene.quality.light_map = size;
    scene.quality.shadow_map = 2048;
    scene.quality.blur_passes = 0;
    scene.quality.shadow_footprint = footprint;
    scene.quality.receiver_plane = receiver_plane;
    scene.quality.shadow_normal_offset = if receiver_plane { 0.25 } else { 1.5 };
    scene.output = [64, 64];
    let gpu = light_map(&ctx, &scene, &format!("edge_light_map_fp{footprint}_rp{receiver_plane}.png"));
    // World point of a light-map position (the inverse of uv_of).
    let world = |u: f32, v: f32| {
        let (a, b) = ((u - 0.5) / 0.4, (v - 0.5) / 0.4);
        (c * a + s * b, -s * a + c * b)
    };
    let (mut sum, mut n) = (0.0, 0);
    for j in 0..size {
        for i in 0..size {
            // The light map's row 0 is v = 1 (image rows run down, v up).
            let (u, v) = ((i as f32 + 0.5) / size as f32, 1.0 - (j as f32 + 0.5) / size as f32);
            let (x, z) = world(u, v);
            // Inside the receiver, away from its border, within 1.5 texels of the edge.
            let texel_world = 1.0 / (0.4 * size as f32);
            if x.abs() > 0.8 || z.abs() > 0.8 || (x - x_edge).abs() > 1.5 * texel_world {
                continue;
            }
            // The share of the texel's square that is lit, from 16 x 16 points.
            let mut lit = 0;
            for b in 0..16 {
                for a in 0..16 {
                    let (du, dv) = ((a as f32 + 0.5) / 16.0 - 0.5, (b as f32 + 0.5) / 16.0 - 0.5);
                    let (x, _) = world(u + du / size as f32, v + dv / size as f32);
                    lit += (x >= x_edge) as u32;
                }
            }
            let want = lit as f64 / 256.0;
            let got = gpu[((j * size + i) * 4) as usize] as f64 / l.y as f64;
            sum += (got - want).abs();
            n += 1;
        }
    }
    let lm: Vec<f64> = gpu.iter().map(|v| *v as f64).collect();
    let texel_world = 1.0 / (0.4 * size as f32);
    let wobble = [LightMapFilter::Bilinear, LightMapFilter::Bicubic]
        .map(|f| contour_wobble(&lm, size, l.y as f64, x_edge, texel_world, uv_of, f));
    Edge { texel_error: sum / n.max(1) as f64, texels: n, wobble }
}

#[test]
fn a_straight_shadow_edge_is_not_stepped() {
    let point = edge_error(0.0, false);
    let fp = edge_error(1.0, true);
    let n = point.texels;
    println!(
        "{n} texels along the edge: mean |visibility - lit share of the footprint| point sampled {:.3}, footprint \
         averaged {:.3}; the half-lit contour strays (max - min, texels): point sampled {:.3} bilinear / {:.3} bicubic, \
         footprint averaged {:.3} bilinear / {:.3} bicubic",
        point.texel_error,
        fp.texel_error,
        point.wobble[0],
        point.wobble[1],
        fp.wobble[0],
        fp.wobble[1]
    );
    assert!(n > 60, "only {n} texels along the edge");
    // The footprint's 3 x 3 taps, on a rotated grid, estimate the lit share in steps of 1/9;
    // measured 0.016 here (0.034 with the grid unrotated).
    assert!(fp.texel_error < 0.03, "the footprint-averaged edge is {:.3} off the box-filtered edge", fp.texel_error);
    // The check can fail: the point-sampled lookup steps (a texel is lit or not, softened only
    // by the shadow map's bilinear compare); measured 0.059.
    assert!(
        point.texel_error > 2.0 * fp.texel_error,
        "point sampled {:.3} is not worse than the footprint average {:.3}",
        point.texel_error,
        fp.texel_error
    );
    // What the image shows: the contour the final pass reconstructs. Read bilinearly, the
    // footprint-averaged texels still join in a sawtooth of a texel's period (measured 0.164
    // texels from its lowest to its highest); through the B-spline it is 0.121 (0.062 with
    // an 8 x 8 grid; the 3 x 3 grid's steps of 1/9 are what remains). Point sampled, the
    // contour strays 0.658 texels bilinear, 0.448 through the B-spline. Each bound can fail.
    assert!(
        fp.wobble[1] < 0.15,
        "the default lookup's edge, read through the B-spline, strays {:.3} texels",
        fp.wobble[1]
    );
    assert!(
        point.wobble[0] > 3.0 * fp.wobble[1],
        "the default lookup's edge strays {:.3} texels, not far below the point-sampled bilinear edge's {:.3}",
        fp.wobble[1],
        point.wobble[0]
    );
    assert!(
        fp.wobble[0] > 1.2 * fp.wobble[1],
        "the B-spline does not smooth the footprint-averaged edge: {:.3} bilinear, {:.3} through it",
        fp.wobble[0],
        fp.wobble[1]
    );
}
