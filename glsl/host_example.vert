#version 460
// Used only by examples/embed.rs, the example host engine: a background quad at the far
// plane and a floor quad, from gl_VertexIndex (no vertex buffers).
layout(push_constant) uniform Push {
    mat4 view_proj;
    vec4 params;  // x: 0 background, 1 floor; y: floor height; z: floor half-size
} pc;
layout(location = 0) out vec3 v_pos;
void main() {
    // Branch-free (selects, not ifs): see tests/spirv.rs, no_vertex_shader_branches.
    int i = gl_VertexIndex;
    vec2 c = vec2(mix(-1.0, 1.0, i == 1 || i == 2 || i == 4), mix(-1.0, 1.0, i >= 2 && i <= 4));
    vec3 floor_pos = vec3(c.x * pc.params.z, pc.params.y, c.y * pc.params.z);
    bool background = pc.params.x < 0.5;
    v_pos = mix(floor_pos, vec3(c, 0.0), bvec3(background));
    gl_Position = mix(pc.view_proj * vec4(floor_pos, 1.0), vec4(c, 0.9999, 1.0), bvec4(background));
}
