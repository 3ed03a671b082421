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

/// The error function, Abramowitz & Stegun 7.1.26 (absolute error below 1.5e-7).
pub fn erf(x: f64) -> f64 {
    let s = x.signum();
    let x = x.abs();
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let y = 1.0
        - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t + 0.254_829_592)
            * t
            * (-x * x).exp();
    s * y
}

/// The profile's marginal along a line, K(x) = ∫ R(x, y) dy = Σ wᵢ g₁(vᵢ, x) per channel
/// (g₁ the normalised 1-D Gaussian), mm⁻¹: the 1-D kernel whose convolution of a step edge
/// is the 2-D profile's, Σ wᵢ Φ(x/σᵢ).
pub fn marginal(x_mm: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (v, w) in DEON_GAUSSIANS {
        let g = (-x_mm * x_mm / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v).sqrt();
        for c in 0..3 {
            out[c] += w[c] * g;
        }
    }
    out
}

/// ∫ₐᵇ K(x) dx per channel ([`marginal`]); `b` may be infinite.
pub fn marginal_interval(a_mm: f64, b_mm: f64) -> [f64; 3] {
    let cdf = |x: f64, v: f64| if x.is_infinite() { x.signum() } else { erf(x / (2.0 * v).sqrt()) };
    let mut out = [0.0; 3];
    for (v, w) in DEON_GAUSSIANS {
        let m = 0.5 * (cdf(b_mm, v) - cdf(a_mm, v));
        for c in 0..3 {
            out[c] += w[c] * m;
        }
    }
    out
}
