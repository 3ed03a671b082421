//! One file per stage of the paper. Each pass owns its pipelines and records into a
//! command buffer it is given; none submits. Each transitions the images it writes from
//! their previous use to its own and leaves them ready for the next reader.
//!
//! Two display passes sit beside them, for viewers and engines' debug views: `inspect`
//! (an intermediate map full-screen) and `overlay` (text, with the `present` feature).

pub mod blur;
pub mod final_pass;
pub mod inspect;
#[cfg(feature = "present")]
pub mod overlay;
pub mod screen_space;
pub mod shadow;
pub mod sum_of_gaussians;
pub mod texture_lighting;

use std::sync::Arc;

use crate::error::Result;
use std::mem::{offset_of, size_of};

use ash::vk;

use crate::gpu::{
    BindingKind, Blend, Buffer, Context, DepthState, Filter, Pipeline, PipelineCache, PipelineDesc, Sampler,
    VertexAttribute, VertexInput,
};
use crate::scene::Vertex;

/// Every attribute of [`Vertex`] as the vertex shaders read it, at the location each
/// shader declares (`tests/root/spirv.rs` checks the shaders' inputs against this table).
pub const MESH_ATTRIBUTES: [VertexAttribute; 7] = {
    const fn a(location: u32, format: vk::Format, offset: usize) -> VertexAttribute {
        VertexAttribute { location, format, offset: offset as u32 }
    }
    [
        a(0, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, pos)),
        a(1, vk::Format::R32G32B32_SFLOAT, offset_of!(Vertex, normal)),
        a(2, vk::Format::R32G32_SFLOAT, offset_of!(Vertex, uv)),
        a(3, vk::Format::R32G32B32A32_SFLOAT, offset_of!(Vertex, tangent)),
        a(4, vk::Format::R32_SFLOAT, offset_of!(Vertex, stretch)),
        a(5, vk::Format::R32G32_SFLOAT, offset_of!(Vertex, cone)),
        a(6, vk::Format::R32G32_SFLOAT, offset_of!(Vertex, light_uv)),
    ]
};

/// A mesh's vertex input, taking the [`MESH_ATTRIBUTES`] at `locations`.
pub const fn mesh_input(locations: &'static [u32]) -> VertexInput<'static> {
    VertexInput::Buffer { stride: size_of::<Vertex>() as u32, attributes: &MESH_ATTRIBUTES, locations }
}

/// How far outside the visible set the culled texture-space passes still run, in mesh
/// units: the culling margin of the lighting and of the blur.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CullReach {
    /// Texels this far out are lit: every texel a visible texel's blurred value reads.
    pub lighting: f32,
    /// Texels this far out are blurred: every texel whose blurred value a later pass at a
    /// visible texel, or the final pass's footprint, reads.
    pub blur: f32,
}

/// The depth state of a texture-space (or screen-space) pass that skips what a depth image
/// rejects: a full-screen triangle at a fixed z, tested GREATER against the image, nothing
/// written, so that `early_fragment_tests` skips the rejected texels before the shader.
pub const fn early_z_skip(format: vk::Format) -> DepthState {
    DepthState { format, test: true, write: false, compare: vk::CompareOp::GREATER, dynamic_bias: false }
}

/// The depth state of a draw that writes its vertex shader's z wherever it covers (the UV
/// raster's coverage and culling depths).
pub const fn depth_write_all(format: vk::Format) -> DepthState {
    DepthState { format, test: true, write: true, compare: vk::CompareOp::ALWAYS, dynamic_bias: false }
}

/// Vertex and index buffers of a mesh on the GPU.
pub struct GpuMesh {
    /// [`crate::scene::Vertex`] data.
    pub vertices: Buffer,
    /// u32 triangle list.
    pub indices: Buffer,
    /// Number of indices.
    pub index_count: u32,
    /// The culling reaches (mesh units) the vertices' normal cones were grown by.
    pub reach: CullReach,
}

/// Light-map format: RGBA16F (fp16 overflows at 65504; the irradiance is clamped there).
pub const LIGHT_MAP_FORMAT: ash::vk::Format = ash::vk::Format::R16G16B16A16_SFLOAT;
/// UV-stretch map format (world units per light-map texel).
pub const STRETCH_FORMAT: ash::vk::Format = ash::vk::Format::R32_SFLOAT;
/// Format of the surface maps the UV-stretch pass writes for the lighting pass (position,
/// normal): fp32, so that the lighting pass reads the raster's interpolated values exactly.
pub const SURFACE_FORMAT: ash::vk::Format = ash::vk::Format::R32G32B32A32_SFLOAT;
/// Depth format of the shadow map, the texture-space culling depth and the final pass.
pub const DEPTH_FORMAT: ash::vk::Format = ash::vk::Format::D32_SFLOAT;
/// Final colour format (sRGB-encoded by the shader).
pub const COLOR_FORMAT: ash::vk::Format = ash::vk::Format::R8G8B8A8_UNORM;

/// The samplers the passes share.
pub struct Samplers {
    /// Bilinear, clamp.
    pub linear: Sampler,
    /// Nearest, clamp.
    pub nearest: Sampler,
    /// The shadow map's raw depths, white (unshadowed) border: PCF by `textureGather`.
    pub shadow: Sampler,
    /// Bilinear, repeat (material maps).
    pub material: Sampler,
}

impl Samplers {
    /// Creates them.
    pub fn new(ctx: &Context) -> Result<Self> {
        Ok(Samplers {
            linear: Sampler::new(ctx, "dermis.sampler.linear", Filter::Linear)?,
            nearest: Sampler::new(ctx, "dermis.sampler.nearest", Filter::Nearest)?,
            shadow: Sampler::new(ctx, "dermis.sampler.shadow_depth", Filter::ShadowDepth)?,
            material: Sampler::new(ctx, "dermis.sampler.material", Filter::LinearRepeat)?,
        })
    }
}

/// The pipelines of a full-screen-triangle pass (no depth, no vertex input), built for each
/// target format on first use: display passes draw into whatever image a host gives them.
pub(crate) struct FullscreenPipelines {
    ctx: Context,
    name: &'static str,
    fragment: &'static [u8],
    blend: Blend,
    bindings: &'static [BindingKind],
    push_constant_size: u32,
    cache: PipelineCache<ash::vk::Format>,
}

impl FullscreenPipelines {
    pub(crate) fn new(
        ctx: &Context,
        name: &'static str,
        fragment: &'static [u8],
        blend: Blend,
        bindings: &'static [BindingKind],
        push_constant_size: u32,
    ) -> Self {
        FullscreenPipelines {
            ctx: ctx.clone(),
            name,
            fragment,
            blend,
            bindings,
            push_constant_size,
            cache: PipelineCache::default(),
        }
    }

    /// The pipeline for colour attachments of `format`.
    pub(crate) fn get(&self, format: ash::vk::Format) -> Result<Arc<Pipeline>> {
        self.cache.get(format, || {
            let p = Arc::new(Pipeline::new(
                &self.ctx,
                &PipelineDesc {
                    name: self.name,
                    vertex: crate::shaders::FULLSCREEN_VERT,
                    fragment: Some(self.fragment),
                    vertex_input: VertexInput::None,
                    color_formats: &[format],
                    color_write_masks: &[],
                    blend: self.blend,
                    depth: None,
                    cull: ash::vk::CullModeFlags::NONE,
                    bindings: self.bindings,
                    push_constant_size: self.push_constant_size,
                    specialization: &[],
                },
            )?);
            Ok(p)
        })
    }
}
