#version 460
// Shows one intermediate map full-screen, letterboxed to a square (the viewer's map view).
// Modes: 0 light map (irradiance / coverage / white, sRGB; gutters dark blue),
// 1 depth (shadow map: near dark, far white), 2 translucent shadow (what passes: 1 - absorbance),
// 3 scalar (kernel-size map), 4 early-Z mask (green: the blur runs; red: culled).
#include "common.glsl"

layout(set = 0, binding = 0) uniform sampler2D map;
#include "generated/inspect_push.glsl"
layout(location = 0) out vec4 out_color;

void main() {
    vec2 uv = (gl_FragCoord.xy - pc.rect.xy) / pc.rect.z;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) {
        out_color = vec4(0.05, 0.05, 0.06, 1.0);
        return;
    }
    vec4 t = textureLod(map, uv, 0.0);
    vec3 c;
    if (pc.mode == 0) {
        float cov = 1.0 - t.a;
        c = cov <= 0.0 ? vec3(0.04, 0.04, 0.16) : srgb_encode(t.rgb / max(cov, 1e-3) / pc.rect.w);
    } else if (pc.mode == 1) {
        c = vec3(t.r >= 1.0 ? 1.0 : 0.1 + 0.8 * t.r);
    } else if (pc.mode == 2) {
        c = srgb_encode(1.0 - t.rgb);
    } else if (pc.mode == 3) {
        c = vec3(t.r);
    } else {
        // The lighting pass writes z in (0, 1) on covered texels; 0 and 1 are the clears.
        float z = t.r;
        bool covered = z > 0.0 && z < 1.0;
        bool runs = z < CULL_TEST_Z;
        c = runs ? (covered ? vec3(0.55, 0.95, 0.55) : vec3(0.1, 0.3, 0.1))
                 : (covered ? vec3(0.9, 0.25, 0.2) : vec3(0.12, 0.05, 0.05));
    }
    out_color = vec4(c, 1.0);
}
