//! The accuracy study's reference (issue "show what accuracy costs in time", first part):
//! d'Eon's profile integrates to 1 per channel, the tap tables are normalised, and the
//! float64 reference convolution converges (halving the quadrature step changes it by less
//! than 0.1 %), conserves energy, and reproduces the profile as its impulse response.

use dermis::kernel::profile::{profile, transmittance, DEON_GAUSSIANS};
use dermis::kernel::taps::{poisson_disc, profile_kernel};
use dermis_lab::reference::convolution::{convolve, ConvolutionInput};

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
        for c in 0..3 {
            let w: f32 = t.iter().map(|t| t.weight[c]).sum();
            assert!((w - 1.0).abs() < 1e-5, "uniform, {n} taps: channel {c} weights sum to {w}");
        }
        assert!(t.iter().all(|t| (t.offset[0].powi(2) + t.offset[1].powi(2)).sqrt() <= 1.0 + 1e-6));
        assert_eq!(t[0].offset, [0.0, 0.0], "the centre tap comes first");
        let p = profile_kernel(n);
        for c in 0..3 {
            let w: f32 = p.iter().map(|t| t.weight[c]).sum();
            assert!((w - 1.0).abs() < 1e-5, "profile, {n} taps: channel {c} weights sum to {w}");
            assert!(p.iter().all(|t| t.weight[c] >= 0.0 && t.weight[c].is_finite()));
        }
        if n >= 8 {
            // Red reaches farther than blue: its weighted mean radius is larger.
            let mean_r = |c: usize| p.iter().map(|t| t.weight[c] * (t.offset[0].hypot(t.offset[1]))).sum::<f32>();
            assert!(mean_r(0) > 2.0 * mean_r(2), "profile, {n} taps: red {} vs blue {}", mean_r(0), mean_r(2));
        }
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

mod gpu {
    //! The GPU blur against the reference, on the GPU's own light maps.
    use dermis::scene::{Light, Mesh, Scene, TexelFormat, TextureData, Vertex};
    use dermis::{Context, ContextDesc};
    use dermis_lab::study::{run, Setting};
    use glam::Vec3;

    /// A 40 mm plane (1 unit = 1 mm) under a square occluder lit from straight above: a
    /// hard shadow edge, i.e. a step in the light map. Kernel size 1 (the profile itself).
    fn step_scene() -> Scene {
        let mut m = Mesh::default();
        for (x, z, u, v) in [
            (-20.0f32, 20.0f32, 0.02f32, 0.02f32),
            (20.0, 20.0, 0.98, 0.02),
            (20.0, -20.0, 0.98, 0.98),
            (-20.0, -20.0, 0.02, 0.98),
        ] {
            m.vertices.push(Vertex::new([x, 0.0, z], [0.0, 1.0, 0.0], [u, v]));
        }
        let b = 4;
        for (x, z, u, v) in [
            (-30.0f32, 30.0f32, 0.0f32, 0.0f32),
            (0.0, 30.0, 0.01, 0.0),
            (0.0, -30.0, 0.01, 0.01),
            (-30.0, -30.0, 0.0, 0.01),
        ] {
            m.vertices.push(Vertex::new([x, 5.0, z], [0.0, 1.0, 0.0], [u, v]));
        }
        m.indices = vec![0, 1, 2, 0, 2, 3, b, b + 1, b + 2, b, b + 2, b + 3];
        m.compute_tangents();
        let mut s = Scene::with_mesh(m, 1.0, vec![Light::directional(Vec3::Y, Vec3::ONE, true)]);
        s.material.kernel_size_map = TextureData::constant(TexelFormat::R8, [1.0; 4]);
        s.quality.light_map = 128;
        s.quality.shadow_map = 1024;
        s.quality.pcf_radius = 0.0;
        s.output = [32, 32];
        s
    }

    /// Tolerance: with 64 profile-matched taps the blur of a step edge is within 3 %
    /// (relative L2 over sampled texels, per channel) of the reference; and the error
    /// falls as the taps grow.
    #[test]
    fn blur_of_a_step_edge_converges_to_the_reference() {
        let ctx = Context::new(&ContextDesc { validation: true, ..Default::default() }).unwrap();
        let s = step_scene();
        let grid: Vec<Setting> = [4u32, 8, 16, 32, 64]
            .iter()
            .map(|&t| Setting {
                light_map: 128,
                taps: t,
                passes: 1,
                kernel: dermis::scene::KernelKind::Profile,
                fp32: false,
            })
            .collect();
        let ms = run(&ctx, &s, &grid, 2500, 1, |_, _| {}).unwrap();
        let errs: Vec<f64> = ms.iter().map(|m| m.error()).collect();
        println!("step edge, profile kernel, taps 4..64: errors {errs:?}");
        for w in errs.windows(2) {
            assert!(w[1] < w[0] * 1.05, "error grew with taps: {errs:?}");
        }
        assert!(errs[0] > 1.5 * errs[4], "more taps should help: {errs:?}");
        for c in 0..3 {
            assert!(ms[4].rel_l2[c] < 0.03, "64 taps, channel {c}: {}", ms[4].rel_l2[c]);
        }
        let msgs = ctx.validation_log().take();
        assert!(msgs.is_empty(), "{msgs:?}");
    }

    /// The peer (d'Eon's separable sum of Gaussians) in the same harness: on the step edge
    /// it is within 3 % of the reference too, validation clean.
    #[test]
    fn sum_of_gaussians_peer_matches_the_reference() {
        let ctx = Context::new(&ContextDesc { validation: true, ..Default::default() }).unwrap();
        let s = step_scene();
        let grid =
            [Setting { light_map: 128, taps: 7, passes: 1, kernel: dermis::scene::KernelKind::Sog, fp32: false }];
        let ms = run(&ctx, &s, &grid, 2500, 1, |_, _| {}).unwrap();
        println!("step edge, sum of Gaussians, 7 taps: rel. L2 {:?}", ms[0].rel_l2);
        for c in 0..3 {
            assert!(ms[0].rel_l2[c] < 0.03, "channel {c}: {}", ms[0].rel_l2[c]);
        }
        let msgs = ctx.validation_log().take();
        assert!(msgs.is_empty(), "{msgs:?}");
    }

    /// The same over a small grid on the built-in head at 128²: for both kernels, 32 taps
    /// are no worse than 8.
    #[test]
    fn error_falls_as_taps_grow_on_the_head() {
        let ctx = Context::new(&ContextDesc { validation: true, ..Default::default() }).unwrap();
        let mut s = Scene::builtin_default().unwrap();
        s.quality.shadow_map = 256;
        s.output = [32, 32];
        for kernel in [dermis::scene::KernelKind::Uniform, dermis::scene::KernelKind::Profile] {
            let grid: Vec<Setting> = [8u32, 32]
                .iter()
                .map(|&t| Setting { light_map: 128, taps: t, passes: 1, kernel, fp32: false })
                .collect();
            let ms = run(&ctx, &s, &grid, 1500, 1, |_, _| {}).unwrap();
            println!("{kernel:?}: 8 taps {:.4}, 32 taps {:.4}", ms[0].error(), ms[1].error());
            assert!(ms[1].error() <= ms[0].error() * 1.02, "{kernel:?}: {} -> {}", ms[0].error(), ms[1].error());
        }
        let msgs = ctx.validation_log().take();
        assert!(msgs.is_empty(), "{msgs:?}");
    }
}
