//! Reference for the sum-of-Gaussians peer: `glsl/gauss.frag`, `gauss_accumulate.frag` and
//! `gauss_resolve.frag` in f64, on a light map read back from the GPU. Bilinear sampling with
//! clamp-to-edge, texel centres at half integers, as Vulkan samples; the same tap layout,
//! grid-variance bookkeeping, gutter search and normalisation as the shaders.

use super::blur::bilinear;
use super::convolution::erf;
use dermis::kernel::profile::DEON_GAUSSIANS;

/// Inputs of the peer.
pub struct SogInput<'a> {
    /// Light map RGBA (alpha 1 = outside the mesh; rgb premultiplied by coverage), `size`².
    pub light: &'a [f32],
    /// Its side.
    pub size: u32,
    /// Mesh units per texel (the GPU's stretch map; 0 outside the mesh).
    pub stretch: &'a [f32],
    /// Kernel-size map (R8 bytes, width, height).
    pub kernel: (&'a [u8], u32, u32),
    /// Millimetres per mesh unit.
    pub mm_per_unit: f64,
    /// Taps per 1-D pass (made odd as the pass does).
    pub taps: u32,
}

/// Variance on the integer grid of a Gaussian of `s` texels integrated over each texel.
pub fn box_variance(s: f64) -> f64 {
    if s >= 0.7 {
        return s * s + 1.0 / 12.0;
    }
    if s < 1e-4 {
        return 0.0;
    }
    let erfc = |x: f64| 1.0 - erf(x);
    let k = 1.0 / (s * std::f64::consts::SQRT_2);
    erfc(0.5 * k) + 3.0 * erfc(1.5 * k) + 5.0 * erfc(2.5 * k)
}

struct Maps<'a> {
    c: &'a SogInput<'a>,
    kern: Vec<f64>,
    max_radius: f64,
}

impl Maps<'_> {
    /// One 1-D pass of `gauss.frag` from variance `from` to `to` (mm², kernel size 1).
    fn pass(&self, src: &[f64], dir: (i64, i64), from: f64, to: f64) -> Vec<f64> {
        let c = self.c;
        let n = c.size as usize;
        let taps = (c.taps.max(1) | 1) as i64;
        let mut out = vec![0.0; n * n * 4];
        let mut s = [0.0; 4];
        let mut kk = [0.0; 1];
        let clampi = |v: i64| v.clamp(0, n as i64 - 1) as usize;
        for y in 0..n {
            for x in 0..n {
                let i = y * n + x;
                let centre = &src[i * 4..i * 4 + 4];
                // The texel whose stretch this pass uses (outside the mesh: the nearest covered
                // one among ±1, 2, 4, … along the pass).
                let (mut qx, mut qy, mut st) = (x, y, c.stretch[i] as f64);
                let mut d = 1i64;
                while st <= 0.0 && d as f64 <= self.max_radius {
                    for sgn in [-1i64, 1] {
                        let (rx, ry) = (clampi(x as i64 + sgn * d * dir.0), clampi(y as i64 + sgn * d * dir.1));
                        let t = c.stretch[ry * n + rx] as f64;
                        if st <= 0.0 && t > 0.0 {
                            (qx, qy, st) = (rx, ry, t);
                        }
                    }
                    d *= 2;
                }
                let (qu, qv) = ((qx as f64 + 0.5) / n as f64, (qy as f64 + 0.5) / n as f64);
                bilinear(&self.kern, c.kernel.1, c.kernel.2, 1, qu, qv, &mut kk);
                let per_mm = if st > 1e-30 { kk[0] / (st * c.mm_per_unit) } else { 0.0 };
                let sigma_from = (from.sqrt() * per_mm).min(self.max_radius / 3.0);
                let sigma_to = (to.sqrt() * per_mm).min(self.max_radius / 3.0);
                let delta = box_variance(sigma_to) - box_variance(sigma_from);
                let o = &mut out[i * 4..i * 4 + 4];
                if delta < 1e-6 || taps < 2 {
                    o.copy_from_slice(centre);
                    continue;
                }
                // Premultiplied colour and coverage, mixed linearly.
                let cov = |t: &[f64]| [t[0], t[1], t[2], 1.0 - t[3]];
                let cc = cov(centre);
                let sigma = 1.02 * delta.sqrt();
                let r: [f64; 4] = if 3.0 * sigma <= 1.0 {
                    let a = clampi(y as i64 - dir.1) * n + clampi(x as i64 - dir.0);
                    let b = clampi(y as i64 + dir.1) * n + clampi(x as i64 + dir.0);
                    let (ca, cb) = (cov(&src[a * 4..a * 4 + 4]), cov(&src[b * 4..b * 4 + 4]));
                    [0, 1, 2, 3].map(|ch| (1.0 - delta) * cc[ch] + 0.5 * delta * (ca[ch] + cb[ch]))
                } else {
                    let half = taps / 2;
                    let step = 3.0 * sigma / half as f64;
                    let (u, v) = ((x as f64 + 0.5) / n as f64, (y as f64 + 0.5) / n as f64);
                    let (mut sum, mut wsum, mut realised) = ([0.0; 4], 0.0, 0.0);
                    for j in -half..=half {
                        let xo = j as f64 * step;
                        let w = (-0.5 * xo * xo / (sigma * sigma)).exp();
                        let (tu, tv) = (u + dir.0 as f64 * xo / n as f64, v + dir.1 as f64 * xo / n as f64);
                        bilinear(src, c.size, c.size, 4, tu, tv, &mut s);
                        let sc = cov(&s);
                        for ch in 0..4 {
                            sum[ch] += sc[ch] * w;
                        }
                        let f = xo.abs().fract();
                        realised += (xo * xo + f * (1.0 - f)) * w;
                        wsum += w;
                    }
                    let a = (delta * wsum / realised).min(1.0);
                    [0, 1, 2, 3].map(|ch| cc[ch] + (sum[ch] / wsum - cc[ch]) * a)
                };
                o.copy_from_slice(&[r[0], r[1], r[2], 1.0 - r[3]]);
            }
        }
        out
    }
}

/// The peer's output, RGBA per texel (rgb premultiplied by the light map's coverage, alpha
/// the light map's), as `SumOfGaussiansPass` leaves it.
pub fn sum_of_gaussians(c: &SogInput<'_>) -> Vec<f64> {
    let n = c.size as usize;
    let maps =
        Maps { c, kern: c.kernel.0.iter().map(|v| *v as f64 / 255.0).collect(), max_radius: c.size as f64 * 0.125 };
    let light: Vec<f64> = c.light.iter().map(|v| *v as f64).collect();
    let (mut num, mut den) = (vec![[0.0f64; 3]; n * n], vec![[0.0f64; 3]; n * n]);
    let mut prev = 0.0;
    let mut g = light.clone();
    for (v, w) in DEON_GAUSSIANS {
        let h = maps.pass(&g, (1, 0), prev, v);
        g = maps.pass(&h, (0, 1), prev, v);
        prev = v;
        for t in 0..n * n {
            for ch in 0..3 {
                num[t][ch] += w[ch] * g[t * 4 + ch];
                den[t][ch] += w[ch] * (1.0 - g[t * 4 + 3]);
            }
        }
    }
    let mut out = vec![0.0; n * n * 4];
    for t in 0..n * n {
        let e = 1.0 - light[t * 4 + 3];
        for ch in 0..3 {
            out[t * 4 + ch] = if den[t][ch] > 1e-4 { num[t][ch] / den[t][ch] * e } else { 0.0 };
        }
        out[t * 4 + 3] = light[t * 4 + 3];
    }
    out
}
