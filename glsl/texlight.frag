#version 460
// Texture-space irradiance: sum over lights of N.L (geometric normal) x shadow.
// Output 0: rgb = irradiance, a = 0 where covered, 1.0 outside the mesh.
// A full-screen pass over the light map: the position and normal the mesh's raster
// interpolated at each texel do not change with the light, so stretch.frag writes them once
// per mesh and light-map size (with the UV stretch), and every relit frame reads them here.
// Rasterizing the mesh's small UV triangles every frame ran this shader on partly covered
// 4 x 4 blocks, about 3.5 lanes per texel at 512^2 on lavapipe; a full-screen pass runs
// one. When the blur is culled the pass copies this output into the other ping-pong target
// (src/passes/texture_lighting.rs).
// Texels the skip depth fails (culled, or the gutter) are not lit: no discard, so the depth
// test runs before the shader (src/passes/texture_lighting.rs).
layout(early_fragment_tests) in;
#include "frame.glsl"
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

// The key light's shadow map, raw depths (border: 1.0, lit); the PCF compares them itself.
layout(set = 0, binding = 1) uniform sampler2D shadow_depth_map;
// RGB: summed absorbance of translucent casters; A: opaque depth (slides).
layout(set = 0, binding = 2) uniform sampler2D translucent_shadow;
// The material's geometry map (geometry.glsl), at this texel: the inward thickness.
layout(set = 0, binding = 3) uniform sampler2D geometry_map;
// What stretch.frag left: the interpolated position (w = 1 on the mesh, 0 outside) and
// the interpolated, unnormalized normal, in fp32 (the values the raster gave, bit for bit),
// with the texel's side on the surface in w (mesh units).
layout(set = 0, binding = 4) uniform sampler2D surface_position;
layout(set = 0, binding = 5) uniform sampler2D surface_normal;
layout(location = 0) out vec4 out_light;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 pos_cover = texelFetch(surface_position, texel, 0);
    vec3 v_pos = pos_cover.xyz;
    vec4 normal_side = texelFetch(surface_normal, texel, 0);
    vec3 v_normal = normal_side.xyz;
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
        // The texel's side on the surface (stretch.frag), times quality.shadow_footprint.
        float footprint = normal_side.w * frame.light_map.w;
        KeyLookup k = key_lookup(shadow_depth_map, v_pos, N, L, max(PCF_GRID, 1), footprint, float(frame.counts.z));
        key_vis = k.vis;
        vec2 uv = k.s.xy * 0.5 + 0.5;
        if (TRANSLUCENT_SHADOW && ndl > 0.0) {
            // Non-shadowed light is multiplied by what the translucent casters let through.
            // Nearest texel at the offset lookup point: filtering would bleed the casters'
            // colour across the mesh's own silhouette (seen from the light), where the
            // depth test kept them out.
            vec3 absorbed = k.valid ? texture(translucent_shadow, uv).rgb : vec3(0.0);
            key_filter = clamp(vec3(1.0) - absorbed, 0.0, 1.0);
        }
        if (TRANSMITTANCE) {
            // Light through thin parts (d'Eon's translucent shadow maps, Jimenez 2010): the
            // thickness between the surface nearest the light and this point, from the
            // shadow map, attenuated by the profile's transmittance. The lookup point is
            // inset slightly along -N, inside the surface it lies on (key_lookup).
            if (k.valid && all(greaterThanEqual(uv, vec2(0.0))) && all(lessThanEqual(uv, vec2(1.0)))) {
                float d_near = shadow_linear_depth(k.d_near);
                float d_here = shadow_linear_depth(k.s.z);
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
    // Guard: fp16 overflows at 65504; clamp so the light map stays finite. Outside the mesh
    // (where the lighting above ran on zeros, guarded): black, alpha 1.0.
    out_light = pos_cover.w > 0.5 ? vec4(min(E, vec3(65504.0)), 0.0) : vec4(0.0, 0.0, 0.0, 1.0);
}
