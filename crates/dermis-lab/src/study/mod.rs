//! The accuracy study: what accuracy costs in time. `dermis sweep` runs a grid of quality
//! knobs on a scene, measures each setting's blur against the float64 reference
//! convolution with d'Eon's profile (`reference::convolution`), and reports error against
//! GPU time, with the Pareto front.
//!
//! Error is measured on a seeded random sample of covered light-map texels (the reference
//! is a brute-force convolution; the sample keeps it to seconds), per channel:
//! relative L2 = sqrt(Σ (gpu − ref)² / Σ ref²), and the max error relative to the largest
//! reference value. Both the GPU blur and the reference start from the same unblurred
//! light map of the same frame, so the shadow map and lighting knobs do not enter the error.

pub mod paths;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::reference::convolution::{convolve, ConvolutionInput};
use dermis::error::{Error, Result};
use dermis::gpu::Context;
use dermis::kernel::taps::SplitMix64;
use dermis::renderer::{FrameOptions, Renderer, Target};
use dermis::scene::{KernelKind, Quality, Scene, PRESETS};

/// One setting of the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// Light-map side.
    pub light_map: u32,
    /// Taps per pass.
    pub taps: u32,
    /// Passes.
    pub passes: u32,
    /// Kernel shape.
    pub kernel: KernelKind,
    /// RGBA32F light maps instead of RGBA16F.
    pub fp32: bool,
}

/// What one setting measured.
#[derive(Clone, Debug)]
pub struct Measurement {
    /// The setting.
    pub setting: Setting,
    /// Relative L2 error per channel.
    pub rel_l2: [f64; 3],
    /// Max error relative to the largest reference value, per channel.
    pub max_err: [f64; 3],
    /// GPU time of the blur passes, ms (median of repeats).
    pub blur_ms: f64,
    /// GPU time of the whole frame, ms (median of repeats).
    pub frame_ms: f64,
    /// GPU memory dermis allocated for this setting (bytes).
    pub memory: u64,
    /// On the Pareto front of (mean relative L2, blur time).
    pub pareto: bool,
}

/// The preset a blur setting is (`fast`, `default`, `high`), or `paper` (the seed's
/// uniform 16 taps in two passes at 1024²), if any: the sweep's outputs mark these.
pub fn preset_of(s: &Setting) -> Option<&'static str> {
    let same = |q: Quality| {
        (q.light_map, q.blur_taps, q.blur_passes, q.kernel, false) == (s.light_map, s.taps, s.passes, s.kernel, s.fp32)
    };
    let base = Quality::default();
    PRESETS
        .iter()
        .copied()
        .find(|p| base.preset(p).is_some_and(same))
        .or_else(|| same(Quality::seed_blur()).then_some("paper"))
}

impl Measurement {
    /// Mean of the three channels' relative L2 errors.
    pub fn error(&self) -> f64 {
        self.rel_l2.iter().sum::<f64>() / 3.0
    }
}

/// The default grid: both kernels × taps {8, 12, 16, 24, 32} × passes {1, 2, 3} at the
/// scene's light-map size and half of it.
pub fn default_grid(scene: &Scene, quick: bool) -> Vec<Setting> {
    let sizes = if quick {
        vec![scene.quality.light_map / 2]
    } else {
        vec![scene.quality.light_map / 2, scene.quality.light_map]
    };
    let taps: &[u32] = if quick { &[8, 16, 32] } else { &[8, 12, 16, 24, 32] };
    let passes: &[u32] = if quick { &[1, 2] } else { &[1, 2, 3] };
    let mut v = vec![];
    for &light_map in &sizes {
        for kernel in [KernelKind::Uniform, KernelKind::Profile] {
            for &t in taps {
                for &p in passes {
                    v.push(Setting { light_map: light_map.max(16), taps: t, passes: p, kernel, fp32: false });
                }
            }
        }
        // The peer: taps per 1-D pass (it always runs its 18 passes).
        let sog_taps: &[u32] = if quick { &[5, 9] } else { &[5, 7, 9, 13] };
        for &t in sog_taps {
            v.push(Setting { light_map: light_map.max(16), taps: t, passes: 1, kernel: KernelKind::Sog, fp32: false });
        }
        // fp32 light maps, for the settings the presets and the paper use.
        for (taps, passes, kernel) in [(16, 1, KernelKind::Profile), (16, 2, KernelKind::Uniform)] {
            v.push(Setting { light_map: light_map.max(16), taps, passes, kernel, fp32: true });
        }
    }
    // Every preset and the paper's setting, whatever the scene's light map, so that each
    // output marks them.
    let base = Quality::default();
    let named = PRESETS.iter().filter_map(|p| base.preset(p)).chain([Quality::seed_blur()]);
    for q in named {
        let st =
            Setting { light_map: q.light_map, taps: q.blur_taps, passes: q.blur_passes, kernel: q.kernel, fp32: false };
        if !v.contains(&st) {
            v.push(st);
        }
    }
    v
}

pub mod backlit;
pub mod truth;

/// The reference for one light-map size: sample texels and their reference values.
pub(crate) struct Reference {
    texels: Vec<usize>,
    values: Vec<[f64; 3]>,
}

/// `base` with a setting's knobs (culling off: the error is the blur's alone).
fn scene_for(base: &Scene, s: &Setting) -> Scene {
    let mut scene = base.clone();
    scene.quality.light_map = s.light_map;
    scene.quality.blur_taps = s.taps;
    scene.quality.blur_passes = s.passes;
    scene.quality.kernel = s.kernel;
    scene.quality.fp32_light_map = s.fp32;
    scene.quality.culling = false;
    scene
}

/// Renders `scene` unblurred and returns the reference at `samples` seeded covered texels.
pub(crate) fn reference(r: &mut Renderer, scene: &Scene, samples: usize, seed: u64) -> Result<Reference> {
    let mut plain = scene.clone();
    plain.quality.blur_passes = 0;
    r.render(&plain, &FrameOptions::default())?;
    let (_, _, _, light) = r.read(Target::LightMapA)?;
    let (_, _, _, stretch) = r.read(Target::Stretch)?;
    let covered: Vec<usize> = (0..light.len() / 4).filter(|&t| light[t * 4 + 3] < 1.0 && stretch[t] > 0.0).collect();
    if covered.is_empty() {
        return Err(Error::invalid("sweep", "the light map covers no texel"));
    }
    let mut rng = SplitMix64(seed);
    let texels: Vec<usize> =
        (0..samples.min(covered.len())).map(|_| covered[(rng.next_u64() % covered.len() as u64) as usize]).collect();
    let k = &scene.material.kernel_size_map;
    let input = ConvolutionInput {
        light: &light,
        size: scene.quality.light_map,
        stretch: &stretch,
        kernel: (&k.bytes, k.width, k.height),
        mm_per_unit: scene.mm_per_unit as f64,
        sub: 1,
    };
    let values = convolve(&input, &texels);
    Ok(Reference { texels, values })
}

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs the grid. `samples` covered texels per light-map size carry the error; `repeats`
/// frames per setting give the median time. `progress` is called after each setting.
pub fn run(
    ctx: &Context,
    base: &Scene,
    grid: &[Setting],
    samples: usize,
    repeats: usize,
    mut progress: impl FnMut(usize, &Measurement),
) -> Result<Vec<Measurement>> {
    let mut out = vec![];
    let mut refs: Vec<(u32, Reference)> = vec![];
    for (i, s) in grid.iter().enumerate() {
        let scene = scene_for(base, s);
        let mut r = Renderer::new(ctx, &scene)?;
        let memory = ctx.allocated_bytes().unwrap_or(0);
        if !refs.iter().any(|(size, _)| *size == s.light_map) {
            refs.push((s.light_map, reference(&mut r, &scene, samples, 0x5eed)?));
        }
        let reference = &refs.iter().find(|(size, _)| *size == s.light_map).expect("made above").1;
        let full = FrameOptions { force_full: true, ..FrameOptions::default() };
        let (mut blur, mut frame) = (vec![], vec![]);
        r.render(&scene, &full)?; // warm-up
        for _ in 0..repeats.max(1) {
            let t = r.render(&scene, &full)?;
            blur.push(t.sum("blur"));
            frame.push(t.total_ms());
        }
        let (rel_l2, max_err) = blur_error(&r, reference)?;
        let m = Measurement {
            setting: *s,
            rel_l2,
            max_err,
            blur_ms: median(blur),
            frame_ms: median(frame),
            memory,
            pareto: false,
        };
        progress(i, &m);
        out.push(m);
    }
    mark_pareto(&mut out);
    Ok(out)
}

/// The last frame's blurred light map against the reference: relative L2 and max error
/// per channel.
pub(crate) fn blur_error(r: &Renderer, reference: &Reference) -> Result<([f64; 3], [f64; 3])> {
    let (_, _, _, blurred) = r.read(Target::Blurred)?;
    check_finite("blurred light map", &blurred)?;
    let (mut num, mut den, mut mx, mut top) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
    for (&t, want) in reference.texels.iter().zip(&reference.values) {
        let cov = (1.0 - blurred[t * 4 + 3] as f64).max(1e-6);
        for c in 0..3 {
            let got = blurred[t * 4 + c] as f64 / cov;
            let d = got - want[c];
            num[c] += d * d;
            den[c] += want[c] * want[c];
            mx[c] = mx[c].max(d.abs());
            top[c] = top[c].max(want[c].abs());
        }
    }
    Ok(([0, 1, 2].map(|c| (num[c] / den[c].max(1e-30)).sqrt()), [0, 1, 2].map(|c| mx[c] / top[c].max(1e-30))))
}

/// Marks the settings no other setting beats in both error and blur time.
pub fn mark_pareto(ms: &mut [Measurement]) {
    let front = pareto(&ms.iter().map(|m| (m.error(), m.blur_ms)).collect::<Vec<_>>());
    for (m, p) in ms.iter_mut().zip(front) {
        m.pareto = p;
    }
}

/// For each (error, time) point: whether no other point is at least as good in both and
/// better in one.
pub(crate) fn pareto(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .enumerate()
        .map(|(i, &(e, t))| {
            !points.iter().enumerate().any(|(j, &(e2, t2))| j != i && e2 <= e && t2 <= t && (e2 < e || t2 < t))
        })
        .collect()
}

pub(crate) fn kernel_name(k: KernelKind) -> &'static str {
    match k {
        KernelKind::Uniform => "uniform",
        KernelKind::Profile => "profile",
        KernelKind::Sog => "sog (peer)",
    }
}

/// CSV of every measurement.
pub fn csv(ms: &[Measurement]) -> String {
    let mut s = String::from("light_map,fp32,taps,passes,kernel,rel_l2_r,rel_l2_g,rel_l2_b,rel_l2_mean,max_err_r,max_err_g,max_err_b,blur_ms,frame_ms,memory_bytes,pareto,preset\n");
    for m in ms {
        let st = &m.setting;
        writeln!(
            s,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.3},{:.3},{},{},{}",
            st.light_map,
            st.fp32,
            st.taps,
            st.passes,
            kernel_name(st.kernel),
            m.rel_l2[0],
            m.rel_l2[1],
            m.rel_l2[2],
            m.error(),
            m.max_err[0],
            m.max_err[1],
            m.max_err[2],
            m.blur_ms,
            m.frame_ms,
            m.memory,
            m.pareto,
            preset_of(st).unwrap_or("")
        )
        .unwrap();
    }
    s
}

/// Markdown table, sorted by blur time, the Pareto front in bold.
pub fn markdown(ms: &[Measurement], machine: &str) -> String {
    let mut v: Vec<&Measurement> = ms.iter().collect();
    v.sort_by(|a, b| a.blur_ms.total_cmp(&b.blur_ms));
    let mut s = format!(
        "Machine: {machine}. Error against the float64 reference (d'Eon's profile), per channel; time is GPU time.\n\n"
    );
    s.push_str("| light map | taps | passes | kernel | rel. L2 (R/G/B) | mean | max err (R) | blur ms | frame ms | MiB | Pareto | preset |\n");
    s.push_str("|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---|---|\n");
    for m in v {
        let st = &m.setting;
        let b = if m.pareto { "**" } else { "" };
        writeln!(
            s,
            "| {}{} | {} | {} | {} | {:.3}/{:.3}/{:.3} | {b}{:.4}{b} | {:.3} | {b}{:.1}{b} | {:.1} | {:.0} | {} | {} |",
            st.light_map,
            if st.fp32 { " fp32" } else { "" },
            st.taps,
            st.passes,
            kernel_name(st.kernel),
            m.rel_l2[0],
            m.rel_l2[1],
            m.rel_l2[2],
            m.error(),
            m.max_err[0],
            m.blur_ms,
            m.frame_ms,
            m.memory as f64 / (1 << 20) as f64,
            if m.pareto { "yes" } else { "" },
            preset_of(st).map_or(String::new(), |p| format!("**{p}**"))
        )
        .unwrap();
    }
    s
}

/// The end of every error-against-time plot: the Pareto front (sorted by time) joined, the
/// legend, and the drawing presented.
pub(crate) fn finish_plot<'a, DB, X, Y>(
    root: &plotters::drawing::DrawingArea<DB, plotters::coord::Shift>,
    chart: &mut plotters::chart::ChartContext<'a, DB, plotters::coord::cartesian::Cartesian2d<X, Y>>,
    mut front: Vec<(f64, f64)>,
    legend_font: u32,
) -> Result<()>
where
    DB: plotters::backend::DrawingBackend + 'a,
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    use plotters::prelude::*;
    let err = |e: plotters::drawing::DrawingAreaErrorKind<DB::ErrorType>| Error::invalid("plot", format!("{e:?}"));
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(front, BLACK.stroke_width(2)))
        .map_err(err)?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], BLACK));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", legend_font))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Font for plot labels (Debian's fonts-dejavu-core); plots are skipped without it.
const FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Registers the plots' label font once per process (plots are skipped without it).
pub(crate) fn register_font() -> Result<()> {
    static DONE: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    DONE.get_or_init(|| {
        let font = std::fs::read(FONT).map_err(|e| format!("{e} (apt-get install fonts-dejavu-core)"))?;
        let font: &'static [u8] = Box::leak(font.into_boxed_slice());
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, font)
            .map_err(|_| "not a usable font".to_string())
    })
    .clone()
    .map_err(|e| Error::asset(FONT, e))
}

/// PNG plot of error (log) against blur time, the Pareto front joined.
pub fn plot(ms: &[Measurement], path: &Path, title: &str) -> Result<()> {
    use plotters::prelude::*;
    register_font()?;
    let (w, h) = (900u32, 600u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let tmax = ms.iter().map(|m| m.blur_ms).fold(0.0f64, f64::max);
        let (emin, emax) = ms.iter().fold((f64::MAX, 0.0f64), |(a, b), m| (a.min(m.error()), b.max(m.error())));
        let err = |e: plotters::drawing::DrawingAreaErrorKind<_>| Error::invalid("plot", format!("{e:?}"));
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..tmax * 1.1, (emin * 0.8..emax * 1.25).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("blur GPU time (ms)")
            .y_desc("relative L2 error (mean of R, G, B)")
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(err)?;
        for (kernel, color) in [(KernelKind::Uniform, BLUE), (KernelKind::Profile, RED), (KernelKind::Sog, GREEN)] {
            chart
                .draw_series(
                    ms.iter()
                        .filter(|m| m.setting.kernel == kernel)
                        .map(|m| Circle::new((m.blur_ms, m.error()), 4, color.filled())),
                )
                .map_err(err)?
                .label(format!("{} kernel", kernel_name(kernel)))
                .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
        }
        // The presets and the paper's setting: a ring and the name.
        let marked: Vec<(f64, f64, &str)> =
            ms.iter().filter_map(|m| preset_of(&m.setting).map(|p| (m.blur_ms, m.error(), p))).collect();
        chart
            .draw_series(marked.iter().map(|&(t, e, _)| Circle::new((t, e), 8, BLACK.stroke_width(2))))
            .map_err(err)?
            .label("preset (fast, default, high) or the paper's")
            .legend(|(x, y)| Circle::new((x, y), 6, BLACK.stroke_width(2)));
        chart
            .draw_series(marked.iter().map(|&(t, e, p)| {
                EmptyElement::at((t, e)) + Text::new(p.to_string(), (10, -20), ("sans-serif", 15).into_font())
            }))
            .map_err(err)?;
        let front = ms.iter().filter(|m| m.pareto).map(|m| (m.blur_ms, m.error())).collect();
        finish_plot(&root, &mut chart, front, 15)?;
    }
    dermis::renderer::save_png_atomic(path, w, h, image::ColorType::Rgb8, &buf)
}

/// Error heat map of one setting: |gpu − reference| / reference at every sampled texel,
/// splatted 3×3 onto the light map (black: not sampled), red channel.
pub fn heat_map(ctx: &Context, base: &Scene, setting: Setting, samples: usize, path: &Path) -> Result<PathBuf> {
    let scene = scene_for(base, &setting);
    let mut r = Renderer::new(ctx, &scene)?;
    let Reference { texels, values: want } = reference(&mut r, &scene, samples, 0x4ea7)?;
    r.render(&scene, &FrameOptions { force_full: true, ..FrameOptions::default() })?;
    let (_, _, _, blurred) = r.read(Target::Blurred)?;
    let n = setting.light_map as usize;
    let mut px = vec![0u8; n * n * 3];
    for (&t, w) in texels.iter().zip(&want) {
        let cov = (1.0 - blurred[t * 4 + 3] as f64).max(1e-6);
        let rel = ((blurred[t * 4] as f64 / cov - w[0]).abs() / w[0].abs().max(1e-3)).min(1.0);
        // 0 → dark blue, 5 % → yellow, >= 10 % → white.
        let v = (rel / 0.1).min(1.0);
        let c = [
            (255.0 * (v * 2.0).min(1.0)) as u8,
            (255.0 * (v * 2.0 - 0.5).clamp(0.0, 1.0)) as u8,
            (80.0 + 175.0 * (v * 2.0 - 1.0).clamp(0.0, 1.0)) as u8,
        ];
        let (x, y) = ((t % n) as i64, (t / n) as i64);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (sx, sy) = (x + dx, y + dy);
                if sx >= 0 && sy >= 0 && (sx as usize) < n && (sy as usize) < n {
                    let i = (sy as usize * n + sx as usize) * 3;
                    px[i..i + 3].copy_from_slice(&c);
                }
            }
        }
    }
    dermis::renderer::save_png_atomic(path, n as u32, n as u32, image::ColorType::Rgb8, &px)?;
    Ok(path.to_path_buf())
}

/// The GPU path's image of `scene` against its truth.
pub struct TruthComparison {
    /// The figures.
    pub error: crate::truth::compare::ImageError,
    /// Per-pixel relative diffuse error.
    pub relative: Vec<f32>,
    /// The GPU's linear diffuse radiance at the truth's pixels (0 off the skin).
    pub diffuse: Vec<[f32; 3]>,
    /// Per-pixel ꟻLIP.
    pub flip: Vec<f32>,
    /// The GPU's final image, RGB8.
    pub gpu_rgb8: Vec<u8>,
    /// The truth's full image, tone-mapped, RGB8 (background: the GPU's clear).
    pub truth_rgb8: Vec<u8>,
}

/// Renders `scene` with `r` as configured (its quality, culling and all) and measures the
/// image against `truth` (crate::truth::compare).
pub fn compare_with_truth(r: &mut Renderer, scene: &Scene, truth: &crate::truth::Truth) -> Result<TruthComparison> {
    use crate::truth::{compare, output};
    if scene.output != [truth.width, truth.height] {
        return Err(Error::invalid(
            "truth",
            format!("the truth is {}×{}, the scene renders {:?}", truth.width, truth.height, scene.output),
        ));
    }
    r.render(scene, &FrameOptions::default())?;
    let gpu = if scene.quality.diffusion == dermis::scene::Diffusion::Screen {
        // The image's own diffusion: the blurred irradiance at each pixel, times the truth's
        // albedo there (as the light map's is), 0 where the GPU drew no skin.
        let (_, _, _, e) = r.read(Target::ScreenBlurred)?;
        let (_, _, _, z) = r.read(Target::ScreenDepth)?;
        check_finite("screen-space irradiance", &e)?;
        compare::diffuse_from_image(truth, &e, &z)
    } else {
        let (size, _, _, blurred) = r.read(Target::Blurred)?;
        check_finite("blurred light map", &blurred)?;
        compare::diffuse_from_light_map(truth, &blurred, size, scene.quality.light_map_filter)
    };
    let (_, _, rgba) = r.read_final_rgba8()?;
    let gpu_rgb8: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    let truth_rgb8 = output::encode_rgb8(truth, &truth.full, scene.exposure as f64, background_rgb8());
    let flip = compare::flip_map(truth, &truth_rgb8, &gpu_rgb8);
    let (error, relative) = compare::compare(truth, &gpu, Some(&flip));
    Ok(TruthComparison { error, relative, diffuse: gpu, flip, gpu_rgb8, truth_rgb8 })
}

/// The renderer's own final image off the head: its clear, as the bytes of the UNORM
/// target. The truth's images get the same background.
pub fn background_rgb8() -> [u8; 3] {
    let c = dermis::renderer::CLEAR_COLOR;
    [0, 1, 2].map(|i| dermis::color::unorm8(c[i]))
}

/// Fails on a NaN or an infinity in a GPU output.
pub fn check_finite(what: &'static str, v: &[f32]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(Error::invalid(what, format!("value {i} is {} (not finite)", v[i]))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_grid_holds_and_marks_the_presets() {
        let scene = Scene::builtin_default().unwrap();
        for quick in [true, false] {
            let grid = default_grid(&scene, quick);
            let mut marked: Vec<&str> = grid.iter().filter_map(preset_of).collect();
            marked.sort();
            assert_eq!(marked, ["default", "fast", "high", "paper"], "quick {quick}");
        }
        let fp32 = Setting { light_map: 512, taps: 16, passes: 1, kernel: KernelKind::Profile, fp32: true };
        assert_eq!(preset_of(&fp32), None, "an fp32 light map is no preset");
    }
}
