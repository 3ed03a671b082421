#version 460
// Texture-space irradiance: sum over lights of N.L (geometric normal) x shadow.
// Output 0: rgb = irradiance, a = 0 (covered; the clear leaves 1.0 = outside the mesh).
// Output 1 and 2: the light map again (the blur's other ping-pong target).
// Output 3: r = world units per light-map texel (the UV stretch), for the blur's radius.
#include "common.glsl"
#include "shadow_lookup.glsl"
#include "profile.glsl"
#include "geometry.glsl"

// Variants: the frame plan turns off what the scene does not call for.
layout(constant_id = 0) const bool TRANSLUCENT_SHADOW = false;
layout(constant_id = 1) const bool TRANSMITTANCE = false;
// quality.pcf_grid (1..=8): the side of the PCF grid, constant so that the grid unrolls.
layout(constant_id = 2) const int PCF_GRID = 3;
// The scene's light count (frame.counts.x), constant so that the light loop unrolls: a loop
// with a trip count read from memory costs lavapipe about a fifth of this pass.
layout(constant_id = 3) const int LIGHT_COUNT = 1;

layout(set = 0, binding = 1) uniform sampler2DShadow shadow_map;
// RGB: summed absorbance of translucent casters; A: opaque depth (slides).
layout(set = 0, binding = 2) uniform sampler2D translucent_shadow;
// The same depth as shadow_map, read as a value (thickness for transmittance).
layout(set = 0, binding = 3) uniform sampler2D shadow_depth_map;
// The material's geometry map (geometry.glsl), at this texel: the inward thickness.
layout(set = 0, binding = 4) uniform sampler2D geometry_map;
layout(location = 0) in vec3 v_pos;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in float v_stretch;
layout(location = 0) out vec4 out_light;
layout(location = 1) out vec4 out_light_copy;
layout(location = 2) out vec4 out_stretch;

void main() {
    vec3 N = safe_normalize(v_normal, vec3(0.0, 0.0, 1.0));
    // The key light's shadow, translucent filter and transmittance are computed once, before
    // the light loop. lavapipe runs the body of a data-dependent `if` for every fragment
    // (masked SIMD), so inside the loop they cost once per light, shadowed or not.
    int key = frame.counts.y;  // the shadowed light, -1 for none
    float key_vis = 1.0;
    vec3 key_filter = vec3(1.0);
    vec3 key_transmitted = vec3(0.0);
    if (key >= 0) {
        vec3 L;
        float atten;
        light_at(key, v_pos, L, atten);
        float ndl = max(dot(N, L), 0.0);
        key_vis = ndl > 0.0 ? shadow_pcf(shadow_map, v_pos, N, L, max(PCF_GRID, 1)) : 1.0;
        if (TRANSLUCENT_SHADOW && ndl > 0.0) {
            // Non-shadowed light is multiplied by what the translucent casters let through.
            // Nearest texel at the offset lookup point: filtering would bleed the casters'
            // colour across the mesh's own silhouette (seen from the light), where the
            // depth test kept them out.
            vec4 sc = shadow_coord(shadow_lookup_point(v_pos, N, L));
            vec3 absorbed = sc.w > 0.0 ? texture(translucent_shadow, sc.xy).rgb : vec3(0.0);
            key_filter = clamp(vec3(1.0) - absorbed, 0.0, 1.0);
        }
        if (TRANSMITTANCE) {
            // Light through thin parts (d'Eon's translucent shadow maps, Jimenez 2010): the
            // thickness between the surface nearest the light and this point, from the
            // shadow map, attenuated by the profile's transmittance. A slight inset along
            // -N keeps the point inside the surface it lies on.
            vec3 q = v_pos - N * frame.shadow_params.y;
            vec4 sc = shadow_coord(q);
            if (sc.w > 0.0 && all(greaterThanEqual(sc.xy, vec2(0.0))) && all(lessThanEqual(sc.xy, vec2(1.0)))) {
                float d_near = shadow_linear_depth(textureLod(shadow_depth_map, sc.xy, 0.0).r);
                float d_here = shadow_linear_depth(sc.z);
                float chord_mm = max(d_here - d_near, 0.0) * frame.camera_pos.w;
                // Only surfaces facing away from the light receive it through the body; no
                // wrap past the terminator, where shadow-map aliasing would show.
                float wrap = clamp(-dot(N, L), 0.0, 1.0);
                float thickness_mm =
                    body_thickness_mm(chord_mm, wrap, texture(geometry_map, gl_FragCoord.xy * frame.light_map.y));
                key_transmitted = frame.lights[key].radiance.rgb * transmittance(thickness_mm)
                    * (wrap * atten * frame.shadow_depth.w);
            }
        }
    }
    vec3 E = vec3(0.0);
    for (int i = 0; i < LIGHT_COUNT; ++i) {
        vec3 L;
        float atten;
        light_at(i, v_pos, L, atten);
        float ndl = max(dot(N, L), 0.0);
        bool is_key = i == key;
        vec3 lit = vec3(ndl * atten * (is_key ? key_vis : 1.0));
        if (TRANSLUCENT_SHADOW && is_key && ndl > 0.0) {
            lit *= key_filter;
        }
        E += frame.lights[i].radiance.rgb * lit;
        if (TRANSMITTANCE && is_key) {
            E += key_transmitted;
        }
    }
    // Guard: fp16 overflows at 65504; clamp so the light map stays finite.
    out_light = vec4(min(E, vec3(65504.0)), 0.0);
    out_light_copy = out_light;
    // Mesh units per light-map texel, from the per-vertex UV stretch.
    out_stretch = vec4(v_stretch * frame.light_map.y, 0.0, 0.0, 1.0);
}
