//! The renderer's GPU resources: texture-space targets, its own final target, the
//! material and the mesh, and what is retired until no frame in flight can use it.
use ash::vk;

use super::plan::TextureSkip;
use super::uniforms::cull_reach;
use super::Renderer;
use crate::error::{Error, Result};
use crate::gpu::{self, Access, Buffer, Context, Image, ImageKind};
use crate::passes::blur::BlurTargets;
use crate::passes::shadow::{TRANSLUCENT_CLEAR, TRANSLUCENT_SHADOW_FORMAT};
use crate::passes::texture_lighting::SurfaceTargets;
use crate::passes::{GpuMesh, COLOR_FORMAT, DEPTH_FORMAT, LIGHT_MAP_FORMAT, STRETCH_FORMAT, SURFACE_FORMAT};
use crate::scene::{Scene, TexelFormat, TextureData};

/// Which image holds the blurred light map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Blurred {
    A,
    B,
    /// The sum-of-Gaussians peer's output.
    Sog,
}

pub(super) struct Targets {
    /// The peer's numerator, current Gaussian, output and denominator (only with
    /// `kernel = "sog"`).
    pub(super) sog: Option<Box<[Image; 4]>>,
    pub(super) shadow: Image,
    pub(super) translucent_shadow: Image,
    pub(super) light_a: Image,
    pub(super) light_b: Image,
    pub(super) stretch: Image,
    /// The mesh's interpolated position at each light-map texel (w: coverage), drawn with
    /// the stretch for the lighting pass.
    pub(super) surface_position: Image,
    /// The mesh's interpolated normal at each light-map texel, drawn with the stretch.
    pub(super) surface_normal: Image,
    pub(super) cull_depth: Image,
    /// The blur's culling depth: the same tests at the blur's narrower margin.
    pub(super) cull_depth_blur: Image,
    /// The mesh's coverage of the light map as a depth ([`crate::shader_constants::CULL_TEST_Z`]
    /// tests pass on covered texels, fail in the gutter), drawn with the stretch: the
    /// texture-space passes that do not cull skip the gutter against it.
    pub(super) coverage_depth: Image,
}

/// The renderer's own final colour and depth images, for [`Renderer::render`]. Made on the
/// first `render` at the scene's output size; a host that only calls `record` never has them.
pub(super) struct OwnTarget {
    pub(super) color: Image,
    pub(super) depth: Image,
}

impl OwnTarget {
    pub(super) fn new(ctx: &Context, [w, h]: [u32; 2]) -> Result<Self> {
        Ok(OwnTarget {
            color: Image::new(ctx, "dermis.final.color", ImageKind::ColorTarget, COLOR_FORMAT, w, h)?,
            depth: Image::new(ctx, "dermis.final.depth", ImageKind::Depth, DEPTH_FORMAT, w, h)?,
        })
    }
}

pub(super) struct GpuMaterial {
    pub(super) albedo: Image,
    pub(super) normal: Image,
    pub(super) specular: Image,
    pub(super) exponent: Image,
    pub(super) kernel_size_map: Image,
    pub(super) geometry_map: Image,
}

impl GpuMaterial {
    pub(super) fn upload(ctx: &Context, m: &crate::scene::Material) -> Result<Self> {
        Ok(GpuMaterial {
            albedo: upload(ctx, "dermis.material.albedo", &m.albedo)?,
            normal: upload(ctx, "dermis.material.normal", &m.normal)?,
            specular: upload(ctx, "dermis.material.specular", &m.specular)?,
            exponent: upload(ctx, "dermis.material.exponent", &m.exponent)?,
            kernel_size_map: upload(ctx, "dermis.material.kernel_size_map", &m.kernel_size_map)?,
            geometry_map: upload(ctx, "dermis.material.geometry_map", &m.geometry_map)?,
        })
    }
}

pub(super) fn upload(ctx: &Context, name: &str, t: &TextureData) -> Result<Image> {
    let format = match t.format {
        TexelFormat::Srgba8 => vk::Format::R8G8B8A8_SRGB,
        TexelFormat::Rgba8 => vk::Format::R8G8B8A8_UNORM,
        TexelFormat::R8 => vk::Format::R8_UNORM,
    };
    gpu::upload_texture(ctx, name, format, t.width, t.height, &t.bytes)
}

pub(super) fn upload_mesh(ctx: &Context, scene: &Scene) -> Result<GpuMesh> {
    upload_geometry(ctx, "dermis.mesh", &scene.mesh, cull_reach(scene))
}

/// Uploads a mesh; its normal cones are grown by `reach` (the back-face test's margins).
pub(super) fn upload_geometry(
    ctx: &Context,
    name: &str,
    m: &crate::scene::Mesh,
    reach: super::CullReach,
) -> Result<GpuMesh> {
    if m.indices.is_empty() {
        return Err(Error::invalid("mesh", format!("{name}: no triangles")));
    }
    let mut vertices = m.vertices.clone();
    let blur = if reach.blur == reach.lighting { None } else { Some(m.normal_cones(reach.blur)) };
    for (i, (v, c)) in vertices.iter_mut().zip(m.normal_cones(reach.lighting)).enumerate() {
        v.cone = [c, blur.as_ref().map_or(c, |b| b[i])];
    }
    Ok(GpuMesh {
        reach,
        vertices: Buffer::with_data(
            ctx,
            &format!("{name}.vertices"),
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(&vertices),
        )?,
        indices: Buffer::with_data(
            ctx,
            &format!("{name}.indices"),
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(&m.indices),
        )?,
        index_count: m.indices.len() as u32,
    })
}

/// What the texture-space targets depend on (the output size is the own target's business).
pub(super) fn sizes_of(scene: &Scene) -> (u32, u32, bool, bool) {
    let q = &scene.quality;
    (q.light_map, q.shadow_map, q.kernel == crate::scene::KernelKind::Sog, q.fp32_light_map)
}

impl Renderer {
    /// What the UV-stretch pass writes and the lighting pass reads.
    pub(super) fn surface_targets(&self) -> SurfaceTargets<'_> {
        let t = &self.targets;
        SurfaceTargets {
            stretch: &t.stretch,
            position: &t.surface_position,
            normal: &t.surface_normal,
            coverage: &t.coverage_depth,
        }
    }

    pub(super) fn blurred_image(&self, b: Blurred) -> &Image {
        let t = &self.targets;
        match b {
            Blurred::A => &t.light_a,
            Blurred::B => &t.light_b,
            Blurred::Sog => t.sog.as_ref().map(|s| &s[2]).unwrap_or(&t.light_a),
        }
    }
}

pub(super) fn make_targets(ctx: &Context, scene: &Scene) -> Result<Targets> {
    let q = &scene.quality;
    let (l, s) = (q.light_map, q.shadow_map);
    let light_format = if q.fp32_light_map { vk::Format::R32G32B32A32_SFLOAT } else { LIGHT_MAP_FORMAT };
    let sog = if q.kernel == crate::scene::KernelKind::Sog {
        let img = |n: &str| Image::new(ctx, n, ImageKind::ColorTarget, light_format, l, l);
        Some(Box::new([
            img("dermis.sog.numerator")?,
            img("dermis.sog.gaussian")?,
            img("dermis.sog.out")?,
            img("dermis.sog.denominator")?,
        ]))
    } else {
        None
    };
    Ok(Targets {
        sog,
        shadow: {
            let img = Image::new(ctx, "dermis.shadow_map", ImageKind::Depth, DEPTH_FORMAT, s, s)?;
            // Valid (unshadowed) for frames that skip the shadow pass.
            gpu::fill_depth(ctx, &img, 1.0, Access::FragmentSampled)?;
            img
        },
        translucent_shadow: {
            let img =
                Image::new(ctx, "dermis.translucent_shadow", ImageKind::ColorTarget, TRANSLUCENT_SHADOW_FORMAT, s, s)?;
            // Valid (nothing absorbed) for frames without translucent casters.
            gpu::fill(ctx, &img, TRANSLUCENT_CLEAR, Access::FragmentSampled)?;
            img
        },
        light_a: Image::new(ctx, "dermis.light_map.a", ImageKind::ColorTarget, light_format, l, l)?,
        light_b: Image::new(ctx, "dermis.light_map.b", ImageKind::ColorTarget, light_format, l, l)?,
        stretch: Image::new(ctx, "dermis.stretch_map", ImageKind::ColorTarget, STRETCH_FORMAT, l, l)?,
        surface_position: Image::new(ctx, "dermis.surface_position", ImageKind::ColorTarget, SURFACE_FORMAT, l, l)?,
        surface_normal: Image::new(ctx, "dermis.surface_normal", ImageKind::ColorTarget, SURFACE_FORMAT, l, l)?,
        cull_depth: Image::new(ctx, "dermis.cull_depth", ImageKind::Depth, DEPTH_FORMAT, l, l)?,
        cull_depth_blur: Image::new(ctx, "dermis.cull_depth.blur", ImageKind::Depth, DEPTH_FORMAT, l, l)?,
        coverage_depth: Image::new(ctx, "dermis.coverage_depth", ImageKind::Depth, DEPTH_FORMAT, l, l)?,
    })
}

impl Renderer {
    /// The depth a texture-space pass tests to skip texels under `skip`: the culling depth
    /// of the lighting's margin, or with `blur` the blur's; the coverage depth for the
    /// gutter alone; none when every texel runs.
    pub(super) fn skip_depth(&self, skip: TextureSkip, blur: bool) -> Option<&Image> {
        let t = &self.targets;
        match skip {
            TextureSkip::Culled if blur => Some(&t.cull_depth_blur),
            TextureSkip::Culled => Some(&t.cull_depth),
            TextureSkip::Gutter => Some(&t.coverage_depth),
            TextureSkip::Nothing => None,
        }
    }

    /// What the blur reads and writes, with the tap table in `taps`, skipping what `skip`
    /// says.
    pub(super) fn blur_targets<'a>(&'a self, taps: &'a Buffer, skip: TextureSkip) -> BlurTargets<'a> {
        let t = &self.targets;
        BlurTargets {
            light_a: &t.light_a,
            light_b: &t.light_b,
            stretch: &t.stretch,
            kernel_size_map: &self.material.kernel_size_map,
            skip: self.skip_depth(skip, true),
            taps,
        }
    }
}
