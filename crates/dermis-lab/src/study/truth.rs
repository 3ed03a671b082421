//! The sweep against the ground truth (`dermis sweep --truth`): every quality knob, not
//! only the blur's, measured by the error of the final image against the truth of the
//! same scene (crate::truth), beside the kernel-only error against the light map's own
//! convolution, the frame's GPU time and the memory.
//!
//! The grid is one factor at a time around the `default` preset (light-map size, shadow
//! map, PCF grid and radius, dilation, culling and its margin, fp16/fp32), a kernel grid
//! (uniform, profile, sog × taps × passes at two light-map sizes), the presets and the
//! paper's own setting, the floor of texture-space diffusion at each light-map size (a
//! converged kernel and shadows), and the decomposition of the default preset's error.

use std::fmt::Write as _;
use std::path::Path;

use super::{blur_error, compare_with_truth, kernel_name, median, reference, Reference};
use crate::truth::compare::ImageError;
use crate::truth::Truth;
use dermis::error::{Error, Result};
use dermis::gpu::Context;
use dermis::renderer::{FrameOptions, Renderer};
use dermis::scene::{DilateMode, KernelKind, LightMapFilter, Quality, Scene, PRESETS};

/// One row of the grid.
#[derive(Clone, Debug)]
pub struct Row {
    /// What the row varies ("preset", "kernel", "light map", ...), every group it is in.
    pub groups: Vec<&'static str>,
    /// Marks: preset names, "paper", "floor 1024", "converged kernel", ...
    pub marks: Vec<String>,
    /// The quality it runs.
    pub quality: Quality,
}

/// What one row measured.
#[derive(Clone, Debug)]
pub struct Measured {
    /// The row.
    pub row: Row,
    /// The image's error against the truth.
    pub image: ImageError,
    /// Kernel-only error (mean relative L2 of R, G, B against the light map's own
    /// convolution; culling off).
    pub kernel_l2: f64,
    /// GPU time of the whole frame, ms (median; every pass run).
    pub frame_ms: f64,
    /// GPU memory dermis allocated (bytes).
    pub memory: u64,
    /// On the Pareto front of (image rel. L2, frame time).
    pub pareto: bool,
    /// Relative L2 of the diffuse image over the shadow-edge band (skin pixels within
    /// 3 px at 512² of a shadow's edge in the truth, `compare::shadow_edge_mask`).
    pub shadow_edge: Option<f64>,
    /// Relative L2 over the silhouette band (`compare::silhouette_mask`).
    pub silhouette: Option<f64>,
}

/// The most taps a blur table holds: the converged kernel.
const CONVERGED_TAPS: u32 = dermis::kernel::MAX_TAPS as u32;

/// Converged settings per factor, for the floor and the decomposition.
fn converge_kernel(q: Quality) -> Quality {
    Quality { kernel: KernelKind::Profile, blur_taps: CONVERGED_TAPS, blur_passes: 1, ..q }
}
fn converge_light_map(q: Quality) -> Quality {
    Quality { light_map: 2048, ..q }
}
fn converge_shadows(q: Quality) -> Quality {
    // The offset and the footprint stay at their defaults (see the "shadow filter" rows).
    Quality { shadow_map: 4096, pcf_grid: 4, pcf_radius: 0.75, ..q }
}
fn converge_precision(q: Quality) -> Quality {
    Quality { fp32_light_map: true, ..q }
}

/// The grid (quick: fewer kernel rows and sizes).
pub fn grid(quick: bool) -> Vec<Row> {
    let base = Quality::default();
    let mut rows: Vec<Row> = vec![];
    let mut add = |group: &'static str, mark: Option<String>, q: Quality| {
        if let Some(r) = rows.iter_mut().find(|r| r.quality == q) {
            if !r.groups.contains(&group) {
                r.groups.push(group);
            }
            r.marks.extend(mark);
        } else {
            rows.push(Row { groups: vec![group], marks: mark.into_iter().collect(), quality: q });
        }
    };
    for p in PRESETS {
        add("preset", Some(p.to_string()), base.preset(p).expect("a preset"));
    }
    add("preset", Some("paper".into()), Quality { culling: base.culling, ..Quality::seed_blur() });
    // The screen-space peer (Jimenez 2015) on each preset's light and shadow maps.
    for p in PRESETS {
        let q = base.preset(p).expect("a preset");
        add("screen", Some(format!("screen {p}")), Quality { diffusion: dermis::scene::Diffusion::Screen, ..q });
    }
    add("screen", None, Quality { diffusion: dermis::scene::Diffusion::Screen, screen_taps: 17, ..base });
    add("screen", None, Quality { diffusion: dermis::scene::Diffusion::Screen, screen_follow_surface: false, ..base });
    // The blur: kernel, taps, passes.
    let sizes: &[u32] = if quick { &[512] } else { &[512, 1024] };
    let taps: &[u32] = if quick { &[8, 32] } else { &[8, 16, 32] };
    for &light_map in sizes {
        for kernel in [KernelKind::Uniform, KernelKind::Profile] {
            for &t in taps {
                for p in [1, 2] {
                    add("kernel", None, Quality { light_map, kernel, blur_taps: t, blur_passes: p, ..base });
                }
            }
        }
        for t in if quick { &[5u32, 13][..] } else { &[5, 9, 13][..] } {
            add("kernel", None, Quality { light_map, kernel: KernelKind::Sog, blur_taps: *t, blur_passes: 1, ..base });
        }
    }
    // Light-map size, with the default kernel and with a converged one (the floor).
    let maps: &[u32] = if quick { &[256, 512, 1024] } else { &[256, 512, 1024, 2048] };
    for &light_map in maps {
        add("light map", None, Quality { light_map, ..base });
        add(
            "floor",
            Some(format!("floor {light_map}")),
            converge_precision(converge_shadows(converge_kernel(Quality { light_map, ..base }))),
        );
    }
    for shadow_map in [512, 1024, 2048, 4096] {
        add("shadow map", None, Quality { shadow_map, ..base });
    }
    for shadow_normal_offset in [0.25, 0.5, 1.0, 3.0] {
        add("shadow offset", None, Quality { shadow_normal_offset, ..base });
    }
    for row in shadow_rows(base) {
        add("shadow filter", None, row);
    }
    for pcf_grid in [1, 2, 3, 5] {
        add("pcf", None, Quality { pcf_grid, ..base });
    }
    for pcf_radius in [0.5, 3.0] {
        add("pcf", None, Quality { pcf_radius, ..base });
    }
    for dilate in [DilateMode::Coverage, DilateMode::Slides, DilateMode::Off] {
        add("dilation", None, Quality { dilate, ..base });
    }
    add("culling", None, Quality { culling: false, ..base });
    for cull_margin in [0.0, 0.5, 1.0, 2.0] {
        add("culling", None, Quality { culling: true, cull_margin, ..base });
    }
    add("precision", None, Quality { fp32_light_map: false, ..base });
    add("precision", None, converge_precision(base));
    // The decomposition: one factor at a time to its converged value.
    add("decomposition", Some("converged kernel".into()), converge_kernel(base));
    add("decomposition", Some("converged light map".into()), converge_light_map(base));
    add("decomposition", Some("converged shadows".into()), converge_shadows(base));
    add(
        "decomposition",
        Some("all converged".into()),
        converge_precision(converge_shadows(converge_light_map(converge_kernel(base)))),
    );
    rows
}

/// The shadow lookup's rows around `base`: the normal offset point sampled and read
/// bilinearly (the old lookup), the footprint average alone, the receiver plane alone, and
/// both at several offsets, footprints and shadow-map sizes, through `base`'s light-map
/// filter; then `base` through the other filter, at its light map and at 768² and 1024².
pub fn shadow_rows(base: Quality) -> Vec<Quality> {
    let mut v = vec![];
    let oldest = Quality {
        shadow_footprint: 0.0,
        receiver_plane: false,
        shadow_normal_offset: 1.5,
        light_map_filter: LightMapFilter::Bilinear,
        ..base
    };
    v.push(oldest);
    let old = Quality { light_map_filter: base.light_map_filter, ..oldest };
    v.push(old);
    v.push(Quality { shadow_footprint: 1.0, ..old });
    for off in [0.0, 0.25, 0.5, 1.0] {
        v.push(Quality { receiver_plane: true, shadow_normal_offset: off, ..old });
        v.push(Quality { receiver_plane: true, shadow_normal_offset: off, shadow_footprint: 1.0, ..old });
    }
    for fp in [0.5, 2.0] {
        v.push(Quality { receiver_plane: true, shadow_normal_offset: 0.25, shadow_footprint: fp, ..old });
    }
    for shadow_map in [1024, 4096] {
        v.push(Quality { shadow_map, ..old });
        v.push(Quality { shadow_map, receiver_plane: true, shadow_normal_offset: 0.25, shadow_footprint: 1.0, ..old });
    }
    for filter in [LightMapFilter::Bilinear, LightMapFilter::Bicubic] {
        for light_map in [base.light_map, 768, 1024] {
            v.push(Quality { light_map_filter: filter, light_map, ..base });
        }
    }
    v.dedup();
    v
}

/// The shadow study's grid (`dermis sweep --truth --shadows`): the presets and
/// [`shadow_rows`] around the default one.
pub fn shadow_grid() -> Vec<Row> {
    let base = Quality::default();
    let mut rows: Vec<Row> = PRESETS
        .iter()
        .map(|p| Row { groups: vec!["preset"], marks: vec![p.to_string()], quality: base.preset(p).expect("a preset") })
        .collect();
    for q in shadow_rows(base) {
        match rows.iter_mut().find(|r| r.quality == q) {
            Some(r) => r.groups.push("shadow filter"),
            None => rows.push(Row { groups: vec!["shadow filter"], marks: vec![], quality: q }),
        }
    }
    rows
}

/// What the unblurred light map depends on: light map, shadow map, PCF grid, PCF radius and
/// normal offset (bits), fp32.
type UnblurredKey = (u32, u32, u32, u32, u32, bool, u32, bool);

/// The key of the unblurred light map a quality produces (the kernel-only reference).
fn unblurred_key(q: &Quality) -> UnblurredKey {
    (
        q.light_map,
        q.shadow_map,
        q.pcf_grid,
        q.pcf_radius.to_bits(),
        q.shadow_normal_offset.to_bits(),
        q.fp32_light_map,
        q.shadow_footprint.to_bits(),
        q.receiver_plane,
    )
}

/// Runs the grid on `base` (its mesh, material, lights, camera and output) against
/// `truth`. `progress(i, m)` after each row.
pub fn run(
    ctx: &Context,
    base: &Scene,
    truth: &Truth,
    rows: &[Row],
    samples: usize,
    repeats: usize,
    mut progress: impl FnMut(usize, &Measured),
) -> Result<Vec<Measured>> {
    let mut refs: Vec<(UnblurredKey, Reference)> = vec![];
    let mut out = vec![];
    let band = band_px(truth);
    let edge_mask = crate::truth::compare::shadow_edge_mask(truth, band);
    let silhouette_mask = crate::truth::compare::silhouette_mask(truth, band);
    for (i, row) in rows.iter().enumerate() {
        let mut scene = base.clone();
        scene.quality = row.quality;
        let mut r = Renderer::new(ctx, &scene)?;
        let memory = ctx.allocated_bytes().unwrap_or(0);
        // The image against the truth, as a user renders it (culling as the row says).
        let c = compare_with_truth(&mut r, &scene, truth)?;
        let screen = scene.quality.diffusion == dermis::scene::Diffusion::Screen;
        // The kernel-only error: the same frame's blur against its own unblurred map (none
        // for the screen-space peer: it does not blur the light map).
        let mut plain = scene.clone();
        plain.quality.culling = false;
        let key = unblurred_key(&plain.quality);
        if !refs.iter().any(|(k, _)| *k == key) {
            refs.push((key, reference(&mut r, &plain, samples, 0x5eed)?));
        }
        let reference = &refs.iter().find(|(k, _)| *k == key).expect("made above").1;
        r.render(&plain, &FrameOptions { force_full: true, ..FrameOptions::default() })?;
        let kernel = if screen { [f64::NAN; 3] } else { blur_error(&r, reference)?.0 };
        // Time: every pass run, culling as the row says.
        let full = FrameOptions { force_full: true, ..FrameOptions::default() };
        r.render(&scene, &full)?;
        let mut frame = vec![];
        for _ in 0..repeats.max(1) {
            frame.push(r.render(&scene, &full)?.total_ms());
        }
        let m = Measured {
            row: row.clone(),
            image: c.error,
            kernel_l2: kernel.iter().sum::<f64>() / 3.0,
            frame_ms: median(frame),
            memory,
            pareto: false,
            shadow_edge: crate::truth::compare::rel_l2_masked(truth, &c.diffuse, &edge_mask),
            silhouette: crate::truth::compare::rel_l2_masked(truth, &c.diffuse, &silhouette_mask),
        };
        progress(i, &m);
        out.push(m);
    }
    let front = super::pareto(&out.iter().map(|m| (m.image.rel_l2_all, m.frame_ms)).collect::<Vec<_>>());
    for (m, p) in out.iter_mut().zip(front) {
        m.pareto = p;
    }
    Ok(out)
}

/// The bands' half-width in pixels: 3 at 512² (`compare::SILHOUETTE_BAND`).
pub fn band_px(t: &Truth) -> u32 {
    (crate::truth::compare::SILHOUETTE_BAND * t.width as f64).round().max(1.0) as u32
}

/// The shadow lookup's settings in a few words.
fn shadow_words(q: &Quality) -> String {
    format!(
        "off {}{} fp {} {}",
        q.shadow_normal_offset,
        if q.receiver_plane { " rpdb" } else { "" },
        q.shadow_footprint,
        q.light_map_filter.name()
    )
}

/// A row's settings in a few words.
pub fn describe(q: &Quality) -> String {
    if q.diffusion == dermis::scene::Diffusion::Screen {
        return format!(
            "screen {} taps{} lm {}{} sm {} {} pcf {}/{}",
            q.screen_taps,
            if q.screen_follow_surface { "" } else { " flat" },
            q.light_map,
            if q.fp32_light_map { " fp32" } else { "" },
            q.shadow_map,
            shadow_words(q),
            q.pcf_grid,
            q.pcf_radius
        );
    }
    format!(
        "lm {}{} {} {}x{} sm {} {} pcf {}/{} {} {}",
        q.light_map,
        if q.fp32_light_map { " fp32" } else { "" },
        kernel_name(q.kernel),
        q.blur_taps,
        q.blur_passes,
        q.shadow_map,
        shadow_words(q),
        q.pcf_grid,
        q.pcf_radius,
        q.dilate.name(),
        if q.culling { format!("cull {}", q.cull_margin) } else { "no cull".into() }
    )
}

/// CSV of every row.
pub fn csv(ms: &[Measured]) -> String {
    let mut s = String::from(
        "groups,marks,light_map,fp32,kernel,taps,passes,shadow_map,shadow_normal_offset,pcf_grid,pcf_radius,dilate,culling,cull_margin,\
         image_rel_l2,image_rel_l2_r,image_rel_l2_g,image_rel_l2_b,image_p99,image_flip,kernel_rel_l2,frame_ms,memory_bytes,pareto,\
         diffusion,screen_taps,screen_follow_surface,shadow_footprint,receiver_plane,image_shadow_edge,image_silhouette,\
         light_map_filter\n",
    );
    for m in ms {
        let q = &m.row.quality;
        let e = &m.image;
        writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.5},{:.5},{:.6},{:.3},{},{},{},{},{},{},{},{:.6},{:.6},{}",
            m.row.groups.join(";"),
            m.row.marks.join(";"),
            q.light_map,
            q.fp32_light_map,
            q.kernel.name(),
            q.blur_taps,
            q.blur_passes,
            q.shadow_map,
            q.shadow_normal_offset,
            q.pcf_grid,
            q.pcf_radius,
            q.dilate.name(),
            q.culling,
            q.cull_margin,
            e.rel_l2_all,
            e.rel_l2[0],
            e.rel_l2[1],
            e.rel_l2[2],
            e.p99,
            e.flip.unwrap_or(f64::NAN),
            m.kernel_l2,
            m.frame_ms,
            m.memory,
            m.pareto,
            q.diffusion.name(),
            q.screen_taps,
            q.screen_follow_surface,
            q.shadow_footprint,
            q.receiver_plane,
            m.shadow_edge.unwrap_or(f64::NAN),
            m.silhouette.unwrap_or(f64::NAN),
            q.light_map_filter.name()
        )
        .expect("writing to a String");
    }
    s
}

/// Reads back what [`csv`] wrote (to re-plot or re-tabulate a saved sweep).
pub fn from_csv(text: &str) -> Result<Vec<Measured>> {
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        head.iter().position(|h| *h == name).ok_or_else(|| Error::invalid("sweep csv", format!("no column {name}")))
    };
    let names = [
        "groups",
        "marks",
        "light_map",
        "fp32",
        "kernel",
        "taps",
        "passes",
        "shadow_map",
        "shadow_normal_offset",
        "pcf_grid",
        "pcf_radius",
        "dilate",
        "culling",
        "cull_margin",
        "image_rel_l2",
        "image_rel_l2_r",
        "image_rel_l2_g",
        "image_rel_l2_b",
        "image_p99",
        "image_flip",
        "kernel_rel_l2",
        "frame_ms",
        "memory_bytes",
        "pareto",
    ];
    let idx: Vec<usize> = names.iter().map(|n| col(n)).collect::<Result<_>>()?;
    let mut out = vec![];
    for (n, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let bad = |what: &str| Error::invalid("sweep csv", format!("line {}: bad {what}", n + 2));
        let get = |k: usize| f.get(idx[k]).copied().ok_or_else(|| bad(names[k]));
        let num = |k: usize| get(k)?.parse::<f64>().map_err(|_| bad(names[k]));
        let opt = |name: &str| head.iter().position(|h| *h == name).and_then(|i| f.get(i)).copied();
        let opt_num = |name: &str| opt(name).and_then(|v| v.parse::<f64>().ok()).filter(|v| !v.is_nan());
        let group = |g: &str| -> &'static str {
            [
                "preset",
                "kernel",
                "light map",
                "floor",
                "shadow map",
                "shadow offset",
                "shadow filter",
                "pcf",
                "dilation",
                "culling",
                "precision",
                "decomposition",
                "screen",
            ]
            .into_iter()
            .find(|k| *k == g)
            .unwrap_or("other")
        };
        let pick = |names: &[(&'static str, KernelKind)], v: &str| names.iter().find(|(k, _)| *k == v).map(|x| x.1);
        let kernel = pick(&KernelKind::NAMES, get(4)?).ok_or_else(|| bad("kernel"))?;
        let dilate = DilateMode::NAMES
            .iter()
            .find(|(k, _)| *k == get(11).unwrap_or(""))
            .map(|x| x.1)
            .ok_or_else(|| bad("dilate"))?;
        let quality = Quality {
            light_map: num(2)? as u32,
            fp32_light_map: get(3)? == "true",
            kernel,
            blur_taps: num(5)? as u32,
            blur_passes: num(6)? as u32,
            shadow_map: num(7)? as u32,
            shadow_normal_offset: num(8)? as f32,
            pcf_grid: num(9)? as u32,
            pcf_radius: num(10)? as f32,
            dilate,
            culling: get(12)? == "true",
            cull_margin: num(13)? as f32,
            // Columns added with the screen-space peer; older CSVs lack them.
            diffusion: match head.iter().position(|h| *h == "diffusion").and_then(|i| f.get(i)) {
                Some(&"screen") => dermis::scene::Diffusion::Screen,
                _ => dermis::scene::Diffusion::Texture,
            },
            screen_taps: head
                .iter()
                .position(|h| *h == "screen_taps")
                .and_then(|i| f.get(i))
                .and_then(|v| v.parse().ok())
                .unwrap_or(dermis::scene::DEFAULT_SCREEN_TAPS),
            screen_follow_surface: !matches!(
                head.iter().position(|h| *h == "screen_follow_surface").and_then(|i| f.get(i)),
                Some(&"false")
            ),
            // Columns added with the footprint-averaged shadow lookup; older CSVs lack them
            // (and ran the normal offset, point sampled).
            shadow_footprint: opt("shadow_footprint").and_then(|v| v.parse().ok()).unwrap_or(0.0),
            receiver_plane: opt("receiver_plane") == Some("true"),
            // Added with the light map's B-spline; older CSVs read it bilinearly.
            light_map_filter: match opt("light_map_filter") {
                Some("bicubic") => LightMapFilter::Bicubic,
                _ => LightMapFilter::Bilinear,
            },
            ..Quality::default()
        };
        let flip = num(19)?;
        out.push(Measured {
            row: Row {
                groups: get(0)?.split(';').filter(|g| !g.is_empty()).map(group).collect(),
                marks: get(1)?.split(';').filter(|m| !m.is_empty()).map(String::from).collect(),
                quality,
            },
            image: ImageError {
                rel_l2: [num(15)?, num(16)?, num(17)?],
                rel_l2_all: num(14)?,
                p99: num(18)?,
                flip: (!flip.is_nan()).then_some(flip),
                pixels: 0,
            },
            kernel_l2: num(20)?,
            frame_ms: num(21)?,
            memory: num(22)? as u64,
            pareto: get(23)? == "true",
            shadow_edge: opt_num("image_shadow_edge"),
            silhouette: opt_num("image_silhouette"),
        });
    }
    Ok(out)
}

/// Markdown table sorted by frame time, the Pareto front in bold, marks named.
pub fn markdown(ms: &[Measured], machine: &str, truth_seconds: f64) -> String {
    let mut v: Vec<&Measured> = ms.iter().collect();
    v.sort_by(|a, b| a.frame_ms.total_cmp(&b.frame_ms));
    let mut s = format!(
        "Machine: {machine}. Image error of the final image against the ground truth (truth: {truth_seconds:.0} s \
         on the CPU), over the skin pixels; kernel-only error against the light map's own convolution; time is \
         the frame's GPU time with every pass run.\n\n"
    );
    s.push_str(
        "| settings | marks | image rel. L2 | shadow edges | silhouette | p99 | ꟻLIP | kernel-only | frame ms | MiB | Pareto |\n",
    );
    s.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
    for m in v {
        let b = if m.pareto { "**" } else { "" };
        writeln!(
            s,
            "| {} | {} | {b}{:.4}{b} | {:.4} | {:.4} | {:.3} | {:.4} | {:.4} | {b}{:.1}{b} | {:.0} | {} |",
            describe(&m.row.quality),
            m.row.marks.join(", "),
            m.image.rel_l2_all,
            m.shadow_edge.unwrap_or(f64::NAN),
            m.silhouette.unwrap_or(f64::NAN),
            m.image.p99,
            m.image.flip.unwrap_or(f64::NAN),
            m.kernel_l2,
            m.frame_ms,
            m.memory as f64 / (1 << 20) as f64,
            if m.pareto { "yes" } else { "" }
        )
        .expect("writing to a String");
    }
    s
}

fn marked<'a>(ms: &'a [Measured], mark: &str) -> Option<&'a Measured> {
    ms.iter().find(|m| m.row.marks.iter().any(|k| k == mark))
}

/// The default preset's error taken apart: each factor converged alone, and all of them.
/// Errors of independent sources add in quadrature, so a factor's share is
/// (e_default² − e_converged²) / e_default²; what is left with everything converged is the
/// part no knob removes (seams, the per-vertex stretch, the parameterisation).
pub fn decomposition(ms: &[Measured]) -> String {
    let Some(d) = marked(ms, "default") else {
        return "no default preset row\n".into();
    };
    let e0 = d.image.rel_l2_all;
    let mut s = format!(
        "Default preset: image rel. L2 {e0:.4} (p99 {:.3}, ꟻLIP {:.4}).\n\n| converged | rel. L2 | share of e² |\n|---|---:|---:|\n",
        d.image.p99,
        d.image.flip.unwrap_or(f64::NAN)
    );
    for name in ["converged kernel", "converged light map", "converged shadows", "all converged"] {
        if let Some(m) = marked(ms, name) {
            let e = m.image.rel_l2_all;
            let share = if name == "all converged" { e * e / (e0 * e0) } else { (e0 * e0 - e * e) / (e0 * e0) };
            let label = if name == "all converged" { "all (what is left)" } else { name };
            writeln!(s, "| {label} | {e:.4} | {:.0} % |", share * 100.0).expect("writing to a String");
        }
    }
    s
}

/// PNG plot: image error (log) against frame time, groups coloured, presets and the
/// paper's setting labelled, the Pareto front joined.
pub fn plot(ms: &[Measured], path: &Path, title: &str) -> Result<()> {
    use plotters::prelude::*;
    super::register_font()?;
    let (w, h) = (1000u32, 650u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let err = |e: plotters::drawing::DrawingAreaErrorKind<_>| Error::invalid("plot", format!("{e:?}"));
        let tmax = ms.iter().map(|m| m.frame_ms).fold(0.0f64, f64::max);
        let (emin, emax) =
            ms.iter().fold((f64::MAX, 0.0f64), |(a, b), m| (a.min(m.image.rel_l2_all), b.max(m.image.rel_l2_all)));
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..tmax * 1.1, (emin * 0.9).log10()..(emax * 1.1).log10())
            .map_err(err)?;
        // A log axis drawn on log10 values: plotters labels a log axis only at powers of ten,
        // and the errors here span less than one decade.
        chart
            .configure_mesh()
            .x_desc("frame GPU time (ms)")
            .y_desc("image relative L2 against the truth (log)")
            .y_labels(10)
            .y_label_formatter(&|v| format!("{:.2} %", 10f64.powf(*v) * 100.0))
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(err)?;
        let groups: [(&str, RGBColor); 12] = [
            ("screen", RGBColor(200, 0, 120)),
            ("shadow offset", RGBColor(0, 100, 0)),
            ("shadow filter", RGBColor(120, 60, 200)),
            ("kernel", BLUE),
            ("light map", RED),
            ("floor", BLACK),
            ("shadow map", GREEN),
            ("pcf", CYAN),
            ("dilation", MAGENTA),
            ("culling", RGBColor(255, 140, 0)),
            ("precision", RGBColor(128, 128, 128)),
            ("decomposition", RGBColor(140, 70, 20)),
        ];
        for (g, color) in groups {
            chart
                .draw_series(
                    ms.iter()
                        .filter(|m| m.row.groups[0] == g)
                        .map(|m| Circle::new((m.frame_ms, m.image.rel_l2_all.log10()), 4, color.filled())),
                )
                .map_err(err)?
                .label(g)
                .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
        }
        for m in ms.iter().filter(|m| m.row.groups.contains(&"preset")) {
            let name: Vec<&str> = m
                .row
                .marks
                .iter()
                .filter(|k| PRESETS.contains(&k.as_str()) || *k == "paper")
                .map(|k| k.as_str())
                .collect();
            let at = (m.frame_ms, m.image.rel_l2_all.log10());
            chart
                .draw_series([
                    Cross::new(at, 7, BLACK.stroke_width(2)).into_dyn(),
                    Text::new(name.join("/"), at, ("sans-serif", 15)).into_dyn(),
                ])
                .map_err(err)?;
        }
        // The lookup before the receiver plane and the footprint, at the default preset.
        for m in ms.iter().filter(|m| {
            let q = &m.row.quality;
            m.row.groups.contains(&"shadow filter")
                && !q.receiver_plane
                && q.shadow_footprint == 0.0
                && q.light_map_filter == LightMapFilter::Bilinear
                && q.shadow_map == 2048
        }) {
            let at = (m.frame_ms, m.image.rel_l2_all.log10());
            chart
                .draw_series([
                    Cross::new(at, 7, RGBColor(120, 60, 200).stroke_width(2)).into_dyn(),
                    Text::new("default, old lookup", at, ("sans-serif", 15)).into_dyn(),
                ])
                .map_err(err)?;
        }
        let front = ms.iter().filter(|m| m.pareto).map(|m| (m.frame_ms, m.image.rel_l2_all.log10())).collect();
        super::finish_plot(&root, &mut chart, front, 14)?;
    }
    dermis::image_io::save_png_atomic(path, w, h, image::ColorType::Rgb8, &buf)
}
