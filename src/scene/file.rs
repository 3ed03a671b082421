//! The TOML scene format. A file needs only `mesh` and what differs from the defaults
//! (`dermis init` writes them all, commented; [`super::keys`] lists them). Unknown keys,
//! wrong types and out-of-range values are errors that name the file; a file with several
//! problems gets them all at once, each with its line. Paths are relative to the scene file.

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::bake::{bake, FloatMap};
use super::builtin_head;
use super::texture::{TexelFormat, TextureData};
use super::validate::{self, Problem};
use super::{Camera, Light, LightKind, Material, Mesh, Scene};
use crate::error::{Error, Result};

/// Millimetres per mesh unit when a scene leaves `mm_per_unit` out: the built-in head's
/// (and, near enough, the Lee Perry-Smith scan's).
pub const DEFAULT_MM_PER_UNIT: f32 = 45.0;

/// A scene file as written, with every key it leaves out at its default.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneFile {
    /// `"builtin"` or a path to an OBJ. The one key a file must have.
    pub mesh: String,
    /// Millimetres per mesh unit (default [`DEFAULT_MM_PER_UNIT`]).
    pub mm_per_unit: f32,
    /// Uniform scale applied to the mesh at load (mm_per_unit is divided by it).
    pub scale: f32,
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
            mm_per_unit: DEFAULT_MM_PER_UNIT,
            scale: 1.0,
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
    fn rgb(self) -> [f32; 3] {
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
            direction: Some([-0.45, 0.5, 0.75]),
            color: [1.0, 0.95, 0.88],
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

/// How the blur treats texels outside the mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DilateMode {
    /// No dilation: a plain blur.
    Off,
    /// The slides' rule: if any sample has alpha 1.0, copy the sample with the lowest alpha.
    /// Texels next to a seam then stay unblurred, which leaves a thin line along the scan's
    /// back-of-head cut.
    Slides,
    /// Coverage-weighted blur: outside samples get no weight and outside texels stay
    /// outside. It needs no dilation, because the final pass divides by coverage too, and it
    /// lets early-Z culling skip the gutters. No seam line; the default.
    #[default]
    Coverage,
}

impl DilateMode {
    /// Every mode, as a scene file names it.
    pub const NAMES: [(&'static str, DilateMode); 3] =
        [("coverage", DilateMode::Coverage), ("slides", DilateMode::Slides), ("off", DilateMode::Off)];

    /// The name a scene file uses.
    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|(_, m)| *m == self).map_or("coverage", |(n, _)| n)
    }

    /// Whether texels outside the mesh must run the blur (to be dilated into).
    pub fn blurs_gutter(self) -> bool {
        self == DilateMode::Slides
    }

    /// The specialization constant value of the blur shader.
    pub fn shader_value(self) -> u32 {
        match self {
            DilateMode::Off => 0,
            DilateMode::Slides => 1,
            DilateMode::Coverage => 2,
        }
    }
}

/// Blur kernel shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum KernelKind {
    /// The seed's uniform Poisson disc, radius = kernel size × `max_radius_mm`.
    #[default]
    Uniform,
    /// Taps and weights importance-sampled from d'Eon's profile (per channel), scaled by
    /// the kernel size (1 = the profile itself); `max_radius_mm` does not apply.
    Profile,
    /// The peer: d'Eon's separable sum of six Gaussians (18 passes; `blur_taps` per 1-D
    /// pass; `blur_passes` > 0 turns it on).
    Sog,
}

impl KernelKind {
    /// Every kernel, as a scene file names it.
    pub const NAMES: [(&'static str, KernelKind); 3] =
        [("uniform", KernelKind::Uniform), ("profile", KernelKind::Profile), ("sog", KernelKind::Sog)];

    /// The name a scene file uses.
    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|(_, k)| *k == self).map_or("uniform", |(n, _)| n)
    }
}

/// The `[quality]` table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    /// Light-map side, texels.
    pub light_map: u32,
    /// Shadow-map side, texels.
    pub shadow_map: u32,
    /// Poisson taps per blur pass (including the centre).
    pub blur_taps: u32,
    /// Blur passes.
    pub blur_passes: u32,
    /// Dilation rule.
    pub dilate: DilateMode,
    /// Kernel shape.
    pub kernel: KernelKind,
    /// PCF radius, shadow-map texels.
    pub pcf_radius: f32,
    /// PCF taps: an n × n grid of bilinear compares over ± the radius (1..=8; 3 = 9 taps).
    pub pcf_grid: u32,
    /// Early-Z culling of the blur.
    pub culling: bool,
    /// Culling margin, in blur reaches (the disc radius, or the profile kernel's farthest
    /// tap): the early-Z tests are widened so that texels up to this many reaches outside
    /// the visible set still run the blur (0: none).
    pub cull_margin: f32,
    /// Seed of the Poisson tap table.
    pub seed: u64,
    /// RGBA32F light maps instead of RGBA16F (twice the memory and bandwidth).
    pub fp32_light_map: bool,
}

/// The names [`Quality::preset`] takes.
pub const PRESETS: [&str; 3] = ["fast", "default", "high"];

impl Quality {
    /// Applies a named preset: `fast`, `default` or `high`, picked from the Pareto front
    /// of `dermis sweep` on both heads (bench/RESULTS.md): the profile-matched kernel, one
    /// pass, 8 / 16 / 32 taps, light map 512 / 512 / 1024.
    pub fn preset(mut self, name: &str) -> Option<Quality> {
        let (light_map, taps) = match name {
            "fast" => (512, 8),
            "default" => (512, 16),
            "high" => (1024, 32),
            _ => return None,
        };
        self.light_map = light_map;
        self.blur_taps = taps;
        self.blur_passes = 1;
        self.kernel = KernelKind::Profile;
        Some(self)
    }

    /// The seed's blur: a uniform Poisson disc of 16 taps in two passes over a 1024² light
    /// map (the paper's setting, and the default scene's). [`Scene::with_mesh`] uses it.
    pub fn seed_blur() -> Quality {
        Quality { light_map: 1024, blur_taps: 16, blur_passes: 2, kernel: KernelKind::Uniform, ..Quality::default() }
    }
}

impl Default for Quality {
    /// What a scene's `[quality]` leaves out reads as: the `default` preset (light map 512,
    /// the profile-matched kernel, 16 taps, one pass) and, for the keys the preset leaves
    /// alone, the default scene's settings.
    fn default() -> Self {
        let base = Quality {
            light_map: 1024,
            shadow_map: 1024,
            blur_taps: 16,
            blur_passes: 2,
            dilate: DilateMode::Coverage,
            kernel: KernelKind::Uniform,
            pcf_radius: 1.5,
            pcf_grid: 3,
            culling: false,
            cull_margin: 1.0,
            seed: 1,
            fp32_light_map: false,
        };
        base.preset("default").unwrap_or(base)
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
        let (file, problems) = super::read::read(text).map_err(|e| Error::asset(path, format!("scene: {e}")))?;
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
    /// [`Quality::validate`] and [`Scene::validate`] on the file's values, and those only a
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
        validate::positive("mm_per_unit", self.mm_per_unit, &mut p);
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

    /// Resolves the file into a [`Scene`]: loads or bakes every map. `base` is the folder
    /// relative paths start from; `path` names the file in errors. A file with no light gets
    /// [`LightFile::default_key`] (see [`SceneFile::notes`]).
    pub fn resolve(&self, base: &Path, path: &Path) -> Result<Scene> {
        let problems = self.validate();
        if !problems.is_empty() {
            return Err(validate::problems_error(path, &problems));
        }
        let bad = |msg: String| Error::asset(path, msg);
        let quality = self.effective_quality().ok_or_else(|| bad("unknown preset".into()))?;
        let m = &self.material;

        let builtin = self.mesh == "builtin";
        let head = builtin.then(|| builtin_head::build(1));
        let mut mesh = match &head {
            Some(h) => h.mesh.clone(),
            None => Mesh::load_obj(&base.join(&self.mesh))?,
        };
        if self.scale != 1.0 {
            mesh.scale(self.scale);
        }
        let maps = head.as_ref().map(|h| builtin_head::bake_maps(h, m.bake_size));
        let unscaled = |v: [f32; 3]| Vec3::from(v) * self.scale;
        let load = |src: &Option<MapSource>,
                    fmt: TexelFormat,
                    default: [f32; 4],
                    builtin_map: Option<&FloatMap>,
                    mtl: &Option<PathBuf>|
         -> Result<TextureData> {
            let is_builtin = match src {
                None => true,
                Some(MapSource::Named(s)) => s == "builtin",
                Some(MapSource::Value { .. }) => false,
            };
            match src {
                _ if is_builtin => {
                    if let Some(map) = builtin_map {
                        Ok(TextureData::from_map(map, fmt))
                    } else if let Some(p) = mtl {
                        TextureData::load(p, fmt)
                    } else {
                        Ok(TextureData::constant(fmt, default))
                    }
                }
                None => unreachable!("None is builtin"),
                Some(MapSource::Named(file)) => TextureData::load(&base.join(file), fmt),
                Some(MapSource::Value { value, regions }) => {
                    let base_v = value.rgb();
                    if regions.is_empty() {
                        return Ok(TextureData::constant(fmt, [base_v[0], base_v[1], base_v[2], 1.0]));
                    }
                    let regions: Vec<(Vec3, f32, f32)> = regions
                        .iter()
                        .map(|r| (unscaled(r.center), r.radius.max(1e-6) * self.scale, r.value))
                        .collect();
                    let map = bake(&mesh, m.bake_size, m.bake_size, 1, 8, |s, out| {
                        let mut v = base_v[0];
                        for (c, r, val) in &regions {
                            let t = ((s.pos - *c).length() / r).clamp(0.0, 1.0);
                            let w = 1.0 - t * t * (3.0 - 2.0 * t);
                            v = v + (val - v) * w;
                        }
                        out[0] = v;
                    });
                    Ok(TextureData::from_map(&map, fmt))
                }
            }
        };
        let paths = mesh.material_paths.clone();
        let bm = maps.as_ref();
        let material = Material {
            albedo: load(&m.albedo, TexelFormat::Srgba8, [0.62, 0.4, 0.32, 1.0], bm.map(|b| &b.albedo), &paths.albedo)?,
            normal: load(&m.normal, TexelFormat::Rgba8, [0.5, 0.5, 1.0, 1.0], bm.map(|b| &b.normal), &paths.normal)?,
            specular: load(&m.specular, TexelFormat::R8, [0.5; 4], bm.map(|b| &b.specular), &paths.specular)?,
            exponent: load(&m.exponent, TexelFormat::R8, [0.5; 4], bm.map(|b| &b.exponent), &None)?,
            kernel_size_map: load(&m.kernel_size, TexelFormat::R8, [0.5; 4], bm.map(|b| &b.kernel_size), &None)?,
            max_radius_mm: m.max_radius_mm,
            exponent_range: m.exponent_range,
            specular_scale: m.specular_scale,
            rim: m.rim,
            f0: m.f0,
            transmittance: m.transmittance.max(0.0),
        };
        let mut translucent = vec![];
        for t in &self.translucent {
            let color = Vec3::from(t.color);
            let caster = match &t.mesh {
                Some(file) => {
                    let mut m = Mesh::load_obj(&base.join(file))?;
                    m.scale(self.scale);
                    super::Translucent { mesh: m, color, opacity: t.opacity }
                }
                None => super::Translucent::pane(
                    unscaled(t.center),
                    Vec3::from(t.normal),
                    [t.size[0] * self.scale, t.size[1] * self.scale],
                    color,
                    t.opacity,
                ),
            };
            translucent.push(caster);
        }

        let key = [LightFile::default_key()];
        let written = if self.lights.is_empty() { &key[..] } else { &self.lights[..] };
        let mut lights = Vec::new();
        for (i, l) in written.iter().enumerate() {
            lights.push(l.to_light(i, self.scale).map_err(|p| validate::problems_error(path, &p))?);
        }
        let (centre, radius) = mesh.bounding_sphere();
        let camera = self.camera.camera(centre, radius, self.scale);
        Ok(Scene {
            mesh,
            mm_per_unit: self.mm_per_unit / self.scale,
            material,
            lights,
            translucent,
            camera,
            quality,
            output: [self.output.width, self.output.height],
            exposure: self.output.exposure,
        })
    }
}

impl Scene {
    /// Loads a scene file. What [`SceneFile::notes`] says goes to the log as warnings; see
    /// [`Scene::load_with_notes`] to show it yourself.
    pub fn load(path: &Path) -> Result<Scene> {
        let (scene, notes) = Scene::load_with_notes(path)?;
        for n in notes {
            log::warn!("{}: {n}", path.display());
        }
        Ok(scene)
    }

    /// Loads a scene file, and returns with it what the file left to dermis that a user
    /// should hear about ([`SceneFile::notes`]).
    pub fn load_with_notes(path: &Path) -> Result<(Scene, Vec<String>)> {
        let f = SceneFile::load(path)?;
        let scene = f.resolve(path.parent().unwrap_or(Path::new(".")), path)?;
        Ok((scene, f.notes()))
    }

    /// The default scene: the built-in head, a warm key light from the upper left front,
    /// and a cool fill. Same as `assets/default.toml`.
    pub fn builtin_default() -> Result<Scene> {
        let p = Path::new("assets/default.toml");
        SceneFile::parse(DEFAULT_SCENE, p)?.resolve(Path::new("."), p)
    }

    /// Any OBJ with its MTL's textures (default skin where absent), framed automatically,
    /// lit by the default lights.
    pub fn from_mesh(obj: &Path, mm_per_unit: f32) -> Result<Scene> {
        let mut f = SceneFile::parse(DEFAULT_SCENE, Path::new("assets/default.toml"))?;
        f.mesh = obj.display().to_string();
        f.mm_per_unit = mm_per_unit;
        f.camera = CameraFile::default();
        f.material = MaterialFile::default();
        f.resolve(Path::new("."), obj)
    }
}

/// The default scene's text, embedded so a fresh clone renders without any file.
pub const DEFAULT_SCENE: &str = include_str!("../../assets/default.toml");
