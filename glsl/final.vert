#version 460
// Final pass: the mesh from the camera.
#include "frame.glsl"
layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent;
layout(location = 6) in vec2 in_light_uv;
layout(location = 0) out vec3 v_pos;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec2 v_uv;
layout(location = 3) out vec4 v_tangent;
layout(location = 4) out vec2 v_light_uv;
// The depth pre-pass (final_depth.vert) and this shader compute gl_Position by the same
// expression: the shading draw's EQUAL test needs the same depth bit for bit. Declared
// invariant (build.rs compiles *_invariant.vert with DERMIS_INVARIANT) wherever the driver
// honours it; Mesa before 24 drops the decoration glslang puts on gl_PerVertex's member
// with a warning (gpu::Context::honours_invariant_position), and gets the plain module.
#ifdef DERMIS_INVARIANT
invariant gl_Position;
#endif
void main() {
    v_pos = in_pos;
    v_normal = in_normal;
    v_uv = in_uv;
    v_tangent = in_tangent;
    v_light_uv = in_light_uv;
    gl_Position = frame.view_proj * vec4(in_pos, 1.0);
}
