//! Scene files and meshes: the shipped scenes resolve, and malformed input gets a clear,
//! typed error that names the file and the problem.

use std::path::Path;

use crate::common;

use dermis::scene::{Mesh, SceneFile};
use dermis::{Error, Scene};

fn parse_err(text: &str) -> String {
    let p = Path::new("bad.toml");
    let r = SceneFile::parse(text, p).and_then(|f| f.resolve(Path::new("."), p));
    match r {
        Err(e @ Error::Asset { .. }) => e.to_string(),
        Err(e) => panic!("wrong error kind: {e:?}"),
        Ok(_) => panic!("accepted: {text}"),
    }
}

#[test]
fn default_scene_resolves() {
    let s = Scene::builtin_default().unwrap();
    // Key, fill and rim (the rim from behind: it faces away from the camera).
    assert_eq!(s.lights.len(), 3);
    assert_eq!(s.key_light(), Some(0));
    let to_cam = (s.camera.position - s.camera.target).normalize();
    match s.lights[2].kind {
        dermis::scene::LightKind::Directional { to_light } => {
            assert!(to_light.dot(to_cam) < -0.3, "the third light should light the head from behind")
        }
        k => panic!("the rim light should be directional: {k:?}"),
    }
    assert!(s.mesh.triangle_count() > 10_000);
    assert_eq!(s.material.kernel_size_map.width, 512);
}

#[test]
fn malformed_scenes_are_clear_errors() {
    let base = "mesh = \"builtin\"\nmm_per_unit = 45.0\n";
    let e = parse_err(&format!("{base}colour = 3\n"));
    assert!(e.contains("bad.toml") && e.contains("unknown key `colour`"), "{e}");
    let e = parse_err("mesh = \"builtin\"\nmm_per_unit = \"big\"\n");
    assert!(e.contains("mm_per_unit = \"big\": expected a number"), "{e}");
    let e = parse_err(&format!("{base}[quality]\nlight_map = 0\n"));
    assert!(e.contains("quality.light_map"), "{e}");
    let e = parse_err(&format!("{base}[quality]\nlight_map = 100000\n"));
    assert!(e.contains("quality.light_map"), "{e}");
    let e = parse_err(&format!("{base}[quality]\nblur_taps = 999\n"));
    assert!(e.contains("blur_taps"), "{e}");
    let e = parse_err("mesh = \"builtin\"\nmm_per_unit = -1.0\n");
    assert!(e.contains("mm_per_unit"), "{e}");
    let e = parse_err(&format!("{base}[[light]]\nkind = \"laser\"\n"));
    assert!(e.contains("unknown kind"), "{e}");
    let e = parse_err(&format!("{base}[[light]]\nkind = \"directional\"\n"));
    assert!(e.contains("needs `direction`"), "{e}");
    let e = parse_err("mesh = \"nowhere.obj\"\nmm_per_unit = 45.0\n");
    assert!(e.contains("nowhere.obj"), "{e}");
}

#[test]
fn obj_without_uvs_loads_marked_for_an_atlas() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n";
    let m = Mesh::parse_obj(obj, Path::new("nouv.obj"), None).unwrap();
    assert!(m.uv_missing && m.triangle_count() == 1);
    // Some models with UVs and some without is refused: no one layout fits both.
    let mixed = "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\no b\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 4 5 6\n";
    let e = Mesh::parse_obj(mixed, Path::new("mixed.obj"), None).unwrap_err().to_string();
    assert!(e.contains("mixed.obj") && e.contains("no UVs"), "{e}");
}

#[test]
fn obj_without_normals_gets_them() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    let m = Mesh::parse_obj(obj, Path::new("tri.obj"), None).unwrap();
    assert_eq!(m.triangle_count(), 1);
    assert!((m.vertices[0].normal[2] - 1.0).abs() < 1e-6);
    assert!((m.vertices[0].tangent[0] - 1.0).abs() < 1e-6, "{:?}", m.vertices[0].tangent);
}

#[test]
fn real_head_scene_resolves() {
    let p = common::root().join("assets/lee-perry-smith.toml");
    if common::real_head().is_none() {
        return;
    }
    let s = Scene::load(&p).unwrap();
    assert_eq!(s.mesh.triangle_count(), 17_684);
    assert_eq!(s.material.albedo.width, 1024);
}

/// Midpoint subdivision (for the scaling study): 4× the triangles, the same surface (every
/// new vertex is an edge midpoint, so the bounds and the UV range do not move), the seams
/// kept (vertices split across a seam get separate midpoints), and finite tangent frames.
#[test]
fn subdivision_keeps_the_surface() {
    let m = dermis::scene::builtin::build(1).mesh;
    let s = m.subdivided();
    assert_eq!(s.triangle_count(), 4 * m.triangle_count());
    let (a, b) = (m.bounds(), s.bounds());
    assert!((a.0 - b.0).abs().max_element() < 1e-5 && (a.1 - b.1).abs().max_element() < 1e-5, "{a:?} {b:?}");
    // Euler: each old edge adds one vertex; count distinct undirected edges of the input.
    let mut edges = std::collections::HashSet::new();
    for t in m.indices.chunks_exact(3) {
        for (x, y) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            edges.insert((x.min(y), x.max(y)));
        }
    }
    assert_eq!(s.vertices.len(), m.vertices.len() + edges.len());
    assert!(s.vertices.iter().all(|v| v.tangent.iter().chain(&v.normal).all(|c| c.is_finite())));
    let uv_in = |v: &dermis::scene::Vertex| v.uv.iter().all(|c| (-1e-6..=1.0 + 1e-6).contains(c));
    assert_eq!(m.vertices.iter().all(uv_in), s.vertices.iter().all(uv_in));
}
