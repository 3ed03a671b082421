#version 460
// The UV-stretch map: mesh units per light-map texel, from the per-vertex UV stretch, for
// the blur's radius; and the surface the lighting pass lights: the interpolated position
// (w = 1 marks the mesh; the clear, 0, outside) and the interpolated normal, unnormalized,
// in fp32, with the texel's side on the surface (mesh units) in w. They depend only on the mesh and the light-map size, so they are drawn once for
// them, not with every relit frame.
#include "frame.glsl"
layout(location = 0) in float v_stretch;
layout(location = 1) in vec3 v_pos;
layout(location = 2) in vec3 v_normal;
layout(location = 0) out vec4 out_stretch;
layout(location = 1) out vec4 out_position;
layout(location = 2) out vec4 out_normal;

void main() {
    out_stretch = vec4(v_stretch * frame.light_map.y, 0.0, 0.0, 1.0);
    out_position = vec4(v_pos, 1.0);
    // w: the texel's side on the surface, for the shadow lookup's footprint.
    out_normal = vec4(v_normal, v_stretch * frame.light_map.y);
}
