//! A mesh's size in millimetres. The diffusion is a length (d'Eon's profile reaches about
//! 11 mm), so a mesh whose unit is wrong by 20× renders as wax or as plastic. Where the unit
//! comes from, first that applies:
//!
//! 1. stated: a scene's `mm_per_unit`, a scene built in code, or `--mm-per-unit`;
//! 2. the format's own unit: glTF 2.0 and GLB are in metres (the spec's unit, with the
//!    nodes' transforms applied);
//! 3. the built-in head's own unit (45 mm);
//! 4. OBJ has no unit: of millimetres, centimetres, inches and metres, the one that makes
//!    the mesh's largest extent a head's or a bust's ([`PLAUSIBLE_MM`]), the nearest to a
//!    head's 250 mm where two do; where none does, the nearest anyway, with a warning.
//!
//! Whatever the source, [`size_warnings`] tells a user when the diffusion's reach is a large
//! part of the whole mesh (wax) or less than a light-map texel (no diffusion at all).

use std::fmt;
use std::path::Path;

use glam::Vec3;

/// Where a mesh's millimetres per unit came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnitSource {
    /// The scene file's `mm_per_unit`, or a scene built in code.
    Scene,
    /// A command-line flag (`--mm-per-unit`).
    Flag,
    /// The file format's own unit: glTF and GLB are in metres.
    FileSpec,
    /// The built-in head's own unit.
    Builtin,
    /// Inferred from the mesh's size (an OBJ states no unit).
    Inferred,
}

impl UnitSource {
    /// How `dermis check` and the notes name it.
    pub fn describe(self) -> &'static str {
        match self {
            UnitSource::Scene => "stated by the scene (mm_per_unit)",
            UnitSource::Flag => "stated by --mm-per-unit",
            UnitSource::FileSpec => "glTF's own unit",
            UnitSource::Builtin => "the built-in head's unit",
            UnitSource::Inferred => "inferred from the mesh's size (OBJ has no unit)",
        }
    }
}

/// A mesh's unit: millimetres per unit, its name where it is a named one, and its source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshUnit {
    /// Millimetres per mesh unit.
    pub mm_per_unit: f32,
    /// "millimetres", "centimetres", "inches" or "metres" where it is one of those.
    pub name: Option<&'static str>,
    /// Where it came from.
    pub source: UnitSource,
    /// For [`UnitSource::Inferred`]: whether a unit made the mesh a plausible head's size.
    pub plausible: bool,
}

/// The units an OBJ may be in, as (name, millimetres per unit).
pub const UNITS: [(&str, f32); 4] = [("millimetres", 1.0), ("centimetres", 10.0), ("inches", 25.4), ("metres", 1000.0)];

/// The largest extent, in mm, of what dermis renders: from a small head (or a face mask) to
/// a bust with its shoulders.
pub const PLAUSIBLE_MM: (f32, f32) = (120.0, 1000.0);

/// A head's largest extent, mm (chin to crown about 230, front to back about 200).
pub const TYPICAL_HEAD_MM: f32 = 250.0;

/// glTF's unit, the metre.
pub const GLTF_MM_PER_UNIT: f32 = 1000.0;

fn name_of(mm_per_unit: f32) -> Option<&'static str> {
    UNITS.iter().find(|(_, mm)| *mm == mm_per_unit).map(|(n, _)| *n)
}

impl MeshUnit {
    /// A stated unit.
    pub fn stated(mm_per_unit: f32, source: UnitSource) -> MeshUnit {
        MeshUnit { mm_per_unit, name: name_of(mm_per_unit), source, plausible: true }
    }

    /// The unit of a mesh file that states none: glTF's metre, or for OBJ the inference
    /// from `extent` (the largest side of its bounding box, in file units).
    pub fn of_file(path: &Path, extent: f32) -> MeshUnit {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        if ext == "gltf" || ext == "glb" {
            return MeshUnit::stated(GLTF_MM_PER_UNIT, UnitSource::FileSpec);
        }
        infer(extent)
    }
}

/// The unit of [`UNITS`] that makes `extent` (file units) a head's or a bust's size.
pub fn infer(extent: f32) -> MeshUnit {
    // How far (in log size) a unit puts the mesh from a head's size.
    let off = |u: &&(&str, f32)| (extent * u.1 / TYPICAL_HEAD_MM).ln().abs();
    let nearer = |a: &&(&str, f32), b: &&(&str, f32)| off(a).total_cmp(&off(b));
    let inside = |u: &&(&str, f32)| (PLAUSIBLE_MM.0..=PLAUSIBLE_MM.1).contains(&(extent * u.1));
    let plausible = UNITS.iter().filter(inside).min_by(nearer);
    let &(name, mm) = plausible.or_else(|| UNITS.iter().min_by(nearer)).expect("UNITS is not empty");
    MeshUnit { mm_per_unit: mm, name: Some(name), source: UnitSource::Inferred, plausible: plausible.is_some() }
}

impl fmt::Display for MeshUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.name {
            Some(n) => write!(f, "{n} ({} mm per unit)", self.mm_per_unit),
            None => write!(f, "{} mm per unit", self.mm_per_unit),
        }
    }
}

/// The size `lo..hi` (mesh units) takes at `unit`, as "W × H × D mm".
pub fn size_mm(lo: Vec3, hi: Vec3, mm_per_unit: f32) -> String {
    let s = (hi - lo) * mm_per_unit;
    format!("{:.0} × {:.0} × {:.0} mm", s.x, s.y, s.z)
}

/// The one line dermis says where a mesh's unit was not stated: what it took, and how to
/// state another.
pub fn unit_note(unit: &MeshUnit, lo: Vec3, hi: Vec3) -> String {
    let size = size_mm(lo, hi, unit.mm_per_unit);
    let how = "mm_per_unit in a scene, or --mm-per-unit, states another";
    match unit.source {
        UnitSource::Inferred if unit.plausible => {
            format!("mesh unit: {unit}, inferred: the mesh is then {size}, a head's size; {how}")
        }
        UnitSource::Inferred => format!(
            "mesh unit: {unit}, the nearest guess, but no unit of mm, cm, inch or m makes the mesh a head's \
             size ({:.0}–{:.0} mm): it is {size}; {how}",
            PLAUSIBLE_MM.0, PLAUSIBLE_MM.1
        ),
        _ => format!("mesh unit: {unit}, {}: the mesh is {size}; {how}", unit.source.describe()),
    }
}

/// [`size_warnings`] for a mesh whose bounds are `lo..hi` (mesh units) at `mm_per_unit`, with
/// d'Eon's profile's reach: what every load and `dermis check` tell the user.
pub fn mesh_size_warnings(lo: Vec3, hi: Vec3, mm_per_unit: f32, light_map: u32) -> Vec<String> {
    size_warnings((hi - lo).max_element() * mm_per_unit, light_map, crate::kernel::profile::reach_mm() as f32)
}

/// The reach of the diffusion against the mesh's largest extent, above which the diffusion
/// crosses a large part of the whole mesh.
pub const WAX_FRACTION: f32 = 0.15;

/// What a user should hear about a mesh `extent_mm` across (its largest side) with a light
/// map of `light_map` texels a side, when the diffusion reaches `reach_mm`: that it crosses
/// a large part of the mesh (wax: the unit is likely too small), or that it is less than
/// half a light-map texel (no visible diffusion: the unit is likely too large). Empty for a
/// plausible size.
pub fn size_warnings(extent_mm: f32, light_map: u32, reach_mm: f32) -> Vec<String> {
    let mut w = vec![];
    if extent_mm.is_nan() || extent_mm <= 0.0 {
        return w;
    }
    if reach_mm > WAX_FRACTION * extent_mm {
        w.push(format!(
            "the diffusion reaches {reach_mm:.1} mm, {:.0} % of the whole mesh ({extent_mm:.1} mm across): it will \
             look like wax; is the unit right?",
            100.0 * reach_mm / extent_mm
        ));
    }
    // The light map spreads the surface over its texels; a head's atlas puts its largest
    // extent over about half the map's side.
    let texel_mm = 2.0 * extent_mm / light_map.max(1) as f32;
    if reach_mm < 0.5 * texel_mm {
        w.push(format!(
            "the diffusion reaches {reach_mm:.1} mm, under half a light-map texel (about {texel_mm:.0} mm on \
             this {extent_mm:.0} mm mesh at {light_map}²): it will not show; is the unit right?"
        ));
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_head_in_each_unit_is_found() {
        // A 240 mm head written in each unit.
        for (name, mm) in UNITS {
            let u = infer(240.0 / mm);
            assert_eq!(u.name, Some(name), "{u:?}");
            assert!(u.plausible);
        }
        // A 600 mm bust in centimetres and metres.
        assert_eq!(infer(60.0).name, Some("centimetres"));
        assert_eq!(infer(0.6).name, Some("metres"));
    }

    #[test]
    fn no_plausible_unit_is_said() {
        // 3 units across: 3 mm, 30 mm, 76 mm or 3 m; none is a head.
        let u = infer(3.0);
        assert!(!u.plausible, "{u:?}");
        assert_eq!(u.name, Some("inches"), "the nearest to a head");
    }

    #[test]
    fn gltf_is_in_metres() {
        assert_eq!(MeshUnit::of_file(Path::new("a.GLB"), 1234.0).mm_per_unit, 1000.0);
        assert_eq!(MeshUnit::of_file(Path::new("a.gltf"), 0.2).source, UnitSource::FileSpec);
        assert_eq!(MeshUnit::of_file(Path::new("a.obj"), 24.0).name, Some("centimetres"));
    }

    #[test]
    fn implausible_sizes_are_warned_and_a_head_is_not() {
        let reach = 10.9;
        // The metres head read at 45 mm per unit: 11 mm across.
        assert!(size_warnings(11.0, 512, reach)[0].contains("wax"));
        // A centimetres head read as metres: 24 m across.
        assert!(size_warnings(24_000.0, 512, reach)[0].contains("will not show"));
        for head in [150.0, 240.0, 600.0] {
            assert!(size_warnings(head, 512, reach).is_empty(), "{head} mm");
        }
    }
}
