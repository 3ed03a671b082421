// Helpers every shader may use; no bindings (the frame's block is in frame.glsl).
#ifndef DERMIS_COMMON_GLSL
#define DERMIS_COMMON_GLSL

// MAX_LIGHTS, MAX_TAPS and CULL_TEST_Z (the depth the blur passes draw at; texels whose
// lighting-pass depth is below it pass) come from build.rs: src/shader_constants.rs.

// Guarded normalize: a zero-length vector yields `fallback` instead of NaN.
vec3 safe_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    // A select, not a branch (vertex shaders must not branch: tests/spirv.rs).
    return mix(fallback, v * inversesqrt(l2), bvec3(l2 > 1e-30));
}

// Linear -> sRGB-encoded, for the UNORM targets dermis writes (clamped to [0, 1]).
vec3 srgb_encode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

float luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

#endif
