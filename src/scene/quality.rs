//! The quality settings: what the renderer runs at (sizes, taps, passes, kernel,
//! dilation, culling), its defaults and the presets from the sweep's Pareto front.

pub use crate::kernel::KernelKind;

/// How the blur treats texels outside the mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DilateMode {
    /// No dilation: a plain blur.
    Off,
    /// The slides' rule: if any sample has alpha 1.0, copy the sample with the lowest alpha.
    /// Texels next to a seam then stay unblurred, which leaves a thin line along the scan's
    /// back-of-head cut.
    Slides,
    /// Coverage-weighted blur: outside samples get no weight and outside texels stay
    /// outside. It needs no dilation, because the final pass divides by coverage too, and it
    /// lets early-Z culling skip the gutters. No seam line; the default.
    #[default]
    Coverage,
}

impl DilateMode {
    /// Every mode, as a scene file names it.
    pub const NAMES: [(&'static str, DilateMode); 3] =
        [("coverage", DilateMode::Coverage), ("slides", DilateMode::Slides), ("off", DilateMode::Off)];

    /// The name a scene file uses.
    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|(_, m)| *m == self).map_or("coverage", |(n, _)| n)
    }

    /// Whether texels outside the mesh must run the blur: the slides' rule dilates into
    /// them, and beside a seam the final pass's bilinear taps read a plain blur's gutter.
    /// Only the coverage-weighted blur leaves the gutter as it is, so only it lets the
    /// texture-space passes skip it.
    pub fn blurs_gutter(self) -> bool {
        self != DilateMode::Coverage
    }

    /// The specialization constant value of the blur shader.
    pub fn shader_value(self) -> u32 {
        match self {
            DilateMode::Off => 0,
            DilateMode::Slides => 1,
            DilateMode::Coverage => 2,
        }
    }
}

/// Where the subsurface diffusion runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Diffusion {
    /// In texture space (the paper): the light map is blurred before the final pass.
    #[default]
    Texture,
    /// In screen space (Jimenez et al. 2015, the modern engines' peer): the final pass writes
    /// the unblurred irradiance, the specular and the depth; two separable 1-D passes blur
    /// the irradiance on the skin's pixels; a composite adds albedo and specular.
    Screen,
}

impl Diffusion {
    /// Every mode, as a scene file names it.
    pub const NAMES: [(&'static str, Diffusion); 2] = [("texture", Diffusion::Texture), ("screen", Diffusion::Screen)];

    /// The name a scene file uses.
    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|(_, k)| *k == self).map_or("texture", |(n, _)| n)
    }
}

/// How the final pass reconstructs the blurred light map between its texels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum LightMapFilter {
    /// One bilinear tap (2 × 2 texels): each texel's footprint average, joined by straight
    /// lines, so a shadow edge crossing the texels at an angle shows their steps.
    Bilinear,
    /// The cubic B-spline (4 × 4 texels, in four bilinear taps): its weights are all
    /// positive, so coverage stays premultiplied, and its reconstruction is smooth across
    /// texels, so those steps do not show. Charts must sit 4 texels apart (the atlas's are,
    /// from a 512² light map up): its taps reach 2 texels.
    #[default]
    Bicubic,
}

impl LightMapFilter {
    /// Every filter, as a scene file names it.
    pub const NAMES: [(&'static str, LightMapFilter); 2] =
        [("bicubic", LightMapFilter::Bicubic), ("bilinear", LightMapFilter::Bilinear)];

    /// The name a scene file uses.
    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|(_, f)| *f == self).map_or("bicubic", |(n, _)| n)
    }
}

/// Taps of the screen-space kernel's default (each of its two 1-D passes), odd: the centre
/// and as many on either side.
pub const DEFAULT_SCREEN_TAPS: u32 = 25;

/// The `[quality]` table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// Light-map side, texels.
    pub light_map: u32,
    /// Shadow-map side, texels.
    pub shadow_map: u32,
    /// Poisson taps per blur pass (including the centre).
    pub blur_taps: u32,
    /// Blur passes.
    pub blur_passes: u32,
    /// Dilation rule.
    pub dilate: DilateMode,
    /// Kernel shape.
    pub kernel: KernelKind,
    /// PCF radius, shadow-map texels.
    pub pcf_radius: f32,
    /// Normal offset of the shadow lookup against acne, in shadow-map texels (without
    /// `receiver_plane` it grows to 3 × toward grazing light). Larger values detach shadows
    /// from their casters.
    pub shadow_normal_offset: f32,
    /// The share of each light-map texel's footprint on the surface whose visibility the
    /// texel holds, averaged over the PCF grid (1: the whole texel; 0: its centre, point
    /// sampled). Without it shadows along edges step in light-map texels.
    pub shadow_footprint: f32,
    /// Compare each shadow-map texel against the receiver's tangent plane at its centre
    /// (receiver-plane depth bias), so that a small normal offset holds without acne; off,
    /// the normal offset grows toward grazing light instead.
    pub receiver_plane: bool,
    /// How the final pass reads the blurred light map between its texels.
    pub light_map_filter: LightMapFilter,
    /// PCF taps: an n × n grid of bilinear compares over ± the radius (1..=8; 3 = 9 taps).
    pub pcf_grid: u32,
    /// Early-Z culling of the blur.
    pub culling: bool,
    /// Culling margin, a factor on what the blur reaches (`renderer::cull_reach`): with P
    /// passes of radius ρ (the disc radius, or the profile kernel's farthest tap, over √P),
    /// the early-Z tests are widened so that texels up to (P + ½)ρ outside the visible set
    /// are lit and those up to (P − ½)ρ blurred, times this (0: none). At 1, the default,
    /// every texel a visible texel's blur reads is lit and blurred as far as it is read.
    pub cull_margin: f32,
    /// Seed of the Poisson tap table.
    pub seed: u64,
    /// RGBA32F light maps instead of RGBA16F (twice the memory and bandwidth).
    pub fp32_light_map: bool,
    /// Where the diffusion runs: texture space (the paper) or screen space (the peer).
    pub diffusion: Diffusion,
    /// Taps of each 1-D pass of the screen-space diffusion (odd, 3..=63).
    pub screen_taps: u32,
    /// Screen-space diffusion: weight each tap by the profile at its 3-D distance (its
    /// depth off the centre's plane included), so light does not cross silhouettes; off, by
    /// its screen offset alone (cheaper).
    pub screen_follow_surface: bool,
}

/// The names [`Quality::preset`] takes.
pub const PRESETS: [&str; 3] = ["fast", "default", "high"];

impl Quality {
    /// Applies a named preset: `fast`, `default` or `high`, picked from the front of the
    /// image error against the ground truth (`dermis sweep --truth`, bench/RESULTS.md): the
    /// profile-matched kernel, one pass, 8 / 16 / 32 taps, light map 256 / 768 / 1024,
    /// shadow map 2048 / 2048 / 4096, and the light map read bilinearly / through the cubic
    /// B-spline / bilinearly. The truth showed the shadow map and the light map's size, not
    /// the blur, to hold most of the image's error. At 768² a light-map texel still spans
    /// more than an image pixel of the default view, so `default` reads it through the
    /// B-spline, whose smooth reconstruction hides the texels' steps along shadow edges (at
    /// 0.2 points of error, bilinear being sharper); `fast`'s charts sit too close for its
    /// taps, and `high`'s texels are small enough not to step.
    pub fn preset(mut self, name: &str) -> Option<Quality> {
        use LightMapFilter::{Bicubic, Bilinear};
        let (light_map, taps, shadow_map, light_map_filter) = match name {
            "fast" => (256, 8, 2048, Bilinear),
            "default" => (768, 16, 2048, Bicubic),
            "high" => (1024, 32, 4096, Bilinear),
            _ => return None,
        };
        self.light_map = light_map;
        self.shadow_map = shadow_map;
        self.light_map_filter = light_map_filter;
        self.blur_taps = taps;
        self.blur_passes = 1;
        self.kernel = KernelKind::Profile;
        Some(self)
    }

    /// The seed's blur: a uniform Poisson disc of 16 taps in two passes over a 1024² light
    /// map (the paper's setting, and the default scene's). [`Scene::with_mesh`](crate::Scene::with_mesh) uses it.
    pub fn seed_blur() -> Quality {
        Quality { light_map: 1024, blur_taps: 16, blur_passes: 2, kernel: KernelKind::Uniform, ..Quality::default() }
    }
}

impl Default for Quality {
    /// What a scene's `[quality]` leaves out reads as: the `default` preset (light map 768
    /// read through the B-spline, the profile-matched kernel, 16 taps, one pass) and, for the keys the preset leaves
    /// alone, the default scene's settings.
    fn default() -> Self {
        let base = Quality {
            light_map: 1024,
            shadow_map: 1024,
            blur_taps: 16,
            blur_passes: 2,
            dilate: DilateMode::Coverage,
            kernel: KernelKind::Uniform,
            pcf_radius: 1.5,
            // The receiver plane holds against acne with a quarter texel along the normal
            // (the truth's shadow rows, bench/RESULTS.md), so shadows stay on their casters;
            // each texel holds the visibility of its whole footprint.
            shadow_normal_offset: 0.25,
            shadow_footprint: 1.0,
            receiver_plane: true,
            light_map_filter: LightMapFilter::Bicubic,
            pcf_grid: 3,
            culling: false,
            cull_margin: 1.0,
            seed: 1,
            fp32_light_map: false,
            diffusion: Diffusion::Texture,
            screen_taps: DEFAULT_SCREEN_TAPS,
            screen_follow_surface: true,
        };
        base.preset("default").unwrap_or(base)
    }
}
