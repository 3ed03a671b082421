#version 460
// The peer's combine step: adds weight_i x Gaussian i of the light map (premultiplied by
// coverage) into the numerator, and weight_i x Gaussian i of the coverage into the
// denominator, per channel (blending: RGB added). gauss_resolve.frag divides once at the
// end, as the reference and the Poisson path normalise the whole profile by the coverage it
// gathered, not each Gaussian by its own.
#include "common.glsl"
layout(set = 0, binding = 0) uniform sampler2D blurred;
#include "generated/weight_push.glsl"
layout(location = 0) out vec4 out_num;
layout(location = 1) out vec4 out_den;
void main() {
    vec4 g = texelFetch(blurred, ivec2(gl_FragCoord.xy), 0);
    out_num = vec4(pc.weight.rgb * g.rgb, 0.0);
    out_den = vec4(pc.weight.rgb * (1.0 - g.a), 0.0);
}
