#version 460
// The UV-stretch pass: the mesh rasterized with its UVs as position, as texlight.vert does
// (the same positions, so the same texels and the same interpolation), carrying the
// per-vertex UV stretch and the position and normal the lighting pass reads per texel.
layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 6) in vec2 in_light_uv;  // the light map's UVs (Vertex::light_uv)
layout(location = 4) in float in_stretch;
layout(location = 0) out float v_stretch;
layout(location = 1) out vec3 v_pos;
layout(location = 2) out vec3 v_normal;

void main() {
    v_stretch = in_stretch;
    v_pos = in_pos;
    v_normal = in_normal;
    // OBJ v = 0 is the bottom image row; Vulkan NDC y = -1 is the top row.
    // z = 0: the coverage depth, below CULL_TEST_Z on every covered texel (the clear, 1.0,
    // marks the gutter).
    gl_Position = vec4(in_light_uv.x * 2.0 - 1.0, 1.0 - 2.0 * in_light_uv.y, 0.0, 1.0);
}
