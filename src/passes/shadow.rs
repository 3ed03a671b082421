//! Step 1 of the paper: the key light's shadow map, with a projection fitted to the mesh's
//! bounding sphere and slope-scaled depth bias; and the `translucent_shadow` buffer.
//!
//! Translucent shadows, as the slides give them: opaque shadow geometry writes its depth
//! into the shadow buffer's alpha channel (besides the depth attachment that PCF reads);
//! translucent shadow geometry then adds its RGB into the RGB channels with the depth test
//! on and depth writes off. dermis adds absorbance, opacity × (1 − colour), so that the
//! lighting pass multiplies the unshadowed light by (1 − summed absorbance).

use ash::vk;

use super::{GpuMesh, DEPTH_FORMAT, LIGHT_MAP_FORMAT};
use crate::error::Result;
use crate::gpu::{
    Access, Bind, BindingKind, Blend, Buffer, Cmd, Context, DepthState, Image, Load, Pipeline, PipelineDesc,
};
use crate::shader_interface::AbsorbancePush;
use crate::shaders;

/// Format of the translucent shadow buffer (RGB absorbance, A opaque depth).
pub const TRANSLUCENT_SHADOW_FORMAT: vk::Format = LIGHT_MAP_FORMAT;

/// Clear value of the translucent shadow buffer: nothing absorbed, depth 1 (far).
pub const TRANSLUCENT_CLEAR: [f32; 4] = [0.0, 0.0, 0.0, 1.0];

/// Depth bias of the shadow pass: (constant, slope) factors for a given PCF radius. The
/// lookup compares depths up to (PCF radius + 1) texels away (bilinear compare taps), so
/// the slope factor must cover that many texels of the receiver's own slope.
pub fn depth_bias(pcf_radius: f32) -> (f32, f32) {
    (1.0, 1.5 + pcf_radius.max(0.0) * 1.25)
}

/// A translucent caster on the GPU.
pub struct TranslucentCaster {
    /// Its mesh.
    pub mesh: GpuMesh,
    /// Opacity × (1 − colour), per channel.
    pub absorbance: [f32; 3],
}

/// The shadow pass.
pub struct ShadowPass {
    depth_only: Pipeline,
    opaque: Pipeline,
    translucent: Pipeline,
}

impl ShadowPass {
    /// Builds the pipelines.
    pub fn new(ctx: &Context) -> Result<Self> {
        let depth =
            |write: bool, compare| DepthState { format: DEPTH_FORMAT, test: true, write, compare, dynamic_bias: write };
        let base = |name, fragment, color: bool, masks, blend, depth_state, push| PipelineDesc {
            name,
            vertex: shaders::SHADOW_VERT,
            fragment,
            vertex_input: super::mesh_input(&[0]),
            color_formats: if color { &[TRANSLUCENT_SHADOW_FORMAT] } else { &[] },
            color_write_masks: masks,
            blend,
            depth: Some(depth_state),
            cull: vk::CullModeFlags::NONE,
            bindings: &[BindingKind::Uniform],
            push_constant_size: push,
            specialization: &[],
        };
        let depth_only = Pipeline::new(
            ctx,
            &base("dermis.shadow", None, false, &[], Blend::None, depth(true, vk::CompareOp::LESS), 0),
        )?;
        let opaque = Pipeline::new(
            ctx,
            &base(
                "dermis.shadow.opaque",
                Some(shaders::SHADOW_FRAG),
                true,
                &[vk::ColorComponentFlags::A],
                Blend::None,
                depth(true, vk::CompareOp::LESS),
                0,
            ),
        )?;
        let rgb = vk::ColorComponentFlags::R | vk::ColorComponentFlags::G | vk::ColorComponentFlags::B;
        let translucent = Pipeline::new(
            ctx,
            &base(
                "dermis.translucent_shadow",
                Some(shaders::TRANSLUCENT_SHADOW_FRAG),
                true,
                &[rgb],
                Blend::AdditiveRgb,
                depth(false, vk::CompareOp::LESS),
                std::mem::size_of::<AbsorbancePush>() as u32,
            ),
        )?;
        Ok(ShadowPass { depth_only, opaque, translucent })
    }

    /// Records the pass. `shadow_map` (and `translucent_shadow` when there are casters)
    /// end in [`Access::FragmentSampled`].
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        cmd: &Cmd<'_>,
        shadow_map: &Image,
        translucent_shadow: &Image,
        mesh: &GpuMesh,
        casters: &[TranslucentCaster],
        frame: &Buffer,
        pcf_radius: f32,
    ) {
        cmd.begin_label("shadow");
        let with_color = !casters.is_empty();
        cmd.discard(&[(shadow_map, Access::DepthAttachment)]);
        if with_color {
            cmd.discard(&[(translucent_shadow, Access::ColorAttachment)]);
        }
        let colors: &[(&Image, Load)] =
            if with_color { &[(translucent_shadow, Load::Clear(TRANSLUCENT_CLEAR))] } else { &[] };
        cmd.begin_rendering(colors, Some((shadow_map, Load::ClearDepth(1.0), true)));
        let p = if with_color { &self.opaque } else { &self.depth_only };
        cmd.bind_pipeline(p);
        cmd.push_bindings(p, &[Bind::Uniform(frame)]);
        let (constant, slope) = depth_bias(pcf_radius);
        cmd.set_depth_bias(constant, slope);
        cmd.bind_mesh(&mesh.vertices, &mesh.indices);
        cmd.draw_indexed(mesh.index_count);
        if with_color {
            cmd.begin_label("translucent_shadow");
            cmd.bind_pipeline(&self.translucent);
            cmd.push_bindings(&self.translucent, &[Bind::Uniform(frame)]);
            for c in casters {
                let a = AbsorbancePush { absorbance: [c.absorbance[0], c.absorbance[1], c.absorbance[2], 0.0] };
                cmd.push_constants(&self.translucent, bytemuck::bytes_of(&a));
                cmd.bind_mesh(&c.mesh.vertices, &c.mesh.indices);
                cmd.draw_indexed(c.mesh.index_count);
            }
            cmd.end_label();
        }
        cmd.end_rendering();
        cmd.transition(&[(shadow_map, Access::FragmentSampled)]);
        if with_color {
            cmd.transition(&[(translucent_shadow, Access::FragmentSampled)]);
        }
        cmd.end_label();
    }
}
