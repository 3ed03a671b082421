//! Triangle meshes: OBJ loading through tobj (glTF in [`crate::scene::import::gltf`]), tangent frames, bounds.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use crate::error::{Error, Result};

/// One vertex as the GPU sees it (64 bytes): position, normal, uv, tangent (xyz, w =
/// handedness), UV stretch, normal cone, and the light map's UV.
///
/// Two UV sets: `uv` samples the material's textures; `light_uv` places the vertex in the
/// light map (texture-space lighting, the blur, the kernel-size map). They are equal unless
/// dermis generated a diffusion atlas because the asset's UVs cannot carry the diffusion
/// (see [`crate::scene::uv::atlas`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Object-space position, in mesh units.
    pub pos: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Texture coordinates, OBJ convention (v = 0 at the bottom of the image).
    pub uv: [f32; 2],
    /// Unit tangent along +u; w = +1 or -1 so that B = w * cross(N, T) points along +v.
    pub tangent: [f32; 4],
    /// Mesh units per UV unit around this vertex (see [`Mesh::compute_uv_stretch`]).
    pub stretch: f32,
    /// Normal cones for the early-Z back-face test (see [`Mesh::normal_cones`]), grown by
    /// the lighting's culling reach and by the blur's (the renderer fills them on upload).
    pub cone: [f32; 2],
    /// Position in the light map, same convention as `uv`.
    pub light_uv: [f32; 2],
}

impl Vertex {
    /// A vertex with derived attributes (tangent, stretch) still to compute.
    pub fn new(pos: [f32; 3], normal: [f32; 3], uv: [f32; 2]) -> Vertex {
        Vertex { pos, normal, uv, tangent: [1.0, 0.0, 0.0, 1.0], stretch: 0.0, cone: [0.0; 2], light_uv: uv }
    }
}

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// Vertices.
    pub vertices: Vec<Vertex>,
    /// Triangle list, counter-clockwise front faces.
    pub indices: Vec<u32>,
    /// Texture paths the OBJ's material names, resolved against the OBJ's folder.
    pub material_paths: MaterialPaths,
    /// The file had no UVs: every `uv` is zero until a diffusion atlas gives the mesh some.
    pub uv_missing: bool,
}

/// Textures the mesh file names (an OBJ's MTL, a glTF's material).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialPaths {
    /// `map_Kd`; glTF `baseColorTexture`.
    pub albedo: Option<MapRef>,
    /// `map_Bump` (tangent-space normal map); glTF `normalTexture`.
    pub normal: Option<MapRef>,
    /// `map_Ks`.
    pub specular: Option<MapRef>,
}

/// A texture a mesh file names.
#[derive(Clone, PartialEq)]
pub enum MapRef {
    /// An image file, resolved against the mesh file's folder.
    File(PathBuf),
    /// An encoded image (PNG, JPEG) carried inside the mesh file: a GLB's buffer view or a
    /// data URI. `name` says where it came from in messages.
    Encoded {
        /// Where it came from, for messages (`head.glb, image 0`).
        name: String,
        /// The encoded bytes.
        bytes: std::sync::Arc<Vec<u8>>,
    },
}

impl std::fmt::Debug for MapRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MapRef::File(p) => write!(f, "File({})", p.display()),
            MapRef::Encoded { name, bytes } => write!(f, "Encoded({name}, {} bytes)", bytes.len()),
        }
    }
}

impl MapRef {
    /// Where the texture is, as messages name it.
    pub fn name(&self) -> String {
        match self {
            MapRef::File(p) => p.display().to_string(),
            MapRef::Encoded { name, .. } => name.clone(),
        }
    }
}

/// Largest mesh file dermis reads (bytes). Larger claims fail before any parsing.
pub const MAX_OBJ_BYTES: u64 = 512 << 20;

/// Reads a mesh file whole, refusing empty files and files over [`MAX_OBJ_BYTES`] before
/// reading them.
pub(in crate::scene) fn read_limited(path: &Path) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::asset(path, e))?;
    if meta.len() == 0 {
        return Err(Error::asset(path, "empty file"));
    }
    if meta.len() > MAX_OBJ_BYTES {
        return Err(Error::asset(path, format!("{} bytes is over dermis's {} byte limit", meta.len(), MAX_OBJ_BYTES)));
    }
    std::fs::read(path).map_err(|e| Error::asset(path, e))
}

/// A path as a file names it, with Windows separators made portable (MTL files written on
/// Windows say `textures\skin.png`).
fn portable_path(s: &str) -> PathBuf {
    PathBuf::from(s.trim().replace('\\', "/"))
}

impl Mesh {
    /// Loads a mesh file by its extension: `.gltf` and `.glb` through [`Mesh::load_gltf`],
    /// anything else as OBJ.
    pub fn load(path: &Path) -> Result<Mesh> {
        Mesh::load_with(path, crate::scene::import::gltf::UriPolicy::default())
    }

    /// [`Mesh::load`], with the [`UriPolicy`](crate::scene::import::gltf::UriPolicy) a glTF's
    /// URIs are read under.
    pub fn load_with(path: &Path, uris: crate::scene::import::gltf::UriPolicy) -> Result<Mesh> {
        match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
            Some("gltf") | Some("glb") => Mesh::load_gltf_with(path, uris),
            _ => Mesh::load_obj(path),
        }
    }

    /// Loads an OBJ, triangulated, single index. Normals are computed where the file has
    /// none; a file without UVs loads with [`Mesh::uv_missing`] set (the scene then gives it
    /// a generated atlas). Accepted as common tools accept them: bytes that are not UTF-8
    /// (in comments and names), backslashes in the MTL's paths, `vt` lines with a third
    /// coordinate, and negative (relative) indices.
    pub fn load_obj(path: &Path) -> Result<Mesh> {
        let bytes = read_limited(path)?;
        let text = String::from_utf8_lossy(&bytes);
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::parse_obj(&text, path, Some(&dir))
    }

    /// Parses OBJ text. `dir` resolves `mtllib` (none: materials ignored).
    pub fn parse_obj(text: &str, path: &Path, dir: Option<&Path>) -> Result<Mesh> {
        let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
        let mut reader = std::io::BufReader::new(text.as_bytes());
        let (models, materials) = tobj::load_obj_buf(&mut reader, &opts, |mtl| match dir {
            Some(d) => {
                let p = d.join(portable_path(&mtl.to_string_lossy()));
                let bytes = std::fs::read(p).map_err(|_| tobj::LoadError::OpenFileFailed)?;
                tobj::load_mtl_buf(&mut std::io::BufReader::new(String::from_utf8_lossy(&bytes).as_bytes()))
            }
            None => Err(tobj::LoadError::OpenFileFailed),
        })
        .map_err(|e| Error::asset(path, format!("OBJ parse error: {e}")))?;
        if models.is_empty() {
            return Err(Error::asset(path, "no geometry"));
        }
        let mut mesh = Mesh::default();
        let mut with_uvs = 0;
        let mut without_uvs = 0;
        for m in &models {
            let g = &m.mesh;
            let n = g.positions.len() / 3;
            if n == 0 || g.indices.is_empty() {
                continue;
            }
            let has_uvs = g.texcoords.len() / 2 == n;
            if has_uvs {
                with_uvs += 1;
            } else {
                without_uvs += 1;
            }
            let has_normals = g.normals.len() / 3 == n;
            let base = mesh.vertices.len() as u32;
            for i in 0..n {
                let p = [g.positions[3 * i], g.positions[3 * i + 1], g.positions[3 * i + 2]];
                let uv = if has_uvs { [g.texcoords[2 * i], g.texcoords[2 * i + 1]] } else { [0.0; 2] };
                let nrm =
                    if has_normals { [g.normals[3 * i], g.normals[3 * i + 1], g.normals[3 * i + 2]] } else { [0.0; 3] };
                if p.iter().chain(uv.iter()).chain(nrm.iter()).any(|v| !v.is_finite()) {
                    return Err(Error::asset(
                        path,
                        format!("model '{}' vertex {i} has a NaN or infinite coordinate", m.name),
                    ));
                }
                mesh.vertices.push(Vertex::new(p, nrm, uv));
            }
            for &ix in &g.indices {
                if ix as usize >= n {
                    return Err(Error::asset(path, format!("model '{}' index {ix} is out of range (0..{n})", m.name)));
                }
                mesh.indices.push(base + ix);
            }
            if !has_normals {
                mesh.compute_normals_range(base as usize);
            }
        }
        if mesh.indices.is_empty() {
            return Err(Error::asset(path, "no triangles"));
        }
        if with_uvs > 0 && without_uvs > 0 {
            return Err(Error::asset(
                path,
                format!("{without_uvs} of its {} models have no UVs (vt) and the others do", with_uvs + without_uvs),
            ));
        }
        mesh.uv_missing = with_uvs == 0;
        if let (Ok(mats), Some(d)) = (materials, dir) {
            if let Some(mat) = mats.first() {
                let res = |p: &Option<String>| p.as_ref().map(|s| MapRef::File(d.join(portable_path(s))));
                mesh.material_paths = MaterialPaths {
                    albedo: res(&mat.diffuse_texture),
                    normal: res(&mat.normal_texture),
                    specular: res(&mat.specular_texture),
                };
            }
        }
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// Writes the mesh as OBJ text: `v`, `vt` (the texture UVs; none when
    /// [`Mesh::uv_missing`]), `vn` and `f` with one index for all three, floats in their
    /// shortest exact form, so that reading it back gives the same mesh. `mtllib` names an
    /// MTL file to reference, if any.
    pub fn write_obj(&self, w: &mut impl std::io::Write, mtllib: Option<&str>) -> std::io::Result<()> {
        writeln!(w, "# written by dermis {}", env!("CARGO_PKG_VERSION"))?;
        if let Some(m) = mtllib {
            writeln!(w, "mtllib {m}\nusemtl skin")?;
        }
        for v in &self.vertices {
            writeln!(w, "v {} {} {}", v.pos[0], v.pos[1], v.pos[2])?;
        }
        if !self.uv_missing {
            for v in &self.vertices {
                writeln!(w, "vt {} {}", v.uv[0], v.uv[1])?;
            }
        }
        for v in &self.vertices {
            writeln!(w, "vn {} {} {}", v.normal[0], v.normal[1], v.normal[2])?;
        }
        for t in self.indices.chunks_exact(3) {
            let [a, b, c] = [t[0] + 1, t[1] + 1, t[2] + 1];
            if self.uv_missing {
                writeln!(w, "f {a}//{a} {b}//{b} {c}//{c}")?;
            } else {
                writeln!(w, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}")?;
            }
        }
        Ok(())
    }

    /// Area-weighted vertex normals for every vertex (for meshes that come without normals).
    pub fn compute_normals(&mut self) {
        self.compute_normals_range(0);
    }

    /// Area-weighted vertex normals for vertices from `first` on.
    pub(in crate::scene) fn compute_normals_range(&mut self, first: usize) {
        let mut acc = vec![Vec3::ZERO; self.vertices.len()];
        for t in self.indices.chunks_exact(3) {
            let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
            if a < first || b < first || c < first {
                continue;
            }
            let pa = Vec3::from(self.vertices[a].pos);
            let n = (Vec3::from(self.vertices[b].pos) - pa).cross(Vec3::from(self.vertices[c].pos) - pa);
            for i in [a, b, c] {
                acc[i] += n;
            }
        }
        for (v, n) in self.vertices.iter_mut().zip(acc).skip(first) {
            v.normal = n.try_normalize().unwrap_or(Vec3::Z).into();
        }
    }

    /// Per-vertex tangent frames (Lengyel): T along +u, handedness w so that
    /// w * cross(N, T) points along +v. Robust to degenerate and mirrored UVs: triangles
    /// with (near) zero UV area contribute nothing, and a vertex left without a tangent
    /// gets any unit vector perpendicular to its normal. Zero normals are replaced by +Z.
    pub fn compute_tangents(&mut self) {
        let n = self.vertices.len();
        let mut tan = vec![Vec3::ZERO; n];
        let mut bit = vec![Vec3::ZERO; n];
        for t in self.indices.chunks_exact(3) {
            let [a, b, c] = [t[0] as usize, t[1] as usize, t[2] as usize];
            let (p0, p1, p2) =
                (Vec3::from(self.vertices[a].pos), Vec3::from(self.vertices[b].pos), Vec3::from(self.vertices[c].pos));
            let (w0, w1, w2) =
                (Vec2::from(self.vertices[a].uv), Vec2::from(self.vertices[b].uv), Vec2::from(self.vertices[c].uv));
            let (e1, e2) = (p1 - p0, p2 - p0);
            let (d1, d2) = (w1 - w0, w2 - w0);
            let det = d1.x * d2.y - d2.x * d1.y;
            // Guard: collapsed UV triangles (eye sockets) have no defined tangent.
            if det.abs() < 1e-12 || !det.is_finite() {
                continue;
            }
            let r = 1.0 / det;
            let sdir = (e1 * d2.y - e2 * d1.y) * r;
            let tdir = (e2 * d1.x - e1 * d2.x) * r;
            if !sdir.is_finite() || !tdir.is_finite() {
                continue;
            }
            // Weight by the 3-D area (|sdir x tdir| scales with it) through the raw sums.
            for i in [a, b, c] {
                tan[i] += sdir * det.abs();
                bit[i] += tdir * det.abs();
            }
        }
        for (i, v) in self.vertices.iter_mut().enumerate() {
            let nrm = Vec3::from(v.normal).try_normalize().unwrap_or(Vec3::Z);
            v.normal = nrm.into();
            let t = tan[i] - nrm * nrm.dot(tan[i]);
            let t = t.try_normalize().unwrap_or_else(|| nrm.any_orthonormal_vector());
            let w = if nrm.cross(t).dot(bit[i]) < 0.0 { -1.0 } else { 1.0 };
            v.tangent = [t.x, t.y, t.z, w];
        }
        self.compute_uv_stretch();
        self.compute_normal_cones();
    }

    /// Midpoint subdivision: every triangle becomes four, the new vertices at the edges'
    /// midpoints with the mean of their ends' attributes (normal renormalized), so the surface,
    /// its UV layout and its seams stay where they were. Tangents, stretch and cones are
    /// recomputed. For scaling studies (4× the triangles per call).
    pub fn subdivided(&self) -> Mesh {
        let mut vertices = self.vertices.clone();
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, vertices: &mut Vec<Vertex>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (va, vb) = (vertices[a as usize], vertices[b as usize]);
                let avg = |x: &[f32], y: &[f32], i: usize| 0.5 * (x[i] + y[i]);
                let n = (Vec3::from(va.normal) + Vec3::from(vb.normal)).try_normalize().unwrap_or(Vec3::Z);
                let mut v = Vertex::new(
                    [avg(&va.pos, &vb.pos, 0), avg(&va.pos, &vb.pos, 1), avg(&va.pos, &vb.pos, 2)],
                    n.into(),
                    [avg(&va.uv, &vb.uv, 0), avg(&va.uv, &vb.uv, 1)],
                );
                v.light_uv = [avg(&va.light_uv, &vb.light_uv, 0), avg(&va.light_uv, &vb.light_uv, 1)];
                vertices.push(v);
                (vertices.len() - 1) as u32
            })
        };
        let mut indices = Vec::with_capacity(self.indices.len() * 4);
        for t in self.indices.chunks_exact(3) {
            let (a, b, c) = (t[0], t[1], t[2]);
            let (ab, bc, ca) =
                (midpoint(a, b, &mut vertices), midpoint(b, c, &mut vertices), midpoint(c, a, &mut vertices));
            indices.extend_from_slice(&[a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca]);
        }
        let mut m =
            Mesh { vertices, indices, material_paths: self.material_paths.clone(), uv_missing: self.uv_missing };
        m.compute_tangents();
        m
    }

    /// Per-vertex normal cones at radius 0 (see [`Mesh::normal_cones`]).
    pub fn compute_normal_cones(&mut self) {
        let cones = self.normal_cones(0.0);
        for (v, c) in self.vertices.iter_mut().zip(cones) {
            v.cone = [c; 2];
        }
    }

    /// Per-vertex normal cones for the early-Z back-face test, grown by `radius` (mesh
    /// units, the blur's reach).
    ///
    /// For a vertex v: cone(v) = max over vertices u within `radius` of v (v included) of
    /// |n_u − n_v| + face(u), where face(u) = max |n_f − n_u| over the faces f around u.
    /// Since n_f·V <= n_v·V + cone(v) for every face f within reach (unit vectors), a texel
    /// whose interpolated n_v·V + cone is negative lies where every face that the blur
    /// could gather from faces away, however smooth the vertex normals are (creases and
    /// eyelids) and however thin the part is (ears). Positions are matched across UV
    /// seams; zero-area faces are skipped. View-independent: computed once per mesh.
    ///
    /// Where the reach spans the whole mesh, every vertex gets 2 + the largest face(u), a
    /// bound on the cone above: a cone of 2 already keeps every texel (n·V + 2 ≥ 1, the most
    /// the test's score counts), so the culled image is the same, and the search over every
    /// pair of vertices is skipped (it took 4 minutes for the built-in head's 47 k vertices
    /// with a kernel of 10⁶ mm).
    pub fn normal_cones(&self, radius: f32) -> Vec<f32> {
        use std::collections::HashMap;
        let key = |p: [f32; 3]| p.map(|c| c.to_bits());
        let mut faces: HashMap<[u32; 3], f32> = HashMap::new();
        for t in self.indices.chunks_exact(3) {
            let p: Vec<Vec3> = t.iter().map(|&i| Vec3::from(self.vertices[i as usize].pos)).collect();
            let Some(nf) = (p[1] - p[0]).cross(p[2] - p[0]).try_normalize() else { continue };
            for &i in t {
                let v = &self.vertices[i as usize];
                let d = (nf - Vec3::from(v.normal)).length();
                let e = faces.entry(key(v.pos)).or_insert(0.0);
                *e = e.max(d);
            }
        }
        let face: Vec<f32> = self.vertices.iter().map(|v| faces.get(&key(v.pos)).copied().unwrap_or(0.0)).collect();
        let r = radius.max(0.0);
        if r <= 0.0 {
            return face;
        }
        // A point inside a triangle can be within `radius` of a visible point while all three
        // corners are farther: each vertex reaches `radius` + its longest incident edge.
        let mut edge = vec![0.0f32; self.vertices.len()];
        for t in self.indices.chunks_exact(3) {
            for k in 0..3 {
                let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
                let l = (Vec3::from(self.vertices[a].pos) - Vec3::from(self.vertices[b].pos)).length();
                edge[a] = edge[a].max(l);
                edge[b] = edge[b].max(l);
            }
        }
        let reach_max = r + edge.iter().copied().fold(0.0, f32::max);
        let (lo, hi) = self.bounds();
        if r >= (hi - lo).length() {
            let all = 2.0 + face.iter().copied().fold(0.0, f32::max);
            return vec![all; self.vertices.len()];
        }
        // Uniform grid: neighbours within reach lie in the 27 cells around.
        let cell = |p: Vec3| (p / reach_max).floor().as_ivec3();
        let mut grid: HashMap<glam::IVec3, Vec<u32>> = HashMap::new();
        for (i, v) in self.vertices.iter().enumerate() {
            grid.entry(cell(Vec3::from(v.pos))).or_default().push(i as u32);
        }
        self.vertices
            .iter()
            .enumerate()
            .map(|(vi, v)| {
                let (p, n) = (Vec3::from(v.pos), Vec3::from(v.normal));
                let reach = r + edge[vi];
                let c = cell(p);
                let mut cone = face[vi];
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let Some(list) = grid.get(&(c + glam::IVec3::new(dx, dy, dz))) else { continue };
                            for &ui in list {
                                let u = &self.vertices[ui as usize];
                                if (Vec3::from(u.pos) - p).length_squared() <= reach * reach {
                                    cone = cone.max((Vec3::from(u.normal) - n).length() + face[ui as usize]);
                                }
                            }
                        }
                    }
                }
                cone
            })
            .collect()
    }

    /// Per-vertex UV stretch of the light map's UVs (`light_uv`): mesh units per UV unit, sqrt(3-D area / UV area) of the
    /// adjacent triangles, weighted by 3-D area. The blur converts its radius from mm to
    /// texels with it. Triangles with collapsed UVs are skipped (their ratio is unbounded);
    /// a vertex with no other triangle gets 0, which the blur treats as "no stretch known".
    /// Computed on the CPU and interpolated, because shader derivatives make it constant
    /// per triangle (visible as a patchwork in the blur).
    pub fn compute_uv_stretch(&mut self) {
        let mut acc = vec![(0.0f64, 0.0f64); self.vertices.len()];
        for t in self.indices.chunks_exact(3) {
            let v: Vec<&Vertex> = t.iter().map(|&i| &self.vertices[i as usize]).collect();
            let (p0, p1, p2) = (Vec3::from(v[0].pos), Vec3::from(v[1].pos), Vec3::from(v[2].pos));
            let (u0, u1, u2) = (Vec2::from(v[0].light_uv), Vec2::from(v[1].light_uv), Vec2::from(v[2].light_uv));
            let a3 = (p1 - p0).cross(p2 - p0).length() as f64 * 0.5;
            let e1 = u1 - u0;
            let e2 = u2 - u0;
            let auv = (e1.x * e2.y - e1.y * e2.x).abs() as f64 * 0.5;
            if auv < 1e-12 || !a3.is_finite() || a3 <= 0.0 {
                continue;
            }
            let ratio = (a3 / auv).sqrt();
            for &i in t {
                acc[i as usize].0 += ratio * a3;
                acc[i as usize].1 += a3;
            }
        }
        for (v, (s, w)) in self.vertices.iter_mut().zip(acc) {
            v.stretch = if w > 0.0 { (s / w) as f32 } else { 0.0 };
        }
    }

    /// Centre and radius of a bounding sphere (box centre, max distance).
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        let (lo, hi) = self.bounds();
        let c = (lo + hi) * 0.5;
        let r = self.vertices.iter().map(|v| (Vec3::from(v.pos) - c).length()).fold(0.0f32, f32::max);
        (c, r)
    }

    /// Axis-aligned bounds.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.vertices.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), v| {
            (lo.min(Vec3::from(v.pos)), hi.max(Vec3::from(v.pos)))
        })
    }

    /// Scales positions about the origin.
    pub fn scale(&mut self, s: f32) {
        for v in &mut self.vertices {
            v.pos = (Vec3::from(v.pos) * s).into();
        }
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }
}
