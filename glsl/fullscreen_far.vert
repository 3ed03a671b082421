#version 460
// One triangle covering the viewport at the far plane (z = 1): against the final pass's
// depth, compare GREATER passes where the mesh was drawn and fails on the cleared
// background, so the screen-space passes run on the skin's pixels alone (early-Z).
void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 1.0, 1.0);
}
