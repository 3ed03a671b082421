//! The ground truth: the whole scene rendered on the CPU in float64, sharing nothing with the
//! GPU path but the scene (and the shading formulas of the final pass, which are the model,
//! not an approximation of it).
//!
//! - **Irradiance** at any surface point with exact visibility ([`surface`]): rays against
//!   the mesh through a BVH, and through the translucent casters with the scene's colour
//!   model; transmittance through thin parts with a ray-cast thickness.
//! - **Diffusion over the surface** ([`diffusion`]): M(x) = ∫ E(y) R(‖x − y‖) dA(y) with the
//!   3-D distance and d'Eon's profile scaled by the kernel-size map at x.
//! - **The image**: a camera ray per pixel centre finds the surface point; diffuse radiance
//!   = albedo × M; the specular with each light's exact visibility instead of the GPU path's
//!   dimming by the blurred luminance; the rim light as the final pass computes it (it is
//!   an artistic term with no visibility), with the openness that weighs it ray-cast at the
//!   point instead of interpolated from the vertices; the same exposure and tone map.
//!
//! Where visibility and the integrals are computed: the BVH's boxes are f32 (obvhs), the
//! triangle tests and every sum are f64.

pub mod compare;
pub mod diffusion;
pub mod output;
pub mod surface;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use glam::{DMat4, DVec3, DVec4};

use crate::reference::blur::bilinear;
use crate::reference::final_pass::{shade, ShadeInput};
use dermis::error::{Error, Result};
use dermis::scene::{Scene, TexelFormat, TextureData};
use diffusion::Diffusion;
use surface::{Lighting, Surface};

/// How finely the truth integrates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthSettings {
    /// Surface sample spacing, in standard deviations of each of the profile's Gaussians.
    pub spacing: f64,
    /// Worker threads (0: all cores).
    pub threads: usize,
}

impl Default for TruthSettings {
    /// Spacing 0.5 σ: halving it changes M by less than 0.1 % (tests/truth.rs).
    fn default() -> Self {
        TruthSettings { spacing: 0.5, threads: 0 }
    }
}

/// The most skin pixels a truth takes (estimated before it starts, [`estimate_skin_pixels`]).
/// Its cost grows with them, whatever the image's size or the mesh's triangles: each pixel
/// integrates the surface around its point, about 1,000 samples of the two narrowest
/// Gaussians alone. On the 2-core development machine a 512² front view of the built-in head
/// (about 100 k skin pixels) takes 3–4 minutes; this limit is about 40 times that.
pub const MAX_TRUTH_SKIN_PIXELS: f64 = 4.0e6;

/// The truth of one scene.
#[derive(Clone, Debug)]
pub struct Truth {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Whether the pixel's camera ray found the skin.
    pub skin: Vec<bool>,
    /// Linear diffuse radiance, albedo × M.
    pub diffuse: Vec<[f32; 3]>,
    /// Linear full radiance: diffuse + specular + rim.
    pub full: Vec<[f32; 3]>,
    /// Linear albedo at the pixel's surface point.
    pub albedo: Vec<[f32; 3]>,
    /// Light-map UV (`Vertex::light_uv`) of the pixel's surface point (OBJ convention, v
    /// up): where the comparison reads the GPU's light map.
    pub uv: Vec<[f32; 2]>,
    /// The key light at the pixel's surface point: 0 where it is behind the surface (N·L ≤ 0)
    /// or there is none, 1 where it is occluded (visibility below one half), 2 where it is lit.
    /// Where 1 meets 2 is a shadow's edge (`compare::shadow_edge_mask`).
    pub key_lit: Vec<u8>,
    /// Seconds it took (0 when read from the cache).
    pub seconds: f64,
}

/// A texture decoded to linear f64 for bilinear lookups.
pub(crate) struct Lookup {
    data: Vec<f64>,
    w: u32,
    h: u32,
    ch: usize,
}

impl Lookup {
    pub(crate) fn new(t: &TextureData) -> Lookup {
        let ch = if t.format == TexelFormat::R8 { 1 } else { 4 };
        let data = t
            .bytes
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let v = *b as f64 / 255.0;
                if t.format == TexelFormat::Srgba8 && i % 4 < 3 {
                    dermis::color::srgb_decode(v)
                } else {
                    v
                }
            })
            .collect();
        Lookup { data, w: t.width, h: t.height, ch }
    }

    /// Bilinear sample at OBJ uv (v up; images are stored top row first).
    pub(crate) fn at(&self, u: f64, v: f64) -> [f64; 4] {
        let mut out = [0.0; 4];
        bilinear(&self.data, self.w, self.h, self.ch, u, 1.0 - v, &mut out[..self.ch]);
        out
    }
}

/// The most triangles a truth takes: its per-triangle sample cache can reach about 4 KB a
/// triangle, so this bounds it near 4 GB (with the BVH and the mesh in f64 beside it).
pub const MAX_TRUTH_TRIANGLES: usize = 1_000_000;

/// Refuses a truth past [`MAX_TRUTH_TRIANGLES`] (checked first, before anything is built) or
/// [`MAX_TRUTH_SKIN_PIXELS`], with the figures.
pub fn check_size(scene: &Scene) -> Result<()> {
    check_triangles(scene)?;
    check_skin(scene, &Surface::new(scene).tracer)
}

fn check_triangles(scene: &Scene) -> Result<()> {
    let tris = scene.mesh.triangle_count();
    if tris > MAX_TRUTH_TRIANGLES {
        return Err(Error::invalid(
            "truth",
            format!(
                "{tris} triangles, past the limit of {MAX_TRUTH_TRIANGLES} (the sample cache would need up to \
                 {:.1} GB): use a coarser mesh",
                tris as f64 * 4096.0 / 1e9
            ),
        ));
    }
    Ok(())
}

fn check_skin(scene: &Scene, tracer: &dermis::scene::bake::raycast::Tracer) -> Result<()> {
    let skin = estimate_skin_pixels(scene, tracer);
    if skin > MAX_TRUTH_SKIN_PIXELS {
        return Err(Error::invalid(
            "truth",
            format!(
                "about {skin:.2e} skin pixels at {}×{}, past the limit of {MAX_TRUTH_SKIN_PIXELS:.1e} skin pixels \
                 (the truth's cost grows with them): lower `output` or move the camera back",
                scene.output[0], scene.output[1]
            ),
        ));
    }
    Ok(())
}

/// The camera ray through pixel (x + 0.5, y + 0.5) of a `w`×`h` image: origin and end on the
/// near and far planes, mm (`inv`: the inverse view-projection; `s`: mm per unit).
fn camera_ray(inv: &DMat4, x: f64, y: f64, w: u32, h: u32, s: f64) -> (DVec3, DVec3) {
    let ndc = |z: f64| {
        let p = *inv * DVec4::new(x / w as f64 * 2.0 - 1.0, y / h as f64 * 2.0 - 1.0, z, 1.0);
        p.truncate() / p.w * s
    };
    (ndc(0.0), ndc(1.0))
}

/// The skin pixels of `scene`'s image, estimated from a grid of at most 64×64 camera rays.
pub fn estimate_skin_pixels(scene: &Scene, tracer: &dermis::scene::bake::raycast::Tracer) -> f64 {
    let [w, h] = scene.output;
    let s = scene.mm_per_unit as f64;
    let inv: DMat4 = scene.camera.view_proj(w as f32 / h.max(1) as f32).as_dmat4().inverse();
    let (gw, gh) = (w.clamp(1, 64), h.clamp(1, 64));
    let mut hits = 0usize;
    for gy in 0..gh {
        for gx in 0..gw {
            let x = (gx as f64 + 0.5) / gw as f64 * w as f64;
            let y = (gy as f64 + 0.5) / gh as f64 * h as f64;
            let (a, b) = camera_ray(&inv, x, y, w, h, s);
            if let Some(dir) = (b - a).try_normalize() {
                hits += tracer.closest(a, dir, 0.0, (b - a).length()).is_some() as usize;
            }
        }
    }
    hits as f64 / (gw * gh) as f64 * w as f64 * h as f64
}

/// Renders the truth of `scene`. `progress(done, total)` is called after each row.
pub fn render(scene: &Scene, settings: &TruthSettings, progress: &(dyn Fn(u64, u64) + Sync)) -> Result<Truth> {
    check_triangles(scene)?;
    let start = Instant::now();
    let surface = Surface::new(scene);
    check_skin(scene, &surface.tracer)?;
    let lighting = Lighting::new(scene, &surface);
    let diffusion = Diffusion::new(&surface, &lighting, settings.spacing);
    let m = &scene.material;
    let maps = [&m.albedo, &m.normal, &m.specular, &m.exponent, &m.kernel_size_map].map(Lookup::new);
    let [w, h] = scene.output;
    let s = scene.mm_per_unit as f64;
    let aspect = w as f64 / h.max(1) as f64;
    let inv: DMat4 = scene.camera.view_proj(aspect as f32).as_dmat4().inverse();
    let eye = scene.camera.position.as_dvec3() * s;
    let params = [scene.exposure as f64, m.specular_scale as f64, m.rim as f64, m.f0 as f64];
    let exponent_range = [m.exponent_range[0] as f64, m.exponent_range[1] as f64];
    let threads = if settings.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        settings.threads
    };
    let n = (w * h) as usize;
    let out = Mutex::new(Truth {
        width: w,
        height: h,
        skin: vec![false; n],
        diffuse: vec![[0.0; 3]; n],
        full: vec![[0.0; 3]; n],
        albedo: vec![[0.0; 3]; n],
        uv: vec![[0.0; 2]; n],
        key_lit: vec![0; n],
        seconds: 0.0,
    });
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    std::thread::scope(|sc| {
        for _ in 0..threads.max(1) {
            sc.spawn(|| {
                let mut scratch = diffusion.scratch();
                let mut row = Vec::with_capacity(w as usize);
                loop {
                    let y = next.fetch_add(1, Ordering::Relaxed);
                    if y >= h as usize {
                        break;
                    }
                    row.clear();
                    for x in 0..w as usize {
                        let (a, b) = camera_ray(&inv, x as f64 + 0.5, y as f64 + 0.5, w, h, s);
                        let Some(dir) = (b - a).try_normalize() else {
                            row.push(None);
                            continue;
                        };
                        let Some(hit) = surface.tracer.closest(a, dir, 0.0, (b - a).length()) else {
                            row.push(None);
                            continue;
                        };
                        let p = surface.point(hit.tri, hit.bary);
                        let uv = surface.uv(hit.tri, hit.bary);
                        let luv = surface.light_uv(hit.tri, hit.bary);
                        let k = maps[4].at(luv.x, luv.y)[0];
                        let mx = diffusion.exitance(p.pos, k, || lighting.irradiance(&p), &mut scratch);
                        let al = maps[0].at(uv.x, uv.y);
                        let albedo = DVec3::new(al[0], al[1], al[2]);
                        let diffuse = albedo * mx;
                        let vis: Vec<DVec3> = (0..lighting.light_count())
                            .map(|i| {
                                let (l, _) = lighting.light_dir(i, p.pos);
                                lighting.visibility(i, &p, l)
                            })
                            .collect();
                        let t4 = surface.tangent(hit.tri, hit.bary);
                        let tn = maps[1].at(uv.x, uv.y);
                        let ng = p.normal;
                        let tangent =
                            (t4.truncate() - ng * ng.dot(t4.truncate())).try_normalize().unwrap_or_else(|| {
                                if ng.x.abs() < 0.9 {
                                    ng.cross(DVec3::X).normalize()
                                } else {
                                    ng.cross(DVec3::Y).normalize()
                                }
                            });
                        // The final pass's shading with the truth's M as the light map
                        // (coverage 1) and exact visibility for the specular.
                        let full = shade(&ShadeInput {
                            pos: p.pos,
                            normal: ng,
                            tangent,
                            handedness: if t4.w < 0.0 { -1.0 } else { 1.0 },
                            eye,
                            light: [mx.x, mx.y, mx.z, 0.0],
                            albedo,
                            tangent_normal: DVec3::new(tn[0] * 2.0 - 1.0, tn[1] * 2.0 - 1.0, tn[2] * 2.0 - 1.0),
                            ks: maps[2].at(uv.x, uv.y)[0],
                            exponent_t: maps[3].at(uv.x, uv.y)[0],
                            lights: lighting.lights(),
                            key: scene.key_light(),
                            visibility: Some(&vis),
                            params,
                            exponent_range,
                            specular: true,
                            rim: true,
                            openness: dermis::scene::bake::geometry::openness_at(&surface.tracer, p.pos, p.normal),
                        });
                        let f = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
                        let key_lit = scene.key_light().map_or(0, |k| {
                            let (l, _) = lighting.light_dir(k, p.pos);
                            if p.normal.dot(l) <= 0.0 {
                                0
                            } else if (vis[k].x + vis[k].y + vis[k].z) / 3.0 < 0.5 {
                                1
                            } else {
                                2
                            }
                        });
                        row.push(Some((f(diffuse), f(full), f(albedo), [luv.x as f32, luv.y as f32], key_lit)));
                    }
                    {
                        let mut o = out.lock().expect("poisoned");
                        for (x, px) in row.iter().enumerate() {
                            let i = y * w as usize + x;
                            if let Some((d, f, a, uv, k)) = px {
                                o.skin[i] = true;
                                o.key_lit[i] = *k;
                                o.diffuse[i] = *d;
                                o.full[i] = *f;
                                o.albedo[i] = *a;
                                o.uv[i] = *uv;
                            }
                        }
                    }
                    let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress(d as u64, h as u64);
                }
            });
        }
    });
    let mut t = out.into_inner().expect("poisoned");
    t.seconds = start.elapsed().as_secs_f64();
    Ok(t)
}
