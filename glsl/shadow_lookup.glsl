// The key light's shadow-map lookups in the lighting pass.
#ifndef DERMIS_SHADOW_LOOKUP_GLSL
#define DERMIS_SHADOW_LOOKUP_GLSL

// What one texel reads from the key light's shadow map.
struct KeyLookup {
    // 1 = lit, 0 = shadowed: the PCF at the offset lookup point (1 where N.L <= 0, the
    // shadows are off, or the point lies on the shadow camera's plane).
    float vis;
    // Where N.L <= 0: the depth of the shadow-map texel nearest the inset point (for
    // transmittance).
    float d_near;
    // The lookup point in the shadow map: (uv, depth).
    vec3 s;
    // False on the shadow camera's plane (no lookup).
    bool valid;
};

// One lookup point per texel, one transform and one set of fetches for both of the key
// light's reads. Where N.L > 0 the texel needs the PCF at `p` offset along the normal
// against acne (a constant part for concave edges, growing toward grazing light); where
// N.L <= 0 its N.L is 0 and it needs only the depth at `p` inset along -N, for the light
// transmitted through the body. lavapipe runs every branch of a fragment shader masked, so
// two lookups would cost twice; sharing them costs once.
//
// The PCF is an n x n grid of bilinear depth-compare taps spread over +-r texels
// (n = quality.pcf_grid, a specialization constant at the call so that the grid unrolls),
// computed from textureGather of the raw depths: the same four texels and weights a
// bilinear compare sampler uses (the shadow sampler's border is white, i.e. lit), and the
// centre tap's four depths give the nearest texel for transmittance for free.
KeyLookup key_lookup(sampler2D depth_map, vec3 p, vec3 N, vec3 L, int n) {
    float ndl = dot(N, L);
    bool front = ndl > 0.0;
    float cos_t = clamp(ndl, 0.0, 1.0);
    float sin_t = sqrt(1.0 - cos_t * cos_t);
    vec3 q = p + N * (frame.shadow_params.y * (front ? 1.0 + 2.0 * sin_t : -1.0));
    vec4 c = frame.shadow_view_proj * vec4(q, 1.0);
    KeyLookup k;
    // Guard: a point on the shadow camera's plane would divide by zero.
    k.valid = abs(c.w) >= 1e-20;
    k.s = c.xyz / c.w;
    vec2 uv = k.s.xy * 0.5 + 0.5;
    float texel = frame.shadow_params.x;
    vec2 size = vec2(textureSize(depth_map, 0));
    vec2 step_uv = vec2(frame.shadow_params.z * texel);
    float sum = 0.0;
    k.d_near = 1.0;
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
            vec2 o = n > 1 ? (vec2(x, y) / float(n - 1) * 2.0 - 1.0) : vec2(0.0);
            vec2 t = uv + o * step_uv;
            // (i0, j1), (i1, j1), (i1, j0), (i0, j0) of the bilinear footprint.
            vec4 d = textureGather(depth_map, t, 0);
            vec4 lit = step(vec4(k.s.z), d);
            vec2 f = fract(t * size - 0.5);
            sum += mix(mix(lit.w, lit.z, f.x), mix(lit.x, lit.y, f.x), f.y);
            if (2 * x == n - 1 && 2 * y == n - 1) {
                k.d_near = f.y >= 0.5 ? (f.x >= 0.5 ? d.y : d.x) : (f.x >= 0.5 ? d.z : d.w);
            }
        }
    }
    if (n % 2 == 0) {
        // No centre tap: the nearest texel's own gather.
        vec4 d = textureGather(depth_map, uv, 0);
        vec2 f = fract(uv * size - 0.5);
        k.d_near = f.y >= 0.5 ? (f.x >= 0.5 ? d.y : d.x) : (f.x >= 0.5 ? d.z : d.w);
    }
    k.vis = front && k.valid && frame.shadow_params.w >= 0.5 ? sum / float(n * n) : 1.0;
    return k;
}

// Distance from the shadow camera for a shadow-map depth, in mesh units.
float shadow_linear_depth(float z) {
    float n = frame.shadow_depth.x, f = frame.shadow_depth.y;
    // Orthographic (directional key light): linear in z. Perspective (spot): hyperbolic.
    return frame.shadow_depth.z > 0.5 ? n + z * (f - n) : n * f / max(f - z * (f - n), 1e-20);
}

#endif
