// PCF lookup of the key light's shadow map.
#ifndef DERMIS_SHADOW_LOOKUP_GLSL
#define DERMIS_SHADOW_LOOKUP_GLSL

// The lookup point: `p` offset along the normal against acne, by a constant part (for
// concave edges where triangles meet) growing toward grazing light (steep receivers).
vec3 shadow_lookup_point(vec3 p, vec3 N, vec3 L) {
    float cos_t = clamp(dot(N, L), 0.0, 1.0);
    float sin_t = sqrt(1.0 - cos_t * cos_t);
    return p + N * frame.shadow_params.y * (1.0 + 2.0 * sin_t);
}

// 1 = lit, 0 = shadowed. `n`: the PCF grid's side, a specialization constant at the call so
// that the driver unrolls the grid.
float shadow_pcf(sampler2DShadow map, vec3 p, vec3 N, vec3 L, int n) {
    if (frame.shadow_params.w < 0.5) return 1.0;
    vec3 q = shadow_lookup_point(p, N, L);
    vec4 c = frame.shadow_view_proj * vec4(q, 1.0);
    // Guard: a point on the shadow camera's plane would divide by zero.
    if (abs(c.w) < 1e-20) return 1.0;
    vec3 s = c.xyz / c.w;
    vec2 uv = s.xy * 0.5 + 0.5;
    float texel = frame.shadow_params.x;
    float r = frame.shadow_params.z;
    // An n x n grid of bilinear-compare taps spread over +-r texels (n = quality.pcf_grid).
    float sum = 0.0;
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
            vec2 o = n > 1 ? (vec2(x, y) / float(n - 1) * 2.0 - 1.0) : vec2(0.0);
            sum += texture(map, vec3(uv + o * r * texel, s.z));
        }
    }
    return sum / float(n * n);
}

// Where the key light's shadow map puts `p`: (uv, depth). w = 0 when behind the light.
vec4 shadow_coord(vec3 p) {
    vec4 c = frame.shadow_view_proj * vec4(p, 1.0);
    if (abs(c.w) < 1e-20) return vec4(0.0);
    vec3 s = c.xyz / c.w;
    return vec4(s.xy * 0.5 + 0.5, s.z, 1.0);
}

// Distance from the shadow camera for a shadow-map depth, in mesh units.
float shadow_linear_depth(float z) {
    float n = frame.shadow_depth.x, f = frame.shadow_depth.y;
    // Orthographic (directional key light): linear in z. Perspective (spot): hyperbolic.
    return frame.shadow_depth.z > 0.5 ? n + z * (f - n) : n * f / max(f - z * (f - n), 1e-20);
}

#endif
