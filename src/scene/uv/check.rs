//! Can a mesh's UVs carry the diffusion? The light map is the mesh rasterized at its UVs, and
//! the blur spreads light between texels: two surface points on one texel light each other,
//! and a surface with no UV area gets no texel at all. [`check_uvs`] measures, per UV set:
//!
//! - **collapsed**: the share of the surface area on triangles with (near) zero UV area;
//! - **overlap**: the share of the used UV area covered more than once (mirrored halves
//!   drawn onto one island, stacked islands);
//! - **flipped**: triangles whose UV winding is reversed (mirrored islands: harmless alone,
//!   but the usual cause of overlap);
//! - **outside**: the share of the surface area whose UVs leave [0, 1] (the light map clamps
//!   there, so those points share its border texels).
//!
//! [`UvReport::atlas_reason`] says whether dermis should generate a diffusion atlas, by the
//! thresholds below.

use std::fmt;

use glam::{DVec2, DVec3};

use crate::scene::uv::raster::UvSet;
use crate::scene::Mesh;

/// Most collapsed surface area (share of the total) that the asset's UVs may have and still
/// carry the diffusion. The scan's eye-socket backs (hidden behind its eyelids) are 0.2 %.
pub const MAX_COLLAPSED: f64 = 0.01;
/// Most overlapping UV area (share of the used UV area) the asset's UVs may have.
pub const MAX_OVERLAP: f64 = 0.005;
/// Most surface area (share) whose UVs may leave [0, 1].
pub const MAX_OUTSIDE: f64 = 0.001;
/// Side of the grid the overlap is counted on.
pub const OVERLAP_GRID: u32 = 1024;

/// A triangle's UV area counts as zero below this fraction of its fair share (its 3-D area
/// times the mesh's UV area per 3-D area).
const COLLAPSED_RATIO: f64 = 1e-3;

/// What [`check_uvs`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct UvReport {
    /// Which set was checked.
    pub set: UvSet,
    /// Triangles.
    pub triangles: usize,
    /// The mesh has no UVs at all (the loader found none).
    pub missing: bool,
    /// Share of the surface area on triangles with zero UV area.
    pub collapsed: f64,
    /// Triangles with zero UV area.
    pub collapsed_triangles: usize,
    /// Share of the used UV area covered by more than one triangle.
    pub overlap: f64,
    /// Triangles with reversed UV winding.
    pub flipped_triangles: usize,
    /// Share of the surface area on triangles with reversed UV winding.
    pub flipped: f64,
    /// Share of the surface area whose UVs leave [0, 1].
    pub outside: f64,
    /// Share of the unit square the UVs cover.
    pub used: f64,
}

impl UvReport {
    /// Why these UVs cannot carry the diffusion, or `None` when they can.
    pub fn atlas_reason(&self) -> Option<String> {
        let pct = |v: f64| format!("{:.2} %", 100.0 * v);
        if self.missing {
            return Some("the mesh has no UVs".into());
        }
        let mut why = vec![];
        if self.collapsed > MAX_COLLAPSED {
            why.push(format!(
                "{} of the surface has collapsed UVs (limit {})",
                pct(self.collapsed),
                pct(MAX_COLLAPSED)
            ));
        }
        if self.overlap > MAX_OVERLAP {
            why.push(format!(
                "{} of the UV area is used more than once (limit {})",
                pct(self.overlap),
                pct(MAX_OVERLAP)
            ));
        }
        if self.outside > MAX_OUTSIDE {
            why.push(format!(
                "{} of the surface has UVs outside [0, 1] (limit {})",
                pct(self.outside),
                pct(MAX_OUTSIDE)
            ));
        }
        (!why.is_empty()).then(|| why.join("; "))
    }
}

impl fmt::Display for UvReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let set = match self.set {
            UvSet::Texture => "texture UVs",
            UvSet::Light => "light-map UVs",
        };
        if self.missing {
            return writeln!(f, "{set}: none ({} triangles)", self.triangles);
        }
        let pct = |v: f64| format!("{:7.3} %", 100.0 * v);
        writeln!(f, "{set} ({} triangles):", self.triangles)?;
        writeln!(
            f,
            "  collapsed  {} of the surface ({} triangles; limit {})",
            pct(self.collapsed),
            self.collapsed_triangles,
            pct(MAX_COLLAPSED)
        )?;
        writeln!(f, "  overlap    {} of the used UV area (limit {})", pct(self.overlap), pct(MAX_OVERLAP))?;
        writeln!(f, "  flipped    {} of the surface ({} triangles)", pct(self.flipped), self.flipped_triangles)?;
        writeln!(f, "  outside    {} of the surface outside [0, 1] (limit {})", pct(self.outside), pct(MAX_OUTSIDE))?;
        writeln!(f, "  used       {} of the unit square", pct(self.used))?;
        match self.atlas_reason() {
            Some(r) => writeln!(f, "  verdict    cannot carry the diffusion: {r}"),
            None => writeln!(f, "  verdict    can carry the diffusion"),
        }
    }
}

/// Which triangles have collapsed UVs in `set`: UV area below a thousandth of their fair
/// share (their 3-D area times the mesh's UV area per 3-D area).
pub fn collapsed_triangles(mesh: &Mesh, set: UvSet) -> Vec<bool> {
    let (area3, signed_uv) = triangle_areas(mesh, set);
    let per_area = signed_uv.iter().map(|a| a.abs()).sum::<f64>() / area3.iter().sum::<f64>().max(1e-300);
    // NaN UV areas count as collapsed.
    area3.iter().zip(&signed_uv).map(|(a, s)| s.abs() <= COLLAPSED_RATIO * per_area * a || s.is_nan()).collect()
}

/// Per triangle, its chart in the mesh's UV layout: triangles joined through shared vertices
/// (an atlas splits vertices along its seams), numbered 0.. in order of first appearance;
/// the count is one more than the largest.
pub fn chart_of_triangles(mesh: &Mesh) -> Vec<u32> {
    let mut sets = crate::scene::Sets::new(mesh.vertices.len());
    for t in mesh.indices.chunks_exact(3) {
        sets.join(t[0], t[1]);
        sets.join(t[0], t[2]);
    }
    let mut id = std::collections::HashMap::new();
    mesh.indices
        .chunks_exact(3)
        .map(|t| {
            let root = sets.find(t[0]);
            let next = id.len() as u32;
            *id.entry(root).or_insert(next)
        })
        .collect()
}

/// Per triangle: 3-D area (mesh units²) and signed UV area in `set`.
pub fn triangle_areas(mesh: &Mesh, set: UvSet) -> (Vec<f64>, Vec<f64>) {
    let p = |i: u32| DVec3::from(mesh.vertices[i as usize].pos.map(|c| c as f64));
    let uv = |i: u32| DVec2::from(set.of(&mesh.vertices[i as usize]).map(|c| c as f64));
    mesh.indices
        .chunks_exact(3)
        .map(|t| {
            let a3 = 0.5 * (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).length();
            let s = 0.5 * (uv(t[1]) - uv(t[0])).perp_dot(uv(t[2]) - uv(t[0]));
            (a3, s)
        })
        .unzip()
}

/// Measures `mesh`'s UVs in `set` (see the module's description). `missing` is what the
/// loader knows: a mesh whose file had no UVs.
pub fn check_uvs(mesh: &Mesh, set: UvSet) -> UvReport {
    let tris: Vec<[usize; 3]> =
        mesh.indices.chunks_exact(3).map(|t| [t[0] as usize, t[1] as usize, t[2] as usize]).collect();
    let uv = |i: usize| DVec2::from(set.of(&mesh.vertices[i]).map(|c| c as f64));
    let (area3, signed_uv) = triangle_areas(mesh, set);
    let collapsed = collapsed_triangles(mesh, set);
    let total3: f64 = area3.iter().sum::<f64>().max(1e-300);
    let mut r = UvReport {
        set,
        triangles: tris.len(),
        missing: mesh.uv_missing,
        collapsed: 0.0,
        collapsed_triangles: 0,
        overlap: 0.0,
        flipped_triangles: 0,
        flipped: 0.0,
        outside: 0.0,
        used: 0.0,
    };
    if r.missing {
        r.collapsed = 1.0;
        r.collapsed_triangles = tris.len();
        return r;
    }
    // The majority winding is "right" (a mesh may wind its UVs either way round).
    let positive: f64 = signed_uv.iter().zip(&area3).filter(|(s, _)| **s > 0.0).map(|(_, a)| a).sum();
    let sign = if positive * 2.0 >= total3 { 1.0 } else { -1.0 };
    for (i, t) in tris.iter().enumerate() {
        let (a, s) = (area3[i], signed_uv[i]);
        if collapsed[i] {
            r.collapsed += a;
            r.collapsed_triangles += 1;
        } else if s * sign < 0.0 {
            r.flipped += a;
            r.flipped_triangles += 1;
        }
        if t.iter().any(|&k| uv(k).x < 0.0 || uv(k).x > 1.0 || uv(k).y < 0.0 || uv(k).y > 1.0) {
            r.outside += a;
        }
    }
    r.collapsed /= total3;
    r.flipped /= total3;
    r.outside /= total3;
    let (once, more) = coverage_counts(&tris, &|i| uv(i), OVERLAP_GRID);
    r.overlap = if once + more > 0 { more as f64 / (once + more) as f64 } else { 0.0 };
    r.used = (once + more) as f64 / (OVERLAP_GRID as f64).powi(2);
    r
}

/// Grid cells covered once and more than once. A cell is sampled at a point off its centre
/// by an irrational fraction, so that a shared edge through a row of centres (UV layouts
/// made on grids) is not counted on both of its triangles.
fn coverage_counts(tris: &[[usize; 3]], uv: &dyn Fn(usize) -> DVec2, n: u32) -> (usize, usize) {
    let mut count = vec![0u8; (n * n) as usize];
    let off = DVec2::new(0.5 + 0.013_579_1, 0.5 + 0.024_681_3);
    let nf = n as f64;
    for t in tris {
        let q = t.map(|i| uv(i) * nf);
        let area = (q[1] - q[0]).perp_dot(q[2] - q[0]);
        if area.abs() < 1e-12 || q.iter().any(|v| !v.is_finite()) {
            continue;
        }
        let lo = q[0].min(q[1]).min(q[2]).floor().max(DVec2::ZERO);
        let hi = q[0].max(q[1]).max(q[2]).ceil().min(DVec2::splat(nf - 1.0));
        for y in lo.y as i64..=hi.y as i64 {
            for x in lo.x as i64..=hi.x as i64 {
                let c = DVec2::new(x as f64, y as f64) + off;
                let inside =
                    (0..3).all(|k| (q[(k + 2) % 3] - q[(k + 1) % 3]).perp_dot(c - q[(k + 1) % 3]) * area > 0.0);
                if inside {
                    let i = (y as u32 * n + x as u32) as usize;
                    count[i] = count[i].saturating_add(1);
                }
            }
        }
    }
    let once = count.iter().filter(|&&c| c == 1).count();
    let more = count.iter().filter(|&&c| c > 1).count();
    (once, more)
}

/// `dermis check`: a mesh file's size in millimetres with its unit and where that came from
/// (`mm_per_unit` given: the flag; else the file's own unit or the inference of
/// [`crate::scene::import::units`]), the size warnings, its textures and UV verdict as text;
/// where the UVs fail (or `force_atlas`), the atlas dermis would make, its time, and the
/// check of its UVs.
pub fn check_mesh_file(path: &std::path::Path, mm_per_unit: Option<f32>, force_atlas: bool) -> crate::Result<String> {
    use crate::scene::import::units::{self, MeshUnit, UnitSource};
    use std::fmt::Write;
    let start = std::time::Instant::now();
    let mesh = Mesh::load(path)?;
    let load_s = start.elapsed().as_secs_f64();
    let mut s = String::new();
    let (lo, hi) = mesh.bounds();
    let unit = match mm_per_unit {
        Some(mm) => MeshUnit::stated(mm, UnitSource::Flag),
        None => MeshUnit::of_file(path, (hi - lo).max_element()),
    };
    let _ = writeln!(s, "{}", path.display());
    let _ = writeln!(
        s,
        "  {} triangles, {} vertices, read in {:.2} s; {}",
        mesh.triangle_count(),
        mesh.vertices.len(),
        load_s,
        units::size_mm(lo, hi, unit.mm_per_unit)
    );
    let plausible = if unit.source == UnitSource::Inferred && !unit.plausible {
        ", the nearest: no unit makes it a head's size"
    } else {
        ""
    };
    let _ = writeln!(s, "  unit: {unit}, {}{plausible}", unit.source.describe());
    for w in units::mesh_size_warnings(lo, hi, unit.mm_per_unit, crate::scene::Quality::default().light_map) {
        let _ = writeln!(s, "  warning: {w}");
    }
    let p = &mesh.material_paths;
    for (name, r) in [("albedo", &p.albedo), ("normal", &p.normal), ("specular", &p.specular)] {
        let _ = match r {
            Some(r) => {
                let found = match r {
                    crate::scene::MapRef::File(f) if !f.exists() => " (missing: the default skin will be used)",
                    _ => "",
                };
                writeln!(s, "  {name:<9} {}{found}", r.name())
            }
            None => writeln!(s, "  {name:<9} none (the default skin)"),
        };
    }
    let report = check_uvs(&mesh, UvSet::Texture);
    let _ = write!(s, "{report}");
    if report.atlas_reason().is_some() || force_atlas {
        let usable = !report.missing && report.collapsed < 0.5;
        let (out, info) = crate::scene::uv::atlas::with_atlas(&mesh, usable, path)?;
        let _ = writeln!(
            s,
            "diffusion atlas: {} charts ({}), {:.0} % of the page, {} -> {} vertices, {:.3} s{}",
            info.charts,
            if info.repacked { "islands repacked" } else { "unwrapped" },
            100.0 * info.utilization,
            info.vertices.0,
            info.vertices.1,
            info.seconds,
            if info.cached { " (from the cache)" } else { "" }
        );
        let _ = write!(s, "{}", check_uvs(&out, UvSet::Light));
    }
    Ok(s)
}
