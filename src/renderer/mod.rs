//! The renderer: owns the passes, the scene's GPU resources and the frame targets, and
//! records a whole frame. Above `passes`, below the scene loader and the CLI.

mod dump;
pub mod plan;
pub mod uniforms;

use std::path::Path;

use ash::vk;

use crate::error::{Error, Result};
use crate::gpu::{self, Access, Buffer, Cmd, Context, Image, ImageKind, MemoryLocation, TimestampPool};
use crate::kernel::{taps, MAX_TAPS};
use crate::passes::blur::{BlurPass, BlurPush, BlurSettings, BlurTargets};
use crate::passes::final_pass::{FinalPass, FinalVariant, MaterialImages};
use crate::passes::inspect::{Colouring, InspectPass};
use crate::passes::shadow::{ShadowPass, TranslucentCaster, TRANSLUCENT_CLEAR, TRANSLUCENT_SHADOW_FORMAT};
use crate::passes::sum_of_gaussians::{SogTargets, SumOfGaussiansPass};
use crate::passes::texture_lighting::{LightMapTargets, TextureLightingPass};
use crate::passes::{GpuMesh, Samplers, COLOR_FORMAT, DEPTH_FORMAT, LIGHT_MAP_FORMAT, STRETCH_FORMAT};
use crate::scene::{Scene, TexelFormat, TextureData};
pub use plan::{FramePlan, PlanState};
pub use uniforms::{cull_reach, CullTests, FrameUniforms};

/// Background of the final image.
pub const CLEAR_COLOR: [f32; 4] = [0.02, 0.02, 0.025, 1.0];

/// Blur radius at texels outside the mesh: far enough for the taps to reach a covered
/// neighbour, so that each pass grows the dilated border by about this much.
pub const GUTTER_RADIUS_TEXELS: f32 = 1.5;

/// What a frame runs, beyond the scene's quality settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameOptions {
    /// Early-Z tests used when the scene's `quality.culling` is on.
    pub cull: CullTests,
    /// Final-pass variant (effects the caller asks for; the plan may still turn the rim off).
    pub variant: FinalVariant,
    /// Run every pass and variant, whatever the plan would skip (for comparisons).
    pub force_full: bool,
}

impl Default for FrameOptions {
    fn default() -> Self {
        FrameOptions {
            cull: CullTests::default(),
            variant: FinalVariant { specular: true, rim: true, specular_only: false },
            force_full: false,
        }
    }
}

/// GPU time of each pass of one frame, in milliseconds, from timestamp queries, and the
/// plan that decided which passes ran. Skipped passes are absent.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTimings {
    /// (pass name, milliseconds), in execution order.
    pub passes: Vec<(String, f64)>,
    /// Why each pass ran or not.
    pub plan: FramePlan,
}

impl FrameTimings {
    /// The whole frame.
    pub fn total_ms(&self) -> f64 {
        self.passes.iter().map(|p| p.1).sum()
    }
    /// Sum over passes whose name starts with `prefix`.
    pub fn sum(&self, prefix: &str) -> f64 {
        self.passes.iter().filter(|p| p.0.starts_with(prefix)).map(|p| p.1).sum()
    }
}

/// An intermediate or final image of a frame, for readback and `--dump`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// The key light's shadow map (depth).
    ShadowMap,
    /// The translucent shadow buffer (RGB absorbance, A opaque depth).
    TranslucentShadow,
    /// Ping-pong light map A (the unblurred light map until a second blur pass).
    LightMapA,
    /// Ping-pong light map B.
    LightMapB,
    /// The light map the final pass reads (after the blur).
    Blurred,
    /// UV stretch (world units per texel).
    Stretch,
    /// Texture-space culling depth.
    CullDepth,
    /// The final image (RGBA8, sRGB-encoded).
    Final,
}

/// An intermediate map for [`Renderer::record_map_view`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapView {
    /// The texture-space light map before the blur.
    LightMap,
    /// The light map the final pass reads.
    Blurred,
    /// The key light's shadow map.
    ShadowMap,
    /// The translucent shadow buffer (what the casters let through).
    TranslucentShadow,
    /// The material's kernel-size map.
    KernelSizeMap,
    /// Where the blur runs (green) and where early-Z culls it (red).
    EarlyZMask,
}

impl MapView {
    /// Every map, in the viewer's cycling order.
    pub const ALL: [MapView; 6] = [
        MapView::LightMap,
        MapView::Blurred,
        MapView::ShadowMap,
        MapView::TranslucentShadow,
        MapView::KernelSizeMap,
        MapView::EarlyZMask,
    ];

    /// Its name, in the paper's terms.
    pub fn name(self) -> &'static str {
        match self {
            MapView::LightMap => "light map",
            MapView::Blurred => "blurred light map",
            MapView::ShadowMap => "shadow map",
            MapView::TranslucentShadow => "translucent_shadow",
            MapView::KernelSizeMap => "kernel_size_map",
            MapView::EarlyZMask => "early-Z mask",
        }
    }
}

/// Which image holds the blurred light map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Blurred {
    A,
    B,
    /// The sum-of-Gaussians peer's output.
    Sog,
}

struct Targets {
    /// The peer's scratch, current Gaussian and output (only with `kernel = "sog"`).
    sog: Option<Box<[Image; 3]>>,
    shadow: Image,
    translucent_shadow: Image,
    light_a: Image,
    light_b: Image,
    stretch: Image,
    cull_depth: Image,
}

/// The renderer's own final colour and depth images, for [`Renderer::render`]. Made on the
/// first `render` at the scene's output size; a host that only calls `record` never has them.
struct OwnTarget {
    color: Image,
    depth: Image,
}

impl OwnTarget {
    fn new(ctx: &Context, [w, h]: [u32; 2]) -> Result<Self> {
        Ok(OwnTarget {
            color: Image::new(ctx, "dermis.final.color", ImageKind::ColorTarget, COLOR_FORMAT, w, h)?,
            depth: Image::new(ctx, "dermis.final.depth", ImageKind::Depth, DEPTH_FORMAT, w, h)?,
        })
    }
}

struct GpuMaterial {
    albedo: Image,
    normal: Image,
    specular: Image,
    exponent: Image,
    kernel_size_map: Image,
}

impl GpuMaterial {
    fn upload(ctx: &Context, m: &crate::scene::Material) -> Result<Self> {
        Ok(GpuMaterial {
            albedo: upload(ctx, "dermis.material.albedo", &m.albedo)?,
            normal: upload(ctx, "dermis.material.normal", &m.normal)?,
            specular: upload(ctx, "dermis.material.specular", &m.specular)?,
            exponent: upload(ctx, "dermis.material.exponent", &m.exponent)?,
            kernel_size_map: upload(ctx, "dermis.material.kernel_size_map", &m.kernel_size_map)?,
        })
    }
}

fn upload(ctx: &Context, name: &str, t: &TextureData) -> Result<Image> {
    let format = match t.format {
        TexelFormat::Srgba8 => vk::Format::R8G8B8A8_SRGB,
        TexelFormat::Rgba8 => vk::Format::R8G8B8A8_UNORM,
        TexelFormat::R8 => vk::Format::R8_UNORM,
    };
    gpu::upload_texture(ctx, name, format, t.width, t.height, &t.bytes)
}

/// Renders a [`Scene`]. Create once; call [`Renderer::render`] per frame.
pub struct Renderer {
    ctx: Context,
    samplers: Samplers,
    shadow: ShadowPass,
    lighting: TextureLightingPass,
    blur: BlurPass,
    final_pass: FinalPass,
    inspect: InspectPass,
    mesh: GpuMesh,
    casters: Vec<TranslucentCaster>,
    material: GpuMaterial,
    targets: Targets,
    own: Option<Box<OwnTarget>>,
    /// The size the own target is made at: the scene's output at creation, then the last
    /// `render`'s.
    own_size: [u32; 2],
    /// Ping-pong blur passes over light maps A and B in the last relit frame (0: none; from
    /// 2 on, a pass writes A again, so it no longer holds the unblurred map).
    light_a_blur: u32,
    slots: Vec<FrameSlot>,
    timestamps: TimestampPool,
    /// Frames recorded so far (for deferred deletion).
    frame_counter: u64,
    /// Resources replaced while frames in flight may still use them, with the frame
    /// counter at which they were replaced.
    retired: Vec<(u64, Retired)>,
    result: Blurred,
    sog: SumOfGaussiansPass,
    plan_state: PlanState,
    /// The mesh's bounding sphere.
    bound: (glam::Vec3, f32),
    /// Whether the kernel-size map has any non-zero texel.
    kernel_nonzero: bool,
    /// The packed tap table and the (kernel, taps, seed) it was built for.
    tap_cache: Option<(TapKey, Vec<[f32; 4]>)>,
    /// Quality the targets were made for.
    sizes: (u32, u32, bool, bool),
}

/// What a tap table depends on: (kernel, taps, seed).
type TapKey = (crate::scene::KernelKind, u32, u64);

/// Timestamp queries per frame slot.
const TIMESTAMPS: u32 = 32;

/// What one frame in flight owns: the host writes these while other frames still run.
struct FrameSlot {
    frame: Buffer,
    taps: Buffer,
    /// Names of the passes whose timestamps the last frame in this slot wrote.
    names: Vec<String>,
    plan: Option<FramePlan>,
}

/// A resource whose deletion waits until no frame in flight can use it. The fields are
/// never read: they are held only so that dropping the entry frees them.
#[allow(dead_code)]
enum Retired {
    Targets(Box<Targets>),
    Own(Box<OwnTarget>),
    Mesh(Box<GpuMesh>),
    Material(Box<GpuMaterial>),
}

/// Where a frame's final pass renders.
enum Output<'a> {
    /// The renderer's own colour and depth images.
    Own,
    /// The host's.
    Host(&'a HostTarget),
}

/// A host's render target for [`Renderer::record`]: its colour and depth images, the
/// layouts (as accesses) they are in before and must be in after, and whether dermis
/// clears them. dermis records the transitions; it never creates, owns or destroys them.
#[derive(Clone, Copy, Debug)]
pub struct HostTarget {
    /// Colour image.
    pub color: vk::Image,
    /// A 2-D view of it.
    pub color_view: vk::ImageView,
    /// Its format (any colour-attachment format; the final pass writes sRGB-encoded values,
    /// so use a UNORM format).
    pub color_format: vk::Format,
    /// Depth image (the host's geometry and the head share it).
    pub depth: vk::Image,
    /// A 2-D view of it.
    pub depth_view: vk::ImageView,
    /// Its format (a depth-only format such as D32_SFLOAT).
    pub depth_format: vk::Format,
    /// Size of both.
    pub extent: vk::Extent2D,
    /// The colour image's use before this frame (its layout then) ...
    pub color_before: Access,
    /// ... and the use it is left ready for.
    pub color_after: Access,
    /// The depth image's use before ...
    pub depth_before: Access,
    /// ... and after.
    pub depth_after: Access,
    /// Clear both first (Some) or draw over what the host drew (None).
    pub clear: Option<[f32; 4]>,
}

/// One frame for [`Renderer::record`].
pub struct HostFrame<'a> {
    /// The scene as it is this frame (camera, lights, quality may change every frame).
    pub scene: &'a Scene,
    /// Effects and culling tests.
    pub options: FrameOptions,
    /// The frame-in-flight slot, `< Renderer::slots()`. The host must have waited for the
    /// fence of the last frame recorded in this slot.
    pub slot: usize,
    /// Where to draw.
    pub target: HostTarget,
}

impl Renderer {
    /// Uploads the scene and creates the passes and targets, with one frame slot (for
    /// [`Renderer::render`], which waits for each frame).
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        Self::with_slots(ctx, scene, 1)
    }

    /// As [`Renderer::new`], with `slots` frames in flight for [`Renderer::record`].
    pub fn with_slots(ctx: &Context, scene: &Scene, slots: usize) -> Result<Self> {
        if slots == 0 || slots > 8 {
            return Err(Error::invalid("frame slots", format!("{slots} (1..=8)")));
        }
        validate(scene)?;
        let mesh = upload_mesh(ctx, scene)?;
        let m = &scene.material;
        let material = GpuMaterial::upload(ctx, m)?;
        let targets = make_targets(ctx, scene)?;
        let slots = (0..slots)
            .map(|i| {
                Ok(FrameSlot {
                    frame: Buffer::new(
                        ctx,
                        &format!("dermis.slot{i}.frame_uniforms"),
                        std::mem::size_of::<FrameUniforms>() as u64,
                        vk::BufferUsageFlags::UNIFORM_BUFFER,
                        MemoryLocation::CpuToGpu,
                    )?,
                    taps: Buffer::new(
                        ctx,
                        &format!("dermis.slot{i}.blur_taps"),
                        (MAX_TAPS * 32) as u64,
                        vk::BufferUsageFlags::UNIFORM_BUFFER,
                        MemoryLocation::CpuToGpu,
                    )?,
                    names: vec![],
                    plan: None,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let n_slots = slots.len() as u32;
        Ok(Renderer {
            samplers: Samplers::new(ctx)?,
            shadow: ShadowPass::new(ctx)?,
            lighting: TextureLightingPass::new(ctx)?,
            blur: BlurPass::new(ctx)?,
            final_pass: FinalPass::new(ctx)?,
            inspect: InspectPass::new(ctx),
            casters: scene
                .translucent
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    Ok(TranslucentCaster {
                        mesh: upload_geometry(ctx, &format!("dermis.translucent.{i}"), &t.mesh, 0.0)?,
                        absorbance: t.absorbance().into(),
                    })
                })
                .collect::<Result<Vec<_>>>()?,
            mesh,
            material,
            targets,
            own: None,
            own_size: scene.output,
            light_a_blur: 0,
            slots,
            timestamps: TimestampPool::new(ctx, "dermis.timestamps", TIMESTAMPS * n_slots)?,
            frame_counter: 0,
            retired: vec![],
            result: Blurred::A,
            sog: SumOfGaussiansPass::new(ctx)?,
            plan_state: PlanState::default(),
            bound: scene.mesh.bounding_sphere(),
            kernel_nonzero: m.kernel_size_map.bytes.iter().any(|b| *b > 0),
            tap_cache: None,
            sizes: sizes_of(scene),
            ctx: ctx.clone(),
        })
    }

    /// The context.
    pub fn context(&self) -> &Context {
        &self.ctx
    }

    /// Renders one frame of `scene` (same mesh and material as at creation; lights,
    /// camera, quality and output size may change), waits for it and returns its timings.
    pub fn render(&mut self, scene: &Scene, opts: &FrameOptions) -> Result<FrameTimings> {
        validate(scene)?;
        self.own_target(scene.output)?;
        self.prepare(scene, 0, scene.output[0] as f32 / scene.output[1].max(1) as f32, opts)?;
        let plan = self.slots[0].plan.clone().expect("prepared");
        let settings = self.blur_settings_for(scene, &plan);
        let ctx = self.ctx.clone();
        let in_b = ctx.one_shot(|cmd| self.record_frame(cmd, scene, &settings, &plan, 0, Output::Own))?;
        self.finish(scene, &plan, in_b);
        self.timings(0)
    }

    /// Makes the own target at `size` unless it already is that size (the old one is retired).
    fn own_target(&mut self, size: [u32; 2]) -> Result<()> {
        let size = [size[0].max(1), size[1].max(1)];
        self.own_size = size;
        if self.own.as_ref().map(|o| [o.color.extent.width, o.color.extent.height]) != Some(size) {
            let new = Box::new(OwnTarget::new(&self.ctx, size)?);
            if let Some(old) = self.own.replace(new) {
                self.retired.push((self.frame_counter, Retired::Own(old)));
            }
        }
        Ok(())
    }

    /// Records a whole frame into the host's command buffer, rendering the head into the
    /// host's colour and depth images (see [`HostTarget`] for the layouts). Nothing is
    /// submitted and nothing waits. The host must have waited for the fence of the frame
    /// last recorded in `frame.slot`; resources dermis replaced (after a resize, say) are
    /// freed only once every slot has come round since. Returns the frame's plan.
    pub fn record(&mut self, cmd: &Cmd<'_>, frame: &HostFrame<'_>) -> Result<FramePlan> {
        if frame.slot >= self.slots.len() {
            return Err(Error::invalid("frame slot", format!("{} of {}", frame.slot, self.slots.len())));
        }
        validate(frame.scene)?;
        let e = frame.target.extent;
        self.prepare(frame.scene, frame.slot, e.width as f32 / e.height.max(1) as f32, &frame.options)?;
        let plan = self.slots[frame.slot].plan.clone().expect("prepared");
        let settings = self.blur_settings_for(frame.scene, &plan);
        let in_b = self.record_frame(cmd, frame.scene, &settings, &plan, frame.slot, Output::Host(&frame.target))?;
        self.finish(frame.scene, &plan, in_b);
        Ok(plan)
    }

    /// Number of frame slots.
    pub fn slots(&self) -> usize {
        self.slots.len()
    }

    /// GPU timings of the last frame recorded in `slot`. Call after its fence signalled.
    pub fn timings(&self, slot: usize) -> Result<FrameTimings> {
        let s = &self.slots[slot];
        let plan =
            s.plan.clone().ok_or_else(|| Error::invalid("timings", format!("slot {slot} has recorded no frame")))?;
        let first = slot as u32 * TIMESTAMPS;
        let stamps = self.timestamps.read(first, s.names.len() as u32 + 1)?;
        let period = self.timestamps.period_ns;
        let passes = s
            .names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), stamps[i + 1].saturating_sub(stamps[i]) as f64 * period * 1e-6))
            .collect();
        Ok(FrameTimings { passes, plan })
    }

    /// Replaces the material maps (same mesh). The old images are retired, not destroyed,
    /// until no frame in flight can read them.
    pub fn set_material(&mut self, material: &crate::scene::Material) -> Result<()> {
        let new = GpuMaterial::upload(&self.ctx, material)?;
        let old = std::mem::replace(&mut self.material, new);
        self.retired.push((self.frame_counter, Retired::Material(Box::new(old))));
        self.kernel_nonzero = material.kernel_size_map.bytes.iter().any(|b| *b > 0);
        self.plan_state = PlanState::default();
        Ok(())
    }

    /// Updates sizes and per-slot data and plans the frame.
    fn prepare(&mut self, scene: &Scene, slot: usize, aspect: f32, opts: &FrameOptions) -> Result<()> {
        // Free what no frame in flight can still use: anything retired at least one full
        // round of slots ago (the host waited for each slot's fence before reusing it).
        let n = self.slots.len() as u64;
        let now = self.frame_counter;
        self.retired.retain(|(at, _)| now < at + n);
        let q = &scene.quality;
        if self.mesh.reach != cull_reach(scene) {
            // The culling margin changed: the normal cones (vertex data) depend on it.
            let old = std::mem::replace(&mut self.mesh, upload_mesh(&self.ctx, scene)?);
            self.retired.push((now, Retired::Mesh(Box::new(old))));
            self.plan_state = PlanState::default();
        }
        if self.sizes != sizes_of(scene) {
            let old = std::mem::replace(&mut self.targets, make_targets(&self.ctx, scene)?);
            self.retired.push((now, Retired::Targets(Box::new(old))));
            self.sizes = sizes_of(scene);
            self.plan_state = PlanState::default();
        }
        let plan =
            plan::plan(scene, &self.plan_state, opts.variant, self.bound, self.kernel_nonzero, opts.force_full, aspect);
        let uniforms = FrameUniforms::new(scene, &opts.cull, q.shadow_map, aspect, self.bound);
        self.slots[slot].frame.write(0, bytemuck::bytes_of(&uniforms))?;
        // The tap table depends only on (kernel, taps, seed): rebuilt when those change.
        let key = (q.kernel, q.blur_taps, q.seed);
        if self.tap_cache.as_ref().map(|c| c.0) != Some(key) {
            self.tap_cache = Some((key, taps::pack(&taps::table(q), MAX_TAPS)));
        }
        let packed = &self.tap_cache.as_ref().expect("filled above").1;
        let s = &mut self.slots[slot];
        s.taps.write(0, bytemuck::cast_slice(packed))?;
        s.plan = Some(plan);
        s.names.clear();
        Ok(())
    }

    fn blur_settings_for(&self, scene: &Scene, plan: &FramePlan) -> BlurSettings {
        let mut settings = blur_settings(scene);
        settings.passes = plan.blur_passes;
        settings.culling = plan.cull_blur;
        settings
    }

    fn finish(&mut self, scene: &Scene, plan: &FramePlan, in_b: Blurred) {
        if plan.lighting {
            self.result = in_b;
            self.plan_state.last = Some((plan::LightMapKey::new(scene, plan.lighting_variant), scene.camera));
            self.plan_state.complete = !plan.cull_blur;
            // The sum-of-Gaussians peer reads A once and writes its own images.
            let peer = scene.quality.kernel == crate::scene::KernelKind::Sog;
            self.light_a_blur = if peer { plan.blur_passes.min(1) } else { plan.blur_passes };
        }
        self.frame_counter += 1;
    }

    /// The plan the next [`Renderer::render`] of `scene` would follow.
    pub fn plan(&self, scene: &Scene, opts: &FrameOptions) -> FramePlan {
        let aspect = scene.output[0] as f32 / scene.output[1].max(1) as f32;
        plan::plan(scene, &self.plan_state, opts.variant, self.bound, self.kernel_nonzero, opts.force_full, aspect)
    }

    /// Records the passes `plan` asks for; each writes a timestamp after it, so a skipped
    /// pass is absent from the timings. Returns where the blurred map is.
    fn record_frame(
        &mut self,
        cmd: &Cmd<'_>,
        scene: &Scene,
        blur: &BlurSettings,
        plan: &FramePlan,
        slot: usize,
        output: Output<'_>,
    ) -> Result<Blurred> {
        let mut names = std::mem::take(&mut self.slots[slot].names);
        let r = self.record_passes(cmd, scene, blur, plan, slot, output, &mut names);
        self.slots[slot].names = names;
        r
    }

    #[allow(clippy::too_many_arguments)]
    fn record_passes(
        &self,
        cmd: &Cmd<'_>,
        scene: &Scene,
        blur: &BlurSettings,
        plan: &FramePlan,
        slot: usize,
        output: Output<'_>,
        names: &mut Vec<String>,
    ) -> Result<Blurred> {
        let t = &self.targets;
        let ts = &self.timestamps;
        let frame_ubo = &self.slots[slot].frame;
        let taps_ubo = &self.slots[slot].taps;
        let base = slot as u32 * TIMESTAMPS;
        cmd.reset_queries(ts, base, TIMESTAMPS);
        cmd.timestamp(ts, base, vk::PipelineStageFlags2::TOP_OF_PIPE);
        let mark = |name: &str, names: &mut Vec<String>| {
            names.push(name.to_string());
            cmd.timestamp(ts, base + names.len() as u32, vk::PipelineStageFlags2::ALL_COMMANDS);
        };
        if plan.shadow {
            let casters: &[TranslucentCaster] = if plan.translucent_shadow { &self.casters } else { &[] };
            self.shadow.record(
                cmd,
                &t.shadow,
                &t.translucent_shadow,
                &self.mesh,
                casters,
                frame_ubo,
                scene.quality.pcf_radius,
            );
            mark("shadow", names);
        }
        let mut in_b = self.result;
        if plan.lighting {
            self.lighting.record(
                cmd,
                &LightMapTargets {
                    light_a: &t.light_a,
                    light_b: &t.light_b,
                    stretch: &t.stretch,
                    depth: &t.cull_depth,
                },
                &t.shadow,
                &t.translucent_shadow,
                &self.samplers,
                &self.mesh,
                frame_ubo,
                scene.quality.dilate.blurs_gutter(),
                plan.lighting_variant,
            )?;
            mark("texture_lighting", names);
            let targets = BlurTargets {
                light_a: &t.light_a,
                light_b: &t.light_b,
                light_b_state: Access::ColorAttachment,
                stretch: &t.stretch,
                kernel_size_map: &self.material.kernel_size_map,
                depth: &t.cull_depth,
                taps: taps_ubo,
            };
            let peer = scene.quality.kernel == crate::scene::KernelKind::Sog && blur.passes > 0;
            if peer {
                // With 0 passes this records only the transitions that leave both maps sampled.
                let none = BlurSettings { passes: 0, ..*blur };
                self.blur.record(cmd, &targets, &self.samplers, &none, |_| {})?;
                let sog = t.sog.as_ref().expect("sog targets exist with kernel = sog");
                self.sog.record(
                    cmd,
                    &SogTargets {
                        light: &t.light_a,
                        tmp: &sog[0],
                        g: &sog[1],
                        out: &sog[2],
                        stretch: &t.stretch,
                        kernel_size_map: &self.material.kernel_size_map,
                    },
                    &self.samplers,
                    scene.quality.blur_taps,
                    scene.mm_per_unit,
                )?;
                mark("blur.sog", names);
                in_b = Blurred::Sog;
            } else {
                // With 0 passes this records only the transitions that leave both maps sampled.
                let b = self.blur.record(cmd, &targets, &self.samplers, blur, |p| mark(&format!("blur.{p}"), names))?;
                in_b = if b { Blurred::B } else { Blurred::A };
            }
        }
        let light = self.blurred_image(in_b);
        let material = MaterialImages {
            albedo: &self.material.albedo,
            normal: &self.material.normal,
            specular: &self.material.specular,
            exponent: &self.material.exponent,
        };
        // The renderer's own target is just another target, with dermis's layouts.
        let own;
        let h = match output {
            Output::Host(h) => h,
            Output::Own => {
                let o = self.own.as_ref().expect("render() makes the own target first");
                own = HostTarget {
                    color: o.color.raw(),
                    color_view: o.color.view(),
                    color_format: COLOR_FORMAT,
                    depth: o.depth.raw(),
                    depth_view: o.depth.view(),
                    depth_format: DEPTH_FORMAT,
                    extent: o.color.extent,
                    color_before: Access::Discard,
                    color_after: Access::FragmentSampled,
                    depth_before: Access::Discard,
                    depth_after: Access::FragmentSampled,
                    clear: Some(CLEAR_COLOR),
                };
                &own
            }
        };
        let (color_aspect, depth_aspect) = (vk::ImageAspectFlags::COLOR, vk::ImageAspectFlags::DEPTH);
        cmd.host_image_barrier(h.color, color_aspect, h.color_before, Access::ColorAttachment);
        cmd.host_image_barrier(h.depth, depth_aspect, h.depth_before, Access::DepthAttachment);
        self.final_pass.record(
            cmd,
            h.extent,
            (h.color_view, h.color_format),
            (h.depth_view, h.depth_format),
            h.clear,
            light,
            &material,
            &self.samplers,
            &self.mesh,
            frame_ubo,
            plan.final_variant,
            plan.draw,
        )?;
        cmd.host_image_barrier(h.color, color_aspect, Access::ColorAttachment, h.color_after);
        cmd.host_image_barrier(h.depth, depth_aspect, Access::DepthAttachment, h.depth_after);
        mark("final", names);
        Ok(in_b)
    }

    /// Records, after a frame recorded with [`Renderer::record`] in the same command buffer,
    /// a full-screen view of one of its intermediate maps into the host's colour image (its
    /// depth image is not touched). Returns a caption saying what the image shows.
    pub fn record_map_view(&self, cmd: &Cmd<'_>, map: MapView, scene: &Scene, target: &HostTarget) -> Result<String> {
        let t = &self.targets;
        let white = light_map_white(scene);
        let (img, colouring, caption): (&Image, _, String) = match map {
            MapView::LightMap => {
                // The ping-pong blur writes light map A again from its second pass on.
                let caption = match self.light_a_blur {
                    0 => "light map (no blur ran)".to_string(),
                    1 => "light map, before the blur".to_string(),
                    n => format!("light map: overwritten by the {n}-pass ping-pong blur (one pass keeps it)"),
                };
                (&t.light_a, Colouring::LightMap { white }, caption)
            }
            MapView::Blurred => (self.blurred_image(self.result), Colouring::LightMap { white }, map.name().into()),
            MapView::ShadowMap => (&t.shadow, Colouring::Depth, map.name().into()),
            MapView::TranslucentShadow => (&t.translucent_shadow, Colouring::Absorbance, map.name().into()),
            MapView::KernelSizeMap => (&self.material.kernel_size_map, Colouring::Scalar, map.name().into()),
            MapView::EarlyZMask => (
                &t.cull_depth,
                Colouring::EarlyZMask,
                if scene.quality.culling {
                    "early-Z mask: green the blur runs, red culled".into()
                } else {
                    "early-Z mask: what culling would skip (off: the blur runs everywhere)".into()
                },
            ),
        };
        let color_aspect = vk::ImageAspectFlags::COLOR;
        cmd.host_image_barrier(target.color, color_aspect, target.color_before, Access::ColorAttachment);
        let depth_map = map == MapView::EarlyZMask;
        if depth_map {
            cmd.barriers(&[gpu::Transition {
                image: img,
                from: Access::DepthTestReadOnly,
                to: Access::FragmentSampled,
            }]);
        }
        self.inspect.record(
            cmd,
            (target.color_view, target.color_format),
            target.extent,
            img,
            colouring,
            &self.samplers,
        )?;
        if depth_map {
            cmd.barriers(&[gpu::Transition {
                image: img,
                from: Access::FragmentSampled,
                to: Access::DepthTestReadOnly,
            }]);
        }
        cmd.host_image_barrier(target.color, color_aspect, Access::ColorAttachment, target.color_after);
        Ok(caption)
    }

    /// Re-runs only the blur of the last frame with `settings` and returns its GPU time in
    /// milliseconds (benchmarks). The culling depth is the last frame's, so the view is the
    /// last frame's too.
    pub fn time_blur(&mut self, settings: &BlurSettings, taps: u32, seed: u64) -> Result<f64> {
        let table = taps::poisson_disc(taps as usize, seed);
        self.time_blur_with(settings, &table)
    }

    /// As [`Renderer::time_blur`], with a given tap table.
    pub fn time_blur_with(&mut self, settings: &BlurSettings, table: &[taps::Tap]) -> Result<f64> {
        self.slots[0].taps.write(0, bytemuck::cast_slice(&taps::pack(table, MAX_TAPS)))?;
        let t = &self.targets;
        let ts = &self.timestamps;
        let taps_ubo = &self.slots[0].taps;
        let in_b = self.ctx.one_shot(|cmd| {
            cmd.reset_queries(ts, 0, 2);
            cmd.timestamp(ts, 0, vk::PipelineStageFlags2::TOP_OF_PIPE);
            let targets = BlurTargets {
                light_a: &t.light_a,
                light_b: &t.light_b,
                light_b_state: Access::FragmentSampled,
                stretch: &t.stretch,
                kernel_size_map: &self.material.kernel_size_map,
                depth: &t.cull_depth,
                taps: taps_ubo,
            };
            let r = self.blur.record(cmd, &targets, &self.samplers, settings, |_| {})?;
            cmd.timestamp(ts, 1, vk::PipelineStageFlags2::ALL_COMMANDS);
            Ok(r)
        })?;
        self.result = if in_b { Blurred::B } else { Blurred::A };
        self.light_a_blur = settings.passes;
        // The blurred map now is this blur's, not the last frame's.
        self.plan_state = PlanState::default();
        let s = self.timestamps.read(0, 2)?;
        Ok(s[1].saturating_sub(s[0]) as f64 * self.timestamps.period_ns * 1e-6)
    }

    /// Of the texels the mesh covers, the fraction the blur culls in the last frame.
    pub fn culled_fraction(&self) -> Result<f64> {
        let (_, _, _, depth) = self.read(Target::CullDepth)?;
        let (mut covered, mut culled) = (0usize, 0usize);
        // The lighting pass writes z in [0.01, 0.99] on covered texels; the clear is 0 or 1.
        for z in depth.iter().filter(|z| **z > 0.0 && **z < 1.0) {
            covered += 1;
            culled += (*z >= crate::passes::texture_lighting::CULL_TEST_Z) as usize;
        }
        Ok(culled as f64 / covered.max(1) as f64)
    }

    /// Fills every colour target with NaN (tests: whatever a pass fails to write shows).
    pub fn poison_targets(&mut self) -> Result<()> {
        // The final image too: made now at the output size the next `render` will use.
        self.own_target(self.own_size)?;
        let t = &self.targets;
        let own = self.own.as_ref().map(|o| &o.color);
        for img in [&t.light_a, &t.light_b, &t.stretch].into_iter().chain(own) {
            gpu::poison(&self.ctx, img, f32::NAN, Access::FragmentSampled)?;
        }
        self.plan_state = PlanState::default();
        Ok(())
    }

    /// Reads a target of the last frame back as f32 channels (top row first).
    pub fn read(&self, target: Target) -> Result<(u32, u32, usize, Vec<f32>)> {
        let t = &self.targets;
        let (img, access) = match target {
            Target::ShadowMap => (&t.shadow, Access::FragmentSampled),
            Target::TranslucentShadow => (&t.translucent_shadow, Access::FragmentSampled),
            Target::LightMapA => (&t.light_a, Access::FragmentSampled),
            Target::LightMapB => (&t.light_b, Access::FragmentSampled),
            Target::Blurred => (self.blurred_image(self.result), Access::FragmentSampled),
            Target::Stretch => (&t.stretch, Access::FragmentSampled),
            Target::CullDepth => (&t.cull_depth, Access::DepthTestReadOnly),
            Target::Final => match &self.own {
                Some(o) => (&o.color, Access::FragmentSampled),
                None => {
                    return Err(Error::invalid(
                        "read",
                        "the final image exists after Renderer::render (record draws into the host's)",
                    ))
                }
            },
        };
        let (_, ch) = gpu::format_info(img.format).expect("dermis formats are known");
        let data = gpu::read_image(&self.ctx, img, access)?;
        Ok((img.extent.width, img.extent.height, ch, data))
    }

    /// Reads the final image as RGBA8.
    pub fn read_final_rgba8(&self) -> Result<(u32, u32, Vec<u8>)> {
        let (w, h, _, d) = self.read(Target::Final)?;
        Ok((w, h, d.iter().map(|v| crate::color::unorm8(*v)).collect()))
    }

    /// Writes the final image to `path` as a PNG, atomically (temporary file, then rename).
    pub fn save_final_png(&self, path: &Path) -> Result<()> {
        let (w, h, px) = self.read_final_rgba8()?;
        save_png_atomic(path, w, h, image::ColorType::Rgba8, &px)
    }
}

/// The checks a scene file gets ([`Scene::validate`]), for scenes built or changed in code:
/// API users get the same errors, and no setting reaches a shader out of its range (a
/// `blur_taps` past `MAX_TAPS` would read past the tap table).
fn validate(scene: &Scene) -> Result<()> {
    let problems = scene.validate();
    if problems.is_empty() {
        Ok(())
    } else {
        Err(Error::invalid("scene", crate::scene::format_problems(&problems)))
    }
}

/// The irradiance shown as white when a light map is displayed (`--dump`, the map view):
/// every light's brightest channel, summed.
fn light_map_white(scene: &Scene) -> f32 {
    scene.lights.iter().map(|l| l.radiance.max_element()).sum::<f32>().max(1e-6)
}

/// The blur settings a scene asks for.
pub fn blur_settings(scene: &Scene) -> BlurSettings {
    let q = &scene.quality;
    let passes = q.blur_passes;
    // Variances add over passes: each pass uses radius / sqrt(passes) so the total blur
    // radius does not depend on the pass count.
    // The profile-matched kernel's offsets are in mm already (its scale is the kernel size).
    let radius = match q.kernel {
        crate::scene::KernelKind::Uniform => scene.material.max_radius_mm,
        crate::scene::KernelKind::Profile | crate::scene::KernelKind::Sog => 1.0,
    };
    let per_pass = if passes > 0 { radius / (passes as f32).sqrt() } else { 0.0 };
    BlurSettings {
        passes,
        dilate: q.dilate,
        culling: q.culling,
        push: BlurPush {
            inv_size: [1.0 / q.light_map as f32; 2],
            radius_mm: per_pass,
            mm_per_unit: scene.mm_per_unit,
            tap_count: q.blur_taps as i32,
            max_radius_texels: (q.light_map as f32 * 0.125).max(1.0),
            gutter_radius_texels: GUTTER_RADIUS_TEXELS,
        },
    }
}

/// Writes a PNG through a temporary file in the same folder, then renames it, so an
/// existing file is never left half-written.
pub fn save_png_atomic(path: &Path, w: u32, h: u32, ct: image::ColorType, px: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let tmp =
        dir.join(format!(".{}.tmp-{}", path.file_name().and_then(|n| n.to_str()).unwrap_or("out"), std::process::id()));
    image::save_buffer_with_format(&tmp, px, w, h, ct, image::ImageFormat::Png).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::asset(path, e)
    })?;
    std::fs::rename(&tmp, path).map_err(|e| Error::Io { path: path.to_path_buf(), source: e })
}

fn upload_mesh(ctx: &Context, scene: &Scene) -> Result<GpuMesh> {
    upload_geometry(ctx, "dermis.mesh", &scene.mesh, cull_reach(scene))
}

/// Uploads a mesh; its normal cones are grown by `reach` (the back-face test's margin).
fn upload_geometry(ctx: &Context, name: &str, m: &crate::scene::Mesh, reach: f32) -> Result<GpuMesh> {
    if m.indices.is_empty() {
        return Err(Error::invalid("mesh", format!("{name}: no triangles")));
    }
    let mut vertices = m.vertices.clone();
    for (v, c) in vertices.iter_mut().zip(m.normal_cones(reach)) {
        v.cone = c;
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
fn sizes_of(scene: &Scene) -> (u32, u32, bool, bool) {
    let q = &scene.quality;
    (q.light_map, q.shadow_map, q.kernel == crate::scene::KernelKind::Sog, q.fp32_light_map)
}

impl Renderer {
    fn blurred_image(&self, b: Blurred) -> &Image {
        let t = &self.targets;
        match b {
            Blurred::A => &t.light_a,
            Blurred::B => &t.light_b,
            Blurred::Sog => t.sog.as_ref().map(|s| &s[2]).unwrap_or(&t.light_a),
        }
    }
}

fn make_targets(ctx: &Context, scene: &Scene) -> Result<Targets> {
    let q = &scene.quality;
    let (l, s) = (q.light_map, q.shadow_map);
    let light_format = if q.fp32_light_map { vk::Format::R32G32B32A32_SFLOAT } else { LIGHT_MAP_FORMAT };
    let sog = if q.kernel == crate::scene::KernelKind::Sog {
        let img = |n: &str| Image::new(ctx, n, ImageKind::ColorTarget, light_format, l, l);
        Some(Box::new([img("dermis.sog.tmp")?, img("dermis.sog.gaussian")?, img("dermis.sog.out")?]))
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
        cull_depth: Image::new(ctx, "dermis.cull_depth", ImageKind::Depth, DEPTH_FORMAT, l, l)?,
    })
}
