//! Step 4 of the paper: the final pass from the camera. Albedo × blurred light, bump-mapped
//! specular with a per-pixel exponent dimmed by the blurred light's luminance, and the rim
//! light when backlit; then exposure, tone map and sRGB encoding.

use std::sync::Arc;

use ash::vk;

use super::screen_space::{ScreenTargets, GBUFFER_FORMATS};
use super::{GpuMesh, Samplers, COLOR_FORMAT, DEPTH_FORMAT};
use crate::error::Result;
use crate::gpu::{
    Access, Attachment, Bind, BindingKind, Blend, Buffer, Cmd, Context, DepthState, Image, Load, Pipeline,
    PipelineCache, PipelineDesc,
};
use crate::scene::LightMapFilter;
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

/// What the final pass writes into its colour attachment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OutputEncoding {
    /// Exposed, tone-mapped and sRGB-encoded by the shader: display values for a UNORM
    /// image (dermis's own target, a swapchain image).
    Display,
    /// Exposed and tone-mapped, left linear: for an `*_SRGB` image, whose attachment
    /// encodes on write.
    ToneMapped,
    /// Exposed linear radiance, not tone-mapped: for a host that tone-maps later (an HDR
    /// `*_SFLOAT` target).
    Linear,
}

impl OutputEncoding {
    /// What a colour format calls for: [`OutputEncoding::ToneMapped`] for `*_SRGB`,
    /// [`OutputEncoding::Linear`] for floating point, [`OutputEncoding::Display`] otherwise.
    pub fn for_format(format: vk::Format) -> Self {
        match crate::gpu::format_class(format) {
            crate::gpu::FormatClass::Srgb => OutputEncoding::ToneMapped,
            crate::gpu::FormatClass::Float => OutputEncoding::Linear,
            crate::gpu::FormatClass::Plain => OutputEncoding::Display,
        }
    }

    /// The shader's `ENCODING` specialization constant.
    fn constant(self) -> u32 {
        match self {
            OutputEncoding::Display => 0,
            OutputEncoding::ToneMapped => 1,
            OutputEncoding::Linear => 2,
        }
    }
}

/// Which way a depth attachment runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DepthConvention {
    /// Near is 0, far is 1: cleared to 1, nearer is less (dermis's own).
    #[default]
    Standard,
    /// Reverse-Z: near is 1, far (or infinity) is 0: cleared to 0, nearer is greater
    /// (Bevy's, and most engines' with a floating-point depth).
    Reverse,
}

impl DepthConvention {
    /// The depth a clear writes: the far plane.
    pub fn far(self) -> f32 {
        match self {
            DepthConvention::Standard => 1.0,
            DepthConvention::Reverse => 0.0,
        }
    }
    /// The test that keeps the nearer fragment.
    pub fn compare(self) -> vk::CompareOp {
        match self {
            DepthConvention::Standard => vk::CompareOp::LESS,
            DepthConvention::Reverse => vk::CompareOp::GREATER,
        }
    }
}

/// Where the final pass writes: the attachments' formats, how colour is encoded and which way
/// depth runs. Part of the pipeline's key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FinalOutput {
    /// Colour format.
    pub color: vk::Format,
    /// Depth format.
    pub depth: vk::Format,
    /// Colour encoding.
    pub encoding: OutputEncoding,
    /// Depth direction.
    pub depth_convention: DepthConvention,
    /// Shade under a depth pre-pass: the depth test is EQUAL against the depth the
    /// pre-pass wrote, and writes nothing.
    pub prepass: bool,
}

/// What the final pass's shader is specialized for about the scene: its lights, and how
/// its quality reads the light map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SceneConstants {
    /// The number of lights (0..=`MAX_LIGHTS`).
    pub count: u32,
    /// Any light is a spot (false: the spot cone is compiled out).
    pub spots: bool,
    /// The light map's reconstruction between texels (`quality.light_map_filter`).
    pub light_map_filter: LightMapFilter,
}

impl SceneConstants {
    /// Those of `scene`.
    pub fn of(scene: &crate::scene::Scene) -> Self {
        SceneConstants {
            count: scene.lights.len() as u32,
            spots: scene.lights.iter().any(|l| matches!(l.kind, crate::scene::LightKind::Spot { .. })),
            light_map_filter: scene.quality.light_map_filter,
        }
    }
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
    pipelines: PipelineCache<(FinalVariant, SceneConstants, FinalOutput)>,
    /// The screen variant (`final_screen.frag`: the G-buffer of the screen-space
    /// diffusion), by depth format.
    screen_pipelines: PipelineCache<(FinalVariant, SceneConstants, vk::Format)>,
    /// The depth pre-pass (depth only), by colour and depth format and depth direction.
    prepass: PipelineCache<(vk::Format, vk::Format, DepthConvention)>,
    /// The vertex shaders, `invariant gl_Position` where the driver honours it.
    vertex: &'static [u8],
    depth_vertex: &'static [u8],
}

impl FinalPass {
    /// Creates the pass, with the full variant for the scene's constants built; other variants are
    /// built on first use and cached.
    pub fn new(ctx: &Context, scene: SceneConstants) -> Result<Self> {
        let invariant = ctx.honours_invariant_position();
        let p = FinalPass {
            ctx: ctx.clone(),
            pipelines: PipelineCache::default(),
            screen_pipelines: PipelineCache::default(),
            prepass: PipelineCache::default(),
            vertex: if invariant { shaders::FINAL_INVARIANT_VERT } else { shaders::FINAL_VERT },
            depth_vertex: if invariant { shaders::FINAL_DEPTH_INVARIANT_VERT } else { shaders::FINAL_DEPTH_VERT },
        };
        p.pipeline(
            FinalVariant { specular: true, rim: true, specular_only: false },
            scene,
            FinalOutput {
                color: COLOR_FORMAT,
                depth: DEPTH_FORMAT,
                encoding: OutputEncoding::Display,
                depth_convention: DepthConvention::Standard,
                prepass: true,
            },
        )?;
        Ok(p)
    }

    fn pipeline(&self, v: FinalVariant, scene: SceneConstants, out: FinalOutput) -> Result<Arc<Pipeline>> {
        self.pipelines.get((v, scene, out), || self.build(v, scene, &[out.color], out))
    }

    /// The depth pre-pass: the mesh's positions alone (`final_depth.vert`, whose
    /// `invariant gl_Position` is computed as `final.vert` computes it, so the shading
    /// pass's EQUAL test meets the depths bit for bit), no fragment shader, colour writes
    /// off.
    fn prepass_pipeline(
        &self,
        color: vk::Format,
        depth: vk::Format,
        convention: DepthConvention,
    ) -> Result<Arc<Pipeline>> {
        self.prepass.get((color, depth, convention), || {
            Ok(Arc::new(Pipeline::new(
                &self.ctx,
                &PipelineDesc {
                    name: "dermis.final.depth_prepass",
                    vertex: self.depth_vertex,
                    fragment: None,
                    vertex_input: super::mesh_input(&[0]),
                    color_formats: &[color],
                    color_write_masks: &[vk::ColorComponentFlags::empty()],
                    blend: Blend::None,
                    depth: Some(DepthState {
                        format: depth,
                        test: true,
                        write: true,
                        compare: convention.compare(),
                        dynamic_bias: false,
                    }),
                    cull: vk::CullModeFlags::NONE,
                    bindings: &[BindingKind::Uniform],
                    push_constant_size: 0,
                    specialization: &[],
                },
            )?))
        })
    }

    fn screen_pipeline(&self, v: FinalVariant, scene: SceneConstants, depth: vk::Format) -> Result<Arc<Pipeline>> {
        self.screen_pipelines.get((v, scene, depth), || {
            let out = FinalOutput {
                color: GBUFFER_FORMATS[0],
                depth,
                encoding: OutputEncoding::Display,
                depth_convention: DepthConvention::Standard,
                prepass: false,
            };
            self.build(v, scene, &GBUFFER_FORMATS, out)
        })
    }

    /// The plain pipeline (one colour attachment) or the screen variant (the G-buffer):
    /// `colors` are its attachments' formats, `out` the rest of what it writes.
    /// `scene`: the scene's light count, whether any light is a spot and the light map's
    /// filter, specialization constants
    /// (the light loops' trip count known to the compiler and the spot cone compiled out
    /// where no light has one, as in the texture-lighting pass).
    fn build(
        &self,
        v: FinalVariant,
        scene: SceneConstants,
        colors: &[vk::Format],
        out: FinalOutput,
    ) -> Result<Arc<Pipeline>> {
        let FinalOutput { depth, encoding, depth_convention: convention, prepass, .. } = out;
        {
            let screen = colors.len() > 1;
            let name = format!(
                "dermis.final{}.s{}r{}o{}{}",
                if screen { ".screen" } else { "" },
                v.specular as u8,
                v.rim as u8,
                v.specular_only as u8,
                if prepass { ".equal" } else { "" }
            );
            let bindings: &[BindingKind] = &[
                BindingKind::Uniform,
                BindingKind::SampledImage,
                BindingKind::SampledImage,
                BindingKind::SampledImage,
                BindingKind::SampledImage,
                BindingKind::SampledImage,
                BindingKind::SampledImage,
                BindingKind::SampledImage,
            ];
            let p = Arc::new(Pipeline::new(
                &self.ctx,
                &PipelineDesc {
                    name: &name,
                    vertex: self.vertex,
                    fragment: Some(if screen { shaders::FINAL_SCREEN_FRAG } else { shaders::FINAL_FRAG }),
                    vertex_input: super::mesh_input(&[0, 1, 2, 3, 6]),
                    color_formats: colors,
                    color_write_masks: &[],
                    blend: Blend::None,
                    // Under a pre-pass only the fragment whose depth it kept passes, once per
                    // pixel (lavapipe tests depth before the shader: final.frag neither writes
                    // depth nor discards).
                    depth: Some(DepthState {
                        format: depth,
                        test: true,
                        write: !prepass,
                        compare: if prepass { vk::CompareOp::EQUAL } else { convention.compare() },
                        dynamic_bias: false,
                    }),
                    cull: vk::CullModeFlags::NONE,
                    // The screen variant also reads the kernel-size map (binding 7).
                    bindings: &bindings[..if screen { 8 } else { 7 }],
                    push_constant_size: 0,
                    specialization: &[
                        (0, v.specular as u32),
                        (1, v.rim as u32),
                        (2, v.specular_only as u32),
                        (3, scene.count),
                        (15, scene.spots as u32),
                        (5, (scene.light_map_filter == LightMapFilter::Bicubic) as u32),
                        (4, encoding.constant()),
                    ],
                },
            )?);
            Ok(p)
        }
    }

    /// Records the pass into colour and depth attachments already in attachment layouts
    /// (`COLOR_ATTACHMENT_OPTIMAL`, `DEPTH_ATTACHMENT_OPTIMAL`), of one size, encoding and
    /// testing as `encoding` and `convention` say. `clear` clears them first (depth to the
    /// far plane); `draw` false records only that.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        cmd: &Cmd<'_>,
        color: Attachment<'_>,
        depth: Attachment<'_>,
        encoding: OutputEncoding,
        convention: DepthConvention,
        clear: Option<[f32; 4]>,
        light_map: &Image,
        material: &MaterialImages<'_>,
        samplers: &Samplers,
        mesh: &GpuMesh,
        frame: &Buffer,
        variant: FinalVariant,
        scene: SceneConstants,
        draw: bool,
        prepass: bool,
    ) -> Result<()> {
        let out = FinalOutput {
            color: color.format(),
            depth: depth.format(),
            encoding,
            depth_convention: convention,
            prepass,
        };
        let pipeline = self.pipeline(variant, scene, out)?;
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
            Some(c) => (Load::Clear(c), Load::ClearDepth(convention.far())),
            None => (Load::Load, Load::Load),
        };
        cmd.begin_rendering_views(extent, &[(color, cl)], Some((depth, dl, true)));
        if !draw {
            cmd.end_rendering();
            cmd.end_label();
            return Ok(());
        }
        cmd.bind_mesh(&mesh.vertices, &mesh.indices);
        if prepass {
            // Depth first, in the same rendering: the shading draw's EQUAL test reads what
            // this draw wrote in rasterization order, with no barrier between them.
            let depth_only = self.prepass_pipeline(color.format(), depth.format(), convention)?;
            cmd.bind_pipeline(&depth_only);
            cmd.push_bindings(&depth_only, &[Bind::Uniform(frame)]);
            cmd.draw_indexed(mesh.index_count);
        }
        cmd.bind_pipeline(&pipeline);
        cmd.push_bindings(&pipeline, &shading_bindings(frame, light_map, material, samplers));
        cmd.draw_indexed(mesh.index_count);
        cmd.end_rendering();
        cmd.end_label();
        Ok(())
    }

    /// Records the screen variant: the same shading, written as the screen-space
    /// diffusion's G-buffer (`gbuffer`, cleared here) instead of a colour image, and the
    /// depth into `depth` (a depth attachment already in `DEPTH_ATTACHMENT_OPTIMAL`; cleared
    /// first when `clear_depth`). The light map is read unblurred.
    #[allow(clippy::too_many_arguments)]
    pub fn record_screen(
        &self,
        cmd: &Cmd<'_>,
        gbuffer: &ScreenTargets,
        depth: Attachment<'_>,
        clear_depth: bool,
        light_map: &Image,
        material: &MaterialImages<'_>,
        kernel_size_map: &Image,
        samplers: &Samplers,
        mesh: &GpuMesh,
        frame: &Buffer,
        variant: FinalVariant,
        scene: SceneConstants,
    ) -> Result<()> {
        let pipeline = self.screen_pipeline(variant, scene, depth.format())?;
        cmd.transition(&[
            (light_map, Access::FragmentSampled),
            (material.albedo, Access::FragmentSampled),
            (material.normal, Access::FragmentSampled),
            (material.specular, Access::FragmentSampled),
            (material.exponent, Access::FragmentSampled),
            (material.geometry, Access::FragmentSampled),
            (kernel_size_map, Access::FragmentSampled),
        ]);
        let targets = gbuffer.gbuffer();
        cmd.discard(&targets.map(|t| (t, Access::ColorAttachment)));
        cmd.begin_label("final (screen G-buffer)");
        let dl = if clear_depth { Load::ClearDepth(1.0) } else { Load::Load };
        let colors: Vec<_> = targets.iter().map(|t| (Attachment::Image(t), Load::Clear([0.0; 4]))).collect();
        cmd.begin_rendering_views(depth.extent(), &colors, Some((depth, dl, true)));
        cmd.bind_pipeline(&pipeline);
        let mut binds = Vec::from(shading_bindings(frame, light_map, material, samplers));
        binds.push(Bind::Sampled(kernel_size_map, &samplers.linear));
        cmd.push_bindings(&pipeline, &binds);
        cmd.bind_mesh(&mesh.vertices, &mesh.indices);
        cmd.draw_indexed(mesh.index_count);
        cmd.end_rendering();
        cmd.end_label();
        Ok(())
    }
}

/// Bindings 0-6, which both variants of the final pass read: the frame, the light map and the
/// material's images.
fn shading_bindings<'a>(
    frame: &'a Buffer,
    light_map: &'a Image,
    material: &MaterialImages<'a>,
    samplers: &'a Samplers,
) -> [Bind<'a>; 7] {
    [
        Bind::Uniform(frame),
        Bind::Sampled(light_map, &samplers.linear),
        Bind::Sampled(material.albedo, &samplers.material),
        Bind::Sampled(material.normal, &samplers.material),
        Bind::Sampled(material.specular, &samplers.material),
        Bind::Sampled(material.exponent, &samplers.material),
        Bind::Sampled(material.geometry, &samplers.material),
    ]
}
