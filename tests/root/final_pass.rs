//! The final pass against `reference::final_pass` on a plane lit by a spot light and a light
//! from behind (so light, specular and rim vary over the image), reading the GPU's own light
//! map, with a geometry map whose openness runs from 0 to 1 across the plane (so the rim's
//! weight varies too). Two views: facing the plane, and grazing it, where the rim light
//! shows; and a small light map stepped by a hard spot cone, through either light-map
//! filter. Tolerance: 3/255 per channel at pixels more than 2 px inside the plane (8-bit
//! output, f32 shading, bilinear filtering); the image, and in the grazing view the rim
//! light, must not be flat.

use crate::common;

use dermis::scene::{Camera, Light, LightKind, LightMapFilter, Mesh, Scene, TexelFormat, TextureData, Vertex};
use dermis::{FrameOptions, Renderer, Target};
use dermis_lab::reference::blur::bilinear;
use dermis_lab::reference::final_pass::{encode, light_footprint, shade, ShadeInput};
use glam::{DVec3, DVec4, Vec3};

fn srgb_decode(b: u8) -> f64 {
    dermis::color::srgb_decode(b as f64 / 255.0)
}

/// A 16 × 16 geometry map: openness (green) 0 at u = 0 to 1 at u = 1, thickness (red) 0.
fn openness_ramp() -> TextureData {
    let mut bytes = vec![];
    for _y in 0..16 {
        for x in 0..16u32 {
            bytes.extend_from_slice(&[0, (x * 17) as u8, 0, 255]);
        }
    }
    TextureData { width: 16, height: 16, format: TexelFormat::Rgba8, bytes }
}

#[test]
fn final_pass_matches_reference() {
    let c = check_plane(&Plane::new("plane", Vec3::new(0.3, -0.2, 3.5), Vec3::new(0.2, 0.1, -1.0), 1.0, 1.0));
    assert!(c.checked > 2000, "too few pixels on the plane ({})", c.checked);
    assert!(c.red_span > 0.2, "the image is flat (red spans {}): nothing varies", c.red_span);
}

#[test]
fn final_pass_matches_reference_grazing_with_rim() {
    // The camera 76° off the plane's normal, the second light behind the plane from the
    // camera's far side: dot(-L, V) > 0 and the Fresnel term is large.
    let c = check_plane(&Plane::new("plane_grazing", Vec3::new(0.0, -3.4, 0.85), Vec3::new(0.0, 0.95, -0.3), 4.0, 0.2));
    assert!(c.checked > 500, "too few pixels on the plane ({})", c.checked);
    // The rim light, weighed by the openness ramp, spans over 3 × the tolerance: a
    // final pass that ignored the openness (or the rim) would fail the comparison.
    assert!(c.rim_span > 10.0 / 255.0, "the rim light does not vary in the grazing view ({})", c.rim_span);
}

/// The light map read through each `quality.light_map_filter`, against the reference of
/// that filter: a 16² light map under a spot whose cone's edge is hard (1° between its inner
/// and outer angle), so the light map steps within a texel and the filters part. The test
/// can fail: the two filters' references differ by more than 10/255 on the plane, past the
/// 3/255 tolerance, so a pass reading the light map through the other filter would not match.
#[test]
fn final_pass_reads_the_light_map_through_its_filter() {
    let mut plane = Plane::new("plane_filter", Vec3::new(0.3, -0.2, 3.5), Vec3::new(0.2, 0.1, -1.0), 1.0, 1.0);
    plane.light_map = 16;
    plane.cone_deg = (30.0, 31.0);
    for filter in [LightMapFilter::Bilinear, LightMapFilter::Bicubic] {
        plane.name = format!("plane_filter_{}", filter.name());
        plane.filter = filter;
        let c = check_plane(&plane);
        assert!(c.checked > 2000, "too few pixels on the plane ({})", c.checked);
        assert!(
            c.other_filter_worst > 10.0 / 255.0,
            "{}: the other filter's reference is within {:.2}/255 of this one's: the test cannot tell them apart",
            filter.name(),
            c.other_filter_worst * 255.0
        );
    }
}

/// One view of the lit plane.
struct Plane {
    name: String,
    eye: Vec3,
    /// Direction of the second light, from behind.
    back: Vec3,
    /// Scales the 2 px margin (grazing pixels are longer).
    margin_scale: f64,
    /// Scales the spot's radiance.
    spot_scale: f32,
    light_map: u32,
    /// The spot's inner and outer half-angles, degrees.
    cone_deg: (f32, f32),
    filter: LightMapFilter,
}

impl Plane {
    fn new(name: &str, eye: Vec3, back: Vec3, margin_scale: f64, spot_scale: f32) -> Self {
        Plane {
            name: name.into(),
            eye,
            back,
            margin_scale,
            spot_scale,
            light_map: 128,
            cone_deg: (30.0, 45.0),
            filter: LightMapFilter::default(),
        }
    }
}

/// What one view checked.
struct Checked {
    checked: usize,
    red_span: f64,
    /// The rim light's contribution to the encoded output, max − min over the checked pixels.
    rim_span: f64,
    /// The largest difference between the reference through the plane's filter and through
    /// the other one.
    other_filter_worst: f64,
}

/// Renders the plane from `eye` with the spot and a directional light toward `back`, checks
/// every pixel against the reference, and returns what it checked.
fn check_plane(plane: &Plane) -> Checked {
    let Plane { ref name, eye, back, margin_scale, spot_scale, .. } = *plane;
    let mut mesh = Mesh::default();
    for (x, y) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        mesh.vertices.push(Vertex::new([x, y, 0.0], [0.0, 0.0, 1.0], [(x + 1.0) / 2.0, (y + 1.0) / 2.0]));
    }
    mesh.indices = vec![0, 1, 2, 0, 2, 3];
    mesh.compute_tangents();
    let spot = Light {
        kind: LightKind::Spot {
            position: Vec3::new(0.4, 0.3, 1.6),
            axis: Vec3::new(-0.4, -0.3, -1.6).normalize(),
            cos_outer: plane.cone_deg.1.to_radians().cos(),
            cos_inner: plane.cone_deg.0.to_radians().cos(),
        },
        radiance: Vec3::new(1.6, 1.4, 1.2) * spot_scale,
        shadows: false,
    };
    let back = Light::directional(back, Vec3::new(0.3, 0.3, 0.4), false);
    let mut scene = Scene::with_mesh(mesh, 45.0, vec![spot, back]);
    scene.camera = Camera { position: eye, target: Vec3::ZERO, fov_deg: 40.0, near: 0.5, far: 10.0 };
    scene.material.albedo = TextureData::constant(TexelFormat::Srgba8, [0.7, 0.45, 0.35, 1.0]);
    scene.material.specular = TextureData::constant(TexelFormat::R8, [0.8; 4]);
    scene.material.exponent = TextureData::constant(TexelFormat::R8, [0.6; 4]);
    scene.material.geometry_map = openness_ramp();
    scene.quality.light_map = plane.light_map;
    scene.quality.light_map_filter = plane.filter;
    scene.quality.shadow_map = 64;
    scene.quality.blur_passes = 0;
    scene.output = [96, 96];
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, &scene).unwrap();
    r.poison_targets().unwrap();
    r.render(&scene, &FrameOptions::default()).unwrap();
    let (lw, lh, _, lm) = r.read(Target::Blurred).unwrap();
    let (w, h, px) = r.read_final_rgba8().unwrap();
    common::assert_clean(&ctx);
    image::save_buffer(common::out_dir("final_pass").join(format!("{name}.png")), &px, w, h, image::ColorType::Rgba8)
        .unwrap();
    let g = &scene.material.geometry_map;
    let geo: Vec<f64> = g.bytes.iter().map(|b| *b as f64 / 255.0).collect();

    let inv = scene.camera.view_proj(1.0).as_dmat4().inverse();
    let m = &scene.material;
    let albedo =
        DVec3::new(srgb_decode(m.albedo.bytes[0]), srgb_decode(m.albedo.bytes[1]), srgb_decode(m.albedo.bytes[2]));
    let lm64: Vec<f64> = lm.iter().map(|v| *v as f64).collect();
    let (mut checked, mut bad, mut worst) = (0, 0, 0.0f64);
    let (mut lo, mut hi) = (1.0f64, 0.0f64);
    let (mut rim_lo, mut rim_hi) = (f64::MAX, f64::MIN);
    let mut other_worst = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let ndc = |z: f64| {
                let p = inv
                    * DVec4::new(
                        (x as f64 + 0.5) / w as f64 * 2.0 - 1.0,
                        (y as f64 + 0.5) / h as f64 * 2.0 - 1.0,
                        z,
                        1.0,
                    );
                p.truncate() / p.w
            };
            let (a, b) = (ndc(0.0), ndc(1.0));
            let t = -a.z / (b.z - a.z);
            let p = a + (b - a) * t;
            // 2 px margin: a pixel is about 2 * tan(20°) * 3.5 / 96 units wide.
            let dist = scene.camera.position.length() as f64;
            let margin = margin_scale * 2.0 * 2.0 * (20f64.to_radians().tan() * dist) / w as f64;
            if p.x.abs() > 1.0 - margin || p.y.abs() > 1.0 - margin {
                continue;
            }
            let (u, v) = ((p.x + 1.0) / 2.0, (p.y + 1.0) / 2.0);
            let light = light_footprint(&lm64, lw, lh, u, 1.0 - v, plane.filter);
            let other = match plane.filter {
                LightMapFilter::Bilinear => LightMapFilter::Bicubic,
                LightMapFilter::Bicubic => LightMapFilter::Bilinear,
            };
            let other_light = light_footprint(&lm64, lw, lh, u, 1.0 - v, other);
            let mut gm = [0.0; 4];
            bilinear(&geo, g.width, g.height, 4, u, 1.0 - v, &mut gm);
            let input = |rim: bool, light: [f64; 4]| ShadeInput {
                pos: p,
                normal: DVec3::Z,
                tangent: DVec3::X,
                handedness: 1.0,
                eye: scene.camera.position.as_dvec3(),
                light,
                albedo,
                tangent_normal: DVec3::new(
                    m.normal.bytes[0] as f64 / 255.0 * 2.0 - 1.0,
                    m.normal.bytes[1] as f64 / 255.0 * 2.0 - 1.0,
                    m.normal.bytes[2] as f64 / 255.0 * 2.0 - 1.0,
                ),
                ks: m.specular.bytes[0] as f64 / 255.0,
                exponent_t: m.exponent.bytes[0] as f64 / 255.0,
                lights: &scene.lights,
                key: scene.key_light(),
                visibility: None,
                params: [scene.exposure as f64, m.specular_scale as f64, m.rim as f64, m.f0 as f64],
                exponent_range: [m.exponent_range[0] as f64, m.exponent_range[1] as f64],
                specular: true,
                rim,
                openness: gm[1],
            };
            let c = shade(&input(true, light));
            let e = encode(c, scene.exposure as f64);
            let e_other = encode(shade(&input(true, other_light)), scene.exposure as f64);
            for k in 0..3 {
                other_worst = other_worst.max((e[k] - e_other[k]).abs());
            }
            let rim = e[0] - encode(shade(&input(false, light)), scene.exposure as f64)[0];
            rim_lo = rim_lo.min(rim);
            rim_hi = rim_hi.max(rim);
            let i = ((y * w + x) * 4) as usize;
            checked += 1;
            lo = lo.min(e[0]);
            hi = hi.max(e[0]);
            for k in 0..3 {
                let d = (px[i + k] as f64 / 255.0 - e[k]).abs();
                worst = worst.max(d);
                if d > 3.0 / 255.0 {
                    bad += 1;
                }
            }
        }
    }
    println!(
        "{name}: checked {checked} pixels, worst {:.2}/255, {bad} over 3/255; red spans {lo:.3}..{hi:.3}; the rim light adds \
         {:.1}..{:.1}/255 (red); the other light-map filter's reference is up to {:.1}/255 off",
        worst * 255.0,
        rim_lo * 255.0,
        rim_hi * 255.0,
        other_worst * 255.0
    );
    assert_eq!(bad, 0, "{bad} channel values over tolerance (worst {:.2}/255)", worst * 255.0);
    Checked { checked, red_span: hi - lo, rim_span: rim_hi - rim_lo, other_filter_worst: other_worst }
}

/// The depth pre-pass (shade each pixel once, under an EQUAL test) changes no pixel: both
/// heads, front-lit and backlit, rendered with it and without it on poisoned targets, are
/// equal byte for byte. Were the pre-pass's depth not bit-identical to the shading draw's
/// (`invariant gl_Position` in both vertex shaders), the EQUAL test would drop fragments
/// and leave holes of the clear colour on the skin; the images must also show the head.
#[test]
fn depth_prepass_changes_no_pixel() {
    let mut scenes = vec![
        ("builtin", Scene::builtin_default().unwrap()),
        ("builtin_backlit", Scene::load(&common::root().join("assets/default-backlit.toml")).unwrap()),
    ];
    if common::real_head().is_some() {
        scenes.push(("real", Scene::load(&common::root().join("assets/lee-perry-smith.toml")).unwrap()));
    }
    let ctx = common::ctx();
    for (name, mut s) in scenes {
        s.output = [256, 256];
        s.quality.light_map = 256;
        s.quality.shadow_map = 512;
        let mut r = Renderer::new(&ctx, &s).unwrap();
        let mut image = |prepass: bool| {
            r.poison_targets().unwrap();
            let t = r.render(&s, &FrameOptions { depth_prepass: prepass, ..FrameOptions::default() }).unwrap();
            assert_eq!(t.plan.depth_prepass, prepass);
            r.read_final_rgba8().unwrap().2
        };
        let (with, without) = (image(true), image(false));
        let background = with.chunks_exact(4).next().unwrap().to_vec();
        let skin = with.chunks_exact(4).filter(|p| *p != background.as_slice()).count();
        let differ = with.chunks_exact(4).zip(without.chunks_exact(4)).filter(|(a, b)| a != b).count();
        println!("{name}: {skin} pixels not the corner's colour, {differ} differ with and without the pre-pass");
        assert!(skin > 256 * 256 / 10, "{name}: the head covers only {skin} pixels");
        assert_eq!(differ, 0, "{name}: the pre-pass changes {differ} pixels");
    }
    common::assert_clean(&ctx);
}
