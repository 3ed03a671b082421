#version 460
// Screen-space diffusion's composite: albedo x the blurred irradiance, plus the specular and
// rim the final pass kept apart; then exposure, the tone map and sRGB, as final.frag ends.
// Drawn at z = 1 against the final pass's depth (the background keeps its clear); pixels
// the depth test passes that are not skin (a host's own geometry) are discarded.
#include "frame.glsl"

layout(set = 0, binding = 1) uniform sampler2D diffuse;   // rgb: blurred E
layout(set = 0, binding = 2) uniform sampler2D specular;  // rgb: specular + rim
layout(set = 0, binding = 3) uniform sampler2D albedo;    // rgb: linear albedo
layout(set = 0, binding = 4) uniform sampler2D depth;     // view depth; 0 off the skin
layout(location = 0) out vec4 out_color;

// The same fit as final.frag's (Narkowicz 2015); tests/screen_space.rs checks that the two
// paths agree on an unblurred image.
vec3 aces_filmic(vec3 x) {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    if (texelFetch(depth, p, 0).r <= 0.0) {
        discard;
    }
    vec3 color = texelFetch(albedo, p, 0).rgb * texelFetch(diffuse, p, 0).rgb + texelFetch(specular, p, 0).rgb;
    out_color = vec4(srgb_encode(aces_filmic(color * frame.final_params.x)), 1.0);
}
