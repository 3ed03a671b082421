//! A windowless Bevy app with a skin head in it that renders frames to memory: the headless
//! example and the tests drive it. Its scene is dermis's built-in default scene placed in
//! Bevy's world (metres), with Bevy's camera, lights, floor and cubes.

use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

use bevy::app::ScheduleRunnerPlugin;
use bevy::camera::{Exposure, Hdr, RenderTarget};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::image::Image;
use bevy::light::DirectionalLight;
use bevy::prelude::*;
use bevy::render::gpu_readback::{Readback, ReadbackComplete};
use bevy::render::render_resource::{TextureFormat, TextureUsages};
use bevy::render::settings::{Backends, InstanceFlags, RenderCreation, WgpuSettings};
use bevy::render::RenderPlugin;
use bevy::window::{ExitCondition, WindowPlugin};
use dermis::scene::LightKind;
use dermis::Scene;

use crate::{DermisCamera, DermisPlugin, DermisSkin, DermisStatus, Status};

/// The built-in head's mesh unit in Bevy's metres (45 mm).
pub const HEAD_SCALE: f32 = dermis::scene::DEFAULT_MM_PER_UNIT / 1000.0;

/// Readbacks skipped at the start.
const WARM_UP: usize = 2;

/// A Bevy cube in the scene: centre (metres, world) and edge, drawn unlit in `color`.
#[derive(Clone, Copy, Debug)]
pub struct Cube {
    /// Centre.
    pub centre: Vec3,
    /// Edge length.
    pub size: f32,
    /// sRGB colour.
    pub color: [f32; 3],
    /// Alpha-blended (opaque all the same): drawn in Bevy's transparent pass, after dermis,
    /// so only dermis's depth can hide it.
    pub blend: bool,
}

/// What the headless app renders.
#[derive(Clone, Debug)]
pub struct Options {
    /// Frame size (width a multiple of 64: rows are read back without padding).
    pub size: [u32; 2],
    /// Frames to read back.
    pub frames: usize,
    /// Bevy's HDR main texture (Rgba16Float, tone-mapped by Bevy after dermis writes linear
    /// values) instead of an Rgba8UnormSrgb one (dermis tone-maps).
    pub hdr: bool,
    /// With `hdr`: Bevy's ACES tone map after dermis's linear values (`false`: none, no
    /// dithering, so the frame is the linear values clamped and sRGB-encoded).
    pub bevy_tonemapping: bool,
    /// Turn the key light about the vertical axis by this many radians per frame.
    pub light_turn: f32,
    /// Cubes to add.
    pub cubes: Vec<Cube>,
    /// A lit floor under the head.
    pub floor: bool,
    /// Draw the skin at all (false: the same Bevy scene without the plugin's entity).
    pub skin: bool,
    /// wgpu's validation (and dermis's messenger) on.
    pub validation: bool,
    /// Add the plugin after `DefaultPlugins`, too late for the device hook (it must stand
    /// aside, and the app run on).
    pub plugin_late: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            size: [192, 192],
            frames: 3,
            hdr: false,
            bevy_tonemapping: true,
            light_turn: 0.0,
            cubes: vec![],
            floor: false,
            skin: true,
            validation: dermis::gpu::validation_requested(),
            plugin_late: false,
        }
    }
}

/// What came back.
pub struct Report {
    /// RGBA8 (sRGB-encoded) frames, in order, `size[0] × size[1]`, top row first.
    pub frames: Vec<Vec<u8>>,
    /// The plugin's status when the app was dropped (`leaked_after_drop` filled).
    pub status: Status,
    /// wgpu's and the layers' warnings and errors (through `log`), and dermis's messenger's.
    pub messages: Vec<String>,
    /// The scene the head was built from, with its camera as the Bevy camera sees it (for a
    /// comparison with `dermis::Renderer::render`).
    pub scene: Scene,
    /// Resident memory after each `update`, KiB.
    pub rss_kib: Vec<u64>,
}

/// wgpu's log lines at warning or above, from every app run in this process.
fn log_lines() -> &'static Mutex<Vec<String>> {
    static LINES: OnceLock<Mutex<Vec<String>>> = OnceLock::new();
    LINES.get_or_init(Default::default)
}

struct Capture;
impl log::Log for Capture {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Warn
    }
    fn log(&self, r: &log::Record<'_>) {
        if self.enabled(r.metadata()) {
            let line = format!("{} {}: {}", r.level(), r.target(), r.args());
            eprintln!("{line}");
            log_lines().lock().unwrap_or_else(|e| e.into_inner()).push(line);
        }
    }
    fn flush(&self) {}
}

/// One app at a time in a process (the log capture is global).
fn one_at_a_time() -> &'static Mutex<()> {
    static RUN: OnceLock<Mutex<()>> = OnceLock::new();
    RUN.get_or_init(Default::default)
}

/// The default scene (the built-in head), as the headless app places it.
pub fn head_scene() -> Scene {
    let mut scene = Scene::builtin_default().expect("the built-in default scene");
    scene.quality.culling = true;
    scene
}

fn to_bevy(v: glam::Vec3) -> Vec3 {
    Vec3::from_array(v.to_array())
}

/// A dermis scene's directional lights as Bevy's (spot lights are left out): dermis's radiance
/// r shades albedo × r × cos θ and Bevy's illuminance E albedo / π × E × cos θ, so E = π and
/// the colour is r (the inverse of [`crate::convert::dermis_lights`]).
pub fn bevy_lights(scene: &Scene) -> Vec<(DirectionalLight, Transform)> {
    scene
        .lights
        .iter()
        .filter_map(|l| match l.kind {
            LightKind::Directional { to_light } => Some((
                DirectionalLight {
                    color: Color::linear_rgb(l.radiance.x, l.radiance.y, l.radiance.z),
                    illuminance: std::f32::consts::PI,
                    shadow_maps_enabled: l.shadows,
                    ..default()
                },
                Transform::default().looking_to(-to_bevy(to_light), Vec3::Y),
            )),
            LightKind::Spot { .. } => None,
        })
        .collect()
}

/// Runs the app for `opts.frames` read-back frames and drops it.
pub fn run(opts: &Options) -> Report {
    let _one = one_at_a_time().lock().unwrap_or_else(|e| e.into_inner());
    let _ = log::set_logger(&Capture).map(|()| log::set_max_level(log::LevelFilter::Warn));
    log_lines().lock().unwrap_or_else(|e| e.into_inner()).clear();
    assert!(opts.size[0].is_multiple_of(64), "width {} is not a multiple of 64", opts.size[0]);
    let scene = head_scene();
    let frames: Arc<Mutex<Vec<Vec<u8>>>> = Arc::default();
    let mut app = App::new();
    let flags = if opts.validation { InstanceFlags::VALIDATION | InstanceFlags::DEBUG } else { InstanceFlags::empty() };
    if !opts.plugin_late {
        app.add_plugins(DermisPlugin::default());
    }
    app.add_plugins(
        DefaultPlugins
            .set(WindowPlugin { primary_window: None, exit_condition: ExitCondition::DontExit, ..default() })
            .set(RenderPlugin {
                render_creation: RenderCreation::Automatic(Box::new(WgpuSettings {
                    backends: Some(Backends::VULKAN),
                    instance_flags: flags,
                    ..default()
                })),
                synchronous_pipeline_compilation: true,
                ..default()
            }),
    );
    if opts.plugin_late {
        app.add_plugins(DermisPlugin::default());
    }
    app.add_plugins(ScheduleRunnerPlugin::run_loop(Duration::ZERO));
    // dermis has no ambient term; Bevy's default ambient would light the floor and the cubes
    // far brighter than the head at this exposure.
    app.insert_resource(GlobalAmbientLight::NONE);
    let setup_scene = scene.clone();
    let o = opts.clone();
    let sink = frames.clone();
    app.add_systems(
        Startup,
        move |mut commands: Commands,
              mut images: ResMut<Assets<Image>>,
              mut meshes: ResMut<Assets<Mesh>>,
              mut materials: ResMut<Assets<StandardMaterial>>| {
            setup(&mut commands, &mut images, &mut meshes, &mut materials, &setup_scene, &o, sink.clone())
        },
    );
    if opts.light_turn != 0.0 {
        let turn = opts.light_turn;
        app.add_systems(Update, move |mut lights: Query<&mut Transform, With<DirectionalLight>>| {
            for mut t in &mut lights {
                t.rotate_around(Vec3::ZERO, Quat::from_rotation_y(turn));
            }
        });
    }
    app.finish();
    app.cleanup();
    let status = app.world().resource::<DermisStatus>().clone();
    let mut updates = 0;
    let mut rss_kib = vec![];
    while frames.lock().unwrap().len() < opts.frames && updates < opts.frames * 10 + 60 {
        app.update();
        updates += 1;
        rss_kib.push(rss_kib_now());
    }
    drop(app);
    let mut messages = std::mem::take(&mut *log_lines().lock().unwrap_or_else(|e| e.into_inner()));
    let status = status.get();
    messages.extend(status.validation.iter().cloned());
    let frames = std::mem::take(&mut *frames.lock().unwrap());
    Report { frames, status, messages, scene, rss_kib }
}

/// This process's resident memory, KiB (Linux; 0 elsewhere).
fn rss_kib_now() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|p| p.parse::<u64>().ok()))
        .map_or(0, |pages| pages * 4)
}

fn setup(
    commands: &mut Commands,
    images: &mut Assets<Image>,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<StandardMaterial>,
    scene: &Scene,
    opts: &Options,
    sink: Arc<Mutex<Vec<Vec<u8>>>>,
) {
    let [w, h] = opts.size;
    let format = TextureFormat::Rgba8UnormSrgb;
    let mut target = Image::new_target_texture(w, h, format, None);
    target.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    let target = images.add(target);
    if opts.skin {
        commands.spawn((
            Mesh3d(meshes.add(crate::convert::bevy_mesh(&scene.mesh))),
            DermisSkin::from_scene(scene),
            Transform::from_scale(Vec3::splat(HEAD_SCALE)),
        ));
    }
    let c = &scene.camera;
    let eye = to_bevy(c.position) * HEAD_SCALE;
    let look = to_bevy(c.target) * HEAD_SCALE;
    let mut camera = commands.spawn((
        Camera3d::default(),
        Projection::Perspective(PerspectiveProjection {
            fov: c.fov_deg.to_radians(),
            near: c.near * HEAD_SCALE,
            ..default()
        }),
        RenderTarget::Image(target.clone().into()),
        Msaa::Off,
        DermisCamera,
        // Exposure 1 / 1.2 × 2^-ev100 = the scene's exposure.
        Exposure { ev100: -(1.2 * scene.exposure).log2() },
        Transform::from_translation(eye).looking_at(look, Vec3::Y),
    ));
    if opts.hdr && opts.bevy_tonemapping {
        camera.insert((Hdr, Tonemapping::AcesFitted));
    } else if opts.hdr {
        camera.insert((Hdr, Tonemapping::None, bevy::core_pipeline::tonemapping::DebandDither::Disabled));
    } else {
        camera.insert(Tonemapping::None);
    }
    for light in bevy_lights(scene) {
        commands.spawn(light);
    }
    if opts.floor {
        let (lo, _) = scene.mesh.bounds();
        commands.spawn((
            Mesh3d(meshes.add(Plane3d::default().mesh().size(1.0, 1.0))),
            MeshMaterial3d(materials.add(StandardMaterial { base_color: Color::srgb(0.3, 0.32, 0.35), ..default() })),
            Transform::from_xyz(0.0, lo.y * HEAD_SCALE, 0.0),
        ));
    }
    for cube in &opts.cubes {
        let [r, g, b] = cube.color;
        commands.spawn((
            Mesh3d(meshes.add(Cuboid::from_length(cube.size))),
            MeshMaterial3d(materials.add(StandardMaterial {
                base_color: Color::srgb(r, g, b),
                unlit: true,
                alpha_mode: if cube.blend { AlphaMode::Blend } else { AlphaMode::Opaque },
                ..default()
            })),
            Transform::from_translation(cube.centre),
        ));
    }
    let expected = (w * h * 4) as usize;
    let mut seen = 0;
    commands.spawn(Readback::texture(target)).observe(move |ev: On<ReadbackComplete>| {
        // The first readbacks can predate the first rendered frame (the image's initial
        // contents): skip them.
        seen += 1;
        if ev.data.len() == expected && seen > WARM_UP {
            sink.lock().unwrap().push(ev.data.clone());
        }
    });
}
