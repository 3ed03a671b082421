//! The subsurface blur (one pass, each dilation rule) against `reference::blur` run on the
//! GPU's own unblurred light map, and the dilation's effect on the seam gutters.
//!
//! Tolerance per channel: |gpu - cpu| <= 4e-3 × (1 + |cpu|) at 99.9 % of texels, and
//! <= 0.05 × (1 + |cpu|) everywhere else but where the slides' test flipped. The GPU
//! filters bilinear taps with reduced-precision weights and stores fp16; a tap landing
//! exactly on a coverage edge may flip the slides' "any sample has alpha 1.0" test (the
//! texel then matches the reference's plain blur instead, or copies one of its taps): such
//! flips are allowed on up to 2 % of the texels with a tap on a coverage edge, where alone
//! they can happen, and every other texel over 4e-3 counts against the 0.1 % allowance. The
//! built-in head's atlas (12 charts, long borders) has 39 flips at 192² (0.11 % of all
//! texels; 52 with 10 charts, and the 101-chart atlas stayed within 0.1 %); the counts are
//! printed.

use crate::common;

use dermis::kernel::taps;
use dermis::renderer::blur_settings;
use dermis::scene::{DilateMode, Light, Scene};
use dermis::{FrameOptions, Renderer, Target};
use dermis_lab::reference::blur::{blur_pass, tap_samples, BlurInput};
use glam::Vec3;

fn head_scene(size: u32, dilate: DilateMode) -> Scene {
    let head = dermis::scene::builtin::build(1);
    let maps = dermis::scene::builtin::bake_maps(&head, 128);
    let mut s = Scene::with_mesh(
        head.mesh,
        45.0,
        vec![Light::directional(Vec3::new(-0.5, 0.5, 0.7), Vec3::new(1.0, 0.9, 0.8), true)],
    );
    s.material.kernel_size_map =
        dermis::scene::TextureData::from_map(&maps.kernel_size, dermis::scene::TexelFormat::R8);
    s.quality.light_map = size;
    s.quality.shadow_map = 256;
    s.quality.blur_passes = 1;
    s.quality.blur_taps = 16;
    s.quality.dilate = dilate;
    s.output = [64, 64];
    s
}

struct Run {
    unblurred: Vec<f32>,
    blurred: Vec<f32>,
    cpu: Vec<f64>,
    /// The reference's plain blur of the same map (`DilateMode::Off`): what a texel gets
    /// when the slides' "any sample outside" test does not fire.
    cpu_plain: Vec<f64>,
    /// Each texel's tap samples (`reference::blur::tap_samples`), for the texels over
    /// tolerance.
    taps: Box<dyn Fn(usize) -> Vec<[f64; 4]>>,
}

fn run(dilate: DilateMode) -> Run {
    let ctx = common::ctx();
    let scene = head_scene(192, dilate);
    let mut r = Renderer::new(&ctx, &scene).unwrap();
    r.poison_targets().unwrap();
    r.render(&scene, &FrameOptions::default()).unwrap();
    let (_, _, _, a) = r.read(Target::LightMapA).unwrap();
    let (_, _, _, b) = r.read(Target::Blurred).unwrap();
    let (_, _, _, st) = r.read(Target::Stretch).unwrap();
    common::assert_finite("unblurred", &a);
    common::assert_finite("blurred", &b);
    common::assert_clean(&ctx);
    let bs = blur_settings(&scene);
    let table = taps::poisson_disc(scene.quality.blur_taps as usize, scene.quality.seed);
    let k = &scene.material.kernel_size_map;
    let input = |dilate| BlurInput {
        src: &a,
        size: scene.quality.light_map,
        stretch: &st,
        kernel: (&k.bytes, k.width, k.height),
        taps: &table,
        radius_mm: bs.push.radius_mm as f64,
        mm_per_unit: bs.push.mm_per_unit as f64,
        max_radius_texels: bs.push.max_radius_texels as f64,
        gutter_radius_texels: bs.push.gutter_radius_texels as f64,
        dilate,
    };
    let cpu = blur_pass(&input(dilate));
    let cpu_plain = blur_pass(&input(DilateMode::Off));
    let size = scene.quality.light_map as usize;
    let owned = (a.clone(), st.clone(), k.bytes.clone(), k.width, k.height, table.clone(), bs.push);
    let taps = Box::new(move |i: usize| {
        let (src, st, kb, kw, kh, table, push) = &owned;
        let b = BlurInput {
            src,
            size: size as u32,
            stretch: st,
            kernel: (kb, *kw, *kh),
            taps: table,
            radius_mm: push.radius_mm as f64,
            mm_per_unit: push.mm_per_unit as f64,
            max_radius_texels: push.max_radius_texels as f64,
            gutter_radius_texels: push.gutter_radius_texels as f64,
            dilate,
        };
        tap_samples(&b, i % size, i / size)
    });
    Run { unblurred: a, blurred: b, cpu, cpu_plain, taps }
}

fn compare(name: &str, r: &Run) {
    let n = r.cpu.len() / 4;
    let rel = |g: f32, e: f64| (g as f64 - e).abs() / (1.0 + e.abs());
    let (mut loose, mut flipped, mut worst) = (0usize, 0usize, 0.0f64);
    for i in 0..n {
        let d = (0..4).map(|c| rel(r.blurred[i * 4 + c], r.cpu[i * 4 + c])).fold(0.0, f64::max);
        if d <= 4e-3 {
            continue;
        }
        loose += 1;
        // The slides' test flipped: one tap sat on a coverage edge, where the GPU's reduced
        // precision weights put its alpha on the other side of 1.0 (or made another tap the
        // lowest). The GPU then blurred as the plain blur does, or copied another of the
        // texel's own taps, exactly.
        let plain = (0..4).map(|c| rel(r.blurred[i * 4 + c], r.cpu_plain[i * 4 + c])).fold(0.0, f64::max);
        let samples = (r.taps)(i);
        let on_edge = samples.iter().any(|s| s[3] > 0.0 && s[3] < 1.0);
        let copied = samples.iter().any(|s| (0..4).all(|c| rel(r.blurred[i * 4 + c], s[c]) <= 4e-3));
        if name == "slides" && on_edge && (plain <= 4e-3 || copied) {
            flipped += 1;
            continue;
        }
        worst = worst.max(d);
    }
    // The texels where a flip can happen at all: a tap on a coverage edge.
    let edge = if name == "slides" {
        (0..n).filter(|&i| (r.taps)(i).iter().any(|s| s[3] > 0.0 && s[3] < 1.0)).count()
    } else {
        0
    };
    println!(
        "{name}: {loose} of {n} texels over 4e-3 ({flipped} of them the slides' test flipped, of {edge} with a tap on a \
         coverage edge), worst other relative diff {worst:.3e}"
    );
    assert!((loose - flipped) as f64 <= 1e-3 * n as f64, "{name}: {} texels over tolerance", loose - flipped);
    assert!(
        flipped as f64 <= 0.02 * edge as f64,
        "{name}: the slides' test flipped on {flipped} of {edge} edge texels"
    );
    assert!(worst <= 0.05, "{name}: worst difference {worst}");
    // The blur changed something: it is not a copy.
    let changed = (0..n).filter(|&i| (r.blurred[i * 4] - r.unblurred[i * 4]).abs() > 1e-3).count();
    assert!(changed > n / 20, "{name}: the blur changed only {changed} texels");
}

#[test]
fn slides_dilation_matches_reference() {
    compare("slides", &run(DilateMode::Slides));
}

#[test]
fn coverage_dilation_matches_reference() {
    compare("coverage", &run(DilateMode::Coverage));
}

#[test]
fn plain_blur_matches_reference() {
    compare("off", &run(DilateMode::Off));
}

/// Gutter texels next to an island: outside before the blur; dilation fills them, a plain
/// blur leaves them outside. Also: the back-of-head seam stays continuous.
#[test]
fn dilation_fills_the_gutter() {
    let off = run(DilateMode::Off);
    let on = run(DilateMode::Slides);
    let size = 192usize;
    let outside = |m: &[f32], i: usize| m[i * 4 + 3] >= 1.0;
    // Gutter texels with a covered 4-neighbour.
    let mut gutter = vec![];
    for y in 1..size - 1 {
        for x in 1..size - 1 {
            let i = y * size + x;
            if outside(&on.unblurred, i)
                && [i - 1, i + 1, i - size, i + size].iter().any(|&j| !outside(&on.unblurred, j))
            {
                gutter.push(i);
            }
        }
    }
    assert!(gutter.len() > 200, "the built-in head should have gutters ({})", gutter.len());
    let filled_on = gutter.iter().filter(|&&i| !outside(&on.blurred, i)).count();
    let filled_off = gutter.iter().filter(|&&i| !outside(&off.blurred, i)).count();
    println!("gutter texels: {}, filled with dilation: {filled_on}, without: {filled_off}", gutter.len());
    assert_eq!(filled_off, 0, "a plain blur must not write coverage into the gutter");
    let cov = run(DilateMode::Coverage);
    let filled_cov = gutter.iter().filter(|&&i| !outside(&cov.blurred, i)).count();
    assert_eq!(filled_cov, 0, "the coverage blur leaves the gutter outside (the final pass normalises)");
    assert!(filled_on as f64 >= 0.95 * gutter.len() as f64, "dilation filled only {filled_on} of {}", gutter.len());
    // Filled values are real light, not black: mean of filled gutter ≈ mean of their covered neighbours.
    let mean = |m: &[f32], idx: &[usize]| idx.iter().map(|&i| m[i * 4] as f64).sum::<f64>() / idx.len().max(1) as f64;
    let neighbours: Vec<usize> = gutter
        .iter()
        .flat_map(|&i| [i - 1, i + 1, i - size, i + size])
        .filter(|&j| !outside(&on.unblurred, j))
        .collect();
    let (g, nb) = (mean(&on.blurred, &gutter), mean(&on.unblurred, &neighbours));
    println!("mean red: filled gutter {g:.4}, covered neighbours {nb:.4}");
    assert!((g - nb).abs() < 0.25 * nb.max(1e-3), "dilated gutter {g} is far from its neighbours {nb}");
}
