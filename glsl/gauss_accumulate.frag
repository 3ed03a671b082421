#version 460
// The peer's combine step: adds weight_i x (Gaussian i of the light map, normalised by its
// coverage) into the result, premultiplied by the light map's own coverage; alpha is the
// light map's (blending: RGB added, alpha replaced).
#include "common.glsl"
layout(set = 0, binding = 0) uniform sampler2D blurred;
layout(set = 0, binding = 1) uniform sampler2D light;
layout(push_constant) uniform Push {
    vec4 weight;  // rgb: this Gaussian's weight per channel
} pc;
layout(location = 0) out vec4 out_color;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 g = texelFetch(blurred, p, 0);
    vec4 e = texelFetch(light, p, 0);
    float cov_g = 1.0 - g.a;
    float cov_e = 1.0 - e.a;
    vec3 v = cov_g > 1e-4 ? g.rgb / cov_g : vec3(0.0);
    out_color = vec4(pc.weight.rgb * v * cov_e, e.a);
}
