//! The diffusion kernel: the maths that the GPU path and the CPU references share — d'Eon's
//! skin profile, its reach, and the blur's tap tables. It is the lowest layer but `gpu`: the
//! scene, the passes, the renderer and the lab's references all build on it, and it imports
//! none of them.

pub mod profile;
pub mod taps;

pub use crate::shader_constants::MAX_TAPS;

/// How far the blur gathers light at kernel size 1, in mm: the uniform disc's radius, the
/// profile-matched table's farthest tap, or the profile's reach for the peer. The culling
/// margins follow it.
/// `taps` is the blur's tap count and `max_radius_mm` the uniform disc's radius (the
/// scene's `quality.blur_taps` and `material.max_radius_mm`).
pub fn blur_reach_mm(kernel: KernelKind, taps: u32, max_radius_mm: f32) -> f32 {
    match kernel {
        KernelKind::Uniform => max_radius_mm,
        KernelKind::Profile => {
            taps::profile_kernel(taps as usize).iter().map(|t| t.offset[0].hypot(t.offset[1])).fold(0.0, f32::max)
        }
        KernelKind::Sog => profile::reach_mm() as f32,
    }
}

/// Blur kernel shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum KernelKind {
    /// The seed's uniform Poisson disc, radius = kernel size × `max_radius_mm`.
    #[default]
    Uniform,
    /// Taps and weights importance-sampled from d'Eon's profile (per channel), scaled by
    /// the kernel size (1 = the profile itself); `max_radius_mm` does not apply.
    Profile,
    /// The peer: d'Eon's separable sum of six Gaussians (18 passes; `blur_taps` per 1-D
    /// pass; `blur_passes` > 0 turns it on).
    Sog,
}

impl KernelKind {
    /// Every kernel, as a scene file names it.
    pub const NAMES: [(&'static str, KernelKind); 3] =
        [("uniform", KernelKind::Uniform), ("profile", KernelKind::Profile), ("sog", KernelKind::Sog)];

    /// The name a scene file uses.
    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|(_, k)| *k == self).map_or("uniform", |(n, _)| n)
    }
}
