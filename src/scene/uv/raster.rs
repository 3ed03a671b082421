//! Exact barycentric rasterization in UV space, in f64 (OBJ v-up UVs, image rows top first).
//! A texel is covered when its centre lies inside a triangle (top-left rule not modelled:
//! texels exactly on an edge may differ from the GPU; tests allow for that).

use crate::scene::Mesh;

/// One covered texel.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Texel column.
    pub x: u32,
    /// Texel row (0 = top = v near 1).
    pub y: u32,
    /// Triangle index.
    pub tri: usize,
    /// Barycentric weights of the triangle's three vertices.
    pub bary: [f64; 3],
    /// Distance (in texels) of the centre from the triangle's nearest edge.
    pub edge_distance: f64,
}

/// Which of a vertex's two UV sets a map is laid out in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UvSet {
    /// `Vertex::uv`: the material's textures (albedo, normal, specular, exponent).
    Texture,
    /// `Vertex::light_uv`: the light map and what the blur reads beside it (the kernel-size
    /// map).
    Light,
}

impl UvSet {
    /// The vertex's coordinates in this set.
    pub fn of(self, v: &crate::scene::Vertex) -> [f32; 2] {
        match self {
            UvSet::Texture => v.uv,
            UvSet::Light => v.light_uv,
        }
    }
}

/// Calls `f` for every texel centre of the light map inside a triangle of `mesh`, triangle
/// by triangle ([`for_each_texel_in`] with [`UvSet::Light`]).
pub fn for_each_texel(mesh: &Mesh, width: u32, height: u32, f: impl FnMut(Hit)) {
    for_each_texel_in(mesh, UvSet::Light, width, height, f)
}

/// Calls `f` for every texel centre inside a triangle of `mesh` laid out in `set`.
pub fn for_each_texel_in(mesh: &Mesh, set: UvSet, width: u32, height: u32, mut f: impl FnMut(Hit)) {
    let (w, h) = (width as f64, height as f64);
    for (ti, t) in mesh.indices.chunks_exact(3).enumerate() {
        let p: Vec<[f64; 2]> = t
            .iter()
            .map(|&i| {
                let uv = set.of(&mesh.vertices[i as usize]);
                [uv[0] as f64 * w, (1.0 - uv[1] as f64) * h]
            })
            .collect();
        let area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        if area.abs() < 1e-12 {
            continue;
        }
        let minx = p.iter().map(|q| q[0]).fold(f64::MAX, f64::min).floor().max(0.0) as i64;
        let maxx = p.iter().map(|q| q[0]).fold(f64::MIN, f64::max).ceil().min(w - 1.0) as i64;
        let miny = p.iter().map(|q| q[1]).fold(f64::MAX, f64::min).floor().max(0.0) as i64;
        let maxy = p.iter().map(|q| q[1]).fold(f64::MIN, f64::max).ceil().min(h - 1.0) as i64;
        let edge_len: Vec<f64> = (0..3)
            .map(|k| {
                let (a, b) = (p[(k + 1) % 3], p[(k + 2) % 3]);
                ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
            })
            .collect();
        for y in miny..=maxy {
            for x in minx..=maxx {
                let c = [x as f64 + 0.5, y as f64 + 0.5];
                let mut b = [0.0; 3];
                for k in 0..3 {
                    let (a, bb) = (p[(k + 1) % 3], p[(k + 2) % 3]);
                    b[k] = ((bb[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (bb[1] - a[1])) / area;
                }
                if b.iter().all(|v| *v >= 0.0) {
                    // Distance to edge k = bary_k * 2*area / |edge k|.
                    let d = (0..3).map(|k| b[k] * area.abs() / edge_len[k].max(1e-30)).fold(f64::MAX, f64::min);
                    f(Hit { x: x as u32, y: y as u32, tri: ti, bary: b, edge_distance: d });
                }
            }
        }
    }
}
