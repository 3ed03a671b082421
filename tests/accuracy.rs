//! The accuracy study's reference (issue "show what accuracy costs in time", first part):
//! d'Eon's profile integrates to 1 per channel, the tap tables are normalised, and the
//! float64 reference convolution converges (halving the quadrature step changes it by less
//! than 0.1 %), conserves energy, and reproduces the profile as its impulse response.

use dermis::reference::convolution::{convolve, ConvolutionInput};
use dermis::reference::profile::{profile, transmittance, DEON_GAUSSIANS};
use dermis::renderer::taps::poisson_disc;

#[test]
fn profile_integrates_to_one_per_channel() {
    for c in 0..3 {
        let w: f64 = DEON_GAUSSIANS.iter().map(|g| g.1[c]).sum();
        assert!((w - 1.0).abs() < 1e-12, "channel {c} weights sum to {w}");
        // ∫ 2π r R(r) dr over [0, 60 mm], Simpson with 60 000 steps.
        let (n, h) = (60_000, 60.0 / 60_000.0);
        let f = |r: f64| 2.0 * std::f64::consts::PI * r * profile(r)[c];
        let mut sum = f(0.0) + f(60.0);
        for i in 1..n {
            sum += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        let integral = sum * h / 3.0;
        println!("channel {c}: ∫R = {integral:.9}");
        assert!((integral - 1.0).abs() < 1e-6, "channel {c}: {integral}");
    }
    assert!((transmittance(0.0)[0] - 1.0).abs() < 1e-12);
    assert!(transmittance(10.0)[2] < 1e-6 && transmittance(1.0)[0] > transmittance(1.0)[2]);
}

#[test]
fn tap_tables_are_normalised() {
    for n in [1, 8, 12, 16, 24, 32, 64] {
        let t = poisson_disc(n, 7);
        assert_eq!(t.len(), n);
        let w: f32 = t.iter().map(|t| t.weight).sum();
        assert!((w - 1.0).abs() < 1e-5, "{n} taps: weights sum to {w}");
        assert!(t.iter().all(|t| (t.offset[0].powi(2) + t.offset[1].powi(2)).sqrt() <= 1.0 + 1e-6));
        assert_eq!(t[0].offset, [0.0, 0.0], "the centre tap comes first");
    }
}

/// A 96² covered map, 0.25 mm per texel (1 unit = 1 mm), kernel size 1.
fn map(f: impl Fn(usize, usize) -> f32) -> (Vec<f32>, Vec<f32>) {
    let n = 96;
    let mut light = vec![0.0f32; n * n * 4];
    for y in 0..n {
        for x in 0..n {
            let v = f(x, y);
            light[(y * n + x) * 4..(y * n + x) * 4 + 4].copy_from_slice(&[v, v, v, 0.0]);
        }
    }
    (light, vec![0.25; n * n])
}

fn run(light: &[f32], stretch: &[f32], sub: u32, texels: &[usize]) -> Vec<[f64; 3]> {
    convolve(&ConvolutionInput { light, size: 96, stretch, kernel: (&[255], 1, 1), mm_per_unit: 1.0, sub }, texels)
}

#[test]
fn reference_converges_and_conserves_energy() {
    // A step edge at x = 48 and an impulse at (24, 48).
    let (light, stretch) = map(|x, y| {
        if x >= 48 {
            1.0
        } else if (x, y) == (24, 48) {
            50.0
        } else {
            0.0
        }
    });
    let probe: Vec<usize> = [(44, 48), (47, 48), (48, 48), (52, 48), (24, 48), (26, 48), (30, 50)]
        .iter()
        .map(|(x, y)| y * 96 + x)
        .collect();
    let a = run(&light, &stretch, 1, &probe);
    let b = run(&light, &stretch, 2, &probe);
    let mut worst = 0.0f64;
    for (p, q) in a.iter().zip(&b) {
        for c in 0..3 {
            worst = worst.max((p[c] - q[c]).abs() / q[c].abs().max(1e-3));
        }
    }
    println!("step 1 vs 1/2 texel: worst relative change {worst:.2e}");
    assert!(worst < 1e-3, "halving the step changed the result by {worst}");
    // 8 mm from the edge only red's widest Gaussian (σ = 2.7 mm, weight 0.078) still
    // reaches across: 0.078 × P(X > 2.94σ) ≈ 1.3e-4 of red leaks into the dark side.
    let far = run(&light, &stretch, 1, &[48 * 96 + 80])[0];
    assert!(far.iter().all(|v| (v - 1.0).abs() < 2e-4) && far[0] < far[2], "{far:?}");
    let edge = b[1];
    assert!(edge[0] > edge[2], "red should scatter into the dark side more than blue: {edge:?}");
    // Energy: a constant map stays constant everywhere (the blur is normalised).
    let (flat, s) = map(|_, _| 0.7);
    for v in run(&flat, &s, 1, &[0, 95, 48 * 96 + 48]) {
        assert!(v.iter().all(|c| (c - 0.7f32 as f64).abs() < 1e-9), "{v:?}");
    }
}

#[test]
fn impulse_response_is_the_profile() {
    // E' at distance r from a single lit texel of the zero map ≈ R(r) × texel area.
    let (light, stretch) = map(|x, y| if (x, y) == (48, 48) { 1.0 } else { 0.0 });
    // From 1 mm out the profile varies slowly across one 0.25 mm texel.
    let probe: Vec<usize> = [4usize, 8, 12].iter().map(|d| 48 * 96 + 48 + d).collect();
    let got = run(&light, &stretch, 1, &probe);
    for (d, g) in [4usize, 8, 12].iter().zip(&got) {
        let r = *d as f64 * 0.25;
        let want = profile(r);
        for c in 0..3 {
            let expect = want[c] * 0.0625;
            if expect > 1e-4 {
                let rel = (g[c] - expect).abs() / expect;
                println!("r = {r} mm, channel {c}: {:.3e} vs R(r)·A = {expect:.3e} ({rel:.3})", g[c]);
                assert!(rel < 0.05, "r = {r} mm, channel {c}: {} vs {expect} ({rel:.3})", g[c]);
            }
        }
    }
}
