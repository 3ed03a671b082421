//! The diffusion kernel: the maths that the GPU path and the CPU references share — d'Eon's
//! skin profile, its reach, and the blur's tap tables. It sits above the scene (it reads the
//! scene's quality and material radius) and below everything else that uses it: passes,
//! renderer, references.

pub mod profile;
pub mod taps;

pub use crate::shader_constants::MAX_TAPS;

use crate::scene::{KernelKind, Scene};

/// How far the blur gathers light at kernel size 1, in mm: the uniform disc's radius, the
/// profile-matched table's farthest tap, or the profile's reach for the peer. The culling
/// margins follow it.
pub fn blur_reach_mm(scene: &Scene) -> f32 {
    let q = &scene.quality;
    match q.kernel {
        KernelKind::Uniform => scene.material.max_radius_mm,
        KernelKind::Profile => taps::profile_kernel(q.blur_taps as usize)
            .iter()
            .map(|t| t.offset[0].hypot(t.offset[1]))
            .fold(0.0, f32::max),
        KernelKind::Sog => profile::reach_mm() as f32,
    }
}
