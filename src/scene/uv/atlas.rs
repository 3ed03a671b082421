//! The diffusion atlas: a second UV set for the light map, made when the asset's UVs cannot
//! carry the diffusion (missing, collapsed, overlapping, outside [0, 1]; see
//! [`crate::scene::uv::check`]) or when the scene asks for it (`uv = "atlas"`).
//!
//! The atlas is made by `uvunwrap` (pure Rust: chart segmentation, LSCM + ARAP, shape
//! packing). Where the asset has UVs, its islands are handed over as `existing_uvs`: each
//! usable island is repacked whole at uniform texel density, mirrored islands flipped, so the
//! light map keeps the asset's seams; islands with flipped, degenerate or self-overlapping
//! triangles are unwrapped afresh. A mesh with no UVs is unwrapped from scratch. Charts are
//! padded by [`PADDING`] texels of a [`PAGE`]-texel page, so at a 512² light map they sit at
//! least 4 texels apart.
//!
//! The atlas changes only `Vertex::light_uv` (and splits vertices on its new seams); the
//! material's textures are still sampled through the asset's `uv`, unless the asset has no
//! usable UVs at all, when `uv` takes the atlas too. The stretch, normal cones, seams,
//! dilation, culling and the kernel-size map all follow `light_uv`.
//!
//! Atlases are cached by a hash of the mesh (positions, indices, UVs) in
//! [`crate::cache::dir`]`("atlas")`, so a scene loads fast the second time.

use std::path::Path;
use std::time::Instant;

use crate::cache::{self, Fnv};
use crate::error::{Error, Result};
use crate::scene::uv::check::check_uvs;
use crate::scene::uv::raster::UvSet;
use crate::scene::{Mesh, Vertex};

/// Side of the atlas page, texels. The light map may be any size; this only sets the padding's
/// scale.
pub const PAGE: u32 = 1024;
/// Empty texels around each chart on the [`PAGE`]-texel page (twice this between charts).
pub const PADDING: u32 = 4;
/// Bumped when the atlas's options change, so old cache entries are not reused.
const ATLAS_VERSION: u64 = 3;
/// Bumped when dermis's own flattening changes (the built-in head's charts).
const FLATTEN_VERSION: u64 = 1;
/// ARAP steps after Tutte's start, for charts dermis flattens itself.
const ARAP_STEPS: usize = 16;

/// The scene's `uv` key: which UVs the light map uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UvMode {
    /// The asset's UVs when [`crate::scene::uv::check`] finds they can carry the diffusion, else a
    /// generated atlas.
    #[default]
    Auto,
    /// Always a generated atlas.
    Atlas,
    /// Always the asset's UVs, whatever the check finds.
    Mesh,
}

impl UvMode {
    /// The names the scene file uses.
    pub const NAMES: [(&'static str, UvMode); 3] =
        [("auto", UvMode::Auto), ("atlas", UvMode::Atlas), ("mesh", UvMode::Mesh)];

    /// Its name in scene files.
    pub fn name(self) -> &'static str {
        Self::NAMES.iter().find(|(_, m)| *m == self).map(|(n, _)| *n).unwrap_or("auto")
    }
}

/// What making the atlas did.
#[derive(Clone, Debug, PartialEq)]
pub struct AtlasInfo {
    /// Charts in the atlas.
    pub charts: u32,
    /// Share of the page the charts cover.
    pub utilization: f32,
    /// Seconds it took (the cache read, when `cached`).
    pub seconds: f64,
    /// Whether it came from the cache.
    pub cached: bool,
    /// Whether the asset's islands were repacked (false: unwrapped from scratch).
    pub repacked: bool,
    /// Vertices before and after (the atlas splits vertices on its seams).
    pub vertices: (usize, usize),
}

/// The cached form: for each output vertex its input vertex and light-map UV; the indices.
struct Layout {
    charts: u32,
    utilization: f32,
    xref: Vec<u32>,
    uv: Vec<[f32; 2]>,
    indices: Vec<u32>,
}

/// `mesh` with a generated light-map atlas in `light_uv`. `texture_uvs_usable`: whether
/// the asset's `uv` can still sample its textures (then its islands are repacked; false:
/// the mesh is unwrapped from scratch, and `uv` takes the atlas too).
/// `file` names the mesh in errors.
pub fn with_atlas(mesh: &Mesh, texture_uvs_usable: bool, file: &Path) -> Result<(Mesh, AtlasInfo)> {
    with_atlas_in(mesh, texture_uvs_usable, None, file)
}

/// [`with_atlas`], with the charts given as `regions` (one id per triangle), for a caller
/// that knows the surface (the built-in head) and puts the seams where the diffusion can
/// afford them: each region becomes one chart, flattened by dermis's own
/// [`crate::scene::uv::flatten`] (cut open into a disc where it has holes), and uvunwrap
/// only packs the charts.
pub fn with_atlas_in(
    mesh: &Mesh,
    texture_uvs_usable: bool,
    regions: Option<&[u32]>,
    file: &Path,
) -> Result<(Mesh, AtlasInfo)> {
    let start = Instant::now();
    let repack = texture_uvs_usable;
    let mut key = Fnv(atlas_key(mesh, repack));
    if let Some(r) = regions {
        key.u64(FLATTEN_VERSION);
        key.bytes(bytemuck::cast_slice(r));
    }
    let key = key.0;
    let path = cache::dir("atlas").join(format!("{key:016x}.atlas"));
    let cached = cache::read_entry(&path).and_then(|b| decode(&b, mesh.vertices.len() as u32));
    let (layout, from_cache) = match cached {
        Some(l) => (l, true),
        None => {
            let l = generate(mesh, repack, regions, file)?;
            // The cache is an optimisation: failing to write it is not an error.
            let _ = cache::write_entry(&path, &encode(&l));
            (l, false)
        }
    };
    let mut out = Mesh {
        vertices: Vec::with_capacity(layout.xref.len()),
        indices: layout.indices.clone(),
        material_paths: mesh.material_paths.clone(),
        uv_missing: mesh.uv_missing,
    };
    for (&x, &uv) in layout.xref.iter().zip(&layout.uv) {
        let mut v: Vertex = mesh.vertices[x as usize];
        v.light_uv = uv;
        if !texture_uvs_usable {
            v.uv = uv;
        }
        out.vertices.push(v);
    }
    // Tangents follow `uv` (unchanged where the textures keep it), so those of the asset
    // are kept; the stretch and the normal cones follow the new `light_uv`.
    if texture_uvs_usable {
        out.compute_uv_stretch();
        out.compute_normal_cones();
    } else {
        out.compute_tangents();
    }
    let info = AtlasInfo {
        charts: layout.charts,
        utilization: layout.utilization,
        seconds: start.elapsed().as_secs_f64(),
        cached: from_cache,
        repacked: repack,
        vertices: (mesh.vertices.len(), out.vertices.len()),
    };
    Ok((out, info))
}

/// The mesh with the UVs its light map will use: the asset's, or a generated atlas when
/// `mode` asks for one or (`auto`) when [`check_uvs`] finds the asset's cannot carry the
/// diffusion. Returns what was decided and why, for the user. Scene files run it at load;
/// an engine that builds its [`crate::Scene`] in code calls it on its mesh.
pub fn diffusion_uvs(mesh: Mesh, mode: UvMode, file: &Path) -> Result<(Mesh, Option<String>)> {
    let report = check_uvs(&mesh, UvSet::Texture);
    let why = match mode {
        UvMode::Mesh if report.missing => {
            return Err(Error::asset(
                file,
                "uv = \"mesh\", but the mesh has no UVs (\"auto\" or \"atlas\" generate them)",
            ))
        }
        UvMode::Mesh => {
            return Ok((
                mesh,
                report.atlas_reason().map(|r| format!("uv = \"mesh\" keeps UVs that cannot carry the diffusion: {r}")),
            ))
        }
        UvMode::Atlas => "the scene asks for one (uv = \"atlas\")".to_string(),
        UvMode::Auto => match report.atlas_reason() {
            Some(r) => r,
            None => return Ok((mesh, None)),
        },
    };
    // Textures keep the asset's UVs unless it has none worth sampling through.
    let texture_uvs_usable = !report.missing && report.collapsed < 0.5;
    let (out, info) = with_atlas(&mesh, texture_uvs_usable, file)?;
    let note = format!(
        "generated a diffusion atlas because {why}: {} charts ({}), {:.0} % of the page, {} -> {} vertices, {:.2} s{}; \
         the light map uses it, {}",
        info.charts,
        if info.repacked { "the asset's islands repacked, mirrored ones flipped" } else { "unwrapped from scratch" },
        100.0 * info.utilization,
        info.vertices.0,
        info.vertices.1,
        info.seconds,
        if info.cached { " (cached)" } else { "" },
        if texture_uvs_usable { "the textures keep the asset's UVs" } else { "and so do the textures" },
    );
    Ok((out, Some(note)))
}

fn atlas_key(mesh: &Mesh, repack: bool) -> u64 {
    let mut h = Fnv::default();
    h.u64(ATLAS_VERSION);
    h.u64(repack as u64);
    h.u64(mesh.vertices.len() as u64);
    for v in &mesh.vertices {
        h.bytes(bytemuck::cast_slice(&v.pos));
        if repack {
            h.bytes(bytemuck::cast_slice(&v.uv));
        }
    }
    h.bytes(bytemuck::cast_slice(&mesh.indices));
    h.0
}

fn generate(mesh: &Mesh, repack: bool, regions: Option<&[u32]>, file: &Path) -> Result<Layout> {
    if let Some(regions) = regions {
        return generate_flattened(mesh, regions, file);
    }
    let positions: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| v.pos).collect();
    // uvunwrap's v grows with the image row (row 0 on top); dermis's UVs are OBJ's, v up.
    let existing: Vec<[f32; 2]> = mesh.vertices.iter().map(|v| [v.uv[0], 1.0 - v.uv[1]]).collect();
    // Triangles with collapsed UVs inside an otherwise good island (the scan has slivers of
    // 1e-7 UV area in its face) would make uvunwrap throw the whole island away and cut it
    // into charts, with seams across the face: they get no UV area of their own instead
    // (uvunwrap puts their corners on a neighbour's UV).
    let ignored = crate::scene::uv::check::collapsed_triangles(mesh, crate::scene::uv::raster::UvSet::Texture);
    let mut input = uvunwrap::MeshInput::new(&positions, &mesh.indices);
    if repack {
        input.existing_uvs = Some(&existing);
        input.ignored_faces = Some(&ignored);
    }
    pack(input, file, |x| x)
}

/// The charts flattened by [`crate::scene::uv::flatten`], packed by uvunwrap as existing
/// islands (each scaled to its surface area, so the texel density is one over the atlas).
fn generate_flattened(mesh: &Mesh, regions: &[u32], file: &Path) -> Result<Layout> {
    let positions: Vec<glam::Vec3> = mesh.vertices.iter().map(|v| glam::Vec3::from(v.pos)).collect();
    let charts = crate::scene::uv::flatten::flatten_regions(&positions, &mesh.indices, regions, ARAP_STEPS)
        .map_err(|e| Error::asset(file, format!("the diffusion atlas: {e}")))?;
    let split: Vec<[f32; 3]> = charts.xref.iter().map(|&x| mesh.vertices[x as usize].pos).collect();
    // uvunwrap's v grows downward: handed over mirrored, so that the charts come back facing
    // as they were flattened (counter-clockwise, as the triangles are in 3-D).
    let existing: Vec<[f32; 2]> = charts.uv.iter().map(|p| [p[0], -p[1]]).collect();
    let mut input = uvunwrap::MeshInput::new(&split, &charts.indices);
    input.existing_uvs = Some(&existing);
    let layout = pack(input, file, |x| charts.xref[x as usize])?;
    if layout.charts != charts.charts {
        log::warn!(
            "{}: uvunwrap packed {} charts of the {} flattened (it unwraps an island afresh where it finds it folded or overlapping)",
            file.display(),
            layout.charts,
            charts.charts
        );
    }
    Ok(layout)
}

/// uvunwrap's atlas of `input`, on one page; `xref` maps its vertices to the mesh's.
fn pack(input: uvunwrap::MeshInput<'_>, file: &Path, xref: impl Fn(u32) -> u32) -> Result<Layout> {
    let options = uvunwrap::Options {
        density: uvunwrap::Density::Auto { page_size: PAGE },
        padding: PADDING,
        ..uvunwrap::Options::default()
    };
    let atlas = uvunwrap::generate(&[input], &options)
        .map_err(|e| Error::asset(file, format!("the diffusion atlas: uvunwrap could not unwrap the mesh: {e}")))?;
    let m = atlas
        .meshes
        .into_iter()
        .next()
        .ok_or_else(|| Error::asset(file, "the diffusion atlas: uvunwrap returned no mesh"))?;
    if atlas.page_count > 1 {
        return Err(Error::asset(
            file,
            format!("the diffusion atlas needs {} pages; dermis's light map is one", atlas.page_count),
        ));
    }
    // The page may be cropped below PAGE rows: rescale v so that texels stay square in
    // dermis's square light map.
    let (w, h) = (atlas.width.max(1) as f32, atlas.height.max(1) as f32);
    let uv = m.vertices.iter().map(|v| [v.uv[0], 1.0 - v.uv[1] * h / w]).collect();
    Ok(Layout {
        charts: atlas.chart_count,
        utilization: atlas.utilization,
        xref: m.vertices.iter().map(|v| xref(v.xref)).collect(),
        uv,
        indices: m.indices,
    })
}

const MAGIC: &[u8; 8] = b"DRMATLS1";

fn encode(l: &Layout) -> Vec<u8> {
    let mut b = Vec::with_capacity(24 + l.xref.len() * 12 + l.indices.len() * 4);
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&l.charts.to_le_bytes());
    b.extend_from_slice(&l.utilization.to_le_bytes());
    b.extend_from_slice(&(l.xref.len() as u32).to_le_bytes());
    b.extend_from_slice(&(l.indices.len() as u32).to_le_bytes());
    b.extend_from_slice(bytemuck::cast_slice(&l.xref));
    b.extend_from_slice(bytemuck::cast_slice(&l.uv));
    b.extend_from_slice(bytemuck::cast_slice(&l.indices));
    b
}

/// A cache entry, checked against the mesh it is for (`inputs` vertices): `None` when it is
/// damaged or does not fit.
fn decode(b: &[u8], inputs: u32) -> Option<Layout> {
    let rest = b.strip_prefix(MAGIC)?;
    let word = |i: usize| -> Option<[u8; 4]> { rest.get(i * 4..i * 4 + 4)?.try_into().ok() };
    let charts = u32::from_le_bytes(word(0)?);
    let utilization = f32::from_le_bytes(word(1)?);
    let nv = u32::from_le_bytes(word(2)?) as usize;
    let ni = u32::from_le_bytes(word(3)?) as usize;
    let body = rest.get(16..)?;
    if body.len() != nv * 12 + ni * 4 || ni % 3 != 0 {
        return None;
    }
    let xref: Vec<u32> = bytemuck::pod_collect_to_vec(&body[..nv * 4]);
    let uv: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&body[nv * 4..nv * 12]);
    let indices: Vec<u32> = bytemuck::pod_collect_to_vec(&body[nv * 12..]);
    let sound = xref.iter().all(|&x| x < inputs)
        && indices.iter().all(|&i| (i as usize) < nv)
        && uv.iter().flatten().all(|c| c.is_finite());
    sound.then_some(Layout { charts, utilization, xref, uv, indices })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cache_entries_round_trip_and_damaged_ones_are_refused() {
        let l = Layout {
            charts: 3,
            utilization: 0.5,
            xref: vec![0, 1, 2, 1],
            uv: vec![[0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, 0.8]],
            indices: vec![0, 1, 2, 1, 3, 2],
        };
        let b = encode(&l);
        let r = decode(&b, 3).expect("round trip");
        assert_eq!((r.charts, r.xref, r.uv, r.indices), (3, l.xref.clone(), l.uv.clone(), l.indices.clone()));
        assert!(decode(&b[..b.len() - 1], 3).is_none(), "truncated");
        assert!(decode(&b, 2).is_none(), "for a mesh with fewer vertices");
    }
}
