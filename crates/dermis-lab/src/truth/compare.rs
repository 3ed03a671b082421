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
pub fn diffuse_from_light_map(
    t: &Truth,
    blurred: &[f32],
    size: u32,
    filter: dermis::scene::LightMapFilter,
) -> Vec<[f32; 3]> {
    let lm: Vec<f64> = blurred.iter().map(|v| *v as f64).collect();
    t.skin
        .iter()
        .enumerate()
        .map(|(i, skin)| {
            if !skin {
                return [0.0; 3];
            }
            let [u, v] = t.uv[i];
            let s = crate::reference::final_pass::light_footprint(&lm, size, size, u as f64, 1.0 - v as f64, filter);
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

/// Relative L2 of the linear diffuse radiance over the skin pixels where `mask` is set, as
/// [`ImageError::rel_l2_all`] over the whole image; None where the mask holds no skin.
pub fn rel_l2_masked(t: &Truth, gpu: &[[f32; 3]], mask: &[bool]) -> Option<f64> {
    let (mut num, mut den, mut any) = (0.0f64, 0.0f64, false);
    for (i, (skin, m)) in t.skin.iter().zip(mask).enumerate() {
        if *skin && *m {
            any = true;
            for c in 0..3 {
                let w = t.diffuse[i][c] as f64;
                num += (gpu[i][c] as f64 - w).powi(2);
                den += w * w;
            }
        }
    }
    (any && den > 0.0).then(|| (num / den).sqrt())
}

/// Band of the silhouette, as a fraction of the image's width: 3 pixels at 512².
pub const SILHOUETTE_BAND: f64 = 3.0 / 512.0;

/// The silhouette band: skin pixels within `band` pixels (Chebyshev distance) of a pixel
/// with no skin, or of the image's edge. Where the screen-space blur must follow the surface
/// and texture space's light map is seen at grazing angles.
pub fn silhouette_mask(t: &Truth, band: u32) -> Vec<bool> {
    let (w, h, b) = (t.width as usize, t.height as usize, band as usize);
    // Distance to "no skin" along rows, then the max filter along columns (separable:
    // the Chebyshev ball is a square).
    let mut near_row = vec![false; w * h];
    for y in 0..h {
        let row = &t.skin[y * w..(y + 1) * w];
        for x in 0..w {
            let (lo, hi) = (x.saturating_sub(b), x + b);
            near_row[y * w + x] = lo + b != x || hi >= w || row[lo..=hi].iter().any(|s| !s);
        }
    }
    let mut out = vec![false; w * h];
    for y in 0..h {
        let (lo, hi) = (y.saturating_sub(b), y + b);
        let edge = lo + b != y || hi >= h;
        for x in 0..w {
            out[y * w + x] = t.skin[y * w + x] && (edge || (lo..=hi).any(|yy| near_row[yy * w + x]));
        }
    }
    out
}

/// The shadow-edge band: skin pixels within `band` pixels (Chebyshev distance) of a pixel
/// where the truth's key light is occluded next to one where it is lit (both facing it):
/// where a shadow's edge falls, and where the lookup's bias and its footprint show.
pub fn shadow_edge_mask(t: &Truth, band: u32) -> Vec<bool> {
    let (w, h, b) = (t.width as usize, t.height as usize, band as isize);
    let lit = |x: usize, y: usize| t.key_lit[y * w + x];
    let mut edge = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let here = lit(x, y);
            if here == 0 {
                continue;
            }
            let right = x + 1 < w && lit(x + 1, y) != 0 && lit(x + 1, y) != here;
            let down = y + 1 < h && lit(x, y + 1) != 0 && lit(x, y + 1) != here;
            if right {
                edge[y * w + x] = true;
                edge[y * w + x + 1] = true;
            }
            if down {
                edge[y * w + x] = true;
                edge[(y + 1) * w + x] = true;
            }
        }
    }
    let mut out = vec![false; w * h];
    for y in 0..h as isize {
        for x in 0..w as isize {
            if !t.skin[y as usize * w + x as usize] {
                continue;
            }
            'near: for yy in (y - b).max(0)..=(y + b).min(h as isize - 1) {
                for xx in (x - b).max(0)..=(x + b).min(w as isize - 1) {
                    if edge[yy as usize * w + xx as usize] {
                        out[y as usize * w + x as usize] = true;
                        break 'near;
                    }
                }
            }
        }
    }
    out
}

/// A box of the image in fractions of its width and height, [x0, y0, x1, y1] (y down).
pub fn box_mask(t: &Truth, region: [f64; 4]) -> Vec<bool> {
    let (w, h) = (t.width as usize, t.height as usize);
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            let (fx, fy) = (x / w as f64, y / h as f64);
            fx >= region[0] && fx < region[2] && fy >= region[1] && fy < region[3]
        })
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A w×h truth whose skin is the disc of radius r around the centre, diffuse 1.
    fn disc(w: u32, h: u32, r: f64) -> Truth {
        let n = (w * h) as usize;
        let skin: Vec<bool> = (0..n)
            .map(|i| {
                let (x, y) =
                    ((i % w as usize) as f64 + 0.5 - w as f64 / 2.0, (i / w as usize) as f64 + 0.5 - h as f64 / 2.0);
                x * x + y * y <= r * r
            })
            .collect();
        Truth {
            key_lit: vec![0; (w * h) as usize],
            width: w,
            height: h,
            skin,
            diffuse: vec![[1.0; 3]; n],
            full: vec![[1.0; 3]; n],
            albedo: vec![[1.0; 3]; n],
            uv: vec![[0.0; 2]; n],
            seconds: 0.0,
        }
    }

    #[test]
    fn the_silhouette_band_is_the_disc_s_rim() {
        let t = disc(64, 48, 16.0);
        let band = silhouette_mask(&t, 3);
        for (i, b) in band.iter().enumerate() {
            let (x, y) = ((i % 64) as f64 + 0.5 - 32.0, (i / 64) as f64 + 0.5 - 24.0);
            let d = (x * x + y * y).sqrt();
            if d > 16.0 {
                assert!(!b, "off the skin at {i}");
            } else if d < 16.0 - 3.0 * 2f64.sqrt() - 0.01 {
                // Farther than the band's square reaches from every background pixel.
                assert!(!b, "deep inside at {i} (d {d})");
            } else if d > 16.0 - 2.99 {
                assert!(*b, "on the rim at {i} (d {d})");
            }
        }
        // A head cut by the image's edge: its cut is silhouette too.
        let big = disc(20, 20, 40.0);
        let m = silhouette_mask(&big, 2);
        assert!(m[0] && m[19 * 20 + 19] && m[20 + 10] && !m[2 * 20 + 10] && !m[10 * 20 + 10]);
    }

    #[test]
    fn masked_error_counts_only_the_mask() {
        let t = disc(32, 32, 10.0);
        // 10 % too bright on the left half, exact on the right.
        let gpu: Vec<[f32; 3]> = (0..32 * 32).map(|i| if i % 32 < 16 { [1.1; 3] } else { [1.0; 3] }).collect();
        let left = box_mask(&t, [0.0, 0.0, 0.5, 1.0]);
        let right = box_mask(&t, [0.5, 0.0, 1.0, 1.0]);
        assert!((rel_l2_masked(&t, &gpu, &left).unwrap() - 0.1).abs() < 1e-6);
        assert_eq!(rel_l2_masked(&t, &gpu, &right), Some(0.0));
        let whole = rel_l2_masked(&t, &gpu, &vec![true; 32 * 32]).unwrap();
        assert!((whole - 0.1 / 2f64.sqrt()).abs() < 1e-3, "{whole}");
        // The box's corner holds no skin: no figure rather than 0.
        assert_eq!(rel_l2_masked(&t, &gpu, &box_mask(&t, [0.0, 0.0, 0.1, 0.1])), None);
    }
}
