//! The backlit look, measured and written as PNGs (`dermis_lab::study::backlit`).
//!
//! `cargo run --release --example backlit [out_dir] [size]` renders both backlit heads
//! (the real scan when `../shared/assets` has it, and the built-in head) at `size`² (768 by
//! default), prints where the transmitted light lands by the ray-cast thickness, the ear's
//! red gain and the rim light's share on creases, and writes, per head, the final image,
//! the render without transmittance, the transmitted light alone (×8), the rim light alone
//! (×4), the pixel classes, and a close-up of the ear (the same set, `ear_` prefixed).

use std::path::PathBuf;

use dermis::scene::{builtin, builtin::shape};
use dermis::{Context, ContextDesc, Scene};
use dermis_lab::study::backlit;
use glam::Vec3;

fn main() -> dermis::Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::args().nth(1).map(PathBuf::from).unwrap_or_else(|| root.join("bench/backlit"));
    let size: u32 = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(768);
    let ctx = Context::new(&ContextDesc::default())?;
    // The visible (left, +X) ear of each head: centre and radius, mesh units.
    let builtin_ear = {
        let h = builtin::build(1);
        let (mut c, mut n) = (Vec3::ZERO, 0.0);
        for v in &h.mesh.vertices {
            let p = Vec3::from(v.pos);
            if p.x > 0.0 && shape::parts(p * builtin::MM_PER_UNIT).ear < 1.0 {
                c += p;
                n += 1.0;
            }
        }
        (c / n, 0.8)
    };
    let heads = [
        ("real_", root.join("assets/lee-perry-smith-backlit.toml"), (Vec3::new(1.85, 1.4, -0.3), 0.95)),
        ("builtin_", root.join("assets/default-backlit.toml"), builtin_ear),
    ];
    for (prefix, path, ear) in heads {
        let mut scene = match Scene::load(&path) {
            Ok(s) => s,
            Err(e) => {
                println!("{}: skipped ({e})", path.display());
                continue;
            }
        };
        scene.output = [size, size];
        if std::env::var_os("BACKLIT_NO_BLUR").is_some() {
            scene.quality.blur_passes = 0;
        }
        let t0 = std::time::Instant::now();
        // The blur's reach, mesh units: the largest kernel radius.
        let reach = scene.material.max_radius_mm / scene.mm_per_unit;
        let img = backlit::render(&ctx, &scene)?;
        let geo = backlit::pixel_geometry(&scene, size, size);
        let f = backlit::measure(&img, &geo, ear, reach);
        println!("{} ({size}², {:.1} s):\n{f}", path.display(), t0.elapsed().as_secs_f64());
        backlit::write_pngs(&out, prefix, &img, Some(&geo))?;
        // The ear close-up: the scene's view direction, 4.5 units from the ear.
        let c = scene.camera;
        let dir = (c.position - c.target).normalize();
        let mut close = scene.clone();
        close.camera.target = ear.0;
        close.camera.position = ear.0 + dir * 4.5;
        close.camera.near = 1.0;
        close.camera.far = 10.0;
        let img = backlit::render(&ctx, &close)?;
        let geo = backlit::pixel_geometry(&close, size, size);
        let f = backlit::measure(&img, &geo, ear, reach);
        println!("  ear close-up: {}", f.to_string().replace('\n', "\n    "));
        backlit::write_pngs(&out, &format!("{prefix}ear_"), &img, Some(&geo))?;
    }
    println!("wrote {}", out.display());
    Ok(())
}
