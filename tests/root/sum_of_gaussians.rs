//! The sum-of-Gaussians peer (d'Eon's separable six-Gaussian blur, `kernel = "sog"`) against
//! the float64 reference convolution, validated, on the GPU's own light maps.
//!
//! Tolerances:
//! - Per channel, the variance of the peer's kernel (measured on the blurred light of a
//!   one-texel slit on a plane, 128² light map, 0.65 mm per texel) is within 1 % of the
//!   reference's, for 5, 9 and 13 taps. The reference's own variance, measured the same way,
//!   is within 1 % of the analytic Σ wᵢ · (variance of Gaussian i integrated over each
//!   texel), so the measurement is sound. (Line sources, not a shadow edge: the moment of an
//!   edge's tails on the lit side is lost in fp16's 2⁻¹¹ steps below 1.) The peer's old taps,
//!   bilinear fetches at sub-texel offsets, realised 1.06 / 1.59 / 2.68 × the variance in
//!   R / G / B at 5 taps here, and more with more taps.
//! - On the built-in head at 128², the peer's relative L2 error (the sweep's metric) does not
//!   grow from 5 to 9 to 13 taps (2 % slack per step), and stays under 1 % per channel.
//! - On the built-in head at 128², the GPU's output is within 1e-4 (relative L2 per channel,
//!   covered texels) of `reference::sum_of_gaussians`, the shaders in f64, with fp32 light
//!   maps (measured: 2e-6), and within 3e-3 with fp16 ones (measured: 1.6e-3: what fp16
//!   storage costs over the 19 passes).
//! - Every map read back (light map, stretch, the peer's output) is finite; the targets are
//!   poisoned with NaN first.

use crate::common;

use dermis::kernel::profile::DEON_GAUSSIANS;
use dermis::scene::{KernelKind, Light, Mesh, Scene, TexelFormat, TextureData, Vertex};
use dermis::{FrameOptions, Renderer, Target};
use dermis_lab::reference::convolution::{convolve, erf, ConvolutionInput};
use dermis_lab::reference::sum_of_gaussians::{sum_of_gaussians, SogInput};
use dermis_lab::study::{run, Setting};
use glam::Vec3;

const SIZE: u32 = 128;

/// An 80 mm plane (1 unit = 1 mm, UVs 0.02..0.98: 0.651 mm per texel) lit from straight
/// above through a cross-shaped slit in an occluder 5 mm above it: the slit is one texel
/// wide, over light-map column 64 and row 64. Kernel size 1, transmittance off.
fn slit_scene() -> Scene {
    let mut m = Mesh::default();
    for (x, z, u, v) in [
        (-40.0f32, 40.0f32, 0.02f32, 0.02f32),
        (40.0, 40.0, 0.98, 0.02),
        (40.0, -40.0, 0.98, 0.98),
        (-40.0, -40.0, 0.02, 0.98),
    ] {
        m.vertices.push(Vertex::new([x, 0.0, z], [0.0, 1.0, 0.0], [u, v]));
    }
    m.indices = vec![0, 1, 2, 0, 2, 3];
    // Texel 64 spans [0, 80 / (0.96 × 128)] mm in x and in z.
    let w = 80.0 / (0.96 * SIZE as f32);
    for (x0, x1) in [(-60.0f32, 0.0f32), (w, 60.0)] {
        for (z0, z1) in [(-60.0f32, 0.0f32), (w, 60.0)] {
            let b = m.vertices.len() as u32;
            for (x, z) in [(x0, z1), (x1, z1), (x1, z0), (x0, z0)] {
                m.vertices.push(Vertex::new([x, 5.0, z], [0.0, 1.0, 0.0], [0.005, 0.005]));
            }
            m.indices.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
        }
    }
    m.compute_tangents();
    let mut s = Scene::with_mesh(m, 1.0, vec![Light::directional(Vec3::Y, Vec3::ONE, true)]);
    s.material.kernel_size_map = TextureData::constant(TexelFormat::R8, [1.0; 4]);
    s.material.transmittance = 0.0;
    s.quality.light_map = SIZE;
    s.quality.shadow_map = 1024;
    s.quality.pcf_radius = 0.0;
    // The slit must stay one texel wide (its neighbours dark), as pcf_radius = 0 keeps it:
    // point-sampled shadows, not each texel's footprint, which would grey the neighbours.
    s.quality.shadow_footprint = 0.0;
    s.quality.kernel = KernelKind::Sog;
    s.quality.culling = false;
    s.output = [32, 32];
    s
}

/// Variance (texels²) on the integer grid of a Gaussian of `sigma` texels integrated over
/// each texel, as the reference integrates it: Σₙ n² P(n − ½ < X < n + ½).
fn texel_integrated_variance(sigma: f64) -> f64 {
    let p = |a: f64| 0.5 * (1.0 - erf(a / (sigma * std::f64::consts::SQRT_2)));
    (1..200).map(|n| (n * n) as f64 * 2.0 * (p(n as f64 - 0.5) - p(n as f64 + 0.5))).sum()
}

/// The lines the variance is measured on, (index, along x): rows 20..=44 and 84..=108
/// cross the slit's column 64, columns 20..=44 and 84..=108 cross its row 64; each is 20
/// texels (13 mm) or more from the other arm of the cross and 17 (11 mm) from the plane's
/// border: 4 standard deviations of red's widest Gaussian.
fn lines() -> Vec<(usize, bool)> {
    let idx = || (20..=44).chain(84..=108);
    idx().map(|y| (y, true)).chain(idx().map(|x| (x, false))).collect()
}

/// Texels 24..=104 along a line: the slit ± 40.
const SPAN: std::ops::RangeInclusive<usize> = 24..=104;

/// The kernel variance per channel, from the line sources: along each line, the second
/// central moment of the blurred profile minus that of the unblurred one, averaged over the
/// lines. `value(blurred, texel, channel)` reads a channel normalised by coverage.
fn line_variance(lines: &[(usize, bool)], value: &dyn Fn(bool, usize, usize) -> f64) -> [f64; 3] {
    let n = SIZE as usize;
    let moment = |blurred: bool, line: usize, along_x: bool, c: usize| -> f64 {
        let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for j in SPAN {
            let b = value(blurred, if along_x { line * n + j } else { j * n + line }, c);
            let p = j as f64;
            s0 += b;
            s1 += b * p;
            s2 += b * p * p;
        }
        let mean = s1 / s0;
        s2 / s0 - mean * mean
    };
    [0, 1, 2].map(|c| {
        lines.iter().map(|&(l, x)| moment(true, l, x, c) - moment(false, l, x, c)).sum::<f64>() / lines.len() as f64
    })
}

#[test]
fn peer_reproduces_the_profile_variance_per_channel() {
    let ctx = common::ctx();
    let s = slit_scene();
    let n = SIZE as usize;
    let mut r = Renderer::new(&ctx, &s).unwrap();
    r.poison_targets().unwrap();
    let mut plain = s.clone();
    plain.quality.blur_passes = 0;
    r.render(&plain, &FrameOptions::default()).unwrap();
    let (_, _, _, light) = r.read(Target::LightMapA).unwrap();
    let (_, _, _, stretch) = r.read(Target::Stretch).unwrap();
    common::assert_finite("light map", &light);
    common::assert_finite("stretch", &stretch);
    let at = |x: usize, y: usize| (y * n + x) * 4;
    // The slit is lit, its neighbours and the rest are in shadow.
    for (x, y) in [(64, 30), (64, 100), (30, 64), (100, 64)] {
        assert!(light[at(x, y)] > 0.5, "({x}, {y}) should be lit: {}", light[at(x, y)]);
        for (a, b) in [(x - 1, y - 1), (x + 1, y + 1)] {
            assert!(light[at(a, b)] < 0.01, "({a}, {b}) should be in shadow: {}", light[at(a, b)]);
        }
    }
    let mm_per_texel = stretch[64 * n + 64] as f64;
    assert!((mm_per_texel - 80.0 / (0.96 * SIZE as f64)).abs() < 0.01, "stretch {mm_per_texel}");

    // The reference, on the texels the lines cross.
    let lines = lines();
    let texels: Vec<usize> =
        lines.iter().flat_map(|&(l, along_x)| SPAN.map(move |j| if along_x { l * n + j } else { j * n + l })).collect();
    let k = &s.material.kernel_size_map;
    let want = convolve(
        &ConvolutionInput {
            light: &light,
            size: SIZE,
            stretch: &stretch,
            kernel: (&k.bytes, k.width, k.height),
            mm_per_unit: 1.0,
            sub: 1,
        },
        &texels,
    );
    let mut reference = vec![[f64::NAN; 3]; n * n];
    for (t, w) in texels.iter().zip(&want) {
        reference[*t] = *w;
    }
    let unblurred = |t: usize, c: usize| light[t * 4 + c] as f64 / (1.0 - light[t * 4 + 3] as f64).max(1e-6);
    let ref_var = line_variance(&lines, &|b, t, c| if b { reference[t][c] } else { unblurred(t, c) });
    let analytic = [0, 1, 2].map(|c| {
        DEON_GAUSSIANS.iter().map(|(v, w)| w[c] * texel_integrated_variance(v.sqrt() / mm_per_texel)).sum::<f64>()
    });
    println!("kernel variance (texels²), R/G/B: reference {ref_var:.4?}, analytic {analytic:.4?}");
    for c in 0..3 {
        assert!((ref_var[c] / analytic[c] - 1.0).abs() < 0.01, "channel {c}: reference {ref_var:?} vs {analytic:?}");
    }

    for taps in [5u32, 9, 13] {
        let mut q = s.clone();
        q.quality.blur_taps = taps;
        r.poison_targets().unwrap();
        r.render(&q, &FrameOptions { force_full: true, ..FrameOptions::default() }).unwrap();
        let (_, _, _, blurred) = r.read(Target::Blurred).unwrap();
        common::assert_finite(&format!("{taps} taps: blurred"), &blurred);
        let value = |t: usize, c: usize| blurred[t * 4 + c] as f64 / (1.0 - blurred[t * 4 + 3] as f64).max(1e-6);
        let got = line_variance(&lines, &|b, t, c| if b { value(t, c) } else { unblurred(t, c) });
        let ratio = [0, 1, 2].map(|c| got[c] / ref_var[c]);
        println!("{taps} taps: peer {got:.4?} ({ratio:.4?} of the reference)");
        for c in 0..3 {
            assert!(
                (ratio[c] - 1.0).abs() < 0.01,
                "{taps} taps, channel {c}: variance {} vs the reference's {}",
                got[c],
                ref_var[c]
            );
        }
    }
    common::assert_clean(&ctx);
}

#[test]
fn peer_error_does_not_grow_with_taps_on_the_head() {
    let ctx = common::ctx();
    let mut s = Scene::builtin_default().unwrap();
    s.quality.shadow_map = 256;
    s.output = [32, 32];
    let taps = [5u32, 9, 13];
    let grid: Vec<Setting> = taps
        .iter()
        .map(|&t| Setting { light_map: SIZE, taps: t, passes: 1, kernel: KernelKind::Sog, fp32: false })
        .collect();
    let ms = run(&ctx, &s, &grid, 2000, 1, |_, _| {}).unwrap();
    for m in &ms {
        println!("{} taps: rel. L2 {:.4?}, mean {:.4}", m.setting.taps, m.rel_l2, m.error());
    }
    for w in ms.windows(2) {
        assert!(
            w[1].error() <= w[0].error() * 1.02,
            "the error grew from {} to {} taps: {} -> {}",
            w[0].setting.taps,
            w[1].setting.taps,
            w[0].error(),
            w[1].error()
        );
    }
    for m in &ms {
        for c in 0..3 {
            assert!(m.rel_l2[c] < 0.01, "{} taps, channel {c}: {}", m.setting.taps, m.rel_l2[c]);
        }
    }
    // Every map the peer reads and writes is finite, for each setting.
    let mut q = s.clone();
    q.quality.light_map = SIZE;
    q.quality.kernel = KernelKind::Sog;
    let mut r = Renderer::new(&ctx, &q).unwrap();
    for t in taps {
        q.quality.blur_taps = t;
        r.poison_targets().unwrap();
        r.render(&q, &FrameOptions { force_full: true, ..FrameOptions::default() }).unwrap();
        for target in [Target::LightMapA, Target::Stretch, Target::Blurred, Target::Final] {
            let (_, _, _, d) = r.read(target).unwrap();
            common::assert_finite(&format!("{t} taps: {target:?}"), &d);
        }
    }
    common::assert_clean(&ctx);
}

#[test]
fn peer_matches_its_float64_model() {
    let ctx = common::ctx();
    let mut s = Scene::builtin_default().unwrap();
    s.quality.shadow_map = 256;
    s.quality.light_map = SIZE;
    s.quality.kernel = KernelKind::Sog;
    s.quality.culling = false;
    s.output = [32, 32];
    for fp32 in [true, false] {
        s.quality.fp32_light_map = fp32;
        let mut r = Renderer::new(&ctx, &s).unwrap();
        for taps in [5u32, 13] {
            s.quality.blur_taps = taps;
            r.poison_targets().unwrap();
            r.render(&s, &FrameOptions { force_full: true, ..FrameOptions::default() }).unwrap();
            let (_, _, _, light) = r.read(Target::LightMapA).unwrap();
            let (_, _, _, stretch) = r.read(Target::Stretch).unwrap();
            let (_, _, _, blurred) = r.read(Target::Blurred).unwrap();
            for (what, d) in [("light map", &light), ("stretch", &stretch), ("blurred", &blurred)] {
                common::assert_finite(&format!("fp32 {fp32}, {taps} taps: {what}"), d);
            }
            let k = &s.material.kernel_size_map;
            let want = sum_of_gaussians(&SogInput {
                light: &light,
                size: SIZE,
                stretch: &stretch,
                kernel: (&k.bytes, k.width, k.height),
                mm_per_unit: s.mm_per_unit as f64,
                taps,
            });
            let (mut num, mut den) = ([0.0f64; 3], [0.0f64; 3]);
            for t in (0..(SIZE * SIZE) as usize).filter(|&t| light[t * 4 + 3] < 1.0) {
                assert_eq!(blurred[t * 4 + 3], light[t * 4 + 3], "texel {t}: coverage changed");
                let cov = 1.0 - light[t * 4 + 3] as f64;
                for c in 0..3 {
                    let (g, w) = (blurred[t * 4 + c] as f64 / cov, want[t * 4 + c] / cov);
                    num[c] += (g - w).powi(2);
                    den[c] += w * w;
                }
            }
            let rel = [0, 1, 2].map(|c| (num[c] / den[c]).sqrt());
            println!(
                "fp32 light maps {fp32}, {taps} taps: GPU against the float64 model, rel. L2 {:.2e} {:.2e} {:.2e}",
                rel[0], rel[1], rel[2]
            );
            let tol = if fp32 { 1e-4 } else { 3e-3 };
            assert!(rel.iter().all(|e| *e < tol), "fp32 {fp32}, {taps} taps: {rel:?} (tolerance {tol})");
        }
    }
    common::assert_clean(&ctx);
}
