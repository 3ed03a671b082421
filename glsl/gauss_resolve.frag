#version 460
// The peer's last step: the sum of Gaussians normalised by the coverage it gathered, per
// channel, premultiplied by the light map's own coverage; alpha is the light map's.
#include "common.glsl"
layout(set = 0, binding = 0) uniform sampler2D num;
layout(set = 0, binding = 1) uniform sampler2D den;
layout(set = 0, binding = 2) uniform sampler2D light;
layout(location = 0) out vec4 out_color;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 n = texelFetch(num, p, 0).rgb;
    vec3 d = texelFetch(den, p, 0).rgb;
    vec4 e = texelFetch(light, p, 0);
    vec3 v = mix(vec3(0.0), n / max(d, vec3(1e-30)), greaterThan(d, vec3(1e-4)));
    out_color = vec4(v * (1.0 - e.a), e.a);
}
