//! Bakes procedural material maps into UV space: a function of surface position, normal
//! and UV island is evaluated at every covered texel, and the gutters are filled by
//! dilation so that bilinear filtering at seams stays clean.

use glam::Vec3;

use crate::scene::uv::raster::{for_each_texel_in, UvSet};
use crate::scene::Mesh;

/// A baked single- or multi-channel float map, row-major, top row first.
#[derive(Clone, Debug)]
pub struct FloatMap {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Channels per texel.
    pub channels: usize,
    /// Texel data.
    pub data: Vec<f32>,
}

impl FloatMap {
    /// Converts to 8-bit (clamped); `srgb` encodes linear values to sRGB first.
    pub fn to_u8(&self, srgb: bool) -> Vec<u8> {
        self.data
            .iter()
            .map(|&v| crate::color::unorm8(if srgb { crate::color::srgb_encode_f32(v) } else { v }))
            .collect()
    }
}

/// Surface sample handed to a bake function.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint {
    /// Interpolated position.
    pub pos: Vec3,
    /// Interpolated unit normal.
    pub normal: Vec3,
    /// Interpolated tangent (xyz) and the first vertex's handedness (w).
    pub tangent: glam::Vec4,
    /// Interpolated texture UV (`Vertex::uv`), whatever set the map is laid out in.
    pub uv: glam::Vec2,
    /// Index of the triangle.
    pub tri: usize,
}

/// Bakes `f` over the mesh's layout in `set` into a `width`×`height` map with `channels`
/// channels; then dilates the result into uncovered texels (`dilate` rings).
pub fn bake(
    mesh: &Mesh,
    set: UvSet,
    width: u32,
    height: u32,
    channels: usize,
    dilate: u32,
    mut f: impl FnMut(&SurfacePoint, &mut [f32]),
) -> FloatMap {
    let n = (width * height) as usize;
    let mut data = vec![0.0f32; n * channels];
    let mut covered = vec![false; n];
    let mut tmp = vec![0.0f32; channels];
    for_each_texel_in(mesh, set, width, height, |hit| {
        let t = &mesh.indices[hit.tri * 3..hit.tri * 3 + 3];
        let mut pos = Vec3::ZERO;
        let mut nrm = Vec3::ZERO;
        let mut tan = Vec3::ZERO;
        let mut uv = glam::Vec2::ZERO;
        for k in 0..3 {
            let v = &mesh.vertices[t[k] as usize];
            pos += Vec3::from(v.pos) * hit.bary[k] as f32;
            nrm += Vec3::from(v.normal) * hit.bary[k] as f32;
            tan += Vec3::from([v.tangent[0], v.tangent[1], v.tangent[2]]) * hit.bary[k] as f32;
            uv += glam::Vec2::from(v.uv) * hit.bary[k] as f32;
        }
        let w = mesh.vertices[t[0] as usize].tangent[3];
        let sp = SurfacePoint {
            pos,
            normal: nrm.try_normalize().unwrap_or(Vec3::Z),
            tangent: tan.extend(w),
            uv,
            tri: hit.tri,
        };
        f(&sp, &mut tmp);
        let i = (hit.y * width + hit.x) as usize;
        data[i * channels..(i + 1) * channels].copy_from_slice(&tmp);
        covered[i] = true;
    });
    dilate_gutters(&mut data, &mut covered, width, height, channels, dilate);
    FloatMap { width, height, channels, data }
}

/// Fills uncovered texels with the mean of covered 8-neighbours, ring by ring; texels
/// still uncovered after `rings` take the map's mean so no gutter stays black.
pub fn dilate_gutters(data: &mut [f32], covered: &mut [bool], width: u32, height: u32, channels: usize, rings: u32) {
    let (w, h) = (width as i64, height as i64);
    for _ in 0..rings {
        let snapshot = covered.to_vec();
        let src = data.to_vec();
        let mut changed = false;
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if snapshot[i] {
                    continue;
                }
                let mut acc = vec![0.0f32; channels];
                let mut cnt = 0;
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (nx, ny) = (x + dx, y + dy);
                        if nx < 0 || ny < 0 || nx >= w || ny >= h {
                            continue;
                        }
                        let j = (ny * w + nx) as usize;
                        if snapshot[j] {
                            for c in 0..channels {
                                acc[c] += src[j * channels + c];
                            }
                            cnt += 1;
                        }
                    }
                }
                if cnt > 0 {
                    for c in 0..channels {
                        data[i * channels + c] = acc[c] / cnt as f32;
                    }
                    covered[i] = true;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let cov_n = covered.iter().filter(|c| **c).count().max(1);
    let mut mean = vec![0.0f32; channels];
    for (i, c) in covered.iter().enumerate() {
        if *c {
            for k in 0..channels {
                mean[k] += data[i * channels + k] / cov_n as f32;
            }
        }
    }
    for (i, c) in covered.iter().enumerate() {
        if !*c {
            data[i * channels..(i + 1) * channels].copy_from_slice(&mean);
        }
    }
}
