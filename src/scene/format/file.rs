//! The TOML scene format. A file needs only `mesh` and what differs from the defaults
//! (`dermis init` writes them all, commented; [`crate::scene::format::keys`] lists them). Unknown keys,
//! wrong types and out-of-range values are errors that name the file; a file with several
//! problems gets them all at once, each with its line. Paths are relative to the scene file.

use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};
use crate::scene::format::validate::{self, Problem};
use crate::scene::quality::{Quality, PRESETS};
use crate::scene::uv::atlas::UvMode;
use crate::scene::{Camera, Light, LightKind};

/// Millimetres per unit of the built-in head (and, near enough, of the Lee Perry-Smith scan,
/// whose scenes state it). The one place the number is written.
pub const DEFAULT_MM_PER_UNIT: f32 = 45.0;

/// A scene file as written, with every key it leaves out at its default.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneFile {
    /// `"builtin"` or a path to an OBJ, glTF or GLB file. The one key a file must have.
    pub mesh: String,
    /// Millimetres per mesh unit. Left out: the mesh file's own unit (glTF's metre, the
    /// built-in head's [`DEFAULT_MM_PER_UNIT`]) or, for an OBJ, the one its size implies
    /// ([`crate::scene::import::units`]).
    pub mm_per_unit: Option<f32>,
    /// Uniform scale applied to the mesh at load (mm_per_unit is divided by it).
    pub scale: f32,
    /// Which UVs the light map uses: the asset's, or a generated diffusion atlas.
    pub uv: UvMode,
    /// Material maps.
    pub material: MaterialFile,
    /// Lights. When there are none, [`SceneFile::resolve`] adds [`LightFile::default_key`]
    /// and [`SceneFile::notes`] says so.
    pub lights: Vec<LightFile>,
    /// Translucent shadow casters.
    pub translucent: Vec<TranslucentFile>,
    /// Camera; framed automatically where a key (or the whole table) is left out.
    pub camera: CameraFile,
    /// A named preset (`fast`, `default`, `high`): sets the light-map size, taps, passes and
    /// kernel, overriding those four `[quality]` keys. Chosen from the sweep's Pareto front.
    pub preset: Option<String>,
    /// Quality knobs.
    pub quality: Quality,
    /// Output.
    pub output: OutputFile,
}

impl Default for SceneFile {
    /// The built-in head with every default: what a file holding only `mesh = "builtin"`
    /// reads as.
    fn default() -> Self {
        SceneFile {
            mesh: "builtin".into(),
            mm_per_unit: None,
            scale: 1.0,
            uv: UvMode::Auto,
            material: MaterialFile::default(),
            lights: vec![],
            translucent: vec![],
            camera: CameraFile::default(),
            preset: None,
            quality: Quality::default(),
            output: OutputFile::default(),
        }
    }
}

/// Where a map comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum MapSource {
    /// `"builtin"` (the built-in head's map, or the default for other meshes) or a file path.
    Named(String),
    /// A constant, optionally with spherical regions (mesh units) blended in, baked by dermis.
    Value {
        /// Base value (one number, or three for colour).
        value: ValueOrRgb,
        /// Regions with another value, falling off smoothly to the base.
        regions: Vec<Region>,
    },
}

/// One number or an RGB triple.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ValueOrRgb {
    /// Scalar.
    Scalar(f32),
    /// Colour.
    Rgb([f32; 3]),
}

impl ValueOrRgb {
    pub(in crate::scene) fn rgb(self) -> [f32; 3] {
        match self {
            ValueOrRgb::Scalar(v) => [v; 3],
            ValueOrRgb::Rgb(c) => c,
        }
    }
}

/// A sphere of another value in a procedural map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region {
    /// Centre, mesh units.
    pub center: [f32; 3],
    /// Radius, mesh units.
    pub radius: f32,
    /// Value inside.
    pub value: f32,
}

/// The `[material]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialFile {
    /// Albedo (sRGB). `None` is `"builtin"`.
    pub albedo: Option<MapSource>,
    /// Tangent normal map.
    pub normal: Option<MapSource>,
    /// Specular intensity.
    pub specular: Option<MapSource>,
    /// Specular exponent (0..1 over `exponent_range`).
    pub exponent: Option<MapSource>,
    /// Kernel-size map (0..1 of `max_radius_mm`).
    pub kernel_size: Option<MapSource>,
    /// Blur radius in mm at kernel size 1.
    pub max_radius_mm: f32,
    /// Exponent range.
    pub exponent_range: [f32; 2],
    /// Specular scale.
    pub specular_scale: f32,
    /// Rim light scale.
    pub rim: f32,
    /// Fresnel F0.
    pub f0: f32,
    /// Size of maps dermis bakes.
    pub bake_size: u32,
    /// Scale of the light transmitted through thin parts (0: off).
    pub transmittance: f32,
}

impl Default for MaterialFile {
    /// The default scene's material (`assets/default.toml`): every map `"builtin"`.
    fn default() -> Self {
        MaterialFile {
            albedo: None,
            normal: None,
            specular: None,
            exponent: None,
            kernel_size: None,
            max_radius_mm: 6.0,
            exponent_range: [12.0, 70.0],
            specular_scale: 0.6,
            rim: 0.6,
            f0: 0.028,
            bake_size: 512,
            transmittance: 1.0,
        }
    }
}

/// A `[[light]]` entry.
#[derive(Clone, Debug, PartialEq)]
pub struct LightFile {
    /// `"directional"` or `"spot"`.
    pub kind: String,
    /// Directional: direction toward the light.
    pub direction: Option<[f32; 3]>,
    /// Spot: position.
    pub position: Option<[f32; 3]>,
    /// Spot: the point it aims at.
    pub target: Option<[f32; 3]>,
    /// Spot: outer half-angle, degrees.
    pub angle_deg: f32,
    /// Linear RGB colour.
    pub color: [f32; 3],
    /// Intensity multiplier.
    pub intensity: f32,
    /// Casts shadows (the first such light is the key light).
    pub shadows: bool,
}

impl Default for LightFile {
    /// What each key a `[[light]]` leaves out reads as: a white, unit, unshadowed light.
    /// `kind` and its `direction` (or `position` and `target`) have no default that means
    /// anything; they must be written.
    fn default() -> Self {
        LightFile {
            kind: "directional".into(),
            direction: None,
            position: None,
            target: None,
            angle_deg: 30.0,
            color: [1.0; 3],
            intensity: 1.0,
            shadows: false,
        }
    }
}

impl LightFile {
    /// The default scene's key light: warm, from the upper left front, casting shadows.
    /// A scene with no `[[light]]` gets it.
    pub fn default_key() -> LightFile {
        LightFile {
            direction: Some([-0.5, 0.45, 0.74]),
            color: [1.0, 0.94, 0.86],
            intensity: 1.7,
            shadows: true,
            ..LightFile::default()
        }
    }

    /// The light this entry describes, with positions scaled by `scale`; or every problem
    /// with it (`i` is its index, for the messages).
    pub fn to_light(&self, i: usize, scale: f32) -> std::result::Result<Light, Vec<Problem>> {
        let key = |k: &str| format!("light[{i}].{k}");
        let mut problems = vec![];
        let radiance = Vec3::from(self.color) * self.intensity;
        validate::radiance(i, radiance, &mut problems);
        let vec = |problems: &mut Vec<Problem>, name: &str, v: Option<[f32; 3]>| match v {
            Some(v) if v.iter().all(|c| c.is_finite()) => Some(Vec3::from(v) * scale),
            Some(v) => {
                problems.push(Problem::new(key(name), format!("{} = {v:?} must be finite", key(name))));
                None
            }
            None => {
                problems.push(Problem::new(key(name), format!("light[{i}]: a {} light needs `{name}`", self.kind)));
                None
            }
        };
        let kind = match self.kind.as_str() {
            "directional" => vec(&mut problems, "direction", self.direction).and_then(|d| match d.try_normalize() {
                Some(to_light) => Some(LightKind::Directional { to_light }),
                None => {
                    problems.push(Problem::new(key("direction"), format!("{}: zero direction", key("direction"))));
                    None
                }
            }),
            "spot" => {
                let p = vec(&mut problems, "position", self.position);
                let t = vec(&mut problems, "target", self.target);
                match (p, t) {
                    (Some(p), Some(t)) => match (t - p).try_normalize() {
                        Some(axis) => {
                            let a = self.angle_deg.clamp(0.1, 89.0).to_radians();
                            Some(LightKind::Spot { position: p, axis, cos_outer: a.cos(), cos_inner: (a * 0.8).cos() })
                        }
                        None => {
                            problems.push(Problem::new(key("target"), format!("light[{i}]: target equals position")));
                            None
                        }
                    },
                    _ => None,
                }
            }
            k => {
                problems.push(Problem::new(
                    key("kind"),
                    format!("light[{i}]: unknown kind \"{k}\" (allowed: \"directional\", \"spot\")"),
                ));
                None
            }
        };
        match kind {
            Some(kind) if problems.is_empty() => Ok(Light { kind, radiance, shadows: self.shadows }),
            _ => Err(problems),
        }
    }
}

/// A `[[translucent]]` caster: a pane, or an OBJ.
#[derive(Clone, Debug, PartialEq)]
pub struct TranslucentFile {
    /// An OBJ (relative to the scene); without it, a pane from `center`, `normal`, `size`.
    pub mesh: Option<String>,
    /// Pane centre (mesh units).
    pub center: [f32; 3],
    /// Pane normal.
    pub normal: [f32; 3],
    /// Pane width and height (mesh units).
    pub size: [f32; 2],
    /// Linear colour it lets through. Must be written.
    pub color: [f32; 3],
    /// 0..1. Must be written.
    pub opacity: f32,
}

impl Default for TranslucentFile {
    /// A clear unit pane at the origin facing +Z: what each left-out key reads as
    /// (`color` and `opacity` must be written).
    fn default() -> Self {
        TranslucentFile {
            mesh: None,
            center: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
            size: [1.0, 1.0],
            color: [1.0; 3],
            opacity: 0.0,
        }
    }
}

/// The `[camera]` table. Every key may be left out: the target is then the mesh's
/// bounding-sphere centre and the eye looks at it from +Z, at the distance that fits the
/// sphere in `fov_deg`; near and far follow from the distance and the sphere.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraFile {
    /// Eye.
    pub position: Option<[f32; 3]>,
    /// Look-at point.
    pub target: Option<[f32; 3]>,
    /// Vertical FOV, degrees.
    pub fov_deg: f32,
    /// Near plane.
    pub near: Option<f32>,
    /// Far plane.
    pub far: Option<f32>,
}

impl Default for CameraFile {
    /// Framed automatically, 30° vertical field of view.
    fn default() -> Self {
        CameraFile { position: None, target: None, fov_deg: 30.0, near: None, far: None }
    }
}

impl CameraFile {
    /// The camera for a mesh with this bounding sphere (`scale`: the scene's scale, applied
    /// to positions and planes written in the file).
    pub fn camera(&self, centre: Vec3, radius: f32, scale: f32) -> Camera {
        let scaled = |v: [f32; 3]| Vec3::from(v) * scale;
        let mut cam = match (self.position, self.target) {
            (None, None) => Camera::framing(centre, radius, self.fov_deg),
            (pos, tgt) => {
                let target = tgt.map(scaled).unwrap_or(centre);
                let position = pos.map(scaled).unwrap_or_else(|| {
                    let framed = Camera::framing(centre, radius, self.fov_deg);
                    target + (framed.position - framed.target)
                });
                let dist = (position - target).length();
                Camera {
                    position,
                    target,
                    fov_deg: self.fov_deg,
                    near: (dist - radius * 1.5).max(dist * 0.01).max(1e-6),
                    far: dist + radius * 2.0,
                }
            }
        };
        if let Some(n) = self.near {
            cam.near = n * scale;
        }
        if let Some(f) = self.far {
            cam.far = f * scale;
        }
        cam
    }
}

/// The `[output]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputFile {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Exposure.
    pub exposure: f32,
}

impl Default for OutputFile {
    fn default() -> Self {
        OutputFile { width: 768, height: 768, exposure: 1.0 }
    }
}

/// Largest side of any map or output dermis accepts before asking the device.
pub const MAX_SIZE: u32 = 16384;

/// Largest side of a map dermis bakes (`material.bake_size`).
pub const MAX_BAKE_SIZE: u32 = 4096;

impl SceneFile {
    /// Parses TOML text; `path` names the file in errors. Every problem of the file, from
    /// unknown keys and wrong types to out-of-range values (all of [`SceneFile::validate`]),
    /// comes back in one error, each with its line and column.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let (file, problems) =
            crate::scene::format::read::read(text).map_err(|e| Error::asset(path, format!("scene: {e}")))?;
        if problems.is_empty() {
            Ok(file)
        } else {
            Err(validate::problems_error(path, &problems))
        }
    }

    /// Reads and parses a scene file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::asset(path, e))?;
        Self::parse(&text, path)
    }

    /// The quality the scene renders with: `[quality]` with the preset, if any, applied.
    /// `None` for an unknown preset.
    pub fn effective_quality(&self) -> Option<Quality> {
        match &self.preset {
            Some(p) => self.quality.preset(p),
            None => Some(self.quality),
        }
    }

    /// Every problem with the values, without touching a file: the checks of
    /// [`Quality::validate`] and [`Scene::validate`](crate::Scene::validate) on the file's values, and those only a
    /// file has (the preset's name, `scale`, `bake_size`, each light's kind and the keys it
    /// needs). The keys are paths (`quality.light_map`, `light[1].direction`).
    pub fn validate(&self) -> Vec<Problem> {
        let mut p = vec![];
        match self.effective_quality() {
            Some(q) => p.extend(q.validate()),
            None => p.push(Problem::new(
                "preset",
                format!(
                    "preset = {:?} is not a preset (allowed: {})",
                    self.preset.as_deref().unwrap_or_default(),
                    PRESETS.map(|n| format!("\"{n}\"")).join(", ")
                ),
            )),
        }
        validate::output(self.output.width, self.output.height, &mut p);
        if let Some(mm) = self.mm_per_unit {
            validate::positive("mm_per_unit", mm, &mut p);
        }
        validate::positive("scale", self.scale, &mut p);
        let m = &self.material;
        validate::material(m.max_radius_mm, m.exponent_range, &mut p);
        validate::in_range("material.bake_size", m.bake_size, 1, MAX_BAKE_SIZE, &mut p);
        validate::light_count(self.lights.len(), &mut p);
        for (i, l) in self.lights.iter().enumerate() {
            if let Err(e) = l.to_light(i, 1.0) {
                p.extend(e);
            }
        }
        for (i, t) in self.translucent.iter().enumerate() {
            validate::translucent(i, Vec3::from(t.color), t.opacity, &mut p);
        }
        p
    }

    /// What the file leaves to dermis that a user should hear about: one line each. Today:
    /// no `[[light]]`, so the default key light is added.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = vec![];
        if self.lights.is_empty() {
            let k = LightFile::default_key();
            notes.push(format!(
                "no [[light]]: added the default key light (directional toward {:?}, colour {:?} x {}, casting shadows)",
                k.direction.unwrap_or_default(),
                k.color,
                k.intensity
            ));
        }
        notes
    }
}

/// The default scene's text, embedded so a fresh clone renders without any file.
pub const DEFAULT_SCENE: &str = include_str!("../../../assets/default.toml");
