#version 460
// The final pass's depth pre-pass: the mesh's position alone, through the same expression
// as final.vert, so the shading draw's EQUAL test meets the depths this writes bit for bit
// (tests/root/final_pass.rs: depth_prepass_changes_no_pixel). Reading one attribute and
// writing no varyings keeps the pre-pass's vertex work small: lavapipe runs a draw's
// vertices and triangle setup on one thread, before its rasterizer threads start.
#include "frame.glsl"
layout(location = 0) in vec3 in_pos;
// Invariant where the driver honours it: see final.vert.
#ifdef DERMIS_INVARIANT
invariant gl_Position;
#endif
void main() {
    gl_Position = frame.view_proj * vec4(in_pos, 1.0);
}
