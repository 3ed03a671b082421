//! The skin diffusion profile: d'Eon & Luebke's sum of six Gaussians (GPU Gems 3,
//! ch. 14, Table 14-1), r in millimetres. `glsl/profile.glsl` gets the same numbers from
//! `build.rs`; used by the
//! GPU path (tap tables, the sum-of-Gaussians peer, culling reach) and the references.

pub use crate::shader_constants::DEON_GAUSSIANS;

/// Normalized 2-D Gaussian of variance `v` at radius `r`: exp(−r²/2v) / (2πv).
pub fn gaussian(v: f64, r: f64) -> f64 {
    (-r * r / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v)
}

/// R(r) per channel, mm⁻².
pub fn profile(r_mm: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (v, w) in DEON_GAUSSIANS {
        let g = gaussian(v, r_mm);
        for c in 0..3 {
            out[c] += w[c] * g;
        }
    }
    out
}

/// Transmittance through a slab `d_mm` thick (Jimenez et al. 2010 with d'Eon's fit):
/// T(d) = Σ wᵢ exp(−d²/2vᵢ), which is 1 at d = 0 and falls fastest in blue.
pub fn transmittance(d_mm: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (v, w) in DEON_GAUSSIANS {
        let e = (-d_mm * d_mm / (2.0 * v)).exp();
        for c in 0..3 {
            out[c] += w[c] * e;
        }
    }
    out
}

/// The profile's reach: 4 standard deviations of its widest Gaussian (0.03 % of its mass
/// lies beyond), in mm at k = 1.
pub fn reach_mm() -> f64 {
    4.0 * DEON_GAUSSIANS.iter().map(|g| g.0).fold(0.0f64, f64::max).sqrt()
}
