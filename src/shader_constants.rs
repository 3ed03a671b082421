// The constants that the shaders and the Rust side share, in one place. build.rs
// `include!`s this file and passes each to glslang as a macro definition (`glsl_macros`),
// so the GLSL never restates them. (No inner doc comment: `include!` cannot take one.)

/// Most lights in a scene (`MAX_LIGHTS` in the shaders: the frame uniforms' array).
pub const MAX_LIGHTS: usize = 4;

/// Most taps in a blur table (`MAX_TAPS` in the shaders: the tap table's array is twice it).
pub const MAX_TAPS: usize = 64;

/// Most taps in a 1-D pass of the screen-space diffusion (`MAX_SCREEN_TAPS` in the shaders).
pub const MAX_SCREEN_TAPS: usize = 63;

/// The depth the blur passes draw at (`CULL_TEST_Z`): texels whose texture-lighting depth
/// is below it run the blur, the others are culled by early-Z.
pub const CULL_TEST_Z: f32 = 0.5;

/// The thickest body the geometry map stores, mm (`THICKNESS_MAX_MM` in the shaders):
/// transmittance through it is below 1e-30, so thicker parts are stored as this.
pub const THICKNESS_MAX_MM: f32 = 50.0;

/// The body thickness's switch from a part's own thickness t to the chord toward the
/// light (`BODY_OWN_CHORD` in the shaders, a vec2): the chord through the part alone is
/// t / wrap; from `.0` to `.1` times that, smoothstep, the chord takes over (something else
/// lies between). `BODY_MIN_WRAP` bounds the wrap below in t / wrap.
pub const BODY_OWN_CHORD: (f32, f32) = (1.25, 2.0);

/// See [`BODY_OWN_CHORD`].
pub const BODY_MIN_WRAP: f32 = 0.05;

/// The rim light's weight over the geometry map's openness: 0 below `RIM_OPENNESS.0`, 1
/// above `RIM_OPENNESS.1`, smoothstep between (`RIM_OPENNESS_LO`, `RIM_OPENNESS_HI`).
pub const RIM_OPENNESS: (f32, f32) = (0.8, 1.0);

/// The final pass's light-map footprint: below this share of coverage in its bilinear
/// sample (a part of a chart thinner than a texel), four diagonal taps widen it
/// (`LIGHT_FOOTPRINT_MIN_COVERAGE`; `reference::final_pass::light_footprint`).
pub const LIGHT_FOOTPRINT_MIN_COVERAGE: f32 = 0.05;

/// d'Eon & Luebke's skin profile, a sum of six Gaussians (GPU Gems 3, ch. 14, Table 14-1):
/// (variance in mm², weights red, green, blue). `PROFILE_VARIANCE` and `PROFILE_WEIGHT` in
/// the shaders.
pub const DEON_GAUSSIANS: [(f64, [f64; 3]); 6] = [
    (0.0064, [0.233, 0.455, 0.649]),
    (0.0484, [0.100, 0.336, 0.344]),
    (0.187, [0.118, 0.198, 0.0]),
    (0.567, [0.113, 0.007, 0.007]),
    (1.99, [0.358, 0.004, 0.0]),
    (7.41, [0.078, 0.0, 0.0]),
];

/// The macro definitions glslang gets: (name, GLSL expression).
pub fn glsl_macros() -> Vec<(&'static str, String)> {
    // f32 literals as GLSL reads them: Rust's shortest round-trip form, with a ".0" kept.
    let lit = |v: f64| format!("{:?}", v as f32);
    let variances: Vec<String> = DEON_GAUSSIANS.iter().map(|g| lit(g.0)).collect();
    let weights: Vec<String> =
        DEON_GAUSSIANS.iter().map(|g| format!("vec3({}, {}, {})", lit(g.1[0]), lit(g.1[1]), lit(g.1[2]))).collect();
    vec![
        ("MAX_LIGHTS", MAX_LIGHTS.to_string()),
        ("MAX_TAPS", MAX_TAPS.to_string()),
        ("MAX_SCREEN_TAPS", MAX_SCREEN_TAPS.to_string()),
        ("CULL_TEST_Z", lit(CULL_TEST_Z as f64)),
        ("THICKNESS_MAX_MM", lit(THICKNESS_MAX_MM as f64)),
        ("RIM_OPENNESS_LO", lit(RIM_OPENNESS.0 as f64)),
        ("BODY_OWN_CHORD", format!("vec2({}, {})", lit(BODY_OWN_CHORD.0 as f64), lit(BODY_OWN_CHORD.1 as f64))),
        ("BODY_MIN_WRAP", lit(BODY_MIN_WRAP as f64)),
        ("LIGHT_FOOTPRINT_MIN_COVERAGE", lit(LIGHT_FOOTPRINT_MIN_COVERAGE as f64)),
        ("RIM_OPENNESS_HI", lit(RIM_OPENNESS.1 as f64)),
        ("PROFILE_GAUSSIANS", DEON_GAUSSIANS.len().to_string()),
        ("PROFILE_VARIANCES", format!("float[{}]({})", variances.len(), variances.join(", "))),
        ("PROFILE_WEIGHTS", format!("vec3[{}]({})", weights.len(), weights.join(", "))),
    ]
}
