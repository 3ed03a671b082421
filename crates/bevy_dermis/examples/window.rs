//! The skin head in a Bevy window: drag with the left mouse button to orbit, the key light
//! turns on its own, a Bevy floor and two cubes around the head.
//!
//! `cargo run --release -p bevy_dermis --features window --example window`
//! (`DERMIS_SCREENSHOT=shot.png`: save the window after 90 frames as a PNG, and exit).
use bevy::input::mouse::AccumulatedMouseMotion;
use bevy::prelude::*;
use bevy_dermis::headless::{head_scene, HEAD_SCALE};
use bevy_dermis::{DermisCamera, DermisPlugin, DermisSkin};

#[derive(Component)]
struct Orbit {
    yaw: f32,
    pitch: f32,
    distance: f32,
}

fn main() {
    App::new()
        // Before DefaultPlugins: the plugin opens Bevy's device with dermis's extension.
        .add_plugins(DermisPlugin::default())
        .add_plugins(DefaultPlugins)
        .insert_resource(GlobalAmbientLight::NONE)
        .add_systems(Startup, setup)
        .add_systems(Update, (orbit, turn_light, screenshot))
        .run();
}

/// With `DERMIS_SCREENSHOT` set: the window's 90th frame into that PNG, then exit.
fn screenshot(mut commands: Commands, mut frame: Local<u32>, mut exit: MessageWriter<AppExit>) {
    let Ok(path) = std::env::var("DERMIS_SCREENSHOT") else { return };
    *frame += 1;
    if *frame == 90 {
        commands.spawn(bevy::render::view::screenshot::Screenshot::primary_window()).observe(
            move |ev: On<bevy::render::view::screenshot::ScreenshotCaptured>| {
                let img = &ev.image;
                let (w, h) = (img.width(), img.height());
                let rgba: Vec<u8> = img.clone().try_into_dynamic().map(|d| d.to_rgba8().into_raw()).unwrap_or_default();
                match image::save_buffer(&path, &rgba, w, h, image::ExtendedColorType::Rgba8) {
                    Ok(()) => println!("wrote {path}"),
                    Err(e) => eprintln!("screenshot: {e}"),
                }
            },
        );
    }
    if *frame == 120 {
        exit.write(AppExit::Success);
    }
}

fn setup(mut commands: Commands, mut meshes: ResMut<Assets<Mesh>>, mut materials: ResMut<Assets<StandardMaterial>>) {
    let scene = head_scene();
    commands.spawn((
        Mesh3d(meshes.add(bevy_dermis::convert::bevy_mesh(&scene.mesh))),
        DermisSkin::from_scene(&scene),
        Transform::from_scale(Vec3::splat(HEAD_SCALE)),
    ));
    commands.spawn((
        Camera3d::default(),
        Msaa::Off,
        DermisCamera,
        bevy::camera::Hdr,
        // Bevy's default TonyMcMapface needs the `tonemapping_luts` feature (ktx2, zstd).
        bevy::core_pipeline::tonemapping::Tonemapping::AcesFitted,
        bevy::camera::Exposure { ev100: -(1.2 * scene.exposure).log2() },
        Orbit { yaw: 0.0, pitch: 0.0, distance: 0.75 },
        Transform::default(),
    ));
    for light in bevy_dermis::headless::bevy_lights(&scene) {
        commands.spawn(light);
    }
    let (lo, _) = scene.mesh.bounds();
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(1.5, 1.5))),
        MeshMaterial3d(materials.add(StandardMaterial { base_color: Color::srgb(0.3, 0.32, 0.35), ..default() })),
        Transform::from_xyz(0.0, lo.y * HEAD_SCALE, 0.0),
    ));
    for (p, s, c) in [
        (Vec3::new(-0.16, -0.05, 0.1), 0.06, Color::srgb(0.2, 0.45, 0.8)),
        (Vec3::new(0.15, 0.0, -0.15), 0.1, Color::srgb(0.8, 0.6, 0.2)),
    ] {
        commands.spawn((
            Mesh3d(meshes.add(Cuboid::from_length(s))),
            MeshMaterial3d(materials.add(StandardMaterial { base_color: c, ..default() })),
            Transform::from_translation(p),
        ));
    }
}

fn orbit(
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    mut cameras: Query<(&mut Orbit, &mut Transform)>,
) {
    for (mut o, mut t) in &mut cameras {
        if buttons.pressed(MouseButton::Left) {
            o.yaw -= motion.delta.x * 0.005;
            o.pitch = (o.pitch - motion.delta.y * 0.005).clamp(-1.4, 1.4);
        }
        let dir = Quat::from_euler(EulerRot::YXZ, o.yaw, o.pitch, 0.0) * Vec3::Z;
        *t = Transform::from_translation(dir * o.distance).looking_at(Vec3::ZERO, Vec3::Y);
    }
}

fn turn_light(time: Res<Time>, mut lights: Query<&mut Transform, With<DirectionalLight>>) {
    for mut t in &mut lights {
        t.rotate_around(Vec3::ZERO, Quat::from_rotation_y(0.4 * time.delta_secs()));
    }
}
