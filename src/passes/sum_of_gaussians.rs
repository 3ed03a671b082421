//! The peer technique, in the same harness: d'Eon & Luebke's texture-space sum of
//! Gaussians (GPU Gems 3, ch. 14) with separable passes. The light map is blurred by each of
//! the profile's six Gaussians in turn, each step adding only the variance the previous one
//! lacks, with a horizontal and a vertical pass (the variance it adds on the texel grid, bilinear
//! spread included, is measured: glsl/gauss.frag); each result, and the coverage it gathered,
//! is added into a numerator and a denominator with its per-channel weight, and one resolve
//! divides them: the whole profile is normalised by the coverage it gathered, as in the
//! reference and the Poisson path. 6 × 3 = 18 passes and the resolve, no early-Z culling.

use ash::vk;

use super::Samplers;
use crate::error::Result;
use crate::gpu::{
    Access, Bind, BindingKind, Blend, Cmd, Context, Image, Load, Pipeline, PipelineCache, PipelineDesc, VertexInput,
};
use crate::kernel::profile::DEON_GAUSSIANS;
use crate::shaders;

use crate::shader_interface::{GaussPush, WeightPush};

/// The images the peer reads and writes.
pub struct SogTargets<'a> {
    /// The unblurred light map ([`Access::FragmentSampled`]); kept.
    pub light: &'a Image,
    /// The current Gaussian's result.
    pub g: &'a Image,
    /// The weighted sum of the Gaussians (premultiplied by coverage), per channel.
    pub num: &'a Image,
    /// The weighted sum of the Gaussians' coverage, per channel.
    pub den: &'a Image,
    /// The output: scratch for the horizontal passes until the last pass writes the result;
    /// ends in [`Access::FragmentSampled`].
    pub out: &'a Image,
    /// UV stretch ([`Access::FragmentSampled`]).
    pub stretch: &'a Image,
    /// Kernel-size map ([`Access::FragmentSampled`]).
    pub kernel_size_map: &'a Image,
}

/// The peer's three pipelines: the 1-D Gaussian, the accumulation, the resolve.
struct Pipelines {
    gauss: Pipeline,
    accumulate: Pipeline,
    resolve: Pipeline,
}

/// A full-screen pipeline of the peer.
fn desc<'a>(
    name: &'a str,
    fragment: &'a [u8],
    color_formats: &'a [vk::Format],
    blend: Blend,
    bindings: &'a [BindingKind],
    push_constant_size: u32,
) -> PipelineDesc<'a> {
    PipelineDesc {
        name,
        vertex: shaders::FULLSCREEN_VERT,
        fragment: Some(fragment),
        vertex_input: VertexInput::None,
        color_formats,
        color_write_masks: &[],
        blend,
        depth: None,
        cull: vk::CullModeFlags::NONE,
        bindings,
        push_constant_size,
        specialization: &[],
    }
}

/// The sum-of-Gaussians pass; its pipelines are built per light-map format on first use.
pub struct SumOfGaussiansPass {
    ctx: Context,
    pipelines: PipelineCache<vk::Format, Pipelines>,
}

impl SumOfGaussiansPass {
    /// Creates the pass.
    pub fn new(ctx: &Context) -> Result<Self> {
        Ok(SumOfGaussiansPass { ctx: ctx.clone(), pipelines: Default::default() })
    }

    fn pipelines(&self, format: vk::Format) -> Result<std::sync::Arc<Pipelines>> {
        self.pipelines.get(format, || {
            const ONE: &[BindingKind] = &[BindingKind::SampledImage];
            const THREE: &[BindingKind] =
                &[BindingKind::SampledImage, BindingKind::SampledImage, BindingKind::SampledImage];
            let (one, two) = ([format], [format, format]);
            let gauss_push = std::mem::size_of::<GaussPush>() as u32;
            let ctx = &self.ctx;
            Ok(std::sync::Arc::new(Pipelines {
                gauss: Pipeline::new(
                    ctx,
                    &desc("dermis.sog.gauss", shaders::GAUSS_FRAG, &one, Blend::None, THREE, gauss_push),
                )?,
                // num and den: RGB added.
                accumulate: Pipeline::new(
                    ctx,
                    &desc(
                        "dermis.sog.accumulate",
                        shaders::GAUSS_ACCUMULATE_FRAG,
                        &two,
                        Blend::AdditiveRgb,
                        ONE,
                        std::mem::size_of::<WeightPush>() as u32,
                    ),
                )?,
                resolve: Pipeline::new(
                    ctx,
                    &desc("dermis.sog.resolve", shaders::GAUSS_RESOLVE_FRAG, &one, Blend::None, THREE, 0),
                )?,
            }))
        })
    }

    /// Records the 18 passes and the resolve. `taps` per 1-D pass (odd; 3σ each side).
    pub fn record(
        &self,
        cmd: &Cmd<'_>,
        t: &SogTargets<'_>,
        samplers: &Samplers,
        taps: u32,
        mm_per_unit: f32,
    ) -> Result<()> {
        let pipes = self.pipelines(t.out.format)?;
        let (gauss, accumulate, resolve) = (&pipes.gauss, &pipes.accumulate, &pipes.resolve);
        cmd.begin_label("sum_of_gaussians");
        let size = t.light.extent.width;
        let base = GaussPush {
            dir: [1.0, 0.0],
            inv_size: [1.0 / size as f32; 2],
            variance_from: 0.0,
            mm_per_unit,
            taps: (taps.max(1) | 1) as i32,
            max_radius_texels: size as f32 * 0.125,
            variance_to: 0.0,
        };
        cmd.transition(&[
            (t.light, Access::FragmentSampled),
            (t.kernel_size_map, Access::FragmentSampled),
            (t.stretch, Access::FragmentSampled),
        ]);
        cmd.discard(&[
            (t.num, Access::ColorAttachment),
            (t.den, Access::ColorAttachment),
            (t.out, Access::ColorAttachment),
        ]);
        cmd.begin_rendering(&[(t.num, Load::Clear([0.0; 4])), (t.den, Load::Clear([0.0; 4]))], None);
        cmd.end_rendering();
        let mut prev_v = 0.0f64;
        let mut src = t.light;
        for (i, (v, w)) in DEON_GAUSSIANS.iter().enumerate() {
            let step = GaussPush { variance_from: prev_v as f32, variance_to: *v as f32, ..base };
            prev_v = *v;
            // Horizontal: src -> out (scratch).
            if i > 0 {
                cmd.transition(&[(t.out, Access::ColorAttachment)]);
            }
            cmd.begin_rendering(&[(t.out, Load::Load)], None);
            cmd.bind_pipeline(gauss);
            cmd.push_bindings(
                gauss,
                &[
                    Bind::Sampled(src, &samplers.linear),
                    Bind::Sampled(t.kernel_size_map, &samplers.linear),
                    Bind::Sampled(t.stretch, &samplers.nearest),
                ],
            );
            cmd.push_constants(gauss, bytemuck::bytes_of(&step));
            cmd.draw(3);
            cmd.end_rendering();
            // Vertical: out -> g.
            cmd.transition(&[(t.out, Access::FragmentSampled)]);
            if i == 0 {
                cmd.discard(&[(t.g, Access::ColorAttachment)]);
            } else {
                cmd.transition(&[(t.g, Access::ColorAttachment)]);
            }
            cmd.begin_rendering(&[(t.g, Load::Load)], None);
            cmd.push_bindings(
                gauss,
                &[
                    Bind::Sampled(t.out, &samplers.linear),
                    Bind::Sampled(t.kernel_size_map, &samplers.linear),
                    Bind::Sampled(t.stretch, &samplers.nearest),
                ],
            );
            cmd.push_constants(gauss, bytemuck::bytes_of(&GaussPush { dir: [0.0, 1.0], ..step }));
            cmd.draw(3);
            cmd.end_rendering();
            // Accumulate weight_i x g into num and den (blending again: write after write).
            cmd.transition(&[
                (t.g, Access::FragmentSampled),
                (t.num, Access::ColorAttachment),
                (t.den, Access::ColorAttachment),
            ]);
            cmd.begin_rendering(&[(t.num, Load::Load), (t.den, Load::Load)], None);
            cmd.bind_pipeline(accumulate);
            cmd.push_bindings(accumulate, &[Bind::Sampled(t.g, &samplers.nearest)]);
            let wv = WeightPush { weight: [w[0] as f32, w[1] as f32, w[2] as f32, 0.0] };
            cmd.push_constants(accumulate, bytemuck::bytes_of(&wv));
            cmd.draw(3);
            cmd.end_rendering();
            src = t.g;
        }
        // Resolve: num / den x the light map's coverage -> out.
        cmd.transition(&[
            (t.num, Access::FragmentSampled),
            (t.den, Access::FragmentSampled),
            (t.out, Access::ColorAttachment),
        ]);
        cmd.begin_rendering(&[(t.out, Load::Load)], None);
        cmd.bind_pipeline(resolve);
        cmd.push_bindings(
            resolve,
            &[
                Bind::Sampled(t.num, &samplers.nearest),
                Bind::Sampled(t.den, &samplers.nearest),
                Bind::Sampled(t.light, &samplers.nearest),
            ],
        );
        cmd.draw(3);
        cmd.end_rendering();
        cmd.transition(&[(t.out, Access::FragmentSampled)]);
        cmd.end_label();
        Ok(())
    }
}
