#version 460
// Opaque shadow geometry: its depth also goes into the shadow buffer's alpha channel, as
// the slides give it (the colour attachment's write mask is A only).
layout(location = 0) out vec4 out_color;
void main() {
    out_color = vec4(0.0, 0.0, 0.0, gl_FragCoord.z);
}
