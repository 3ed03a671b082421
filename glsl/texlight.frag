#version 460
// Texture-space irradiance: sum over lights of N.L (geometric normal) x shadow.
// Output 0: rgb = irradiance, a = 0 (covered; the clear leaves 1.0 = outside the mesh).
// Output 1 and 2: the light map again (the blur's other ping-pong target).
// Output 3: r = world units per light-map texel (the UV stretch), for the blur's radius.
#include "common.glsl"
#include "shadow_lookup.glsl"
layout(set = 0, binding = 1) uniform sampler2DShadow shadow_map;
layout(location = 0) in vec3 v_pos;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in float v_stretch;
layout(location = 0) out vec4 out_light;
layout(location = 1) out vec4 out_light_copy;
layout(location = 2) out vec4 out_stretch;

void main() {
    vec3 N = safe_normalize(v_normal, vec3(0.0, 0.0, 1.0));
    vec3 E = vec3(0.0);
    for (int i = 0; i < frame.counts.x; ++i) {
        vec3 L;
        float atten;
        light_at(i, v_pos, L, atten);
        float ndl = max(dot(N, L), 0.0);
        float vis = frame.lights[i].radiance.w > 0.5 && ndl > 0.0 ? shadow_pcf(shadow_map, v_pos, N, L) : 1.0;
        E += frame.lights[i].radiance.rgb * (ndl * atten * vis);
    }
    // Guard: fp16 overflows at 65504; clamp so the light map stays finite.
    out_light = vec4(min(E, vec3(65504.0)), 0.0);
    out_light_copy = out_light;
    // Mesh units per light-map texel, from the per-vertex UV stretch.
    out_stretch = vec4(v_stretch * frame.light_map.y, 0.0, 0.0, 1.0);
}
