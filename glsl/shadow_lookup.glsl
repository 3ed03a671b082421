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
// light's reads. Where N.L > 0 the texel needs its visibility, averaged over its footprint
// on the surface; where N.L <= 0 its N.L is 0 and it needs only the depth at `p` inset along
// -N (1.5 shadow texels), for the light transmitted through the body. lavapipe runs every
// branch of a fragment shader masked, so two lookups would cost twice; sharing them costs
// once.
//
// The visibility is an n x n grid of bilinear depth-compare taps (n = quality.pcf_grid, a
// specialization constant at the call so that the grid unrolls), from textureGather of the
// raw depths: the same four texels and weights a bilinear compare sampler uses (the shadow
// sampler's border is white, i.e. lit); the centre tap's four depths give the nearest texel
// for transmittance for free. The grid spans
// - the light-map texel's footprint on the surface: `footprint` (mesh units: the texel's
//   side times quality.shadow_footprint; 0 samples the centre only), on the tangent plane at
//   `p`, projected into the shadow map (so it is foreshortened as the light sees it), and
// - +- quality.pcf_radius shadow texels on top, for softness.
// Each of a tap's four texels is compared against the receiver's tangent plane at that
// texel's centre (receiver-plane depth bias, Isidoro 2006) when `receiver_plane` is 1: a
// flat receiver then needs no slope-scaled offset, and only a small one along the normal
// (quality.shadow_normal_offset shadow texels) and half a texel toward the light for
// curvature and depth rounding. With 0 it is the classic normal offset, growing to 3x toward
// grazing light, compared at the tap's point.
KeyLookup key_lookup(sampler2D depth_map, vec3 p, vec3 N, vec3 L, int n, float footprint, float receiver_plane) {
    float ndl = dot(N, L);
    bool front = ndl > 0.0;
    float cos_t = clamp(ndl, 0.0, 1.0);
    float sin_t = sqrt(1.0 - cos_t * cos_t);
    float texel = frame.shadow_params.x;
    // One shadow texel, in mesh units (the shadow camera spans the bounding sphere).
    float texel_world = frame.shadow_params.y;
    float grow = mix(1.0 + 2.0 * sin_t, 1.0, receiver_plane);
    vec3 q = front ? p + N * (frame.shadow_params.z * texel_world * grow) : p - N * (1.5 * texel_world);
    vec4 c = frame.shadow_view_proj * vec4(q, 1.0);
    KeyLookup k;
    // Guard: a point on the shadow camera's plane would divide by zero.
    k.valid = abs(c.w) >= 1e-20;
    k.s = c.xyz / c.w;
    vec2 uv = k.s.xy * 0.5 + 0.5;
    // The tangent plane at q, in the shadow map: where one shadow texel along each tangent
    // goes (uv and depth), from two more transforms.
    vec3 t1 = safe_normalize(cross(N, abs(N.y) < 0.9 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0)), vec3(1.0, 0.0, 0.0));
    vec3 t2 = cross(N, t1);
    vec4 c1 = frame.shadow_view_proj * vec4(q + t1 * texel_world, 1.0);
    vec4 c2 = frame.shadow_view_proj * vec4(q + t2 * texel_world, 1.0);
    vec3 d1 = vec3(c1.xy / c1.w * 0.5 + 0.5 - uv, c1.z / c1.w - k.s.z);
    vec3 d2 = vec3(c2.xy / c2.w * 0.5 + 0.5 - uv, c2.z / c2.w - k.s.z);
    // The plane's depth gradient in uv: g . d1.xy = d1.z, g . d2.xy = d2.z.
    float det = d1.x * d2.y - d1.y * d2.x;
    vec2 g = abs(det) > 1e-30 ? vec2(d1.z * d2.y - d2.z * d1.y, d2.z * d1.x - d1.z * d2.x) / det : vec2(0.0);
    // Guard: toward grazing light the plane's slope grows without bound (tan of the angle);
    // past 84 degrees it is held (N.L is small there).
    float tan_t = sin_t / max(cos_t, 1e-6);
    g *= receiver_plane * min(1.0, 10.0 / max(tan_t, 1e-6));
    // The reference depth: half a shadow texel toward the light.
    vec4 cl = frame.shadow_view_proj * vec4(q + L * (0.5 * texel_world), 1.0);
    float z_ref = mix(k.s.z, cl.z / cl.w, receiver_plane);
    // Half the footprint along each tangent, in uv, with the plane's depth there.
    float half_fp = 0.5 * footprint / max(texel_world, 1e-20);
    vec2 size = vec2(textureSize(depth_map, 0));
    vec2 pcf_uv = vec2(frame.shadow_params.w * texel);
    float sum = 0.0;
    k.d_near = 1.0;
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
            // The PCF's spread reaches +-r; the footprint's taps are its n x n cells'
            // centres (the midpoint rule for the share of the texel that is lit), the grid
            // turned by atan(1/n) (a rotated grid, as in RGSS antialiasing), so that an edge
            // along either tangent crosses the n^2 taps one at a time: the lit share moves
            // in steps of 1/n^2, not 1/n.
            vec2 o = n > 1 ? (vec2(x, y) / float(n - 1) * 2.0 - 1.0) : vec2(0.0);
            vec2 m0 = (vec2(x, y) + 0.5) / float(n) * 2.0 - 1.0;
            float ca = float(n) * inversesqrt(float(n * n + 1)), sa = inversesqrt(float(n * n + 1));
            vec2 m = vec2(ca * m0.x - sa * m0.y, sa * m0.x + ca * m0.y);
            vec2 t = uv + (m.x * d1.xy + m.y * d2.xy) * half_fp + o * pcf_uv;
            // (i0, j1), (i1, j1), (i1, j0), (i0, j0) of the bilinear footprint.
            vec4 d = textureGather(depth_map, t, 0);
            vec2 f = fract(t * size - 0.5);
            // The receiver plane's depth at each texel's centre.
            vec2 lo = (t - f / size) - uv;
            vec2 hi = lo + 1.0 / size;
            vec4 zp = z_ref + vec4(dot(g, vec2(lo.x, hi.y)), dot(g, hi), dot(g, vec2(hi.x, lo.y)), dot(g, lo));
            vec4 lit = step(zp, d);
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
    k.vis = front && k.valid && frame.counts.w > 0 ? sum / float(n * n) : 1.0;
    return k;
}

// Distance from the shadow camera for a shadow-map depth, in mesh units.
float shadow_linear_depth(float z) {
    float n = frame.shadow_depth.x, f = frame.shadow_depth.y;
    // Orthographic (directional key light): linear in z. Perspective (spot): hyperbolic.
    return frame.shadow_depth.z > 0.5 ? n + z * (f - n) : n * f / max(f - z * (f - n), 1e-20);
}

#endif
