//! How dermis's cost grows with its work: `dermis bench-scale`. One knob at a time is
//! swept from the scene's own settings, and each point times forced-full frames (every pass
//! every frame) per pass, with the GPU memory dermis holds at that setting:
//!
//! - light-map size (texels: 256² … 4096²),
//! - mesh triangles (the scene's mesh subdivided 0–3 times: 4× each),
//! - lights (1–4; the extra ones are unshadowed directional fills),
//! - output size (pixels: 512² … 2048²).
//!
//! Each axis gets a least-squares fit of log time on log size, time ∝ size^k, for the frame
//! and for each pass, so that a user choosing a size for a crowd or a close-up has the
//! slopes. Times are medians of repeats measured in one run.

use std::fmt::Write as _;
use std::path::Path;

use glam::Vec3;

use dermis::error::{Error, Result};
use dermis::gpu::Context;
use dermis::renderer::{FrameOptions, Renderer};
use dermis::scene::{Light, Scene, MAX_LIGHTS};

/// The knob an axis sweeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Light-map texels (and the blur's).
    LightMap,
    /// Mesh triangles.
    Triangles,
    /// Number of lights.
    Lights,
    /// Output pixels.
    Output,
}

impl Axis {
    /// Every axis, in report order.
    pub const ALL: [Axis; 4] = [Axis::LightMap, Axis::Triangles, Axis::Lights, Axis::Output];

    /// What the size counts.
    pub fn unit(self) -> &'static str {
        match self {
            Axis::LightMap => "light-map texels",
            Axis::Triangles => "triangles",
            Axis::Lights => "lights",
            Axis::Output => "output pixels",
        }
    }

    /// Short name for files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Axis::LightMap => "light_map",
            Axis::Triangles => "triangles",
            Axis::Lights => "lights",
            Axis::Output => "output",
        }
    }
}

/// One measured point of an axis.
#[derive(Clone, Debug)]
pub struct Point {
    /// The axis.
    pub axis: Axis,
    /// The size along it (texels, triangles, lights or pixels).
    pub size: f64,
    /// (pass, median ms), in execution order.
    pub passes: Vec<(String, f64)>,
    /// Median whole-frame ms.
    pub frame_ms: f64,
    /// GPU memory dermis held at this setting (bytes, own allocator).
    pub memory: u64,
}

/// The settings of each axis: (size, scene) pairs, built from `base`.
fn settings(base: &Scene, axis: Axis, quick: bool) -> Vec<(f64, Scene)> {
    let mut out = vec![];
    match axis {
        Axis::LightMap => {
            let sides: &[u32] = if quick { &[256, 512, 1024, 2048] } else { &[256, 512, 1024, 2048, 4096] };
            for &n in sides {
                let mut s = base.clone();
                s.quality.light_map = n;
                out.push(((n as f64).powi(2), s));
            }
        }
        Axis::Triangles => {
            let mut mesh = base.mesh.clone();
            for level in 0..if quick { 3 } else { 4 } {
                if level > 0 {
                    mesh = mesh.subdivided();
                }
                let mut s = base.clone();
                s.mesh = mesh.clone();
                out.push((mesh.triangle_count() as f64, s));
            }
        }
        Axis::Lights => {
            for n in 1..=MAX_LIGHTS {
                let mut s = base.clone();
                s.lights.truncate(n);
                while s.lights.len() < n {
                    // Extra fills from around the head, unshadowed.
                    let a = s.lights.len() as f32 * 2.1;
                    s.lights.push(Light::directional(Vec3::new(a.cos(), 0.3, a.sin()), Vec3::splat(0.3), false));
                }
                out.push((n as f64, s));
            }
        }
        Axis::Output => {
            for n in [512u32, 1024, 1536, 2048] {
                let mut s = base.clone();
                s.output = [n, n];
                out.push(((n as f64).powi(2), s));
            }
        }
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Every setting of every axis, for a progress bar.
pub fn point_count(quick: bool) -> usize {
    Axis::ALL
        .iter()
        .map(|a| match a {
            Axis::LightMap => {
                if quick {
                    4
                } else {
                    5
                }
            }
            Axis::Triangles => {
                if quick {
                    3
                } else {
                    4
                }
            }
            Axis::Lights => MAX_LIGHTS,
            Axis::Output => 4,
        })
        .sum()
}

/// Runs every axis; `repeats` forced-full frames per point (after one warm-up frame).
/// `progress` is called after each point.
pub fn run(
    ctx: &Context,
    base: &Scene,
    repeats: usize,
    quick: bool,
    mut progress: impl FnMut(&Point),
) -> Result<Vec<Point>> {
    let full = FrameOptions { force_full: true, ..FrameOptions::default() };
    let mut points = vec![];
    for axis in Axis::ALL {
        for (size, scene) in settings(base, axis, quick) {
            let mut r = Renderer::new(ctx, &scene)?;
            r.render(&scene, &full)?;
            let memory = ctx.allocated_bytes().unwrap_or(0);
            let frames: Vec<_> = (0..repeats.max(1)).map(|_| r.render(&scene, &full)).collect::<Result<_>>()?;
            let passes = frames[0]
                .passes
                .iter()
                .enumerate()
                .map(|(i, (name, _))| (name.clone(), median(frames.iter().map(|f| f.passes[i].1).collect())))
                .collect();
            let p =
                Point { axis, size, passes, frame_ms: median(frames.iter().map(|f| f.total_ms()).collect()), memory };
            progress(&p);
            points.push(p);
        }
    }
    Ok(points)
}

/// Least-squares slope of ln y on ln x: the k of y ∝ x^k.
pub fn exponent(xy: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = xy.iter().filter(|(x, y)| *x > 0.0 && *y > 0.0).map(|(x, y)| (x.ln(), y.ln())).collect();
    let n = pts.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// The passes seen on an axis, in order, with the blur passes summed as "blur".
fn series(points: &[&Point]) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut names: Vec<String> = vec![];
    for p in points {
        for (n, _) in &p.passes {
            let n = group(n);
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    let mut out: Vec<(String, Vec<(f64, f64)>)> = names
        .into_iter()
        .map(|n| {
            let xy = points
                .iter()
                .map(|p| (p.size, p.passes.iter().filter(|(m, _)| group(m) == n).map(|(_, t)| t).sum::<f64>()))
                .collect();
            (n, xy)
        })
        .collect();
    out.push(("frame".into(), points.iter().map(|p| (p.size, p.frame_ms)).collect()));
    out
}

fn group(pass: &str) -> String {
    if pass.starts_with("blur") {
        "blur".into()
    } else {
        pass.to_string()
    }
}

/// Writes `scaling.csv`, `scaling.md` (the points and the fitted exponents) and
/// `scaling.png` (log-log, one panel per axis) into `dir`.
pub fn write(points: &[Point], dir: &Path, device: &str) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.to_path_buf(), source: e })?;
    let mut csv = String::from("axis,size,pass,ms,frame_ms,memory_bytes\n");
    for p in points {
        for (n, t) in &p.passes {
            writeln!(csv, "{},{},{},{:.3},{:.3},{}", p.axis.name(), p.size, n, t, p.frame_ms, p.memory).unwrap();
        }
    }
    let io = |path: &Path, e| Error::Io { path: path.to_path_buf(), source: e };
    let path = dir.join("scaling.csv");
    std::fs::write(&path, csv).map_err(|e| io(&path, e))?;
    let mut md =
        format!("Device: {device}. Forced-full frames, medians; one knob at a time from the scene's settings.\n");
    for axis in Axis::ALL {
        let pts: Vec<&Point> = points.iter().filter(|p| p.axis == axis).collect();
        if pts.is_empty() {
            continue;
        }
        let ser = series(&pts);
        writeln!(md, "\n### {} ({})\n", axis.name(), axis.unit()).unwrap();
        let head: Vec<&str> = ser.iter().map(|s| s.0.as_str()).collect();
        writeln!(md, "| {} | {} ms | GPU memory MB |", axis.unit(), head.join(" ms | ")).unwrap();
        writeln!(md, "|---:|{}---:|", "---:|".repeat(head.len())).unwrap();
        for (i, p) in pts.iter().enumerate() {
            let cells: Vec<String> = ser.iter().map(|s| format!("{:.1}", s.1[i].1)).collect();
            writeln!(md, "| {} | {} | {:.1} |", p.size, cells.join(" | "), p.memory as f64 / 1048576.0).unwrap();
        }
        let ks: Vec<String> = ser.iter().map(|s| format!("{:.2}", exponent(&s.1))).collect();
        let mem: Vec<(f64, f64)> = pts.iter().map(|p| (p.size, p.memory as f64)).collect();
        writeln!(md, "| **k** (time ∝ size^k) | {} | {:.2} |", ks.join(" | "), exponent(&mem)).unwrap();
    }
    let path = dir.join("scaling.md");
    std::fs::write(&path, md).map_err(|e| io(&path, e))?;
    plot(points, &dir.join("scaling.png"))
}

/// Log-log plot, one panel per axis: each pass and the frame against the size.
fn plot(points: &[Point], path: &Path) -> Result<()> {
    use plotters::prelude::*;
    crate::study::register_font()?;
    let (w, h) = (1200u32, 900u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let err = |e: plotters::drawing::DrawingAreaErrorKind<_>| Error::invalid("plot", format!("{e:?}"));
        let panels = root.split_evenly((2, 2));
        let colors = [RED, BLUE, GREEN, MAGENTA, CYAN, BLACK];
        for (axis, panel) in Axis::ALL.iter().zip(panels.iter()) {
            let pts: Vec<&Point> = points.iter().filter(|p| p.axis == *axis).collect();
            if pts.len() < 2 {
                continue;
            }
            let ser = series(&pts);
            let (x0, x1) = (pts[0].size, pts[pts.len() - 1].size);
            let ys = ser.iter().flat_map(|s| s.1.iter().map(|p| p.1)).filter(|y| *y > 0.0);
            let (y0, y1) = ys.fold((f64::MAX, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{} (log-log)", axis.unit()), ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(55)
                .build_cartesian_2d((x0 * 0.9..x1 * 1.1).log_scale(), (y0 * 0.7..y1 * 1.5).log_scale())
                .map_err(err)?;
            let short = |v: &f64| {
                let v = *v;
                if v >= 1e6 {
                    format!("{:.1}M", v / 1e6)
                } else if v >= 1e3 {
                    format!("{:.0}k", v / 1e3)
                } else {
                    format!("{v:.0}")
                }
            };
            chart
                .configure_mesh()
                .x_labels(6)
                .y_labels(6)
                .x_label_formatter(&short)
                .y_label_formatter(&short)
                .light_line_style(WHITE)
                .y_desc("GPU ms")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            for ((name, xy), color) in ser.iter().zip(colors.iter().cycle()) {
                let k = exponent(xy);
                let line: Vec<(f64, f64)> = xy.iter().copied().filter(|p| p.1 > 0.0).collect();
                chart
                    .draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))
                    .map_err(err)?
                    .label(format!("{name} (k = {k:.2})"))
                    .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], color.stroke_width(2)));
                chart.draw_series(line.into_iter().map(|p| Circle::new(p, 3, color.filled()))).map_err(err)?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    dermis::renderer::save_png_atomic(path, w, h, image::ColorType::Rgb8, &buf)
}

#[cfg(test)]
mod tests {
    use super::exponent;

    #[test]
    fn exponent_recovers_a_power_law() {
        let xy: Vec<(f64, f64)> = [1.0, 4.0, 16.0, 64.0].iter().map(|x: &f64| (*x, 3.0 * x.powf(0.75))).collect();
        assert!((exponent(&xy) - 0.75).abs() < 1e-9, "{}", exponent(&xy));
        assert!(exponent(&xy[..1]).is_nan());
    }
}
