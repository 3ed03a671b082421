//! How the frame's uniforms ([`FrameUniforms`], declared once in `shader_interface`) are filled.

use glam::{Mat4, Vec3, Vec4};

use super::host::HostCamera;
use crate::scene::{stable_look_at, Camera, Light, LightKind, Scene, MAX_LIGHTS};

pub use crate::passes::CullReach;
pub use crate::shader_interface::{FrameUniforms, GpuLight};

/// Which early-Z tests run, and their thresholds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CullTests {
    /// Cull back-facing texels.
    pub backface: bool,
    /// Cull texels farther than `max_distance`.
    pub distance: bool,
    /// Cull texels outside the view frustum.
    pub frustum: bool,
    /// Distance threshold, mesh units.
    pub max_distance: f32,
}

impl Default for CullTests {
    fn default() -> Self {
        CullTests { backface: true, distance: true, frustum: true, max_distance: 1e30 }
    }
}

/// The camera a frame is drawn from, as the passes and the plan use it: the scene's
/// [`Camera`] at the target's aspect, or a host's matrices ([`HostCamera`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// World to clip (Vulkan's: y down, depth 0..1 either way).
    pub view_proj: Mat4,
    /// The eye, world space.
    pub eye: Vec3,
    /// The scene camera's look-at distance, or a host camera's distance to the mesh's
    /// centre.
    pub focus_distance: f32,
    /// tan(half the vertical field of view): 1 / the projection's vertical scale.
    pub tan_half_fov: f32,
    /// Clip units per mesh unit of distance from the frustum's side planes, the larger of
    /// the two axes: a point that far outside a side plane has its clip x or y that much
    /// beyond ±w, at any depth (`sqrt(s² + 1)` for the projection's scale s on that axis:
    /// the lateral offset over the perpendicular one is 1 / cos of the plane's tilt).
    pub clip_per_unit: f32,
}

/// [`View::clip_per_unit`] for a projection whose x and y scales are `sx` and `sy`.
fn clip_per_unit(sx: f32, sy: f32) -> f32 {
    let s = sx.abs().max(sy.abs());
    (s * s + 1.0).sqrt()
}

impl View {
    /// The scene's camera, for a target of `aspect` (width / height).
    pub fn of_camera(c: &Camera, aspect: f32) -> View {
        View {
            view_proj: c.view_proj(aspect),
            eye: c.position,
            focus_distance: (c.position - c.target).length().max(1e-12),
            tan_half_fov: (c.fov_deg.clamp(0.1, 179.0).to_radians() * 0.5).tan(),
            clip_per_unit: {
                let t = (c.fov_deg.clamp(0.1, 179.0).to_radians() * 0.5).tan();
                clip_per_unit(1.0 / (t * aspect.max(1e-6)), 1.0 / t)
            },
        }
    }

    /// A host's camera; `centre` is the mesh's bounding-sphere centre.
    pub fn of_host(h: &HostCamera, centre: Vec3) -> View {
        let eye = h.eye();
        View {
            view_proj: h.view_proj(),
            eye,
            focus_distance: (eye - centre).length().max(1e-12),
            tan_half_fov: 1.0 / h.projection().y_axis.y.abs().max(1e-12),
            clip_per_unit: clip_per_unit(h.projection().x_axis.x, h.projection().y_axis.y),
        }
    }
}

/// The slack, in passes' radii, that both margins add for what the visible set's edge does
/// not cover exactly: the final pass's light-map footprint (up to two texels beyond the
/// pixel's), and the culling scores interpolated across each triangle from its vertices. At
/// 0 the blur of a one-pass kernel ran exactly on the visible set, and the close-up's bottom
/// row, which reads texels just outside the frustum, differed by 64/255 culled against
/// unculled.
pub const CULL_SLACK_PASSES: f32 = 0.5;

/// The culling margins in mesh units, `quality.cull_margin` times what the blur reaches.
/// Each of the P passes reaches ρ = the kernel's reach / √P (`blur_settings`). A visible
/// texel's last pass reads the pass before within ρ of it, that one the pass before within
/// 2ρ, and so on: the lighting must light texels within Pρ = √P × the kernel's reach (all
/// the passes together), and the blur must run on texels within (P − 1)ρ; each plus
/// [`CULL_SLACK_PASSES`] × ρ. The back-face test's share of each lives in the vertices'
/// normal cones (`Mesh::normal_cones`).
pub fn cull_reach(scene: &Scene) -> CullReach {
    let passes = scene.quality.blur_passes.max(1) as f32;
    let per_pass = scene.quality.cull_margin.max(0.0)
        * crate::kernel::blur_reach_mm(scene.quality.kernel, scene.quality.blur_taps, scene.material.max_radius_mm)
        / passes.sqrt()
        / scene.mm_per_unit.max(1e-12);
    CullReach { lighting: (passes + CULL_SLACK_PASSES) * per_pass, blur: (passes - 1.0 + CULL_SLACK_PASSES) * per_pass }
}

/// The frustum and distance tests' margins for `scene`: how far they are widened so that
/// texels within the culling margins of the visible set are still lit and blurred. Returns
/// (frustum margin in clip units, distance margin in mesh units) for the lighting, then the
/// blur. The frustum's is a distance from the side planes at every depth, so it holds for
/// the skin nearest the camera too (an NDC margin taken at the focus distance was narrower
/// there: a close-up's bottom row differed by 7/255 culled against unculled).
pub fn cull_margins(scene: &Scene, view: &View) -> [f32; 4] {
    let reach = cull_reach(scene);
    let clip = view.clip_per_unit;
    [reach.lighting * clip, reach.lighting, reach.blur * clip, reach.blur]
}

/// The key light's shadow camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowCamera {
    /// Projection × view.
    pub view_proj: Mat4,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
    /// Orthographic (directional light) or perspective (spot light).
    pub ortho: bool,
}

/// The key light's shadow camera, fitted to the bounding sphere (centre `c`, radius `r`).
/// Directional lights get an orthographic box around the sphere; spot lights a
/// perspective frustum that just contains it (or a wide one from inside it).
/// `toward_light` extends a directional light's depth range that far beyond the sphere
/// toward the light, so translucent casters between the light and the mesh are kept.
pub fn shadow_camera(light: &Light, c: Vec3, r: f32, toward_light: f32) -> ShadowCamera {
    // Guard: a zero-radius sphere (a point mesh) still gets a valid projection.
    let r = r.max(1e-4 * c.length().max(1.0));
    let extra = toward_light.max(0.0);
    match light.kind {
        LightKind::Directional { to_light } => {
            let eye = c + to_light * (2.0 * r + extra);
            let view = stable_look_at(eye, c, Vec3::Y);
            let (near, far) = (r * 0.99, (3.0 * r + extra) * 1.01);
            ShadowCamera {
                view_proj: glam::camera::rh::proj::directx::orthographic(-r, r, -r, r, near, far) * view,
                near,
                far,
                ortho: true,
            }
        }
        LightKind::Spot { position, .. } => {
            let d = (position - c).length();
            let view = stable_look_at(position, c, Vec3::Y);
            let (fov, near, far) = if d > r * 1.05 {
                (2.0 * (r / d).asin() * 1.02, (d - r) * 0.99, (d + r) * 1.01)
            } else {
                // The light is inside the bounding sphere: a wide frustum, near plane close.
                (150f32.to_radians(), r * 1e-3, d + r * 1.01)
            };
            ShadowCamera {
                view_proj: glam::camera::rh::proj::directx::perspective(fov, 1.0, near, far) * view,
                near,
                far,
                ortho: false,
            }
        }
    }
}

/// How far the scene's translucent casters reach beyond the mesh's bounding sphere toward
/// a directional light.
pub fn casters_beyond(scene: &Scene, light: &Light, c: Vec3, r: f32) -> f32 {
    let LightKind::Directional { to_light } = light.kind else { return 0.0 };
    scene
        .translucent
        .iter()
        .map(|t| {
            let (ct, rt) = t.mesh.bounding_sphere();
            (ct - c).dot(to_light) + rt - r
        })
        .fold(0.0, f32::max)
}

impl FrameUniforms {
    /// Fills the uniforms for `scene` seen from `view`.
    /// `bound` is the mesh's bounding sphere (the renderer computes it once per mesh).
    pub fn new(scene: &Scene, view: &View, cull: &CullTests, shadow_size: u32, bound: (Vec3, f32)) -> Self {
        let (c, r) = bound;
        let key = scene.key_light();
        let shadow = key.map(|k| shadow_camera(&scene.lights[k], c, r, casters_beyond(scene, &scene.lights[k], c, r)));
        let shadow_view_proj = shadow.map(|s| s.view_proj).unwrap_or(Mat4::IDENTITY);
        let texel_world = 2.0 * r / shadow_size as f32;
        let mut lights = [GpuLight::default(); MAX_LIGHTS];
        for (i, l) in scene.lights.iter().take(MAX_LIGHTS).enumerate() {
            let rad = l.radiance;
            let shadowed = if Some(i) == key { 1.0 } else { 0.0 };
            lights[i] = match l.kind {
                LightKind::Directional { to_light } => GpuLight {
                    position: to_light.extend(0.0).into(),
                    radiance: rad.extend(shadowed).into(),
                    ..Default::default()
                },
                LightKind::Spot { position, axis, cos_outer, cos_inner } => GpuLight {
                    position: position.extend(1.0).into(),
                    radiance: rad.extend(shadowed).into(),
                    spot: axis.extend(cos_outer).into(),
                    spot2: [cos_inner, 0.0, 0.0, 0.0],
                },
            };
        }
        let b = |v: bool| if v { 1.0 } else { 0.0 };
        let m = &scene.material;
        FrameUniforms {
            view_proj: view.view_proj.to_cols_array_2d(),
            shadow_view_proj: shadow_view_proj.to_cols_array_2d(),
            camera_pos: view.eye.extend(scene.mm_per_unit).into(),
            shadow_params: [
                1.0 / shadow_size as f32,
                texel_world,
                scene.quality.shadow_normal_offset,
                scene.quality.pcf_radius,
            ],
            cull: [b(cull.backface), b(cull.distance), b(cull.frustum), cull.max_distance],
            cull_margin: cull_margins(scene, view),
            final_params: [scene.exposure, m.specular_scale, m.rim, m.f0],
            exponent_range: Vec4::new(m.exponent_range[0], m.exponent_range[1], 0.0, 0.0).into(),
            light_map: [
                scene.quality.light_map as f32,
                1.0 / scene.quality.light_map as f32,
                scene.quality.pcf_grid.clamp(1, 8) as f32,
                scene.quality.shadow_footprint,
            ],
            shadow_depth: match shadow {
                Some(s) => [s.near, s.far, if s.ortho { 1.0 } else { 0.0 }, m.transmittance],
                None => [0.0, 1.0, 1.0, 0.0],
            },
            counts: [
                scene.lights.len().min(MAX_LIGHTS) as i32,
                key.map_or(-1, |k| k as i32),
                scene.quality.receiver_plane as i32,
                key.is_some() as i32,
            ],
            lights,
        }
    }
}
