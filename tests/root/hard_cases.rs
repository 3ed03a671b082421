//! Hard cases stay numerically stable. Each case renders a full frame with every output
//! poisoned with NaN first, then reads back every intermediate — shadow map, translucent
//! shadow buffer, both light maps (unblurred / blurred), UV stretch, culling depth and
//! the final image — and requires every value to be finite. Where a CPU reference
//! applies (no shadows), the unblurred light map must also match it (tolerance as in
//! tests/texture_lighting.rs). Validation must stay clean.

use crate::common;

use dermis::scene::{builtin, Camera, Light, LightKind, Mesh, Scene, TexelFormat, TextureData, Translucent, Vertex};
use dermis::{FrameOptions, Renderer, Target};
use dermis_lab::reference::irradiance::light_map;
use glam::{Vec2, Vec3};

fn head_mesh() -> Mesh {
    builtin::build(1).mesh
}

fn scene_of(mesh: Mesh) -> Scene {
    let mut s = Scene::with_mesh(mesh, 45.0, vec![Light::directional(Vec3::new(-0.4, 0.5, 0.8), Vec3::ONE, true)]);
    s.quality.light_map = 128;
    s.quality.shadow_map = 128;
    s.output = [64, 64];
    s.material.transmittance = 1.0;
    s
}

/// Renders `s` and checks every intermediate. Returns the final image.
fn check(name: &str, s: &Scene) -> Vec<u8> {
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, s).unwrap_or_else(|e| panic!("{name}: {e}"));
    r.poison_targets().unwrap();
    r.render(s, &FrameOptions { force_full: true, ..FrameOptions::default() })
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    for t in [
        Target::ShadowMap,
        Target::TranslucentShadow,
        Target::LightMapA,
        Target::LightMapB,
        Target::Stretch,
        Target::CullDepth,
        Target::Final,
    ] {
        let (_, _, _, d) = r.read(t).unwrap();
        common::assert_finite(&format!("{name}: {t:?}"), &d);
    }
    if s.lights.iter().all(|l| !l.shadows) && s.quality.blur_passes == 1 && s.quality.light_map >= 32 {
        // Light map A holds the unblurred map after one blur pass.
        let (_, _, _, gpu) = r.read(Target::LightMapA).unwrap();
        let cpu = light_map(&s.mesh, &s.lights, s.quality.light_map, &|_, _, _| 1.0);
        // Tolerance: texture_lighting.rs's 2e-3 + 2e-3 × |cpu|, plus the GPU's N·L error
        // (f32 interpolation of vertices snapped to 1/256 texel: up to ~5e-7 at a texel 0.1
        // texel from an edge) times the lights' radiance. The last term is 2e-6 for the
        // ordinary lights and 0.1 for the 1e5 one, where a texel on the terminator (N·L ≈
        // 1e-4) is otherwise off by 3e-3 of its value (seen on the built-in head: 13.97
        // against 14.01).
        let radiance: f64 = s.lights.iter().map(|l| l.radiance.max_element() as f64).sum();
        let mut bad = 0;
        for (i, c) in cpu.iter().enumerate() {
            if c.covered && c.edge_distance > 0.1 {
                for k in 0..3 {
                    let e = c.rgb[k].min(65504.0);
                    if (gpu[i * 4 + k] as f64 - e).abs() > 2e-3 + 2e-3 * e.abs() + 1e-6 * radiance {
                        bad += 1;
                        println!("  texel {i} ch {k}: gpu {} cpu {e} (edge {:.3})", gpu[i * 4 + k], c.edge_distance);
                    }
                }
            }
        }
        assert_eq!(bad, 0, "{name}: {bad} light-map values off the CPU reference");
    }
    let (_, _, px) = r.read_final_rgba8().unwrap();
    common::assert_clean(&ctx);
    println!("{name}: finite");
    px
}

fn unshadowed(mut s: Scene) -> Scene {
    for l in &mut s.lights {
        l.shadows = false;
    }
    s.quality.blur_passes = 1;
    s
}

#[test]
fn degenerate_geometry() {
    // Zero-area triangles (repeated and collinear corners) added to the head.
    let mut m = head_mesh();
    let n = m.vertices.len() as u32;
    m.vertices.push(Vertex::new([0.0, 3.0, 0.0], [0.0, 1.0, 0.0], [0.5, 0.5]));
    m.vertices.push(Vertex::new([1.0, 3.0, 0.0], [0.0, 1.0, 0.0], [0.51, 0.5]));
    m.vertices.push(Vertex::new([2.0, 3.0, 0.0], [0.0, 1.0, 0.0], [0.52, 0.5]));
    m.indices.extend_from_slice(&[n, n, n + 1, n, n + 1, n + 2]);
    m.compute_tangents();
    check("zero-area triangles", &unshadowed(scene_of(m.clone())));
    check("zero-area triangles, shadowed", &scene_of(m));
    // Collapsed UV triangles (all corners on one texel, like the scan's eye sockets).
    let mut m = head_mesh();
    for t in m.indices.clone().chunks_exact(3).take(200) {
        for &i in t {
            m.vertices[i as usize].uv = [0.33, 0.33];
        }
    }
    light_uv_from_uv(&mut m);
    m.compute_tangents();
    check("collapsed UVs", &scene_of(m));
    // Slivers: a triangle a million times longer than wide.
    let mut m = head_mesh();
    let n = m.vertices.len() as u32;
    m.vertices.push(Vertex::new([-2.0, 0.0, 2.5], [0.0, 0.0, 1.0], [0.1, 0.1]));
    m.vertices.push(Vertex::new([2.0, 0.0, 2.5], [0.0, 0.0, 1.0], [0.9, 0.1]));
    m.vertices.push(Vertex::new([0.0, 4e-6, 2.5], [0.0, 0.0, 1.0], [0.5, 0.1000001]));
    m.indices.extend_from_slice(&[n, n + 1, n + 2]);
    m.compute_tangents();
    check("sliver triangle", &scene_of(m));
    // Duplicate vertices: every triangle gets its own copies.
    let h = head_mesh();
    let mut m = Mesh::default();
    for &i in &h.indices {
        m.indices.push(m.vertices.len() as u32);
        m.vertices.push(h.vertices[i as usize]);
    }
    m.compute_tangents();
    check("duplicate vertices", &unshadowed(scene_of(m)));
    // A mesh of one triangle.
    let mut m = Mesh::default();
    m.vertices.push(Vertex::new([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.1, 0.1]));
    m.vertices.push(Vertex::new([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.9, 0.1]));
    m.vertices.push(Vertex::new([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.1, 0.9]));
    m.indices = vec![0, 1, 2];
    m.compute_tangents();
    check("one triangle", &unshadowed(scene_of(m.clone())));
    check("one triangle, shadowed", &scene_of(m));
}

#[test]
fn normals_tangents_and_uvs() {
    // Zero-length normals (the loader would have replaced them; here they reach the GPU).
    let mut m = head_mesh();
    for v in m.vertices.iter_mut().step_by(7) {
        v.normal = [0.0; 3];
    }
    check("zero-length normals", &scene_of(m));
    // Mirrored UVs: u flipped on half the head; tangent frames must stay finite.
    let mut m = head_mesh();
    for v in &mut m.vertices {
        if v.pos[0] > 0.0 {
            v.uv[0] = 0.7 - v.uv[0];
        }
    }
    light_uv_from_uv(&mut m);
    m.compute_tangents();
    assert!(m.vertices.iter().all(|v| v.tangent.iter().all(|c| c.is_finite())), "tangents not finite");
    check("mirrored UVs", &scene_of(m));
    // UVs outside [0, 1] (clipped in texture space; nothing may go non-finite).
    let mut m = head_mesh();
    for v in &mut m.vertices {
        v.uv = [v.uv[0] * 1.6 - 0.3, v.uv[1] * 1.6 - 0.3];
    }
    light_uv_from_uv(&mut m);
    m.compute_tangents();
    check("UVs outside [0,1]", &scene_of(m));
    // Overlapping islands: the ears drawn onto the face.
    let mut m = head_mesh();
    for v in &mut m.vertices {
        if v.uv[0] > 0.7 {
            v.uv[0] -= 0.45;
        }
    }
    light_uv_from_uv(&mut m);
    m.compute_tangents();
    check("overlapping UV islands", &scene_of(m));
}

#[test]
fn light_and_view_geometry() {
    let base = scene_of(head_mesh());
    // The classic lookAt NaN: a light along the shadow camera's up vector (both ways).
    for (name, d) in [("light along +Y", Vec3::Y), ("light along -Y", Vec3::NEG_Y)] {
        let mut s = base.clone();
        s.lights[0] = Light::directional(d, Vec3::ONE, true);
        check(name, &s);
    }
    // A spot light inside the bounding sphere.
    let mut s = base.clone();
    s.lights[0] = Light {
        kind: LightKind::Spot { position: Vec3::new(0.0, 0.5, 1.0), axis: Vec3::NEG_Z, cos_outer: 0.5, cos_inner: 0.7 },
        radiance: Vec3::ONE,
        shadows: true,
    };
    check("spot light inside the bounding sphere", &s);
    // A spot light with a zero-width cone.
    let mut s = base.clone();
    s.lights[0] = Light {
        kind: LightKind::Spot { position: Vec3::new(0.0, 0.5, 9.0), axis: Vec3::NEG_Z, cos_outer: 0.9, cos_inner: 0.9 },
        radiance: Vec3::ONE,
        shadows: true,
    };
    check("spot with equal cone angles", &s);
    // A light exactly behind the head, relative to the camera.
    let mut s = base.clone();
    let back = (s.camera.target - s.camera.position).normalize();
    s.lights[0] = Light::directional(back, Vec3::ONE, true);
    check("light exactly behind", &s);
    // Grazing incidence: N·L = 0 on a whole plane.
    let mut m = Mesh::default();
    for (x, z, u, v) in
        [(-1.0f32, 1.0f32, 0.1f32, 0.1f32), (1.0, 1.0, 0.9, 0.1), (1.0, -1.0, 0.9, 0.9), (-1.0, -1.0, 0.1, 0.9)]
    {
        m.vertices.push(Vertex::new([x, 0.0, z], [0.0, 1.0, 0.0], [u, v]));
    }
    m.indices = vec![0, 1, 2, 0, 2, 3];
    m.compute_tangents();
    let mut s = scene_of(m);
    s.lights[0] = Light::directional(Vec3::X, Vec3::ONE, true);
    check("grazing light (N.L = 0)", &s);
    // The camera inside the head.
    let mut s = base.clone();
    s.camera = Camera {
        position: Vec3::new(0.0, 0.2, 0.0),
        target: Vec3::new(0.0, 0.2, 1.0),
        fov_deg: 60.0,
        near: 0.01,
        far: 10.0,
    };
    check("camera inside the head", &s);
    // A near plane very close.
    let mut s = base.clone();
    s.camera.near = 1e-7;
    check("near plane 1e-7", &s);
    // A zero-radius bounding sphere: every vertex at one point.
    let mut m = Mesh::default();
    for uv in [[0.1, 0.1], [0.9, 0.1], [0.1, 0.9]] {
        m.vertices.push(Vertex::new([0.5, 0.5, 0.5], [0.0, 0.0, 1.0], uv));
    }
    m.indices = vec![0, 1, 2];
    m.compute_tangents();
    let mut s = scene_of(m);
    s.camera =
        Camera { position: Vec3::new(0.5, 0.5, 3.0), target: Vec3::splat(0.5), fov_deg: 30.0, near: 0.1, far: 10.0 };
    check("zero-radius bounding sphere", &s);
}

#[test]
fn scale() {
    for (name, k) in [("scaled by 1e-3", 1e-3f32), ("scaled by 1e3", 1e3)] {
        let mut m = head_mesh();
        m.scale(k);
        let mut s = scene_of(m);
        s.mm_per_unit = 45.0 / k;
        let (c, r) = s.mesh.bounding_sphere();
        s.camera = Camera::framing(c, r, 30.0);
        let img = check(name, &s);
        assert!(img.chunks_exact(4).filter(|p| p[0] > 40).count() > 200, "{name}: nothing rendered");
    }
}

#[test]
fn material_extremes() {
    let base = scene_of(head_mesh());
    let mut s = base.clone();
    s.material.kernel_size_map = TextureData::constant(TexelFormat::R8, [0.0; 4]);
    check("kernel size 0", &s);
    let mut s = base.clone();
    s.material.kernel_size_map = TextureData::constant(TexelFormat::R8, [1.0; 4]);
    s.material.max_radius_mm = 1e6;
    check("kernel larger than the map", &s);
    for (name, e) in [("exponent 0", [0.0, 0.0]), ("exponent 1e4", [1e4, 1e4])] {
        let mut s = base.clone();
        s.material.exponent_range = e;
        check(name, &s);
    }
    for (name, i) in [("light intensity 0", 0.0f32), ("light intensity 1e5", 1e5)] {
        let mut s = unshadowed(base.clone());
        s.lights[0].radiance = Vec3::splat(i);
        check(name, &s);
        let mut s = base.clone();
        s.lights[0].radiance = Vec3::splat(i);
        check(&format!("{name}, shadowed"), &s);
    }
    let mut s = base.clone();
    s.material.albedo = TextureData::constant(TexelFormat::Srgba8, [0.0, 0.0, 0.0, 1.0]);
    check("black albedo", &s);
    let mut s = base.clone();
    s.translucent.push(Translucent::pane(
        Vec3::new(-2.0, 2.5, 4.0),
        Vec3::new(-0.4, 0.5, 0.8),
        [3.0, 3.0],
        Vec3::ZERO,
        1.0,
    ));
    check("fully opaque black translucent pane", &s);
}

#[test]
fn pipeline_shapes() {
    for (name, size) in [("light map 1x1", 1u32), ("light map 77x77", 77), ("light map 4096x4096", 4096)] {
        let mut s = scene_of(head_mesh());
        s.quality.light_map = size;
        if size == 4096 {
            // Keep CI fast: one cheap blur pass at this size.
            s.quality.blur_taps = 4;
            s.quality.blur_passes = 1;
        }
        check(name, &s);
    }
    let mut s = scene_of(head_mesh());
    s.quality.shadow_map = 1;
    check("shadow map 1x1", &s);
    let mut s = scene_of(head_mesh());
    s.output = [1, 1];
    check("output 1x1", &s);
}

/// Shadow acne on a sphere: of the texels facing the light (N·L > 0.2), the fraction the
/// shadow test darkens must stay under 0.5 %, whatever the PCF radius (the slope bias
/// grows with it) and the shadow-map size.
#[test]
fn no_acne_on_a_sphere() {
    let l = Vec3::new(0.3, 0.8, 0.5).normalize();
    for (pcf, size) in [(0.0f32, 256u32), (1.5, 256), (3.0, 512), (1.5, 1024)] {
        let mut s = scene_of(common::sphere(1.0, 96, 48, Vec3::ZERO));
        s.lights = vec![Light::directional(l, Vec3::ONE, true)];
        s.material.transmittance = 0.0;
        s.quality.light_map = 256;
        s.quality.shadow_map = size;
        s.quality.pcf_radius = pcf;
        s.quality.blur_passes = 0;
        let ctx = common::ctx();
        let mut r = Renderer::new(&ctx, &s).unwrap();
        r.render(&s, &FrameOptions::default()).unwrap();
        let (_, _, _, gpu) = r.read(Target::LightMapA).unwrap();
        common::assert_clean(&ctx);
        let cpu = light_map(&s.mesh, &s.lights, 256, &|_, _, _| 1.0);
        let (mut facing, mut dark) = (0, 0);
        for (i, c) in cpu.iter().enumerate() {
            let n = Vec3::new(c.pos[0] as f32, c.pos[1] as f32, c.pos[2] as f32).normalize_or_zero();
            if c.covered && n.dot(l) > 0.2 {
                facing += 1;
                dark += ((gpu[i * 4] as f64) < 0.98 * c.rgb[0]) as usize;
            }
        }
        let frac = dark as f64 / facing.max(1) as f64;
        println!("sphere, PCF {pcf}, shadow map {size}: {dark} of {facing} lit texels darkened ({:.3}%)", frac * 100.0);
        assert!(facing > 5000);
        assert!(frac < 0.005, "acne: {:.3}% of lit texels shadowed", frac * 100.0);
    }
}

#[test]
fn tangent_frames_survive_degenerate_uvs() {
    let mut m = Mesh::default();
    // Two triangles with identical UVs everywhere, one with mirrored UVs.
    let uv = [Vec2::new(0.5, 0.5); 3];
    for (k, p) in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]].iter().enumerate() {
        m.vertices.push(Vertex::new(*p, [0.0, 0.0, 1.0], uv[k].into()));
    }
    for (p, t) in [([0.0, 0.0, 1.0], [0.9, 0.1]), ([1.0, 0.0, 1.0], [0.1, 0.1]), ([0.0, 1.0, 1.0], [0.9, 0.9])] {
        m.vertices.push(Vertex::new(p, [0.0, 0.0, 0.0], t));
    }
    m.indices = vec![0, 1, 2, 3, 4, 5];
    m.compute_tangents();
    for v in &m.vertices {
        let t = Vec3::from([v.tangent[0], v.tangent[1], v.tangent[2]]);
        assert!(t.is_finite() && (t.length() - 1.0).abs() < 1e-4, "tangent {t:?}");
        assert!(v.tangent[3] == 1.0 || v.tangent[3] == -1.0);
        assert!(Vec3::from(v.normal).is_finite() && (Vec3::from(v.normal).length() - 1.0).abs() < 1e-4);
        assert!(v.stretch.is_finite() && v.cone.iter().all(|c| c.is_finite()));
    }
    assert_eq!(m.vertices[3].tangent[3], -1.0, "the mirrored triangle's handedness");
}

/// A blur whose reach spans the mesh (the kernel of 10⁶ mm above) gives every vertex the
/// bound 2 + the largest face term, at once, instead of searching every pair of vertices
/// (4 minutes on the built-in head); a reach inside the mesh still searches. On a flat
/// plane every normal agrees: the search finds cones of 0, the bound is 2 (nothing culled).
#[test]
fn normal_cones_of_a_reach_that_spans_the_mesh() {
    let m = common::plane(Vec3::ZERO, Vec3::Z, 1.0, 8);
    let near = m.normal_cones(0.5);
    assert!(near.iter().all(|&c| c.abs() < 1e-5), "a plane's cones within 0.5: {:?}", &near[..4]);
    for r in [3.0, 1e6, f32::INFINITY] {
        let all = m.normal_cones(r);
        assert_eq!(all.len(), m.vertices.len());
        assert!(all.iter().all(|&c| (c - 2.0).abs() < 1e-5), "cones at reach {r}: {:?}", &all[..4]);
    }
}

#[test]
fn fp32_light_map_and_the_peer_stay_finite() {
    let mut s = scene_of(head_mesh());
    s.quality.fp32_light_map = true;
    check("fp32 light map", &s);
    s.lights[0].radiance = Vec3::splat(1e5);
    check("fp32 light map, intensity 1e5", &s);
    let mut s = scene_of(head_mesh());
    s.quality.kernel = dermis::scene::KernelKind::Sog;
    s.quality.blur_taps = 7;
    check("sum-of-Gaussians peer", &s);
    s.quality.kernel = dermis::scene::KernelKind::Profile;
    check("profile-matched kernel", &s);
}

/// These cases break the UVs the light map is laid out in: the light map's UVs follow the
/// edited texture UVs (no atlas is generated for meshes made in code).
fn light_uv_from_uv(m: &mut Mesh) {
    for v in &mut m.vertices {
        v.light_uv = v.uv;
    }
}
