//! A display pass, not a stage of the paper: one intermediate map drawn full-screen (the
//! viewer's map view, and any engine's debug view). The map is letterboxed to a square in
//! the middle of the target and coloured by what it holds.

use super::{FullscreenPipelines, Samplers};
use crate::error::Result;
use crate::gpu::{Attachment, Bind, BindingKind, Blend, Cmd, Context, Image, Load};
use crate::shaders;

/// How the map's texels become colours (`mode` in `glsl/inspect.frag`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Colouring {
    /// Irradiance with coverage in alpha: divided by coverage and `white`, sRGB-encoded.
    LightMap {
        /// Irradiance shown as white.
        white: f32,
    },
    /// Depth: near dark, far white.
    Depth,
    /// Translucent absorbance: what passes (1 − absorbance).
    Absorbance,
    /// A scalar in the red channel, as grey.
    Scalar,
    /// The texture-space culling depth: where the blur runs and where it is culled.
    EarlyZMask,
}

use crate::shader_interface::InspectPush as Push;

/// The map-view pass. Pipelines are keyed by the target's format.
pub struct InspectPass {
    pipelines: FullscreenPipelines,
}

impl InspectPass {
    /// Creates the pass; a pipeline per target format is built on first use.
    pub fn new(ctx: &Context) -> Self {
        let size = std::mem::size_of::<Push>() as u32;
        let bindings = &[BindingKind::SampledImage];
        InspectPass {
            pipelines: FullscreenPipelines::new(
                ctx,
                "dermis.inspect",
                shaders::INSPECT_FRAG,
                Blend::None,
                bindings,
                size,
            ),
        }
    }

    /// Draws `map` (in `SHADER_READ_ONLY_OPTIMAL`) over the whole of `target` (in
    /// `COLOR_ATTACHMENT_OPTIMAL`).
    pub fn record(
        &self,
        cmd: &Cmd<'_>,
        target: Attachment<'_>,
        map: &Image,
        colouring: Colouring,
        samplers: &Samplers,
    ) -> Result<()> {
        let p = self.pipelines.get(target.format())?;
        let extent = target.extent();
        let (mode, white) = match colouring {
            Colouring::LightMap { white } => (0, white.max(1e-6)),
            Colouring::Depth => (1, 1.0),
            Colouring::Absorbance => (2, 1.0),
            Colouring::Scalar => (3, 1.0),
            Colouring::EarlyZMask => (4, 1.0),
        };
        let size = extent.width.min(extent.height) as f32;
        let x = (extent.width as f32 - size) * 0.5;
        let y = (extent.height as f32 - size) * 0.5;
        let push = Push { rect: [x, y, size, white], mode };
        cmd.begin_label("inspect");
        cmd.begin_rendering_views(extent, &[(target, Load::Load)], None);
        cmd.bind_pipeline(&p);
        // Nearest: one screen pixel shows one texel's own value (the early-Z mask is per texel).
        cmd.push_bindings(&p, &[Bind::Sampled(map, &samplers.nearest)]);
        cmd.push_constants(&p, bytemuck::bytes_of(&push));
        cmd.draw(3);
        cmd.end_rendering();
        cmd.end_label();
        Ok(())
    }
}
