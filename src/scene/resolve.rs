//! From a scene file to a [`Scene`]: meshes loaded, maps loaded or baked, the camera framed.

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::bake::geometry;
use super::bake::{bake, FloatMap};
use super::builtin;
use super::format::file::{
    CameraFile, LightFile, MapSource, MaterialFile, SceneFile, DEFAULT_MM_PER_UNIT, DEFAULT_SCENE,
};
use super::format::validate::{self};
use super::import::gltf::UriPolicy;
use super::import::mesh::MapRef;
use super::import::texture::{TexelFormat, TextureData};
use super::import::units::{self, MeshUnit, UnitSource};
use super::uv::atlas::diffusion_uvs;
use super::uv::raster::UvSet;
use super::{Material, Mesh, Scene};
use crate::error::{Error, Result};

/// How a scene is loaded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Refuse what is otherwise a warning: a texture the mesh file names that cannot be read
    /// (by default: a note, and the default skin for that map).
    pub strict: bool,
    /// Let a glTF's URIs name any file, absolute or outside its folder (by default refused:
    /// [`UriPolicy::InsideFolder`](crate::scene::import::gltf::UriPolicy)).
    pub any_uri: bool,
}

impl SceneFile {
    /// Resolves the file into a [`Scene`]: loads or bakes every map. `base` is the folder
    /// relative paths start from; `path` names the file in errors. A file with no light gets
    /// [`LightFile::default_key`] (see [`SceneFile::notes`]).
    pub fn resolve(&self, base: &Path, path: &Path) -> Result<Scene> {
        let (scene, notes) = self.resolve_with_notes(base, path, &LoadOptions::default())?;
        for n in notes {
            log::warn!("{}: {n}", path.display());
        }
        Ok(scene)
    }

    /// [`SceneFile::resolve`], returning what dermis decided on the way that a user should
    /// hear about: the UV check's verdict and the atlas, textures it could not read and
    /// replaced, and [`SceneFile::notes`].
    pub fn resolve_with_notes(&self, base: &Path, path: &Path, opts: &LoadOptions) -> Result<(Scene, Vec<String>)> {
        let problems = self.validate();
        if !problems.is_empty() {
            return Err(validate::problems_error(path, &problems));
        }
        let bad = |msg: String| Error::asset(path, msg);
        let quality = self.effective_quality().ok_or_else(|| bad("unknown preset".into()))?;
        let m = &self.material;
        let mut notes = self.notes();

        let builtin = self.mesh == "builtin";
        let mut head = builtin.then(|| builtin::build(1));
        let mesh_path = if builtin { PathBuf::from("builtin") } else { base.join(&self.mesh) };
        let mut mesh = match &head {
            Some(h) => h.mesh.clone(),
            None => {
                let uris = if opts.any_uri { UriPolicy::Any } else { UriPolicy::InsideFolder };
                Mesh::load_with(&mesh_path, uris)?
            }
        };
        // The unit, from the file as written (before `scale`, which divides it).
        let (lo, hi) = mesh.bounds();
        let unit = match self.mm_per_unit {
            Some(mm) => MeshUnit::stated(mm, UnitSource::Scene),
            None if builtin => MeshUnit::stated(DEFAULT_MM_PER_UNIT, UnitSource::Builtin),
            None => {
                let u = MeshUnit::of_file(&mesh_path, (hi - lo).max_element());
                notes.push(units::unit_note(&u, lo, hi));
                u
            }
        };
        notes.extend(units::mesh_size_warnings(lo, hi, unit.mm_per_unit, quality.light_map));
        if self.scale != 1.0 {
            mesh.scale(self.scale);
        }
        let (mesh, atlas_note) = diffusion_uvs(mesh, self.uv, &mesh_path)?;
        notes.extend(atlas_note);
        if let Some(h) = head.as_mut() {
            h.mesh = mesh.clone();
        }
        let atlas = mesh.vertices.iter().any(|v| v.uv != v.light_uv);
        let maps = head.as_ref().map(|h| builtin::cached_maps(h, m.bake_size));
        let unscaled = |v: [f32; 3]| Vec3::from(v) * self.scale;
        let notes_cell = std::cell::RefCell::new(&mut notes);
        // A texture the mesh file names: read it, or (unless strict) say why not and use the
        // default.
        let named = |r: &MapRef, fmt: TexelFormat, default: [f32; 4]| -> Result<TextureData> {
            let read = match r {
                MapRef::File(p) => TextureData::load(p, fmt),
                MapRef::Encoded { name, bytes } => TextureData::decode(bytes, Path::new(name), fmt),
            };
            match read {
                Ok(t) => Ok(t),
                Err(e) if !opts.strict => {
                    notes_cell.borrow_mut().push(format!("{e}; using the default for that map (--strict refuses)"));
                    Ok(TextureData::constant(fmt, default))
                }
                Err(e) => Err(e),
            }
        };
        let load = |src: &Option<MapSource>,
                    set: UvSet,
                    fmt: TexelFormat,
                    default: [f32; 4],
                    builtin_map: Option<&FloatMap>,
                    mtl: &Option<MapRef>|
         -> Result<TextureData> {
            let is_builtin = match src {
                None => true,
                Some(MapSource::Named(s)) => s == "builtin",
                Some(MapSource::Value { .. }) => false,
            };
            let texture = match src {
                _ if is_builtin => {
                    if let Some(map) = builtin_map {
                        return Ok(TextureData::from_map(map, fmt));
                    } else if let Some(r) = mtl {
                        named(r, fmt, default)?
                    } else {
                        return Ok(TextureData::constant(fmt, default));
                    }
                }
                None => unreachable!("None is builtin"),
                Some(MapSource::Named(file)) => TextureData::load(&base.join(file), fmt)?,
                Some(MapSource::Value { value, regions }) => {
                    let base_v = value.rgb();
                    if regions.is_empty() {
                        return Ok(TextureData::constant(fmt, [base_v[0], base_v[1], base_v[2], 1.0]));
                    }
                    let regions: Vec<(Vec3, f32, f32)> = regions
                        .iter()
                        .map(|r| (unscaled(r.center), r.radius.max(1e-6) * self.scale, r.value))
                        .collect();
                    let map = bake(&mesh, set, m.bake_size, m.bake_size, 1, 8, |s, out| {
                        let mut v = base_v[0];
                        for (c, r, val) in &regions {
                            let t = ((s.pos - *c).length() / r).clamp(0.0, 1.0);
                            let w = 1.0 - t * t * (3.0 - 2.0 * t);
                            v = v + (val - v) * w;
                        }
                        out[0] = v;
                    });
                    return Ok(TextureData::from_map(&map, fmt));
                }
            };
            // An image laid out in the asset's UVs, for a map read in the light map's.
            if set == UvSet::Light && atlas && texture.width * texture.height > 1 {
                return Ok(resample_to_light_uvs(&mesh, &texture, m.bake_size));
            }
            Ok(texture)
        };
        let paths = mesh.material_paths.clone();
        let bm = maps.as_ref();
        // `kernel_size = "auto"`, and the default for a mesh that brings no kernel-size map.
        let mm_per_unit = unit.mm_per_unit / self.scale;
        let kernel_auto = match &m.kernel_size {
            Some(MapSource::Named(s)) if s == "auto" => true,
            None => !builtin,
            Some(MapSource::Named(s)) if s == "builtin" => !builtin,
            _ => false,
        };
        if kernel_auto {
            notes_cell.borrow_mut().push(format!(
                "kernel_size: \"auto\", baked from the mesh's inward thickness (full size below {:.1} mm, {} above {:.1} mm)",
                0.5 * crate::kernel::profile::reach_mm(),
                geometry::AUTO_KERNEL_BASE,
                2.0 * crate::kernel::profile::reach_mm()
            ));
        }
        let material = Material {
            albedo: load(
                &m.albedo,
                UvSet::Texture,
                TexelFormat::Srgba8,
                [0.62, 0.4, 0.32, 1.0],
                bm.map(|b| &b.albedo),
                &paths.albedo,
            )?,
            normal: load(
                &m.normal,
                UvSet::Texture,
                TexelFormat::Rgba8,
                [0.5, 0.5, 1.0, 1.0],
                bm.map(|b| &b.normal),
                &paths.normal,
            )?,
            specular: load(
                &m.specular,
                UvSet::Texture,
                TexelFormat::R8,
                [0.5; 4],
                bm.map(|b| &b.specular),
                &paths.specular,
            )?,
            exponent: load(&m.exponent, UvSet::Texture, TexelFormat::R8, [0.5; 4], bm.map(|b| &b.exponent), &None)?,
            kernel_size_map: match kernel_auto {
                true => geometry::auto_kernel_size(&mesh, mm_per_unit, m.bake_size),
                false => {
                    load(&m.kernel_size, UvSet::Light, TexelFormat::R8, [0.5; 4], bm.map(|b| &b.kernel_size), &None)?
                }
            },
            geometry_map: geometry::geometry_map(&mesh, mm_per_unit, m.bake_size.min(super::GEOMETRY_MAP_MAX)),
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
                    let mut m = Mesh::load(&base.join(file))?;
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
        let scene = Scene {
            mesh,
            mm_per_unit,
            material,
            lights,
            translucent,
            camera,
            quality,
            output: [self.output.width, self.output.height],
            exposure: self.output.exposure,
        };
        Ok((scene, notes))
    }
}

/// A map laid out in the asset's UVs, baked into the light map's (for the kernel-size map
/// when an atlas replaced the light map's UVs).
fn resample_to_light_uvs(mesh: &Mesh, t: &TextureData, size: u32) -> TextureData {
    let channels = match t.format {
        TexelFormat::R8 => 1,
        _ => 4,
    };
    let map = bake(mesh, UvSet::Light, size, size, channels, 8, |s, out| {
        // Nearest texel at the asset's UV (v up; rows top first), clamped.
        let x = ((s.uv.x * t.width as f32) as i64).clamp(0, t.width as i64 - 1) as usize;
        let y = (((1.0 - s.uv.y) * t.height as f32) as i64).clamp(0, t.height as i64 - 1) as usize;
        let i = (y * t.width as usize + x) * channels;
        for c in 0..channels {
            out[c] = t.bytes[i + c] as f32 / 255.0;
        }
    });
    TextureData::from_map(&map, t.format)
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
        Scene::load_with(path, &LoadOptions::default())
    }

    /// [`Scene::load_with_notes`] with [`LoadOptions`].
    pub fn load_with(path: &Path, opts: &LoadOptions) -> Result<(Scene, Vec<String>)> {
        let f = SceneFile::load(path)?;
        f.resolve_with_notes(path.parent().unwrap_or(Path::new(".")), path, opts)
    }

    /// The default scene: the built-in head, a warm key light from the upper left front,
    /// a cool fill and a rim light from behind. Same as `assets/default.toml`.
    pub fn builtin_default() -> Result<Scene> {
        let p = Path::new("assets/default.toml");
        SceneFile::parse(DEFAULT_SCENE, p)?.resolve(Path::new("."), p)
    }

    /// Any mesh (OBJ with its MTL's textures, glTF with its material's), the default skin
    /// where it brings none, framed automatically, lit by the default lights, at
    /// `mm_per_unit` millimetres per mesh unit.
    pub fn from_mesh(mesh: &Path, mm_per_unit: f32) -> Result<Scene> {
        Scene::from_mesh_with(mesh, Some(mm_per_unit), &LoadOptions::default()).map(|(s, _)| s)
    }

    /// [`Scene::from_mesh`] with [`LoadOptions`], returning what dermis decided. With
    /// `mm_per_unit` `None`, the mesh's own unit: glTF's metre, or for an OBJ the one its size
    /// implies (the notes say which).
    pub fn from_mesh_with(mesh: &Path, mm_per_unit: Option<f32>, opts: &LoadOptions) -> Result<(Scene, Vec<String>)> {
        let mut f = SceneFile::parse(DEFAULT_SCENE, Path::new("assets/default.toml"))?;
        f.mesh = mesh.display().to_string();
        f.mm_per_unit = mm_per_unit;
        f.camera = CameraFile::default();
        f.material = MaterialFile::default();
        f.resolve_with_notes(Path::new("."), mesh, opts)
    }
}
