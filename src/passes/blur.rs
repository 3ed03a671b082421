//! Step 3 of the paper: the subsurface blur. A growable Poisson-disc filter whose radius
//! per texel is the kernel-size map times the maximum radius (mm), converted to texels
//! through the UV stretch; dilation at seams through alpha; ping-pong passes.
//!
//! Early-Z culling: with culling on, each pass draws a full-screen triangle at
//! `CULL_TEST_Z` against the texture-space depth written by the lighting pass
//! (compare GREATER, writes off, `layout(early_fragment_tests)`, no `discard`), so culled
//! texels never run the shader. The depth image stays in `DEPTH_READ_ONLY_OPTIMAL` for
//! every pass.

use ash::vk;

use super::{Samplers, DEPTH_FORMAT, LIGHT_MAP_FORMAT};
use crate::error::Result;
use crate::gpu::{
    Access, Bind, BindingKind, Blend, Buffer, Cmd, Context, Image, Load, Pipeline, PipelineCache, PipelineDesc,
    VertexInput,
};
use crate::scene::DilateMode;
use crate::shaders;

pub use crate::shader_interface::BlurPush;

/// Settings of one blur (all its passes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlurSettings {
    /// Number of ping-pong passes (0: no blur).
    pub passes: u32,
    /// Dilation rule.
    pub dilate: DilateMode,
    /// Early-Z culling.
    pub culling: bool,
    /// Push constants (per pass).
    pub push: BlurPush,
}

/// The images a blur reads and writes.
pub struct BlurTargets<'a> {
    /// Ping-pong A: holds the unblurred light map on entry.
    pub light_a: &'a Image,
    /// Ping-pong B: a copy of it when the blur is culled (the lighting pass copies it; an
    /// unculled pass overwrites every texel).
    pub light_b: &'a Image,
    /// UV stretch (sampled).
    pub stretch: &'a Image,
    /// The kernel-size map (sampled).
    pub kernel_size_map: &'a Image,
    /// The depth that skips texels (tested read-only; `None`: every texel runs): the
    /// blur's culling depth, or the mesh's coverage depth, which skips the gutter alone
    /// (`renderer::TextureSkip`, decided by the plan).
    pub skip: Option<&'a Image>,
    /// The tap table (uniform buffer).
    pub taps: &'a Buffer,
}

/// The blur pass and its pipeline variants (dilation mode × culled), built on first use.
pub struct BlurPass {
    ctx: Context,
    pipelines: PipelineCache<(u32, bool, vk::Format)>,
}

impl BlurPass {
    /// Creates the pass; pipelines are built lazily per variant and cached.
    pub fn new(ctx: &Context) -> Result<Self> {
        let p = BlurPass { ctx: ctx.clone(), pipelines: PipelineCache::default() };
        p.pipeline(DilateMode::Coverage, false, LIGHT_MAP_FORMAT)?;
        Ok(p)
    }

    /// The blur for a dilation rule; `tested`: early-Z tested against a depth (the culling
    /// depth or the coverage), so that the texels it fails are skipped.
    fn pipeline(&self, dilate: DilateMode, tested: bool, format: vk::Format) -> Result<std::sync::Arc<Pipeline>> {
        let key = (dilate.shader_value(), tested, format);
        self.pipelines.get(key, || {
            let name = format!("dermis.blur.dilate{}{}.{:?}", key.0, if tested { ".tested" } else { "" }, format);
            let p = std::sync::Arc::new(Pipeline::new(
                &self.ctx,
                &PipelineDesc {
                    name: &name,
                    vertex: shaders::FULLSCREEN_VERT,
                    fragment: Some(shaders::BLUR_FRAG),
                    vertex_input: VertexInput::None,
                    color_formats: &[format],
                    color_write_masks: &[],
                    blend: Blend::None,
                    // Passes where the skip depth's z is below CULL_TEST_Z.
                    depth: tested.then_some(super::early_z_skip(DEPTH_FORMAT)),
                    cull: vk::CullModeFlags::NONE,
                    bindings: &[
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::Uniform,
                    ],
                    push_constant_size: std::mem::size_of::<BlurPush>() as u32,
                    specialization: &[(0, key.0)],
                },
            )?);
            Ok(p)
        })
    }

    /// Records `settings.passes` passes. Returns which target holds the result
    /// (`false`: A, `true`: B); both end in [`Access::FragmentSampled`].
    /// `on_pass` is called after each pass (for timestamps).
    pub fn record(
        &self,
        cmd: &Cmd<'_>,
        t: &BlurTargets<'_>,
        samplers: &Samplers,
        s: &BlurSettings,
        mut on_pass: impl FnMut(u32),
    ) -> Result<bool> {
        let maps = [t.light_a, t.light_b];
        cmd.transition(&[(t.stretch, Access::FragmentSampled), (t.kernel_size_map, Access::FragmentSampled)]);
        let tested = t.skip;
        let pipeline = self.pipeline(s.dilate, tested.is_some(), t.light_a.format)?;
        if let Some(d) = tested {
            cmd.transition(&[(d, Access::DepthTestReadOnly)]);
        }
        for pass in 0..s.passes {
            let (src, dst) = ((pass % 2) as usize, ((pass + 1) % 2) as usize);
            cmd.begin_label(&format!("blur pass {pass}"));
            // Never discarded: culled texels must keep what they hold.
            cmd.transition(&[(maps[src], Access::FragmentSampled), (maps[dst], Access::ColorAttachment)]);
            let depth = tested.map(|d| (d, Load::Load, false));
            cmd.begin_rendering(&[(maps[dst], Load::Load)], depth);
            cmd.bind_pipeline(&pipeline);
            cmd.push_bindings(
                &pipeline,
                &[
                    Bind::Sampled(maps[src], &samplers.linear),
                    Bind::Sampled(t.kernel_size_map, &samplers.linear),
                    Bind::Sampled(t.stretch, &samplers.nearest),
                    Bind::Uniform(t.taps),
                ],
            );
            cmd.push_constants(&pipeline, bytemuck::bytes_of(&s.push));
            cmd.draw(3);
            cmd.end_rendering();
            cmd.end_label();
            on_pass(pass);
        }
        cmd.transition(&[(maps[0], Access::FragmentSampled), (maps[1], Access::FragmentSampled)]);
        Ok(s.passes % 2 == 1)
    }
}
