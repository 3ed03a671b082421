//! One file per stage of the paper. Each pass owns its pipelines and records into a
//! command buffer it is given; none submits. Each transitions the images it writes from
//! their previous use to its own and leaves them ready for the next reader.
//!
//! Two display passes sit beside them, for viewers and engines' debug views: `inspect`
//! (an intermediate map full-screen) and `overlay` (text, with the `viewer` feature).

pub mod blur;
pub mod final_pass;
pub mod inspect;
#[cfg(feature = "viewer")]
pub mod overlay;
pub mod screen_space;
pub mod shadow;
pub mod sum_of_gaussians;
pub mod texture_lighting;

use std::sync::Arc;

use crate::error::Result;
use crate::gpu::{
    BindingKind, Blend, Buffer, Context, Filter, Pipeline, PipelineCache, PipelineDesc, Sampler, VertexInput,
};

/// Vertex and index buffers of a mesh on the GPU.
pub struct GpuMesh {
    /// [`crate::scene::Vertex`] data.
    pub vertices: Buffer,
    /// u32 triangle list.
    pub indices: Buffer,
    /// Number of indices.
    pub index_count: u32,
    /// The blur reach (mesh units) the vertices' normal cones were grown by.
    pub reach: f32,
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
