//! Reference texture-space irradiance: the lighting pass's sum over lights of
//! N·L × attenuation × shadow, evaluated in f64 at every covered texel centre.

use glam::DVec3;

use dermis::scene::uv::raster::for_each_texel;
use dermis::scene::{Light, LightKind, Mesh};

/// One texel of a reference light map.
#[derive(Clone, Copy, Debug, Default)]
pub struct RefTexel {
    /// Irradiance.
    pub rgb: [f64; 3],
    /// Covered by a triangle.
    pub covered: bool,
    /// Distance from the nearest triangle edge, texels (0 when uncovered).
    pub edge_distance: f64,
    /// Interpolated position.
    pub pos: [f64; 3],
}

/// Direction to the light and attenuation at `p`, as `light_at` in `common.glsl`.
pub fn light_at(l: &Light, p: DVec3) -> (DVec3, f64) {
    match l.kind {
        LightKind::Directional { to_light } => (to_light.as_dvec3().normalize(), 1.0),
        LightKind::Spot { position, axis, cos_outer, cos_inner } => {
            let d = position.as_dvec3() - p;
            let ll = if d.length_squared() > 1e-30 { d.normalize() } else { DVec3::Y };
            let cos_a = (-ll).dot(axis.as_dvec3().normalize());
            let (e0, e1) = (cos_outer as f64, (cos_inner as f64).max(cos_outer as f64 + 1e-4));
            let t = ((cos_a - e0) / (e1 - e0)).clamp(0.0, 1.0);
            (ll, t * t * (3.0 - 2.0 * t))
        }
    }
}

/// The reference light map of `mesh` under `lights`, `size`² texels. `shadow(i, p, n)`
/// gives light `i`'s visibility at `p` with normal `n` (1 = lit).
pub fn light_map(
    mesh: &Mesh,
    lights: &[Light],
    size: u32,
    shadow: &dyn Fn(usize, DVec3, DVec3) -> f64,
) -> Vec<RefTexel> {
    let mut out = vec![RefTexel::default(); (size * size) as usize];
    for_each_texel(mesh, size, size, |h| {
        let t = &mesh.indices[h.tri * 3..h.tri * 3 + 3];
        let mut p = DVec3::ZERO;
        let mut n = DVec3::ZERO;
        for k in 0..3 {
            let v = &mesh.vertices[t[k] as usize];
            p += DVec3::from(v.pos.map(|c| c as f64)) * h.bary[k];
            n += DVec3::from(v.normal.map(|c| c as f64)) * h.bary[k];
        }
        let n = if n.length_squared() > 1e-30 { n.normalize() } else { DVec3::Z };
        let mut e = DVec3::ZERO;
        for (i, l) in lights.iter().enumerate() {
            let (ll, atten) = light_at(l, p);
            let ndl = n.dot(ll).max(0.0);
            let vis = if ndl > 0.0 { shadow(i, p, n) } else { 1.0 };
            e += l.radiance.as_dvec3() * (ndl * atten * vis);
        }
        out[(h.y * size + h.x) as usize] =
            RefTexel { rgb: e.into(), covered: true, edge_distance: h.edge_distance, pos: p.into() };
    });
    out
}
