//! Every key of the scene format: its table, its default and what it means. The one list
//! the reader checks names against (unknown keys, and the hint when a key sits in the wrong
//! table), that `dermis init` writes as a commented template ([`template`]), and that the
//! table of keys in docs/scene-format.md is tested against. The default values themselves live in the
//! `Default` impls of [`SceneFile`], [`MaterialFile`], [`Quality`](crate::scene::Quality) and the others; this
//! list only formats them.

use std::sync::OnceLock;

use crate::scene::format::file::{
    CameraFile, LightFile, MapSource, MaterialFile, OutputFile, SceneFile, TranslucentFile, DEFAULT_MM_PER_UNIT,
    MAX_BAKE_SIZE, MAX_SIZE,
};
use crate::scene::format::validate::{MAX_BLUR_PASSES, MAX_PCF_GRID};
use crate::scene::quality::PRESETS;
use crate::scene::uv::atlas::UvMode;
use crate::scene::{Diffusion, DilateMode, KernelKind, LightMapFilter, MAX_LIGHTS};
use crate::shader_constants::MAX_SCREEN_TAPS;

/// A table of the scene format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Table {
    /// The keys before any table header.
    Top,
    /// `[material]`.
    Material,
    /// `[quality]`.
    Quality,
    /// `[output]`.
    Output,
    /// `[camera]`.
    Camera,
    /// `[[light]]`, one per light.
    Light,
    /// `[[translucent]]`, one per caster.
    Translucent,
}

impl Table {
    /// Every table, in the template's order.
    pub const ALL: [Table; 7] =
        [Table::Top, Table::Material, Table::Quality, Table::Output, Table::Camera, Table::Light, Table::Translucent];

    /// The name of the table as a top-level key (`""` for the top level).
    pub fn name(self) -> &'static str {
        match self {
            Table::Top => "",
            Table::Material => "material",
            Table::Quality => "quality",
            Table::Output => "output",
            Table::Camera => "camera",
            Table::Light => "light",
            Table::Translucent => "translucent",
        }
    }

    /// Whether the file has a list of these (`[[light]]`) rather than one (`[quality]`).
    pub fn is_list(self) -> bool {
        matches!(self, Table::Light | Table::Translucent)
    }

    /// Its header as written: `[quality]`, `[[light]]`; `""` for the top level.
    pub fn header(self) -> String {
        match self {
            Table::Top => String::new(),
            t if t.is_list() => format!("[[{}]]", t.name()),
            t => format!("[{}]", t.name()),
        }
    }

    /// Where its keys go, for messages: `in [quality]`, `at the top level, before any table`.
    pub fn place(self) -> String {
        match self {
            Table::Top => "at the top level, before any table".into(),
            t => format!("in {}", t.header()),
        }
    }

    /// The table a top-level key names, if it names one.
    pub fn named(name: &str) -> Option<Table> {
        Table::ALL.into_iter().find(|t| *t != Table::Top && t.name() == name)
    }
}

/// A key's default.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum KeyDefault {
    /// The value a left-out key reads as, as TOML (`512`, `"coverage"`, `[12.0, 70.0]`).
    Value(String),
    /// No value: the key must be written (when its table is).
    Required,
    /// No single value; the words say what happens when it is left out.
    Otherwise(&'static str),
}

impl KeyDefault {
    /// As the table in docs/scene-format.md writes it: the TOML value in backticks, `required`, or the words.
    pub fn readme(&self) -> String {
        match self {
            KeyDefault::Value(v) => format!("`{v}`"),
            KeyDefault::Required => "required".into(),
            KeyDefault::Otherwise(w) => (*w).into(),
        }
    }
}

/// One key of the format.
#[derive(Clone, Debug)]
pub struct KeyDoc {
    /// Its table.
    pub table: Table,
    /// Its name.
    pub key: &'static str,
    /// What leaving it out means.
    pub default: KeyDefault,
    /// A value to show, commented out, in the template when the default is not a value.
    pub example: Option<&'static str>,
    /// What it is, one line.
    pub doc: String,
}

/// A float as TOML writes it (`45.0`, `0.028`).
fn f(v: f32) -> String {
    format!("{v:?}")
}

/// An array of floats as TOML.
fn fa(v: &[f32]) -> String {
    format!("[{}]", v.iter().map(|x| f(*x)).collect::<Vec<_>>().join(", "))
}

/// A string as TOML.
fn s(v: &str) -> String {
    format!("\"{v}\"")
}

/// The choices of an enum key, for its doc.
fn choices<T>(names: &[(&str, T)]) -> String {
    names.iter().map(|(n, _)| s(n)).collect::<Vec<_>>().join(", ")
}

/// Every key, in the template's order. Built once.
pub fn keys() -> &'static [KeyDoc] {
    static KEYS: OnceLock<Vec<KeyDoc>> = OnceLock::new();
    KEYS.get_or_init(build)
}

/// The list, one key a line: a table, so rustfmt leaves it as written.
#[rustfmt::skip]
fn build() -> Vec<KeyDoc> {
    use KeyDefault::{Otherwise, Required, Value};
    use Table::*;
    let top = SceneFile::default();
    let m = MaterialFile::default();
    let q = crate::scene::Quality::default();
    let o = OutputFile::default();
    let c = CameraFile::default();
    let l = LightFile::default();
    let t = TranslucentFile::default();
    let k = |table, key, default, example, doc: &str| KeyDoc { table, key, default, example, doc: doc.to_string() };
    let v = |table, key, value: String, doc: &str| k(table, key, Value(value), None, doc);
    let map = "\"builtin\" (the built-in head's map; for another mesh its MTL or glTF texture, else a constant skin default), \
               an image path, or { value = v, regions = [{ center, radius, value }] } baked by dermis (mesh units)";
    let src = |m: &Option<MapSource>| match m {
        None => s("builtin"),
        Some(MapSource::Named(n)) => s(n),
        Some(MapSource::Value { .. }) => unreachable!("no map defaults to a baked value"),
    };
    vec![
        k(Top, "mesh", Required, Some("\"builtin\""), "\"builtin\" (a head dermis builds), or an OBJ, glTF or GLB path, relative to this file"),
        k(Top, "mm_per_unit", Otherwise("the mesh's unit"), Some("45.0"), &format!("millimetres per mesh unit; left out: glTF's metre, the built-in head's {DEFAULT_MM_PER_UNIT}, or for an OBJ the unit among mm, cm, inch and m that makes it a head's size (said in a note)")),
        v(Top, "scale", f(top.scale), "uniform scale applied to the mesh at load (mm_per_unit is divided by it)"),
        v(Top, "uv", s(top.uv.name()), &format!("{}: the light map's UVs: the mesh's where `dermis check` finds they can carry the diffusion, else a generated atlas; always the atlas; always the mesh's (the textures keep the mesh's UVs)", choices(&UvMode::NAMES))),
        k(Top, "preset", Otherwise("none"), Some("\"default\""), &format!("a quality preset, {}: sets light_map, shadow_map, light_map_filter, blur_taps, blur_passes and kernel, overriding [quality]; left out: none, [quality] as written", PRESETS.map(s).join(", "))),
        v(Material, "albedo", src(&m.albedo), &format!("albedo (sRGB): {map}")),
        v(Material, "normal", src(&m.normal), "tangent-space normal map, green = +v (OpenGL); same choices as albedo"),
        v(Material, "specular", src(&m.specular), "specular intensity map; same choices"),
        v(Material, "exponent", src(&m.exponent), "specular exponent map, 0..1 over exponent_range; same choices"),
        v(Material, "kernel_size", src(&m.kernel_size), "blur size map, 0..1 of max_radius_mm; same choices, and \"auto\": baked from the mesh's thickness (the default for a mesh that brings none)"),
        v(Material, "max_radius_mm", f(m.max_radius_mm), "blur radius (mm) where the kernel-size map is 1 (uniform kernel)"),
        v(Material, "exponent_range", fa(&m.exponent_range), "specular exponent at map 0 and at map 1"),
        v(Material, "specular_scale", f(m.specular_scale), "specular scale"),
        v(Material, "rim", f(m.rim), "rim light scale (backlit edges)"),
        v(Material, "f0", f(m.f0), "Fresnel reflectance at normal incidence (skin: about 0.028)"),
        v(Material, "bake_size", m.bake_size.to_string(), &format!("side of the maps dermis bakes, 1..={MAX_BAKE_SIZE}")),
        v(Material, "transmittance", f(m.transmittance), "scale of the light transmitted through thin parts (0: off)"),
        v(Quality, "light_map", q.light_map.to_string(), &format!("light-map side, texels, 1..={MAX_SIZE}")),
        v(Quality, "shadow_map", q.shadow_map.to_string(), &format!("shadow-map side, texels, 1..={MAX_SIZE}")),
        v(Quality, "blur_taps", q.blur_taps.to_string(), &format!("taps per blur pass (with the centre), 1..={}", crate::shader_constants::MAX_TAPS)),
        v(Quality, "blur_passes", q.blur_passes.to_string(), &format!("blur passes, 0..={MAX_BLUR_PASSES} (0: no blur)")),
        v(Quality, "kernel", s(q.kernel.name()), &format!("{}: the seed's Poisson disc, taps importance-sampled from d'Eon's profile, or d'Eon's sum of Gaussians", choices(&KernelKind::NAMES))),
        v(Quality, "dilate", s(q.dilate.name()), &format!("{}: how the blur treats texels outside the mesh", choices(&DilateMode::NAMES))),
        v(Quality, "pcf_radius", f(q.pcf_radius), "PCF radius, shadow-map texels"),
        v(Quality, "shadow_normal_offset", f(q.shadow_normal_offset), "normal offset of the shadow lookup against acne, shadow-map texels (x3 toward grazing light without receiver_plane); larger detaches shadows from their casters"),
        v(Quality, "shadow_footprint", f(q.shadow_footprint), "share of a light-map texel's footprint on the surface its shadow averages over, 0..=4 (0: its centre only; shadows then step in light-map texels)"),
        v(Quality, "receiver_plane", q.receiver_plane.to_string(), "compare shadow-map texels against the receiver's tangent plane (receiver-plane depth bias), so a small normal offset holds without acne"),
        v(Quality, "light_map_filter", s(q.light_map_filter.name()), &format!("{}: how the final pass reads the blurred light map between its texels (the cubic B-spline hides their steps along shadow edges)", choices(&LightMapFilter::NAMES))),
        v(Quality, "pcf_grid", q.pcf_grid.to_string(), &format!("PCF taps: an n x n grid, 1..={MAX_PCF_GRID}")),
        v(Quality, "culling", q.culling.to_string(), "early-Z culling of the blur to the texels the camera sees"),
        v(Quality, "cull_margin", f(q.cull_margin), "culling margin, in blur reaches"),
        v(Quality, "seed", q.seed.to_string(), "seed of the Poisson tap table"),
        v(Quality, "fp32_light_map", q.fp32_light_map.to_string(), "RGBA32F light maps instead of RGBA16F"),
        v(Quality, "diffusion", s(q.diffusion.name()), &format!("{}: where the subsurface diffusion runs: the light map (the paper) or the image (Jimenez 2015)", choices(&Diffusion::NAMES))),
        v(Quality, "screen_taps", q.screen_taps.to_string(), &format!("taps per 1-D pass of the screen-space diffusion, odd, 3..={MAX_SCREEN_TAPS}")),
        v(Quality, "screen_follow_surface", q.screen_follow_surface.to_string(), "screen-space diffusion: weight taps by their 3-D distance (depth included), so light does not cross silhouettes"),
        v(Output, "width", o.width.to_string(), &format!("image width, pixels, 1..={MAX_SIZE}")),
        v(Output, "height", o.height.to_string(), &format!("image height, pixels, 1..={MAX_SIZE}")),
        v(Output, "exposure", f(o.exposure), "exposure multiplier before tone mapping"),
        k(Camera, "position", Otherwise("framed"), Some("[0.0, 0.0, 10.0]"), "the eye (mesh units); left out: on +Z from the target, at the distance that fits the mesh"),
        k(Camera, "target", Otherwise("framed"), Some("[0.0, 0.0, 0.0]"), "the look-at point; left out: the mesh's bounding-sphere centre"),
        v(Camera, "fov_deg", f(c.fov_deg), "vertical field of view, degrees"),
        k(Camera, "near", Otherwise("framed"), Some("1.0"), "near plane; left out: from the distance and the mesh's size"),
        k(Camera, "far", Otherwise("framed"), Some("100.0"), "far plane; left out: from the distance and the mesh's size"),
        k(Light, "kind", Required, None, "\"directional\" or \"spot\""),
        k(Light, "direction", Otherwise("required (directional)"), None, "directional: the direction toward the light"),
        k(Light, "position", Otherwise("required (spot)"), Some("[0.0, 3.0, 8.0]"), "spot: its position (mesh units)"),
        k(Light, "target", Otherwise("required (spot)"), Some("[0.0, 0.0, 0.0]"), "spot: the point it aims at"),
        v(Light, "angle_deg", f(l.angle_deg), "spot: outer half-angle, degrees"),
        v(Light, "color", fa(&l.color), "linear RGB colour"),
        v(Light, "intensity", f(l.intensity), "intensity multiplier"),
        v(Light, "shadows", l.shadows.to_string(), "casts shadows (the first light that does is the key light)"),
        k(Translucent, "mesh", Otherwise("a pane"), Some("\"visor.obj\""), "an OBJ, relative to this file; left out: a pane from center, normal and size"),
        v(Translucent, "center", fa(&t.center), "pane centre (mesh units)"),
        v(Translucent, "normal", fa(&t.normal), "pane normal"),
        v(Translucent, "size", fa(&t.size), "pane width and height (mesh units)"),
        k(Translucent, "color", Required, Some("[1.0, 0.15, 0.1]"), "linear colour it lets through"),
        k(Translucent, "opacity", Required, Some("0.85"), "0: clear, 1: only color passes"),
    ]
}

/// Whether `key` is a key of `table` (for the top level, the table names count too).
pub fn is_key(table: Table, key: &str) -> bool {
    keys().iter().any(|k| k.table == table && k.key == key) || (table == Table::Top && Table::named(key).is_some())
}

/// The keys of a table, as a message lists them.
pub(crate) fn names(table: Table) -> String {
    let mut v: Vec<String> = keys().iter().filter(|k| k.table == table).map(|k| k.key.to_string()).collect();
    if table == Table::Top {
        v.extend(Table::ALL[1..].iter().map(|t| t.header()));
    }
    v.join(", ")
}

/// The tables other than `not` that have `key`.
pub(crate) fn tables_with(key: &str, not: Table) -> Vec<Table> {
    Table::ALL.into_iter().filter(|t| *t != not && keys().iter().any(|k| k.table == *t && k.key == key)).collect()
}

/// The key of `table` nearest `key` by edit distance, if it is near (a typo).
pub(crate) fn near_miss(key: &str, table: Table) -> Option<&'static str> {
    let d = |a: &str, b: &str| {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut prev = row[0];
            row[0] = i + 1;
            for (j, cb) in b.iter().enumerate() {
                let cur = row[j + 1];
                row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
                prev = cur;
            }
        }
        row[b.len()]
    };
    keys()
        .iter()
        .filter(|k| k.table == table)
        .map(|k| (d(key, k.key), k.key))
        .filter(|(dist, name)| *dist <= 2.max(name.len() / 4))
        .min()
        .map(|(_, name)| name)
}

/// Wraps `text` into `# ` comment lines of at most about 92 columns.
fn comment(out: &mut String, text: &str) {
    let mut line = String::from("#");
    for word in text.split(' ') {
        if line.len() + word.len() > 92 && line.len() > 1 {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
}

/// A complete scene with every key at its default, commented: what `dermis init` writes.
/// The keys whose default is not a value (the camera's framing, a spot's position, a
/// translucent caster) are there commented out. The one `[[light]]` is the default key light,
/// the one dermis adds to a scene without lights. It renders as is (the built-in head).
pub fn template() -> String {
    let key = LightFile::default_key();
    let key_value = |table: Table, name: &str| -> Option<String> {
        if table != Table::Light {
            return None;
        }
        Some(match name {
            "kind" => s(&key.kind),
            "direction" => fa(&key.direction?),
            "color" => fa(&key.color),
            "intensity" => f(key.intensity),
            "shadows" => key.shadows.to_string(),
            _ => return None,
        })
    };
    let mut out = String::new();
    out.push_str(
        "# A dermis scene with every key at its default (written by `dermis init`).\n\
         # A scene needs only `mesh` and what differs from these: delete the rest.\n\
         # Keys after a [table] header belong to that table, so top-level keys come first.\n",
    );
    for table in Table::ALL {
        out.push('\n');
        let mut commented = false;
        match table {
            Table::Top => {}
            Table::Camera => {
                comment(&mut out, "Left out, [camera] or any of its keys, the camera frames the mesh from +Z.");
                out.push_str(&format!("{}\n", table.header()));
            }
            Table::Light => {
                comment(
                    &mut out,
                    &format!(
                        "Lights, at most {MAX_LIGHTS}: one [[light]] each. This one is the default key light, which \
                         dermis adds (and says so) when a scene has no [[light]]; a key a light leaves out takes the \
                         default shown beside it."
                    ),
                );
                out.push_str(&format!("{}\n", table.header()));
            }
            Table::Translucent => {
                comment(&mut out, "Translucent shadow casters (coloured glass, a visor): none by default. Each is:");
                out.push_str(&format!("# {}\n", table.header()));
                commented = true;
            }
            t => out.push_str(&format!("{}\n", t.header())),
        }
        for k in keys().iter().filter(|k| k.table == table) {
            let (line, note) = match (&k.default, table) {
                (KeyDefault::Value(v), Table::Light) => match key_value(table, k.key) {
                    Some(kv) if kv != *v => (format!("{} = {kv}", k.key), format!(" Left out: {v}.")),
                    _ => (format!("{} = {v}", k.key), String::new()),
                },
                (KeyDefault::Value(v), _) => (format!("{} = {v}", k.key), String::new()),
                (KeyDefault::Required, _) => match key_value(table, k.key).or(k.example.map(String::from)) {
                    Some(v) => (format!("{} = {v}", k.key), " Required.".into()),
                    None => unreachable!("a required key has an example"),
                },
                (KeyDefault::Otherwise(w), _) => {
                    let note = match w.strip_prefix("required (") {
                        Some(kind) => format!(" Required for a {} light.", kind.trim_end_matches(')')),
                        None if k.doc.contains("left out") => String::new(),
                        None => format!(" Left out: {w}."),
                    };
                    match key_value(table, k.key) {
                        Some(v) => (format!("{} = {v}", k.key), note),
                        None => (format!("# {} = {}", k.key, k.example.unwrap_or("")), note),
                    }
                }
            };
            comment(&mut out, &format!("{}.{note}", capitalized(&k.doc)));
            if commented && !line.starts_with('#') {
                out.push_str("# ");
            }
            out.push_str(&line);
            out.push('\n');
        }
    }
    out
}

fn capitalized(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(first) => first.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}
