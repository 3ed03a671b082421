//! Step 1 of the paper: the key light's shadow map, depth only, with a projection fitted
//! to the mesh's bounding sphere and slope-scaled depth bias.

use ash::vk;

use super::{GpuMesh, DEPTH_FORMAT};
use crate::error::Result;
use crate::gpu::{
    Access, Bind, BindingKind, Blend, Buffer, Cmd, Context, DepthState, Image, Load, Pipeline, PipelineDesc,
    Transition, VertexInput,
};
use crate::shaders;

/// Depth bias of the shadow pass: (constant, slope) factors for a given PCF radius. The
/// lookup compares depths up to (PCF radius + 1) texels away (bilinear compare taps), so
/// the slope factor must cover that many texels of the receiver's own slope.
pub fn depth_bias(pcf_radius: f32) -> (f32, f32) {
    (1.0, 1.5 + pcf_radius.max(0.0) * 1.25)
}

/// The shadow map pass.
pub struct ShadowPass {
    pipeline: Pipeline,
}

impl ShadowPass {
    /// Builds the pipeline.
    pub fn new(ctx: &Context) -> Result<Self> {
        let pipeline = Pipeline::new(
            ctx,
            &PipelineDesc {
                name: "dermis.shadow",
                vertex: shaders::SHADOW_VERT,
                fragment: None,
                vertex_input: VertexInput::Mesh(&[0]),
                color_formats: &[],
                color_write_masks: &[],
                blend: Blend::None,
                depth: Some(DepthState {
                    format: DEPTH_FORMAT,
                    test: true,
                    write: true,
                    compare: vk::CompareOp::LESS,
                    dynamic_bias: true,
                }),
                cull: vk::CullModeFlags::NONE,
                bindings: &[BindingKind::Uniform],
                push_constant_size: 0,
                specialization: &[],
            },
        )?;
        Ok(ShadowPass { pipeline })
    }

    /// Records the pass; `shadow_map` ends in [`Access::FragmentSampled`].
    pub fn record(
        &self,
        cmd: &Cmd<'_>,
        shadow_map: &Image,
        mesh: &GpuMesh,
        frame: &Buffer,
        draw: bool,
        pcf_radius: f32,
    ) {
        cmd.begin_label("shadow");
        cmd.barriers(&[Transition { image: shadow_map, from: Access::Discard, to: Access::DepthAttachment }]);
        cmd.begin_rendering(&[], Some((shadow_map, Load::ClearDepth(1.0), true)));
        if draw {
            cmd.bind_pipeline(&self.pipeline);
            cmd.push_bindings(&self.pipeline, &[Bind::Uniform(frame)]);
            let (constant, slope) = depth_bias(pcf_radius);
            cmd.set_depth_bias(constant, slope);
            cmd.bind_mesh(&mesh.vertices, &mesh.indices);
            cmd.draw_indexed(mesh.index_count);
        }
        cmd.end_rendering();
        cmd.barriers(&[Transition { image: shadow_map, from: Access::DepthAttachment, to: Access::FragmentSampled }]);
        cmd.end_label();
    }
}
