#version 460
// Texture-space irradiance: sum over lights of N.L (geometric normal) x shadow.
// Output 0: rgb = irradiance, a = 0 (covered; the clear leaves 1.0 = outside the mesh).
// Output 1: r = world units per light-map texel (the UV stretch), for the blur's radius.
#include "common.glsl"
#include "shadow_lookup.glsl"
layout(set = 0, binding = 1) uniform sampler2DShadow shadow_map;
layout(location = 0) in vec3 v_pos;
layout(location = 1) in vec3 v_normal;
layout(location = 0) out vec4 out_light;
layout(location = 1) out vec4 out_stretch;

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
    out_light = vec4(E, 0.0);
    // The derivatives of position along the texture-space raster are constant per triangle.
    float stretch = 0.5 * (length(dFdx(v_pos)) + length(dFdy(v_pos)));
    out_stretch = vec4(stretch, 0.0, 0.0, 1.0);
}
