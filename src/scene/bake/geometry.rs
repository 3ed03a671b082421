//! Terms baked from the mesh's own geometry with the ray caster ([`crate::scene::bake::raycast`]): how
//! thick the body is under each point, and how open the surface around it is.
//!
//! - **Inward thickness** (mm): the distance from the surface, into the body along −N, to
//!   the other side. It is the median over a small cone of rays (the axis and six rays at
//!   [`INWARD_CONE_DEG`] around it), so that one ray through a crack or along a fold does
//!   not decide it; a ray that leaves through a hole in the mesh counts as infinitely thick.
//!   Light that crosses a slab of thickness t at any angle travels at least t inside it, so
//!   this is a lower bound of the path that transmittance attenuates by. The shadow map's
//!   chord toward the light is not: near the terminator it leaves through the same surface
//!   a few millimetres away, however thick the body is (`examples/thickness.rs`).
//! - **Openness** (0..1): the cosine-weighted share of the hemisphere above the surface that
//!   no part of the mesh closes within [`OPENNESS_RADIUS_MM`] (ambient occlusion's
//!   complement, with a local radius). 1 on open, convex skin (the silhouette of the skull
//!   or the rim of the ear), low in creases and cavities (the concha, the eyelids' folds,
//!   the nostrils, the line of the lips), where no light from behind can graze the surface.
//!
//! Both are computed per vertex ([`inward_thickness`], [`openness`]) or per texel, and baked
//! over the UV layout into one map ([`geometry_map`]): red = thickness, encoded by
//! [`encode_thickness`], green = openness. The GPU's transmittance and rim light sample it;
//! the ground truth evaluates the same quantities exactly at each point
//! ([`inward_thickness_at`], [`openness_at`]).

use glam::{DVec3, Vec3};

use crate::scene::bake::bake;
use crate::scene::bake::raycast::Tracer;
use crate::scene::import::texture::{TexelFormat, TextureData};
use crate::scene::uv::raster::UvSet;
use crate::scene::Mesh;
pub use crate::shader_constants::THICKNESS_MAX_MM;

/// Half-angle of the cone of inward rays, degrees.
pub const INWARD_CONE_DEG: f64 = 20.0;

/// How far a surface must be to leave the hemisphere open, mm: the size of the creases the
/// rim light must not outline (the concha is about 15 mm deep, a nostril 10 mm).
pub const OPENNESS_RADIUS_MM: f64 = 20.0;

/// Rays per point for the openness (a Fibonacci spiral, cosine-weighted).
pub const OPENNESS_RAYS: usize = 48;

/// Rays start this far off the surface, mm (past the neighbouring facets' rounding, far
/// below any thickness that matters: the thinnest ear is about 1 mm).
const START_MM: f64 = 0.02;

/// The mesh in millimetres, for the ray casts.
pub fn tracer_mm(mesh: &Mesh, mm_per_unit: f32) -> Tracer {
    let s = mm_per_unit as f64;
    let p = |i: u32| DVec3::from(mesh.vertices[i as usize].pos.map(|c| c as f64)) * s;
    Tracer::new(mesh.indices.chunks_exact(3).map(|t| [p(t[0]), p(t[1]), p(t[2])]).collect())
}

/// An orthonormal basis (t, b) around unit `n` (Duff et al. 2017).
fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
}

/// The body's thickness under `pos` (mm) along −`normal` (unit, outward): the median over
/// the cone of inward rays of the depth each reaches along −N before it meets the mesh
/// (exact for a slab, whatever the cone); `f64::INFINITY` when most rays leave the mesh.
pub fn inward_thickness_at(tracer: &Tracer, pos: DVec3, normal: DVec3) -> f64 {
    inward_thickness_capped(tracer, pos, normal, f64::INFINITY)
}

/// `min(inward_thickness_at(tracer, pos, normal), cap_mm)`, exactly, in fewer and shorter
/// rays: each ray is cast only as far as it takes to reach the depth `cap_mm`, and the casts
/// stop once four of the seven have reached it (the median is then the cap). The truth's
/// transmittance reads the thickness capped at [`THICKNESS_MAX_MM`], and most of a head is
/// thicker than that, so most of its inward casts end here early.
pub fn inward_thickness_capped(tracer: &Tracer, pos: DVec3, normal: DVec3, cap_mm: f64) -> f64 {
    let Some(n) = normal.try_normalize() else { return cap_mm };
    let (t, b) = basis(n);
    let (s, c) = INWARD_CONE_DEG.to_radians().sin_cos();
    let o = pos - n * START_MM;
    let mut d = [0.0f64; 7];
    let mut at_cap = 0;
    for (k, dk) in d.iter_mut().enumerate() {
        let dir = if k == 0 {
            -n
        } else {
            let a = (k - 1) as f64 * std::f64::consts::TAU / 6.0;
            (-n * c + (t * a.cos() + b * a.sin()) * s).normalize()
        };
        // The depth reached along −N: a slab's thickness for every ray of the cone. A ray
        // that meets nothing before the cap's depth counts as the cap.
        let cos = dir.dot(-n);
        let reach = if cap_mm.is_finite() { (cap_mm - START_MM).max(0.0) / cos } else { 1e7 };
        *dk = tracer.closest(o, dir, 0.0, reach).map_or(f64::INFINITY, |h| h.t * cos + START_MM).min(cap_mm);
        if *dk >= cap_mm {
            at_cap += 1;
            if at_cap == 4 {
                return cap_mm;
            }
        }
    }
    d.sort_by(|x, y| x.total_cmp(y));
    d[3]
}

/// Cosine-weighted directions over the unit hemisphere around +Z, a Fibonacci spiral.
fn hemisphere(n: usize) -> impl Iterator<Item = DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n).map(move |i| {
        let u = (i as f64 + 0.5) / n as f64;
        let r = u.sqrt();
        let a = i as f64 * golden;
        DVec3::new(r * a.cos(), r * a.sin(), (1.0 - u).sqrt())
    })
}

/// The share of the cosine-weighted hemisphere above `pos` (mm) around `normal` that the
/// mesh leaves open within [`OPENNESS_RADIUS_MM`]: 1 = nothing near, 0 = closed.
pub fn openness_at(tracer: &Tracer, pos: DVec3, normal: DVec3) -> f64 {
    let Some(n) = normal.try_normalize() else { return 1.0 };
    let (t, b) = basis(n);
    let o = pos + n * START_MM;
    let open = hemisphere(OPENNESS_RAYS)
        .filter(|h| !tracer.occluded(o, t * h.x + b * h.y + n * h.z, 0.0, OPENNESS_RADIUS_MM))
        .count();
    open as f64 / OPENNESS_RAYS as f64
}

fn per_vertex(mesh: &Mesh, mm_per_unit: f32, f: impl Fn(&Tracer, DVec3, DVec3) -> f64) -> Vec<f32> {
    let tracer = tracer_mm(mesh, mm_per_unit);
    let s = mm_per_unit as f64;
    mesh.vertices
        .iter()
        .map(|v| {
            let p = DVec3::from(v.pos.map(|c| c as f64)) * s;
            f(&tracer, p, DVec3::from(v.normal.map(|c| c as f64))) as f32
        })
        .collect()
}

/// The inward thickness at every vertex, mm ([`inward_thickness_at`]; infinite where the
/// rays leave the mesh).
///
/// Cached like [`geometry_map`].
pub fn inward_thickness(mesh: &Mesh, mm_per_unit: f32) -> Vec<f32> {
    let key = mesh_key(mesh, mm_per_unit, &[u32::MAX]);
    let path = crate::cache::dir("geometry").join(format!("{key:016x}.thickness"));
    crate::cache::read_or_make(
        &path,
        |bytes| {
            (bytes.len() == mesh.vertices.len() * 4)
                .then(|| bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
        },
        || per_vertex(mesh, mm_per_unit, inward_thickness_at),
        |t: &Vec<f32>| t.iter().flat_map(|v| v.to_le_bytes()).collect(),
    )
}

/// The openness at every vertex, 0..1 ([`openness_at`]).
pub fn openness(mesh: &Mesh, mm_per_unit: f32) -> Vec<f32> {
    per_vertex(mesh, mm_per_unit, openness_at)
}

/// The thickness transmittance attenuates by, mm (`body_thickness_mm` in
/// `glsl/geometry.glsl`), from the chord toward the light (`chord`, the shadow map's depth
/// difference or its ray cast), `wrap` = clamp(−N·L, 0, 1) and the inward thickness `t`.
///
/// d'Eon's transmittance T(d) = Σ wᵢ exp(−d²/2vᵢ) is exactly the profile integrated over a
/// uniformly lit plane at distance d. So a part lit on its far side (where the irradiance
/// is `wrap` times the light's) passes T(t), its own thickness, whatever the light's angle;
/// the chord through the part alone is t / wrap, longer. A chord well past that crosses
/// something else first (the head behind an ear): then the chord, which the shadow map
/// measures. And never below t: near the terminator the chord leaves through the same
/// surface a few millimetres away, however thick the body is.
pub fn body_thickness_mm(chord: f64, wrap: f64, t: f64) -> f64 {
    use crate::shader_constants::{BODY_MIN_WRAP, BODY_OWN_CHORD};
    let own = t / wrap.max(BODY_MIN_WRAP as f64);
    let (e0, e1) = (own * BODY_OWN_CHORD.0 as f64, own * BODY_OWN_CHORD.1 as f64);
    let s = ((chord - e0) / (e1 - e0).max(1e-12)).clamp(0.0, 1.0);
    let s = s * s * (3.0 - 2.0 * s);
    t + (chord.max(t) - t) * s
}

/// Thickness (mm) → the geometry map's red channel: sqrt(min(t, max) / max), so that thin
/// parts, where transmittance changes fastest, get most of the 8 bits (0.08 mm a step at
/// 2 mm, 0.4 mm at 30 mm).
pub fn encode_thickness(mm: f32) -> f32 {
    (mm.max(0.0) / THICKNESS_MAX_MM).min(1.0).sqrt()
}

/// The geometry map's red channel → thickness, mm (`geometry_thickness` in
/// `glsl/geometry.glsl`).
pub fn decode_thickness(v: f32) -> f32 {
    v * v * THICKNESS_MAX_MM
}

/// Barycentric weights of `p` in triangle `t` (clamped to the triangle).
fn barycentric(p: Vec3, t: [Vec3; 3]) -> [f32; 3] {
    let (e0, e1, ep) = (t[1] - t[0], t[2] - t[0], p - t[0]);
    let (d00, d01, d11) = (e0.dot(e0), e0.dot(e1), e1.dot(e1));
    let (d20, d21) = (ep.dot(e0), ep.dot(e1));
    let den = d00 * d11 - d01 * d01;
    if den.abs() < 1e-30 {
        return [1.0 / 3.0; 3];
    }
    let v = ((d11 * d20 - d01 * d21) / den).clamp(0.0, 1.0);
    let w = ((d00 * d21 - d01 * d20) / den).clamp(0.0, 1.0 - v);
    [1.0 - v - w, v, w]
}

/// The geometry map (`size`² texels, RGBA8 linear): red = [`encode_thickness`] of the
/// inward thickness, ray-cast at every texel (a vertex can sit on the edge of a large flat
/// face, where half of its cone of rays leaves the part); green = the openness,
/// interpolated from the vertices (48 rays a point is too many for every texel); blue 0,
/// alpha 1.
///
/// Cached by a hash of the mesh, the scale and the size in [`crate::cache::dir`]`("geometry")`
/// (its ray casts take seconds on a 60 k-triangle head, and every scene load needs it).
pub fn geometry_map(mesh: &Mesh, mm_per_unit: f32, size: u32) -> TextureData {
    let size = size.max(1);
    let key = mesh_key(mesh, mm_per_unit, &[size]);
    let path = crate::cache::dir("geometry").join(format!("{key:016x}.map"));
    let n = (size * size * 4) as usize;
    crate::cache::read_or_make(
        &path,
        |bytes| {
            (bytes.len() == n).then_some(TextureData { width: size, height: size, format: TexelFormat::Rgba8, bytes })
        },
        || geometry_map_uncached(mesh, mm_per_unit, size),
        |map| map.bytes.clone(),
    )
}

/// Bumped when what the geometry terms compute changes, so old cache entries are not reused.
const GEOMETRY_VERSION: u64 = 1;

/// A hash of what the geometry terms depend on: the positions, normals and light-map UVs,
/// the triangles, the scale and `extra`.
fn mesh_key(mesh: &Mesh, mm_per_unit: f32, extra: &[u32]) -> u64 {
    let mut h = crate::cache::Fnv::default();
    h.u64(GEOMETRY_VERSION);
    h.u64(mm_per_unit.to_bits() as u64);
    for e in extra {
        h.u64(*e as u64);
    }
    h.u64(mesh.vertices.len() as u64);
    for v in &mesh.vertices {
        h.bytes(bytemuck::cast_slice(&v.pos));
        h.bytes(bytemuck::cast_slice(&v.normal));
        h.bytes(bytemuck::cast_slice(&v.light_uv));
    }
    h.bytes(bytemuck::cast_slice(&mesh.indices));
    h.0
}

/// [`geometry_map`] without the cache.
fn geometry_map_uncached(mesh: &Mesh, mm_per_unit: f32, size: u32) -> TextureData {
    let tracer = tracer_mm(mesh, mm_per_unit);
    let open = per_vertex(mesh, mm_per_unit, openness_at);
    let s = mm_per_unit as f64;
    let map = bake(mesh, UvSet::Light, size.max(1), size.max(1), 4, 8, |p, out| {
        let t = &mesh.indices[p.tri * 3..p.tri * 3 + 3];
        let corner = |k: usize| Vec3::from(mesh.vertices[t[k] as usize].pos);
        let b = barycentric(p.pos, [corner(0), corner(1), corner(2)]);
        let op: f32 = (0..3).map(|k| open[t[k] as usize] * b[k]).sum();
        let th = inward_thickness_at(&tracer, p.pos.as_dvec3() * s, p.normal.as_dvec3()) as f32;
        out.copy_from_slice(&[encode_thickness(th), op, 0.0, 1.0]);
    });
    TextureData::from_map(&map, TexelFormat::Rgba8)
}

/// The geometry map from per-vertex thickness (mm) and openness.
pub fn geometry_map_from(mesh: &Mesh, thickness: &[f32], openness: &[f32], size: u32) -> TextureData {
    let size = size.max(1);
    let map = bake(mesh, UvSet::Light, size, size, 4, 8, |s, out| {
        let t = &mesh.indices[s.tri * 3..s.tri * 3 + 3];
        let corner = |k: usize| Vec3::from(mesh.vertices[t[k] as usize].pos);
        let b = barycentric(s.pos, [corner(0), corner(1), corner(2)]);
        let (mut th, mut op) = (0.0, 0.0);
        for k in 0..3 {
            let i = t[k] as usize;
            th += encode_thickness(thickness[i].min(THICKNESS_MAX_MM)) * b[k];
            op += openness[i].clamp(0.0, 1.0) * b[k];
        }
        out.copy_from_slice(&[th, op, 0.0, 1.0]);
    });
    TextureData::from_map(&map, TexelFormat::Rgba8)
}

/// The auto kernel-size map's value where the body is thick (0..1 of `max_radius_mm`): the
/// base the real head's hand-placed regions use (0.45 × 6 mm = 2.7 mm).
pub const AUTO_KERNEL_BASE: f32 = 0.45;

/// The kernel size for a point whose body under it is `thickness_mm` thick (`kernel_size =
/// "auto"`):
///
/// k(t) = k₀ + (1 − k₀) · (1 − smoothstep(R/2, 2R, t)),
///
/// with k₀ = [`AUTO_KERNEL_BASE`] and R the profile's reach (4 standard deviations of d'Eon's
/// widest Gaussian, 10.9 mm). Why: the profile is measured on a semi-infinite slab, where
/// light entering within R of a point is what reaches it. Where the body under a point is
/// thicker than 2R, that holds and the base kernel applies. Where it is thinner than R/2
/// (the ear's cartilage, the alae, the eyelids over the eye), light entering on either side
/// of the part reaches the point: the part scatters as one volume and glows through, so the
/// light a point sees comes from farther away and the kernel takes its full size.
pub fn auto_kernel_size_at(thickness_mm: f32) -> f32 {
    let r = crate::kernel::profile::reach_mm() as f32;
    let (lo, hi) = (0.5 * r, 2.0 * r);
    let x = ((thickness_mm - lo) / (hi - lo)).clamp(0.0, 1.0);
    let s = x * x * (3.0 - 2.0 * x);
    AUTO_KERNEL_BASE + (1.0 - AUTO_KERNEL_BASE) * (1.0 - s)
}

/// The auto kernel-size map ([`auto_kernel_size_at`] of the [`inward_thickness`] at each
/// vertex, interpolated), laid out in the light map's UVs like every kernel-size map.
pub fn auto_kernel_size(mesh: &Mesh, mm_per_unit: f32, size: u32) -> TextureData {
    TextureData::from_map(&auto_kernel_size_map(mesh, mm_per_unit, size), TexelFormat::R8)
}

/// [`auto_kernel_size`] as a float map (the built-in head's baked maps take it so).
pub fn auto_kernel_size_map(mesh: &Mesh, mm_per_unit: f32, size: u32) -> crate::scene::bake::FloatMap {
    let k: Vec<f32> = inward_thickness(mesh, mm_per_unit).into_iter().map(auto_kernel_size_at).collect();
    bake(mesh, UvSet::Light, size.max(1), size.max(1), 1, 8, |s, out| {
        let t = &mesh.indices[s.tri * 3..s.tri * 3 + 3];
        let corner = |j: usize| Vec3::from(mesh.vertices[t[j] as usize].pos);
        let b = barycentric(s.pos, [corner(0), corner(1), corner(2)]);
        out[0] = (0..3).map(|j| k[t[j] as usize] * b[j]).sum();
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Vertex;

    /// A closed box from `lo` to `hi` (flat-shaded faces).
    fn cube(lo: Vec3, hi: Vec3) -> Mesh {
        let mut m = Mesh::default();
        let c = |x: bool, y: bool, z: bool| {
            Vec3::new(if x { hi.x } else { lo.x }, if y { hi.y } else { lo.y }, if z { hi.z } else { lo.z })
        };
        let faces = [
            (Vec3::Z, [c(false, false, true), c(true, false, true), c(true, true, true), c(false, true, true)]),
            (Vec3::NEG_Z, [c(true, false, false), c(false, false, false), c(false, true, false), c(true, true, false)]),
            (Vec3::X, [c(true, false, true), c(true, false, false), c(true, true, false), c(true, true, true)]),
            (Vec3::NEG_X, [c(false, false, false), c(false, false, true), c(false, true, true), c(false, true, false)]),
            (Vec3::Y, [c(false, true, true), c(true, true, true), c(true, true, false), c(false, true, false)]),
            (Vec3::NEG_Y, [c(false, false, false), c(true, false, false), c(true, false, true), c(false, false, true)]),
        ];
        for (f, (n, q)) in faces.iter().enumerate() {
            let b = m.vertices.len() as u32;
            let o = [(f % 3) as f32 / 3.0, (f / 3) as f32 / 2.0];
            for (k, p) in q.iter().enumerate() {
                let uv = [o[0] + [0.02, 0.3, 0.3, 0.02][k], o[1] + [0.02, 0.02, 0.45, 0.45][k]];
                m.vertices.push(Vertex::new((*p).into(), (*n).into(), uv));
            }
            m.indices.extend_from_slice(&[b, b + 1, b + 2, b, b + 2, b + 3]);
        }
        m
    }

    #[test]
    fn a_damaged_cache_entry_is_recomputed_not_trusted() {
        // A box of its own size, so that no other test shares its entries.
        let m = cube(Vec3::new(-1.0, -1.5, -0.75), Vec3::new(1.0, 1.5, 0.7531));
        let fresh = inward_thickness(&m, 10.0);
        let map = geometry_map(&m, 10.0, 16);
        let key = |extra: &[u32]| mesh_key(&m, 10.0, extra);
        let paths = [
            crate::cache::dir("geometry").join(format!("{:016x}.thickness", key(&[u32::MAX]))),
            crate::cache::dir("geometry").join(format!("{:016x}.map", key(&[16]))),
        ];
        for p in &paths {
            let whole = std::fs::read(p).expect("the entry was written");
            // Corrupt: one byte of the payload flipped, same length. Then truncated.
            let mut bad = whole.clone();
            let at = bad.len() - 3;
            bad[at] ^= 0x40;
            for damaged in [bad, whole[..whole.len() / 2].to_vec()] {
                std::fs::write(p, &damaged).unwrap();
                assert_eq!(inward_thickness(&m, 10.0), fresh);
                assert_eq!(geometry_map(&m, 10.0, 16).bytes, map.bytes);
                assert_eq!(std::fs::read(p).unwrap(), whole, "{}: rewritten whole", p.display());
            }
        }
    }

    #[test]
    fn slab_thickness_and_openness() {
        // A 3 mm slab, 100 mm wide: the inward thickness of its big faces is 3 mm; a cube
        // 60 mm a side is 60 mm thick; both are open (convex).
        let slab = cube(Vec3::new(-50.0, -50.0, 0.0), Vec3::new(50.0, 50.0, 3.0));
        let tr = tracer_mm(&slab, 1.0);
        let t = inward_thickness_at(&tr, DVec3::new(10.0, 5.0, 3.0), DVec3::Z);
        assert!((t - 3.0).abs() < 1e-6, "slab: {t}");
        let o = openness_at(&tr, DVec3::new(10.0, 5.0, 3.0), DVec3::Z);
        assert_eq!(o, 1.0);
        let cube60 = cube(Vec3::splat(-30.0), Vec3::splat(30.0));
        let tr = tracer_mm(&cube60, 1.0);
        let t = inward_thickness_at(&tr, DVec3::new(3.0, -4.0, 30.0), DVec3::Z);
        assert!((t - 60.0).abs() < 1e-6, "cube: {t}");
        // No mesh below: the rays leave.
        let open = inward_thickness_at(&tr, DVec3::new(3.0, -4.0, 31.0), DVec3::NEG_Z);
        assert!(open.is_infinite(), "{open}");
    }

    #[test]
    fn capped_thickness_is_the_thickness_capped() {
        // Two blocks with a slot between and a slab over one: thicknesses of 3 to 80 mm, rays
        // that leave, and cones that straddle an edge. At seeded points and tilted normals the
        // capped cast must equal min(full cast, cap) exactly, at caps below, at and above them.
        let mut m = cube(Vec3::new(-90.0, -40.0, -40.0), Vec3::new(-5.0, 40.0, 40.0));
        for extra in [
            cube(Vec3::new(5.0, -40.0, -40.0), Vec3::new(40.0, 40.0, 0.0)),
            cube(Vec3::new(5.0, -40.0, 10.0), Vec3::new(40.0, 40.0, 13.0)),
        ] {
            let n = m.vertices.len() as u32;
            m.vertices.extend(extra.vertices);
            m.indices.extend(extra.indices.iter().map(|i| i + n));
        }
        let tr = tracer_mm(&m, 1.0);
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut finite, mut capped, mut infinite) = (0, 0, 0);
        for _ in 0..400 {
            let pos = DVec3::new(next() * 140.0 - 95.0, next() * 90.0 - 45.0, next() * 60.0 - 45.0);
            let normal = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            let full = inward_thickness_at(&tr, pos, normal);
            for cap in [1.0, 3.0, 12.5, THICKNESS_MAX_MM as f64, 200.0] {
                let c = inward_thickness_capped(&tr, pos, normal, cap);
                assert_eq!(c, full.min(cap), "at {pos} normal {normal} cap {cap}: {c} against {full}");
            }
            match full {
                f if f.is_infinite() => infinite += 1,
                f if f > THICKNESS_MAX_MM as f64 => capped += 1,
                _ => finite += 1,
            }
        }
        // The points cover all three outcomes, so the comparison is not vacuous.
        assert!(finite > 20 && capped > 20 && infinite > 20, "{finite} finite, {capped} past the cap, {infinite} open");
    }

    #[test]
    fn a_crease_is_closed() {
        // Inside a 10 mm-wide, 40 mm-deep slot between two blocks: the slot's floor sees the
        // walls within the radius, the top of a block does not.
        let mut m = cube(Vec3::new(-40.0, -40.0, -40.0), Vec3::new(-5.0, 40.0, 0.0));
        let n = m.vertices.len() as u32;
        let other = cube(Vec3::new(5.0, -40.0, -40.0), Vec3::new(40.0, 40.0, 0.0));
        m.vertices.extend(other.vertices);
        m.indices.extend(other.indices.iter().map(|i| i + n));
        m.indices.extend_from_slice(&[]);
        let tr = tracer_mm(&m, 1.0);
        // A wall of the slot, halfway down, faces the other wall 10 mm away: a ray at angle θ
        // from the normal meets it within 20 mm when cos θ > 0.5, so the open share of the
        // cosine-weighted hemisphere is P(cos θ <= 0.5) = 0.5² = 0.25 (the floor is 20 mm
        // down, the slot's ends 40 mm away).
        let wall = openness_at(&tr, DVec3::new(-5.0, 0.0, -20.0), DVec3::X);
        let top = openness_at(&tr, DVec3::new(-20.0, 0.0, 0.0), DVec3::Z);
        assert_eq!(top, 1.0);
        assert!((wall - 0.25).abs() < 0.04, "slot wall openness {wall}");
    }

    #[test]
    fn body_thickness_is_the_part_s_own_unless_something_else_is_between() {
        // A 3 mm ear lit at wrap 0.25 on its far side: the chord through it alone is 12 mm.
        assert_eq!(body_thickness_mm(12.0, 0.25, 3.0), 3.0);
        // Near the terminator of a 60 mm body: a 2 mm chord counts as 60 mm.
        assert_eq!(body_thickness_mm(2.0, 0.02, 60.0), 60.0);
        // The head behind the ear: a 90 mm chord is the chord.
        assert_eq!(body_thickness_mm(90.0, 0.25, 3.0), 90.0);
        // Between, it grows with the chord.
        let (a, b) = (body_thickness_mm(16.0, 0.25, 3.0), body_thickness_mm(20.0, 0.25, 3.0));
        assert!(3.0 < a && a < b && b < 20.0, "{a} {b}");
    }

    #[test]
    fn thickness_encoding_round_trips() {
        for mm in [0.0f32, 0.5, 2.0, 10.0, 30.0, THICKNESS_MAX_MM] {
            let q = (encode_thickness(mm) * 255.0).round() / 255.0;
            let back = decode_thickness(q);
            // Half an 8-bit step of the square-root code: 0.04 mm at 2 mm, 0.2 mm at 30 mm.
            let half_step = (encode_thickness(mm) + 0.5 / 255.0) * THICKNESS_MAX_MM / 255.0;
            assert!((back - mm).abs() <= half_step + 1e-4, "{mm} -> {back}");
        }
        assert_eq!(decode_thickness(encode_thickness(1e9)), THICKNESS_MAX_MM);
    }

    #[test]
    fn map_interpolates_the_vertices() {
        let slab = cube(Vec3::new(-50.0, -50.0, 0.0), Vec3::new(50.0, 50.0, 3.0));
        // Per face: thickness 2 mm at the first two corners, 8 mm at the others; openness 0.25
        // and 0.75 likewise. Every texel lies between, and the face centres in the middle.
        let n = slab.vertices.len();
        let th: Vec<f32> = (0..n).map(|i| if i % 4 < 2 { 2.0 } else { 8.0 }).collect();
        let op: Vec<f32> = (0..n).map(|i| if i % 4 < 2 { 0.25 } else { 0.75 }).collect();
        let map = geometry_map_from(&slab, &th, &op, 64);
        assert_eq!((map.width, map.height, map.format), (64, 64, TexelFormat::Rgba8));
        let (lo, hi) = ((encode_thickness(2.0) * 255.0).floor() as u8, (encode_thickness(8.0) * 255.0).ceil() as u8);
        for t in map.bytes.chunks_exact(4) {
            assert!((lo..=hi).contains(&t[0]) && (63..=192).contains(&t[1]), "{t:?}");
            assert_eq!(t[3], 255);
        }
        assert!(map.bytes.chunks_exact(4).any(|t| t[0] == lo || t[0] == lo + 1));
        assert!(map.bytes.chunks_exact(4).any(|t| t[0] == hi || t[0] == hi - 1));
    }

    #[test]
    fn auto_kernel_size_is_full_on_thin_parts_and_base_on_thick_ones() {
        assert!((auto_kernel_size_at(1.0) - 1.0).abs() < 1e-6);
        assert!((auto_kernel_size_at(f32::INFINITY) - AUTO_KERNEL_BASE).abs() < 1e-6);
        assert!((auto_kernel_size_at(40.0) - AUTO_KERNEL_BASE).abs() < 1e-6);
        let mid = auto_kernel_size_at(12.0);
        assert!(mid > AUTO_KERNEL_BASE && mid < 1.0, "{mid}");
        assert!(auto_kernel_size_at(8.0) > auto_kernel_size_at(16.0));
    }
}
