//! Step 4 of the paper: the final pass from the camera. Albedo × blurred light, bump-mapped
//! specular with a per-pixel exponent dimmed by the blurred light's luminance, and the rim
//! light when backlit; then exposure, tone map and sRGB encoding.

use std::sync::Arc;

use ash::vk;

use super::{GpuMesh, Samplers, COLOR_FORMAT, DEPTH_FORMAT};
use crate::error::Result;
use crate::gpu::{
    Access, Attachment, Bind, BindingKind, Blend, Buffer, Cmd, Context, DepthState, Image, Load, Pipeline,
    PipelineCache, PipelineDesc, VertexInput,
};
use crate::shaders;

/// Shader variant of the final pass (specialization constants).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FinalVariant {
    /// Specular term on.
    pub specular: bool,
    /// Rim light on.
    pub rim: bool,
    /// Write only the specular term.
    pub specular_only: bool,
}

/// The material maps as bound by the final pass.
pub struct MaterialImages<'a> {
    /// sRGB albedo.
    pub albedo: &'a Image,
    /// Tangent normal map.
    pub normal: &'a Image,
    /// Specular intensity.
    pub specular: &'a Image,
    /// Exponent map.
    pub exponent: &'a Image,
    /// Geometry map (green: the openness that attenuates the rim light in creases).
    pub geometry: &'a Image,
}

/// The final pass.
pub struct FinalPass {
    ctx: Context,
    pipelines: PipelineCache<(FinalVariant, vk::Format, vk::Format)>,
}

impl FinalPass {
    /// Creates the pass; variants are built on first use and cached.
    pub fn new(ctx: &Context) -> Result<Self> {
        let p = FinalPass { ctx: ctx.clone(), pipelines: PipelineCache::default() };
        p.pipeline(FinalVariant { specular: true, rim: true, specular_only: false }, COLOR_FORMAT, DEPTH_FORMAT)?;
        Ok(p)
    }

    fn pipeline(&self, v: FinalVariant, color: vk::Format, depth: vk::Format) -> Result<Arc<Pipeline>> {
        self.pipelines.get((v, color, depth), || {
            let name = format!("dermis.final.s{}r{}o{}", v.specular as u8, v.rim as u8, v.specular_only as u8);
            let p = Arc::new(Pipeline::new(
                &self.ctx,
                &PipelineDesc {
                    name: &name,
                    vertex: shaders::FINAL_VERT,
                    fragment: Some(shaders::FINAL_FRAG),
                    vertex_input: VertexInput::Mesh(&[0, 1, 2, 3, 6]),
                    color_formats: &[color],
                    color_write_masks: &[],
                    blend: Blend::None,
                    depth: Some(DepthState {
                        format: depth,
                        test: true,
                        write: true,
                        compare: vk::CompareOp::LESS,
                        dynamic_bias: false,
                    }),
                    cull: vk::CullModeFlags::NONE,
                    bindings: &[
                        BindingKind::Uniform,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                    ],
                    push_constant_size: 0,
                    specialization: &[(0, v.specular as u32), (1, v.rim as u32), (2, v.specular_only as u32)],
                },
            )?);
            Ok(p)
        })
    }

    /// Records the pass into colour and depth attachments already in attachment layouts
    /// (`COLOR_ATTACHMENT_OPTIMAL`, `DEPTH_ATTACHMENT_OPTIMAL`), of one size. `clear` clears
    /// them first; `draw` false records only that.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        cmd: &Cmd<'_>,
        color: Attachment<'_>,
        depth: Attachment<'_>,
        clear: Option<[f32; 4]>,
        light_map: &Image,
        material: &MaterialImages<'_>,
        samplers: &Samplers,
        mesh: &GpuMesh,
        frame: &Buffer,
        variant: FinalVariant,
        draw: bool,
    ) -> Result<()> {
        let pipeline = self.pipeline(variant, color.format(), depth.format())?;
        let extent = color.extent();
        cmd.transition(&[
            (light_map, Access::FragmentSampled),
            (material.albedo, Access::FragmentSampled),
            (material.normal, Access::FragmentSampled),
            (material.specular, Access::FragmentSampled),
            (material.exponent, Access::FragmentSampled),
            (material.geometry, Access::FragmentSampled),
        ]);
        cmd.begin_label("final");
        let (cl, dl) = match clear {
            Some(c) => (Load::Clear(c), Load::ClearDepth(1.0)),
            None => (Load::Load, Load::Load),
        };
        cmd.begin_rendering_views(extent, &[(color, cl)], Some((depth, dl, true)));
        if !draw {
            cmd.end_rendering();
            cmd.end_label();
            return Ok(());
        }
        cmd.bind_pipeline(&pipeline);
        cmd.push_bindings(
            &pipeline,
            &[
                Bind::Uniform(frame),
                Bind::Sampled(light_map, &samplers.linear),
                Bind::Sampled(material.albedo, &samplers.material),
                Bind::Sampled(material.normal, &samplers.material),
                Bind::Sampled(material.specular, &samplers.material),
                Bind::Sampled(material.exponent, &samplers.material),
                Bind::Sampled(material.geometry, &samplers.material),
            ],
        );
        cmd.bind_mesh(&mesh.vertices, &mesh.indices);
        cmd.draw_indexed(mesh.index_count);
        cmd.end_rendering();
        cmd.end_label();
        Ok(())
    }
}
