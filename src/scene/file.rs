//! The TOML scene format. Unknown keys, wrong types and out-of-range values are errors
//! that name the file. Paths are relative to the scene file.

use std::path::{Path, PathBuf};

use glam::Vec3;
use serde::Deserialize;

use super::bake::{bake, FloatMap};
use super::builtin_head;
use super::texture::{TexelFormat, TextureData};
use super::{Camera, Light, LightKind, Material, Mesh, Scene, MAX_LIGHTS};
use crate::error::{Error, Result};

/// A scene file as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// `"builtin"` or a path to an OBJ.
    pub mesh: String,
    /// Millimetres per mesh unit (the scan: about 45).
    pub mm_per_unit: f32,
    /// Uniform scale applied to the mesh at load (mm_per_unit is divided by it).
    #[serde(default = "one")]
    pub scale: f32,
    /// Material maps.
    #[serde(default)]
    pub material: MaterialFile,
    /// Lights.
    #[serde(rename = "light", default)]
    pub lights: Vec<LightFile>,
    /// Translucent shadow casters.
    #[serde(rename = "translucent", default)]
    pub translucent: Vec<TranslucentFile>,
    /// Camera; framed automatically when absent.
    pub camera: Option<CameraFile>,
    /// A named preset (`fast`, `default`, `high`): sets the light-map size, taps, passes and
    /// kernel, overriding those four `[quality]` keys. Chosen from the sweep's Pareto front.
    pub preset: Option<String>,
    /// Quality knobs.
    #[serde(default)]
    pub quality: Quality,
    /// Output.
    #[serde(default)]
    pub output: OutputFile,
}

fn one() -> f32 {
    1.0
}

/// Where a map comes from.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum MapSource {
    /// `"builtin"` (the built-in head's map, or the default for other meshes) or a file path.
    Named(String),
    /// A constant, optionally with spherical regions (mesh units) blended in, baked by dermis.
    Value {
        /// Base value (one number, or three for colour).
        value: ValueOrRgb,
        /// Regions with another value, falling off smoothly to the base.
        #[serde(default)]
        regions: Vec<Region>,
    },
}

/// One number or an RGB triple.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(untagged)]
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
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Centre, mesh units.
    pub center: [f32; 3],
    /// Radius, mesh units.
    pub radius: f32,
    /// Value inside.
    pub value: f32,
}

/// The `[material]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    /// Albedo (sRGB).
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
    fn default() -> Self {
        MaterialFile {
            albedo: None,
            normal: None,
            specular: None,
            exponent: None,
            kernel_size: None,
            max_radius_mm: 6.0,
            exponent_range: [10.0, 60.0],
            specular_scale: 1.0,
            rim: 0.5,
            f0: 0.028,
            bake_size: 512,
            transmittance: 0.0,
        }
    }
}

/// A `[[light]]` entry.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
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
    #[serde(default = "default_angle")]
    pub angle_deg: f32,
    /// Linear RGB colour.
    #[serde(default = "white")]
    pub color: [f32; 3],
    /// Intensity multiplier.
    #[serde(default = "one")]
    pub intensity: f32,
    /// Casts shadows (the first such light is the key light).
    #[serde(default)]
    pub shadows: bool,
}

fn default_angle() -> f32 {
    30.0
}
fn white() -> [f32; 3] {
    [1.0; 3]
}

/// A `[[translucent]]` caster: a pane, or an OBJ.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TranslucentFile {
    /// An OBJ (relative to the scene); without it, a pane from `center`, `normal`, `size`.
    pub mesh: Option<String>,
    /// Pane centre (mesh units).
    #[serde(default)]
    pub center: [f32; 3],
    /// Pane normal.
    #[serde(default = "plus_z")]
    pub normal: [f32; 3],
    /// Pane width and height (mesh units).
    #[serde(default = "unit2")]
    pub size: [f32; 2],
    /// Linear colour it lets through.
    pub color: [f32; 3],
    /// 0..1.
    pub opacity: f32,
}

fn plus_z() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}
fn unit2() -> [f32; 2] {
    [1.0, 1.0]
}

/// The `[camera]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Eye.
    pub position: [f32; 3],
    /// Look-at point.
    pub target: [f32; 3],
    /// Vertical FOV, degrees.
    #[serde(default = "default_fov")]
    pub fov_deg: f32,
    /// Near plane.
    pub near: Option<f32>,
    /// Far plane.
    pub far: Option<f32>,
}

fn default_fov() -> f32 {
    30.0
}

/// How the blur treats texels outside the mesh.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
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
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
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

/// The `[quality]` table.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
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
}

impl Default for Quality {
    fn default() -> Self {
        Quality {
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
        }
    }
}

/// The `[output]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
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

impl SceneFile {
    /// Parses TOML text; `path` names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        toml::from_str(text).map_err(|e| Error::asset(path, format!("scene: {e}")))
    }

    /// Reads and parses a scene file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::asset(path, e))?;
        Self::parse(&text, path)
    }

    /// Resolves the file into a [`Scene`]: loads or bakes every map. `base` is the folder
    /// relative paths start from; `path` names the file in errors.
    pub fn resolve(&self, base: &Path, path: &Path) -> Result<Scene> {
        let bad = |msg: String| Error::asset(path, msg);
        let quality = match &self.preset {
            Some(p) => self.quality.preset(p).ok_or_else(|| bad(format!("preset '{p}' (fast, default or high)")))?,
            None => self.quality,
        };
        let q = &quality;
        for (name, v) in [
            ("quality.light_map", q.light_map),
            ("quality.shadow_map", q.shadow_map),
            ("output.width", self.output.width),
            ("output.height", self.output.height),
        ] {
            if v == 0 || v > MAX_SIZE {
                return Err(bad(format!("{name} = {v} is outside 1..={MAX_SIZE}")));
            }
        }
        if q.blur_taps == 0 || q.blur_taps as usize > crate::kernel::MAX_TAPS {
            return Err(bad(format!("quality.blur_taps = {} is outside 1..={}", q.blur_taps, crate::kernel::MAX_TAPS)));
        }
        if q.pcf_grid == 0 || q.pcf_grid > 8 {
            return Err(bad(format!("quality.pcf_grid = {} is outside 1..=8", q.pcf_grid)));
        }
        if q.blur_passes > 16 {
            return Err(bad(format!("quality.blur_passes = {} is over 16", q.blur_passes)));
        }
        let positive = |name: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(format!("{name} = {v} must be positive")))
            }
        };
        positive("mm_per_unit", self.mm_per_unit)?;
        positive("scale", self.scale)?;
        let m = &self.material;
        if !(m.max_radius_mm.is_finite() && m.max_radius_mm >= 0.0) {
            return Err(bad(format!("material.max_radius_mm = {} must be >= 0", m.max_radius_mm)));
        }
        if m.exponent_range.iter().any(|e| !e.is_finite() || *e < 0.0) {
            return Err(bad("material.exponent_range must be finite and >= 0".into()));
        }
        if m.bake_size == 0 || m.bake_size > 4096 {
            return Err(bad(format!("material.bake_size = {} is outside 1..=4096", m.bake_size)));
        }
        if self.lights.len() > MAX_LIGHTS {
            return Err(bad(format!("{} lights; at most {MAX_LIGHTS}", self.lights.len())));
        }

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
        for (i, t) in self.translucent.iter().enumerate() {
            if !(0.0..=1.0).contains(&t.opacity) || t.color.iter().any(|c| !c.is_finite() || *c < 0.0) {
                return Err(bad(format!("translucent {i}: opacity must be in 0..=1 and colour finite, >= 0")));
            }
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

        let mut lights = Vec::new();
        for (i, l) in self.lights.iter().enumerate() {
            let c = Vec3::from(l.color) * l.intensity;
            if !c.is_finite() || c.min_element() < 0.0 {
                return Err(bad(format!("light {i}: colour x intensity must be finite and >= 0")));
            }
            let kind = match l.kind.as_str() {
                "directional" => {
                    let d = Vec3::from(
                        l.direction.ok_or_else(|| bad(format!("light {i}: directional needs `direction`")))?,
                    );
                    LightKind::Directional {
                        to_light: d.try_normalize().ok_or_else(|| bad(format!("light {i}: zero direction")))?,
                    }
                }
                "spot" => {
                    let p = unscaled(l.position.ok_or_else(|| bad(format!("light {i}: spot needs `position`")))?);
                    let t = unscaled(l.target.ok_or_else(|| bad(format!("light {i}: spot needs `target`")))?);
                    let axis =
                        (t - p).try_normalize().ok_or_else(|| bad(format!("light {i}: target equals position")))?;
                    let a = l.angle_deg.clamp(0.1, 89.0).to_radians();
                    LightKind::Spot { position: p, axis, cos_outer: a.cos(), cos_inner: (a * 0.8).cos() }
                }
                k => return Err(bad(format!("light {i}: unknown kind '{k}' (directional or spot)"))),
            };
            lights.push(Light { kind, radiance: c, shadows: l.shadows });
        }
        let (centre, radius) = mesh.bounding_sphere();
        let camera = match &self.camera {
            Some(c) => {
                let pos = unscaled(c.position);
                let tgt = unscaled(c.target);
                let dist = (pos - tgt).length();
                Camera {
                    position: pos,
                    target: tgt,
                    fov_deg: c.fov_deg,
                    near: c.near.map(|n| n * self.scale).unwrap_or((dist - radius * 1.5).max(dist * 0.01).max(1e-6)),
                    far: c.far.map(|f| f * self.scale).unwrap_or(dist + radius * 2.0),
                }
            }
            None => Camera::framing(centre, radius, 30.0),
        };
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
    /// Loads a scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        let f = SceneFile::load(path)?;
        f.resolve(path.parent().unwrap_or(Path::new(".")), path)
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
        f.camera = None;
        f.material = MaterialFile::default();
        f.resolve(Path::new("."), obj)
    }
}

/// The default scene's text, embedded so a fresh clone renders without any file.
pub const DEFAULT_SCENE: &str = include_str!("../../assets/default.toml");
