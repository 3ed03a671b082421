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

/// One tap: offset in the unit disc and weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tap {
    /// Offset, |offset| <= 1.
    pub offset: [f32; 2],
    /// Weight; the table's weights sum to 1.
    pub weight: f32,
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
    pts.into_iter().map(|p| Tap { offset: [p[0] as f32, p[1] as f32], weight: w }).collect()
}

/// Packs taps as the shader's `vec4 taps[MAX_TAPS]` (xy offset, z weight).
pub fn pack(taps: &[Tap], max: usize) -> Vec<[f32; 4]> {
    let mut out = vec![[0.0f32; 4]; max];
    for (o, t) in out.iter_mut().zip(taps) {
        *o = [t.offset[0], t.offset[1], t.weight, 0.0];
    }
    out
}
