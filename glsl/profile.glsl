// d'Eon & Luebke's six-Gaussian skin profile (GPU Gems 3, ch. 14). The numbers come from
// build.rs (PROFILE_GAUSSIANS, PROFILE_VARIANCES, PROFILE_WEIGHTS: src/shader_constants.rs).
#ifndef DERMIS_PROFILE_GLSL
#define DERMIS_PROFILE_GLSL

const float PROFILE_VARIANCE[PROFILE_GAUSSIANS] = PROFILE_VARIANCES;
const vec3 PROFILE_WEIGHT[PROFILE_GAUSSIANS] = PROFILE_WEIGHTS;

// Transmittance through `d_mm` of skin: sum w_i exp(-d^2 / 2 v_i); 1 at d = 0.
vec3 transmittance(float d_mm) {
    vec3 t = vec3(0.0);
    for (int i = 0; i < PROFILE_GAUSSIANS; ++i) {
        t += PROFILE_WEIGHT[i] * exp(-d_mm * d_mm / (2.0 * PROFILE_VARIANCE[i]));
    }
    return t;
}

#endif
