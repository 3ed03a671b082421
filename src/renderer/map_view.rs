//! The map view: any intermediate map full-screen in the host's image (viewers, debug views).

use super::host::HostTarget;
use super::Renderer;
use crate::error::Result;
use crate::gpu::{Access, Attachment, Cmd, Image};
use crate::passes::inspect::Colouring;
use crate::scene::Scene;

/// An intermediate map for [`Renderer::record_map_view`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapView {
    /// The texture-space light map before the blur.
    LightMap,
    /// The light map the final pass reads.
    Blurred,
    /// The key light's shadow map.
    ShadowMap,
    /// The translucent shadow buffer (what the casters let through).
    TranslucentShadow,
    /// The material's kernel-size map.
    KernelSizeMap,
    /// Where the blur runs (green) and where early-Z culls it (red).
    EarlyZMask,
}

impl MapView {
    /// Every map, in the viewer's cycling order.
    pub const ALL: [MapView; 6] = [
        MapView::LightMap,
        MapView::Blurred,
        MapView::ShadowMap,
        MapView::TranslucentShadow,
        MapView::KernelSizeMap,
        MapView::EarlyZMask,
    ];

    /// Its name, in the paper's terms.
    pub fn name(self) -> &'static str {
        match self {
            MapView::LightMap => "light map",
            MapView::Blurred => "blurred light map",
            MapView::ShadowMap => "shadow map",
            MapView::TranslucentShadow => "translucent_shadow",
            MapView::KernelSizeMap => "kernel_size_map",
            MapView::EarlyZMask => "early-Z mask",
        }
    }
}

impl Renderer {
    /// Records, after a frame recorded with [`Renderer::record`] in the same command buffer,
    /// a full-screen view of one of its intermediate maps into the host's colour image (its
    /// depth image is not touched). Returns a caption saying what the image shows.
    pub fn record_map_view(&self, cmd: &Cmd<'_>, map: MapView, scene: &Scene, target: &HostTarget) -> Result<String> {
        let t = &self.targets;
        let white = light_map_white(scene);
        let (img, colouring, caption): (&Image, _, String) = match map {
            MapView::LightMap => {
                // The ping-pong blur writes light map A again from its second pass on.
                let caption = match self.light_a_blur {
                    0 => "light map (no blur ran)".to_string(),
                    1 => "light map, before the blur".to_string(),
                    n => format!("light map: overwritten by the {n}-pass ping-pong blur (one pass keeps it)"),
                };
                (&t.light_a, Colouring::LightMap { white }, caption)
            }
            MapView::Blurred => (self.blurred_image(self.result), Colouring::LightMap { white }, map.name().into()),
            MapView::ShadowMap => (&t.shadow, Colouring::Depth, map.name().into()),
            MapView::TranslucentShadow => (&t.translucent_shadow, Colouring::Absorbance, map.name().into()),
            MapView::KernelSizeMap => (&self.material.kernel_size_map, Colouring::Scalar, map.name().into()),
            MapView::EarlyZMask => (
                &t.cull_depth,
                Colouring::EarlyZMask,
                if scene.quality.culling {
                    "early-Z mask: green the blur runs, red culled".into()
                } else {
                    "early-Z mask: what culling would skip (off: the blur runs everywhere)".into()
                },
            ),
        };
        let (color_before, color_after) = target.color_states();
        cmd.host_image_barrier(target.color(), color_before, Access::ColorAttachment);
        // Whatever the map's last use (the culling depth was last tested by the blur), the
        // view samples it; the next pass that needs it otherwise says so.
        cmd.transition(&[(img, Access::FragmentSampled)]);
        self.inspect.record(cmd, Attachment::Host(target.color()), img, colouring, &self.samplers)?;
        cmd.host_image_barrier(target.color(), Access::ColorAttachment, color_after);
        Ok(caption)
    }
}

/// The irradiance shown as white when a light map is displayed (`--dump`, the map view):
/// every light's brightest channel, summed.
pub(super) fn light_map_white(scene: &Scene) -> f32 {
    scene.lights.iter().map(|l| l.radiance.max_element()).sum::<f32>().max(1e-6)
}
