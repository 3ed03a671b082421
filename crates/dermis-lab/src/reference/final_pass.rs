//! Reference shading of the final pass (`glsl/final.frag`) in f64, at one surface point.

use glam::DVec3;

use super::irradiance::light_at;
use dermis::scene::{Light, LightMapFilter};

/// Everything the final pass reads at one pixel.
pub struct ShadeInput<'a> {
    /// Surface position.
    pub pos: DVec3,
    /// Geometric normal (unit).
    pub normal: DVec3,
    /// Tangent (unit, ⟂ normal) and handedness.
    pub tangent: DVec3,
    /// Handedness sign.
    pub handedness: f64,
    /// Eye position.
    pub eye: DVec3,
    /// Blurred light-map sample (rgba, premultiplied by coverage).
    pub light: [f64; 4],
    /// Linear albedo.
    pub albedo: DVec3,
    /// Tangent-space normal (decoded, −1..1).
    pub tangent_normal: DVec3,
    /// Specular intensity.
    pub ks: f64,
    /// Exponent map value 0..1.
    pub exponent_t: f64,
    /// Lights; `key` is the shadowing one.
    pub lights: &'a [Light],
    /// Index of the key light.
    pub key: Option<usize>,
    /// Exact visibility per light (rgb), replacing the key light's dimming by the blurred
    /// light's luminance: the ground truth's specular (`truth`). None: the GPU path's rule.
    pub visibility: Option<&'a [DVec3]>,
    /// Exposure, specular scale, rim scale, F0.
    pub params: [f64; 4],
    /// Exponent range.
    pub exponent_range: [f64; 2],
    /// Specular on.
    pub specular: bool,
    /// Rim on.
    pub rim: bool,
    /// The surface's openness (the geometry map's green, or the exact
    /// [`dermis::scene::bake::geometry::openness_at`]): weighs the rim light by [`rim_weight`].
    pub openness: f64,
}

/// The rim light's weight over the openness: smoothstep between the two ends of
/// [`dermis::shader_constants::RIM_OPENNESS`] (`rim_openness` in `glsl/geometry.glsl`).
pub fn rim_weight(openness: f64) -> f64 {
    let (lo, hi) = dermis::shader_constants::RIM_OPENNESS;
    let t = ((openness - lo as f64) / (hi as f64 - lo as f64)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

fn fresnel(f0: f64, c: f64) -> f64 {
    let m = (1.0 - c).clamp(0.0, 1.0);
    f0 + (1.0 - f0) * m.powi(5)
}

fn luminance(c: DVec3) -> f64 {
    c.dot(DVec3::new(0.2126, 0.7152, 0.0722))
}

/// Narkowicz's ACES fit.
pub fn aces(x: f64) -> f64 {
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// The blurred light map as the final pass reads it at `(u, v)` (v from the top row), RGBA
/// premultiplied by coverage, for [`ShadeInput::light`]: the sample through `filter` (the
/// bilinear or the cubic B-spline, [`super::blur::bspline`]); where its
/// coverage is under [`dermis::shader_constants::LIGHT_FOOTPRINT_MIN_COVERAGE`] (a tooth of
/// a chart thinner than a texel, whose texel centres no triangle covers), that sample plus
/// four taps one texel off diagonally, so the footprint spans 4×4 texels; returned as the
/// un-premultiplied irradiance with full coverage.
pub fn light_footprint(lm: &[f64], w: u32, h: u32, u: f64, v: f64, filter: LightMapFilter) -> [f64; 4] {
    let mut s = [0.0; 4];
    match filter {
        LightMapFilter::Bilinear => super::blur::bilinear(lm, w, h, 4, u, v, &mut s),
        LightMapFilter::Bicubic => super::blur::bspline(lm, w, h, 4, u, v, &mut s),
    }
    if 1.0 - s[3] >= dermis::shader_constants::LIGHT_FOOTPRINT_MIN_COVERAGE as f64 {
        return s;
    }
    let (dx, dy) = (1.0 / w as f64, 1.0 / h as f64);
    let mut t = [0.0; 4];
    for (ox, oy) in [(-dx, -dy), (dx, -dy), (-dx, dy), (dx, dy)] {
        super::blur::bilinear(lm, w, h, 4, u + ox, v + oy, &mut t);
        for c in 0..4 {
            s[c] += t[c];
        }
    }
    let cov = (5.0 - s[3]).max(1e-3);
    [s[0] / cov, s[1] / cov, s[2] / cov, 0.0]
}

/// The final colour before tone mapping.
pub fn shade(s: &ShadeInput<'_>) -> DVec3 {
    let ng = s.normal;
    let v = (s.eye - s.pos).normalize_or(ng);
    let e = DVec3::new(s.light[0], s.light[1], s.light[2]) / (1.0 - s.light[3]).max(1e-3);
    let mut color = s.albedo * e;
    let mut spec = DVec3::ZERO;
    if s.specular || s.rim {
        let b = ng.cross(s.tangent) * s.handedness;
        let n = (s.tangent * s.tangent_normal.x + b * s.tangent_normal.y + ng * s.tangent_normal.z).normalize_or(ng);
        let expo = s.exponent_range[0] + (s.exponent_range[1] - s.exponent_range[0]) * s.exponent_t;
        let ndv = n.dot(v).max(0.0);
        let rim_open = rim_weight(s.openness);
        let mut e_open = DVec3::ZERO;
        for l in s.lights {
            let (ll, att) = light_at(l, s.pos);
            e_open += l.radiance.as_dvec3() * ng.dot(ll).max(0.0) * att;
        }
        let dim = (luminance(e) / luminance(e_open).max(1e-6)).clamp(0.0, 1.0);
        for (i, l) in s.lights.iter().enumerate() {
            let (ll, att) = light_at(l, s.pos);
            let rad = l.radiance.as_dvec3() * att;
            if s.specular {
                let ndl = n.dot(ll).max(0.0);
                let h = (ll + v).normalize_or(n);
                let ndh = n.dot(h).max(0.0);
                let d = (expo + 8.0) / (8.0 * std::f64::consts::PI) * ndh.max(1e-6).powf(expo.max(1e-3));
                let f = fresnel(s.params[3], h.dot(v).max(0.0));
                let shadow = match s.visibility {
                    Some(v) => v[i],
                    None => DVec3::splat(if Some(i) == s.key { dim } else { 1.0 }),
                };
                spec += rad * shadow * (s.ks * s.params[1] * d * f * ndl);
            }
            if s.rim {
                let back = (-ll).dot(v).max(0.0);
                color += rad * s.albedo * (s.params[2] * back * fresnel(0.0, ndv) * rim_open);
            }
        }
    }
    color + spec
}

/// Tone map and encode as the final pass does: 0..1 per channel.
pub fn encode(c: DVec3, exposure: f64) -> [f64; 3] {
    [c.x, c.y, c.z].map(|x| dermis::color::srgb_encode(aces(x * exposure)))
}
