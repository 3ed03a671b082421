// d'Eon & Luebke's six-Gaussian skin profile (GPU Gems 3, ch. 14). Mirrors
// src/reference/profile.rs.
#ifndef DERMIS_PROFILE_GLSL
#define DERMIS_PROFILE_GLSL

const float PROFILE_VARIANCE[6] = float[6](0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41);
const vec3 PROFILE_WEIGHT[6] = vec3[6](
    vec3(0.233, 0.455, 0.649),
    vec3(0.100, 0.336, 0.344),
    vec3(0.118, 0.198, 0.0),
    vec3(0.113, 0.007, 0.007),
    vec3(0.358, 0.004, 0.0),
    vec3(0.078, 0.0, 0.0));

// Transmittance through `d_mm` of skin: sum w_i exp(-d^2 / 2 v_i); 1 at d = 0.
vec3 transmittance(float d_mm) {
    vec3 t = vec3(0.0);
    for (int i = 0; i < 6; ++i) {
        t += PROFILE_WEIGHT[i] * exp(-d_mm * d_mm / (2.0 * PROFILE_VARIANCE[i]));
    }
    return t;
}

#endif
