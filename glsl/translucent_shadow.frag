#version 460
// Translucent shadow geometry: adds its RGB absorbance into the shadow buffer's RGB
// (additive blending, depth test on against the opaque depth, depth write off).
#include "generated/absorbance_push.glsl"
layout(location = 0) out vec4 out_color;
void main() {
    out_color = vec4(pc.absorbance.rgb, 0.0);
}
