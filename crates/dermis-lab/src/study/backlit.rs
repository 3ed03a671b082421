//! The backlit look, measured from the final images: where the transmitted light lands,
//! how bright the ear glows, and how much of the rim light outlines creases.
//!
//! Three GPU renders of one scene: as is, without transmittance, and without the rim light.
//! Their differences are the transmitted light and the rim light per pixel (display-linear:
//! the sRGB-decoded tone-mapped output). Each pixel's surface point comes from a camera ray
//! cast through the mesh (the ground truth's ray caster), and the geometry there from ray
//! casts too ([`dermis::scene::bake::geometry`]: the inward thickness along −N, exact at the point,
//! and the openness within 20 mm), not from the maps the GPU path reads.

use std::path::Path;

use glam::{DMat4, DVec3, DVec4, Vec3};

use crate::truth::surface::Surface;
use dermis::error::{Error, Result};
use dermis::gpu::Context;
use dermis::renderer::{FrameOptions, Renderer};
use dermis::scene::bake::geometry::{inward_thickness_at, openness_at};
use dermis::scene::Scene;

/// Thin parts: the inward thickness below this, mm (ears, nostril wings).
pub const THIN_MM: f64 = 15.0;
/// Thick parts: above this, mm (the skull, the face), where no light should come through.
pub const THICK_MM: f64 = 30.0;
/// Creases: openness below this (a fifth of the cosine-weighted hemisphere closed within
/// 20 mm: the eyelids' and lips' lines, the nostrils, the concha; the silhouettes are above 0.95).
pub const CREASE_OPENNESS: f64 = 0.8;

/// The figures of one scene.
#[derive(Clone, Debug, Default)]
pub struct BacklitFigures {
    /// Pixels that see the mesh.
    pub skin_pixels: usize,
    /// Share of the transmitted light (summed display-linear RGB) on pixels thinner than
    /// [`THIN_MM`], between, and thicker than [`THICK_MM`].
    pub transmitted_share: [f64; 3],
    /// The transmitted light summed over the image (display-linear RGB).
    pub transmitted_total: f64,
    /// Share of the transmitted light on pixels thicker than [`THICK_MM`] that lie farther
    /// than the blur's reach from every pixel thinner than [`THIN_MM`]: light through thick
    /// parts, not light from a thin part that the subsurface blur carried next to it.
    pub transmitted_thick_beyond_reach: f64,
    /// Pixels counted in [`BacklitFigures::transmitted_thick_beyond_reach`] that gained
    /// anything (any channel, 8-bit).
    pub thick_pixels_gaining: usize,
    /// Pixels of the ear (within the ear sphere, thinner than [`THICK_MM`]).
    pub ear_pixels: usize,
    /// Mean red gain from transmittance over the ear's pixels, in 8-bit output steps.
    pub ear_red_gain: f64,
    /// 90th percentile of that gain over the ear's pixels, 8-bit steps.
    pub ear_red_gain_p90: f64,
    /// Share of the rim light (summed display-linear RGB) on crease pixels (openness below
    /// [`CREASE_OPENNESS`]).
    pub rim_in_creases: f64,
    /// Share of the skin pixels that are creases.
    pub crease_pixels: f64,
    /// The rim light summed over the image.
    pub rim_total: f64,
    /// Share of the rim light by openness, in tenths (0–0.1, …, 0.9–1).
    pub rim_by_openness: [f64; 10],
    /// Share of the transmitted light within the ear sphere.
    pub transmitted_on_ear: f64,
}

impl std::fmt::Display for BacklitFigures {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.transmitted_share;
        writeln!(
            f,
            "transmitted light: {:.1} % where the body is < {THIN_MM} mm thick, {:.1} % at {THIN_MM}–{THICK_MM} mm, \
             {:.2} % above {THICK_MM} mm (total {:.1})",
            100.0 * s[0],
            100.0 * s[1],
            100.0 * s[2],
            self.transmitted_total
        )?;
        writeln!(
            f,
            "ear: {} pixels, mean red gain {:.1}/255 (90th percentile {:.1}/255)",
            self.ear_pixels, self.ear_red_gain, self.ear_red_gain_p90
        )?;
        writeln!(
            f,
            "transmitted light above {THICK_MM} mm beyond the blur's reach of thin parts: {:.3} % ({} pixels gain)",
            100.0 * self.transmitted_thick_beyond_reach,
            self.thick_pixels_gaining
        )?;
        writeln!(f, "transmitted light on the ear: {:.1} %", 100.0 * self.transmitted_on_ear)?;
        let h: Vec<String> = self.rim_by_openness.iter().map(|v| format!("{:.1}", 100.0 * v)).collect();
        writeln!(f, "rim light by openness (tenths, %): {}", h.join(" "))?;
        write!(
            f,
            "rim light: {:.1} % of it on creases (openness < {CREASE_OPENNESS}, {:.1} % of the {} skin pixels); total {:.1}",
            100.0 * self.rim_in_creases,
            100.0 * self.crease_pixels,
            self.skin_pixels,
            self.rim_total
        )
    }
}

/// The three renders (RGBA8, sRGB-encoded): as is, without transmittance, without the rim.
pub struct BacklitImages {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// The scene as is.
    pub full: Vec<u8>,
    /// Transmittance off.
    pub no_transmittance: Vec<u8>,
    /// Rim light off.
    pub no_rim: Vec<u8>,
}

/// Renders the three images.
pub fn render(ctx: &Context, scene: &Scene) -> Result<BacklitImages> {
    let mut r = Renderer::new(ctx, scene)?;
    let opts = FrameOptions::default();
    r.render(scene, &opts)?;
    let (width, height, full) = r.read_final_rgba8()?;
    let mut off = scene.clone();
    off.material.transmittance = 0.0;
    r.render(&off, &opts)?;
    let no_transmittance = r.read_final_rgba8()?.2;
    let mut no_rim_opts = opts;
    no_rim_opts.variant.rim = false;
    r.render(scene, &no_rim_opts)?;
    let no_rim = r.read_final_rgba8()?.2;
    Ok(BacklitImages { width, height, full, no_transmittance, no_rim })
}

/// Per pixel: the inward thickness (mm), the openness and the surface point, or `None` off
/// the mesh.
pub type PixelGeometry = Option<(f64, f64, DVec3)>;

/// Per pixel: the surface's inward thickness (mm) and openness, None off the mesh.
pub fn pixel_geometry(scene: &Scene, width: u32, height: u32) -> Vec<PixelGeometry> {
    let surface = Surface::new(scene);
    let s = scene.mm_per_unit as f64;
    let inv: DMat4 = scene.camera.view_proj(width as f32 / height.max(1) as f32).as_dmat4().inverse();
    let mut out = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let ndc = |z: f64| {
                let p = inv
                    * DVec4::new(
                        (x as f64 + 0.5) / width as f64 * 2.0 - 1.0,
                        (y as f64 + 0.5) / height as f64 * 2.0 - 1.0,
                        z,
                        1.0,
                    );
                p.truncate() / p.w * s
            };
            let (a, b) = (ndc(0.0), ndc(1.0));
            let hit = (b - a).try_normalize().and_then(|d| surface.tracer.closest(a, d, 0.0, (b - a).length()));
            out.push(hit.map(|h| {
                let p = surface.point(h.tri, h.bary);
                (
                    inward_thickness_at(&surface.tracer, p.pos, p.normal),
                    openness_at(&surface.tracer, p.pos, p.normal),
                    p.pos / s,
                )
            }));
        }
    }
    out
}

fn lin(b: u8) -> f64 {
    dermis::color::srgb_decode(b as f64 / 255.0)
}

/// The figures from the renders and the per-pixel geometry; `ear`: centre and radius of the
/// ear to measure, `reach`: the blur's reach (both in mesh units).
pub fn measure(img: &BacklitImages, geo: &[PixelGeometry], ear: (Vec3, f32), reach: f32) -> BacklitFigures {
    let mut f = BacklitFigures::default();
    let mut by = [0.0f64; 3];
    let (mut rim_crease, mut creases) = (0.0, 0usize);
    let mut ear_gain = vec![];
    for (i, g) in geo.iter().enumerate() {
        let Some((thick, open, pos)) = g else { continue };
        f.skin_pixels += 1;
        let px = i * 4;
        let t: f64 = (0..3).map(|k| (lin(img.full[px + k]) - lin(img.no_transmittance[px + k])).max(0.0)).sum();
        let rim: f64 = (0..3).map(|k| (lin(img.full[px + k]) - lin(img.no_rim[px + k])).max(0.0)).sum();
        let bin = if *thick < THIN_MM {
            0
        } else if *thick <= THICK_MM {
            1
        } else {
            2
        };
        by[bin] += t;
        f.rim_total += rim;
        f.rim_by_openness[((open * 10.0) as usize).min(9)] += rim;
        if *open < CREASE_OPENNESS {
            rim_crease += rim;
            creases += 1;
        }
        if (pos.as_vec3() - ear.0).length() < ear.1 {
            f.transmitted_on_ear += t;
        }
        if (pos.as_vec3() - ear.0).length() < ear.1 && *thick <= THICK_MM {
            ear_gain.push(img.full[px] as f64 - img.no_transmittance[px] as f64);
        }
    }
    // Thick pixels with transmitted light, farther than `reach` from every thin pixel.
    let thin: Vec<DVec3> = geo.iter().flatten().filter(|g| g.0 < THIN_MM).map(|g| g.2).collect();
    let mut beyond = 0.0;
    for (i, g) in geo.iter().enumerate() {
        let Some((thick, _, pos)) = g else { continue };
        let px = i * 4;
        let gain = (0..3).any(|k| img.full[px + k] > img.no_transmittance[px + k]);
        if *thick <= THICK_MM || !gain {
            continue;
        }
        let r2 = (reach as f64).powi(2);
        if thin.iter().all(|q| (*q - *pos).length_squared() > r2) {
            f.thick_pixels_gaining += 1;
            beyond += (0..3).map(|k| (lin(img.full[px + k]) - lin(img.no_transmittance[px + k])).max(0.0)).sum::<f64>();
        }
    }
    f.transmitted_total = by.iter().sum();
    f.transmitted_thick_beyond_reach = beyond / f.transmitted_total.max(1e-30);
    f.transmitted_share = by.map(|v| v / f.transmitted_total.max(1e-30));
    f.transmitted_on_ear /= f.transmitted_total.max(1e-30);
    let rt = f.rim_total.max(1e-30);
    f.rim_by_openness = f.rim_by_openness.map(|v| v / rt);
    f.rim_in_creases = rim_crease / f.rim_total.max(1e-30);
    f.crease_pixels = creases as f64 / f.skin_pixels.max(1) as f64;
    f.ear_pixels = ear_gain.len();
    if !ear_gain.is_empty() {
        f.ear_red_gain = ear_gain.iter().sum::<f64>() / ear_gain.len() as f64;
        ear_gain.sort_by(|a, b| a.total_cmp(b));
        f.ear_red_gain_p90 = ear_gain[(ear_gain.len() * 9 / 10).min(ear_gain.len() - 1)];
    }
    f
}

/// Writes the images one looks at: `final.png`, `no_transmittance.png`,
/// `transmitted_x8.png` (the difference, ×8), `rim_x4.png` (the rim light alone, ×4) and
/// `classes.png` (red: thinner than 15 mm, yellow: 15–30 mm, grey: thicker; blue: creases)
/// and `openness.png` (grey over 0.5..1).
pub fn write_pngs(dir: &Path, prefix: &str, img: &BacklitImages, geo: Option<&[PixelGeometry]>) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::asset(dir, e))?;
    let (w, h) = (img.width, img.height);
    let diff = |a: &[u8], b: &[u8], gain: f64| -> Vec<u8> {
        a.chunks_exact(4)
            .zip(b.chunks_exact(4))
            .flat_map(|(x, y)| {
                let c = |k: usize| ((x[k] as f64 - y[k] as f64).max(0.0) * gain).min(255.0) as u8;
                [c(0), c(1), c(2), 255]
            })
            .collect()
    };
    let mut files: Vec<(String, Vec<u8>)> = vec![
        ("final".into(), img.full.clone()),
        ("no_transmittance".into(), img.no_transmittance.clone()),
        ("transmitted_x8".into(), diff(&img.full, &img.no_transmittance, 8.0)),
        ("rim_x4".into(), diff(&img.full, &img.no_rim, 4.0)),
    ];
    if let Some(geo) = geo {
        let classes = geo
            .iter()
            .flat_map(|g| match g {
                None => [0, 0, 0, 255],
                Some((t, o, _)) => {
                    let base = if *t < THIN_MM {
                        [220, 40, 30]
                    } else if *t <= THICK_MM {
                        [220, 200, 40]
                    } else {
                        [110, 110, 110]
                    };
                    if *o < CREASE_OPENNESS {
                        [base[0] / 3, base[1] / 3, 230, 255]
                    } else {
                        [base[0], base[1], base[2], 255]
                    }
                }
            })
            .collect();
        files.push(("classes".into(), classes));
        // Openness as grey, stretched over 0.5..1 (black: 0.5 or below).
        let open = geo
            .iter()
            .flat_map(|g| match g {
                None => [0, 0, 80, 255],
                Some((_, o, _)) => {
                    let v = (((o - 0.5) / 0.5).clamp(0.0, 1.0) * 255.0) as u8;
                    [v, v, v, 255]
                }
            })
            .collect();
        files.push(("openness".into(), open));
    }
    for (name, px) in files {
        let path = dir.join(format!("{prefix}{name}.png"));
        image::save_buffer(&path, &px, w, h, image::ColorType::Rgba8).map_err(|e| Error::asset(&path, e))?;
    }
    Ok(())
}
