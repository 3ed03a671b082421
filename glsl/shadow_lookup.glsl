// PCF lookup of the key light's shadow map.
#ifndef DERMIS_SHADOW_LOOKUP_GLSL
#define DERMIS_SHADOW_LOOKUP_GLSL

// 1 = lit, 0 = shadowed. `N` offsets the lookup along the normal against acne.
float shadow_pcf(sampler2DShadow map, vec3 p, vec3 N, vec3 L) {
    if (frame.shadow_params.w < 0.5) return 1.0;
    // Normal offset: a constant part against acne where triangles meet at concave edges,
    // growing toward grazing light where the receiver's slope is steep.
    float cos_t = clamp(dot(N, L), 0.0, 1.0);
    float sin_t = sqrt(1.0 - cos_t * cos_t);
    vec3 q = p + N * frame.shadow_params.y * (1.0 + 2.0 * sin_t);
    vec4 c = frame.shadow_view_proj * vec4(q, 1.0);
    // Guard: a point on the shadow camera's plane would divide by zero.
    if (abs(c.w) < 1e-20) return 1.0;
    vec3 s = c.xyz / c.w;
    vec2 uv = s.xy * 0.5 + 0.5;
    float texel = frame.shadow_params.x;
    float r = frame.shadow_params.z;
    float sum = 0.0;
    // 3x3 bilinear-compare taps spread over +-r texels: 36 effective depth tests.
    for (int y = -1; y <= 1; ++y) {
        for (int x = -1; x <= 1; ++x) {
            sum += texture(map, vec3(uv + vec2(x, y) * r * texel, s.z));
        }
    }
    return sum / 9.0;
}

#endif
