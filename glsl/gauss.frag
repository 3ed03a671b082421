#version 460
// The peer: d'Eon & Luebke's texture-space sum of Gaussians (GPU Gems 3, ch. 14), one
// separable 1-D pass. Blurs the premultiplied light map and its coverage alike (alpha is
// 1 - coverage), so seams are normalised at the end as in the Poisson path. The Gaussian's
// width follows the kernel-size map and the UV stretch, in mm, as the Poisson blur's does.
//
// Each pass takes Gaussian i-1 to Gaussian i. What it must add is measured on the texel grid,
// where the result lives: the reference integrates each Gaussian over every source texel, so
// Gaussian i is, per axis, the texel-integrated Gaussian of variance v_i, whose variance on
// the grid is box_variance(sigma_i) (sigma^2 + 1/12 for sigma >= 0.7 texel, less below, 0 at
// sigma = 0). The pass adds the difference, delta. Its taps are bilinear fetches, and a tap at
// a fractional offset x spreads over two texels, which adds frac(x)(1 - frac(x)) to the
// variance it realises on the grid; for the sub-texel Gaussians of a skin light map that
// spread is larger than the Gaussian itself, and grows with the number of taps. So the pass
// measures the variance its taps realise (spread included) and mixes in the centre texel
// until it is exactly delta.
//
// Texels outside the mesh have no stretch, but the incremental chain needs Gaussian i-1 there
// too (the light it spilled into the gutter comes back in later passes), so they take the
// stretch and kernel size of the nearest covered texel along the pass direction.
#include "common.glsl"

layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1) uniform sampler2D kernel_size_map;
layout(set = 0, binding = 2) uniform sampler2D stretch_map;
#include "generated/gauss_push.glsl"
layout(location = 0) out vec4 out_color;

// erfc(x) for x >= 0 (Abramowitz & Stegun 7.1.26, |error| < 1.5e-7), as the reference's erf.
float erfc_pos(float x) {
    float t = 1.0 / (1.0 + 0.3275911 * x);
    return ((((1.061405429 * t - 1.453152027) * t + 1.421413741) * t - 0.284496736) * t + 0.254829592) * t
        * exp(-x * x);
}

// Variance on the integer grid of a Gaussian of sigma `s` texels integrated over each texel:
// sum over n >= 1 of (2n - 1) P(|X| > n - 1/2). Beyond 0.7 texel it is s^2 + 1/12 (Sheppard)
// to within 1e-4.
float box_variance(float s) {
    if (s >= 0.7) {
        return s * s + 1.0 / 12.0;
    }
    if (s < 1e-4) {
        return 0.0;
    }
    float k = 1.0 / (s * sqrt(2.0));
    return erfc_pos(0.5 * k) + 3.0 * erfc_pos(1.5 * k) + 5.0 * erfc_pos(2.5 * k);
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    int size = textureSize(stretch_map, 0).x;
    vec4 c = texelFetch(src, p, 0);
    // The texel whose stretch and kernel size this pass uses: its own, or outside the mesh
    // the nearest covered one among +-1, 2, 4, ... texels along the pass direction.
    ivec2 q = p;
    float stretch = texelFetch(stretch_map, p, 0).r;
    for (int d = 1; stretch <= 0.0 && float(d) <= pc.max_radius_texels; d *= 2) {
        for (int sgn = -1; sgn <= 1 && stretch <= 0.0; sgn += 2) {
            ivec2 r = clamp(p + sgn * d * ivec2(pc.dir), ivec2(0), ivec2(size - 1));
            float st = texelFetch(stretch_map, r, 0).r;
            if (st > 0.0) {
                stretch = st;
                q = r;
            }
        }
    }
    float k = textureLod(kernel_size_map, (vec2(q) + 0.5) * pc.inv_size, 0.0).r;
    float texels_per_mm = stretch > 1e-30 ? k / (stretch * pc.mm_per_unit) : 0.0;
    float sigma_from = min(sqrt(pc.variance_from) * texels_per_mm, pc.max_radius_texels / 3.0);
    float sigma_to = min(sqrt(pc.variance_to) * texels_per_mm, pc.max_radius_texels / 3.0);
    float delta = box_variance(sigma_to) - box_variance(sigma_from);
    if (delta < 1e-6 || pc.taps < 2) {
        out_color = c;
        return;
    }
    // Taps span +-3 sigma of a Gaussian 2 % wider than delta asks, so that what they realise
    // (the cut at 3 sigma takes 2.7 % of the variance) is never less than delta.
    float sigma = 1.02 * sqrt(delta);
    vec4 centre = vec4(c.rgb, 1.0 - c.a);
    if (3.0 * sigma <= 1.0) {
        // Every tap would lie within one texel of the centre, so whatever they are, the kernel
        // they realise on the grid is (delta/2, 1 - delta, delta/2): three texel reads give it.
        ivec2 d = ivec2(pc.dir);
        vec4 a = texelFetch(src, clamp(p - d, ivec2(0), ivec2(size - 1)), 0);
        vec4 b = texelFetch(src, clamp(p + d, ivec2(0), ivec2(size - 1)), 0);
        vec4 r = (1.0 - delta) * centre + 0.5 * delta * (vec4(a.rgb, 1.0 - a.a) + vec4(b.rgb, 1.0 - b.a));
        out_color = vec4(r.rgb, 1.0 - r.a);
        return;
    }
    int half_taps = pc.taps / 2;
    float step_texels = 3.0 * sigma / float(half_taps);
    vec2 uv = (vec2(p) + 0.5) * pc.inv_size;
    vec4 sum = vec4(0.0);
    float wsum = 0.0;
    float realised = 0.0;
    for (int i = -half_taps; i <= half_taps; ++i) {
        float x = float(i) * step_texels;
        float w = exp(-0.5 * x * x / (sigma * sigma));
        vec4 s = textureLod(src, uv + pc.dir * (x * pc.inv_size.x), 0.0);
        sum += vec4(s.rgb, 1.0 - s.a) * w;
        float f = fract(abs(x));
        realised += (x * x + f * (1.0 - f)) * w;
        wsum += w;
    }
    // Mix with the centre texel (variance 0) so the kernel's variance is delta.
    float a = min(1.0, delta * wsum / realised);
    vec4 blurred = sum / wsum;
    vec4 r = mix(centre, blurred, a);
    out_color = vec4(r.rgb, 1.0 - r.a);
}
