//! The final pass against `reference::final_pass` on a camera-facing plane lit by a spot
//! light (so light, specular and rim vary over the image), reading the GPU's own light map.
//! Tolerance: 3/255 per channel at pixels more than 2 px inside the plane (8-bit output,
//! f32 shading, bilinear light-map filtering); the image must not be flat.

mod common;

use dermis::reference::blur::bilinear;
use dermis::reference::final_pass::{encode, shade, ShadeInput};
use dermis::scene::{Camera, Light, LightKind, Mesh, Scene, TexelFormat, TextureData, Vertex};
use dermis::{FrameOptions, Renderer, Target};
use glam::{DVec3, DVec4, Vec3};

fn srgb_decode(b: u8) -> f64 {
    dermis::color::srgb_decode(b as f64 / 255.0)
}

#[test]
fn final_pass_matches_reference() {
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
            cos_outer: 45f32.to_radians().cos(),
            cos_inner: 30f32.to_radians().cos(),
        },
        radiance: Vec3::new(1.6, 1.4, 1.2),
        shadows: false,
    };
    let back = Light::directional(Vec3::new(0.2, 0.1, -1.0), Vec3::new(0.3, 0.3, 0.4), false);
    let mut scene = Scene::with_mesh(mesh, 45.0, vec![spot, back]);
    scene.camera =
        Camera { position: Vec3::new(0.3, -0.2, 3.5), target: Vec3::ZERO, fov_deg: 40.0, near: 0.5, far: 10.0 };
    scene.material.albedo = TextureData::constant(TexelFormat::Srgba8, [0.7, 0.45, 0.35, 1.0]);
    scene.material.specular = TextureData::constant(TexelFormat::R8, [0.8; 4]);
    scene.material.exponent = TextureData::constant(TexelFormat::R8, [0.6; 4]);
    scene.quality.light_map = 128;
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
    image::save_buffer(common::out_dir("final_pass").join("plane.png"), &px, w, h, image::ColorType::Rgba8).unwrap();

    let inv = scene.camera.view_proj(1.0).as_dmat4().inverse();
    let m = &scene.material;
    let albedo =
        DVec3::new(srgb_decode(m.albedo.bytes[0]), srgb_decode(m.albedo.bytes[1]), srgb_decode(m.albedo.bytes[2]));
    let lm64: Vec<f64> = lm.iter().map(|v| *v as f64).collect();
    let (mut checked, mut bad, mut worst) = (0, 0, 0.0f64);
    let (mut lo, mut hi) = (1.0f64, 0.0f64);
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
            let margin = 2.0 * 2.0 * (20f64.to_radians().tan() * 3.5) / w as f64;
            if p.x.abs() > 1.0 - margin || p.y.abs() > 1.0 - margin {
                continue;
            }
            let (u, v) = ((p.x + 1.0) / 2.0, (p.y + 1.0) / 2.0);
            let mut light = [0.0; 4];
            bilinear(&lm64, lw, lh, 4, u, 1.0 - v, &mut light);
            let c = shade(&ShadeInput {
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
                rim: true,
            });
            let e = encode(c, scene.exposure as f64);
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
    println!("checked {checked} pixels, worst {:.2}/255, {bad} over 3/255; red spans {lo:.3}..{hi:.3}", worst * 255.0);
    assert!(checked > 2000, "too few pixels on the plane ({checked})");
    assert!(hi - lo > 0.2, "the image is flat ({lo}..{hi}): nothing varies");
    assert_eq!(bad, 0, "{bad} channel values over tolerance (worst {:.2}/255)", worst * 255.0);
}
