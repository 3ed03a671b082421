//! The built-in head (`scene::builtin::shape`, meshed by `scene::builtin::head`): deterministic,
//! closed and manifold, no degenerate triangles, an atlas without overlap, the features a
//! face has where a face has them, and a default render without holes.

use crate::common;

use std::collections::HashMap;
use std::time::Instant;

use dermis::scene::builtin::{self, MM_PER_UNIT};
use dermis::scene::uv::check::check_uvs;
use dermis::scene::uv::raster::UvSet;
use dermis::scene::{builtin::shape, Mesh};
use glam::Vec3;

fn positions_mm(m: &Mesh, t: &[u32]) -> [Vec3; 3] {
    [0, 1, 2].map(|k| Vec3::from(m.vertices[t[k] as usize].pos) * MM_PER_UNIT)
}

/// Every undirected edge (by position, so across the atlas's seams) and how often each
/// direction of it is used.
fn edges(m: &Mesh) -> HashMap<([u32; 3], [u32; 3]), (u32, u32)> {
    let key = |i: u32| m.vertices[i as usize].pos.map(f32::to_bits);
    let mut e: HashMap<([u32; 3], [u32; 3]), (u32, u32)> = HashMap::new();
    for t in m.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
            let entry = e.entry((a.min(b), a.max(b))).or_default();
            if a < b {
                entry.0 += 1;
            } else {
                entry.1 += 1;
            }
        }
    }
    e
}

/// The same bytes twice: the surface, and the atlas unwrapped afresh in two empty caches;
/// the maps the same baked afresh and read from the cache.
/// The only test here that sets `DERMIS_CACHE_DIR` (the others read the cache it leaves).
#[test]
fn deterministic() {
    let bytes = |m: &Mesh| {
        let mut b: Vec<u8> = bytemuck::cast_slice(&m.vertices).to_vec();
        b.extend_from_slice(bytemuck::cast_slice(&m.indices));
        b
    };
    let a = builtin::mesh_surface(builtin::CELL_MM);
    let b = builtin::mesh_surface(builtin::CELL_MM);
    assert!(bytes(&a) == bytes(&b), "the surface differs between two runs");
    let base = std::env::temp_dir().join(format!("dermis-builtin-det-{}", std::process::id()));
    let mut built = vec![];
    for run in 0..2 {
        let dir = base.join(run.to_string());
        std::env::set_var("DERMIS_CACHE_DIR", &dir);
        let t = Instant::now();
        let h = builtin::build(1);
        println!("build {run} with an empty cache: {:.2} s", t.elapsed().as_secs_f64());
        built.push(bytes(&h.mesh));
        if run == 0 {
            // The maps: baked afresh, baked into the empty cache, and read back from it.
            let data = |m: &builtin::BuiltinMaps| {
                [&m.albedo, &m.normal, &m.specular, &m.exponent, &m.kernel_size].map(|f| f.data.clone())
            };
            let fresh = data(&builtin::bake_maps(&h, 64));
            let t = Instant::now();
            let written = data(&builtin::cached_maps(&h, 64));
            let baked = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let read = data(&builtin::cached_maps(&h, 64));
            println!("64² maps: {baked:.3} s baked into the cache, {:.3} s read back", t.elapsed().as_secs_f64());
            assert!(fresh == written && written == read, "the maps from the cache differ from the ones baked");
        }
    }
    let t = Instant::now();
    let cached = builtin::build(1);
    println!("build with the surface and the atlas cached: {:.2} s", t.elapsed().as_secs_f64());
    std::env::remove_var("DERMIS_CACHE_DIR");
    let _ = std::fs::remove_dir_all(&base);
    assert!(built[0] == built[1], "the head's mesh (with its atlas) differs between two fresh builds");
    assert!(bytes(&cached.mesh) == built[1], "the head built from the cache differs from the one built fresh");
}

/// Closed and manifold: every edge is shared by exactly two triangles that use it in
/// opposite directions (consistent winding), across the atlas's seams too.
#[test]
fn closed_and_manifold() {
    let h = builtin::build(1);
    let n = h.mesh.triangle_count();
    println!("{n} triangles, {} vertices", h.mesh.vertices.len());
    assert!((60_000..=120_000).contains(&n), "{n} triangles: the head's budget is 60k–120k");
    let e = edges(&h.mesh);
    let open = e.values().filter(|&&(a, b)| a + b == 1).count();
    let non_manifold = e.values().filter(|&&(a, b)| a + b > 2).count();
    let misoriented = e.values().filter(|&&(a, b)| a + b == 2 && a != 1).count();
    println!("{} edges: {open} open, {non_manifold} shared by more than two, {misoriented} misoriented", e.len());
    assert_eq!((open, non_manifold, misoriented), (0, 0, 0));
    // Euler characteristic 2: one closed surface without handles.
    let mut verts: Vec<[u32; 3]> = h.mesh.vertices.iter().map(|v| v.pos.map(f32::to_bits)).collect();
    verts.sort_unstable();
    verts.dedup();
    let chi = verts.len() as i64 - e.len() as i64 + n as i64;
    println!("Euler characteristic {chi}");
    assert_eq!(chi, 2, "the head should be one closed surface of genus 0");
}

/// No degenerate triangles: none with an angle under 2° or an area under 0.02 mm² (the
/// grid's cell is 2.4 mm, a fair triangle about 2.9 mm², one refined twice 0.18 mm²); and none wound against the field's
/// outward normal (a folded triangle is culled as a back face through the camera and shows
/// the crease behind it as a dark crack; the meshing's moves are guarded against them).
#[test]
fn no_degenerate_or_folded_triangles() {
    let h = builtin::build(1);
    let m = &h.mesh;
    let (mut smallest, mut sharpest, mut folded) = (f32::MAX, 180f32, 0);
    for t in m.indices.chunks_exact(3) {
        let p = positions_mm(m, t);
        let cross = (p[1] - p[0]).cross(p[2] - p[0]);
        smallest = smallest.min(0.5 * cross.length());
        for k in 0..3 {
            sharpest = sharpest.min((p[(k + 1) % 3] - p[k]).angle_between(p[(k + 2) % 3] - p[k]).to_degrees());
        }
        let n = shape::normal((p[0] + p[1] + p[2]) / 3.0, 0.5);
        if cross.dot(n) <= 0.0 {
            folded += 1;
            let nv: Vec3 = t.iter().map(|&i| Vec3::from(m.vertices[i as usize].normal)).sum();
            println!(
                "folded at {:.1} (mm): against the corners' normals {:.3}",
                (p[0] + p[1] + p[2]) / 3.0,
                cross.normalize().dot(nv.normalize())
            );
        }
    }
    let share = folded as f64 / m.triangle_count() as f64;
    println!(
        "smallest triangle {smallest:.3} mm², sharpest angle {sharpest:.2}°; {folded} folded ({:.3} %)",
        100.0 * share
    );
    assert!(smallest >= 0.02, "a triangle of {smallest} mm²");
    assert!(sharpest >= 2.0, "a triangle with a {sharpest}° angle");
    assert_eq!(folded, 0, "{folded} triangles ({:.3} %) face against the surface's normal", 100.0 * share);
}

/// Detail where the curvature asks for it: where the surface turns within a grid cell (the
/// ears, the lids, the lips, the nose), the mesh follows it as closely as elsewhere, within
/// [`builtin::REFINE_MM`] and a half at the 95th percentile of its edges' midpoints. The
/// uniform grid alone left the ears' at 0.35 mm, the lids' at 0.39, the lips' at 0.22 and the
/// nose's at 0.20; the rest of the head is within 0.07 either way.
#[test]
fn detail_where_the_curvature_asks() {
    let h = builtin::build(1);
    let m = &h.mesh;
    let names = ["ear", "lids", "lips", "nose", "elsewhere"];
    let mut off: Vec<Vec<f32>> = vec![vec![]; names.len()];
    for t in m.indices.chunks_exact(3) {
        let p = positions_mm(m, t);
        let parts = shape::parts((p[0] + p[1] + p[2]) / 3.0);
        let near = [parts.ear, parts.eyelid, parts.lips, parts.nose].iter().position(|d| d.abs() < 1.5);
        let worst = (0..3).map(|k| shape::distance(0.5 * (p[k] + p[(k + 1) % 3])).abs()).fold(0.0, f32::max);
        off[near.unwrap_or(names.len() - 1)].push(worst);
    }
    for (name, mut v) in names.iter().zip(off) {
        assert!(v.len() > 100, "{name}: only {} triangles", v.len());
        v.sort_by(f32::total_cmp);
        let p95 = v[(v.len() - 1) * 95 / 100];
        println!("{name}: {} triangles, midpoints off the surface p95 {p95:.3} mm", v.len());
        assert!(p95 <= 1.5 * builtin::REFINE_MM, "{name}: the mesh lies {p95:.3} mm off the surface (p95)");
    }
}

/// The atlas: no overlap, nothing collapsed, flipped or outside [0, 1] (the textures and
/// the light map share it).
#[test]
fn uvs_without_overlap() {
    let h = builtin::build(1);
    for set in [UvSet::Texture, UvSet::Light] {
        let r = check_uvs(&h.mesh, set);
        println!(
            "{set:?}: overlap {:.4} %, collapsed {}, flipped {}, outside {:.4} %, used {:.1} %",
            100.0 * r.overlap,
            r.collapsed_triangles,
            r.flipped_triangles,
            100.0 * r.outside,
            100.0 * r.used
        );
        assert_eq!(r.overlap, 0.0, "{set:?}: charts overlap");
        assert_eq!((r.collapsed_triangles, r.flipped_triangles), (0, 0));
        assert_eq!(r.outside, 0.0);
        assert!(r.used > 0.4, "{set:?}: the atlas uses {:.0} % of the page", 100.0 * r.used);
    }
}

/// The atlas is dermis's own: a handful of charts (one per region, the regions' seams behind
/// the ears and along their helices, under the jaw, on the crown), each flattened as near an
/// isometry as the surface allows, so that a light-map texel covers about the same skin
/// everywhere: each triangle's share of the UV area over its share of the surface,
/// area-weighted, within [0.7, 1.35] from the 5th to the 95th percentile (measured: 0.86 and
/// 1.16 on 12 charts, each ear's front and back apart; 0.82 and 1.17 with each ear one chart;
/// uvunwrap's 101 charts were 0.93 and 1.07).
#[test]
fn atlas_has_a_handful_of_even_charts() {
    let m = builtin::build(1).mesh;
    let charts = dermis::scene::uv::check::chart_of_triangles(&m).into_iter().max().map_or(0, |c| c as usize + 1);
    let (area3, uv) = dermis::scene::uv::check::triangle_areas(&m, UvSet::Light);
    let (t3, tuv): (f64, f64) = (area3.iter().sum(), uv.iter().map(|a| a.abs()).sum());
    let mut ratios: Vec<(f64, f64)> =
        area3.iter().zip(&uv).filter(|(a, _)| **a > 0.0).map(|(a, u)| ((u.abs() / tuv) / (a / t3), *a)).collect();
    ratios.sort_by(|a, b| a.0.total_cmp(&b.0));
    let pct = |q: f64| {
        let mut acc = 0.0;
        ratios.iter().find(|(_, a)| {
            acc += a;
            acc >= q * t3
        })
    };
    let (p5, p95) = (pct(0.05).unwrap().0, pct(0.95).unwrap().0);
    println!("{charts} charts; texel density p5 {p5:.2}, p95 {p95:.2}");
    assert!(charts <= 16, "{charts} charts");
    assert!(charts >= 10, "{charts} charts: fewer than the head's regions");
    assert!(p5 >= 0.7 && p95 <= 1.35, "texel density from {p5:.2} to {p95:.2}");
}

/// First hit along a ray, mm (brute force over the triangles).
fn hit(m: &Mesh, o: Vec3, d: Vec3) -> Option<Vec3> {
    let mut best: Option<f32> = None;
    for t in m.indices.chunks_exact(3) {
        let p = positions_mm(m, t);
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let q = d.cross(e2);
        let det = e1.dot(q);
        if det.abs() < 1e-9 {
            continue;
        }
        let s = o - p[0];
        let u = s.dot(q) / det;
        let r = s.cross(e1);
        let v = d.dot(r) / det;
        let tt = e2.dot(r) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && tt > 0.0 && best.is_none_or(|b| tt < b) {
            best = Some(tt);
        }
    }
    best.map(|t| o + d * t)
}

/// The features where a face has them, measured on the mesh by rays (mm): the nose stands
/// out of the face, the eyes sit in sockets under the brow, the lips in front of the chin's
/// fold, the ears off the skull, with their rim standing out of the concha, and the philtrum's
/// columns out of its groove.
#[test]
fn features_where_a_face_has_them() {
    let m = builtin::build(1).mesh;
    let front = |x: f32, y: f32| hit(&m, Vec3::new(x, y, 300.0), Vec3::NEG_Z).expect("a ray from the front").z;
    let side = |y: f32, z: f32| hit(&m, Vec3::new(300.0, y, z), Vec3::NEG_X).expect("a ray from the side").x;
    let nose_tip = front(0.0, -19.0);
    let cheek = front(45.0, -15.0);
    let eye = front(33.0, 16.0);
    let brow = front(33.0, 31.0);
    let upper_lip = front(0.0, -50.0);
    let chin_fold = front(0.0, -71.0);
    let skull_side = side(60.0, -10.0);
    // The philtrum: two columns with a groove between them, above the upper lip.
    let column = front(4.8, -41.0);
    let groove = front(0.0, -41.0);
    let ear_rim = side(15.0, -36.0);
    println!(
        "nose tip z {nose_tip:.1}, cheek {cheek:.1}, eye {eye:.1}, brow {brow:.1}, upper lip {upper_lip:.1}, \
         chin's fold {chin_fold:.1}, philtrum's column {column:.1} and groove {groove:.1}; skull's side x {skull_side:.1}, ear's back rim {ear_rim:.1}"
    );
    assert!(nose_tip - cheek > 25.0, "the nose should stand out of the face");
    assert!(brow - eye > 4.0, "the eyes should sit under the brow");
    assert!(upper_lip - chin_fold > 2.0, "the lips should stand in front of the chin's fold");
    assert!(ear_rim - skull_side > 8.0, "the ear should stand off the skull");
    assert!(column - groove > 0.3, "the philtrum's columns should stand out of its groove");
}

/// The default scene renders with every pixel of the head lit and no hole: no isolated
/// black pixel (a light-map footprint that missed its chart), and not a dark image.
#[test]
fn default_render_has_no_holes() {
    let mut scene = dermis::Scene::builtin_default().unwrap();
    scene.output = [256, 256];
    let px = common::render_final(&scene, "builtin_head", "default");
    let lum = |x: usize, y: usize| {
        let i = (y * 256 + x) * 4;
        px[i] as u32 + px[i + 1] as u32 + px[i + 2] as u32
    };
    let (mut head, mut sum, mut holes) = (0, 0u64, 0);
    for y in 1..255 {
        for x in 1..255 {
            let l = lum(x, y);
            if l > 0 {
                head += 1;
                sum += l as u64;
            }
            let around = [lum(x - 1, y), lum(x + 1, y), lum(x, y - 1), lum(x, y + 1)];
            if l == 0 && around.iter().all(|&a| a > 60) {
                holes += 1;
            }
        }
    }
    let mean = sum as f64 / head.max(1) as f64 / 3.0;
    println!("{head} head pixels, mean {mean:.1}/255, {holes} isolated black");
    assert!(head > 256 * 256 / 4, "the head covers {head} pixels");
    assert!(mean > 60.0, "the head is dark: mean {mean:.1}/255");
    assert_eq!(holes, 0);
}
