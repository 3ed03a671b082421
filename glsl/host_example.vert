#version 460
// Used only by examples/embed.rs, the example host engine: a background quad at the far
// plane and a floor quad, from gl_VertexIndex (no vertex buffers).
layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 params;  // x: 0 background, 1 floor; y: floor height; z: floor half-size
} pc;
layout(location = 0) out vec3 v_pos;
void main() {
    vec2 c = vec2((gl_VertexIndex == 1 || gl_VertexIndex == 2 || gl_VertexIndex == 4) ? 1.0 : -1.0,
                  (gl_VertexIndex >= 2 && gl_VertexIndex <= 4) ? 1.0 : -1.0);
    if (pc.params.x < 0.5) {
        v_pos = vec3(c, 0.0);
        gl_Position = vec4(c, 0.9999, 1.0);
    } else {
        v_pos = vec3(c.x * pc.params.z, pc.params.y, c.y * pc.params.z);
        gl_Position = pc.view_proj * vec4(v_pos, 1.0);
    }
}
