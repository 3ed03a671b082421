//! A scene file needs only what differs from the defaults (issue #22): the defaults come
//! from one place (the `Default` impls, listed by `dermis::scene::format::keys`), `dermis init`'s
//! template and docs/scene-format.md's table agree with them, a minimal scene renders bit-identically
//! to the same scene with every default written out, and a file with several problems gets
//! them all, each with its line, with a hint for a key in the wrong table.

use crate::common;

use std::path::Path;

use dermis::scene::format::keys::{self, KeyDefault, Table};
use dermis::scene::{LightFile, MaterialFile, Quality, SceneFile, DEFAULT_MM_PER_UNIT};
use dermis::{Error, FrameOptions, Renderer, Scene};

/// The default key light, as a user writes it.
const KEY_LIGHT: &str = "[[light]]\nkind = \"directional\"\ndirection = [-0.5, 0.45, 0.74]\ncolor = [1.0, 0.94, 0.86]\nintensity = 1.7\nshadows = true\n";

fn parse(text: &str) -> SceneFile {
    SceneFile::parse(text, Path::new("t.toml")).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// The error for `text`, which must be a scene-file error naming the file.
fn problems(text: &str) -> String {
    let p = Path::new("bad.toml");
    match SceneFile::parse(text, p) {
        Err(e @ Error::Asset { .. }) => {
            let s = e.to_string();
            assert!(s.starts_with("bad.toml: "), "{s}");
            println!("{s}");
            s
        }
        Err(e) => panic!("wrong error kind: {e:?}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

/// The `line N` numbers of a message.
fn lines(msg: &str) -> Vec<usize> {
    msg.split("line ").skip(1).filter_map(|s| s.split(',').next()?.parse().ok()).collect()
}

/// `text` with each `from` line replaced by `to`; each must occur exactly once.
fn replaced(text: &str, edits: &[(&str, &str)]) -> String {
    let mut out: Vec<String> = text.lines().map(String::from).collect();
    for (from, to) in edits {
        let hits: Vec<usize> = (0..out.len()).filter(|i| out[*i] == *from).collect();
        assert_eq!(hits.len(), 1, "`{from}` should be one line of the template");
        out[hits[0]] = to.to_string();
    }
    out.join("\n") + "\n"
}

#[test]
fn a_mesh_alone_reads_as_every_default() {
    let f = parse("mesh = \"builtin\"\n");
    assert_eq!(f, SceneFile::default());
    // Left out, the unit is the mesh's own (the built-in head's 45 mm; units.rs tests the rest).
    assert_eq!(f.mm_per_unit, None);
    assert_eq!(Scene::builtin_default().unwrap().mm_per_unit, DEFAULT_MM_PER_UNIT);
    assert_eq!(f.quality, Quality::default());
    // The template, every default written out, reads the same as a mesh and its light.
    let t = parse(&keys::template());
    assert_eq!(t, parse(&format!("mesh = \"builtin\"\n{KEY_LIGHT}")));
    assert_eq!(t.lights, vec![LightFile::default_key()]);
    // Quality defaults: the `default` preset where it says, the default scene's elsewhere.
    let q = Quality::default();
    assert_eq!(Some(q), Quality::seed_blur().preset("default"));
    assert_eq!(
        (q.light_map, q.blur_taps, q.blur_passes, q.kernel, q.light_map_filter),
        (768, 16, 1, dermis::scene::KernelKind::Profile, dermis::scene::LightMapFilter::Bicubic)
    );
    assert_eq!(parse("mesh = \"builtin\"\npreset = \"default\"\n").effective_quality(), Some(q));
}

#[test]
fn defaults_are_the_default_scenes_values() {
    let d = parse(dermis::scene::DEFAULT_SCENE);
    assert_eq!(d.material, MaterialFile::default(), "material defaults = assets/default.toml's");
    assert_eq!(d.lights[0], LightFile::default_key(), "the default key light = assets/default.toml's");
    assert_eq!(d.mm_per_unit, Some(DEFAULT_MM_PER_UNIT), "assets/default.toml states its unit");
    // The default scene runs the `default` preset (it leaves the blur out).
    let q = Quality::default();
    assert_eq!(d.quality, q);
    assert_eq!(Scene::builtin_default().unwrap().quality, q);
    assert_eq!(q, q.preset("default").unwrap());
}

#[test]
fn every_key_is_in_the_template() {
    let t = keys::template();
    let mut table = Table::Top;
    let mut seen = vec![];
    for line in t.lines() {
        let l = line.trim_start_matches("# ");
        if let Some(h) = Table::ALL.into_iter().find(|t| *t != Table::Top && l == t.header()) {
            table = h;
        } else if let Some((key, _)) = l.split_once(" = ") {
            if !key.is_empty() && key.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_') {
                seen.push((table, key.to_string()));
            }
        }
    }
    for k in keys::keys() {
        assert!(seen.contains(&(k.table, k.key.to_string())), "{:?} `{}` is not in the template:\n{t}", k.table, k.key);
    }
    assert_eq!(seen.len(), keys::keys().len(), "the template has keys the list lacks: {seen:?}");
}

#[test]
fn every_key_is_read() {
    // A date is no key's type, so each key must answer with a type error, not "unknown".
    for k in keys::keys() {
        let (head, path) = match k.table {
            Table::Top => (String::new(), k.key.to_string()),
            t if t.is_list() => (t.header(), format!("{}[0].{}", t.name(), k.key)),
            t => (t.header(), format!("{}.{}", t.name(), k.key)),
        };
        let mesh = if k.table == Table::Top && k.key == "mesh" { "" } else { "mesh = \"builtin\"\n" };
        let e = problems(&format!("{mesh}{head}\n{} = 1979-05-27\n", k.key));
        assert!(e.contains(&format!("{path} = 1979-05-27: expected")), "{path}: {e}");
        assert!(!e.contains("unknown key"), "{path}: {e}");
    }
}

/// Values other than `default` (a TOML literal) of the same type, to try in its place.
fn others(default: &str) -> Vec<String> {
    let shift = |x: &str| format!("{:?}", x.trim().parse::<f64>().unwrap() + 0.25);
    match default {
        "true" => vec!["false".into()],
        "false" => vec!["true".into()],
        d if d.starts_with('[') => {
            vec![format!("[{}]", d.trim_matches(['[', ']']).split(',').map(shift).collect::<Vec<_>>().join(", "))]
        }
        d if d.starts_with('"') => {
            ["\"sog\"", "\"uniform\"", "\"off\"", "\"map.png\"", "\"atlas\"", "\"screen\"", "\"bilinear\""]
                .map(String::from)
                .to_vec()
        }
        d if d.contains('.') => vec![shift(d)],
        // + 2 too: `screen_taps` takes odd counts only.
        d => [1, 2].map(|i| (d.parse::<u64>().unwrap() + i).to_string()).to_vec(),
    }
}

#[test]
fn every_key_is_stored() {
    // Each key with a default value, set to another value, changes what the file reads as.
    for k in keys::keys() {
        let KeyDefault::Value(v) = &k.default else { continue };
        let head = match k.table {
            Table::Top => String::new(),
            Table::Light => KEY_LIGHT.to_string(),
            Table::Translucent => "[[translucent]]\ncolor = [1.0, 0.0, 0.0]\nopacity = 0.5\n".into(),
            t => format!("{}\n", t.header()),
        };
        let body = |extra: &str| {
            let kept: String =
                head.lines().filter(|l| !l.starts_with(&format!("{} = ", k.key))).map(|l| format!("{l}\n")).collect();
            format!("mesh = \"builtin\"\n{kept}{extra}")
        };
        let base = parse(&body(&format!("{} = {v}\n", k.key)));
        let changed = others(v).iter().any(|o| {
            SceneFile::parse(&body(&format!("{} = {o}\n", k.key)), Path::new("t.toml")).is_ok_and(|f| f != base)
        });
        assert!(changed, "{:?} `{}`: no other value changes what the file reads as", k.table, k.key);
    }
}

#[test]
fn the_scene_format_s_table_matches_the_keys() {
    let readme = std::fs::read_to_string(common::root().join("docs/scene-format.md")).unwrap();
    let expected: Vec<(String, String, String)> = keys::keys()
        .iter()
        .map(|k| {
            let table = if k.table == Table::Top { "top level".to_string() } else { format!("`{}`", k.table.header()) };
            (table, format!("`{}`", k.key), k.default.readme())
        })
        .collect();
    let rows: Vec<(String, String, String)> = readme
        .lines()
        .skip_while(|l| !l.starts_with("| table | key | default |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let c: Vec<&str> = l.split(" | ").map(|c| c.trim_matches(|ch| ch == '|' || ch == ' ')).collect();
            (c[0].to_string(), c[1].to_string(), c[2].to_string())
        })
        .collect();
    if rows != expected {
        let table: String = keys::keys()
            .iter()
            .zip(&expected)
            .map(|(k, (t, key, d))| format!("| {t} | {key} | {d} | {} |\n", k.doc))
            .collect();
        panic!("docs/scene-format.md's table of scene keys disagrees with dermis::scene::format::keys; it should read:\n{table}");
    }
    // The minimal scene the page shows first is complete.
    let minimal = readme.split("```toml\n").nth(1).and_then(|s| s.split("```").next()).expect("a ```toml block");
    let f = parse(minimal);
    assert_eq!(f.lights.len(), 1);
    assert!(f.notes().is_empty());
}

#[test]
fn three_problems_are_reported_with_three_lines() {
    let text = "mesh = \"builtin\"\n\n[quality]\nlight_map = 0\nblur_taps = 999\n\n[output]\nwidth = 0\n";
    let e = problems(text);
    assert!(e.contains("3 problems"), "{e}");
    assert_eq!(lines(&e), vec![4, 5, 8], "{e}");
    assert!(e.contains("quality.light_map = 0 is outside 1..=16384"), "{e}");
    assert!(e.contains(&format!("quality.blur_taps = 999 is outside 1..={}", dermis::kernel::MAX_TAPS)), "{e}");
    assert!(e.contains("output.width = 0 is outside 1..=16384"), "{e}");
    // Type errors, unknown keys and value checks together, in file order.
    let text = "mesh = \"builtin\"\nmm_per_unit = \"big\"\ncolour = 3\n[[light]]\nkind = \"laser\"\n[quality]\nlight_map = -4\n";
    let e = problems(text);
    assert!(e.contains("4 problems"), "{e}");
    assert_eq!(lines(&e), vec![2, 3, 5, 7], "{e}");
    assert!(e.contains("mm_per_unit = \"big\": expected a number"), "{e}");
    assert!(e.contains("unknown kind \"laser\" (allowed: \"directional\", \"spot\")"), "{e}");
    assert!(e.contains("quality.light_map = -4: expected a whole number"), "{e}");
}

#[test]
fn unknown_keys_are_refused() {
    let base = "mesh = \"builtin\"\n";
    for (text, needle) in [
        (format!("{base}colour = 3\n"), "unknown key `colour` at the top level"),
        (
            format!("{base}[quality]\nlightmap = 512\n"),
            "unknown key `lightmap` in [quality]; did you mean `light_map`?",
        ),
        (
            format!("{base}[output]\nframes = 2\n"),
            "unknown key `frames` in [output] (allowed: width, height, exposure)",
        ),
        (format!("{base}{KEY_LIGHT}radius = 2\n"), "unknown key `radius` in [[light]]"),
        (
            format!("{base}[material]\nexponent = {{ value = 0.5, scale = 2 }}\n"),
            "unknown key `scale` in material.exponent",
        ),
    ] {
        let e = problems(&text);
        assert!(e.contains(needle), "{e}");
        assert_eq!(lines(&e).len(), 1, "{e}");
    }
}

#[test]
fn a_key_in_the_wrong_table_gets_a_hint() {
    let e = problems("mesh = \"builtin\"\n[camera]\nfov_deg = 30.0\npreset = \"fast\"\n");
    assert!(
        e.contains(
            "line 4, column 1: unknown key `preset` in [camera]: `preset` belongs at the top level, before any table"
        ),
        "{e}"
    );
    let e = problems("mesh = \"builtin\"\n[material]\nlight_map = 512\n");
    assert!(
        e.contains("line 3, column 1: unknown key `light_map` in [material]: `light_map` belongs in [quality]"),
        "{e}"
    );
    let e = problems("mesh = \"builtin\"\nexposure = 2.0\n");
    assert!(e.contains("`exposure` belongs in [output]"), "{e}");
    let e = problems("mesh = \"builtin\"\n[light]\nkind = \"directional\"\ndirection = [0, 0, 1]\n");
    assert!(e.contains("[light] is a list: write [[light]]"), "{e}");
}

#[test]
fn no_light_gets_the_default_key_light_and_a_note() {
    let f = parse("mesh = \"builtin\"\n[material]\nbake_size = 16\n");
    assert!(f.lights.is_empty());
    let notes = f.notes();
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(notes[0].contains("no [[light]]") && notes[0].contains("default key light"), "{notes:?}");
    let s = f.resolve(Path::new("."), Path::new("t.toml")).unwrap();
    assert_eq!(s.lights, vec![LightFile::default_key().to_light(0, 1.0).unwrap()]);
    assert_eq!(s.key_light(), Some(0));
    // A scene with a light of its own gets no note.
    assert!(parse(&format!("mesh = \"builtin\"\n{KEY_LIGHT}")).notes().is_empty());
}

#[test]
fn a_partial_camera_frames_the_rest() {
    let scene = |cam: &str| {
        parse(&format!("mesh = \"builtin\"\n{KEY_LIGHT}[material]\nbake_size = 16\n{cam}"))
            .resolve(Path::new("."), Path::new("t.toml"))
            .unwrap()
            .camera
    };
    let framed = scene("");
    assert_eq!(scene("[camera]\n"), framed, "an empty [camera] is an absent one");
    let t = scene("[camera]\ntarget = [0.0, 1.0, 0.0]\n");
    assert_eq!(t.target, glam::Vec3::new(0.0, 1.0, 0.0));
    assert_eq!(t.position - t.target, framed.position - framed.target, "the eye keeps the framing offset");
    let p = scene("[camera]\nposition = [0.0, 0.0, 20.0]\nnear = 2.0\n");
    assert_eq!((p.target, p.near), (framed.target, 2.0), "the target is the mesh's centre");
    assert!(p.far > (p.position - p.target).length());
    let f = scene("[camera]\nfov_deg = 20.0\n");
    assert_eq!(f.fov_deg, 20.0);
    assert!(f.position.z > framed.position.z, "a narrower view frames from farther");
}

#[test]
fn validate_needs_no_file() {
    let q = Quality { light_map: 0, blur_taps: 999, pcf_grid: 9, ..Quality::default() };
    let keys: Vec<String> = q.validate().into_iter().map(|p| p.key).collect();
    assert_eq!(keys, ["quality.light_map", "quality.blur_taps", "quality.pcf_grid"]);
    assert!(Quality::default().validate().is_empty());
    let mut s = Scene::with_mesh(dermis::scene::builtin::build(1).mesh, 45.0, vec![]);
    assert!(s.validate().is_empty(), "{:?}", s.validate());
    s.mm_per_unit = 0.0;
    s.output = [0, 64];
    s.quality.blur_passes = 17;
    let keys: Vec<String> = s.validate().into_iter().map(|p| p.key).collect();
    assert_eq!(keys, ["quality.blur_passes", "output.width", "mm_per_unit"]);
}

#[test]
fn minimal_scene_renders_like_every_default_written_out() {
    // Small sizes for speed, the same in both; every other key is left out of one and written
    // out (by `dermis init`) in the other.
    let small = [
        ("bake_size = 512", "bake_size = 64"),
        ("light_map = 768", "light_map = 128"),
        ("shadow_map = 2048", "shadow_map = 256"),
        ("width = 768", "width = 96"),
        ("height = 768", "height = 96"),
    ];
    let full = replaced(&keys::template(), &small);
    let minimal = format!(
        "mesh = \"builtin\"\n{KEY_LIGHT}[material]\nbake_size = 64\n[quality]\nlight_map = 128\nshadow_map = 256\n[output]\nwidth = 96\nheight = 96\n"
    );
    let ctx = common::ctx();
    let render = |text: &str| {
        let s = parse(text).resolve(Path::new("."), Path::new("t.toml")).unwrap();
        let mut r = Renderer::new(&ctx, &s).unwrap();
        r.render(&s, &FrameOptions::default()).unwrap();
        r.read_final_rgba8().unwrap()
    };
    let (w, h, a) = render(&minimal);
    let (_, _, b) = render(&full);
    assert_eq!((w, h), (96, 96));
    let lit = a.chunks_exact(4).filter(|p| p[0] > 40).count();
    assert!(lit > 1000, "the minimal scene is (nearly) black: {lit} lit pixels");
    let diff = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!(diff, 0, "{diff} bytes differ: bit-identical RGBA8 expected");
    image::save_buffer(common::out_dir("scene_defaults").join("minimal.png"), &a, w, h, image::ColorType::Rgba8)
        .unwrap();
    common::assert_clean(&ctx);
}
