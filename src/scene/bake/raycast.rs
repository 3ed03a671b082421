//! Ray casting over a triangle mesh: a compressed wide BVH (obvhs's CWBVH, SIMD traversal)
//! with the triangle test in f64. Used by the ground truth and by the maps baked from geometry.
//!
//! Why obvhs: of the three crates evaluated it is the one made for exactly this (triangle
//! BVHs for ray casting, PLOC build, 8-wide nodes), it is on glam like dermis, and it adds
//! almost nothing to the build. `bvh` only traverses boxes (the triangle test is the
//! user's) and pulls in nalgebra; `parry3d` is a physics collision library (nalgebra, its
//! own shapes) whose ray casts are a side feature. The BVH's boxes are f32; every triangle
//! test is f64 with a tolerance of 1e-9 in barycentric coordinates, so that a ray through a
//! shared edge hits one of the two triangles (the f32 Möller test in obvhs leaks there).

use std::time::Duration;

use glam::{DVec3, Vec3A};
use obvhs::cwbvh::{builder::build_cwbvh_from_tris, CwBvh};
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

/// A triangle soup with a BVH.
pub struct Tracer {
    bvh: CwBvh,
    tris: Vec<[DVec3; 3]>,
}

/// The nearest hit of a ray.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Triangle index.
    pub tri: usize,
    /// Distance along the (unit) ray direction.
    pub t: f64,
    /// Barycentric coordinates of the hit (weights of the triangle's three corners).
    pub bary: [f64; 3],
}

/// Barycentric tolerance of the triangle test (closes the cracks along shared edges).
const EDGE_TOLERANCE: f64 = 1e-9;

/// Ray–triangle intersection (Möller–Trumbore) in f64: (t, bary) within `[tmin, tmax]`.
pub fn intersect(tri: &[DVec3; 3], o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Option<(f64, [f64; 3])> {
    let e1 = tri[1] - tri[0];
    let e2 = tri[2] - tri[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri[0];
    let u = s.dot(p) * inv;
    if !(-EDGE_TOLERANCE..=1.0 + EDGE_TOLERANCE).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < -EDGE_TOLERANCE || u + v > 1.0 + EDGE_TOLERANCE {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t >= tmin && t <= tmax).then_some((t, [1.0 - u - v, u, v]))
}

fn a(v: DVec3) -> Vec3A {
    Vec3A::new(v.x as f32, v.y as f32, v.z as f32)
}

impl Tracer {
    /// Builds the BVH over `tris` (corner positions).
    pub fn new(tris: Vec<[DVec3; 3]>) -> Tracer {
        let soup: Vec<Triangle> = tris.iter().map(|t| Triangle { v0: a(t[0]), v1: a(t[1]), v2: a(t[2]) }).collect();
        let bvh = build_cwbvh_from_tris(&soup, BvhBuildParams::medium_build(), &mut Duration::default());
        Tracer { bvh, tris }
    }

    /// The triangles.
    pub fn triangles(&self) -> &[[DVec3; 3]] {
        &self.tris
    }

    /// Visits every triangle the ray crosses in `[tmin, tmax]` (unordered): `f(tri, t, bary)`.
    /// `f` returns false to stop early.
    pub fn for_each_hit(
        &self,
        o: DVec3,
        d: DVec3,
        tmin: f64,
        tmax: f64,
        mut f: impl FnMut(usize, f64, [f64; 3]) -> bool,
    ) {
        if self.tris.is_empty() {
            return;
        }
        // The f32 boxes are widened by the ray's own range rather than trusted to the last
        // bit: tmin and tmax are loosened here and enforced in f64 below.
        let ray = Ray::new(a(o), a(d), (tmin as f32 - 1e-3).max(0.0), tmax as f32 * 1.0001 + 1e-3);
        let mut hit = RayHit::none();
        let mut go = true;
        self.bvh.ray_traverse(ray, &mut hit, |_, id| {
            if go {
                let tri = self.bvh.primitive_indices[id] as usize;
                if let Some((t, bary)) = intersect(&self.tris[tri], o, d, tmin, tmax) {
                    go = f(tri, t, bary);
                }
            }
            // Never shrink the ray: every crossing is visited.
            f32::INFINITY
        });
    }

    /// The nearest hit in `[tmin, tmax]`.
    pub fn closest(&self, o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        if self.tris.is_empty() {
            return None;
        }
        let ray = Ray::new(a(o), a(d), (tmin as f32 - 1e-3).max(0.0), tmax as f32 * 1.0001 + 1e-3);
        let mut hit = RayHit::none();
        self.bvh.ray_traverse(ray, &mut hit, |r, id| {
            let tri = self.bvh.primitive_indices[id] as usize;
            let limit = best.map_or(tmax, |b| b.t);
            match intersect(&self.tris[tri], o, d, tmin, limit) {
                Some((t, bary)) => {
                    best = Some(Hit { tri, t, bary });
                    // Shrink the traversal to this hit (slightly loose: f32 boxes).
                    (t as f32 * 1.0001 + 1e-3).min(r.tmax)
                }
                None => f32::INFINITY,
            }
        });
        best
    }

    /// Whether anything lies on the ray in `[tmin, tmax]`. Stops at the first hit.
    pub fn occluded(&self, o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> bool {
        if self.tris.is_empty() {
            return false;
        }
        let ray = Ray::new(a(o), a(d), (tmin as f32 - 1e-3).max(0.0), tmax as f32 * 1.0001 + 1e-3);
        let mut hit = RayHit::none();
        let mut any = false;
        self.bvh.ray_traverse(ray, &mut hit, |r, id| {
            if any {
                return f32::INFINITY;
            }
            let tri = self.bvh.primitive_indices[id] as usize;
            if intersect(&self.tris[tri], o, d, tmin, tmax).is_some() {
                any = true;
                // Collapse the ray so that the traversal culls every node left.
                return r.tmin;
            }
            f32::INFINITY
        });
        any
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_edge_is_watertight() {
        // Two triangles of a unit square; rays exactly through the shared diagonal (not its
        // ends, the mesh's outer corners) hit.
        let p = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let t = Tracer::new(vec![[p[0], p[1], p[2]], [p[0], p[2], p[3]]]);
        for i in 1..100 {
            let s = i as f64 / 100.0;
            let o = DVec3::new(s, s, 1.0);
            assert!(t.closest(o, DVec3::NEG_Z, 0.0, 10.0).is_some(), "ray at {s} leaked");
        }
        assert!(t.closest(DVec3::new(1.5, 0.5, 1.0), DVec3::NEG_Z, 0.0, 10.0).is_none());
        let h = t.closest(DVec3::new(0.25, 0.5, 2.0), DVec3::NEG_Z, 0.0, 10.0).unwrap();
        assert!((h.t - 2.0).abs() < 1e-12);
        let mut n = 0;
        t.for_each_hit(DVec3::new(0.3, 0.6, 1.0), DVec3::NEG_Z, 0.0, 10.0, |_, _, _| {
            n += 1;
            true
        });
        assert_eq!(n, 1);
    }
}
