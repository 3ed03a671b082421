//! Writing meshes out, so that people can look at them in other tools: OBJ (with an MTL)
//! through [`Mesh::write_obj`], GLB through [`write_glb`], and [`export_builtin`], which
//! writes the built-in head with its baked maps and a scene that renders it as `dermis
//! render` does.

use std::path::Path;

use crate::error::{Error, Result};
use crate::scene::builtin;
use crate::scene::import::texture::{TexelFormat, TextureData};
use crate::scene::Mesh;

/// A GLB of `mesh`, whose unit is `mm_per_unit` millimetres, in metres as glTF's spec says:
/// positions (scaled to metres), normals, UVs (made glTF's v-down), tangents and indices,
/// with `albedo` and `normal` (PNG bytes) embedded as its material's base colour and normal
/// textures. The JSON goes through `gltf-json`'s types, so what is written is valid glTF.
pub fn write_glb(mesh: &Mesh, mm_per_unit: f32, albedo: &[u8], normal: &[u8]) -> Result<Vec<u8>> {
    let metres = mm_per_unit / 1000.0;
    let mut bin: Vec<u8> = vec![];
    let mut views = vec![];
    let mut push = |bytes: &[u8], target: Option<u32>| {
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let t = target.map_or(String::new(), |t| format!(r#","target":{t}"#));
        views.push(format!(r#"{{"buffer":0,"byteOffset":{},"byteLength":{}{t}}}"#, bin.len(), bytes.len()));
        bin.extend_from_slice(bytes);
    };
    let n = mesh.vertices.len();
    let pos: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| (glam::Vec3::from(v.pos) * metres).into()).collect();
    let nrm: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| v.normal).collect();
    // glTF's v grows down the image.
    let uv: Vec<[f32; 2]> = mesh.vertices.iter().map(|v| [v.uv[0], 1.0 - v.uv[1]]).collect();
    let tan: Vec<[f32; 4]> = mesh.vertices.iter().map(|v| v.tangent).collect();
    push(bytemuck::cast_slice(&pos), Some(34962));
    push(bytemuck::cast_slice(&nrm), Some(34962));
    push(bytemuck::cast_slice(&uv), Some(34962));
    push(bytemuck::cast_slice(&tan), Some(34962));
    push(bytemuck::cast_slice(&mesh.indices), Some(34963));
    push(albedo, None);
    push(normal, None);
    let (lo, hi) = mesh.bounds();
    let (lo, hi) = (lo * metres, hi * metres);
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0", "generator": "dermis"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "TANGENT": 3}},
                               "indices": 4, "material": 0}}]}}],
  "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}, "normalTexture": {{"index": 1}}}}],
  "textures": [{{"source": 0}}, {{"source": 1}}],
  "images": [{{"bufferView": 5, "mimeType": "image/png"}}, {{"bufferView": 6, "mimeType": "image/png"}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": {n}, "type": "VEC3", "min": [{}, {}, {}], "max": [{}, {}, {}]}},
    {{"bufferView": 1, "componentType": 5126, "count": {n}, "type": "VEC3"}},
    {{"bufferView": 2, "componentType": 5126, "count": {n}, "type": "VEC2"}},
    {{"bufferView": 3, "componentType": 5126, "count": {n}, "type": "VEC4"}},
    {{"bufferView": 4, "componentType": 5125, "count": {}, "type": "SCALAR"}}
  ],
  "bufferViews": [{}],
  "buffers": [{{"byteLength": {}}}]
}}"#,
        lo.x,
        lo.y,
        lo.z,
        hi.x,
        hi.y,
        hi.z,
        mesh.indices.len(),
        views.join(","),
        bin.len()
    );
    let bad = |e: String| Error::asset("glb", e);
    let root: gltf::json::Root = gltf::json::deserialize::from_str(&json).map_err(|e| bad(e.to_string()))?;
    let json = gltf::json::serialize::to_vec(&root).map_err(|e| bad(e.to_string()))?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
        json: json.into(),
        bin: Some(bin.into()),
    };
    glb.to_vec().map_err(|e| bad(e.to_string()))
}

/// Writes the built-in head into `dir`: `head.obj` + `head.mtl` (in the head's own unit,
/// 45 mm, which `scene.toml` states), `head.glb` (the same mesh in metres, glTF's unit, with
/// the albedo and normal maps embedded), the baked maps as PNGs at `bake_size`
/// (albedo, normal, specular, exponent, kernel_size), and `scene.toml`: the default scene
/// over `head.obj` and those maps. Returns the names written.
pub fn export_builtin(dir: &Path, bake_size: u32) -> Result<Vec<String>> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e| Error::Io { path: p, source: e }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let head = builtin::build(1);
    let maps = builtin::cached_maps(&head, bake_size);
    let mut names = vec![];
    let mut write = |name: &str, bytes: &[u8]| -> Result<()> {
        let p = dir.join(name);
        crate::cache::write_atomic(&p, bytes)?;
        names.push(name.to_string());
        Ok(())
    };
    let png = |m, f| TextureData::from_map(m, f).encode_png();
    let (albedo, normal) = (png(&maps.albedo, TexelFormat::Srgba8)?, png(&maps.normal, TexelFormat::Rgba8)?);
    write("albedo.png", &albedo)?;
    write("normal.png", &normal)?;
    write("specular.png", &png(&maps.specular, TexelFormat::R8)?)?;
    write("exponent.png", &png(&maps.exponent, TexelFormat::R8)?)?;
    write("kernel_size.png", &png(&maps.kernel_size, TexelFormat::R8)?)?;
    write("head.mtl", b"# the built-in head, written by dermis export\nnewmtl skin\nmap_Kd albedo.png\nmap_Bump normal.png\nmap_Ks specular.png\n")?;
    let mut obj = vec![];
    head.mesh.write_obj(&mut obj, Some("head.mtl")).map_err(io(&dir.join("head.obj")))?;
    write("head.obj", &obj)?;
    write("head.glb", &write_glb(&head.mesh, builtin::MM_PER_UNIT, &albedo, &normal)?)?;
    let scene = crate::scene::format::file::DEFAULT_SCENE
        .replace("mesh = \"builtin\"", "mesh = \"head.obj\"")
        .replace("albedo = \"builtin\"", "albedo = \"albedo.png\"")
        .replace("normal = \"builtin\"", "normal = \"normal.png\"")
        .replace("specular = \"builtin\"", "specular = \"specular.png\"")
        .replace("exponent = \"builtin\"", "exponent = \"exponent.png\"")
        .replace("kernel_size = \"builtin\"", "kernel_size = \"kernel_size.png\"")
        .replace(
            &format!("bake_size = {}", crate::scene::MaterialFile::default().bake_size),
            &format!("bake_size = {bake_size}"),
        );
    write("scene.toml", scene.as_bytes())?;
    Ok(names)
}
