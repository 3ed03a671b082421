//! The light map's atlas of a mesh, measured: its charts, and how evenly it spends texels
//! over the surface (each triangle's share of the UV area over its share of the surface
//! area, weighed by area: 1 everywhere is an even texel).
//!
//! `cargo run --release --example atlas_stats [scene.toml]` (default: the built-in head).

use dermis::scene::Scene;
use glam::{Vec2, Vec3};

fn main() -> dermis::Result<()> {
    let scene = match std::env::args().nth(1) {
        Some(p) => Scene::load(std::path::Path::new(&p))?,
        None => Scene::builtin_default()?,
    };
    let m = &scene.mesh;
    // Charts: triangles joined through shared vertices (the atlas splits vertices on its
    // seams), by union-find.
    let mut parent: Vec<usize> = (0..m.vertices.len()).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for t in m.indices.chunks_exact(3) {
        let a = find(&mut parent, t[0] as usize);
        for &k in &t[1..] {
            let b = find(&mut parent, k as usize);
            parent[b] = a;
        }
    }
    let mut roots: Vec<usize> = m.indices.iter().map(|&i| find(&mut parent, i as usize)).collect();
    roots.sort_unstable();
    roots.dedup();
    // Stretch: UV area share / surface area share per triangle.
    let (mut uv_total, mut xyz_total) = (0.0f64, 0.0f64);
    let mut tris = vec![];
    for t in m.indices.chunks_exact(3) {
        let p: Vec<Vec3> = t.iter().map(|&i| Vec3::from(m.vertices[i as usize].pos)).collect();
        let u: Vec<Vec2> = t.iter().map(|&i| Vec2::from(m.vertices[i as usize].light_uv)).collect();
        let a = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length() as f64;
        let b = 0.5 * (u[1] - u[0]).perp_dot(u[2] - u[0]).abs() as f64;
        uv_total += b;
        xyz_total += a;
        tris.push((a, b));
    }
    let mut ratios: Vec<(f64, f64)> =
        tris.iter().filter(|(a, _)| *a > 0.0).map(|(a, b)| ((b / uv_total) / (a / xyz_total), *a)).collect();
    ratios.sort_by(|x, y| x.0.total_cmp(&y.0));
    let pct = |q: f64| {
        let mut acc = 0.0;
        for (r, a) in &ratios {
            acc += a;
            if acc >= q * xyz_total {
                return *r;
            }
        }
        ratios.last().map_or(1.0, |r| r.0)
    };
    let (p5, p50, p95) = (pct(0.05), pct(0.5), pct(0.95));
    // Texel side on the surface at the median, mm, at the scene's light map.
    let mm2 = xyz_total * (scene.mm_per_unit as f64).powi(2);
    let texels = uv_total * (scene.quality.light_map as f64).powi(2);
    println!(
        "{} triangles, {} charts; the charts cover {:.1} % of the page; texel density (UV share / surface share, \
         area-weighted): p5 {p5:.2}, median {p50:.2}, p95 {p95:.2} (p95/p5 {:.2}); a light-map texel at {}²: {:.2} mm \
         on the surface (mean)",
        m.triangle_count(),
        roots.len(),
        100.0 * uv_total,
        p95 / p5,
        scene.quality.light_map,
        (mm2 / texels).sqrt()
    );
    Ok(())
}
