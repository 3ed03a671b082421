//! Texture-space skin (dermis) inside a Bevy 0.19 app.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_dermis::{DermisCamera, DermisPlugin, DermisSkin};
//!
//! let scene = dermis::Scene::builtin_default().unwrap();
//! let mut app = App::new();
//! // Before DefaultPlugins: it opens Bevy's device with what dermis needs.
//! app.add_plugins(DermisPlugin::default()).add_plugins(DefaultPlugins);
//! app.add_systems(Startup, move |mut commands: Commands, mut meshes: ResMut<Assets<Mesh>>| {
//!     commands.spawn((
//!         Mesh3d(meshes.add(bevy_dermis::convert::bevy_mesh(&scene.mesh))),
//!         DermisSkin::from_scene(&scene),
//!         Transform::from_scale(Vec3::splat(0.045)), // the built-in head's 45 mm units, in metres
//!     ));
//!     commands.spawn((Camera3d::default(), Msaa::Off, DermisCamera, Transform::from_xyz(0.0, 0.0, 0.6)));
//!     commands.spawn((DirectionalLight::default(), Transform::from_xyz(1.0, 1.0, 1.0).looking_at(Vec3::ZERO, Vec3::Y)));
//! });
//! app.run();
//! ```
//!
//! What happens each frame:
//! - **Extract:** the first [`DermisSkin`] entity's mesh (converted once per mesh asset,
//!   [`convert::dermis_mesh`]) and transform, Bevy's directional and spot lights
//!   ([`convert::dermis_lights`]), and the cameras marked [`DermisCamera`].
//! - **Prepare** (an exclusive render-world system, so nothing else submits meanwhile):
//!   dermis's context on Bevy's device and the renderer, made once; uploads happen only here.
//! - **Draw**, in each marked camera's `Core3d` schedule between the opaque and the
//!   transparent pass: the whole dermis frame (shadow, texture-space lighting, blur, final pass)
//!   into Bevy's view target and depth, reverse-Z, with Bevy's own view and projection, on a
//!   command buffer of its own that Bevy submits in order.
//!
//! Where the device lacks dermis's needs, or a camera has MSAA on, the plugin logs why and
//! draws nothing; the app runs on. [`DermisStatus`] says what it did.

pub mod convert;
pub mod headless;
mod vulkan;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use ash::vk;
use bevy::asset::AssetId;
use bevy::camera::visibility::InheritedVisibility;
use bevy::core_pipeline::core_3d::{main_opaque_pass_3d, main_transparent_pass_3d};
use bevy::core_pipeline::{Core3d, Core3dSystems};
use bevy::light::{DirectionalLight, SpotLight};
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::renderer::raw_vulkan_init::{AdditionalVulkanFeatures, RawVulkanInitSettings};
use bevy::render::renderer::{RenderAdapter, RenderContext, RenderDevice, ViewQuery};
use bevy::render::sync_world::RenderEntity;
use bevy::render::view::{ExtractedView, ViewDepthTexture, ViewTarget};
use bevy::render::{Extract, ExtractSchedule, Render, RenderApp, RenderSystems};
use convert::HostLight;
use dermis::gpu::Access;
use dermis::renderer::{DepthConvention, FramePlan, HostCamera, HostFrame, HostTarget};
use dermis::scene::{Material, Quality};
use dermis::{Context, FrameOptions, FrameTimings, Renderer, Scene};
use log::{error, warn};

pub use dermis;

/// The plugin. Add it **before** `DefaultPlugins`: Bevy opens its device while
/// `RenderPlugin` builds, and the plugin's hook must be in place by then.
#[derive(Clone, Copy, Debug)]
pub struct DermisPlugin {
    /// Frames in flight dermis keeps per-frame data for (Bevy's pipelined rendering has up
    /// to 3). A slot still in flight is waited for before it is reused.
    pub slots: usize,
}

impl Default for DermisPlugin {
    fn default() -> Self {
        DermisPlugin { slots: 3 }
    }
}

/// Marks a `Mesh3d` entity as skin, with its dermis material. The entity should carry no
/// `MeshMaterial3d`: dermis draws it, not Bevy's PBR. Its mesh needs normals and `UV_0`
/// (and `UV_1` for a diffusion atlas of its own), and must keep its CPU copy
/// (`RenderAssetUsages::MAIN_WORLD`).
#[derive(Component, Clone)]
#[require(Transform, Visibility)]
pub struct DermisSkin {
    /// The maps and constants; `None` is a constant default skin, with the geometry map
    /// baked from the mesh when it first arrives.
    pub material: Option<Arc<Material>>,
    /// Light-map size, blur and shadow knobs.
    pub quality: Quality,
    /// Millimetres per Bevy world unit (1000: Bevy's metre). The entity's scale is folded in:
    /// a mesh unit is `mm_per_world_unit × scale` millimetres.
    pub mm_per_world_unit: f32,
    /// Effects and culling tests.
    pub options: FrameOptions,
}

impl Default for DermisSkin {
    fn default() -> Self {
        DermisSkin {
            material: None,
            quality: Quality::default(),
            mm_per_world_unit: 1000.0,
            options: FrameOptions::default(),
        }
    }
}

impl DermisSkin {
    /// The material and quality of a dermis scene (for its mesh, through
    /// [`convert::bevy_mesh`]).
    pub fn from_scene(scene: &Scene) -> Self {
        DermisSkin { material: Some(Arc::new(scene.material.clone())), quality: scene.quality, ..Default::default() }
    }
}

/// Marks a 3-D camera that draws skin. It needs `Msaa::Off` (dermis draws single-sampled).
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct DermisCamera;

/// What the plugin is doing, shared between the worlds (a main-world resource).
#[derive(Resource, Clone, Default)]
pub struct DermisStatus(pub Arc<Mutex<Status>>);

impl DermisStatus {
    /// A copy of the status now.
    pub fn get(&self) -> Status {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
    fn update(&self, f: impl FnOnce(&mut Status)) {
        f(&mut self.0.lock().unwrap_or_else(|e| e.into_inner()));
    }
}

/// See [`DermisStatus`].
#[derive(Clone, Debug, Default)]
pub struct Status {
    /// Why the plugin stands aside, if it does.
    pub stood_aside: Option<String>,
    /// Frames recorded.
    pub frames: u64,
    /// The last frame's plan.
    pub plan: Option<FramePlan>,
    /// GPU timings of the last frame whose fence has passed.
    pub timings: Option<FrameTimings>,
    /// Validation messages dermis's messenger has seen (with validation on).
    pub validation: Vec<String>,
    /// dermis's live GPU allocations after the plugin let go of its renderer (`Some` once the
    /// render world is dropped; empty when everything was freed).
    pub leaked_after_drop: Option<Vec<String>>,
    /// dermis's live GPU allocations once the renderer was made.
    pub live_allocations: usize,
}

impl Plugin for DermisPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<DermisStatus>();
        if app.get_sub_app(RenderApp).is_some() {
            let why = "DermisPlugin was added after RenderPlugin: Bevy's device is already open without \
                       dermis's extension; add it before DefaultPlugins";
            warn!("bevy_dermis: {why}");
            app.world().resource::<DermisStatus>().update(|s| s.stood_aside = Some(why.into()));
            return;
        }
        vulkan::register_device_hook(&mut app.world_mut().get_resource_or_init::<RawVulkanInitSettings>());
    }

    fn finish(&self, app: &mut App) {
        let status = app.world().resource::<DermisStatus>().clone();
        if status.get().stood_aside.is_some() {
            return;
        }
        let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
            status.update(|s| s.stood_aside = Some("no render app (RenderPlugin missing)".into()));
            return;
        };
        render_app
            .insert_resource(DermisRender { live: None, gpu: None, mesh: None, slots: self.slots.clamp(1, 8), status })
            .init_resource::<Extracted>()
            .add_systems(ExtractSchedule, extract)
            .add_systems(Render, prepare.in_set(RenderSystems::Prepare))
            .add_systems(
                Core3d,
                draw.after(main_opaque_pass_3d).before(main_transparent_pass_3d).in_set(Core3dSystems::MainPass),
            );
    }
}

/// A render-world marker on the cameras that draw skin.
#[derive(Component, Clone, Copy)]
struct DermisView;

/// This frame's extracted data.
#[derive(Resource, Default)]
struct Extracted {
    skin: Option<ExtractedSkin>,
    lights: Vec<HostLight>,
}

struct ExtractedSkin {
    mesh: AssetId<Mesh>,
    world_from_mesh: Mat4,
    skin: DermisSkin,
    /// The mesh converted, when it is new to the render world.
    converted: Option<Result<dermis::scene::Mesh, convert::MeshError>>,
}

/// The render world's dermis.
#[derive(Resource)]
struct DermisRender {
    /// Declared first: dropped before the context it was made with.
    live: Option<Live>,
    /// dermis's context, and wgpu's device kept alive until the context is gone.
    gpu: Option<(Context, wgpu::Device)>,
    /// The mesh asset the renderer was made for.
    mesh: Option<AssetId<Mesh>>,
    slots: usize,
    status: DermisStatus,
}

struct Live {
    renderer: Renderer,
    scene: Scene,
    world_from_mesh: Mat4,
    /// The mesh's bounding-sphere centre (mesh space), where spot lights' falloff is taken;
    /// found once, not per frame.
    centre: glam::Vec3,
    /// Per slot: whether the last frame recorded in it has finished on the GPU.
    done: Vec<Arc<AtomicBool>>,
    next: usize,
    warned: bool,
    options: FrameOptions,
}

impl Drop for DermisRender {
    fn drop(&mut self) {
        if let Some((ctx, device)) = &self.gpu {
            // Frames in flight may still read dermis's objects: wait for the queue first.
            let _ = device.poll(wgpu::PollType::wait_indefinitely());
            self.live = None;
            let left = ctx.live_allocations();
            if !left.is_empty() {
                error!("bevy_dermis: {} dermis allocations left after the renderer was dropped: {left:?}", left.len());
            }
            self.status.update(|s| s.leaked_after_drop = Some(left));
        }
    }
}

fn visible(v: Option<&InheritedVisibility>) -> bool {
    v.is_none_or(|v| v.get())
}

fn linear(c: Color) -> [f32; 3] {
    let l = c.to_linear();
    [l.red, l.green, l.blue]
}

#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn extract(
    mut commands: Commands,
    skins: Extract<Query<(&DermisSkin, &Mesh3d, &GlobalTransform, Option<&InheritedVisibility>)>>,
    meshes: Extract<Res<Assets<Mesh>>>,
    dirs: Extract<Query<(&DirectionalLight, &GlobalTransform, Option<&InheritedVisibility>)>>,
    spots: Extract<Query<(&SpotLight, &GlobalTransform, Option<&InheritedVisibility>)>>,
    cameras: Extract<Query<&RenderEntity, With<DermisCamera>>>,
    render: Res<DermisRender>,
    mut out: ResMut<Extracted>,
) {
    for e in &cameras {
        commands.entity(e.id()).insert(DermisView);
    }
    out.lights.clear();
    for (l, t, v) in &dirs {
        if visible(v) {
            out.lights.push(HostLight::Directional {
                color: linear(l.color),
                lux: l.illuminance,
                forward: t.forward().into(),
                shadows: l.shadow_maps_enabled,
            });
        }
    }
    for (l, t, v) in &spots {
        if visible(v) {
            out.lights.push(HostLight::Spot {
                color: linear(l.color),
                lumens: l.intensity,
                position: t.translation(),
                forward: t.forward().into(),
                inner: l.inner_angle,
                outer: l.outer_angle,
                shadows: l.shadow_maps_enabled,
            });
        }
    }
    out.skin = skins.iter().find(|s| visible(s.3)).and_then(|(skin, mesh, t, _)| {
        let id = mesh.id();
        let converted = if render.mesh == Some(id) {
            None
        } else {
            // Not loaded yet: try again next frame.
            Some(convert::dermis_mesh(meshes.get(id)?))
        };
        Some(ExtractedSkin { mesh: id, world_from_mesh: t.to_matrix(), skin: skin.clone(), converted })
    });
}

/// Makes the context and the renderer (the only place that submits on Bevy's queue: an
/// exclusive system, so no other render-world system runs meanwhile) and updates the scene.
fn prepare(world: &mut World) {
    let ready = vulkan::device_ready(world.get_resource::<AdditionalVulkanFeatures>());
    let device = world.resource::<RenderDevice>().clone();
    let Some(ex) = world.resource_mut::<Extracted>().skin.take() else { return };
    let lights = world.resource::<Extracted>().lights.clone();
    let mut render = world.resource_mut::<DermisRender>();
    if render.status.get().stood_aside.is_some() {
        return;
    }
    if render.gpu.is_none() {
        if !ready {
            let why = "Bevy's device was opened without dermis's extension and features (see the log)";
            warn!("bevy_dermis: {why}; skin will not be drawn");
            render.status.update(|s| s.stood_aside = Some(why.into()));
            return;
        }
        match vulkan::context(&device) {
            Ok(ctx) => render.gpu = Some((ctx, device.wgpu_device().clone())),
            Err(e) => {
                error!("bevy_dermis: {e}");
                render.status.update(|s| s.stood_aside = Some(e));
                return;
            }
        }
    }
    let scale = ex.world_from_mesh.to_scale_rotation_translation().0.max_element();
    let mm_per_unit = ex.skin.mm_per_world_unit * scale;
    if let Some(converted) = ex.converted {
        let mesh = match converted {
            Ok(m) => m,
            Err(e) => {
                error!("bevy_dermis: the skin's mesh: {e}");
                render.mesh = Some(ex.mesh);
                render.live = None;
                return;
            }
        };
        let mut scene = Scene::with_mesh_and_material(mesh, mm_per_unit, ex.skin.material.as_deref().cloned());
        scene.quality = ex.skin.quality;
        let (ctx, _) = render.gpu.as_ref().expect("made above");
        match Renderer::with_slots(ctx, &scene, render.slots) {
            Ok(renderer) => {
                let slots = render.slots;
                let live_allocations = ctx.live_allocations().len();
                render.status.update(|s| s.live_allocations = live_allocations);
                render.live = Some(Live {
                    centre: scene.mesh.bounding_sphere().0,
                    renderer,
                    scene,
                    world_from_mesh: ex.world_from_mesh,
                    done: (0..slots).map(|_| Arc::new(AtomicBool::new(true))).collect(),
                    next: 0,
                    warned: false,
                    options: ex.skin.options,
                });
            }
            Err(e) => {
                error!("bevy_dermis: {e}");
                render.live = None;
            }
        }
        render.mesh = Some(ex.mesh);
    }
    let Some(live) = render.live.as_mut() else { return };
    live.world_from_mesh = ex.world_from_mesh;
    let mesh_from_world = convert::mat4(&ex.world_from_mesh.inverse());
    live.scene.lights = convert::dermis_lights(&lights, mesh_from_world, live.centre);
    live.scene.quality = ex.skin.quality;
    live.scene.mm_per_unit = mm_per_unit;
    live.options = ex.skin.options;
}

/// The use wgpu's `TextureUses::DEPTH_STENCIL_WRITE` stands for, in dermis's terms.
fn wgpu_depth_write() -> Access {
    Access::Host {
        stages: vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
        access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    }
}

fn draw(
    view: ViewQuery<(&ExtractedView, &ExtractedCamera, &ViewTarget, &ViewDepthTexture), With<DermisView>>,
    mut rc: RenderContext,
    mut render: ResMut<DermisRender>,
    adapter: Res<RenderAdapter>,
) {
    let (view, camera, target, depth) = view.into_inner();
    let render = &mut *render;
    let (Some(live), Some((ctx, device))) = (render.live.as_mut(), render.gpu.as_ref()) else { return };
    let color = target.main_texture();
    if color.sample_count() > 1 {
        if !live.warned {
            warn!("bevy_dermis: the camera has MSAA on; dermis draws single-sampled: add Msaa::Off");
            live.warned = true;
        }
        return;
    }
    let (Some(color_format), Some(depth_format)) =
        (vulkan::vk_format(&adapter, color.format()), vulkan::vk_format(&adapter, depth.texture.format()))
    else {
        return;
    };
    let (Some(color_image), Some(depth_image)) = (
        vulkan::host_image(color, target.main_texture_view(), color_format),
        vulkan::host_image(&depth.texture, depth.view(), depth_format),
    ) else {
        return;
    };
    let target = match HostTarget::new(color_image, depth_image) {
        // The states wgpu believes the two are in, after the opaque pass (and the transition
        // below): COLOR_TARGET and DEPTH_STENCIL_WRITE. dermis leaves them so.
        Ok(t) => t
            .color_uses(Access::ColorAttachment, Access::ColorAttachment)
            .depth_uses(wgpu_depth_write(), wgpu_depth_write())
            .depth_convention(DepthConvention::Reverse),
        Err(e) => {
            error!("bevy_dermis: {e}");
            return;
        }
    };
    // The skin is drawn in its mesh's space: the entity's transform goes into the view.
    let view_from_world = view.world_from_view.to_matrix().inverse();
    let Ok(host_camera) = HostCamera::from_y_up(
        convert::mat4(&(view_from_world * live.world_from_mesh)),
        convert::mat4(&view.clip_from_view),
    ) else {
        return;
    };
    live.scene.exposure = camera.exposure;
    let slot = live.next;
    live.next = (slot + 1) % live.done.len();
    if !live.done[slot].load(Ordering::Acquire) {
        // Bevy keeps at most a few frames in flight; this one's slot is still on the GPU.
        let _ = device.poll(wgpu::PollType::wait_indefinitely());
    }
    let timings = live.renderer.timings(slot).ok();
    // Make wgpu's tracker state what it will believe around the raw commands.
    rc.command_encoder().transition_resources(
        std::iter::empty(),
        [
            wgpu::TextureTransition { texture: &**color, selector: None, state: wgpu::TextureUses::COLOR_TARGET },
            wgpu::TextureTransition {
                texture: &*depth.texture,
                selector: None,
                state: wgpu::TextureUses::DEPTH_STENCIL_WRITE,
            },
        ]
        .into_iter(),
    );
    let frame = HostFrame { scene: &live.scene, options: live.options, slot, target, camera: Some(host_camera) };
    let renderer = &mut live.renderer;
    let Some((encoder, result)) = vulkan::record_raw(rc.render_device(), ctx, |cmd| renderer.record(cmd, &frame))
    else {
        return;
    };
    let plan = match result {
        Ok(p) => p,
        Err(e) => {
            error!("bevy_dermis: {e}");
            return;
        }
    };
    live.done[slot].store(false, Ordering::Release);
    let done = live.done[slot].clone();
    encoder.on_submitted_work_done(move || done.store(true, Ordering::Release));
    rc.add_command_buffer(encoder.finish());
    let validation = ctx.validation_log().take();
    render.status.update(|s| {
        s.frames += 1;
        s.plan = Some(plan);
        if timings.is_some() {
            s.timings = timings;
        }
        s.validation.extend(validation);
    });
}
