//! Diffusion over the surface: M(x) = ∫ E(y) R_x(‖x − y‖) dA(y), the 3-D Euclidean
//! distance, d'Eon's six Gaussians normalised in the plane, each scaled by the kernel size
//! k at x as the GPU path scales its kernel (variance vᵢ k²).
//!
//! Quadrature, per Gaussian i (σᵢ = √vᵢ · k): every triangle that comes within Rᵢ = 4.8 σᵢ
//! of x (the 2-D Gaussian's mass beyond is 1e-5) is split into n² equal sub-triangles with
//! n = ⌈longest edge / (spacing · σᵢ)⌉, and E is sampled at each sub-triangle's centroid
//! within Rᵢ, weighted by its area. The narrow Gaussians get fine samples over a small
//! area, the wide ones coarse samples over a large one. No renormalisation: near the mesh's
//! own border (the neck's cut) M loses the light that the missing surface would have given.
//!
//! The error of this midpoint rule is O(h²) where E is smooth and O(h) at a shadow edge,
//! where the sub-triangles that straddle it count wholly on one side. Along an edge at an
//! arbitrary angle to the sub-triangles those errors alternate in sign and average out; an
//! edge exactly parallel to a lattice direction of the triangles it crosses shifts coherently
//! by up to one sub-triangle (tests/truth.rs measures both).
//!
//! Samples are shared between pixels where it pays: a triangle's samples at a subdivision of
//! at most [`CACHE_MAX_N`] (rounded up to a power of two) are computed once, on first use;
//! finer subdivisions (the narrowest Gaussians, whose reach is below a pixel's footprint)
//! are sampled around each x alone.

use std::sync::{Arc, Mutex};

use glam::DVec3;

use super::surface::{Lighting, Surface};
use dermis::kernel::profile::DEON_GAUSSIANS;

/// Cut-off radius in standard deviations: exp(−R²/2σ²) = 1e-5.
pub const CUTOFF_SIGMAS: f64 = 4.798_158;

/// Largest per-triangle subdivision whose samples are cached.
pub const CACHE_MAX_N: usize = 16;

/// A uniform grid of triangle bounding boxes, for "which triangles come within R of x".
/// (Hand-written: a grid of boxes is a few lines; the BVH crate answers rays, not ranges.)
struct Grid {
    origin: DVec3,
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    fn new(s: &Surface) -> Grid {
        let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
        let mut edge_sum = 0.0;
        for t in &s.tris {
            for k in 0..3 {
                let p = s.pos[t[k] as usize];
                lo = lo.min(p);
                hi = hi.max(p);
                edge_sum += (s.pos[t[(k + 1) % 3] as usize] - p).length();
            }
        }
        if s.tris.is_empty() {
            return Grid { origin: DVec3::ZERO, cell: 1.0, dims: [1; 3], start: vec![0, 0], items: vec![] };
        }
        let ext = (hi - lo).max(DVec3::splat(1e-9));
        // Cells about twice the mean edge, at most 128 per axis.
        let mean_edge = edge_sum / (3.0 * s.tris.len() as f64);
        let cell = (2.0 * mean_edge).max(ext.max_element() / 128.0).max(1e-9);
        let dims = [0, 1, 2].map(|a| ((ext[a] / cell).ceil() as usize).max(1));
        let ncell = dims[0] * dims[1] * dims[2];
        let mut g = Grid { origin: lo, cell, dims, start: vec![0; ncell + 1], items: vec![] };
        let ranges: Vec<([usize; 3], [usize; 3])> = s
            .tris
            .iter()
            .map(|t| {
                let p = t.map(|i| s.pos[i as usize]);
                (g.cell_of(p[0].min(p[1]).min(p[2])), g.cell_of(p[0].max(p[1]).max(p[2])))
            })
            .collect();
        for (a, b) in &ranges {
            let start = &mut g.start;
            Grid::cells(g.dims, *a, *b, |c| start[c + 1] += 1);
        }
        for c in 0..ncell {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        g.items = vec![0; g.start[ncell] as usize];
        for (t, (a, b)) in ranges.iter().enumerate() {
            let items = &mut g.items;
            Grid::cells(g.dims, *a, *b, |c| {
                items[fill[c] as usize] = t as u32;
                fill[c] += 1;
            });
        }
        g
    }

    fn cell_of(&self, p: DVec3) -> [usize; 3] {
        [0, 1, 2].map(|a| (((p[a] - self.origin[a]) / self.cell).floor().max(0.0) as usize).min(self.dims[a] - 1))
    }

    fn cells(dims: [usize; 3], a: [usize; 3], b: [usize; 3], mut f: impl FnMut(usize)) {
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    f((z * dims[1] + y) * dims[0] + x);
                }
            }
        }
    }

    fn for_cells(&self, a: [usize; 3], b: [usize; 3], f: impl FnMut(usize)) {
        Grid::cells(self.dims, a, b, f)
    }
}

/// A triangle's cached samples: (subdivision n, E at its n² sub-triangle centroids).
type TriangleCache = Mutex<Vec<(u16, Arc<[[f32; 3]]>)>>;

/// Per-thread scratch: which triangles a query has already seen.
pub struct Scratch {
    seen: Vec<u32>,
    stamp: u32,
    tris: Vec<u32>,
}

/// The diffusion integrator over one scene's surface.
pub struct Diffusion<'a> {
    surface: &'a Surface,
    lighting: &'a Lighting<'a>,
    grid: Grid,
    /// Sample spacing, in standard deviations of each Gaussian.
    spacing: f64,
    /// Per triangle: its longest edge and area, mm, mm².
    tri_size: Vec<(f64, f64)>,
    cache: Vec<TriangleCache>,
}

/// The centroid of sub-triangle `idx` of a triangle split n×n, in (a, b) along its two
/// edges from corner 0. Row j holds 2(n − j) − 1 sub-triangles: up, down, up, ...
fn sub_centroid(n: usize, j: usize, k: usize) -> (f64, f64) {
    let i = k / 2;
    let nf = n as f64;
    if k % 2 == 0 {
        ((i as f64 + 1.0 / 3.0) / nf, (j as f64 + 1.0 / 3.0) / nf)
    } else {
        ((i as f64 + 2.0 / 3.0) / nf, (j as f64 + 2.0 / 3.0) / nf)
    }
}

/// Index of the first sub-triangle of row j.
fn row_start(n: usize, j: usize) -> usize {
    2 * n * j - j * j
}

impl<'a> Diffusion<'a> {
    /// An integrator with sample spacing `spacing` × σ per Gaussian.
    pub fn new(surface: &'a Surface, lighting: &'a Lighting<'a>, spacing: f64) -> Diffusion<'a> {
        let tri_size = surface
            .tris
            .iter()
            .map(|t| {
                let p = t.map(|i| surface.pos[i as usize]);
                let e = [(p[1] - p[0]).length(), (p[2] - p[1]).length(), (p[0] - p[2]).length()];
                (e[0].max(e[1]).max(e[2]), 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length())
            })
            .collect();
        let cache = (0..surface.tris.len()).map(|_| Mutex::new(vec![])).collect();
        Diffusion { surface, lighting, grid: Grid::new(surface), spacing: spacing.max(1e-3), tri_size, cache }
    }

    /// Fresh scratch for one thread.
    pub fn scratch(&self) -> Scratch {
        Scratch { seen: vec![0; self.surface.tris.len()], stamp: 0, tris: vec![] }
    }

    /// Triangles whose bounding box comes within `r` of `x`, into `s.tris`.
    fn near(&self, x: DVec3, r: f64, s: &mut Scratch) {
        s.tris.clear();
        s.stamp = s.stamp.wrapping_add(1);
        if s.stamp == 0 {
            s.seen.fill(0);
            s.stamp = 1;
        }
        let (a, b) = (self.grid.cell_of(x - DVec3::splat(r)), self.grid.cell_of(x + DVec3::splat(r)));
        let (grid, surface) = (&self.grid, self.surface);
        let (seen, stamp, out) = (&mut s.seen, s.stamp, &mut s.tris);
        grid.for_cells(a, b, |c| {
            for &t in &grid.items[grid.start[c] as usize..grid.start[c + 1] as usize] {
                if seen[t as usize] == stamp {
                    continue;
                }
                seen[t as usize] = stamp;
                let p = surface.tris[t as usize].map(|i| surface.pos[i as usize]);
                let (lo, hi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
                let d = (lo - x).max(x - hi).max(DVec3::ZERO);
                if d.length_squared() <= r * r {
                    out.push(t);
                }
            }
        });
    }

    /// E at every sub-triangle centroid of `tri` split n×n (cached).
    fn samples(&self, tri: usize, n: usize) -> Arc<[[f32; 3]]> {
        let key = n as u16;
        if let Some((_, v)) = self.cache[tri].lock().expect("poisoned").iter().find(|(k, _)| *k == key) {
            return v.clone();
        }
        let mut v = Vec::with_capacity(n * n);
        for j in 0..n {
            for k in 0..2 * (n - j) - 1 {
                let (a, b) = sub_centroid(n, j, k);
                let e = self.lighting.irradiance(&self.surface.point(tri, [1.0 - a - b, a, b]));
                v.push([e.x as f32, e.y as f32, e.z as f32]);
            }
        }
        let v: Arc<[[f32; 3]]> = v.into();
        // Another thread may have filled it meanwhile (the lock is not held while computing):
        // keep the first, so that the entry is never stored twice.
        let mut entries = self.cache[tri].lock().expect("poisoned");
        match entries.iter().find(|(k, _)| *k == key) {
            Some((_, first)) => first.clone(),
            None => {
                entries.push((key, v.clone()));
                v
            }
        }
    }

    /// M at `x` (linear rgb) for kernel size `k`; `e_here` is E at x (returned for k = 0).
    pub fn exitance(&self, x: DVec3, k: f64, e_here: impl FnOnce() -> DVec3, s: &mut Scratch) -> DVec3 {
        if k <= 1e-6 {
            return e_here();
        }
        let mut m = DVec3::ZERO;
        for (v, w) in DEON_GAUSSIANS {
            let var = v * k * k;
            let sigma = var.sqrt();
            let r = CUTOFF_SIGMAS * sigma;
            let h = self.spacing * sigma;
            let norm = 1.0 / (2.0 * std::f64::consts::PI * var);
            self.near(x, r, s);
            let mut sum = DVec3::ZERO;
            for ti in 0..s.tris.len() {
                let tri = s.tris[ti] as usize;
                sum += self.triangle(tri, x, r, h, var);
            }
            m += DVec3::from(w) * sum * norm;
        }
        m
    }

    /// Σ E(y) exp(−|x − y|²/2v) dA over the samples of `tri` within `r` of `x`.
    fn triangle(&self, tri: usize, x: DVec3, r: f64, h: f64, var: f64) -> DVec3 {
        let (edge, area) = self.tri_size[tri];
        if area <= 0.0 {
            return DVec3::ZERO;
        }
        let mut n = ((edge / h).ceil() as usize).max(1);
        let cached = n <= CACHE_MAX_N;
        if cached {
            n = n.next_power_of_two();
        }
        let t = self.surface.tris[tri].map(|i| self.surface.pos[i as usize]);
        let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
        // The disc of radius r around x's projection, in (a, b): |Δa| ≤ r |∇a|.
        let (g11, g12, g22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let det = g11 * g22 - g12 * g12;
        if det <= 0.0 {
            return DVec3::ZERO;
        }
        let d = x - t[0];
        let (r1, r2) = (d.dot(e1), d.dot(e2));
        let a0 = (g22 * r1 - g12 * r2) / det;
        let b0 = (g11 * r2 - g12 * r1) / det;
        let ra = r * (g22 / det).sqrt();
        let rb = r * (g11 / det).sqrt();
        let nf = n as f64;
        let j_lo = ((b0 - rb) * nf - 1.0).floor().max(0.0) as usize;
        let j_hi = (((b0 + rb) * nf + 1.0).ceil().max(0.0) as usize).min(n);
        let i_lo = ((a0 - ra) * nf - 1.0).floor().max(0.0) as usize;
        let i_hi = (((a0 + ra) * nf + 1.0).ceil().max(0.0) as usize).min(n);
        if j_lo >= j_hi || i_lo >= i_hi {
            return DVec3::ZERO;
        }
        let da = area / (nf * nf);
        let r2max = r * r;
        let inv2v = 1.0 / (2.0 * var);
        let cache = cached.then(|| self.samples(tri, n));
        let mut sum = DVec3::ZERO;
        for j in j_lo..j_hi {
            let row = 2 * (n - j) - 1;
            let (k_lo, k_hi) = ((2 * i_lo).min(row), (2 * i_hi + 1).min(row));
            for k in k_lo..k_hi {
                let (a, b) = sub_centroid(n, j, k);
                let y = t[0] + e1 * a + e2 * b;
                let q = (y - x).length_squared();
                if q > r2max {
                    continue;
                }
                let e = match &cache {
                    Some(c) => {
                        let s = c[row_start(n, j) + k];
                        DVec3::new(s[0] as f64, s[1] as f64, s[2] as f64)
                    }
                    None => self.lighting.irradiance(&self.surface.point(tri, [1.0 - a - b, a, b])),
                };
                sum += e * ((-q * inv2v).exp() * da);
            }
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_triangles_tile_the_triangle() {
        for n in [1usize, 2, 3, 7] {
            let mut count = 0;
            let (mut sa, mut sb) = (0.0, 0.0);
            for j in 0..n {
                assert_eq!(row_start(n, j), count);
                for k in 0..2 * (n - j) - 1 {
                    let (a, b) = sub_centroid(n, j, k);
                    assert!(a > 0.0 && b > 0.0 && a + b < 1.0);
                    sa += a;
                    sb += b;
                    count += 1;
                }
            }
            assert_eq!(count, n * n);
            // The centroids average to the triangle's centroid.
            assert!((sa / count as f64 - 1.0 / 3.0).abs() < 1e-12 && (sb / count as f64 - 1.0 / 3.0).abs() < 1e-12);
        }
    }
}
