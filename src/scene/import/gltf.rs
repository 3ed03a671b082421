//! glTF 2.0 (`.gltf` with its buffers, and binary `.glb`) through the `gltf` crate.
//!
//! Every triangle primitive of every mesh that the default scene's nodes (or, without
//! scenes, every root node) place, with the node's world transform applied: positions,
//! normals (computed where absent), UVs (`TEXCOORD` of the base colour texture, made OBJ's
//! v-up), tangents (kept where the file has them; glTF's `w` means what dermis's does:
//! B = w · N × T is the normal map's green axis), and indices (strips and fans made lists).
//! Textures: the first material with a base colour or normal texture gives `albedo` and
//! `normal`, embedded in a GLB, in a data URI, or an external file; `KHR_texture_transform`
//! on the base colour texture is applied to the UVs.
//!
//! glTF's unit is the metre: a scene that leaves `mm_per_unit` out takes a glTF mesh at
//! 1000 mm per unit ([`crate::scene::import::units`]).
//!
//! A malformed file gets an error that names it and what is wrong. Before anything is read,
//! every accessor is checked against its buffer view and every view against its buffer
//! (an accessor that claims more elements than its bytes hold is refused by name); a panic
//! inside the parser is still caught and reported the same way, as a last line.
//!
//! **URIs.** A buffer or image is a GLB chunk, a `data:` URI, or a file named relative to
//! the glTF. By default ([`UriPolicy::InsideFolder`]) an absolute path (`/…`, `file:///…`)
//! and a relative one that leaves the glTF's folder (`../…`, judged lexically on the URI's
//! decoded components; symbolic links are not followed for this) are refused, as are other
//! schemes (`http:`, …) always; [`UriPolicy::Any`] (`LoadOptions::any_uri`, the CLI's
//! `--allow-any-uri`) allows any file path.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};

use crate::error::{Error, Result};
use crate::scene::import::mesh::{read_limited, MapRef, MaterialPaths};
use crate::scene::{Mesh, Vertex};

/// Which files a glTF's URIs may name (see the module's notes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UriPolicy {
    /// Files inside the glTF's folder only (the default).
    #[default]
    InsideFolder,
    /// Any file path, absolute or outside the folder.
    Any,
}

impl Mesh {
    /// Loads a glTF 2.0 file (`.gltf` or `.glb`) with the default [`UriPolicy`]; see this
    /// module's notes.
    pub fn load_gltf(path: &Path) -> Result<Mesh> {
        Mesh::load_gltf_with(path, UriPolicy::default())
    }

    /// [`Mesh::load_gltf`] with a [`UriPolicy`].
    pub fn load_gltf_with(path: &Path, uris: UriPolicy) -> Result<Mesh> {
        let bytes = read_limited(path)?;
        Mesh::parse_gltf(&bytes, path, uris)
    }

    /// A glTF or GLB from its bytes; `path` names it in errors, and its folder is where
    /// relative URIs are read from.
    pub fn parse_gltf(bytes: &[u8], path: &Path, uris: UriPolicy) -> Result<Mesh> {
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        // The checks in `parse` refuse every bad index and range found so far; should the
        // gltf crate still stop on one, it is an error naming the file, not a crash.
        let loaded = std::panic::catch_unwind(|| parse(bytes, &base, path, uris));
        match loaded {
            Ok(r) => r,
            Err(_) => Err(Error::asset(path, "malformed glTF (the parser stopped on a broken accessor or view)")),
        }
    }
}

/// The component types and shapes the spec allows for what dermis reads of a primitive (the
/// gltf crate's readers assume them: another type reads past the element or panics).
fn check_types(prim: &gltf::Primitive, uv_set: u32) -> std::result::Result<(), String> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    use gltf::Semantic as S;
    let want: [(S, &[T], D, &str); 4] = [
        (S::Positions, &[T::F32], D::Vec3, "FLOAT VEC3"),
        (S::Normals, &[T::F32], D::Vec3, "FLOAT VEC3"),
        (S::Tangents, &[T::F32], D::Vec4, "FLOAT VEC4"),
        (S::TexCoords(uv_set), &[T::F32, T::U8, T::U16], D::Vec2, "FLOAT, UNSIGNED_BYTE or UNSIGNED_SHORT VEC2"),
    ];
    let shape = |a: &gltf::Accessor| format!("{:?} {:?}", a.data_type(), a.dimensions());
    for (semantic, types, dims, spec) in want {
        if let Some(a) = prim.get(&semantic) {
            if !types.contains(&a.data_type()) || a.dimensions() != dims {
                return Err(format!(
                    "its {semantic:?} accessor {} is {}, where glTF requires {spec}",
                    a.index(),
                    shape(&a)
                ));
            }
        }
    }
    if let Some(a) = prim.indices() {
        if !matches!(a.data_type(), T::U8 | T::U16 | T::U32) || a.dimensions() != D::Scalar {
            return Err(format!(
                "its indices accessor {} is {}, where glTF requires an unsigned SCALAR",
                a.index(),
                shape(&a)
            ));
        }
    }
    Ok(())
}

/// Every accessor (and sparse part) within its buffer view, every view within its buffer.
fn check_ranges(doc: &gltf::Document, buffers: &[Vec<u8>], path: &Path) -> Result<()> {
    let bad = |msg: String| Error::asset(path, msg);
    for v in doc.views() {
        let len = buffers.get(v.buffer().index()).map(Vec::len).unwrap_or(0);
        let end = v.offset().checked_add(v.length());
        if end.is_none_or(|e| e > len) {
            return Err(bad(format!(
                "buffer view {} claims bytes {}..{} of buffer {}, which holds {len}",
                v.index(),
                v.offset(),
                end.map_or("overflow".into(), |e| e.to_string()),
                v.buffer().index()
            )));
        }
    }
    // The bytes `count` elements of `size` bytes, `stride` apart from `offset`, reach.
    let reach = |offset: usize, count: usize, size: usize, stride: usize| -> Option<usize> {
        if count == 0 {
            return Some(offset);
        }
        (count - 1).checked_mul(stride)?.checked_add(size)?.checked_add(offset)
    };
    for a in doc.accessors() {
        let size = a.size();
        if let Some(v) = a.view() {
            let stride = v.stride().unwrap_or(size);
            if stride < size && v.stride().is_some() {
                return Err(bad(format!(
                    "accessor {}: stride {stride} is less than its {size}-byte element",
                    a.index()
                )));
            }
            match reach(a.offset(), a.count(), size, stride) {
                Some(end) if end <= v.length() => {}
                end => {
                    return Err(bad(format!(
                        "accessor {} claims {} elements of {size} bytes ({} bytes from offset {}), its buffer view {} \
                         holds {}",
                        a.index(),
                        a.count(),
                        end.map_or("more than addressable".into(), |e| (e - a.offset()).to_string()),
                        a.offset(),
                        v.index(),
                        v.length()
                    )))
                }
            }
        }
        if let Some(sp) = a.sparse() {
            let n = sp.count();
            let (iv, vv) = (sp.indices().view(), sp.values().view());
            let isize = match sp.indices().index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            for (what, view, offset, size) in
                [("indices", iv, sp.indices().offset(), isize), ("values", vv, sp.values().offset(), size)]
            {
                if reach(offset, n, size, size).is_none_or(|e| e > view.length()) {
                    return Err(bad(format!(
                        "accessor {}: its sparse {what} claim {n} elements, more than buffer view {} holds",
                        a.index(),
                        view.index()
                    )));
                }
            }
        }
    }
    Ok(())
}

fn parse(bytes: &[u8], base: &Path, path: &Path, uris: UriPolicy) -> Result<Mesh> {
    let bad = |msg: String| Error::asset(path, msg);
    // gltf-json 1.4's own validation indexes the accessors with a primitive's attribute
    // indices unchecked (a panic on a bad index), so those are checked first.
    let raw =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| bad(format!("not a valid glTF file: {e}")))?;
    let accessors = raw.document.accessors().len();
    for m in raw.document.as_json().meshes.iter() {
        for (pi, p) in m.primitives.iter().enumerate() {
            let attribute = |k: &gltf::json::validation::Checked<gltf::Semantic>| match k {
                gltf::json::validation::Checked::Valid(s) => format!("attribute {s:?}"),
                gltf::json::validation::Checked::Invalid => "attribute".into(),
            };
            let named = p
                .attributes
                .iter()
                .map(|(k, v)| (attribute(k), v.value()))
                .chain(p.indices.map(|i| ("indices".to_string(), i.value())));
            for (what, i) in named {
                if i >= accessors {
                    return Err(bad(format!("primitive {pi}: its {what} names accessor {i} of {accessors}")));
                }
            }
        }
    }
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| bad(format!("not a valid glTF file: {e}")))?;
    let doc = &gltf.document;
    let buffers = load_buffers(doc, gltf.blob.as_deref(), base, path, uris)?;
    check_ranges(doc, &buffers, path)?;

    // The nodes to draw, with their world transforms.
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => {
            let children: std::collections::HashSet<usize> =
                doc.nodes().flat_map(|n| n.children().map(|c| c.index()).collect::<Vec<_>>()).collect();
            doc.nodes().filter(|n| !children.contains(&n.index())).collect()
        }
    };
    let mut stack: Vec<(gltf::Node, Mat4, usize)> = roots.into_iter().map(|n| (n, Mat4::IDENTITY, 0)).collect();
    let mut mesh = Mesh::default();
    let mut file_tangents: Vec<Option<[f32; 4]>> = vec![];
    let mut material: Option<gltf::Material> = None;
    let mut skipped_modes = 0usize;
    let mut with_uvs = 0usize;
    let mut without_uvs = 0usize;
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 256 {
            return Err(bad("node hierarchy deeper than 256 (a cycle?)".into()));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if !world.is_finite() {
            return Err(bad(format!("node {} has a non-finite transform", node.index())));
        }
        for c in node.children() {
            stack.push((c, world, depth + 1));
        }
        let Some(m) = node.mesh() else { continue };
        for prim in m.primitives() {
            use gltf::mesh::Mode;
            let mode = prim.mode();
            if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                skipped_modes += 1;
                continue;
            }
            if material.is_none() || material_has_no_textures(material.as_ref()) {
                let pm = prim.material();
                if pm.index().is_some() {
                    material = Some(pm);
                }
            }
            let where_ = || format!("mesh {} primitive {}", m.index(), prim.index());
            let set = prim.material().pbr_metallic_roughness().base_color_texture().map_or(0, |t| t.tex_coord());
            check_types(&prim, set).map_err(|e| bad(format!("{}: {e}", where_())))?;
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()));
            let positions: Vec<[f32; 3]> =
                reader.read_positions().ok_or_else(|| bad(format!("{} has no POSITION", where_())))?.collect();
            let n = positions.len();
            let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(|r| r.collect());
            let tangents: Option<Vec<[f32; 4]>> = reader.read_tangents().map(|r| r.collect());
            let uvs: Option<Vec<[f32; 2]>> = reader.read_tex_coords(set).map(|r| r.into_f32().collect());
            let list: Vec<u32> = match reader.read_indices() {
                Some(r) => r.into_u32().collect(),
                None => (0..n as u32).collect(),
            };
            for (name, len) in [
                ("NORMAL", normals.as_ref().map(|v| v.len())),
                ("TANGENT", tangents.as_ref().map(|v| v.len())),
                ("TEXCOORD", uvs.as_ref().map(|v| v.len())),
            ] {
                if let Some(l) = len {
                    if l != n {
                        return Err(bad(format!("{}: {name} has {l} entries for {n} positions", where_())));
                    }
                }
            }
            if let Some(&ix) = list.iter().find(|&&i| i as usize >= n) {
                return Err(bad(format!("{}: index {ix} is out of range (0..{n})", where_())));
            }
            let tris = triangles(mode, &list);
            if uvs.is_some() {
                with_uvs += 1;
            } else {
                without_uvs += 1;
            }
            let transform = texture_transform(&prim.material());
            let normal_m = Mat3::from_mat4(world).inverse().transpose();
            let flip = world.determinant() < 0.0;
            let first = mesh.vertices.len() as u32;
            for i in 0..n {
                let p = world.transform_point3(Vec3::from(positions[i]));
                let nrm = normals.as_ref().map_or(Vec3::ZERO, |v| (normal_m * Vec3::from(v[i])).normalize_or_zero());
                let uv = uvs.as_ref().map_or([0.0; 2], |v| {
                    let t = transform(v[i]);
                    [t[0], 1.0 - t[1]]
                });
                if !p.is_finite() || !nrm.is_finite() || !uv.iter().all(|c| c.is_finite()) {
                    return Err(bad(format!("{}: vertex {i} has a NaN or infinite value", where_())));
                }
                mesh.vertices.push(Vertex::new(p.into(), nrm.into(), uv));
                file_tangents.push(tangents.as_ref().and_then(|t| {
                    let t = Vec4::from(t[i]);
                    let xyz = world.transform_vector3(t.truncate()).try_normalize()?;
                    // A mirroring node transform reverses the frame's handedness.
                    let w = if (t.w < 0.0) != flip { -1.0 } else { 1.0 };
                    Some([xyz.x, xyz.y, xyz.z, w])
                }));
            }
            for t in tris {
                let t = if flip { [t[0], t[2], t[1]] } else { t };
                mesh.indices.extend(t.iter().map(|&i| first + i));
            }
            if normals.is_none() {
                mesh.compute_normals_range(first as usize);
            }
        }
    }
    if mesh.indices.is_empty() {
        let why =
            if skipped_modes > 0 { format!(" ({skipped_modes} point or line primitives)") } else { String::new() };
        return Err(bad(format!("no triangles{why}")));
    }
    if with_uvs > 0 && without_uvs > 0 {
        return Err(bad(format!(
            "{without_uvs} of its {} primitives have no TEXCOORD and the others do",
            with_uvs + without_uvs
        )));
    }
    mesh.uv_missing = with_uvs == 0;
    if let Some(mat) = &material {
        mesh.material_paths = MaterialPaths {
            albedo: mat
                .pbr_metallic_roughness()
                .base_color_texture()
                .map(|t| image_ref(t.texture(), &buffers, base, path, uris))
                .transpose()?,
            normal: mat.normal_texture().map(|t| image_ref(t.texture(), &buffers, base, path, uris)).transpose()?,
            specular: None,
        };
    }
    // Tangents: dermis's own where the file has none (the file's kept where it has them).
    mesh.compute_tangents();
    for (v, t) in mesh.vertices.iter_mut().zip(file_tangents) {
        if let Some(t) = t {
            v.tangent = t;
        }
    }
    Ok(mesh)
}

fn material_has_no_textures(m: Option<&gltf::Material>) -> bool {
    m.is_some_and(|m| m.pbr_metallic_roughness().base_color_texture().is_none() && m.normal_texture().is_none())
}

/// Triangle lists from lists, strips and fans (degenerate strip triangles dropped).
fn triangles(mode: gltf::mesh::Mode, ix: &[u32]) -> Vec<[u32; 3]> {
    use gltf::mesh::Mode;
    match mode {
        Mode::TriangleStrip => (2..ix.len())
            .map(|i| if i % 2 == 0 { [ix[i - 2], ix[i - 1], ix[i]] } else { [ix[i - 1], ix[i - 2], ix[i]] })
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect(),
        Mode::TriangleFan => (2..ix.len()).map(|i| [ix[0], ix[i - 1], ix[i]]).collect(),
        _ => ix.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    }
}

/// The base colour texture's `KHR_texture_transform`, as a function of glTF UVs.
fn texture_transform(m: &gltf::Material) -> impl Fn([f32; 2]) -> [f32; 2] {
    let t = m.pbr_metallic_roughness().base_color_texture().and_then(|t| t.texture_transform());
    let (o, r, s) = t.map_or(([0.0, 0.0], 0.0, [1.0, 1.0]), |t| (t.offset(), t.rotation(), t.scale()));
    let (sin, cos) = r.sin_cos();
    move |uv: [f32; 2]| {
        let (u, v) = (uv[0] * s[0], uv[1] * s[1]);
        [cos * u + sin * v + o[0], -sin * u + cos * v + o[1]]
    }
}

fn load_buffers(
    doc: &gltf::Document,
    blob: Option<&[u8]>,
    base: &Path,
    path: &Path,
    uris: UriPolicy,
) -> Result<Vec<Vec<u8>>> {
    let mut out = vec![];
    for b in doc.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => blob
                .ok_or_else(|| {
                    Error::asset(path, format!("buffer {} is the GLB's binary chunk, which is missing", b.index()))
                })?
                .to_vec(),
            gltf::buffer::Source::Uri(uri) => read_uri(uri, base, path, &format!("buffer {}", b.index()), uris)?,
        };
        if data.len() < b.length() {
            return Err(Error::asset(
                path,
                format!("buffer {} holds {} bytes, the file says {}", b.index(), data.len(), b.length()),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// The bytes a URI names: a base64 `data:` URI, or a file relative to the glTF.
fn read_uri(uri: &str, base: &Path, path: &Path, what: &str, uris: UriPolicy) -> Result<Vec<u8>> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, b64) = rest
            .split_once(";base64,")
            .ok_or_else(|| Error::asset(path, format!("{what}: a data URI that is not base64")))?;
        use base64::Engine;
        return base64::engine::general_purpose::STANDARD
            .decode(b64)
            .map_err(|e| Error::asset(path, format!("{what}: bad base64 in its data URI: {e}")));
    }
    let file = external(uri, base, uris).map_err(|why| Error::asset(path, format!("{what}: {why}")))?;
    std::fs::read(&file).map_err(|e| Error::asset(path, format!("{what}: cannot read {}: {e}", file.display())))
}

/// A relative (or `file:`) URI as a path beside the glTF, under `uris`; else why not.
fn external(uri: &str, base: &Path, uris: UriPolicy) -> std::result::Result<PathBuf, String> {
    let rel = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:")).unwrap_or(uri);
    if rel.contains(':') && !rel.starts_with('/') && uri == rel {
        return Err(format!("unsupported URI '{uri}' (only data: URIs and files are read)"));
    }
    let decoded = urlencoding::decode(rel).map_err(|_| format!("URI '{uri}' is not valid percent-encoded UTF-8"))?;
    let p = Path::new(decoded.as_ref());
    if uris == UriPolicy::InsideFolder {
        let allow = "(a glTF's files must lie in its folder; LoadOptions::any_uri or --allow-any-uri allows it)";
        if p.is_absolute() || p.has_root() {
            return Err(format!("URI '{uri}' is an absolute path {allow}"));
        }
        let mut depth = 0i32;
        for c in p.components() {
            match c {
                std::path::Component::ParentDir => depth -= 1,
                std::path::Component::Normal(_) => depth += 1,
                _ => {}
            }
            if depth < 0 {
                return Err(format!("URI '{uri}' leaves the glTF's folder {allow}"));
            }
        }
    }
    Ok(base.join(p))
}

fn image_ref(tex: gltf::Texture, buffers: &[Vec<u8>], base: &Path, path: &Path, uris: UriPolicy) -> Result<MapRef> {
    let img = tex.source();
    let name = format!("{}, image {}", path.display(), img.index());
    match img.source() {
        gltf::image::Source::View { view, .. } => {
            let data = &buffers[view.buffer().index()];
            let bytes = data
                .get(view.offset()..view.offset() + view.length())
                .ok_or_else(|| Error::asset(path, format!("image {}: its buffer view is out of range", img.index())))?;
            Ok(MapRef::Encoded { name, bytes: Arc::new(bytes.to_vec()) })
        }
        gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
            let bytes = read_uri(uri, base, path, &format!("image {}", img.index()), uris)?;
            Ok(MapRef::Encoded { name, bytes: Arc::new(bytes) })
        }
        gltf::image::Source::Uri { uri, .. } => external(uri, base, uris)
            .map(MapRef::File)
            .map_err(|why| Error::asset(path, format!("image {}: {why}", img.index()))),
    }
}
