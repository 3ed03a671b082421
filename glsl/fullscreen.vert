#version 460
// One triangle covering the viewport, at the early-Z test depth.
#include "common.glsl"
void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(p * 2.0 - 1.0, CULL_TEST_Z, 1.0);
}
