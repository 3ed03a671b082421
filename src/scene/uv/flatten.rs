//! dermis's own flattening, for a mesh whose caller knows where its seams belong (the
//! built-in head): each region (one label per triangle) becomes one chart, cut open into a
//! disc where it is not one, laid flat without folds and then made as near an isometry as the
//! surface allows, so that a light-map texel covers about the same skin everywhere.
//!
//! Why by hand: uvunwrap segments a mesh into charts by its own rules, and asked to keep a
//! region whole (`MeshInput::polygons`) it splits a face with a nose into a couple of hundred
//! charts. What the head wants is the classic pair:
//! - **Tutte's embedding** (the boundary on a circle by arc length, every inner vertex at the
//!   mean of its neighbours): injective for any disc, so the start has no fold;
//! - **ARAP** (Liu, Zhang, Xu, Gotsman and Gortler 2008, "A local/global approach to mesh
//!   parameterization"): each triangle's best rotation of its own flat shape, then the
//!   least-squares UVs for those rotations, repeated. It frees the boundary and evens the
//!   area Tutte crowds into the middle.
//!
//! Both solves are one sparse symmetric positive-definite system, solved by conjugate
//! gradients (as the atlas's uvunwrap does, so there is no sparse factorisation to depend on).
//! Where ARAP folds a few triangles (a surface far from developable: a pit, the ear's bowl),
//! the patch round them is embedded again à la Tutte inside its rim, and the last ARAP steps
//! are guarded: each goes only as far as it can without a fold. No chart comes out folded.
//! The packing (uniform density, rotation, padding) is uvunwrap's, handed the charts as
//! existing islands ([`crate::scene::uv::atlas`]).

use std::collections::HashMap;

use glam::{DVec2, Vec3};

use crate::scene::Sets;

/// The charts: the input's vertices split on their seams, each with a UV in its chart's own
/// frame (one UV unit is one unit of the mesh's length, each chart's box from the origin).
#[derive(Clone, Debug)]
pub struct Flattened {
    /// For each output vertex, the input vertex it copies.
    pub xref: Vec<u32>,
    /// Its UV.
    pub uv: Vec<[f32; 2]>,
    /// The input's triangles, in its order, over the output vertices.
    pub indices: Vec<u32>,
    /// Charts made.
    pub charts: u32,
    /// Seams added inside regions to open them into discs (a region with a hole).
    pub cuts: u32,
    /// Charts whose ARAP folded a few triangles, untangled.
    pub untangled: u32,
    /// Charts whose folds could not be untangled, left at their last fold-free ARAP step.
    pub stopped: u32,
}

type Edge = (u32, u32);

fn edge(a: u32, b: u32) -> Edge {
    (a.min(b), a.max(b))
}

/// One chart while it is made: its triangles (over its own vertex numbers) and, for each of
/// its vertices, the input vertex.
struct Chart {
    tris: Vec<[u32; 3]>,
    verts: Vec<u32>,
}

/// Splits the triangles into charts: corners joined across every edge not in `cut` (and
/// shared by exactly two triangles) are one vertex. Returns the charts, in the order of
/// their first triangle, and each triangle's chart.
fn split(
    indices: &[u32],
    edges: &HashMap<Edge, Vec<u32>>,
    cut: &std::collections::HashSet<Edge>,
) -> (Vec<Chart>, Vec<u32>) {
    let nt = indices.len() / 3;
    let mut corners = Sets::new(indices.len());
    let mut tris = Sets::new(nt);
    for (&(a, b), fs) in edges {
        if fs.len() != 2 || cut.contains(&(a, b)) {
            continue;
        }
        let (f, g) = (fs[0] as usize, fs[1] as usize);
        tris.join(f as u32, g as u32);
        for v in [a, b] {
            let cf = (0..3).find(|&k| indices[3 * f + k] == v).map(|k| 3 * f + k);
            let cg = (0..3).find(|&k| indices[3 * g + k] == v).map(|k| 3 * g + k);
            if let (Some(cf), Some(cg)) = (cf, cg) {
                corners.join(cf as u32, cg as u32);
            }
        }
    }
    let mut chart_of_root: HashMap<u32, u32> = HashMap::new();
    let mut vert_of_root: HashMap<u32, u32> = HashMap::new();
    let mut charts: Vec<Chart> = vec![];
    let mut tri_chart = vec![0u32; nt];
    for f in 0..nt {
        let root = tris.find(f as u32);
        let c = *chart_of_root.entry(root).or_insert_with(|| {
            charts.push(Chart { tris: vec![], verts: vec![] });
            charts.len() as u32 - 1
        });
        tri_chart[f] = c;
        let chart = &mut charts[c as usize];
        let mut t = [0u32; 3];
        for k in 0..3 {
            let r = corners.find((3 * f + k) as u32);
            t[k] = *vert_of_root.entry(r).or_insert_with(|| {
                chart.verts.push(indices[3 * f + k]);
                chart.verts.len() as u32 - 1
            });
        }
        chart.tris.push(t);
    }
    (charts, tri_chart)
}

/// A chart's boundary loops (its vertex numbers, in the triangles' winding: the chart on the
/// left) and its Euler characteristic.
fn boundary(chart: &Chart) -> (Vec<Vec<u32>>, i64) {
    let mut count: HashMap<Edge, u32> = HashMap::new();
    for t in &chart.tris {
        for k in 0..3 {
            *count.entry(edge(t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let mut next: HashMap<u32, u32> = HashMap::new();
    for t in &chart.tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if count[&edge(a, b)] == 1 {
                next.insert(a, b);
            }
        }
    }
    let chi = chart.verts.len() as i64 - count.len() as i64 + chart.tris.len() as i64;
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable();
    let mut seen = std::collections::HashSet::new();
    let mut loops = vec![];
    for s in starts {
        if seen.contains(&s) {
            continue;
        }
        let mut l = vec![];
        let mut v = s;
        while seen.insert(v) {
            l.push(v);
            match next.get(&v) {
                Some(&w) => v = w,
                None => break,
            }
        }
        loops.push(l);
    }
    (loops, chi)
}

/// The cut that joins a chart's other boundary loops to its first: for each, the shortest
/// path through the chart's inner vertices from the loops already joined. Input-vertex edges.
fn cuts_to_one_loop(chart: &Chart, loops: &[Vec<u32>], positions: &[Vec3]) -> Vec<Edge> {
    use std::cmp::Reverse;
    let n = chart.verts.len();
    let ring = rings(chart);
    let mut on_loop = vec![u32::MAX; n];
    for (i, l) in loops.iter().enumerate() {
        for &v in l {
            on_loop[v as usize] = i as u32;
        }
    }
    let len = |a: u32, b: u32| {
        (positions[chart.verts[a as usize] as usize] - positions[chart.verts[b as usize] as usize]).length() as f64
    };
    let mut joined = vec![false; loops.len()];
    joined[0] = true;
    let mut sources: Vec<u32> = loops[0].clone();
    let mut out = vec![];
    for _ in 1..loops.len() {
        // Dijkstra from every vertex joined so far to the nearest vertex of a loop not yet
        // joined, through inner vertices only (a path along a boundary would pinch it).
        let mut dist = vec![f64::INFINITY; n];
        let mut from = vec![u32::MAX; n];
        let mut heap = std::collections::BinaryHeap::new();
        for &s in &sources {
            dist[s as usize] = 0.0;
            heap.push((Reverse(ordered(0.0)), s));
        }
        let mut reached = None;
        while let Some((Reverse(d), v)) = heap.pop() {
            let d = d.0;
            if d > dist[v as usize] {
                continue;
            }
            let l = on_loop[v as usize];
            if l != u32::MAX && !joined[l as usize] {
                reached = Some(v);
                break;
            }
            if l != u32::MAX && dist[v as usize] > 0.0 {
                continue;
            }
            for &w in &ring[v as usize] {
                let nd = d + len(v, w);
                if nd < dist[w as usize] {
                    dist[w as usize] = nd;
                    from[w as usize] = v;
                    heap.push((Reverse(ordered(nd)), w));
                }
            }
        }
        let Some(end) = reached else { break };
        let l = on_loop[end as usize] as usize;
        joined[l] = true;
        sources.extend(&loops[l]);
        let mut v = end;
        while from[v as usize] != u32::MAX {
            let u = from[v as usize];
            out.push(edge(chart.verts[u as usize], chart.verts[v as usize]));
            sources.push(u);
            v = u;
        }
    }
    out
}

/// An f64 that sorts (the distances here are never NaN).
#[derive(Clone, Copy, PartialEq)]
struct Ordered(f64);
impl Eq for Ordered {}
impl PartialOrd for Ordered {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Ordered {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&o.0)
    }
}
fn ordered(x: f64) -> Ordered {
    Ordered(x)
}

/// A symmetric sparse matrix by rows, with its diagonal apart.
struct Sparse {
    diag: Vec<f64>,
    rows: Vec<Vec<(u32, f64)>>,
}

impl Sparse {
    fn mul(&self, x: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.diag[i] * x[i] + self.rows[i].iter().map(|&(j, w)| w * x[j as usize]).sum::<f64>();
        }
    }
}

/// Conjugate gradients with a Jacobi preconditioner: `a x = b`, from `x`, until the residual
/// is `tol` of `b`'s (or `max` iterations).
fn solve(a: &Sparse, b: &[f64], x: &mut [f64], tol: f64, max: usize) {
    let n = b.len();
    let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
    let mut r = vec![0.0; n];
    a.mul(x, &mut r);
    for i in 0..n {
        r[i] = b[i] - r[i];
    }
    let mut z: Vec<f64> = (0..n).map(|i| r[i] / a.diag[i]).collect();
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
    let mut ap = vec![0.0; n];
    for _ in 0..max {
        if r.iter().map(|v| v * v).sum::<f64>().sqrt() <= tol * bn {
            break;
        }
        a.mul(&p, &mut ap);
        let pap: f64 = p.iter().zip(&ap).map(|(a, b)| a * b).sum();
        if pap <= 0.0 {
            break;
        }
        let alpha = rz / pap;
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        for i in 0..n {
            z[i] = r[i] / a.diag[i];
        }
        let rz1: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let beta = rz1 / rz;
        rz = rz1;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
}

/// Each vertex's neighbours in the chart.
fn rings(chart: &Chart) -> Vec<Vec<u32>> {
    let mut ring: Vec<Vec<u32>> = vec![vec![]; chart.verts.len()];
    for t in &chart.tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if !ring[a as usize].contains(&b) {
                ring[a as usize].push(b);
                ring[b as usize].push(a);
            }
        }
    }
    ring
}

/// Tutte's condition on the `inner` vertices, the others held where `uv` has them: each
/// inner vertex at the mean of its neighbours (deg x_i − Σ inner neighbours = Σ held ones),
/// solved from `uv` to a residual of `tol`.
fn embed_inner(ring: &[Vec<u32>], inner: &[u32], uv: &mut [DVec2], tol: f64) {
    let mut index = vec![u32::MAX; ring.len()];
    for (k, &v) in inner.iter().enumerate() {
        index[v as usize] = k as u32;
    }
    let a = Sparse {
        diag: inner.iter().map(|&v| ring[v as usize].len() as f64).collect(),
        rows: inner
            .iter()
            .map(|&v| {
                ring[v as usize]
                    .iter()
                    .filter(|&&w| index[w as usize] != u32::MAX)
                    .map(|&w| (index[w as usize], -1.0))
                    .collect()
            })
            .collect(),
    };
    for axis in 0..2 {
        let b: Vec<f64> = inner
            .iter()
            .map(|&v| {
                ring[v as usize].iter().filter(|&&w| index[w as usize] == u32::MAX).map(|&w| uv[w as usize][axis]).sum()
            })
            .collect();
        let mut x: Vec<f64> = inner.iter().map(|&v| uv[v as usize][axis]).collect();
        solve(&a, &b, &mut x, tol, 20 * inner.len().max(100));
        for (k, &v) in inner.iter().enumerate() {
            uv[v as usize][axis] = x[k];
        }
    }
}

/// Tutte's embedding of a disc chart: its boundary loop on a circle (spaced by arc length),
/// each inner vertex at the mean of its neighbours; scaled so that its area is the surface's.
fn tutte(chart: &Chart, outer: &[u32], positions: &[Vec3]) -> Vec<DVec2> {
    let n = chart.verts.len();
    let pos = |v: u32| positions[chart.verts[v as usize] as usize].as_dvec3();
    let mut uv = vec![DVec2::ZERO; n];
    let mut fixed = vec![false; n];
    let lens: Vec<f64> =
        (0..outer.len()).map(|i| (pos(outer[(i + 1) % outer.len()]) - pos(outer[i])).length()).collect();
    let perimeter: f64 = lens.iter().sum::<f64>().max(1e-12);
    let mut s = 0.0;
    for (i, &v) in outer.iter().enumerate() {
        let a = std::f64::consts::TAU * s / perimeter;
        uv[v as usize] = DVec2::new(a.cos(), a.sin());
        fixed[v as usize] = true;
        s += lens[i];
    }
    let ring = rings(chart);
    let inner: Vec<u32> = (0..n as u32).filter(|&v| !fixed[v as usize]).collect();
    embed_inner(&ring, &inner, &mut uv, 1e-10);
    let area3: f64 =
        chart.tris.iter().map(|t| 0.5 * (pos(t[1]) - pos(t[0])).cross(pos(t[2]) - pos(t[0])).length()).sum();
    let area2: f64 = chart.tris.iter().map(|t| signed_area(&uv, t)).sum();
    let k = (area3 / area2.max(1e-300)).sqrt();
    uv.iter().map(|p| *p * k).collect()
}

fn signed_area(uv: &[DVec2], t: &[u32; 3]) -> f64 {
    let (a, b, c) = (uv[t[0] as usize], uv[t[1] as usize], uv[t[2] as usize]);
    0.5 * (b - a).perp_dot(c - a)
}

/// ARAP from `uv` (fold-free): `steps` local/global steps with the cotangent weights (clamped
/// above zero, so the system stays positive-definite on the obtuse triangles), then the
/// folds they left untangled, then [`GUARDED_STEPS`] steps that never fold. The result has
/// no fold.
fn arap(chart: &Chart, positions: &[Vec3], uv: &mut Vec<DVec2>, steps: usize) -> Arap {
    let n = chart.verts.len();
    let pos = |v: u32| positions[chart.verts[v as usize] as usize].as_dvec3();
    // Each triangle's own flat shape (corner 0 at the origin, edge 0→1 along x) and its
    // half-edges' weights: w[k] for the edge from corner k to k+1, half the cotangent of the
    // angle opposite.
    let mut flat = Vec::with_capacity(chart.tris.len());
    let mut weight = Vec::with_capacity(chart.tris.len());
    for t in &chart.tris {
        let (p0, p1, p2) = (pos(t[0]), pos(t[1]), pos(t[2]));
        let e1 = p1 - p0;
        let l1 = e1.length().max(1e-300);
        let x = e1 / l1;
        let e2 = p2 - p0;
        let q2 = DVec2::new(e2.dot(x), (e2 - x * e2.dot(x)).length());
        let q = [DVec2::ZERO, DVec2::new(l1, 0.0), q2];
        let mut w = [0.0; 3];
        for k in 0..3 {
            let o = q[(k + 2) % 3];
            let (a, b) = (q[k] - o, q[(k + 1) % 3] - o);
            let cot = a.dot(b) / a.perp_dot(b).abs().max(1e-300);
            w[k] = 0.5 * cot.clamp(1e-3, 1e3);
        }
        flat.push(q);
        weight.push(w);
    }
    // The global step's matrix (the weighted Laplacian), vertex 0 pinned where it is.
    let mut rows: Vec<HashMap<u32, f64>> = vec![HashMap::new(); n];
    let mut diag = vec![0.0; n];
    for (t, w) in chart.tris.iter().zip(&weight) {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            diag[a] += w[k];
            diag[b] += w[k];
            *rows[a].entry(b as u32).or_default() -= w[k];
            *rows[b].entry(a as u32).or_default() -= w[k];
        }
    }
    let pin = 0usize;
    // The pinned vertex's column moves to the right-hand side: its weight to each vertex.
    let pinned_weight: Vec<f64> = rows.iter().map(|r| -r.get(&(pin as u32)).copied().unwrap_or(0.0)).collect();
    diag[pin] = 1.0;
    rows[pin].clear();
    let rows: Vec<Vec<(u32, f64)>> = rows
        .into_iter()
        .map(|r| {
            let mut r: Vec<(u32, f64)> = r.into_iter().filter(|&(j, _)| j as usize != pin).collect();
            r.sort_by_key(|e| e.0);
            r
        })
        .collect();
    let a = Sparse { diag, rows };
    // One local/global step from `uv`.
    let step = |uv: &[DVec2]| -> Vec<DVec2> {
        // Local: each triangle's rotation nearest to its UV shape.
        let rot: Vec<(f64, f64)> = chart
            .tris
            .iter()
            .zip(&flat)
            .zip(&weight)
            .map(|((t, q), w)| {
                let (mut a, mut b, mut c, mut d) = (0.0, 0.0, 0.0, 0.0);
                for k in 0..3 {
                    let du = uv[t[k] as usize] - uv[t[(k + 1) % 3] as usize];
                    let dx = q[k] - q[(k + 1) % 3];
                    a += w[k] * du.x * dx.x;
                    b += w[k] * du.x * dx.y;
                    c += w[k] * du.y * dx.x;
                    d += w[k] * du.y * dx.y;
                }
                (c - b).atan2(a + d).sin_cos()
            })
            .collect();
        // Global: the UVs that best take each triangle's rotated shape.
        let mut rhs = vec![DVec2::ZERO; n];
        for ((t, q), (w, &(s, c))) in chart.tris.iter().zip(&flat).zip(weight.iter().zip(&rot)) {
            for k in 0..3 {
                let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
                let dx = q[k] - q[(k + 1) % 3];
                let r = DVec2::new(c * dx.x - s * dx.y, s * dx.x + c * dx.y) * w[k];
                rhs[i] += r;
                rhs[j] -= r;
            }
        }
        let mut next = uv.to_vec();
        for axis in 0..2 {
            let mut b: Vec<f64> = (0..n).map(|i| rhs[i][axis] + pinned_weight[i] * uv[pin][axis]).collect();
            b[pin] = uv[pin][axis];
            let mut x: Vec<f64> = uv.iter().map(|p| p[axis]).collect();
            solve(&a, &b, &mut x, 1e-7, 2000);
            for i in 0..n {
                next[i][axis] = x[i];
            }
        }
        next
    };
    let fold_free =
        |uv: &[DVec2]| uv.iter().all(|p| p.is_finite()) && chart.tris.iter().all(|t| signed_area(uv, t) > 0.0);
    // Free steps: they may fold a few triangles on the way (the first ones from Tutte's
    // crowded start often do, and where the surface is far from developable they stay).
    let mut current = uv.clone();
    let mut last_good = uv.clone();
    for _ in 0..steps {
        let next = step(&current);
        if next.iter().any(|p| !p.is_finite()) {
            break;
        }
        current = next;
        if fold_free(&current) {
            last_good.clone_from(&current);
        }
    }
    let mut outcome = Arap::Converged;
    if !fold_free(&current) {
        outcome = if untangle(chart, &mut current) && fold_free(&current) {
            Arap::Untangled
        } else {
            current = last_good;
            Arap::Stopped
        };
    }
    // Guarded steps: each goes as far toward ARAP's next UVs as it can without folding
    // (halving down to 1/64 of the step), which spreads out what the untangling crowded.
    for _ in 0..GUARDED_STEPS {
        let next = step(&current);
        let mut t = 1.0;
        let moved = loop {
            let trial: Vec<DVec2> = current.iter().zip(&next).map(|(a, b)| a.lerp(*b, t)).collect();
            if fold_free(&trial) {
                break Some(trial);
            }
            t *= 0.5;
            if t < 1.0 / 64.0 {
                break None;
            }
        };
        match moved {
            Some(m) => current = m,
            None => break,
        }
    }
    *uv = current;
    outcome
}

/// Guarded ARAP steps after the free ones.
const GUARDED_STEPS: usize = 8;

/// How a chart's ARAP ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Arap {
    /// Its free steps ended without a fold.
    Converged,
    /// They folded a few triangles, which were untangled.
    Untangled,
    /// They folded triangles that could not be untangled: the chart is its last fold-free step.
    Stopped,
}

/// Unfolds the few triangles ARAP folds (where the surface is far from developable: a
/// nostril's pit, the ear's bowl): the patch within `k` rings of the folds, but for the
/// chart's boundary, is solved again as a Tutte embedding inside the patch's rim where it
/// stands (each inner vertex at the mean of its neighbours), for k = 2, 4, … 32 until no
/// fold is left; the larger the patch, the rounder its rim and the surer the embedding.
/// True when no fold is left.
fn untangle(chart: &Chart, uv: &mut [DVec2]) -> bool {
    let n = chart.verts.len();
    let ring = rings(chart);
    let (loops, _) = boundary(chart);
    let mut on_boundary = vec![false; n];
    for &v in loops.iter().flatten() {
        on_boundary[v as usize] = true;
    }
    for k in [2u32, 4, 8, 16, 32] {
        let folded: Vec<&[u32; 3]> = chart.tris.iter().filter(|t| signed_area(uv, t) <= 0.0).collect();
        if folded.is_empty() {
            return true;
        }
        // Rings from the folds, breadth first.
        let mut dist = vec![u32::MAX; n];
        let mut queue: std::collections::VecDeque<u32> = folded.iter().flat_map(|t| t.to_vec()).collect();
        for &v in &queue {
            dist[v as usize] = 0;
        }
        while let Some(v) = queue.pop_front() {
            if dist[v as usize] >= k {
                continue;
            }
            for &w in &ring[v as usize] {
                if dist[w as usize] == u32::MAX {
                    dist[w as usize] = dist[v as usize] + 1;
                    queue.push_back(w);
                }
            }
        }
        let inner: Vec<u32> = (0..n as u32).filter(|&v| dist[v as usize] < k && !on_boundary[v as usize]).collect();
        embed_inner(&ring, &inner, uv, 1e-12);
    }
    chart.tris.iter().all(|t| signed_area(uv, t) > 0.0)
}

/// Flattens each region of the mesh into one chart (a region in several pieces gives a chart
/// per piece; one with holes is cut open along the shortest paths between them). `positions`
/// and `indices` are the mesh's, `regions` one label per triangle; `arap_steps` ARAP steps
/// follow Tutte's start. An error names what could not be flattened (a region with a handle).
pub fn flatten_regions(
    positions: &[Vec3],
    indices: &[u32],
    regions: &[u32],
    arap_steps: usize,
) -> Result<Flattened, String> {
    let nt = indices.len() / 3;
    if regions.len() != nt {
        return Err(format!("{} region labels for {nt} triangles", regions.len()));
    }
    let mut edges: HashMap<Edge, Vec<u32>> = HashMap::new();
    for f in 0..nt {
        for k in 0..3 {
            edges.entry(edge(indices[3 * f + k], indices[3 * f + (k + 1) % 3])).or_default().push(f as u32);
        }
    }
    let mut cut: std::collections::HashSet<Edge> = edges
        .iter()
        .filter(|(_, fs)| fs.len() != 2 || regions[fs[0] as usize] != regions[fs[1] as usize])
        .map(|(&e, _)| e)
        .collect();
    let base_cut = cut.len();
    // Cut until every chart is a disc (a region with holes needs one pass, each hole joined
    // to the first loop).
    let (charts, tri_chart) = loop {
        let (charts, tri_chart) = split(indices, &edges, &cut);
        let mut more = vec![];
        for (c, chart) in charts.iter().enumerate() {
            let (loops, chi) = boundary(chart);
            let genus2 = 2 - chi - loops.len() as i64;
            if loops.is_empty() || genus2 != 0 {
                let f = tri_chart.iter().position(|&x| x == c as u32).unwrap_or(0);
                return Err(format!(
                    "region {} (a piece of {} triangles) is not a disc with holes: {} boundary loops, Euler characteristic {chi}",
                    regions[f],
                    chart.tris.len(),
                    loops.len()
                ));
            }
            if loops.len() > 1 {
                more.extend(cuts_to_one_loop(chart, &loops, positions));
            }
        }
        if more.is_empty() {
            break (charts, tri_chart);
        }
        let before = cut.len();
        cut.extend(more);
        if cut.len() == before {
            return Err("the cut that opens a region into a disc added no edge".into());
        }
    };
    // Flatten each chart, on two threads.
    let flat: Vec<(Vec<DVec2>, Arap)> = crate::scene::par_map(charts.len(), |c| {
        let chart = &charts[c];
        let (loops, _) = boundary(chart);
        let mut uv = tutte(chart, &loops[0], positions);
        let outcome = arap(chart, positions, &mut uv, arap_steps);
        (uv, outcome)
    });
    let mut out = Flattened {
        xref: vec![],
        uv: vec![],
        indices: vec![0; indices.len()],
        charts: charts.len() as u32,
        cuts: (cut.len() - base_cut) as u32,
        untangled: flat.iter().filter(|f| f.1 == Arap::Untangled).count() as u32,
        stopped: flat.iter().filter(|f| f.1 == Arap::Stopped).count() as u32,
    };
    let mut first = vec![0u32; charts.len()];
    for (c, (chart, (uv, _))) in charts.iter().zip(&flat).enumerate() {
        first[c] = out.xref.len() as u32;
        let lo = uv.iter().fold(DVec2::splat(f64::INFINITY), |a, p| a.min(*p));
        for (v, p) in chart.verts.iter().zip(uv) {
            out.xref.push(*v);
            let q = *p - lo;
            out.uv.push([q.x as f32, q.y as f32]);
        }
    }
    let mut next_in_chart = vec![0usize; charts.len()];
    for f in 0..nt {
        let c = tri_chart[f] as usize;
        let t = charts[c].tris[next_in_chart[c]];
        next_in_chart[c] += 1;
        for k in 0..3 {
            out.indices[3 * f + k] = first[c] + t[k];
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid of `n`² quads over a bent sheet (a quarter cylinder), optionally with a hole.
    fn sheet(n: u32, hole: bool) -> (Vec<Vec3>, Vec<u32>) {
        let mut p = vec![];
        for j in 0..=n {
            for i in 0..=n {
                let a = i as f32 / n as f32 * std::f32::consts::FRAC_PI_2;
                p.push(Vec3::new(a.cos(), a.sin(), j as f32 / n as f32 * 1.5));
            }
        }
        let mut idx = vec![];
        for j in 0..n {
            for i in 0..n {
                let mid = n / 2;
                if hole && (mid - 1..=mid).contains(&i) && (mid - 1..=mid).contains(&j) {
                    continue;
                }
                let v = j * (n + 1) + i;
                idx.extend([v, v + 1, v + n + 2, v, v + n + 2, v + n + 1]);
            }
        }
        (p, idx)
    }

    fn uv_area(f: &Flattened) -> f64 {
        f.indices
            .chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| DVec2::from(f.uv[t[k] as usize].map(f64::from)));
                0.5 * (b - a).perp_dot(c - a)
            })
            .sum()
    }

    /// A developable sheet comes out an isometry: every triangle keeps its area (within
    /// 1 %), none folds; its area is the surface's.
    #[test]
    fn a_developable_sheet_flattens_to_an_isometry() {
        let (p, idx) = sheet(16, false);
        let f = flatten_regions(&p, &idx, &vec![0; idx.len() / 3], 30).unwrap();
        assert_eq!((f.charts, f.cuts), (1, 0));
        let mut worst = 0.0f64;
        for t in idx.chunks_exact(3).zip(f.indices.chunks_exact(3)) {
            let a3 = 0.5
                * (p[t.0[1] as usize] - p[t.0[0] as usize]).cross(p[t.0[2] as usize] - p[t.0[0] as usize]).length()
                    as f64;
            let [a, b, c] = [0, 1, 2].map(|k| DVec2::from(f.uv[t.1[k] as usize].map(f64::from)));
            let a2 = 0.5 * (b - a).perp_dot(c - a);
            assert!(a2 > 0.0, "a folded triangle");
            worst = worst.max((a2 / a3 - 1.0).abs());
        }
        println!("worst area ratio off 1: {worst:.4}; {} untangled, {} stopped", f.untangled, f.stopped);
        assert!(worst < 0.01, "area off by {worst}");
        let surface = std::f64::consts::FRAC_PI_2 * 1.5;
        assert!((uv_area(&f) / surface - 1.0).abs() < 0.02);
    }

    /// A sheet with a hole is cut open into one disc; two regions make two charts, and the
    /// seam between them splits its vertices.
    #[test]
    fn holes_are_cut_open_and_regions_kept_apart() {
        let (p, idx) = sheet(12, true);
        let f = flatten_regions(&p, &idx, &vec![0; idx.len() / 3], 10).unwrap();
        assert_eq!(f.charts, 1);
        assert!(f.cuts > 0, "the hole was not joined to the outer boundary");
        let (p, idx) = sheet(12, false);
        let regions: Vec<u32> = idx.chunks_exact(3).map(|t| (p[t[0] as usize].z > 0.75) as u32).collect();
        let f = flatten_regions(&p, &idx, &regions, 10).unwrap();
        assert_eq!((f.charts, f.cuts), (2, 0));
        assert_eq!(f.xref.len(), p.len() + 13, "the 13 vertices on the seam are split");
    }

    /// A sheet with a pit three times as deep as it is wide (far from developable; ARAP folds
    /// its bottom, measured: one chart untangled) still comes out without a fold, and not by
    /// giving up at Tutte's start: from the 5th to the 95th percentile its texels stay within
    /// 4× of each other (measured 0.71–1.21).
    #[test]
    fn a_deep_pit_flattens_without_a_fold() {
        let n = 24u32;
        let mut p = vec![];
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (i as f32 / n as f32 - 0.5, j as f32 / n as f32 - 0.5);
                p.push(Vec3::new(x, y, -0.8 * (-(x * x + y * y) / 0.008).exp()));
            }
        }
        let mut idx = vec![];
        for j in 0..n {
            for i in 0..n {
                let v = j * (n + 1) + i;
                idx.extend([v, v + 1, v + n + 2, v, v + n + 2, v + n + 1]);
            }
        }
        let f = flatten_regions(&p, &idx, &vec![0; idx.len() / 3], 16).unwrap();
        let mut ratios: Vec<f64> = idx
            .chunks_exact(3)
            .zip(f.indices.chunks_exact(3))
            .map(|(t3, t2)| {
                let a3 =
                    0.5 * (p[t3[1] as usize] - p[t3[0] as usize]).cross(p[t3[2] as usize] - p[t3[0] as usize]).length();
                let [a, b, c] = [0, 1, 2].map(|k| DVec2::from(f.uv[t2[k] as usize].map(f64::from)));
                0.5 * (b - a).perp_dot(c - a) / a3 as f64
            })
            .collect();
        ratios.sort_by(|a, b| a.total_cmp(b));
        let (lo, hi) = (ratios[ratios.len() / 20], ratios[ratios.len() * 19 / 20]);
        println!(
            "untangled {}, stopped {}; area ratio min {:.3}, p5 {lo:.3}, p95 {hi:.3}",
            f.untangled, f.stopped, ratios[0]
        );
        assert!(ratios[0] > 0.0, "a folded triangle");
        assert_eq!(f.stopped, 0, "ARAP stopped at a fold it could not untangle");
        assert!(hi / lo < 4.0, "texels from {lo:.2} to {hi:.2}");
    }

    /// A closed surface is not a disc and is refused, with the region named.
    #[test]
    fn a_closed_region_is_refused() {
        // A tetrahedron.
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let idx = vec![0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3];
        let e = flatten_regions(&p, &idx, &[7; 4], 5).unwrap_err();
        assert!(e.contains("region 7"), "{e}");
    }
}
