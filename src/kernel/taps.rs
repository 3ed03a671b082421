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

/// The tap table a scene's quality asks for.
pub fn table(q: &crate::scene::Quality) -> Vec<Tap> {
    match q.kernel {
        crate::scene::KernelKind::Uniform => poisson_disc(q.blur_taps as usize, q.seed),
        crate::scene::KernelKind::Profile => profile_kernel(q.blur_taps as usize),
        // The peer does not use the Poisson table.
        crate::scene::KernelKind::Sog => poisson_disc(1, q.seed),
    }
}
