//! Every mesh at its true size: glTF in metres (its spec's unit), an OBJ's unit inferred from
//! its size and said, a stated `mm_per_unit` over both, and implausible sizes warned.
//!
//! The same head (the built-in one) is written in several units; each renders within
//! 1/255 mean of the head in its own unit over the head's pixels (the float rounding of the
//! scaled positions is all that differs). The old behaviour, a GLB in metres taken at 45 mm
//! a unit, is rendered too and must differ by far more: so the comparison can fail.

use std::path::{Path, PathBuf};

use dermis::scene::builtin;
use dermis::scene::import::export::write_glb;
use dermis::scene::{Mesh, SceneFile, TexelFormat, TextureData};
use dermis::{FrameOptions, Renderer, Scene, Target};

use crate::common;

/// The largest mean difference allowed over the head's pixels, in 8-bit steps.
const SAME: f64 = 1.0;

fn dir() -> PathBuf {
    let d = common::out_dir("units");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The head (in its own 45 mm unit) with its albedo and normal maps as PNG bytes.
fn head() -> (Mesh, Vec<u8>, Vec<u8>) {
    let h = builtin::build(1);
    let maps = builtin::bake_maps(&h, 128);
    let png = |m, f| TextureData::from_map(m, f).encode_png().unwrap();
    (h.mesh, png(&maps.albedo, TexelFormat::Srgba8), png(&maps.normal, TexelFormat::Rgba8))
}

/// A scene over `mesh` (a file in `dir()`), with `mm_per_unit` stated or not: its scene and
/// the notes dermis gave.
fn load(mesh: &Path, mm_per_unit: Option<f32>) -> (Scene, Vec<String>) {
    let unit = mm_per_unit.map_or(String::new(), |m| format!("mm_per_unit = {m:?}\n"));
    let text = format!(
        "mesh = {:?}\n{unit}[material]\nbake_size = 128\n[[light]]\nkind = \"directional\"\ndirection = [-0.5, 0.4, 0.75]\n\
         intensity = 2.0\nshadows = true\n[quality]\nlight_map = 256\nshadow_map = 512\n[output]\nwidth = 128\nheight = 128\n",
        mesh.file_name().unwrap().to_str().unwrap()
    );
    let p = dir().join(format!("{}.toml", mesh.file_name().unwrap().to_str().unwrap()));
    SceneFile::parse(&text, &p).unwrap().resolve_with_notes(&dir(), &p, &Default::default()).unwrap()
}

/// The final image (RGBA8) and which pixels are the head's.
fn render(scene: &Scene, name: &str) -> (Vec<u8>, Vec<bool>) {
    let ctx = common::ctx();
    let mut r = Renderer::new(&ctx, scene).unwrap();
    r.poison_targets().unwrap();
    r.render(scene, &FrameOptions::default()).unwrap();
    let (w, h, px) = r.read_final_rgba8().unwrap();
    let (_, _, _, depth) = r.read(Target::FinalDepth).unwrap();
    common::assert_clean(&ctx);
    image::save_buffer(dir().join(format!("{name}.png")), &px, w, h, image::ColorType::Rgba8).unwrap();
    (px, depth.iter().map(|d| *d < 1.0).collect())
}

/// Mean absolute difference over the pixels either image calls the head's, 8-bit steps.
fn mean_diff(a: &(Vec<u8>, Vec<bool>), b: &(Vec<u8>, Vec<bool>)) -> f64 {
    let (mut sum, mut n) = (0u64, 0u64);
    for (i, (&ha, &hb)) in a.1.iter().zip(&b.1).enumerate() {
        if ha || hb {
            sum += (0..3).map(|c| a.0[4 * i + c].abs_diff(b.0[4 * i + c]) as u64).sum::<u64>();
            n += 3;
        }
    }
    assert!(n > 3 * 3000, "only {} head pixels: is the head in the image?", n / 3);
    sum as f64 / n as f64
}

fn scaled(mesh: &Mesh, s: f32) -> Mesh {
    let mut m = mesh.clone();
    m.scale(s);
    m
}

fn write_obj(mesh: &Mesh, name: &str) -> PathBuf {
    let p = dir().join(name);
    let mut f = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
    mesh.write_obj(&mut f, None).unwrap();
    p
}

#[test]
fn the_same_head_in_metres_millimetres_and_its_own_unit_renders_alike() {
    let (mesh, albedo, normal) = head();
    let mm = builtin::MM_PER_UNIT;
    // write_glb scales by mm_per_unit / 1000: 45 writes metres, 45 000 millimetres, 1000 the
    // head's own units.
    let files = [("metres.glb", mm, None), ("millimetres.glb", mm * 1000.0, Some(1.0)), ("own.glb", 1000.0, Some(mm))];
    let mut images = vec![];
    for (name, k, stated) in files {
        std::fs::write(dir().join(name), write_glb(&mesh, k, &albedo, &normal).unwrap()).unwrap();
        let (scene, notes) = load(&dir().join(name), stated);
        assert!((scene.mm_per_unit * scene.mesh.bounds().1.y - mm * mesh.bounds().1.y).abs() < 0.01, "{name}");
        match stated {
            None => assert!(notes.iter().any(|n| n.contains("metres") && n.contains("glTF")), "{name}: {notes:?}"),
            Some(_) => assert!(!notes.iter().any(|n| n.contains("mesh unit")), "{name}: a stated unit is not noted"),
        }
        assert!(!notes.iter().any(|n| n.contains("wax") || n.contains("not show")), "{name}: {notes:?}");
        images.push((name, render(&scene, name)));
    }
    for (name, img) in &images[1..] {
        let d = mean_diff(&images[0].1, img);
        println!("{name} against metres.glb: {d:.3}/255 mean over the head");
        assert!(d <= SAME, "{name}: {d:.3}/255");
    }
    // The metres GLB taken at 45 mm a unit (what dermis did before): an 11 mm head, warned,
    // and an image far from the true one.
    let (wax, notes) = load(&dir().join("metres.glb"), Some(mm));
    assert!(notes.iter().any(|n| n.contains("wax")), "{notes:?}");
    let d = mean_diff(&images[0].1, &render(&wax, "metres_at_45mm"));
    println!("metres.glb at 45 mm per unit against metres: {d:.3}/255 mean over the head");
    assert!(d > 4.0 * SAME, "the wrong unit changes the image by only {d:.3}/255");
}

#[test]
fn an_obj_s_unit_is_inferred_and_said() {
    let (mesh, ..) = head();
    let mm = builtin::MM_PER_UNIT;
    let reference = render(&load(&write_obj(&mesh, "own.obj"), Some(mm)).0, "obj_own");
    for (name, per_unit) in [("millimetres", 1.0), ("centimetres", 10.0), ("inches", 25.4)] {
        let file = write_obj(&scaled(&mesh, mm / per_unit), &format!("{name}.obj"));
        let (scene, notes) = load(&file, None);
        let note = notes.iter().find(|n| n.starts_with("mesh unit:")).unwrap_or_else(|| panic!("{name}: {notes:?}"));
        assert!(note.contains(name) && note.contains("inferred") && note.contains("--mm-per-unit"), "{note}");
        assert_eq!(notes.iter().filter(|n| n.starts_with("mesh unit:")).count(), 1, "one line: {notes:?}");
        assert_eq!(scene.mm_per_unit, per_unit, "{name}");
        let d = mean_diff(&reference, &render(&scene, &format!("obj_{name}")));
        println!("{name}.obj, inferred: {d:.3}/255 mean over the head against the head in its own unit");
        assert!(d <= SAME, "{name}: {d:.3}/255");
    }
}

#[test]
fn a_stated_unit_overrides_the_file_s_and_the_inference() {
    let (mesh, albedo, normal) = head();
    let mm = builtin::MM_PER_UNIT;
    let glb = dir().join("override.glb");
    std::fs::write(&glb, write_glb(&mesh, mm, &albedo, &normal).unwrap()).unwrap();
    assert_eq!(load(&glb, None).0.mm_per_unit, 1000.0);
    assert_eq!(load(&glb, Some(250.0)).0.mm_per_unit, 250.0);
    let obj = write_obj(&scaled(&mesh, mm / 10.0), "override_cm.obj");
    assert_eq!(load(&obj, None).0.mm_per_unit, 10.0);
    let (s, notes) = load(&obj, Some(25.4));
    assert_eq!(s.mm_per_unit, 25.4);
    assert!(!notes.iter().any(|n| n.starts_with("mesh unit:")), "{notes:?}");
    // Scene::from_mesh_with (render --mesh): None infers, Some states.
    let (s, notes) = Scene::from_mesh_with(&obj, None, &Default::default()).unwrap();
    assert_eq!(s.mm_per_unit, 10.0);
    assert!(notes.iter().any(|n| n.contains("centimetres")), "{notes:?}");
    assert_eq!(Scene::from_mesh_with(&obj, Some(12.5), &Default::default()).unwrap().0.mm_per_unit, 12.5);
}

#[test]
fn implausible_sizes_are_warned_and_a_head_is_not() {
    let (mesh, ..) = head();
    let mm = builtin::MM_PER_UNIT;
    let obj = write_obj(&scaled(&mesh, mm / 10.0), "sizes_cm.obj");
    let warned = |unit: Option<f32>| {
        load(&obj, unit).1.into_iter().filter(|n| n.contains("wax") || n.contains("not show")).collect::<Vec<_>>()
    };
    assert!(warned(None).is_empty(), "the inferred centimetres: {:?}", warned(None));
    assert!(warned(Some(10.0)).is_empty());
    let small = warned(Some(0.5));
    assert!(small.len() == 1 && small[0].contains("wax") && small[0].contains("mm across"), "{small:?}");
    let large = warned(Some(1000.0));
    assert!(large.len() == 1 && large[0].contains("not show"), "{large:?}");
    // `dermis check` says the size, the unit and where it came from, and the warning.
    let text = dermis::scene::uv::check::check_mesh_file(&obj, None, false).unwrap();
    assert!(text.contains("unit: centimetres (10 mm per unit), inferred"), "{text}");
    assert!(text.contains(" mm") && !text.contains("warning"), "{text}");
    let text = dermis::scene::uv::check::check_mesh_file(&obj, Some(1000.0), false).unwrap();
    assert!(text.contains("stated by --mm-per-unit") && text.contains("warning: "), "{text}");
}
