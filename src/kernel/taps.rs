//! The blur's tap table: a Poisson-disc set of 2-D offsets in the unit disc, centre first.

/// A small deterministic PRNG (SplitMix64), so tap tables and tests are seeded.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One tap: offset and per-channel weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tap {
    /// Offset: in the unit disc for the uniform kernel, in millimetres (at kernel size 1)
    /// for the profile-matched kernel.
    pub offset: [f32; 2],
    /// Weight per channel; each channel's weights sum to 1 over the table.
    pub weight: [f32; 3],
}

/// A Poisson-disc table of `n` taps: the centre, then `n - 1` dart-thrown points whose
/// minimum distance shrinks until they fit. Weights are equal and sum to 1.
pub fn poisson_disc(n: usize, seed: u64) -> Vec<Tap> {
    let n = n.max(1);
    let mut rng = SplitMix64(seed);
    let mut pts: Vec<[f64; 2]> = vec![[0.0, 0.0]];
    // Ideal spacing of n points in the unit disc is about sqrt(pi / n) * 0.85.
    let mut min_d = (std::f64::consts::PI / n as f64).sqrt() * 0.95;
    let mut tries = 0;
    while pts.len() < n {
        let (a, r) = (rng.next_f64() * std::f64::consts::TAU, rng.next_f64().sqrt());
        let p = [r * a.cos(), r * a.sin()];
        if pts.iter().all(|q| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() >= min_d) {
            pts.push(p);
            tries = 0;
        } else {
            tries += 1;
            if tries > 2000 {
                min_d *= 0.95;
                tries = 0;
            }
        }
    }
    let w = 1.0 / n as f32;
    pts.into_iter().map(|p| Tap { offset: [p[0] as f32, p[1] as f32], weight: [w; 3] }).collect()
}

/// A profile-matched kernel (Mertens et al. 2003 style): `n` taps importance-sampled from
/// d'Eon's profile. Radii are stratified through the inverse CDF of the radial mixture
/// pdf p(r) ∝ Σ w̄ᵢ Gᵢ(r) (w̄ᵢ the channel mean of each Gaussian's weight), angles follow
/// the golden angle, and each channel's weight is R_c(r) / p(r), normalised to sum to 1.
/// Offsets are in millimetres at kernel size 1.
pub fn profile_kernel(n: usize) -> Vec<Tap> {
    use super::profile::DEON_GAUSSIANS;
    let n = n.max(1);
    let wbar: Vec<f64> = DEON_GAUSSIANS.iter().map(|g| (g.1[0] + g.1[1] + g.1[2]) / 3.0).collect();
    // Radial CDF of the mixture: Σ w̄ᵢ (1 − exp(−r²/2vᵢ)).
    let cdf = |r: f64| -> f64 {
        DEON_GAUSSIANS.iter().zip(&wbar).map(|(g, w)| w * (1.0 - (-r * r / (2.0 * g.0)).exp())).sum()
    };
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut taps: Vec<Tap> = (0..n)
        .map(|k| {
            let u = (k as f64 + 0.5) / n as f64;
            let (mut lo, mut hi) = (0.0f64, 50.0f64);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if cdf(mid) < u {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            let r = 0.5 * (lo + hi);
            // Radial pdf (per unit r) of the mixture and of each channel's profile.
            let radial = |w: &dyn Fn(usize) -> f64| -> f64 {
                DEON_GAUSSIANS.iter().enumerate().map(|(i, g)| w(i) * r / g.0 * (-r * r / (2.0 * g.0)).exp()).sum()
            };
            let p = radial(&|i| wbar[i]).max(1e-300);
            let wc = [0, 1, 2].map(|c| radial(&|i| DEON_GAUSSIANS[i].1[c]) / p);
            let a = k as f64 * golden;
            Tap { offset: [(r * a.cos()) as f32, (r * a.sin()) as f32], weight: wc.map(|w| w as f32) }
        })
        .collect();
    for c in 0..3 {
        let s: f32 = taps.iter().map(|t| t.weight[c]).sum();
        for t in &mut taps {
            t.weight[c] /= s.max(1e-30);
        }
    }
    taps
}

/// Packs taps as the shader's `vec4 taps[2 * MAX_TAPS]`: (offset.xy, 0, 0), (weight.rgb, 0).
pub fn pack(taps: &[Tap], max: usize) -> Vec<[f32; 4]> {
    let mut out = vec![[0.0f32; 4]; 2 * max];
    for (i, t) in taps.iter().take(max).enumerate() {
        out[2 * i] = [t.offset[0], t.offset[1], 0.0, 0.0];
        out[2 * i + 1] = [t.weight[0], t.weight[1], t.weight[2], 0.0];
    }
    out
}

/// The tap table of a kernel with `taps` taps (a scene's `quality.kernel`, `blur_taps` and
/// `seed`, the Poisson disc's).
pub fn table(kernel: super::KernelKind, taps: u32, seed: u64) -> Vec<Tap> {
    match kernel {
        super::KernelKind::Uniform => poisson_disc(taps as usize, seed),
        super::KernelKind::Profile => profile_kernel(taps as usize),
        // The peer does not use the Poisson table.
        super::KernelKind::Sog => poisson_disc(1, seed),
    }
}

/// One tap of the screen-space diffusion's 1-D kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeparableTap {
    /// Offset along the pass's axis, mm at kernel size 1 (signed).
    pub offset_mm: f32,
    /// Weight per channel: the marginal's integral over the tap's interval (the taps'
    /// weights sum to 1 per channel).
    pub weight: [f32; 3],
    /// The marginal K(|offset|) per channel, mm⁻¹: what the follow-surface weighting divides
    /// by (a tap whose sample lies off the plane gets K(3-D distance) / K(offset) of its weight).
    pub marginal: [f32; 3],
}

/// The screen-space diffusion's 1-D kernel (Jimenez et al. 2015's layout, built here from
/// d'Eon's profile): `n` taps (odd; an even `n` gets one more), the centre and `m = n / 2`
/// on either side at ±R (j/m)² for j = 1..=m, R the profile's reach (4 σ of its widest
/// Gaussian), so that taps crowd where the narrow Gaussians are. Each tap's weight is the
/// integral of the profile's marginal K (the 1-D kernel whose step response is the 2-D
/// profile's) over its interval, bounded halfway to its neighbours; the outermost intervals
/// reach to infinity, so no mass is lost and each channel sums to 1. Centre first, then
/// +o₁, −o₁, +o₂, −o₂, ...
pub fn separable_kernel(n: usize) -> Vec<SeparableTap> {
    use super::profile::{marginal, marginal_interval, reach_mm};
    let m = (n.max(1) / 2).max(1);
    let r = reach_mm();
    let o = |j: usize| r * (j as f64 / m as f64).powi(2);
    // Interval boundaries: b(j) between tap j and tap j + 1; b(m) = ∞.
    let b = |j: usize| if j >= m { f64::INFINITY } else { 0.5 * (o(j) + o(j + 1)) };
    let to32 = |v: [f64; 3]| v.map(|x| x as f32);
    let centre = marginal_interval(-b(0), b(0));
    let mut taps = vec![SeparableTap { offset_mm: 0.0, weight: to32(centre), marginal: to32(marginal(0.0)) }];
    for j in 1..=m {
        let w = marginal_interval(b(j - 1), b(j));
        for sign in [1.0, -1.0] {
            taps.push(SeparableTap {
                offset_mm: (sign * o(j)) as f32,
                weight: to32(w),
                marginal: to32(marginal(o(j))),
            });
        }
    }
    for c in 0..3 {
        let s: f32 = taps.iter().map(|t| t.weight[c]).sum();
        for t in &mut taps {
            t.weight[c] /= s.max(1e-30);
        }
    }
    taps
}

/// Packs the 1-D kernel as `ssss.frag`'s `vec4 taps[2 * MAX_SCREEN_TAPS]`:
/// (offset, K_r, K_g, K_b), (w_r, w_g, w_b, 0).
pub fn pack_separable(taps: &[SeparableTap]) -> Vec<[f32; 4]> {
    let max = crate::shader_constants::MAX_SCREEN_TAPS;
    let mut out = vec![[0.0f32; 4]; 2 * max];
    for (i, t) in taps.iter().take(max).enumerate() {
        out[2 * i] = [t.offset_mm, t.marginal[0], t.marginal[1], t.marginal[2]];
        out[2 * i + 1] = [t.weight[0], t.weight[1], t.weight[2], 0.0];
    }
    out
}

#[cfg(test)]
mod separable_tests {
    use super::*;

    /// The kernel's per-channel weights sum to 1, it is symmetric, and its variance is the
    /// profile's per-axis variance Σ wᵢ vᵢ within 5 % (the interval quadrature).
    #[test]
    fn separable_kernel_sums_and_variance() {
        for n in [17, 21, 25] {
            let k = separable_kernel(n);
            assert_eq!(k.len(), n);
            for c in 0..3 {
                let s: f32 = k.iter().map(|t| t.weight[c]).sum();
                assert!((s - 1.0).abs() < 1e-5, "{n} {c} {s}");
                let var: f64 = k.iter().map(|t| t.weight[c] as f64 * (t.offset_mm as f64).powi(2)).sum();
                let want: f64 = crate::kernel::profile::DEON_GAUSSIANS.iter().map(|g| g.0 * g.1[c]).sum();
                assert!((var / want - 1.0).abs() < 0.05, "taps {n} channel {c}: variance {var} against {want}");
            }
            for j in 0..n / 2 {
                assert_eq!(k[1 + 2 * j].offset_mm, -k[2 + 2 * j].offset_mm);
            }
        }
    }
}
