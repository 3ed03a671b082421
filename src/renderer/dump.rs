//! `--dump`: each intermediate map as a PNG, the way the slides show them.

use std::path::Path;

use super::{save_png_atomic, Renderer, Target};
use crate::error::{Error, Result};
use crate::scene::Scene;

use crate::color::{srgb_encode_f32, unorm8 as to_u8};

/// Light map to RGB8: irradiance scaled by 1/`white`, sRGB-encoded; outside texels
/// (alpha 1) drawn dark blue so the gutters show.
fn light_to_rgb(data: &[f32], white: f32) -> Vec<u8> {
    data.chunks_exact(4)
        .flat_map(|t| {
            if t[3] >= 1.0 {
                [10, 10, 40]
            } else {
                let cov = (1.0 - t[3]).max(1e-3);
                let e = |c: f32| to_u8(srgb_encode_f32(c / cov / white));
                [e(t[0]), e(t[1]), e(t[2])]
            }
        })
        .collect()
}

impl Renderer {
    /// Renders `scene` and writes `shadow_map.png`, `translucent_shadow_map.png` (with
    /// translucent casters), `light_map.png`, `kernel_size_map.png`,
    /// `blurred_light_map.png`, `stretch_map.png`, `cull_mask.png`, `specular.png` and
    /// `final.png` into `dir`. With two or more blur passes the unblurred map does not survive the frame, so
    /// a frame without blur is rendered first for `light_map.png`.
    pub fn dump(&mut self, scene: &Scene, opts: &super::FrameOptions, dir: &Path) -> Result<Vec<String>> {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.to_path_buf(), source: e })?;
        let mut written = vec![];
        let mut save = |name: &str, w: u32, h: u32, ct: image::ColorType, px: &[u8]| -> Result<()> {
            save_png_atomic(&dir.join(name), w, h, ct, px)?;
            written.push(name.to_string());
            Ok(())
        };
        let (w, h, _, d) = self.read(Target::ShadowMap)?;
        // Depth: near = dark, far/cleared = white, stretched over the used range.
        let used: Vec<f32> = d.iter().copied().filter(|v| *v < 1.0).collect();
        let lo = used.iter().copied().fold(1.0f32, f32::min);
        let hi = used.iter().copied().fold(0.0f32, f32::max).max(lo + 1e-6);
        let px: Vec<u8> =
            d.iter().map(|v| if *v >= 1.0 { 255 } else { to_u8(0.1 + 0.8 * (v - lo) / (hi - lo)) }).collect();
        save("shadow_map.png", w, h, image::ColorType::L8, &px)?;
        if !scene.translucent.is_empty() {
            // What the casters let through (1 − absorbance), as the lighting pass applies it.
            let (w, h, _, d) = self.read(Target::TranslucentShadow)?;
            let px: Vec<u8> = d.chunks_exact(4).flat_map(|t| [t[0], t[1], t[2]].map(|a| to_u8(1.0 - a))).collect();
            save("translucent_shadow_map.png", w, h, image::ColorType::Rgb8, &px)?;
        }

        let white = super::map_view::light_map_white(scene);
        let mut unblurred = scene.clone();
        unblurred.quality.blur_passes = 0;
        self.render(&unblurred, opts)?;
        let (w, h, _, d) = self.read(Target::LightMapA)?;
        save("light_map.png", w, h, image::ColorType::Rgb8, &light_to_rgb(&d, white))?;
        self.render(scene, opts)?;
        let (w, h, _, d) = self.read(Target::Blurred)?;
        save("blurred_light_map.png", w, h, image::ColorType::Rgb8, &light_to_rgb(&d, white))?;
        let k = &scene.material.kernel_size_map;
        save("kernel_size_map.png", k.width, k.height, image::ColorType::L8, &k.bytes)?;
        let (w, h, _, d) = self.read(Target::Stretch)?;
        let mx = d.iter().copied().fold(0.0f32, f32::max).max(1e-30);
        let px: Vec<u8> = d.iter().map(|v| to_u8(v / mx)).collect();
        save("stretch_map.png", w, h, image::ColorType::L8, &px)?;
        let (w, h, _, d) = self.read(Target::CullDepth)?;
        // White: the blur runs here (z < 0.5); black: culled or outside.
        let px: Vec<u8> = d.iter().map(|v| if *v < 0.5 { 255 } else { 0 }).collect();
        save("cull_mask.png", w, h, image::ColorType::L8, &px)?;
        let mut spec = *opts;
        spec.variant.specular_only = true;
        spec.variant.specular = true;
        self.render(scene, &spec)?;
        let (w, h, px) = self.read_final_rgba8()?;
        save("specular.png", w, h, image::ColorType::Rgba8, &px)?;
        self.render(scene, opts)?;
        let (w, h, px) = self.read_final_rgba8()?;
        save("final.png", w, h, image::ColorType::Rgba8, &px)?;
        Ok(written)
    }
}
