//! Shared test helpers: a validated context, the validation gate, assets, outputs.
#![allow(dead_code)]

pub mod malloc;

use std::path::PathBuf;

use dermis::scene::{Mesh, Vertex};
use dermis::{Context, ContextDesc};
use glam::{Vec2, Vec3};

/// A context with the Khronos validation layer and synchronization validation on,
/// whatever the environment says: every Vulkan test runs validated.
pub fn ctx() -> Context {
    let desc = ContextDesc { validation: true, ..ContextDesc::default() };
    Context::new(&desc)
        .expect("Vulkan context with validation (install mesa-vulkan-drivers and vulkan-validationlayers)")
}

/// The validation gate: fails the test on any warning or error recorded so far.
pub fn assert_clean(ctx: &Context) {
    let msgs = ctx.validation_log().take();
    assert!(msgs.is_empty(), "{} validation message(s):\n{}", msgs.len(), msgs.join("\n"));
}

/// The repository's root (the `dermis` package's folder), from whichever workspace crate's
/// tests include this file.
pub fn root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors().find(|d| d.join("glsl").is_dir() && d.join("build.rs").is_file()).unwrap_or(&here).to_path_buf()
}

/// The real head's OBJ, or `None` with a printed reason (the test then skips). Under CI
/// (`CI` set) a missing scan fails the test instead: CI has `shared/` beside the clone, so
/// its absence there is a broken setup, not a reason to pass.
pub fn real_head() -> Option<PathBuf> {
    let p = root().join("../shared/assets/lee-perry-smith/LeePerrySmith.obj");
    if p.exists() {
        Some(p)
    } else if std::env::var_os("CI").is_some() {
        panic!("{} is not here, and CI must have the scan (shared/ beside the clone)", p.display());
    } else {
        eprintln!("SKIP: {} is not here (the CC BY 3.0 scan lives outside the repository)", p.display());
        None
    }
}

/// Folder for PNGs tests write, to be looked at.
pub fn out_dir(test: &str) -> PathBuf {
    let d = root().join("target/test-output").join(test);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Renders `scene` once on a validated context with poisoned targets, writes the final image
/// to `target/test-output/<test>/<name>.png`, checks the validation gate, and returns the
/// RGBA8 pixels.
pub fn render_final(scene: &dermis::Scene, test: &str, name: &str) -> Vec<u8> {
    let ctx = ctx();
    let mut r = dermis::Renderer::new(&ctx, scene).unwrap();
    r.poison_targets().unwrap();
    r.render(scene, &dermis::FrameOptions::default()).unwrap();
    let (w, h, px) = r.read_final_rgba8().unwrap();
    assert_clean(&ctx);
    image::save_buffer(out_dir(test).join(format!("{name}.png")), &px, w, h, image::ColorType::Rgba8).unwrap();
    px
}

/// Asserts every value is finite.
pub fn assert_finite(what: &str, data: &[f32]) {
    let bad = data.iter().filter(|v| !v.is_finite()).count();
    assert_eq!(bad, 0, "{what}: {bad} NaN/Inf values of {}", data.len());
}

/// This process's resident set in bytes.
pub fn rss_bytes() -> u64 {
    dermis_lab::process::resident_set_bytes().expect("VmRSS in /proc/self/status")
}

/// A tessellated plane through `centre` with normal `n` (UVs over [0.05, 0.95]²).
pub fn plane(centre: Vec3, n: Vec3, half: f32, cells: u32) -> Mesh {
    let n = n.normalize();
    let t = n.any_orthonormal_vector();
    let b = n.cross(t);
    let mut m = Mesh::default();
    for j in 0..=cells {
        for i in 0..=cells {
            let (u, v) = (i as f32 / cells as f32, j as f32 / cells as f32);
            let p = centre + t * (u * 2.0 - 1.0) * half + b * (v * 2.0 - 1.0) * half;
            let uv = Vec2::new(0.05 + 0.9 * u, 0.05 + 0.9 * v);
            m.vertices.push(Vertex::new(p.into(), n.into(), uv.into()));
        }
    }
    let w = cells + 1;
    for j in 0..cells {
        for i in 0..cells {
            let a = j * w + i;
            m.indices.extend_from_slice(&[a, a + 1, a + w + 1, a, a + w + 1, a + w]);
        }
    }
    m.compute_tangents();
    m
}

/// A UV sphere of radius `r` around `centre`, normals = directions, UVs over [0.02, 0.98]².
pub fn sphere(r: f32, cols: u32, rows: u32, centre: Vec3) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=rows {
        let phi = std::f32::consts::PI * (j as f32 / rows as f32).clamp(0.002, 0.998);
        for i in 0..=cols {
            let th = std::f32::consts::TAU * i as f32 / cols as f32;
            let d = Vec3::new(phi.sin() * th.sin(), phi.cos(), phi.sin() * th.cos());
            let uv = [0.02 + 0.96 * i as f32 / cols as f32, 0.98 - 0.96 * j as f32 / rows as f32];
            m.vertices.push(Vertex::new((centre + d * r).into(), d.into(), uv));
        }
    }
    let w = cols + 1;
    for j in 0..rows {
        for i in 0..cols {
            let a = j * w + i;
            m.indices.extend_from_slice(&[a, a + w, a + 1, a + 1, a + w, a + w + 1]);
        }
    }
    m.compute_tangents();
    m
}
