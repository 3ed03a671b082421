#version 460
// Used only by examples/embed.rs: a vertical gradient background, a checkered floor.
layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 params;
} pc;
layout(location = 0) in vec3 v_pos;
layout(location = 0) out vec4 out_color;
void main() {
    if (pc.params.x < 0.5) {
        out_color = vec4(mix(vec3(0.32, 0.36, 0.45), vec3(0.08, 0.09, 0.12), v_pos.y * 0.5 + 0.5), 1.0);
    } else {
        vec2 cell = floor(v_pos.xz);
        float check = mod(cell.x + cell.y, 2.0);
        out_color = vec4(mix(vec3(0.22, 0.2, 0.18), vec3(0.42, 0.4, 0.36), check), 1.0);
    }
}
