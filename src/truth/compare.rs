//! The error of an image against the truth, over the pixels where the truth sees skin.
//!
//! - **Relative L2** of the linear diffuse radiance: sqrt(Σ (gpu − truth)² / Σ truth²), per
//!   channel and over all three.
//! - **p99**: the 99th percentile of the per-pixel relative error ‖gpu − truth‖ / ‖truth‖
//!   (RGB norms), the denominator floored at 5 % of the mean ‖truth‖ so that pixels in deep
//!   shadow, where any absolute error is invisible, do not decide it.
//! - **ꟻLIP** (NVIDIA's perceptual metric, the `nv-flip` crate) between the tone-mapped
//!   final images, averaged over the skin pixels. The background is copied from the image
//!   under test into the reference, so only the head differs.

use super::Truth;

/// Errors of one image.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImageError {
    /// Relative L2 of the linear diffuse radiance, per channel.
    pub rel_l2: [f64; 3],
    /// Relative L2 over all channels.
    pub rel_l2_all: f64,
    /// 99th percentile of the per-pixel relative error.
    pub p99: f64,
    /// Mean ꟻLIP over skin pixels (None without a final image).
    pub flip: Option<f64>,
    /// Skin pixels compared.
    pub pixels: usize,
}

/// Floor of the per-pixel relative error's denominator, as a fraction of the mean.
pub const P99_FLOOR: f64 = 0.05;

/// The GPU path's diffuse radiance at the truth's pixels: the truth's albedo × the blurred
/// light map (RGBA, premultiplied by coverage, `size`², top row first) at the pixel's UV, as
/// the final pass reads it ([`crate::reference::final_pass::light_footprint`], divided by
/// coverage).
pub fn diffuse_from_light_map(t: &Truth, blurred: &[f32], size: u32) -> Vec<[f32; 3]> {
    let lm: Vec<f64> = blurred.iter().map(|v| *v as f64).collect();
    t.skin
        .iter()
        .enumerate()
        .map(|(i, skin)| {
            if !skin {
                return [0.0; 3];
            }
            let [u, v] = t.uv[i];
            let s = crate::reference::final_pass::light_footprint(&lm, size, size, u as f64, 1.0 - v as f64);
            let cov = (1.0 - s[3]).max(1e-3);
            let a = t.albedo[i];
            [0, 1, 2].map(|c| (a[c] as f64 * s[c] / cov) as f32)
        })
        .collect()
}

/// The screen-space path's diffuse radiance at the truth's pixels: the truth's albedo × the
/// blurred irradiance image (RGBA, the output's size, top row first) at the same pixel, 0
/// where the image's depth (`depth`, 0 off the skin) says the GPU drew no skin there.
pub fn diffuse_from_image(t: &Truth, irradiance: &[f32], depth: &[f32]) -> Vec<[f32; 3]> {
    t.skin
        .iter()
        .enumerate()
        .map(|(i, skin)| {
            if !skin || depth[i] <= 0.0 {
                return [0.0; 3];
            }
            let a = t.albedo[i];
            [0, 1, 2].map(|c| a[c] * irradiance[i * 4 + c])
        })
        .collect()
}

/// Per-pixel relative diffuse error (0 off the skin), and the figures. `flip` is the ꟻLIP
/// map of the final images ([`flip_map`]), when there is one.
pub fn compare(t: &Truth, gpu: &[[f32; 3]], flip: Option<&[f32]>) -> (ImageError, Vec<f32>) {
    let (mut num, mut den) = ([0.0f64; 3], [0.0f64; 3]);
    let mut norm_sum = 0.0;
    let mut count = 0usize;
    for (i, skin) in t.skin.iter().enumerate() {
        if !skin {
            continue;
        }
        let (g, w) = (gpu[i], t.diffuse[i]);
        for c in 0..3 {
            let d = g[c] as f64 - w[c] as f64;
            num[c] += d * d;
            den[c] += (w[c] as f64).powi(2);
        }
        norm_sum += (0..3).map(|c| (w[c] as f64).powi(2)).sum::<f64>().sqrt();
        count += 1;
    }
    let floor = P99_FLOOR * norm_sum / count.max(1) as f64;
    let mut rel = vec![0.0f32; t.skin.len()];
    let mut sorted = Vec::with_capacity(count);
    for (i, skin) in t.skin.iter().enumerate() {
        if *skin {
            let (g, w) = (gpu[i], t.diffuse[i]);
            let d = (0..3).map(|c| (g[c] as f64 - w[c] as f64).powi(2)).sum::<f64>().sqrt();
            let n = (0..3).map(|c| (w[c] as f64).powi(2)).sum::<f64>().sqrt();
            let e = d / n.max(floor).max(1e-30);
            rel[i] = e as f32;
            sorted.push(e);
        }
    }
    sorted.sort_by(f64::total_cmp);
    let p99 = sorted.get(((sorted.len() as f64 * 0.99) as usize).min(sorted.len().saturating_sub(1))).copied();
    let flip = flip.map(|map| {
        let s: f64 = map.iter().zip(&t.skin).filter(|(_, s)| **s).map(|(v, _)| *v as f64).sum();
        s / count.max(1) as f64
    });
    let e = ImageError {
        rel_l2: [0, 1, 2].map(|c| (num[c] / den[c].max(1e-300)).sqrt()),
        rel_l2_all: (num.iter().sum::<f64>() / den.iter().sum::<f64>().max(1e-300)).sqrt(),
        p99: p99.unwrap_or(0.0),
        flip,
        pixels: count,
    };
    (e, rel)
}

/// The ꟻLIP error map (0..1 per pixel) of `gpu_rgb8` against `truth_rgb8`, the
/// background taken from the GPU's image in both.
pub fn flip_map(t: &Truth, truth_rgb8: &[u8], gpu_rgb8: &[u8]) -> Vec<f32> {
    let mut reference = truth_rgb8.to_vec();
    for (i, skin) in t.skin.iter().enumerate() {
        if !skin {
            reference[i * 3..i * 3 + 3].copy_from_slice(&gpu_rgb8[i * 3..i * 3 + 3]);
        }
    }
    let r = nv_flip::FlipImageRgb8::with_data(t.width, t.height, &reference);
    let g = nv_flip::FlipImageRgb8::with_data(t.width, t.height, gpu_rgb8);
    nv_flip::flip(r, g, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec()
}

/// A heat map (RGB8) of per-pixel errors: 0 dark blue, `full_scale`/2 yellow-red,
/// ≥ `full_scale` white; off the skin black.
pub fn heat_map(t: &Truth, err: &[f32], full_scale: f64) -> Vec<u8> {
    err.iter()
        .zip(&t.skin)
        .flat_map(|(e, skin)| {
            if !skin {
                return [0, 0, 0];
            }
            let v = (*e as f64 / full_scale).clamp(0.0, 1.0);
            [
                (255.0 * (v * 2.0).min(1.0)) as u8,
                (255.0 * (v * 2.0 - 0.5).clamp(0.0, 1.0)) as u8,
                (80.0 + 175.0 * (v * 2.0 - 1.0).clamp(0.0, 1.0)) as u8,
            ]
        })
        .collect()
}
