//! One file per stage of the paper. Each pass owns its pipelines and records into a
//! command buffer it is given; none submits. Each transitions the images it writes from
//! their previous use to its own and leaves them ready for the next reader.

pub mod blur;
pub mod final_pass;
pub mod shadow;
pub mod sum_of_gaussians;
pub mod texture_lighting;

use crate::error::Result;
use crate::gpu::{Buffer, Context, Filter, Sampler};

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
    /// Depth compare for PCF.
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
            shadow: Sampler::new(ctx, "dermis.sampler.shadow_compare", Filter::ShadowCompare)?,
            material: Sampler::new(ctx, "dermis.sampler.material", Filter::LinearRepeat)?,
        })
    }
}
