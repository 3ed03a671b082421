#version 460
// Final pass: albedo x blurred light, bump-mapped specular with a per-pixel exponent
// (dimmed by the blurred light's luminance for the shadowing light), rim light when
// backlit; exposure, filmic tone map, sRGB encode.
#include "frame.glsl"
#include "geometry.glsl"

layout(constant_id = 0) const bool SPECULAR = true;
layout(constant_id = 1) const bool RIM = true;
// 1: write only the specular term (for --dump).
layout(constant_id = 2) const int OUTPUT_MODE = 0;
// The scene's light count (`frame.counts.x`), fixed per pipeline: the light loops' trip
// count known at compile time, as in texlight.frag.
layout(constant_id = 3) const int LIGHT_COUNT = 1;
// What the colour attachment gets (OutputEncoding): 0 tone-mapped and sRGB-encoded (UNORM
// targets), 1 tone-mapped and linear (an *_SRGB attachment encodes), 2 exposed linear
// radiance (a host's HDR target, tone-mapped later by the host).
layout(constant_id = 4) const int ENCODING = 0;
// How the blurred light map is read between its texels (LightMapFilter): false one
// bilinear tap, true the cubic B-spline.
layout(constant_id = 5) const bool LIGHT_MAP_BICUBIC = true;

layout(set = 0, binding = 1) uniform sampler2D light_map;
layout(set = 0, binding = 2) uniform sampler2D albedo_map;
layout(set = 0, binding = 3) uniform sampler2D normal_map;
layout(set = 0, binding = 4) uniform sampler2D specular_map;
layout(set = 0, binding = 5) uniform sampler2D exponent_map;
layout(set = 0, binding = 6) uniform sampler2D geometry_map;

layout(location = 0) in vec3 v_pos;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;
layout(location = 3) in vec4 v_tangent;
layout(location = 4) in vec2 v_light_uv;
layout(location = 0) out vec4 out_color;

#ifdef DERMIS_SCREEN_OUTPUTS
// The screen-space diffusion's G-buffer (build.rs compiles this file a second time with
// DERMIS_SCREEN_OUTPUTS, as final_screen.frag; glsl/ssss.frag blurs it):
// out_color = (unblurred irradiance E, kernel size), then the specular and rim (added after
// the blur), the albedo (applied after the blur, as the truth applies it: albedo x M), and
// the view depth in mesh units (0 off the skin).
layout(set = 0, binding = 7) uniform sampler2D kernel_size_map;
layout(location = 1) out vec4 out_specular;
layout(location = 2) out vec4 out_albedo;
layout(location = 3) out float out_depth;
#endif

vec3 aces_filmic(vec3 x) {
    // Narkowicz 2015 fit of the ACES curve.
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

float fresnel_schlick(float f0, float cos_t) {
    float m = clamp(1.0 - cos_t, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (1.0 - f0) * m2 * m2 * m;
}

// The light map at `p` through the cubic B-spline: 4 x 4 texels in four bilinear taps, each
// placed between its two texels per axis where their weights' ratio puts it (Sigg &
// Hadwiger, GPU Gems 2, ch. 20). The weights are positive and sum to 1, so the premultiplied
// coverage filters as the irradiance does. `reference::blur::bspline` is its reference.
vec4 light_map_bspline(vec2 p) {
    vec2 size = vec2(textureSize(light_map, 0));
    vec2 x = p * size - 0.5;
    vec2 i = floor(x);
    vec2 t = x - i;
    vec2 s = 1.0 - t;
    vec2 w0 = s * s * s / 6.0;
    vec2 w1 = (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0;
    vec2 w3 = t * t * t / 6.0;
    vec2 w2 = 1.0 - w0 - w1 - w3;
    vec2 g0 = w0 + w1;
    vec2 g1 = w2 + w3;
    // Texel k's centre is at (k + 0.5) / size: the first tap lies between texels i - 1 and
    // i, the second between i + 1 and i + 2.
    vec2 c0 = (i - 0.5 + w1 / g0) / size;
    vec2 c1 = (i + 1.5 + w3 / g1) / size;
    return g0.y * (g0.x * texture(light_map, c0) + g1.x * texture(light_map, vec2(c1.x, c0.y)))
        + g1.y * (g0.x * texture(light_map, vec2(c0.x, c1.y)) + g1.x * texture(light_map, c1));
}

void main() {
    vec2 uv = vec2(v_uv.x, 1.0 - v_uv.y);  // images are stored top row first
    vec2 light_uv = vec2(v_light_uv.x, 1.0 - v_light_uv.y);  // the light map's own UVs
    vec3 Ng = safe_normalize(v_normal, vec3(0.0, 0.0, 1.0));
    vec3 V = safe_normalize(frame.camera_pos.xyz - v_pos, Ng);

    // Blurred irradiance, un-premultiplied by coverage (alpha 1 = outside the mesh), so
    // bilinear taps that straddle a UV seam do not darken it. Where the footprint is almost
    // all outside (under 5 %: a tooth of a chart thinner than a texel, whose texel centres no
    // triangle covers), four more taps a texel off diagonally widen it to 4×4 texels rather
    // than returning black (`reference::final_pass::light_footprint`).
    // The four wide taps only where the footprint is thin: elsewhere they were fetched and
    // thrown away (the same values either way).
    vec4 lm = LIGHT_MAP_BICUBIC ? light_map_bspline(light_uv) : texture(light_map, light_uv);
    bool thin = 1.0 - lm.a < LIGHT_FOOTPRINT_MIN_COVERAGE;
    vec4 fp = lm;
    if (thin) {
        vec2 texel = 1.0 / vec2(textureSize(light_map, 0));
        fp += texture(light_map, light_uv + vec2(-texel.x, -texel.y)) + texture(light_map, light_uv + vec2(texel.x, -texel.y))
            + texture(light_map, light_uv + vec2(-texel.x, texel.y)) + texture(light_map, light_uv + texel);
    }
    vec3 E = fp.rgb / max((thin ? 5.0 : 1.0) - fp.a, 1e-3);
    vec3 albedo = texture(albedo_map, uv).rgb;
    vec3 color = albedo * E;
    vec3 spec_only = vec3(0.0);

    if (SPECULAR || RIM) {
        // Tangent frame: T = dP/du, B = sign * cross(N, T) = dP/dv (OBJ v-up), which is the
        // normal map's green axis (OpenGL convention).
        vec3 T = v_tangent.xyz - Ng * dot(Ng, v_tangent.xyz);
        T = safe_normalize(T, abs(Ng.x) < 0.9 ? normalize(cross(Ng, vec3(1, 0, 0))) : normalize(cross(Ng, vec3(0, 1, 0))));
        float handed = v_tangent.w < 0.0 ? -1.0 : 1.0;
        vec3 B = cross(Ng, T) * handed;
        vec3 tn = texture(normal_map, uv).rgb * 2.0 - 1.0;
        vec3 N = safe_normalize(T * tn.x + B * tn.y + Ng * tn.z, Ng);
        float ks = texture(specular_map, uv).r;
        float expo = mix(frame.exponent_range.x, frame.exponent_range.y, texture(exponent_map, uv).r);
        float ndv = max(dot(N, V), 0.0);
        float rim_open = RIM ? rim_openness(texture(geometry_map, light_uv)) : 0.0;

        // Shadow dimming (slides): the shadowing light's specular is scaled by the blurred
        // light's luminance, relative to the unshadowed irradiance here, so that it is ~1
        // in light and ~0 in shadow whatever the light's intensity.
        vec3 E_open = vec3(0.0);
        for (int i = 0; i < LIGHT_COUNT; ++i) {
            vec3 L;
            float atten;
            light_at(i, v_pos, L, atten);
            E_open += frame.lights[i].radiance.rgb * max(dot(Ng, L), 0.0) * atten;
        }
        float dim = clamp(luminance(E) / max(luminance(E_open), 1e-6), 0.0, 1.0);

        for (int i = 0; i < LIGHT_COUNT; ++i) {
            vec3 L;
            float atten;
            light_at(i, v_pos, L, atten);
            vec3 rad = frame.lights[i].radiance.rgb * atten;
            if (SPECULAR) {
                float ndl = max(dot(N, L), 0.0);
                vec3 H = safe_normalize(L + V, N);
                float ndh = max(dot(N, H), 0.0);
                // Normalised Blinn-Phong. Guard: pow(0, 0) is undefined, so the base is > 0.
                float d = (expo + 8.0) / (8.0 * 3.14159265) * pow(max(ndh, 1e-6), max(expo, 1e-3));
                float f = fresnel_schlick(frame.final_params.w, max(dot(H, V), 0.0));
                float shadow = frame.lights[i].radiance.w > 0.5 ? dim : 1.0;
                vec3 s = rad * (ks * frame.final_params.y * d * f * ndl * shadow);
                spec_only += s;
            }
            if (RIM) {
                // Rim light: dot(-L, V) x Fresnel; only when the light is behind the object,
                // and not in creases (the geometry map's openness).
                float back = max(dot(-L, V), 0.0);
                color += rad * albedo * (frame.final_params.z * back * fresnel_schlick(0.0, ndv) * rim_open);
            }
        }
    }
    color += spec_only;
#ifdef DERMIS_SCREEN_OUTPUTS
    out_color = vec4(E, textureLod(kernel_size_map, light_uv, 0.0).r);
    out_specular = vec4(color - albedo * E, 1.0);
    out_albedo = vec4(albedo, 1.0);
    out_depth = 1.0 / gl_FragCoord.w;  // clip w: the view depth
    return;
#endif
    vec3 outc = OUTPUT_MODE == 1 ? spec_only : color;
    vec3 exposed = outc * frame.final_params.x;
    if (ENCODING == 2) {
        out_color = vec4(exposed, 1.0);
        return;
    }
    vec3 mapped = aces_filmic(exposed);
    out_color = vec4(ENCODING == 1 ? mapped : srgb_encode(mapped), 1.0);
}
