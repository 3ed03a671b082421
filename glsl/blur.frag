#version 460
// Subsurface blur: a growable Poisson-disc filter (Sander et al. 2004). The radius per
// texel is kernel_size_map x max radius (mm), converted to texels through the UV stretch.
// Dilation at seams works through alpha (1.0 = outside the mesh).
// No discard: culled texels are skipped by the early depth test alone.
layout(early_fragment_tests) in;
#include "common.glsl"

// 0: plain blur. 1: the slides' rule: if any sample has alpha 1.0, copy the sample with
// the lowest alpha. 2: coverage-weighted: outside samples get no weight and outside texels
// stay outside; no dilation is needed because the final pass divides by coverage too.
layout(constant_id = 0) const int DILATE_MODE = 1;

layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1) uniform sampler2D kernel_size_map;
layout(set = 0, binding = 2) uniform sampler2D stretch_map;
layout(std140, set = 0, binding = 3) uniform Taps {
    // [2i]: xy offset (unit disc, or mm for the profile-matched kernel); [2i+1]: rgb weight.
    vec4 taps[2 * MAX_TAPS];
};
#include "generated/blur_push.glsl"
layout(location = 0) out vec4 out_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec2 uv = gl_FragCoord.xy * pc.inv_size;
    vec4 c = texelFetch(src, p, 0);
    float stretch = texelFetch(stretch_map, p, 0).r;
    float k = textureLod(kernel_size_map, uv, 0.0).r;
    // Guard: degenerate UVs have a huge stretch (radius ~0). Outside the mesh there is no
    // stretch; a small fixed radius lets dilation reach the covered neighbours.
    float r = stretch > 1e-30 ? k * pc.radius_mm / (stretch * pc.mm_per_unit) : pc.gutter_radius_texels;
    r = clamp(r, 0.0, pc.max_radius_texels);

    vec3 sum = vec3(0.0);
    vec3 wsum = vec3(0.0);
    vec3 cov = vec3(0.0);
    bool outside = false;
    vec4 lowest = vec4(0.0, 0.0, 0.0, 2.0);
    for (int i = 0; i < pc.tap_count; ++i) {
        vec2 offset = taps[2 * i].xy;
        vec3 w = taps[2 * i + 1].rgb;
        vec4 s = textureLod(src, uv + offset * (r * pc.inv_size), 0.0);
        sum += s.rgb * w;
        wsum += w;
        cov += (1.0 - s.a) * w;
        outside = outside || s.a >= 1.0;
        if (s.a < lowest.a) lowest = s;
    }
    if (DILATE_MODE == 1) {
        out_color = outside ? lowest : vec4(sum / max(wsum, vec3(1e-30)), c.a);
    } else if (DILATE_MODE == 2) {
        out_color = c.a < 1.0 && all(greaterThan(cov, 1e-4 * wsum)) ? vec4(sum / cov * (1.0 - c.a), c.a) : c;
    } else {
        out_color = vec4(sum / max(wsum, vec3(1e-30)), c.a);
    }
}
