//! glTF 2.0: the built-in head written as a GLB (positions, normals, UVs, tangents, indices,
//! its albedo and normal maps embedded as PNGs) renders as the same head written as an OBJ
//! with an MTL, within 1/255; malformed files get errors that name the file and the problem.
//!
//! The GLB is written by `dermis::scene::import::export::write_glb` (whose JSON goes through
//! `gltf-json`'s types before it is packed); the malformed files by the test.

use crate::common;

use std::path::{Path, PathBuf};

use dermis::scene::{builtin, Mesh, SceneFile, TextureData};
use dermis::{Error, Scene};

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("dermis-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn png(t: &TextureData) -> Vec<u8> {
    t.encode_png().unwrap()
}

/// A scene over `mesh`, with `mm_per_unit` stated where given (else the file's own unit).
fn scene(mesh: &Path, d: &Path, mm_per_unit: Option<f32>) -> Scene {
    let unit = mm_per_unit.map_or(String::new(), |m| format!("mm_per_unit = {m:?}\n"));
    let text = format!(
        r#"mesh = "{}"
{unit}[material]
specular = "specular.png"
exponent = "exponent.png"
kernel_size = "kernel_size.png"
[[light]]
kind = "directional"
direction = [-0.5, 0.4, 0.75]
intensity = 2.0
shadows = true
[quality]
light_map = 512
shadow_map = 1024
[output]
width = 256
height = 256
"#,
        mesh.display()
    );
    let p = d.join("scene.toml");
    SceneFile::parse(&text, &p).unwrap().resolve(d, &p).unwrap()
}

fn render(scene: &Scene, name: &str) -> Vec<u8> {
    common::render_final(scene, "gltf", name)
}

#[test]
fn glb_renders_as_the_obj() {
    let d = dir().join("round_trip");
    std::fs::create_dir_all(&d).unwrap();
    let head = builtin::build(1);
    let maps = builtin::bake_maps(&head, 256);
    let tex = |m, f| TextureData::from_map(m, f);
    use dermis::scene::TexelFormat::{Rgba8, Srgba8, R8};
    let (albedo, normal) = (png(&tex(&maps.albedo, Srgba8)), png(&tex(&maps.normal, Rgba8)));
    for (name, m) in [("specular", &maps.specular), ("exponent", &maps.exponent), ("kernel_size", &maps.kernel_size)] {
        std::fs::write(d.join(format!("{name}.png")), png(&tex(m, R8))).unwrap();
    }
    std::fs::write(d.join("albedo.png"), &albedo).unwrap();
    std::fs::write(d.join("normal.png"), &normal).unwrap();
    std::fs::write(d.join("head.mtl"), "newmtl skin\nmap_Kd albedo.png\nmap_Bump normal.png\n").unwrap();
    let mut f = std::io::BufWriter::new(std::fs::File::create(d.join("head.obj")).unwrap());
    head.mesh.write_obj(&mut f, Some("head.mtl")).unwrap();
    drop(f);
    // The GLB in metres, glTF's unit; the OBJ in the head's own, stated.
    let glb = dermis::scene::import::export::write_glb(&head.mesh, builtin::MM_PER_UNIT, &albedo, &normal).unwrap();
    std::fs::write(d.join("head.glb"), glb).unwrap();

    let (obj, glb) = (scene(&d.join("head.obj"), &d, Some(builtin::MM_PER_UNIT)), scene(&d.join("head.glb"), &d, None));
    assert_eq!(glb.mm_per_unit, 1000.0, "a GLB is in metres");
    assert_eq!(obj.mesh.triangle_count(), glb.mesh.triangle_count());
    assert!(matches!(glb.mesh.material_paths.albedo, Some(dermis::scene::MapRef::Encoded { .. })));
    assert_eq!(glb.material.albedo.bytes, obj.material.albedo.bytes, "the embedded albedo");
    let (a, b) = (render(&obj, "obj"), render(&glb, "glb"));
    let lit = a.chunks_exact(4).filter(|p| p[..3].iter().any(|&c| c > 20)).count();
    assert!(lit > 5000, "only {lit} lit pixels: is the image black?");
    let max = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
    println!("GLB against OBJ: max difference {max}/255 over {} pixels ({lit} lit)", a.len() / 4);
    assert!(max <= 1, "the GLB renders {max}/255 away from the OBJ");
}

fn gltf_error(name: &str, bytes: &[u8], needle: &str) {
    let p = dir().join(name);
    std::fs::write(&p, bytes).unwrap();
    let e = Mesh::load(&p).expect_err(name);
    assert!(matches!(e, Error::Asset { .. }), "{name}: {e:?}");
    let s = e.to_string();
    println!("{name}: {s}");
    assert!(s.contains(name), "{name}: the error does not name the file: {s}");
    assert!(s.contains(needle), "{name}: {s}");
}

#[test]
fn malformed_gltf_gets_errors() {
    let tri = |extra: &str, accessors: &str, buffers: &str| {
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}{extra}}}]}}],
"nodes": [{{"mesh": 0}}], "accessors": [{accessors}],
"bufferViews": [{{"buffer": 0, "byteLength": 36}}], "buffers": [{buffers}]}}"#
        )
    };
    let pos = r#"{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}"#;
    let data = "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";
    let ok_buffer = format!(r#"{{"byteLength": 36, "uri": "{data}"}}"#);
    // The well-formed file loads (so the cases below fail for their one defect).
    let p = dir().join("ok.gltf");
    std::fs::write(&p, tri("", pos, &ok_buffer)).unwrap();
    let m = Mesh::load(&p).unwrap();
    assert_eq!(m.triangle_count(), 1);
    assert!(m.uv_missing);

    gltf_error("empty.glb", b"", "empty");
    gltf_error("truncated.glb", &b"glTF\x02\x00\x00\x00\xff\x00\x00\x00JSON"[..], "not a valid glTF");
    gltf_error("not_json.gltf", b"{ this is not json", "not a valid glTF");
    gltf_error("no_asset.gltf", br#"{"meshes": []}"#, "not a valid glTF");
    gltf_error(
        "bad_accessor.gltf",
        tri("", pos, &ok_buffer).replace(r#""POSITION": 0"#, r#""POSITION": 7"#).as_bytes(),
        "accessor 7",
    );
    gltf_error(
        "short_buffer.gltf",
        tri("", pos, &ok_buffer).replace(r#""byteLength": 36, "uri""#, r#""byteLength": 360, "uri""#).as_bytes(),
        "",
    );
    gltf_error(
        "missing_bin.gltf",
        tri("", pos, r#"{"byteLength": 36, "uri": "nowhere.bin"}"#).as_bytes(),
        "nowhere.bin",
    );
    gltf_error(
        "bad_base64.gltf",
        tri("", pos, r#"{"byteLength": 36, "uri": "data:application/octet-stream;base64,@@@@"}"#).as_bytes(),
        "base64",
    );
    gltf_error("points.gltf", tri(r#", "mode": 0"#, pos, &ok_buffer).as_bytes(), "no triangles");
    // Read from the positions' bytes: 1.0f32 as a u32 is 1065353216.
    let idx = r#"{"bufferView": 0, "byteOffset": 12, "componentType": 5125, "count": 3, "type": "SCALAR"}"#;
    gltf_error(
        "bad_index.gltf",
        tri(r#", "indices": 1"#, &format!("{pos}, {idx}"), &ok_buffer).as_bytes(),
        "out of range",
    );
    // Accessors that claim more than their bytes hold: refused before anything is read.
    gltf_error(
        "long_accessor.gltf",
        tri("", &pos.replace(r#""count": 3"#, r#""count": 1000000"#), &ok_buffer).as_bytes(),
        "accessor 0 claims 1000000 elements of 12 bytes",
    );
    gltf_error(
        "offset_accessor.gltf",
        tri("", &pos.replace(r#""bufferView": 0,"#, r#""bufferView": 0, "byteOffset": 4,"#), &ok_buffer).as_bytes(),
        "its buffer view 0 holds 36",
    );
    // Component types the spec does not allow for what is read (the fuzzer's first find:
    // float indices reached an `unreachable!` in the gltf crate's reader).
    let float_idx = r#"{"bufferView": 0, "componentType": 5126, "count": 3, "type": "SCALAR"}"#;
    gltf_error(
        "float_indices.gltf",
        tri(r#", "indices": 1"#, &format!("{pos}, {float_idx}"), &ok_buffer).as_bytes(),
        "indices accessor 1 is F32 Scalar, where glTF requires an unsigned SCALAR",
    );
    gltf_error(
        "byte_positions.gltf",
        tri("", &pos.replace("5126", "5121"), &ok_buffer).as_bytes(),
        "Positions accessor 0 is U8 Vec3, where glTF requires FLOAT VEC3",
    );
    let long_view =
        tri("", pos, &ok_buffer).replace(r#""byteLength": 36}], "buffers""#, r#""byteLength": 72}], "buffers""#);
    gltf_error("long_view.gltf", long_view.as_bytes(), "buffer view 0 claims bytes 0..72 of buffer 0, which holds 36");
}

#[test]
fn gltf_uris_stay_in_the_model_s_folder() {
    use dermis::scene::import::gltf::UriPolicy;
    let d = dir().join("uris");
    let inner = d.join("model");
    std::fs::create_dir_all(inner.join("sub")).unwrap();
    // 36 bytes: a triangle's positions, beside the model, in a subfolder and one level up.
    let tri_bytes: Vec<u8> =
        [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    for f in [inner.join("tri.bin"), inner.join("sub/tri.bin"), d.join("outside.bin")] {
        std::fs::write(f, &tri_bytes).unwrap();
    }
    let gltf = |uri: &str| {
        format!(
            r#"{{"asset": {{"version": "2.0"}}, "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}}],
"nodes": [{{"mesh": 0}}], "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}}],
"bufferViews": [{{"buffer": 0, "byteLength": 36}}], "buffers": [{{"byteLength": 36, "uri": "{uri}"}}]}}"#
        )
    };
    let load = |name: &str, uri: &str, policy: UriPolicy| {
        let p = inner.join(name);
        std::fs::write(&p, gltf(uri)).unwrap();
        Mesh::load_gltf_with(&p, policy)
    };
    // Inside the folder: read.
    for (name, uri) in [("plain.gltf", "tri.bin"), ("sub.gltf", "sub/tri.bin"), ("back_in.gltf", "sub/../tri.bin")] {
        assert_eq!(load(name, uri, UriPolicy::InsideFolder).unwrap().triangle_count(), 1, "{name}");
    }
    let outside = d.join("outside.bin").display().to_string();
    let refused = [
        ("up.gltf", "../outside.bin".to_string(), "leaves the glTF's folder"),
        ("deep_up.gltf", "sub/../../outside.bin".to_string(), "leaves the glTF's folder"),
        ("escaped.gltf", "sub/%2E%2E/%2E%2E/outside.bin".to_string(), "leaves the glTF's folder"),
        ("absolute.gltf", outside.clone(), "absolute path"),
        ("file_uri.gltf", format!("file://{outside}"), "absolute path"),
    ];
    for (name, uri, needle) in &refused {
        let e = load(name, uri, UriPolicy::InsideFolder).expect_err(name).to_string();
        println!("{name}: {e}");
        assert!(e.contains(name) && e.contains(needle) && e.contains("--allow-any-uri"), "{name}: {e}");
        // The override reads it.
        assert_eq!(load(name, uri, UriPolicy::Any).unwrap().triangle_count(), 1, "{name} with UriPolicy::Any");
    }
    // Other schemes: never fetched.
    let e = load("http.gltf", "http://example.invalid/tri.bin", UriPolicy::Any).unwrap_err().to_string();
    assert!(e.contains("unsupported URI"), "{e}");
    // A scene's LoadOptions carry the policy.
    let scene = d.join("model/scene.toml");
    std::fs::write(&scene, "mesh = \"up.gltf\"\nmm_per_unit = 1000.0\n").unwrap();
    let e = match dermis::Scene::load_with(&scene, &Default::default()) {
        Ok(_) => panic!("a URI that leaves the folder was read"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("leaves the glTF's folder"), "{e}");
    let any = dermis::scene::LoadOptions { any_uri: true, ..Default::default() };
    assert!(dermis::Scene::load_with(&scene, &any).is_ok());
}

#[test]
fn exported_builtin_head_renders_as_the_builtin_one() {
    // `dermis export builtin`: its scene over head.obj and the PNG maps renders as the
    // default scene does; its GLB loads as the same mesh.
    let d = dir().join("export");
    let names = dermis::scene::import::export::export_builtin(&d, 512).unwrap();
    assert!(names.iter().any(|n| n == "head.glb") && names.iter().any(|n| n == "scene.toml"), "{names:?}");
    let mut exported = Scene::load(&d.join("scene.toml")).unwrap();
    let mut builtin = Scene::builtin_default().unwrap();
    for s in [&mut exported, &mut builtin] {
        s.output = [256, 256];
    }
    let (a, b) = (render(&builtin, "builtin_default"), render(&exported, "exported"));
    let max = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
    println!("exported scene against the built-in default: max {max}/255");
    assert!(max <= 1, "{max}/255");
    let glb = Mesh::load(&d.join("head.glb")).unwrap();
    assert_eq!(
        (glb.triangle_count(), glb.vertices.len()),
        (builtin.mesh.triangle_count(), builtin.mesh.vertices.len())
    );
}
