//! Reference subsurface blur: `glsl/blur.frag` in f64, one pass, on a light map read back
//! from the GPU. Bilinear sampling with clamp-to-edge, texel centres at half integers, as
//! Vulkan samples.

use dermis::kernel::taps::Tap;
use dermis::scene::DilateMode;

/// Inputs of one reference blur pass.
pub struct BlurInput<'a> {
    /// Light map, RGBA per texel, `size`² texels, top row first.
    pub src: &'a [f32],
    /// Side of the light map.
    pub size: u32,
    /// UV stretch, world units per texel.
    pub stretch: &'a [f32],
    /// Kernel-size map bytes (R8), its width and height.
    pub kernel: (&'a [u8], u32, u32),
    /// Tap table.
    pub taps: &'a [Tap],
    /// Radius (mm) at kernel size 1, for this pass.
    pub radius_mm: f64,
    /// Scene scale.
    pub mm_per_unit: f64,
    /// Radius clamp, texels.
    pub max_radius_texels: f64,
    /// Radius outside the mesh, texels.
    pub gutter_radius_texels: f64,
    /// Dilation rule.
    pub dilate: DilateMode,
}

/// Bilinear sample of a `channels`-channel map at normalized (u, v), clamp to edge.
pub fn bilinear(data: &[f64], w: u32, h: u32, channels: usize, u: f64, v: f64, out: &mut [f64]) {
    let x = u * w as f64 - 0.5;
    let y = v * h as f64 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let cx = |i: f64| (i as i64).clamp(0, w as i64 - 1) as usize;
    let cy = |i: f64| (i as i64).clamp(0, h as i64 - 1) as usize;
    let (xa, xb, ya, yb) = (cx(x0), cx(x0 + 1.0), cy(y0), cy(y0 + 1.0));
    for c in 0..channels {
        let t = |xx: usize, yy: usize| data[(yy * w as usize + xx) * channels + c];
        out[c] =
            (t(xa, ya) * (1.0 - fx) + t(xb, ya) * fx) * (1.0 - fy) + (t(xa, yb) * (1.0 - fx) + t(xb, yb) * fx) * fy;
    }
}

/// Cubic B-spline sample of a `channels`-channel map at normalized (u, v), clamp to edge:
/// the 4 × 4 texels around it, weighed exactly (`light_map_bspline` in `glsl/final.frag`
/// takes the same weights in four bilinear taps).
pub fn bspline(data: &[f64], w: u32, h: u32, channels: usize, u: f64, v: f64, out: &mut [f64]) {
    let weights = |t: f64| {
        let s = 1.0 - t;
        [
            s * s * s / 6.0,
            (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0,
            (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0,
            t * t * t / 6.0,
        ]
    };
    let x = u * w as f64 - 0.5;
    let y = v * h as f64 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (wx, wy) = (weights(x - x0), weights(y - y0));
    let cx = |i: i64| i.clamp(0, w as i64 - 1) as usize;
    let cy = |i: i64| i.clamp(0, h as i64 - 1) as usize;
    out[..channels].fill(0.0);
    for (j, wyj) in wy.iter().enumerate() {
        let yy = cy(y0 as i64 - 1 + j as i64);
        for (i, wxi) in wx.iter().enumerate() {
            let xx = cx(x0 as i64 - 1 + i as i64);
            for (c, o) in out[..channels].iter_mut().enumerate() {
                *o += wxi * wyj * data[(yy * w as usize + xx) * channels + c];
            }
        }
    }
}

/// The samples one blur pass takes for texel (`x`, `y`): each tap's bilinear RGBA, in the
/// tap table's order. The slides' rule copies the one with the lowest alpha; a test can
/// tell from them which copy a GPU that chose another (a tap on a coverage edge) made.
pub fn tap_samples(b: &BlurInput<'_>, x: usize, y: usize) -> Vec<[f64; 4]> {
    let src: Vec<f64> = b.src.iter().map(|v| *v as f64).collect();
    let kern: Vec<f64> = b.kernel.0.iter().map(|v| *v as f64 / 255.0).collect();
    let (_, samples) = taps_at(b, &src, &kern, x, y);
    samples
}

/// The radius and the tap samples at texel (`x`, `y`) (`src`, `kern` as f64).
fn taps_at(b: &BlurInput<'_>, src: &[f64], kern: &[f64], x: usize, y: usize) -> (f64, Vec<[f64; 4]>) {
    let n = b.size as usize;
    let inv = 1.0 / n as f64;
    let i = y * n + x;
    let (u, v) = ((x as f64 + 0.5) * inv, (y as f64 + 0.5) * inv);
    let mut k = [0.0; 1];
    bilinear(kern, b.kernel.1, b.kernel.2, 1, u, v, &mut k);
    let st = b.stretch[i] as f64;
    let r = if st > 1e-30 { k[0] * b.radius_mm / (st * b.mm_per_unit) } else { b.gutter_radius_texels };
    let r = r.clamp(0.0, b.max_radius_texels);
    let samples = b
        .taps
        .iter()
        .map(|t| {
            let (tu, tv) = (u + t.offset[0] as f64 * r * inv, v + t.offset[1] as f64 * r * inv);
            let mut s = [0.0; 4];
            bilinear(src, b.size, b.size, 4, tu, tv, &mut s);
            s
        })
        .collect();
    (r, samples)
}

/// One blur pass; returns RGBA per texel.
pub fn blur_pass(b: &BlurInput<'_>) -> Vec<f64> {
    let n = b.size as usize;
    let src: Vec<f64> = b.src.iter().map(|v| *v as f64).collect();
    let kern: Vec<f64> = b.kernel.0.iter().map(|v| *v as f64 / 255.0).collect();
    let mut out = vec![0.0; n * n * 4];
    for y in 0..n {
        for x in 0..n {
            let i = y * n + x;
            let c = &src[i * 4..i * 4 + 4];
            let (_, samples) = taps_at(b, &src, &kern, x, y);
            let (mut sum, mut wsum, mut cov) = ([0.0; 3], [0.0; 3], [0.0; 3]);
            let mut outside = false;
            let mut lowest = [0.0, 0.0, 0.0, 2.0];
            for (t, s) in b.taps.iter().zip(samples) {
                for ch in 0..3 {
                    let w = t.weight[ch] as f64;
                    sum[ch] += s[ch] * w;
                    wsum[ch] += w;
                    cov[ch] += (1.0 - s[3]) * w;
                }
                outside |= s[3] >= 1.0;
                if s[3] < lowest[3] {
                    lowest = s;
                }
            }
            let o = &mut out[i * 4..i * 4 + 4];
            let mean = |ch: usize| sum[ch] / wsum[ch].max(1e-30);
            match b.dilate {
                DilateMode::Slides if outside => o.copy_from_slice(&lowest),
                DilateMode::Coverage => {
                    if c[3] < 1.0 && (0..3).all(|ch| cov[ch] > 1e-4 * wsum[ch]) {
                        for ch in 0..3 {
                            o[ch] = sum[ch] / cov[ch] * (1.0 - c[3]);
                        }
                        o[3] = c[3];
                    } else {
                        o.copy_from_slice(c);
                    }
                }
                _ => {
                    for ch in 0..3 {
                        o[ch] = mean(ch);
                    }
                    o[3] = c[3];
                }
            }
        }
    }
    out
}
