//! The scene: mesh, material maps, lights, camera, quality and output, read from TOML.

// Grouped by job: the file format, import and export, UVs and the atlas, the geometry bakes,
// the built-in head. The scene's own types are below.
pub mod bake;
pub mod builtin;
pub mod format;
pub mod import;
mod quality;
mod resolve;
pub mod uv;

use glam::{Mat4, Vec3};

pub use format::file::{
    CameraFile, LightFile, MapSource, MaterialFile, OutputFile, Region, SceneFile, TranslucentFile, ValueOrRgb,
    DEFAULT_MM_PER_UNIT, DEFAULT_SCENE, MAX_BAKE_SIZE, MAX_SIZE,
};
pub use format::validate::{format_problems, Problem, MAX_BLUR_PASSES, MAX_PCF_GRID};
pub use import::mesh::{MapRef, MaterialPaths, Mesh, Vertex, MAX_OBJ_BYTES};
pub use import::texture::{TexelFormat, TextureData};
pub use quality::{Diffusion, DilateMode, KernelKind, LightMapFilter, Quality, DEFAULT_SCREEN_TAPS, PRESETS};
pub use resolve::LoadOptions;

/// A light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Directional or spot.
    pub kind: LightKind,
    /// Linear RGB colour times intensity.
    pub radiance: Vec3,
    /// Whether this light casts shadows (the first such light is the key light).
    pub shadows: bool,
}

/// What kind of light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Infinitely far; `to_light` is the unit direction toward it.
    Directional {
        /// Unit direction from the scene toward the light.
        to_light: Vec3,
    },
    /// A spot light.
    Spot {
        /// Position.
        position: Vec3,
        /// Unit axis, from the light outward.
        axis: Vec3,
        /// cos of the outer half-angle.
        cos_outer: f32,
        /// cos of the inner half-angle.
        cos_inner: f32,
    },
}

impl Light {
    /// Unit direction toward the light from `p`.
    pub fn to_light(&self, p: Vec3) -> Vec3 {
        match self.kind {
            LightKind::Directional { to_light } => to_light,
            LightKind::Spot { position, .. } => (position - p).try_normalize().unwrap_or(Vec3::Y),
        }
    }
}

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: Vec3,
    /// Look-at point.
    pub target: Vec3,
    /// Vertical field of view, degrees.
    pub fov_deg: f32,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
}

/// Builds a right-handed look-at view matrix with an up vector that is never parallel to
/// the view direction (the classic lookAt NaN): `up` is swapped for another axis then.
pub fn stable_look_at(eye: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let fwd = (target - eye).try_normalize().unwrap_or(Vec3::NEG_Z);
    let up = if fwd.dot(up).abs() > 0.999 {
        if fwd.y.abs() < 0.9 {
            Vec3::Y
        } else {
            Vec3::Z
        }
    } else {
        up
    };
    glam::camera::rh::view::look_to_mat4(eye, fwd, up)
}

impl Camera {
    /// Projection × view for Vulkan (depth 0..1, framebuffer y down).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let view = stable_look_at(self.position, self.target, Vec3::Y);
        let near = self.near.max(1e-6);
        let far = self.far.max(near * 1.001);
        let mut proj = glam::camera::rh::proj::directx::perspective(
            self.fov_deg.clamp(0.1, 179.0).to_radians(),
            aspect.max(1e-6),
            near,
            far,
        );
        proj.y_axis.y = -proj.y_axis.y;
        proj * view
    }

    /// A camera that frames a bounding sphere from +Z (the face).
    pub fn framing(centre: Vec3, radius: f32, fov_deg: f32) -> Camera {
        let r = radius.max(1e-6);
        let dist = r / (fov_deg.to_radians() * 0.5).sin() * 1.05;
        Camera {
            position: centre + Vec3::Z * dist,
            target: centre,
            fov_deg,
            near: (dist - r * 1.5).max(dist * 0.01),
            far: dist + r * 2.0,
        }
    }
}

/// The material maps, on the CPU.
#[derive(Clone, Debug)]
pub struct Material {
    /// sRGB albedo.
    pub albedo: TextureData,
    /// Tangent-space normal map, green = +v (OpenGL).
    pub normal: TextureData,
    /// Specular intensity.
    pub specular: TextureData,
    /// Specular exponent, 0..1 over `exponent_range`.
    pub exponent: TextureData,
    /// The kernel-size map: blur radius as a fraction of `max_radius_mm`.
    pub kernel_size_map: TextureData,
    /// Terms baked from the mesh's geometry ([`bake::geometry::geometry_map`], RGBA8 linear):
    /// red = the inward thickness ([`bake::geometry::encode_thickness`]), the lower bound of the
    /// transmittance's thickness; green = the openness, which attenuates the rim light in
    /// creases. It belongs to the mesh: [`Scene::with_mesh`] and the scene loader bake it.
    pub geometry_map: TextureData,
    /// Blur radius (mm) where the kernel-size map is 1.
    pub max_radius_mm: f32,
    /// Exponent at map 0 and at map 1.
    pub exponent_range: [f32; 2],
    /// Specular scale.
    pub specular_scale: f32,
    /// Rim light scale.
    pub rim: f32,
    /// Fresnel reflectance at normal incidence (skin: about 0.028).
    pub f0: f32,
    /// Scale of the light transmitted through thin parts (0: off).
    pub transmittance: f32,
}

/// A translucent shadow caster (a tinted visor, a coloured glass pane).
#[derive(Clone, Debug)]
pub struct Translucent {
    /// Its geometry.
    pub mesh: Mesh,
    /// Linear colour it lets through.
    pub color: Vec3,
    /// 0: clear, 1: only `color` passes.
    pub opacity: f32,
}

impl Translucent {
    /// Absorbance added into the translucent shadow buffer: opacity × (1 − colour).
    pub fn absorbance(&self) -> Vec3 {
        (Vec3::ONE - self.color.clamp(Vec3::ZERO, Vec3::ONE)) * self.opacity.clamp(0.0, 1.0)
    }

    /// A rectangular pane centred at `center`, facing `normal`, `size` wide and high.
    pub fn pane(center: Vec3, normal: Vec3, size: [f32; 2], color: Vec3, opacity: f32) -> Translucent {
        let n = normal.try_normalize().unwrap_or(Vec3::Z);
        let up = if n.y.abs() > 0.9 { Vec3::Z } else { Vec3::Y };
        let t = up.cross(n).normalize();
        let b = n.cross(t);
        let mut mesh = Mesh::default();
        for (x, y) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p = center + t * (x * size[0] * 0.5) + b * (y * size[1] * 0.5);
            mesh.vertices.push(Vertex::new(p.into(), n.into(), [(x + 1.0) * 0.5, (y + 1.0) * 0.5]));
        }
        mesh.indices = vec![0, 1, 2, 0, 2, 3];
        mesh.compute_tangents();
        Translucent { mesh, color, opacity }
    }
}

/// A scene ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The mesh.
    pub mesh: Mesh,
    /// Millimetres per mesh unit.
    pub mm_per_unit: f32,
    /// Material.
    pub material: Material,
    /// Lights (at most [`MAX_LIGHTS`]).
    pub lights: Vec<Light>,
    /// Translucent shadow casters (they cast coloured shadows; they are not drawn).
    pub translucent: Vec<Translucent>,
    /// Camera.
    pub camera: Camera,
    /// Quality knobs.
    pub quality: Quality,
    /// Output width and height.
    pub output: [u32; 2],
    /// Exposure multiplier before tone mapping.
    pub exposure: f32,
}

/// Most lights a scene may have.
pub use crate::shader_constants::MAX_LIGHTS;

/// Side of the geometry map [`Scene::with_mesh`] bakes; a scene file's is its `bake_size`,
/// at most [`GEOMETRY_MAP_MAX`].
pub const GEOMETRY_MAP_SIZE: u32 = 256;

/// The largest geometry map a scene file bakes (a ray cast per texel: about 1 s for the
/// scan at 512² on one core).
pub const GEOMETRY_MAP_MAX: u32 = 512;

impl Scene {
    /// The key light: the first one that casts shadows.
    pub fn key_light(&self) -> Option<usize> {
        self.lights.iter().position(|l| l.shadows)
    }
}

impl Scene {
    /// A scene around any mesh with a constant default skin material, the given lights,
    /// a camera framing it from +Z and the seed's blur ([`Quality::seed_blur`]). For tests
    /// and embedding.
    pub fn with_mesh(mesh: Mesh, mm_per_unit: f32, lights: Vec<Light>) -> Scene {
        let mut s = Scene::with_mesh_and_material(mesh, mm_per_unit, None);
        s.lights = lights;
        s
    }

    /// As [`Scene::with_mesh`] with no lights and `material`, which must be made for this
    /// mesh's UVs; `None` is the constant default skin, with the geometry map baked here.
    pub fn with_mesh_and_material(mesh: Mesh, mm_per_unit: f32, material: Option<Material>) -> Scene {
        let (c, r) = mesh.bounding_sphere();
        let material = material.unwrap_or_else(|| {
            let geometry_map = bake::geometry::geometry_map(&mesh, mm_per_unit, GEOMETRY_MAP_SIZE);
            Material {
                albedo: TextureData::constant(TexelFormat::Srgba8, [0.62, 0.4, 0.32, 1.0]),
                normal: TextureData::constant(TexelFormat::Rgba8, [0.5, 0.5, 1.0, 1.0]),
                specular: TextureData::constant(TexelFormat::R8, [0.5; 4]),
                exponent: TextureData::constant(TexelFormat::R8, [0.5; 4]),
                kernel_size_map: TextureData::constant(TexelFormat::R8, [0.5; 4]),
                geometry_map,
                max_radius_mm: 6.0,
                exponent_range: [10.0, 60.0],
                specular_scale: 1.0,
                rim: 0.5,
                f0: 0.028,
                transmittance: 0.0,
            }
        });
        Scene {
            material,
            translucent: vec![],
            mesh,
            mm_per_unit,
            lights: vec![],
            camera: Camera::framing(c, r, 30.0),
            quality: Quality::seed_blur(),
            output: [256, 256],
            exposure: 1.0,
        }
    }
}

impl Light {
    /// A directional light toward `to_light` (normalized here).
    pub fn directional(to_light: Vec3, radiance: Vec3, shadows: bool) -> Light {
        Light { kind: LightKind::Directional { to_light: to_light.normalize_or(Vec3::Y) }, radiance, shadows }
    }
}

/// Standard views around a scene's camera target, for the CLI and the benchmarks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// The scene's own camera.
    Scene,
    /// From +Z, at the scene camera's distance.
    Front,
    /// From +X.
    Profile,
    /// From −Z.
    Back,
    /// From the front at 0.45 × the distance.
    Close,
    /// From the front at 4 × the distance.
    Far,
}

impl View {
    /// Every view, in bench order.
    pub const ALL: [View; 5] = [View::Front, View::Profile, View::Back, View::Close, View::Far];

    /// Parses `scene|front|profile|back|close|far`.
    pub fn parse(s: &str) -> Option<View> {
        Some(match s {
            "scene" => View::Scene,
            "front" => View::Front,
            "profile" => View::Profile,
            "back" => View::Back,
            "close" => View::Close,
            "far" => View::Far,
            _ => return None,
        })
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            View::Scene => "scene",
            View::Front => "front",
            View::Profile => "profile",
            View::Back => "back",
            View::Close => "close",
            View::Far => "far",
        }
    }
}

impl Scene {
    /// Sets the camera to `view` (orbiting the scene camera's target at its distance).
    pub fn set_view(&mut self, view: View) {
        let c = self.camera;
        let d = (c.position - c.target).length().max(1e-6);
        let (dir, dist) = match view {
            View::Scene => return,
            View::Front => (Vec3::Z, d),
            View::Profile => (Vec3::X, d),
            View::Back => (Vec3::NEG_Z, d),
            View::Close => (Vec3::Z, d * 0.45),
            View::Far => (Vec3::Z, d * 4.0),
        };
        let (_, r) = self.mesh.bounding_sphere();
        self.camera = Camera {
            position: c.target + (dir + Vec3::Y * 0.08).normalize() * dist,
            target: c.target,
            fov_deg: c.fov_deg,
            near: (dist - r * 1.5).max(dist * 0.01),
            far: dist + r * 2.0,
        };
    }
}

/// A union-find over `n` items (the built-in head's pieces, the atlas's charts): each set's
/// root is its least item, so the sets' roots do not depend on the order of the joins.
pub(crate) struct Sets(Vec<u32>);

impl Sets {
    pub(crate) fn new(n: usize) -> Sets {
        Sets((0..n as u32).collect())
    }
    pub(crate) fn find(&mut self, mut i: u32) -> u32 {
        while self.0[i as usize] != i {
            let up = self.0[self.0[i as usize] as usize];
            self.0[i as usize] = up;
            i = up;
        }
        i
    }
    pub(crate) fn join(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a.max(b) as usize] = a.min(b);
        }
    }
}

/// `f` over `0..n` on the machine's two cores (the meshing's and the flattening's loops), in
/// order: items handed out in chunks of about a 64th, so uneven work (one large chart among
/// small ones) still shares out.
pub(crate) fn par_map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let chunk = n.div_ceil(64).max(1);
    let next = AtomicUsize::new(0);
    let mut parts: Vec<(usize, Vec<T>)> = std::thread::scope(|scope| {
        let work = || {
            let mut done = vec![];
            loop {
                let start = next.fetch_add(chunk, Ordering::Relaxed);
                if start >= n {
                    break done;
                }
                done.push((start, (start..(start + chunk).min(n)).map(&f).collect::<Vec<T>>()));
            }
        };
        let other = scope.spawn(work);
        let mut mine = work();
        mine.extend(other.join().expect("the second core's thread"));
        mine
    });
    parts.sort_by_key(|p| p.0);
    parts.into_iter().flat_map(|p| p.1).collect()
}
