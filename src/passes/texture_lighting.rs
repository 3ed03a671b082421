//! Step 2 of the paper: texture-space lighting. Every light's diffuse N·L (geometric
//! normal) times the key light's shadow is summed into one light map at every texel the
//! mesh covers in UV space. Alpha: 0 on covered texels, 1.0 outside the mesh.
//!
//! The mesh's position and normal at each texel do not change with the light: the UV-stretch
//! pass rasterizes the mesh with its UVs as position once per mesh and light-map size and
//! leaves them in two fp32 surface maps. Each relit frame lights the map in a full-screen
//! pass over them. On lavapipe a raster of the mesh's small UV triangles runs the fragment
//! shader on partly covered 4 × 4 blocks, about 3.8 lanes per covered texel for the
//! built-in head at 512² (0.26 of the lanes used), a full-screen pass one; the values are
//! the same bit for bit (the surface maps hold what the raster interpolated).
//!
//! A depth-only draw of the mesh in UV space writes the early-Z culling depth: the vertex
//! shader's z is below `CULL_TEST_Z` where the camera will use the texel, above it elsewhere.
//! It depends on the camera, not the light, so the frame plan draws it only when the camera
//! or the culling tests changed since it was drawn.
//! Unless an unculled blur follows (which overwrites every texel of the other ping-pong
//! target), it copies the light map into that target too, so that texels a culled blur
//! skips keep their unblurred value in either. The UV-stretch map for the blur's radius
//! depends only on the mesh and the light-map size: [`TextureLightingPass::record_stretch`]
//! draws it once for them, not with every relit frame.

use ash::vk;

use super::GpuMesh;
use super::{Samplers, DEPTH_FORMAT, LIGHT_MAP_FORMAT, STRETCH_FORMAT, SURFACE_FORMAT};
use crate::error::Result;
use crate::gpu::{
    Access, Bind, BindingKind, Blend, Buffer, Cmd, Context, Image, Load, Pipeline, PipelineCache, PipelineDesc,
    VertexInput,
};
use crate::shaders;

/// The depth the blur passes test at (`CULL_TEST_Z` in `common.glsl`): texels whose
/// lighting-pass depth is below it run the blur.
pub use crate::shader_constants::CULL_TEST_Z;

/// Clear value of the light map: black, alpha 1.0 = outside the mesh.
pub const OUTSIDE: [f32; 4] = [0.0, 0.0, 0.0, 1.0];

/// Shader variant of the lighting pass (specialization constants).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct LightingVariant {
    /// Multiply the key light by the translucent shadow buffer.
    pub translucent_shadow: bool,
    /// Add the light transmitted through thin parts.
    pub transmittance: bool,
    /// The PCF grid's side (`quality.pcf_grid`), a constant so that the grid unrolls.
    pub pcf_grid: u32,
    /// Any light is a spot (false: the spot cone is compiled out).
    pub spot_lights: bool,
    /// The number of lights (0..=`MAX_LIGHTS`), a constant so that the light loop unrolls.
    pub lights: u32,
}

impl Default for LightingVariant {
    /// Nothing optional, one directional light, and the default 3 × 3 PCF grid.
    fn default() -> Self {
        LightingVariant { translucent_shadow: false, transmittance: false, pcf_grid: 3, spot_lights: false, lights: 1 }
    }
}

/// The texture-space lighting pass and its variants, built on first use and cached, the
/// culling depth's draw, and the UV-stretch pass.
pub struct TextureLightingPass {
    ctx: Context,
    pipelines: PipelineCache<(LightingVariant, vk::Format, bool)>,
    /// The culling depths' draws: the lighting's margin, then the blur's.
    cull_depth: [Pipeline; 2],
    stretch: Pipeline,
}

/// What the UV-stretch pass writes, once per mesh and light-map size.
pub struct SurfaceTargets<'a> {
    /// Mesh units per light-map texel (0 outside the mesh).
    pub stretch: &'a Image,
    /// The interpolated position; w: 1 on the mesh, 0 outside ([`SURFACE_FORMAT`]).
    pub position: &'a Image,
    /// The interpolated normal, unnormalized ([`SURFACE_FORMAT`]).
    pub normal: &'a Image,
    /// The mesh's coverage as a depth: below [`CULL_TEST_Z`] on covered texels, the clear
    /// (1.0) in the gutter, so that the passes that do not cull skip the gutter.
    pub coverage: &'a Image,
}

/// The images this pass writes.
pub struct LightMapTargets<'a> {
    /// Ping-pong light map A (the blur's first source).
    pub light_a: &'a Image,
    /// Ping-pong light map B: a copy of A when `copy_to_b`, else untouched.
    pub light_b: &'a Image,
    /// Texture-space culling depths: the lighting's, then the blur's (narrower margin).
    pub depth: [&'a Image; 2],
    /// Draw the blur's culling depth too (the scene culls); without culling only the
    /// lighting's is drawn (the viewer's early-Z mask and the lab's counts read it).
    pub blur_depth: bool,
    /// Copy the light map into B: a blur that skips texels needs them to hold the
    /// same map in both targets; without a blur, or with the peer, B stays the same
    /// map as A. Only a blur that writes every texel of B goes without.
    pub copy_to_b: bool,
    /// The depth that skips texels, tested as the blur tests it: the culling depth (the
    /// texels no blur pass or final pixel reaches are not lit) or the coverage (the gutter
    /// alone); `None`: every texel (the slides' dilation, unculled). Skipped texels hold
    /// [`OUTSIDE`], as the gutter does, so that what reads them treats them as off the mesh.
    pub skip: Option<&'a Image>,
}

impl TextureLightingPass {
    /// Creates the pass and its default variant.
    pub fn new(ctx: &Context) -> Result<Self> {
        let stretch = Pipeline::new(
            ctx,
            &PipelineDesc {
                name: "dermis.uv_stretch",
                vertex: shaders::STRETCH_VERT,
                fragment: Some(shaders::STRETCH_FRAG),
                vertex_input: super::mesh_input(&[0, 1, 4, 6]),
                color_formats: &[STRETCH_FORMAT, SURFACE_FORMAT, SURFACE_FORMAT],
                color_write_masks: &[],
                blend: Blend::None,
                // The coverage depth: stretch.vert's z (0) on every covered texel.
                depth: Some(super::depth_write_all(DEPTH_FORMAT)),
                cull: vk::CullModeFlags::NONE,
                bindings: &[BindingKind::Uniform],
                push_constant_size: 0,
                specialization: &[],
            },
        )?;
        let cull_depth = |name: &str, blur: bool| {
            Pipeline::new(
                ctx,
                &PipelineDesc {
                    name,
                    vertex: shaders::TEXLIGHT_VERT,
                    fragment: None,
                    vertex_input: super::mesh_input(&[0, 1, 5, 6]),
                    color_formats: &[],
                    color_write_masks: &[],
                    blend: Blend::None,
                    depth: Some(super::depth_write_all(DEPTH_FORMAT)),
                    cull: vk::CullModeFlags::NONE,
                    bindings: &[BindingKind::Uniform],
                    push_constant_size: 0,
                    specialization: &[(0, blur as u32)],
                },
            )
        };
        let cull_depth = [
            cull_depth("dermis.texture_lighting.cull_depth", false)?,
            cull_depth("dermis.texture_lighting.cull_depth.blur", true)?,
        ];
        let p = TextureLightingPass { ctx: ctx.clone(), pipelines: Default::default(), cull_depth, stretch };
        p.pipeline(LightingVariant::default(), LIGHT_MAP_FORMAT, true)?;
        Ok(p)
    }

    /// The lighting for variant `v`; `tested`: early-Z tested against a depth (GREATER at
    /// [`CULL_TEST_Z`], as the blur), so that the texels it fails are not lit.
    fn pipeline(&self, v: LightingVariant, format: vk::Format, tested: bool) -> Result<std::sync::Arc<Pipeline>> {
        self.pipelines.get((v, format, tested), || {
            let name = format!(
                "dermis.texture_lighting.t{}x{}p{}s{}l{}{}.{:?}",
                v.translucent_shadow as u8,
                v.transmittance as u8,
                v.pcf_grid,
                v.spot_lights as u8,
                v.lights,
                if tested { ".tested" } else { "" },
                format
            );
            let p = std::sync::Arc::new(Pipeline::new(
                &self.ctx,
                &PipelineDesc {
                    name: &name,
                    vertex: shaders::FULLSCREEN_VERT,
                    fragment: Some(shaders::TEXLIGHT_FRAG),
                    vertex_input: VertexInput::None,
                    color_formats: &[format],
                    color_write_masks: &[],
                    blend: Blend::None,
                    depth: tested.then_some(super::early_z_skip(DEPTH_FORMAT)),
                    cull: vk::CullModeFlags::NONE,
                    bindings: &[
                        BindingKind::Uniform,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                        BindingKind::SampledImage,
                    ],
                    push_constant_size: 0,
                    specialization: &[
                        (0, v.translucent_shadow as u32),
                        (1, v.transmittance as u32),
                        (2, v.pcf_grid),
                        (3, v.lights),
                        (15, v.spot_lights as u32),
                    ],
                },
            )?);
            Ok(p)
        })
    }

    /// Records the UV-stretch pass: mesh units per light-map texel into `stretch` (0 outside
    /// the mesh), and the surface maps the lighting pass reads; all left in
    /// [`Access::FragmentSampled`]; and the coverage depth, left in
    /// [`Access::DepthTestReadOnly`]. They depend only on the mesh and the light-map size
    /// (`frame.light_map`), so it runs once for them.
    pub fn record_stretch(&self, cmd: &Cmd<'_>, t: &SurfaceTargets<'_>, mesh: &GpuMesh, frame: &Buffer) {
        cmd.begin_label("uv_stretch");
        let all = [t.stretch, t.position, t.normal];
        cmd.discard(&all.map(|i| (i, Access::ColorAttachment)));
        cmd.discard(&[(t.coverage, Access::DepthAttachment)]);
        // The gutter keeps the clear, 1.0: it fails the passes' GREATER test at CULL_TEST_Z.
        cmd.begin_rendering(&all.map(|i| (i, Load::Clear([0.0; 4]))), Some((t.coverage, Load::ClearDepth(1.0), true)));
        cmd.bind_pipeline(&self.stretch);
        cmd.push_bindings(&self.stretch, &[Bind::Uniform(frame)]);
        cmd.bind_mesh(&mesh.vertices, &mesh.indices);
        cmd.draw_indexed(mesh.index_count);
        cmd.end_rendering();
        cmd.transition(&all.map(|i| (i, Access::FragmentSampled)));
        cmd.transition(&[(t.coverage, Access::DepthTestReadOnly)]);
        cmd.end_label();
    }

    /// Records the pass; `surface` holds what [`Self::record_stretch`] wrote for this mesh
    /// and light-map size; `geometry_map` is the material's ([`crate::scene::bake::geometry`]: the
    /// inward thickness, a lower bound of the transmittance's). Afterwards `light_a` is in
    /// [`Access::FragmentSampled`], `light_b`
    /// (with `copy_to_b`) in [`Access::TransferDst`] and `depth` in
    /// [`Access::DepthTestReadOnly`].
    ///
    /// `draw_cull_depth`: draw the culling depth (the plan keeps it while the camera and the
    /// culling tests are unchanged). `gutter_runs_blur`: clear it so that texels outside the
    /// mesh pass the blur's test (the slides' dilation needs them), or fail it (nothing else
    /// does).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        cmd: &Cmd<'_>,
        t: &LightMapTargets<'_>,
        shadow_map: &Image,
        translucent_shadow: &Image,
        geometry_map: &Image,
        surface: &SurfaceTargets<'_>,
        samplers: &Samplers,
        mesh: &GpuMesh,
        frame: &Buffer,
        gutter_runs_blur: bool,
        draw_cull_depth: bool,
        variant: LightingVariant,
    ) -> Result<()> {
        let pipeline = self.pipeline(variant, t.light_a.format, t.skip.is_some())?;
        cmd.begin_label("texture_lighting");
        cmd.transition(&[
            (shadow_map, Access::FragmentSampled),
            (translucent_shadow, Access::FragmentSampled),
            (geometry_map, Access::FragmentSampled),
            (surface.position, Access::FragmentSampled),
            (surface.normal, Access::FragmentSampled),
        ]);
        if draw_cull_depth {
            // The culling depths, depth only: the lighting's margin, then the blur's.
            let n = if t.blur_depth { 2 } else { 1 };
            for (depth, pipeline) in t.depth.iter().zip(&self.cull_depth).take(n) {
                cmd.discard(&[(*depth, Access::DepthAttachment)]);
                cmd.begin_rendering(
                    &[],
                    // Texels no triangle covers keep the clear: 0 passes the test, 1 fails it.
                    Some((*depth, Load::ClearDepth(if gutter_runs_blur { 0.0 } else { 1.0 }), true)),
                );
                cmd.bind_pipeline(pipeline);
                cmd.push_bindings(pipeline, &[Bind::Uniform(frame)]);
                cmd.bind_mesh(&mesh.vertices, &mesh.indices);
                cmd.draw_indexed(mesh.index_count);
                cmd.end_rendering();
            }
        }
        // The lighting: every texel the skip depth passes (or all of them; those outside the
        // mesh get `OUTSIDE`); the texels it fails keep the clear, `OUTSIDE` too.
        cmd.discard(&[(t.light_a, Access::ColorAttachment)]);
        match t.skip {
            Some(d) => {
                cmd.transition(&[(d, Access::DepthTestReadOnly)]);
                cmd.begin_rendering(&[(t.light_a, Load::Clear(OUTSIDE))], Some((d, Load::Load, false)));
            }
            None => cmd.begin_rendering(&[(t.light_a, Load::Load)], None),
        }
        cmd.bind_pipeline(&pipeline);
        cmd.push_bindings(
            &pipeline,
            &[
                Bind::Uniform(frame),
                Bind::Sampled(shadow_map, &samplers.shadow),
                Bind::Sampled(translucent_shadow, &samplers.nearest),
                Bind::Sampled(geometry_map, &samplers.linear),
                Bind::Sampled(surface.position, &samplers.nearest),
                Bind::Sampled(surface.normal, &samplers.nearest),
            ],
        );
        cmd.draw(3);
        cmd.end_rendering();
        if t.copy_to_b {
            cmd.transition(&[(t.light_a, Access::TransferSrc)]);
            cmd.discard(&[(t.light_b, Access::TransferDst)]);
            cmd.copy_image(t.light_a, t.light_b);
        }
        cmd.transition(&[
            (t.light_a, Access::FragmentSampled),
            (t.depth[0], Access::DepthTestReadOnly),
            (t.depth[1], Access::DepthTestReadOnly),
        ]);
        cmd.end_label();
        Ok(())
    }
}
