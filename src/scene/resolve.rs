//! From a scene file to a [`Scene`]: meshes loaded, maps loaded or baked, the camera framed.

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::bake::{bake, FloatMap};
use super::builtin_head;
use super::file::{CameraFile, LightFile, MapSource, MaterialFile, SceneFile, DEFAULT_SCENE};
use super::texture::{TexelFormat, TextureData};
use super::validate::{self};
use super::{Material, Mesh, Scene};
use crate::error::{Error, Result};

impl SceneFile {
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
            geometry_map: super::geometry::geometry_map(
                &mesh,
                self.mm_per_unit / self.scale,
                m.bake_size.min(super::GEOMETRY_MAP_MAX),
            ),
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
