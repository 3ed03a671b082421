//! Texture space against screen space (`dermis sweep --paths`): each diffusion path —
//! texture space at each preset, culled and unculled, and the screen-space peer — at the
//! bench's views and several output sizes: the frame's GPU time, the diffusion's own time,
//! and, where the truth of that view and size is in the cache, the image's error against it.
//! Which one wins, in time at equal error, as the view closes in and the image grows.

use std::fmt::Write as _;
use std::path::Path;

use super::{compare_with_truth, median};
use crate::truth::compare::{box_mask, heat_map, rel_l2_masked, silhouette_mask, ImageError, SILHOUETTE_BAND};
use crate::truth::Truth;
use dermis::error::{Error, Result};
use dermis::gpu::Context;
use dermis::renderer::{FrameOptions, Renderer, Target};
use dermis::scene::{Diffusion, Quality, Scene, View, PRESETS};

/// One diffusion path.
#[derive(Clone, Debug)]
pub struct DiffusionPath {
    /// Its name in the tables ("texture default culled", "screen default 25").
    pub name: String,
    /// The quality it runs.
    pub quality: Quality,
}

/// What one (view, size, path) measured.
#[derive(Clone, Debug)]
pub struct PathMeasured {
    /// The view.
    pub view: View,
    /// Output side, pixels (square).
    pub size: u32,
    /// The path's name.
    pub path: String,
    /// "texture" or "screen".
    pub diffusion: &'static str,
    /// Whole-frame GPU time, ms (median, every pass run).
    pub frame_ms: f64,
    /// The diffusion's own passes, ms: the light-map blur, or the two screen passes and the
    /// composite.
    pub diffusion_ms: f64,
    /// The final pass (plain, or writing the screen G-buffer), ms.
    pub final_ms: f64,
    /// Pixels the head covers in the image (the screen passes' work).
    pub skin_pixels: usize,
    /// The image's error against the truth, where the cache holds one.
    pub error: Option<ImageError>,
    /// Relative L2 over the silhouette band alone
    /// (`truth::compare::silhouette_mask`, [`SILHOUETTE_BAND`]).
    pub silhouette: Option<f64>,
    /// Relative L2 over the region the run names (`--region`), e.g. the backlit ear.
    pub region: Option<f64>,
}

/// The paths whose per-pixel error [`run`] keeps for the heat maps: texture space's
/// `default` preset culled, and the screen-space peer at the same maps and 25 taps.
pub const HEAT_MAP_PATHS: [&str; 2] = ["texture default culled", "screen default 25"];

/// One heat map of relative error (RGB8, white at 20 %) of a [`HEAT_MAP_PATHS`] path.
#[derive(Clone, Debug)]
pub struct HeatMap {
    /// The view.
    pub view: View,
    /// Output side, pixels.
    pub size: u32,
    /// The path's name.
    pub path: String,
    /// RGB8, size × size, top row first.
    pub rgb8: Vec<u8>,
}

/// The paths: texture space at each preset, unculled and culled; screen space with the
/// `default` preset's light and shadow maps (its irradiance still comes from the
/// texture-lighting pass) at 25 and 17 taps and at 25 without the follow-surface weighting
/// ("flat"), and with the `fast` and `high` presets' maps at 25 taps.
pub fn paths() -> Vec<DiffusionPath> {
    let base = Quality::default();
    let mut out = vec![];
    for p in PRESETS {
        let q = base.preset(p).expect("a preset");
        for culling in [false, true] {
            out.push(DiffusionPath {
                name: format!("texture {p}{}", if culling { " culled" } else { "" }),
                quality: Quality { culling, ..q },
            });
        }
    }
    for (p, taps, follow) in [("default", 25, true), ("default", 17, true), ("default", 25, false), ("fast", 25, true)]
    {
        let q = base.preset(p).expect("a preset");
        out.push(DiffusionPath {
            name: format!("screen {p} {taps}{}", if follow { "" } else { " flat" }),
            quality: Quality { diffusion: Diffusion::Screen, screen_taps: taps, screen_follow_surface: follow, ..q },
        });
    }
    out
}

/// Runs every path at every (view, size) on `base` (its mesh, material and lights).
/// `truth(scene)` gives the truth of a scene when there is one (the study never computes
/// one); `region` ([x0, y0, x1, y1], fractions of the image, y down) is a box whose error is
/// measured apart. `progress` after each measurement. Returns the measurements and, where
/// there is a truth, the [`HEAT_MAP_PATHS`]' heat maps.
#[allow(clippy::too_many_arguments)]
pub fn run(
    ctx: &Context,
    base: &Scene,
    views: &[View],
    sizes: &[u32],
    repeats: usize,
    region: Option<[f64; 4]>,
    truth: &dyn Fn(&Scene) -> Option<Truth>,
    mut progress: impl FnMut(&PathMeasured),
) -> Result<(Vec<PathMeasured>, Vec<HeatMap>)> {
    let (mut out, mut heat) = (vec![], vec![]);
    for &view in views {
        for &size in sizes {
            let mut scene = base.clone();
            scene.output = [size, size];
            scene.set_view(view);
            let t = truth(&scene);
            let band = ((SILHOUETTE_BAND * size as f64).round() as u32).max(1);
            let masks = t.as_ref().map(|t| (silhouette_mask(t, band), region.map(|r| box_mask(t, r))));
            for p in paths() {
                let mut s = scene.clone();
                s.quality = p.quality;
                let mut r = Renderer::new(ctx, &s)?;
                let (mut error, mut silhouette, mut in_region) = (None, None, None);
                if let (Some(t), Some((band_mask, region_mask))) = (&t, &masks) {
                    let c = compare_with_truth(&mut r, &s, t)?;
                    error = Some(c.error);
                    silhouette = rel_l2_masked(t, &c.diffuse, band_mask);
                    in_region = region_mask.as_ref().and_then(|m| rel_l2_masked(t, &c.diffuse, m));
                    if HEAT_MAP_PATHS.contains(&p.name.as_str()) {
                        heat.push(HeatMap { view, size, path: p.name.clone(), rgb8: heat_map(t, &c.relative, 0.2) });
                    }
                }
                let full = FrameOptions { force_full: true, ..FrameOptions::default() };
                r.render(&s, &full)?;
                let (mut frame, mut diff, mut fin) = (vec![], vec![], vec![]);
                for _ in 0..repeats.max(1) {
                    let tm = r.render(&s, &full)?;
                    frame.push(tm.total_ms());
                    diff.push(tm.sum("blur") + tm.sum("screen"));
                    fin.push(tm.sum("final"));
                }
                let (_, _, _, depth) = r.read(Target::FinalDepth)?;
                let m = PathMeasured {
                    view,
                    size,
                    path: p.name.clone(),
                    diffusion: p.quality.diffusion.name(),
                    frame_ms: median(frame),
                    diffusion_ms: median(diff),
                    final_ms: median(fin),
                    skin_pixels: depth.iter().filter(|z| **z < 1.0).count(),
                    error,
                    silhouette,
                    region: in_region,
                };
                progress(&m);
                out.push(m);
            }
        }
    }
    Ok((out, heat))
}

/// CSV of every measurement.
pub fn csv(ms: &[PathMeasured]) -> String {
    let mut s = String::from(
        "view,size,path,diffusion,frame_ms,diffusion_ms,final_ms,skin_pixels,image_rel_l2,image_p99,image_flip,\
         silhouette_rel_l2,region_rel_l2\n",
    );
    for m in ms {
        let e = |f: fn(&ImageError) -> f64| m.error.as_ref().map_or(f64::NAN, f);
        writeln!(
            s,
            "{},{},{},{},{:.3},{:.3},{:.3},{},{:.6},{:.5},{:.5},{:.6},{:.6}",
            m.view.name(),
            m.size,
            m.path,
            m.diffusion,
            m.frame_ms,
            m.diffusion_ms,
            m.final_ms,
            m.skin_pixels,
            e(|e| e.rel_l2_all),
            e(|e| e.p99),
            e(|e| e.flip.unwrap_or(f64::NAN)),
            m.silhouette.unwrap_or(f64::NAN),
            m.region.unwrap_or(f64::NAN)
        )
        .expect("writing to a String");
    }
    s
}

/// Reads back what [`csv`] wrote.
pub fn from_csv(text: &str) -> Result<Vec<PathMeasured>> {
    let mut out = vec![];
    for (n, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let bad = || Error::invalid("paths csv", format!("line {}", n + 1));
        if f.len() < 11 {
            return Err(bad());
        }
        let num = |i: usize| f[i].parse::<f64>().map_err(|_| bad());
        let l2 = num(8)?;
        out.push(PathMeasured {
            view: View::parse(f[0]).ok_or_else(bad)?,
            size: f[1].parse().map_err(|_| bad())?,
            path: f[2].to_string(),
            diffusion: if f[3] == "screen" { "screen" } else { "texture" },
            frame_ms: num(4)?,
            diffusion_ms: num(5)?,
            final_ms: num(6)?,
            skin_pixels: f[7].parse().map_err(|_| bad())?,
            error: (!l2.is_nan()).then(|| ImageError {
                rel_l2_all: l2,
                p99: num(9).unwrap_or(f64::NAN),
                flip: num(10).ok(),
                ..ImageError::default()
            }),
            // The two masked errors came in a later round: older files have no such columns.
            silhouette: f.get(11).and_then(|v| v.parse::<f64>().ok()).filter(|v| !v.is_nan()),
            region: f.get(12).and_then(|v| v.parse::<f64>().ok()).filter(|v| !v.is_nan()),
        });
    }
    Ok(out)
}

/// Markdown: per view, one row per path and columns per size (frame ms, and the error where
/// measured); then the crossover lines.
pub fn markdown(ms: &[PathMeasured], machine: &str) -> String {
    let mut s = format!("Machine: {machine}. Frame = every pass, GPU timestamps, median.\n\n");
    let mut sizes: Vec<u32> = ms.iter().map(|m| m.size).collect();
    sizes.sort();
    sizes.dedup();
    let mut views: Vec<View> = vec![];
    for m in ms {
        if !views.contains(&m.view) {
            views.push(m.view);
        }
    }
    for v in views {
        let _ = writeln!(s, "#### view {}\n", v.name());
        let mut head = String::from("| path |");
        let mut rule = String::from("|---|");
        for sz in &sizes {
            let _ = write!(head, " {sz}² frame ms | {sz}² diffusion ms | {sz}² error |");
            rule.push_str("---:|---:|---:|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        let mut names: Vec<&str> = vec![];
        for m in ms.iter().filter(|m| m.view == v) {
            if !names.contains(&m.path.as_str()) {
                names.push(&m.path);
            }
        }
        for name in names {
            let _ = write!(s, "| {name} |");
            for sz in &sizes {
                match ms.iter().find(|m| m.view == v && m.size == *sz && m.path == name) {
                    Some(m) => {
                        let e = m.error.map_or("—".to_string(), |e| format!("{:.2} %", e.rel_l2_all * 100.0));
                        let _ = write!(s, " {:.1} | {:.1} | {e} |", m.frame_ms, m.diffusion_ms);
                    }
                    None => s.push_str(" | | |"),
                }
            }
            s.push('\n');
        }
        s.push('\n');
        let masked: Vec<&PathMeasured> =
            ms.iter().filter(|m| m.view == v && (m.silhouette.is_some() || m.region.is_some())).collect();
        if !masked.is_empty() {
            let _ = writeln!(
                s,
                "Where the error lies (relative L2): the whole head, the silhouette band (skin within \
                 {:.2} % of the width of the background) and the run's region:\n",
                SILHOUETTE_BAND * 100.0
            );
            let _ = writeln!(s, "| path | size | whole | silhouette | region |\n|---|---:|---:|---:|---:|");
            let pct = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{:.2} %", v * 100.0));
            for m in masked {
                let _ = writeln!(
                    s,
                    "| {} | {}² | {} | {} | {} |",
                    m.path,
                    m.size,
                    pct(m.error.map(|e| e.rel_l2_all)),
                    pct(m.silhouette),
                    pct(m.region)
                );
            }
            s.push('\n');
        }
    }
    s
}

/// Time against error at one size: a panel per view, texture paths as circles (filled:
/// culled), screen paths as triangles, each labelled.
pub fn plot(ms: &[PathMeasured], size: u32, path: &Path, title: &str) -> Result<()> {
    use plotters::prelude::*;
    super::register_font()?;
    let pts: Vec<&PathMeasured> = ms.iter().filter(|m| m.size == size && m.error.is_some()).collect();
    if pts.is_empty() {
        return Err(Error::invalid("plot", format!("no measurement at {size}² has an error (no truth)")));
    }
    let mut views: Vec<View> = vec![];
    for m in &pts {
        if !views.contains(&m.view) {
            views.push(m.view);
        }
    }
    let cols = views.len().min(3) as u32;
    let rows = (views.len() as u32).div_ceil(cols);
    // At least 1000 pixels wide, so that a single panel keeps the whole title.
    let (w, h) = ((520 * cols).max(1000), 420 * rows + 40);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let err = |e: plotters::drawing::DrawingAreaErrorKind<_>| Error::invalid("plot", format!("{e:?}"));
        let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
        let panels = root.split_evenly((rows as usize, cols as usize));
        for (v, area) in views.iter().zip(panels.iter()) {
            let here: Vec<&&PathMeasured> = pts.iter().filter(|m| m.view == *v).collect();
            let tmax = here.iter().map(|m| m.frame_ms).fold(0.0f64, f64::max);
            let e = |m: &PathMeasured| m.error.map_or(0.0, |e| e.rel_l2_all * 100.0);
            let (emin, emax) = here.iter().fold((f64::MAX, 0.0f64), |(a, b), m| (a.min(e(m)), b.max(e(m))));
            let mut chart = ChartBuilder::on(area)
                .caption(format!("view {}", v.name()), ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(38)
                .y_label_area_size(55)
                .build_cartesian_2d(0.0..tmax * 1.15, (emin * 0.9)..(emax * 1.1))
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("frame GPU time (ms)")
                .y_desc("image rel. L2 (%)")
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(err)?;
            for m in &here {
                let at = (m.frame_ms, e(m));
                let screen = m.diffusion == "screen";
                let color = if screen {
                    RGBColor(200, 30, 30)
                } else if m.path.contains("fast") {
                    RGBColor(30, 120, 30)
                } else if m.path.contains("high") {
                    RGBColor(20, 20, 20)
                } else {
                    RGBColor(30, 60, 200)
                };
                let marker = if screen {
                    TriangleMarker::new(at, 7, color.filled()).into_dyn()
                } else if m.path.contains("culled") {
                    Circle::new(at, 5, color.filled()).into_dyn()
                } else {
                    Circle::new(at, 5, color.stroke_width(2)).into_dyn()
                };
                let label = m.path.replace("texture ", "").replace("culled", "c");
                chart
                    .draw_series([marker, Text::new(label, (at.0, at.1), ("sans-serif", 12)).into_dyn()])
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    dermis::image_io::save_png_atomic(path, w, h, image::ColorType::Rgb8, &buf)
}
