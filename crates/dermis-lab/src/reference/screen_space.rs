//! `glsl/ssss.frag` in float64: the screen-space diffusion's two 1-D passes on the CPU, from
//! the same G-buffer the GPU wrote (irradiance with the kernel size in alpha, view depth),
//! with the same kernel (`kernel::taps::separable_kernel`), nearest sampling clamped at the
//! image's edges, follow-surface weighting and renormalisation. tests/screen_space.rs checks
//! the GPU against it.

use dermis::kernel::profile::marginal;
use dermis::kernel::taps::SeparableTap;

/// What the passes read.
pub struct ScreenInput<'a> {
    /// RGBA per pixel, top row first: rgb irradiance, a kernel size.
    pub irradiance: &'a [f32],
    /// View depth per pixel (mesh units), 0 off the skin.
    pub depth: &'a [f32],
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Pixels per mesh unit at view depth 1.
    pub proj_scale: f64,
    /// Millimetres per mesh unit.
    pub mm_per_unit: f64,
    /// The kernel.
    pub taps: &'a [SeparableTap],
    /// Follow-surface weighting.
    pub follow_surface: bool,
}

/// One pass along `dir` ((1, 0) or (0, 1)) over `src` (RGBA); returns RGBA, off the skin
/// (0, 0, 0, −2) as the shader writes.
pub fn pass(inp: &ScreenInput<'_>, src: &[f64], dir: [f64; 2]) -> Vec<f64> {
    let (w, h) = (inp.width as usize, inp.height as usize);
    let mut out = vec![0.0; w * h * 4];
    // Nearest texel of uv (texel centres at (i + 0.5) / size), clamped to the edge.
    let texel = |u: f64, n: usize| ((u * n as f64).floor().max(0.0) as usize).min(n - 1);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let zc = inp.depth[i] as f64;
            let o = &mut out[i * 4..i * 4 + 4];
            if zc <= 0.0 {
                o.copy_from_slice(&[0.0, 0.0, 0.0, -2.0]);
                continue;
            }
            let k = src[i * 4 + 3].max(1e-3);
            let px_per_mm = inp.proj_scale / (zc.max(1e-6) * inp.mm_per_unit);
            let (u, v) = ((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
            let step = [dir[0] * k * px_per_mm / w as f64, dir[1] * k * px_per_mm / h as f64];
            let (mut sum, mut wsum) = ([0.0f64; 3], [0.0f64; 3]);
            for t in inp.taps {
                let off = t.offset_mm as f64;
                let j = texel(v + step[1] * off, h) * w + texel(u + step[0] * off, w);
                let z = inp.depth[j] as f64;
                if z <= 0.0 {
                    continue;
                }
                let mut wt = t.weight.map(|v| v as f64);
                if inp.follow_surface {
                    let dz = (z - zc) * inp.mm_per_unit / k;
                    let kr = marginal((off * off + dz * dz).sqrt());
                    for c in 0..3 {
                        wt[c] *= (kr[c] / (t.marginal[c] as f64).max(1e-30)).min(1.0);
                    }
                }
                for c in 0..3 {
                    sum[c] += src[j * 4 + c] * wt[c];
                    wsum[c] += wt[c];
                }
            }
            for c in 0..3 {
                o[c] = sum[c] / wsum[c].max(1e-30);
            }
            o[3] = src[i * 4 + 3];
        }
    }
    out
}

/// Both passes, horizontal then vertical.
pub fn screen_space(inp: &ScreenInput<'_>) -> Vec<f64> {
    let src: Vec<f64> = inp.irradiance.iter().map(|v| *v as f64).collect();
    let h = pass(inp, &src, [1.0, 0.0]);
    pass(inp, &h, [0.0, 1.0])
}
