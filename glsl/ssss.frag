#version 460
// Screen-space subsurface scattering, one separable 1-D pass (the technique of Jimenez et
// al. 2015, written for dermis from d'Eon's profile): the irradiance E of the skin's pixels
// convolved along `dir` with the profile's marginal K, scaled by the kernel size k, its
// millimetres projected through the pixel's view depth. Follow-surface weighting: a tap
// whose surface lies dz off the centre's plane is weighted by K(3-D distance) / K(offset),
// so light does not leak across silhouettes and depth steps. Taps on pixels that are not
// skin get no weight; the weights are renormalised per channel.
// Drawn at z = 1 against the final pass's depth (fullscreen_far.vert): the background is
// culled by early-Z, so no `discard`.
layout(early_fragment_tests) in;
#include "common.glsl"
#include "profile.glsl"

// Follow-surface weighting on (the push constant's flag picks this pipeline variant; off,
// the compiler drops the per-tap profile evaluation).
layout(constant_id = 0) const bool FOLLOW_SURFACE = true;

layout(set = 0, binding = 0) uniform sampler2D src;    // rgb: E (or the first pass's output), a: k
layout(set = 0, binding = 1) uniform sampler2D depth;  // view depth, mesh units; 0 off the skin
layout(std140, set = 0, binding = 2) uniform Taps {
    // [2i]: (offset mm at k = 1, K_rgb(|offset|)); [2i+1]: (weight rgb, 0).
    vec4 taps[2 * MAX_SCREEN_TAPS];
};
#include "generated/screen_push.glsl"
layout(location = 0) out vec4 out_color;

// The profile's marginal K(x) = sum_i w_i exp(-x^2 / 2 v_i) / sqrt(2 pi v_i), per channel.
vec3 marginal(float x_mm) {
    vec3 k = vec3(0.0);
    for (int i = 0; i < PROFILE_GAUSSIANS; ++i) {
        float v = PROFILE_VARIANCE[i];
        k += PROFILE_WEIGHT[i] * (exp(-x_mm * x_mm / (2.0 * v)) * inversesqrt(6.28318530718 * v));
    }
    return k;
}

void main() {
    vec2 uv = gl_FragCoord.xy * pc.inv_size;
    vec4 c = textureLod(src, uv, 0.0);
    float zc = textureLod(depth, uv, 0.0).r;
    bool skin = zc > 0.0;
    // Kernel size, guarded: k = 0 is a point kernel (every tap on the centre).
    float k = max(c.a, 1e-3);
    // Pixels per mm of surface at this depth, along the pass's axis.
    float px_per_mm = pc.proj_scale / (max(zc, 1e-6) * pc.mm_per_unit);
    vec2 step_uv = pc.dir * (k * px_per_mm) * pc.inv_size;

    vec3 sum = vec3(0.0);
    vec3 wsum = vec3(0.0);
    for (int i = 0; i < pc.tap_count; ++i) {
        vec4 t0 = taps[2 * i];
        vec3 w = taps[2 * i + 1].rgb;
        vec2 at = uv + step_uv * t0.x;
        vec3 e = textureLod(src, at, 0.0).rgb;
        float z = textureLod(depth, at, 0.0).r;
        // 3-D distance in units of the kernel size: sqrt(offset^2 + (dz / k)^2).
        if (FOLLOW_SURFACE) {
            float dz = (z - zc) * pc.mm_per_unit / k;
            float rho = sqrt(t0.x * t0.x + dz * dz);
            w *= min(marginal(rho) / max(t0.yzw, vec3(1e-30)), vec3(1.0));
        }
        // Selects, not products: a tap off the skin reads whatever the clear left.
        bool tap_skin = z > 0.0;
        sum += mix(vec3(0.0), e * w, bvec3(tap_skin));
        wsum += mix(vec3(0.0), w, bvec3(tap_skin));
    }
    // The centre tap is skin with weight > 0, so wsum > 0 on the skin.
    vec3 blurred = sum / max(wsum, vec3(1e-30));
    out_color = skin ? vec4(blurred, c.a) : vec4(0.0, 0.0, 0.0, -2.0);
}
