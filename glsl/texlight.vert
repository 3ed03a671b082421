#version 460
// The texture-lighting pass's culling depth: the mesh rasterized with its UVs as position,
// depth only (the lighting itself is a full-screen pass, texlight.frag).
// z carries the early-Z culling decision: z < CULL_TEST_Z where the camera will use the
// texel (front-facing, near enough, inside the frustum), z > CULL_TEST_Z elsewhere.
#include "frame.glsl"
layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec3 in_normal;
layout(location = 6) in vec2 in_light_uv;  // the light map's UVs (Vertex::light_uv)
// The normal cones grown by the lighting's culling reach (x) and by the blur's (y).
layout(location = 5) in vec2 in_cone;
// Which culling depth this draw writes: false the lighting's (cones x, margins xy), true the
// blur's (cones y, margins zw). The blur's margin is narrower: a pass reads the pass before
// within its radius, while the lighting must light all that every pass reads.
layout(constant_id = 0) const bool BLUR_MARGIN = false;

void main() {
    // Visibility score, > 0 where visible; the minimum over the enabled tests.
    // Every test is computed and the disabled ones are selected away (mix with a bool is a
    // select, so a disabled test's inf or NaN never reaches the score). No branches on
    // purpose: on lavapipe (Mesa 22.3) a vertex shader with real control flow makes every
    // draw allocate about 250 KB in the driver that is freed only when the device is
    // destroyed (README, "Known driver issues"; tests/soak.rs guards it).
    vec3 to_eye = frame.camera_pos.xyz - in_pos;
    float dist = length(to_eye);
    vec3 n = safe_normalize(in_normal, vec3(0.0));
    // The normal cone makes the test conservative for the faces around this vertex.
    vec2 margin = mix(frame.cull_margin.xy, frame.cull_margin.zw, bvec2(BLUR_MARGIN));
    float facing = dot(n, to_eye / max(dist, 1e-20)) + mix(in_cone.x, in_cone.y, BLUR_MARGIN);
    float near_enough = (frame.cull.w + margin.y - dist) / max(frame.cull.w, 1e-20);
    vec4 c = frame.view_proj * vec4(in_pos, 1.0);
    // Behind the camera counts as outside. The margin is in clip units (a distance from the
    // side planes, whatever the depth).
    float in_frustum = mix(-1.0, (c.w + margin.x - max(abs(c.x), abs(c.y))) / c.w, c.w > 1e-20);
    float score = 1.0;
    score = min(score, mix(1.0, facing, frame.cull.x > 0.5));
    score = min(score, mix(1.0, near_enough, frame.cull.y > 0.5));
    score = min(score, mix(1.0, in_frustum, frame.cull.z > 0.5));
    // Covered texels get z in [0.01, 0.99]; the clear (1.0) marks texels no triangle covers.
    float z = CULL_TEST_Z - 0.49 * clamp(score, -1.0, 1.0);
    // OBJ v = 0 is the bottom image row; Vulkan NDC y = -1 is the top row.
    gl_Position = vec4(in_light_uv.x * 2.0 - 1.0, 1.0 - 2.0 * in_light_uv.y, z, 1.0);
}
