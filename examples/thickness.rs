//! Where the transmitted light lands, and the thickness the GPU path gives it, against a
//! ray-cast thickness (the ground truth's ray caster).
//!
//! `cargo run --release --example thickness [scene.toml]` (default: the backlit real head).
//! The GPU's unblurred light map is read with transmittance on and off; their difference is
//! the transmitted irradiance per texel. For each covered texel the surface point and normal
//! come from an exact UV rasterization, and the thickness toward the key light from a ray
//! cast through the mesh (the distance to the farthest surface on the ray, which is what the
//! shadow map's depth difference measures). The GPU's own thickness is recovered by
//! inverting the red channel of the profile's transmittance T(d).
//!
//! Printed: the share of the transmitted energy (texel area-weighted) by ray-cast thickness,
//! and where the GPU's thickness disagrees with the ray-cast one.

use std::path::PathBuf;

use dermis::kernel::profile::transmittance;
use dermis::scene::uv::raster::for_each_texel;
use dermis::{Context, ContextDesc, FrameOptions, Renderer, Scene, Target};
use dermis_lab::truth::surface::{Lighting, Surface};

fn main() -> dermis::Result<()> {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/lee-perry-smith-backlit.toml"));
    let mut scene = Scene::load(&path)?;
    scene.quality.light_map = 512;
    scene.quality.blur_passes = 0;
    let Some(key) = scene.key_light() else {
        println!("no shadowing light: no transmittance");
        return Ok(());
    };
    let ctx = Context::new(&ContextDesc::default())?;
    let read = |s: &Scene| -> dermis::Result<Vec<f32>> {
        let mut r = Renderer::new(&ctx, s)?;
        r.render(s, &FrameOptions::default())?;
        Ok(r.read(Target::LightMapA)?.3)
    };
    let with = read(&scene)?;
    let mut off = scene.clone();
    off.material.transmittance = 0.0;
    let without = read(&off)?;
    let stretch = {
        let mut r = Renderer::new(&ctx, &scene)?;
        r.render(&scene, &FrameOptions::default())?;
        r.read(Target::Stretch)?.3
    };

    let surface = Surface::new(&scene);
    let lighting = Lighting::new(&scene, &surface);
    let n = scene.quality.light_map;
    let scale = scene.material.transmittance as f64;
    let rad_r = scene.lights[key].radiance.x as f64;
    // Bins of ray-cast thickness (mm).
    let edges = [5.0, 10.0, 15.0, 30.0, 60.0, f64::INFINITY];
    let mut energy = [0.0f64; 6];
    let mut inward_energy = [0.0f64; 6];
    let mut model = [0.0f64; 6];
    let (mut total, mut total_model) = (0.0, 0.0);
    let mut disagree: Vec<(f64, f64, f64)> = vec![];
    let mut seen = vec![false; (n * n) as usize];
    for_each_texel(&scene.mesh, n, n, |h| {
        let i = (h.y * n + h.x) as usize;
        if seen[i] || h.edge_distance < 0.5 {
            return;
        }
        seen[i] = true;
        let cov = 1.0 - with[i * 4 + 3] as f64;
        if cov <= 0.0 {
            return;
        }
        let gained = (with[i * 4] as f64 - without[i * 4] as f64) / cov;
        let area = (stretch[i] as f64).powi(2);
        let p = surface.point(h.tri, h.bary);
        let (l, atten) = lighting.light_dir(key, p.pos);
        let wrap = (-p.normal.dot(l)).clamp(0.0, 1.0);
        let d = if wrap > 0.0 { lighting.thickness(key, &p, l) } else { f64::INFINITY };
        let bin = edges.iter().position(|e| d < *e).unwrap_or(5);
        let g = gained.max(0.0) * area;
        energy[bin] += g;
        // The body's local thickness: the inward ray along −N to the other side.
        let o = p.pos - p.face_normal * 1e-3;
        let inward = surface.tracer.closest(o, -p.normal, 1e-3, 1e4).map_or(f64::INFINITY, |h| h.t);
        inward_energy[edges.iter().position(|e| inward < *e).unwrap_or(5)] += g;
        total += g;
        // The same model with the ray-cast thicknesses (the chord, bounded below by the
        // inward thickness).
        let m = if wrap > 0.0 {
            rad_r * transmittance(lighting.body_thickness(key, &p, l))[0] * wrap * atten * scale
        } else {
            0.0
        };
        model[bin] += m * area;
        total_model += m * area;
        // The GPU's thickness: invert T_r on the red gain.
        if gained > 1e-4 && wrap > 0.05 {
            let t = (gained / (rad_r * wrap * atten * scale)).clamp(1e-9, 1.0);
            let (mut lo, mut hi) = (0.0f64, 200.0f64);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if transmittance(mid)[0] > t {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            // Against the ray-cast thickness the model uses: the chord and the inward
            // thickness combined (scene::geometry::body_thickness_mm).
            disagree.push((lighting.body_thickness(key, &p, l), 0.5 * (lo + hi), g));
        }
    });
    println!("scene: {}", path.display());
    println!("transmitted red energy by ray-cast thickness toward the light (GPU | the same model with ray-cast thickness) and by the body's local thickness along -N (GPU):");
    let mut lo = 0.0;
    for (b, e) in edges.iter().enumerate() {
        println!(
            "  {:>5.0}–{:<5} mm: {:5.1} % | {:5.1} %   along -N: {:5.1} %",
            lo,
            if e.is_finite() { format!("{e:.0}") } else { "∞".into() },
            100.0 * energy[b] / total.max(1e-30),
            100.0 * model[b] / total_model.max(1e-30),
            100.0 * inward_energy[b] / total.max(1e-30)
        );
        lo = *e;
    }
    println!("  total (area-weighted): GPU {total:.4e}, ray-cast model {total_model:.4e}");
    // Disagreement with the ray-cast body thickness, energy-weighted: where the GPU sees the
    // body as much thinner.
    let w: f64 = disagree.iter().map(|x| x.2).sum();
    let thin: f64 = disagree.iter().filter(|x| x.1 < 0.5 * x.0).map(|x| x.2).sum();
    let close: f64 = disagree.iter().filter(|x| (x.1 - x.0).abs() <= 0.25 * x.0.max(2.0)).map(|x| x.2).sum();
    println!(
        "GPU thickness against ray-cast, energy-weighted over {} texels: within 25 %: {:.1} %; under half the ray-cast: {:.1} %",
        disagree.len(),
        100.0 * close / w.max(1e-30),
        100.0 * thin / w.max(1e-30)
    );
    Ok(())
}
