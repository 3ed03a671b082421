#version 460
// Text over a translucent panel, from an 8x8 bitmap font: glyphs[2c], glyphs[2c+1] hold the
// eight rows of character c, one byte a row, bit 0 the leftmost pixel. Premultiplied output
// for "over" blending. Drawn only inside the panel (viewport and scissor).

layout(std430, set = 0, binding = 0) readonly buffer Font { uint glyphs[]; };
layout(std430, set = 0, binding = 1) readonly buffer Text { uint chars[]; };
#include "generated/overlay_push.glsl"
layout(location = 0) out vec4 out_color;

void main() {
    ivec2 p = (ivec2(gl_FragCoord.xy) - pc.origin) / pc.scale - ivec2(4, 4);  // 4 font px of padding
    ivec2 cell = p >> 3;
    float ink = 0.0;
    if (all(greaterThanEqual(p, ivec2(0))) && cell.x < pc.cols && cell.y < pc.rows) {
        uint c = chars[cell.y * pc.cols + cell.x] & 127u;
        ivec2 b = p & 7;
        uint row = (glyphs[c * 2u + uint(b.y >> 2)] >> (8 * (b.y & 3))) & 255u;
        ink = float((row >> b.x) & 1u);
    }
    out_color = ink > 0.0 ? vec4(0.95, 0.95, 0.9, 1.0) : vec4(0.0, 0.0, 0.0, 0.6);
}
