//! Colour conversions shared by the bakes, the references, the readbacks and the tests, so
//! that every path rounds the same way. The shaders' `srgb_encode` (glsl/common.glsl) is
//! the same curve.

/// The sRGB transfer function (linear → encoded), in f64 (references, tests).
pub fn srgb_encode(c: f64) -> f64 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The same curve in f32 (bakes that feed textures; f32 keeps their bytes what they were).
pub fn srgb_encode_f32(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Its inverse (encoded → linear).
pub fn srgb_decode(c: f64) -> f64 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A [0, 1] value as an 8-bit UNORM byte: clamped, rounded to nearest (NaN gives 0).
pub fn unorm8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}
