//! The skin diffusion profile: d'Eon & Luebke's sum of six Gaussians (GPU Gems 3,
//! ch. 14, Table 14-1), r in millimetres. Mirrored by `glsl/profile.glsl`.

/// (variance in mm², weights red, green, blue).
pub const DEON_GAUSSIANS: [(f64, [f64; 3]); 6] = [
    (0.0064, [0.233, 0.455, 0.649]),
    (0.0484, [0.100, 0.336, 0.344]),
    (0.187, [0.118, 0.198, 0.0]),
    (0.567, [0.113, 0.007, 0.007]),
    (1.99, [0.358, 0.004, 0.0]),
    (7.41, [0.078, 0.0, 0.0]),
];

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
