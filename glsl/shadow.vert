#version 460
// Shadow map pass: depth only, from the key light.
#include "frame.glsl"
layout(location = 0) in vec3 in_pos;
void main() {
    gl_Position = frame.shadow_view_proj * vec4(in_pos, 1.0);
}
