//! The light map's atlas of a mesh, measured: its charts, and how evenly it spends texels
//! over the surface (each triangle's share of the UV area over its share of the surface
//! area, weighed by area: 1 everywhere is an even texel).
//!
//! `cargo run --release --example atlas_stats [scene.toml]` (default: the built-in head).

use dermis::scene::uv::check::{chart_of_triangles, triangle_areas};
use dermis::scene::uv::raster::UvSet;
use dermis::scene::Scene;

fn main() -> dermis::Result<()> {
    let scene = match std::env::args().nth(1) {
        Some(p) => Scene::load(std::path::Path::new(&p))?,
        None => Scene::builtin_default()?,
    };
    let m = &scene.mesh;
    // Charts: triangles joined through shared vertices (the atlas splits vertices on its seams).
    let chart_of = chart_of_triangles(m);
    let chart_count = chart_of.iter().max().map_or(0, |&c| c as usize + 1);
    // Stretch: UV area share / surface area share per triangle.
    let (area3, signed_uv) = triangle_areas(m, UvSet::Light);
    let tris: Vec<(f64, f64)> = area3.iter().zip(&signed_uv).map(|(a, s)| (*a, s.abs())).collect();
    let xyz_total: f64 = area3.iter().sum();
    let uv_total: f64 = tris.iter().map(|t| t.1).sum();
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
    // Each chart's own spread, largest first (for an atlas of a handful).
    if chart_count <= 32 {
        let mut charts: Vec<Vec<(f64, f64)>> = vec![vec![]; chart_count];
        for ((&c, a), s) in chart_of.iter().zip(&area3).zip(&signed_uv) {
            if *a > 0.0 {
                charts[c as usize].push(((s.abs() / uv_total) / (a / xyz_total), *a));
            }
        }
        charts.sort_by_key(|c| std::cmp::Reverse(c.len()));
        for r in &mut charts {
            r.sort_by(|x, y| x.0.total_cmp(&y.0));
            let total: f64 = r.iter().map(|x| x.1).sum();
            let at = |q: f64| {
                let mut acc = 0.0;
                r.iter()
                    .find(|x| {
                        acc += x.1;
                        acc >= q * total
                    })
                    .map_or(1.0, |x| x.0)
            };
            println!("  a chart of {} triangles: texel density p5 {:.2}, p95 {:.2}", r.len(), at(0.05), at(0.95));
        }
    }
    // Texel side on the surface at the median, mm, at the scene's light map.
    let mm2 = xyz_total * (scene.mm_per_unit as f64).powi(2);
    let texels = uv_total * (scene.quality.light_map as f64).powi(2);
    println!(
        "{} triangles, {} charts; the charts cover {:.1} % of the page; texel density (UV share / surface share, \
         area-weighted): p5 {p5:.2}, median {p50:.2}, p95 {p95:.2} (p95/p5 {:.2}); a light-map texel at {}²: {:.2} mm \
         on the surface (mean)",
        m.triangle_count(),
        chart_count,
        100.0 * uv_total,
        p95 / p5,
        scene.quality.light_map,
        (mm2 / texels).sqrt()
    );
    Ok(())
}
