//! The scene's surface in millimetres, and the light arriving at any point of it with exact
//! visibility: shadow rays against the mesh, and through the translucent casters with the
//! scene's colour model.
//!
//! What the irradiance is, term by term (the lighting model of `glsl/texlight.frag`, with
//! its approximations replaced by ray casts):
//! - E = Σ over lights of radiance × max(N·L, 0) × attenuation × visibility, with N the
//!   interpolated vertex normal (the light map uses it too: the normal map only enters the
//!   specular).
//! - Visibility, for every light that casts shadows: 0 if the ray toward it meets the mesh,
//!   else what the translucent casters it crosses let through, clamp(1 − Σ absorbance, 0, 1)
//!   (the additive model of the translucent shadow buffer). The GPU path shadows the key
//!   light only, through its shadow map and PCF; here every shadowing light is exact.
//! - Transmittance, where the material has it: the key light, through the body, as the GPU
//!   path models it (d'Eon's translucent shadow maps): thickness = the distance from the
//!   point toward the light to the farthest surface on that ray (what the shadow map's depth
//!   difference measures, air gaps included) and the body's inward thickness under the
//!   point ([`dermis::scene::bake::geometry::inward_thickness_at`], which the GPU reads from the
//!   geometry map) combine into d ([`dermis::scene::bake::geometry::body_thickness_mm`]: the
//!   part's own thickness where only it lies between, never less); T(d) from the profile,
//!   times clamp(−N·L, 0, 1). The same model, with both thicknesses ray-cast at the point
//!   instead of read from a shadow map and a baked map.

use glam::{DVec2, DVec3, DVec4};

use crate::reference::irradiance::light_at;
use dermis::kernel::profile;
use dermis::scene::bake::raycast::Tracer;
use dermis::scene::{Light, LightKind, Scene};

/// The mesh in millimetres with its per-vertex attributes.
pub struct Surface {
    /// Vertex positions, mm.
    pub pos: Vec<DVec3>,
    /// Vertex normals (unit).
    pub normal: Vec<DVec3>,
    /// Vertex UVs (OBJ convention, v up): the material's textures.
    pub uv: Vec<DVec2>,
    /// Vertex light-map UVs (`Vertex::light_uv`): the kernel-size map and the light map.
    pub light_uv: Vec<DVec2>,
    /// Vertex tangents (xyz, w = handedness).
    pub tangent: Vec<DVec4>,
    /// Triangle corners.
    pub tris: Vec<[u32; 3]>,
    /// Ray caster over the triangles.
    pub tracer: Tracer,
}

/// A point on the surface.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    /// Position, mm.
    pub pos: DVec3,
    /// Interpolated unit normal.
    pub normal: DVec3,
    /// Unit geometric normal of its triangle.
    pub face_normal: DVec3,
    /// Where its shadow rays start: the point lifted onto the smooth surface its vertex
    /// normals describe (see [`Surface::point`]).
    pub shadow_origin: DVec3,
}

impl Surface {
    /// The scene's mesh, scaled to millimetres.
    pub fn new(scene: &Scene) -> Surface {
        let s = scene.mm_per_unit as f64;
        let m = &scene.mesh;
        let d3 = |v: [f32; 3]| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64);
        let pos: Vec<DVec3> = m.vertices.iter().map(|v| d3(v.pos) * s).collect();
        let normal = m.vertices.iter().map(|v| d3(v.normal).try_normalize().unwrap_or(DVec3::Z)).collect();
        let uv = m.vertices.iter().map(|v| DVec2::new(v.uv[0] as f64, v.uv[1] as f64)).collect();
        let light_uv = m.vertices.iter().map(|v| DVec2::new(v.light_uv[0] as f64, v.light_uv[1] as f64)).collect();
        let tangent = m.vertices.iter().map(|v| DVec4::from(v.tangent.map(|c| c as f64))).collect();
        let tris: Vec<[u32; 3]> = m.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
        let tracer = Tracer::new(tris.iter().map(|t| t.map(|i| pos[i as usize])).collect());
        Surface { pos, normal, uv, light_uv, tangent, tris, tracer }
    }

    /// The point at barycentric `b` of triangle `tri`.
    ///
    /// Its shadow rays start from the smooth surface that the vertex normals describe, not
    /// from the flat triangle (Hanika, "Hacking the shadow terminator", Ray Tracing Gems II,
    /// 2021): p' = p − Σ bᵢ min(0, (p − pᵢ)·nᵢ) nᵢ. From the flat triangle, a point that its
    /// interpolated normal turns toward the light is shadowed by the neighbouring facets
    /// along every terminator of a coarse mesh; a real head, which the normals stand for,
    /// has no such facets.
    pub fn point(&self, tri: usize, b: [f64; 3]) -> Point {
        let t = self.tris[tri].map(|i| i as usize);
        let pos = self.pos[t[0]] * b[0] + self.pos[t[1]] * b[1] + self.pos[t[2]] * b[2];
        let face_normal = (self.pos[t[1]] - self.pos[t[0]])
            .cross(self.pos[t[2]] - self.pos[t[0]])
            .try_normalize()
            .unwrap_or(DVec3::Z);
        let n = self.normal[t[0]] * b[0] + self.normal[t[1]] * b[1] + self.normal[t[2]] * b[2];
        let mut lift = DVec3::ZERO;
        for k in 0..3 {
            let nk = self.normal[t[k]];
            lift -= nk * ((pos - self.pos[t[k]]).dot(nk).min(0.0) * b[k]);
        }
        Point { pos, normal: n.try_normalize().unwrap_or(face_normal), face_normal, shadow_origin: pos + lift }
    }

    /// UV at barycentric `b`.
    pub fn uv(&self, tri: usize, b: [f64; 3]) -> DVec2 {
        let t = self.tris[tri].map(|i| i as usize);
        self.uv[t[0]] * b[0] + self.uv[t[1]] * b[1] + self.uv[t[2]] * b[2]
    }

    /// Light-map UV at barycentric `b`.
    pub fn light_uv(&self, tri: usize, b: [f64; 3]) -> DVec2 {
        let t = self.tris[tri].map(|i| i as usize);
        self.light_uv[t[0]] * b[0] + self.light_uv[t[1]] * b[1] + self.light_uv[t[2]] * b[2]
    }

    /// Tangent (xyz) and handedness at barycentric `b`.
    pub fn tangent(&self, tri: usize, b: [f64; 3]) -> DVec4 {
        let t = self.tris[tri].map(|i| i as usize);
        self.tangent[t[0]] * b[0] + self.tangent[t[1]] * b[1] + self.tangent[t[2]] * b[2]
    }
}

/// A translucent caster: its triangles and what it absorbs.
struct Caster {
    tracer: Tracer,
    absorbance: DVec3,
}

/// Offset of shadow-ray origins off the surface, mm (1 µm: far below any kernel width).
pub const RAY_OFFSET_MM: f64 = 1e-3;

/// Irradiance with exact visibility.
pub struct Lighting<'a> {
    surface: &'a Surface,
    /// The scene's lights with spot positions in millimetres.
    lights: Vec<Light>,
    casters: Vec<Caster>,
    key: Option<usize>,
    transmittance: f64,
    /// The mesh's bounding sphere (centre, radius), mm.
    bound: (DVec3, f64),
}

impl<'a> Lighting<'a> {
    /// The scene's lights over `surface`.
    pub fn new(scene: &Scene, surface: &'a Surface) -> Lighting<'a> {
        let s = scene.mm_per_unit as f64;
        // light_at() and the final pass's formulas work in whatever units positions are in:
        // give them millimetres.
        let lights = scene
            .lights
            .iter()
            .map(|l| {
                let mut l = *l;
                if let LightKind::Spot { position, .. } = &mut l.kind {
                    *position = (position.as_dvec3() * s).as_vec3();
                }
                l
            })
            .collect();
        let casters = scene
            .translucent
            .iter()
            .map(|c| {
                let p: Vec<DVec3> = c.mesh.vertices.iter().map(|v| DVec3::from(v.pos.map(|x| x as f64)) * s).collect();
                let tris = c.mesh.indices.chunks_exact(3).map(|t| [0, 1, 2].map(|k| p[t[k] as usize])).collect();
                Caster { tracer: Tracer::new(tris), absorbance: c.absorbance().as_dvec3() }
            })
            .collect();
        let key = scene.key_light();
        let transmittance = if key.is_some() { scene.material.transmittance.max(0.0) as f64 } else { 0.0 };
        let (c, r) = scene.mesh.bounding_sphere();
        let bound = (c.as_dvec3() * s, r as f64 * s);
        Lighting { surface, lights, casters, key, transmittance, bound }
    }

    /// Spot position of light `i`, mm (None: directional).
    fn position(&self, i: usize) -> Option<DVec3> {
        match self.lights[i].kind {
            LightKind::Directional { .. } => None,
            LightKind::Spot { position, .. } => Some(position.as_dvec3()),
        }
    }

    /// The scene's lights, spot positions in millimetres.
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The ray toward light `i` from `p`: origin (lifted off the surface on the light's
    /// side), direction, and the farthest distance to test.
    fn ray_to(&self, i: usize, p: &Point, l_dir: DVec3) -> (DVec3, f64) {
        let side = if p.face_normal.dot(l_dir) >= 0.0 { 1.0 } else { -1.0 };
        let o = p.shadow_origin + p.face_normal * (side * RAY_OFFSET_MM);
        let tmax = self.position(i).map_or(f64::INFINITY, |q| (q - o).length());
        (o, tmax)
    }

    /// What reaches `p` from light `i` along the ray (rgb, 0..1): 0 if the mesh blocks it,
    /// else what the translucent casters on the way let through.
    pub fn visibility(&self, i: usize, p: &Point, l_dir: DVec3) -> DVec3 {
        if !self.lights[i].shadows {
            return DVec3::ONE;
        }
        let (o, tmax) = self.ray_to(i, p, l_dir);
        if self.surface.tracer.occluded(o, l_dir, RAY_OFFSET_MM, tmax) {
            return DVec3::ZERO;
        }
        let mut absorbed = DVec3::ZERO;
        for c in &self.casters {
            if c.tracer.occluded(o, l_dir, 0.0, tmax) {
                absorbed += c.absorbance;
            }
        }
        (DVec3::ONE - absorbed).clamp(DVec3::ZERO, DVec3::ONE)
    }

    /// Thickness of the body toward light `i` from `p`, mm: the distance to the farthest
    /// surface on the ray (0 if none). Found as the nearest hit of the reversed ray, cast
    /// from beyond the mesh (or from the spot light) back toward `p`: one closest-hit query
    /// instead of a walk through every crossing.
    pub fn thickness(&self, i: usize, p: &Point, l_dir: DVec3) -> f64 {
        let reach = match self.position(i) {
            Some(q) => (q - p.pos).length(),
            None => {
                let d = (self.bound.0 - p.pos).length() + self.bound.1;
                d * 1.01 + 1.0
            }
        };
        let far = p.pos + l_dir * reach;
        match self.surface.tracer.closest(far, -l_dir, 0.0, reach - RAY_OFFSET_MM) {
            Some(h) => reach - h.t,
            None => 0.0,
        }
    }

    /// The thickness transmittance attenuates by, mm: [`dermis::scene::bake::geometry::body_thickness_mm`]
    /// of [`Lighting::thickness`] toward the light and the inward thickness under `p`; where
    /// the inward thickness reaches [`THICKNESS_MAX_MM`](dermis::scene::bake::geometry::THICKNESS_MAX_MM),
    /// that cap (the result would be at least as thick, and passes less than 1e-70 either way).
    pub fn body_thickness(&self, i: usize, p: &Point, l_dir: DVec3) -> f64 {
        use dermis::scene::bake::geometry::{body_thickness_mm, inward_thickness_capped, THICKNESS_MAX_MM};
        // The GPU's map stores the inward thickness up to THICKNESS_MAX_MM; past it the
        // transmittance is below 1e-30 either way.
        let cap = THICKNESS_MAX_MM as f64;
        let inward = inward_thickness_capped(&self.surface.tracer, p.pos, p.normal, cap);
        if inward >= cap {
            // body_thickness_mm is never below the inward thickness, and T(50 mm) < 1e-70:
            // the chord toward the light cannot change the result, so it is not cast.
            return inward;
        }
        let wrap = (-p.normal.dot(l_dir)).clamp(0.0, 1.0);
        body_thickness_mm(self.thickness(i, p, l_dir), wrap, inward)
    }

    /// Direction to light `i` from `p` and its attenuation.
    pub fn light_dir(&self, i: usize, p: DVec3) -> (DVec3, f64) {
        light_at(&self.lights[i], p)
    }

    /// Number of lights.
    pub fn light_count(&self) -> usize {
        self.lights.len()
    }

    /// Radiance of light `i`.
    pub fn radiance(&self, i: usize) -> DVec3 {
        self.lights[i].radiance.as_dvec3()
    }

    /// Irradiance at `p` (linear rgb).
    pub fn irradiance(&self, p: &Point) -> DVec3 {
        let mut e = DVec3::ZERO;
        for i in 0..self.lights.len() {
            let (l, atten) = self.light_dir(i, p.pos);
            let ndl = p.normal.dot(l);
            let rad = self.radiance(i) * atten;
            if ndl > 0.0 && atten > 0.0 {
                e += rad * ndl * self.visibility(i, p, l);
            }
            if self.transmittance > 0.0 && Some(i) == self.key && ndl < 0.0 && atten > 0.0 {
                let t = profile::transmittance(self.body_thickness(i, p, l));
                e += rad * DVec3::from(t) * ((-ndl).min(1.0) * self.transmittance);
            }
        }
        e
    }
}
