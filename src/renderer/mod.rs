//! The renderer: owns the passes, the scene's GPU resources and the frame targets, and
//! records a whole frame. Above `passes`, `kernel` and the scene; below the viewer and the CLI.

#[cfg(feature = "lab")]
mod dump;
mod frame;
mod host;
#[cfg(feature = "lab")]
mod lab;
mod map_view;
pub mod plan;
mod readback;
mod targets;
pub mod uniforms;

use ash::vk;

use crate::error::{Error, Result};
use crate::gpu::{Buffer, Cmd, Context, MemoryLocation, TimestampPool};
pub use crate::image_io::save_png_atomic;
use crate::kernel::MAX_TAPS;
use crate::passes::blur::BlurPass;
use crate::passes::final_pass::{FinalPass, FinalVariant};
use crate::passes::inspect::InspectPass;
use crate::passes::screen_space::{ScreenSpacePass, ScreenTargets};
use crate::passes::shadow::{ShadowPass, TranslucentCaster};
use crate::passes::sum_of_gaussians::SumOfGaussiansPass;
use crate::passes::texture_lighting::TextureLightingPass;
use crate::passes::{GpuMesh, Samplers};
use crate::scene::Scene;
pub use frame::{blur_settings, screen_push};
use host::Output;
pub use host::{DepthConvention, HostCamera, HostFrame, HostTarget, OutputEncoding};
#[cfg(feature = "lab")]
pub use lab::CullCounts;
pub use map_view::MapView;
pub use plan::{BlurPath, FramePlan, PlanState, TextureSkip};
#[cfg(feature = "lab")]
pub use readback::Target;
use targets::{make_targets, sizes_of, upload_geometry, upload_mesh, Blurred, GpuMaterial, OwnTarget, Targets};
pub use uniforms::{cull_reach, CullReach, CullTests, FrameUniforms, View};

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
    /// Draw the mesh's depth first and shade it with an EQUAL test, so that the final
    /// pass shades each covered pixel once (default). False shades every fragment that
    /// passes the depth test when it is drawn, as a single pass does: for comparisons.
    pub depth_prepass: bool,
}

impl Default for FrameOptions {
    fn default() -> Self {
        FrameOptions {
            cull: CullTests::default(),
            variant: FinalVariant { specular: true, rim: true, specular_only: false },
            force_full: false,
            depth_prepass: true,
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
    screen: ScreenSpacePass,
    /// The screen-space diffusion's targets, at the last screen frame's output size.
    screen_targets: Option<Box<ScreenTargets>>,
    /// The packed screen-space kernel and the tap count it was built for.
    screen_tap_cache: Option<(u32, Vec<[f32; 4]>)>,
    plan_state: PlanState,
    /// The camera of the frame being recorded (or last recorded).
    view: View,
    /// The culling depth's key of the frame being recorded, when it draws that depth.
    cull_key: Option<plan::CullDepthKey>,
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
    /// The screen-space diffusion's 1-D kernel.
    screen_taps: Buffer,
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
    Screen(Box<ScreenTargets>),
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
                    screen_taps: Buffer::new(
                        ctx,
                        &format!("dermis.slot{i}.screen_taps"),
                        (crate::shader_constants::MAX_SCREEN_TAPS * 32) as u64,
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
            final_pass: FinalPass::new(ctx, crate::passes::final_pass::SceneConstants::of(scene))?,
            inspect: InspectPass::new(ctx),
            casters: scene
                .translucent
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    Ok(TranslucentCaster {
                        mesh: upload_geometry(ctx, &format!("dermis.translucent.{i}"), &t.mesh, CullReach::default())?,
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
            screen: ScreenSpacePass::new(ctx),
            screen_targets: None,
            screen_tap_cache: None,
            plan_state: PlanState::default(),
            cull_key: None,
            view: View::of_camera(&scene.camera, scene.output[0] as f32 / scene.output[1].max(1) as f32),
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
        let plan = self.prepare(scene, 0, scene.output, None, opts)?;
        let ctx = self.ctx.clone();
        let in_b = ctx.one_shot(|cmd| self.record_frame(cmd, scene, &plan, 0, Output::Own))?;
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
        let e = frame.target.extent();
        if frame.scene.quality.diffusion == crate::scene::Diffusion::Screen
            && (frame.target.convention() != DepthConvention::Standard
                || frame.target.output_encoding() != OutputEncoding::Display)
        {
            return Err(Error::invalid(
                "host target",
                "the screen-space diffusion writes display values with standard depth; a reverse-Z or \
                 non-display target needs the texture-space diffusion",
            ));
        }
        let plan = self.prepare(frame.scene, frame.slot, [e.width, e.height], frame.camera.as_ref(), &frame.options)?;
        let in_b = self.record_frame(cmd, frame.scene, &plan, frame.slot, Output::Host(&frame.target))?;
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
        let problems = material.validate();
        if !problems.is_empty() {
            return Err(Error::invalid("material", crate::scene::format_problems(&problems)));
        }
        let new = GpuMaterial::upload(&self.ctx, material)?;
        let old = std::mem::replace(&mut self.material, new);
        self.retired.push((self.frame_counter, Retired::Material(Box::new(old))));
        self.kernel_nonzero = material.kernel_size_map.bytes.iter().any(|b| *b > 0);
        self.plan_state = PlanState::default();
        Ok(())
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
