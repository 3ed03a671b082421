// The frame's uniform block (set 0, binding 0) and the light loop's helper. Only shaders
// that read the frame include this: the others bind their own resources at binding 0.
// The block is generated from src/shader_interface.rs by build.rs.
#ifndef DERMIS_FRAME_GLSL
#define DERMIS_FRAME_GLSL

#include "common.glsl"
#include "generated/frame.glsl"

// Direction to light `i` from `p` and its distance attenuation (1 for directional lights).
// Whether any light may be a spot (specialization constant 15; true unless a pipeline says
// otherwise). lavapipe runs both sides of a data-dependent `if` for every fragment, so a
// scene with directional lights only should not pay for the spot cone.
layout(constant_id = 15) const bool SPOT_LIGHTS = true;

void light_at(int i, vec3 p, out vec3 L, out float atten) {
    Light l = frame.lights[i];
    if (!SPOT_LIGHTS || l.position.w < 0.5) {
        L = safe_normalize(l.position.xyz, vec3(0.0, 1.0, 0.0));
        atten = 1.0;
    } else {
        vec3 d = l.position.xyz - p;
        L = safe_normalize(d, vec3(0.0, 1.0, 0.0));
        float cos_a = dot(-L, safe_normalize(l.spot.xyz, vec3(0.0, 0.0, -1.0)));
        // smoothstep needs edge0 < edge1; a zero-width cone becomes a hard edge.
        float inner = max(l.spot2.x, l.spot.w + 1e-4);
        atten = smoothstep(l.spot.w, inner, cos_a);
    }
}

#endif
