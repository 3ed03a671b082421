#version 460
// The UV-stretch map: mesh units per light-map texel, from the per-vertex UV stretch, for
// the blur's radius. It depends only on the mesh and the light-map size, so it is drawn
// once for them, not with every relit frame.
#include "common.glsl"
layout(location = 0) in float v_stretch;
layout(location = 0) out vec4 out_stretch;

void main() {
    out_stretch = vec4(v_stretch * frame.light_map.y, 0.0, 0.0, 1.0);
}
