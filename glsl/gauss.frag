#version 460
// The peer: d'Eon & Luebke's texture-space sum of Gaussians (GPU Gems 3, ch. 14), one
// separable 1-D pass. Blurs the premultiplied light map and its coverage alike (alpha is
// 1 - coverage), so seams are normalised at the end as in the Poisson path. The Gaussian's
// width follows the kernel-size map and the UV stretch, in mm, as the Poisson blur's does.
#include "common.glsl"

layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1) uniform sampler2D kernel_size_map;
layout(set = 0, binding = 2) uniform sampler2D stretch_map;
layout(push_constant) uniform Push {
    vec2 dir;           // (1, 0) or (0, 1)
    vec2 inv_size;
    float variance_mm2; // this step's variance at kernel size 1
    float mm_per_unit;
    int taps;           // odd
    float max_radius_texels;
} pc;
layout(location = 0) out vec4 out_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec2 uv = gl_FragCoord.xy * pc.inv_size;
    vec4 c = texelFetch(src, p, 0);
    float stretch = texelFetch(stretch_map, p, 0).r;
    float k = textureLod(kernel_size_map, uv, 0.0).r;
    float sigma = stretch > 1e-30 ? sqrt(pc.variance_mm2) * k / (stretch * pc.mm_per_unit) : 0.0;
    sigma = min(sigma, pc.max_radius_texels / 3.0);
    if (sigma < 1e-3 || pc.taps < 2) {
        out_color = c;
        return;
    }
    // Taps span +-3 sigma.
    int half_taps = pc.taps / 2;
    float step_texels = 3.0 * sigma / float(max(half_taps, 1));
    vec3 sum = vec3(0.0);
    float cov = 0.0;
    float wsum = 0.0;
    for (int i = -half_taps; i <= half_taps; ++i) {
        float x = float(i) * step_texels;
        float w = exp(-0.5 * x * x / (sigma * sigma));
        vec4 s = textureLod(src, uv + pc.dir * (x * pc.inv_size.x), 0.0);
        sum += s.rgb * w;
        cov += (1.0 - s.a) * w;
        wsum += w;
    }
    out_color = vec4(sum / wsum, 1.0 - cov / wsum);
}
