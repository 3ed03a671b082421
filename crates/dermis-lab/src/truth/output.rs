//! The truth's files: linear OpenEXR and tone-mapped PNG images, and a cache keyed by a
//! hash of everything in the scene that the truth depends on, so that a sweep (whose rows
//! change only quality knobs) computes it once.

use std::path::{Path, PathBuf};

use super::{render, Truth, TruthSettings};
use crate::reference::final_pass::encode;
use dermis::error::{Error, Result};
use dermis::image_io::{save_atomic, save_png_atomic};
use dermis::scene::{Mesh, Scene, TextureData};

/// Bumped whenever the truth's maths changes, so that old cache entries are not reused.
const TRUTH_VERSION: u64 = 4;

/// The truth's key: the shared hash with the scene's parts fed in.
struct Fnv(dermis::cache::Fnv);

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        self.0.bytes(b);
    }
    fn u64(&mut self, v: u64) {
        self.0.u64(v);
    }
    fn mesh(&mut self, m: &Mesh) {
        self.u64(m.vertices.len() as u64);
        self.bytes(bytemuck::cast_slice(&m.vertices));
        self.bytes(bytemuck::cast_slice(&m.indices));
    }
    fn texture(&mut self, t: &TextureData) {
        self.u64(((t.width as u64) << 32) | t.height as u64);
        self.bytes(format!("{:?}", t.format).as_bytes());
        self.bytes(&t.bytes);
    }
}

/// The hash of what the truth of `scene` depends on: mesh, scale, material maps and values,
/// lights, translucent casters, camera, output size, exposure and the truth's settings —
/// not the quality knobs.
pub fn scene_hash(scene: &Scene, settings: &TruthSettings) -> u64 {
    let mut h = Fnv(dermis::cache::Fnv::default());
    h.u64(TRUTH_VERSION);
    h.mesh(&scene.mesh);
    h.u64(scene.mm_per_unit.to_bits() as u64);
    let m = &scene.material;
    for t in [&m.albedo, &m.normal, &m.specular, &m.exponent, &m.kernel_size_map] {
        h.texture(t);
    }
    // Debug prints floats exactly (shortest round-trip), so these strings are faithful keys.
    h.bytes(
        format!(
            "{:?}{:?}{:?}{:?}{:?}{:?}{:?}",
            m.exponent_range, m.specular_scale, m.rim, m.f0, m.transmittance, scene.exposure, scene.output
        )
        .as_bytes(),
    );
    h.bytes(format!("{:?}{:?}", scene.lights, scene.camera).as_bytes());
    for c in &scene.translucent {
        h.mesh(&c.mesh);
        h.bytes(format!("{:?}{:?}", c.color, c.opacity).as_bytes());
    }
    h.u64(settings.spacing.to_bits());
    h.0 .0
}

/// Where cached truths live: [`dermis::cache::dir`]`("truth")`.
pub fn cache_dir() -> PathBuf {
    dermis::cache::dir("truth")
}

const MAGIC: &[u8; 8] = b"DRMTRTH2";

fn encode_truth(t: &Truth) -> Vec<u8> {
    let mut b = Vec::with_capacity(16 + t.skin.len() * 45);
    b.extend_from_slice(MAGIC);
    b.extend_from_slice(&t.width.to_le_bytes());
    b.extend_from_slice(&t.height.to_le_bytes());
    b.extend_from_slice(&t.seconds.to_le_bytes());
    b.extend(t.skin.iter().map(|s| *s as u8));
    for v in [&t.diffuse, &t.full, &t.albedo] {
        b.extend_from_slice(bytemuck::cast_slice(v));
    }
    b.extend_from_slice(bytemuck::cast_slice(&t.uv));
    b.extend_from_slice(&t.key_lit);
    b
}

fn decode_truth(b: &[u8]) -> Option<Truth> {
    let rest = b.strip_prefix(MAGIC)?;
    let w = u32::from_le_bytes(rest.get(0..4)?.try_into().ok()?);
    let h = u32::from_le_bytes(rest.get(4..8)?.try_into().ok()?);
    let seconds = f64::from_le_bytes(rest.get(8..16)?.try_into().ok()?);
    let n = (w as usize).checked_mul(h as usize)?;
    let body = &rest[16..];
    if body.len() != n * (1 + 36 + 8 + 1) {
        return None;
    }
    let skin = body[..n].iter().map(|v| *v != 0).collect();
    let mut at = n;
    let mut rgb = || {
        let v: Vec<[f32; 3]> = bytemuck::pod_collect_to_vec(&body[at..at + n * 12]);
        at += n * 12;
        v
    };
    let (diffuse, full, albedo) = (rgb(), rgb(), rgb());
    let uv: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&body[at..at + n * 8]);
    let key_lit = body[at + n * 8..].to_vec();
    Some(Truth { width: w, height: h, skin, diffuse, full, albedo, uv, key_lit, seconds })
}

/// The truth of `scene` if the cache holds it (nothing is computed).
pub fn cached(scene: &Scene, settings: &TruthSettings) -> Option<Truth> {
    let path = cache_dir().join(format!("{:016x}.truth", scene_hash(scene, settings)));
    dermis::cache::read_entry(&path).and_then(|b| decode_truth(&b))
}

/// The cached truth of `scene`, or a fresh one (then cached). Returns it and whether it
/// came from the cache.
pub fn render_cached(
    scene: &Scene,
    settings: &TruthSettings,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Truth, bool)> {
    let path = cache_dir().join(format!("{:016x}.truth", scene_hash(scene, settings)));
    if let Some(t) = dermis::cache::read_entry(&path).and_then(|b| decode_truth(&b)) {
        return Ok((t, true));
    }
    let t = render(scene, settings, progress)?;
    // The cache is an optimisation: failing to write it is not an error.
    let _ = dermis::cache::write_entry(&path, &encode_truth(&t));
    Ok((t, false))
}

/// Tone-mapped sRGB bytes (RGB8) of `rgb` at `exposure`; pixels without skin get `bg`.
pub fn encode_rgb8(t: &Truth, rgb: &[[f32; 3]], exposure: f64, bg: [u8; 3]) -> Vec<u8> {
    let q = |v: f64| dermis::color::unorm8(v as f32);
    rgb.iter()
        .zip(&t.skin)
        .flat_map(|(c, skin)| {
            if *skin {
                encode(glam::DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64), exposure).map(q)
            } else {
                bg
            }
        })
        .collect()
}

/// Writes `truth_diffuse.exr`, `truth_full.exr` (linear) and their tone-mapped PNGs into
/// `dir`; returns the names.
pub fn save(t: &Truth, dir: &Path, exposure: f64, bg: [u8; 3]) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Io { path: dir.to_path_buf(), source: e })?;
    let mut names = vec![];
    for (name, img) in [("diffuse", &t.diffuse), ("full", &t.full)] {
        let exr = format!("truth_{name}.exr");
        save_exr_atomic(&dir.join(&exr), t.width, t.height, img)?;
        let png = format!("truth_{name}.png");
        save_png_atomic(
            &dir.join(&png),
            t.width,
            t.height,
            image::ColorType::Rgb8,
            &encode_rgb8(t, img, exposure, bg),
        )?;
        names.extend([exr, png]);
    }
    Ok(names)
}

/// Writes linear RGB floats (`w`×`h`, top row first) as an OpenEXR image, atomically.
pub fn save_exr_atomic(path: &Path, w: u32, h: u32, rgb: &[[f32; 3]]) -> Result<()> {
    let flat: Vec<f32> = rgb.iter().flatten().copied().collect();
    let img = image::Rgb32FImage::from_raw(w, h, flat)
        .ok_or_else(|| Error::invalid("exr", format!("{} pixels for a {w}×{h} image", rgb.len())))?;
    save_atomic(path, |tmp| img.save_with_format(tmp, image::ImageFormat::OpenExr))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cache_round_trip() {
        let t = Truth {
            width: 2,
            height: 1,
            skin: vec![true, false],
            diffuse: vec![[1.0, 2.0, 3.0], [0.0; 3]],
            full: vec![[4.0, 5.0, 6.0], [0.0; 3]],
            albedo: vec![[0.5; 3], [0.0; 3]],
            uv: vec![[0.25, 0.75], [0.0; 2]],
            key_lit: vec![2, 0],
            seconds: 1.5,
        };
        let b = encode_truth(&t);
        let r = decode_truth(&b).expect("decodes");
        assert_eq!((r.width, r.height, r.skin.clone(), r.seconds), (2, 1, vec![true, false], 1.5));
        assert_eq!((r.diffuse, r.full, r.albedo, r.uv, r.key_lit), (t.diffuse, t.full, t.albedo, t.uv, t.key_lit));
        assert!(decode_truth(&b[..b.len() - 1]).is_none());
    }
}
