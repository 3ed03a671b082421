//! Heads from elsewhere: meshes whose UVs cannot carry the diffusion (mirrored halves,
//! collapsed, missing, overlapping islands) are detected by the UV check, get a generated
//! atlas, and render like the same surface with clean UVs; OBJ files as other tools write
//! them load.
//!
//! The meshes are the built-in head written to OBJ files with its UVs broken, and its
//! material made constant (albedo, normal, specular, kernel size), so that the only thing
//! that differs between a broken mesh and the clean one is the light map's layout: the light
//! reaching each surface point is the same, so the final images are compared.

use crate::common;

use std::path::{Path, PathBuf};

use dermis::scene::builtin;
use dermis::scene::uv::check::{check_uvs, MAX_OVERLAP};
use dermis::scene::uv::raster::UvSet;
use dermis::scene::{LoadOptions, Mesh, SceneFile};
use dermis::Scene;

/// Where the tests write their meshes and scenes.
fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("dermis-any-head-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_obj(m: &Mesh, name: &str) -> PathBuf {
    let p = dir().join(name);
    let mut f = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
    m.write_obj(&mut f, None).unwrap();
    p
}

/// A scene over `mesh` with a constant material, a 512² light map and a 256² image. No
/// shadows: a hard shadow edge is drawn in light-map texels (the sawtooth docs/not-there-yet.md mentions),
/// so a layout at another texel density moves it by a texel; that is not what is compared.
fn scene_for(mesh: &Path, uv: &str) -> (Scene, Vec<String>) {
    let text = format!(
        r#"mesh = "{}"
uv = "{uv}"
[material]
albedo = {{ value = [0.62, 0.42, 0.34] }}
normal = {{ value = [0.5, 0.5, 1.0] }}
specular = {{ value = 0.5 }}
kernel_size = {{ value = 0.6 }}
[[light]]
kind = "directional"
direction = [-0.5, 0.4, 0.75]
color = [1.0, 0.95, 0.9]
intensity = 2.0
shadows = false
[quality]
light_map = 512
shadow_map = 1024
[output]
width = 256
height = 256
"#,
        mesh.display()
    );
    let p = dir().join(format!("{}-{uv}.toml", mesh.file_stem().unwrap().to_string_lossy()));
    let f = SceneFile::parse(&text, &p).unwrap();
    f.resolve_with_notes(&dir(), &p, &LoadOptions::default()).unwrap()
}

fn render(scene: &Scene, name: &str) -> Vec<u8> {
    common::render_final(scene, "any_head", name)
}

/// Over the pixels either image covers (not the black background): mean and 99th
/// percentile of the largest channel difference, in 1/255.
fn difference(a: &[u8], b: &[u8]) -> (f64, f64) {
    let mut d: Vec<f64> = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p[..3].iter().chain(&q[..3]).any(|&c| c > 20))
        .map(|(p, q)| (0..3).map(|c| (p[c] as f64 - q[c] as f64).abs()).fold(0.0, f64::max))
        .collect();
    assert!(d.len() > 5000, "only {} pixels cover the head: is the image black?", d.len());
    d.sort_by(f64::total_cmp);
    (d.iter().sum::<f64>() / d.len() as f64, d[d.len() * 99 / 100])
}

/// How closely an atlas render must match the clean-UV render. The atlas moves the light
/// map's seams and changes its texel density, so pixels at silhouettes (the ears' rims, the
/// nose's edge) and along new seams differ by a few levels; elsewhere they agree. Measured
/// (lavapipe) on the built-in head of surface nets, whose clean atlas has ~110 charts and
/// whose lips, lids, nostrils and ears vary within a texel of the 512² light map: mean
/// 1.14-1.50/255, p99 18-25/255 (on the earlier head of four grid islands, smooth
/// features: mean 0.71-0.99, p99 10-11). The same meshes through their own broken UVs
/// (`uv = "mesh"`): mean 54-211/255, p99 232-236/255, so the bounds still part the two by
/// an order of magnitude.
const MEAN_BOUND: f64 = 2.5;
const P99_BOUND: f64 = 40.0;

fn head() -> Mesh {
    builtin::build(1).mesh
}

/// The clean head's render, once per test binary.
fn clean_render() -> &'static Vec<u8> {
    static CLEAN: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    CLEAN.get_or_init(|| {
        let p = write_obj(&head(), "clean.obj");
        let (s, notes) = scene_for(&p, "auto");
        assert!(notes.iter().all(|n| !n.contains("atlas")), "the clean head needs no atlas: {notes:?}");
        render(&s, "clean")
    })
}

/// Checks that `mesh` is detected, gets an atlas, and renders like the clean head; and
/// that without the atlas (`uv = "mesh"`) it does not, so the comparison can fail.
fn broken(mesh: Mesh, name: &str, expect: &str) {
    let report = check_uvs(&mesh, UvSet::Texture);
    print!("{name}: {report}");
    let why = report.atlas_reason().unwrap_or_else(|| panic!("{name}: the UV check passed it"));
    assert!(why.contains(expect), "{name}: {why}");
    let p = write_obj(&mesh, &format!("{name}.obj"));
    let (s, notes) = scene_for(&p, "auto");
    let note = notes.iter().find(|n| n.contains("generated a diffusion atlas")).unwrap_or_else(|| panic!("{notes:?}"));
    println!("{name}: {note}");
    let after = check_uvs(&s.mesh, UvSet::Light);
    assert!(after.atlas_reason().is_none() || after.collapsed > 0.0, "{name}: the atlas fails the check: {after}");
    assert!(after.overlap <= MAX_OVERLAP, "{name}: the atlas overlaps: {after}");
    let img = render(&s, &format!("{name}_atlas"));
    let (mean, p99) = difference(clean_render(), &img);
    println!("{name}: atlas vs clean UVs: mean {mean:.2}/255, p99 {p99:.1}/255 (bounds {MEAN_BOUND}, {P99_BOUND})");
    assert!(mean <= MEAN_BOUND && p99 <= P99_BOUND, "{name}: the atlas render differs from the clean one");
    if !report.missing {
        let (s, _) = scene_for(&p, "mesh");
        let img = render(&s, &format!("{name}_mesh_uvs"));
        let (mean, p99) = difference(clean_render(), &img);
        println!("{name}: its own UVs vs clean UVs: mean {mean:.2}/255, p99 {p99:.1}/255");
        assert!(mean > MEAN_BOUND || p99 > P99_BOUND, "{name}: even its own UVs match: the comparison cannot fail");
    }
}

#[test]
fn mirrored_halves_get_an_atlas() {
    // Both halves of the face drawn onto one island: a cylindrical projection of |x|, as
    // game characters mirror the two halves.
    let mut m = head();
    let (lo, hi) = m.bounds();
    for v in &mut m.vertices {
        let a = v.pos[0].abs().atan2(v.pos[2]) / std::f32::consts::PI; // 0 front .. 1 back
        v.uv = [0.05 + 0.9 * a, 0.05 + 0.9 * (v.pos[1] - lo.y) / (hi.y - lo.y)];
        v.light_uv = v.uv;
    }
    m.compute_tangents();
    broken(m, "mirrored", "more than once");
}

#[test]
fn collapsed_uvs_get_an_atlas() {
    let mut m = head();
    for v in &mut m.vertices {
        v.uv = [0.5, 0.5];
        v.light_uv = v.uv;
    }
    m.compute_tangents();
    broken(m, "collapsed", "collapsed");
}

#[test]
fn missing_uvs_get_an_atlas() {
    let mut m = head();
    for v in &mut m.vertices {
        v.uv = [0.0; 2];
    }
    m.uv_missing = true;
    broken(m, "no_uvs", "no UVs");
}

#[test]
fn overlapping_islands_get_an_atlas() {
    // The ears' islands moved onto the face's.
    let mut m = head();
    for v in &mut m.vertices {
        if v.uv[0] > 0.7 {
            v.uv[0] -= 0.45;
        }
        v.light_uv = v.uv;
    }
    m.compute_tangents();
    broken(m, "overlapping", "more than once");
}

#[test]
fn obj_files_as_other_tools_write_them() {
    let d = dir().join("tools");
    std::fs::create_dir_all(d.join("tex")).unwrap();
    // A 2x2 PNG the MTL names with a Windows path.
    image::save_buffer(d.join("tex/skin.png"), &[200u8, 120, 100, 255].repeat(4), 2, 2, image::ColorType::Rgba8)
        .unwrap();
    std::fs::write(
        d.join("m.mtl"),
        b"newmtl skin\n# caf\xe9 (Latin-1)\nmap_Kd tex\\skin.png\nmap_Bump tex\\missing.png\n",
    )
    .unwrap();
    // Latin-1 in a comment and a name, `vt` with a third coordinate, negative indices.
    let obj = b"# made by a tool \xe9\xe8\nmtllib m.mtl\no t\xeate\nusemtl skin\n\
v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0 0\nvt 1 0 0\nvt 0 1 0\nvt 1 1 0\nvn 0 0 1\n\
f -4/-4/-1 -3/-3/-1 -2/-2/-1\nf -3/-3/-1 -1/-1/-1 -2/-2/-1\n";
    std::fs::write(d.join("tool.obj"), obj).unwrap();
    let m = Mesh::load(&d.join("tool.obj")).unwrap();
    assert_eq!(m.triangle_count(), 2);
    assert_eq!(m.vertices[3].uv, [1.0, 1.0]);
    let albedo = m.material_paths.albedo.as_ref().expect("map_Kd with a backslash").name();
    assert!(albedo.ends_with("tex/skin.png"), "{albedo}");
    // The missing normal map: a warning and the default, not a refusal; --strict refuses.
    let (s, notes) = Scene::from_mesh_with(&d.join("tool.obj"), Some(45.0), &LoadOptions::default()).unwrap();
    println!("{notes:?}");
    assert!(notes.iter().any(|n| n.contains("missing.png") && n.contains("default")), "{notes:?}");
    assert_eq!((s.material.albedo.width, s.material.normal.width), (2, 1));
    let e = Scene::from_mesh_with(&d.join("tool.obj"), Some(45.0), &LoadOptions { strict: true, ..Default::default() })
        .unwrap_err();
    assert!(e.to_string().contains("missing.png"), "{e}");
}
