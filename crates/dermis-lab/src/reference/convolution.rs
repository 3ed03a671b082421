//! Reference subsurface scattering: a float64 convolution of a light map with d'Eon's
//! six-Gaussian profile, per colour channel — the ground truth the blur is measured against.
//!
//! - Distances are in millimetres through the same UV stretch the GPU path uses (mesh
//!   units per texel × mm per unit, taken at the output texel, isotropically).
//! - The kernel-size map scales the profile's radius: k = 1 is d'Eon's profile itself,
//!   k = 0.5 the same shape at half the radius (R_k(r) = R(r / k) / k²).
//! - Only covered texels contribute, and each output is normalised by the weight it
//!   gathered: the blur neither gains nor loses energy, as the coverage-weighted GPU blur.
//! - Quadrature: a texel is a uniformly lit square; each Gaussian is integrated exactly
//!   over each source square (separable erf). `sub` splits every square into `sub`×`sub`
//!   cells integrated the same way, so halving the step must not change the result:
//!   tests/accuracy.rs shows it does not (< 0.1 %), i.e. the quadrature is converged.

use super::blur::bilinear;
use dermis::kernel::profile::DEON_GAUSSIANS;

/// The error function (shared with the kernel, which builds its interval weights with it).
pub use dermis::kernel::profile::erf;

/// Integral over [a, b] of a 1-D Gaussian of variance `v`.
fn gauss_interval(v: f64, a: f64, b: f64) -> f64 {
    let k = 1.0 / (2.0 * v).sqrt();
    0.5 * (erf(b * k) - erf(a * k))
}

/// Inputs of the reference convolution.
pub struct ConvolutionInput<'a> {
    /// Light map RGBA (alpha 1 = outside the mesh; rgb premultiplied by coverage).
    pub light: &'a [f32],
    /// Its side.
    pub size: u32,
    /// Mesh units per texel (the GPU's stretch map).
    pub stretch: &'a [f32],
    /// Kernel-size map (R8 bytes, width, height), sampled bilinearly at texel centres.
    pub kernel: (&'a [u8], u32, u32),
    /// Millimetres per mesh unit.
    pub mm_per_unit: f64,
    /// Sub-texel subdivision of the quadrature (1: one cell per texel).
    pub sub: u32,
}

/// Convolves the covered texels listed in `texels` (indices; all covered texels when
/// empty); returns RGB per listed texel.
pub fn convolve(c: &ConvolutionInput<'_>, texels: &[usize]) -> Vec<[f64; 3]> {
    let n = c.size as usize;
    let light: Vec<f64> = c.light.iter().map(|v| *v as f64).collect();
    let kern: Vec<f64> = c.kernel.0.iter().map(|v| *v as f64 / 255.0).collect();
    let all: Vec<usize>;
    let list = if texels.is_empty() {
        all = (0..n * n).filter(|&i| c.light[i * 4 + 3] < 1.0).collect();
        &all
    } else {
        texels
    };
    let sub = c.sub.max(1) as usize;
    let mut out = Vec::with_capacity(list.len());
    let mut s = [0.0; 4];
    let mut kk = [0.0; 1];
    for &i in list {
        let (x, y) = (i % n, i / n);
        let mm_per_texel = c.stretch[i] as f64 * c.mm_per_unit;
        let (u, v) = ((x as f64 + 0.5) / n as f64, (y as f64 + 0.5) / n as f64);
        bilinear(&kern, c.kernel.1, c.kernel.2, 1, u, v, &mut kk);
        let k = kk[0];
        if mm_per_texel <= 0.0 || k <= 1e-6 {
            let t = &light[i * 4..i * 4 + 4];
            let cov = (1.0 - t[3]).max(1e-12);
            out.push([t[0] / cov, t[1] / cov, t[2] / cov]);
            continue;
        }
        // Scaled variances (mm²) and the reach in texels.
        let vars: Vec<f64> = DEON_GAUSSIANS.iter().map(|g| g.0 * k * k).collect();
        let reach = (dermis::kernel::profile::reach_mm() * k / mm_per_texel).ceil() as i64 + 1;
        let cell = mm_per_texel / sub as f64;
        let (mut num, mut den) = ([0.0f64; 3], [0.0f64; 3]);
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let (sx, sy) = (x as i64 + dx, y as i64 + dy);
                if sx < 0 || sy < 0 || sx >= n as i64 || sy >= n as i64 {
                    continue;
                }
                for j in 0..sub {
                    for q in 0..sub {
                        // Sub-cell centre, in texel units relative to the output texel.
                        let ox = dx as f64 - 0.5 + (q as f64 + 0.5) / sub as f64;
                        let oy = dy as f64 - 0.5 + (j as f64 + 0.5) / sub as f64;
                        let si = (sy as usize) * n + sx as usize;
                        s.copy_from_slice(&light[si * 4..si * 4 + 4]);
                        let cov = 1.0 - s[3];
                        if cov <= 1e-9 {
                            continue;
                        }
                        let (ax, ay) = (ox * mm_per_texel - cell * 0.5, oy * mm_per_texel - cell * 0.5);
                        for (g, v) in DEON_GAUSSIANS.iter().zip(&vars) {
                            let w = gauss_interval(*v, ax, ax + cell) * gauss_interval(*v, ay, ay + cell);
                            if w < 1e-14 {
                                continue;
                            }
                            for ch in 0..3 {
                                let wc = g.1[ch] * w;
                                num[ch] += wc * s[ch];
                                den[ch] += wc * cov;
                            }
                        }
                    }
                }
            }
        }
        out.push([0, 1, 2].map(|ch| if den[ch] > 0.0 { num[ch] / den[ch] } else { 0.0 }));
    }
    out
}
