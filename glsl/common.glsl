// Shared declarations for dermis's shaders. Mirrors src/renderer/uniforms.rs (std140).
#ifndef DERMIS_COMMON_GLSL
#define DERMIS_COMMON_GLSL

// MAX_LIGHTS, MAX_TAPS and CULL_TEST_Z (the depth the blur passes draw at; texels whose
// lighting-pass depth is below it pass) come from build.rs: src/shader_constants.rs.

struct Light {
    vec4 position;  // xyz: direction to the light (w = 0) or its position (w = 1, spot)
    vec4 radiance;  // rgb: colour x intensity; w: 1 if the shadow map shadows this light
    vec4 spot;      // xyz: spot axis (from the light outward); w: cos(outer half-angle)
    vec4 spot2;     // x: cos(inner half-angle)
};

layout(std140, set = 0, binding = 0) uniform FrameUniforms {
    mat4 view_proj;         // camera
    mat4 shadow_view_proj;  // key light, fitted to the mesh's bounding sphere
    vec4 camera_pos;        // xyz; w: millimetres per mesh unit
    vec4 shadow_params;     // x: 1/shadow size, y: normal offset (units), z: PCF radius (texels), w: shadows on
    vec4 cull;              // x: back-face test, y: distance test, z: frustum test, w: max distance (units)
    vec4 cull_margin;       // x: frustum margin (NDC), y: distance margin (units)
    vec4 final_params;      // x: exposure, y: specular scale, z: rim scale, w: F0
    vec4 exponent_range;    // x: min exponent, y: max exponent
    vec4 light_map;         // x: size (texels), y: 1 / size, z: PCF grid side
    vec4 shadow_depth;      // x: near, y: far, z: 1 if orthographic, w: transmittance scale
    ivec4 counts;           // x: number of lights, y: the key (shadowed) light or -1
    Light lights[MAX_LIGHTS];
} frame;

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

// Direction to light `i` from `p` and its distance attenuation (1 for directional lights).
// Whether any light may be a spot (specialization constant 15; true unless a pipeline says
// otherwise). lavapipe runs both sides of a data-dependent `if` for every fragment, so a
// scene with directional lights only should not pay for the spot cone.
layout(constant_id = 15) const bool SPOT_LIGHTS = true;

void light_at(int i, vec3 p, out vec3 L, out float atten) {
    Light l = frame.lights[i];
    if (!SPOT_LIGHTS || l.position.w < 0.5) {
        L = safe_normalize(l.position.xyz, vec3(0.0, 1.0, 0.0));
        atten = 1.0;
    } else {
        vec3 d = l.position.xyz - p;
        L = safe_normalize(d, vec3(0.0, 1.0, 0.0));
        float cos_a = dot(-L, safe_normalize(l.spot.xyz, vec3(0.0, 0.0, -1.0)));
        // smoothstep needs edge0 < edge1; a zero-width cone becomes a hard edge.
        float inner = max(l.spot2.x, l.spot.w + 1e-4);
        atten = smoothstep(l.spot.w, inner, cos_a);
    }
}

#endif
