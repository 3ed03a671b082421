//! Image files dermis writes: PNGs and linear OpenEXR images, each written through a
//! temporary file in the same folder and then renamed, so that an existing file is never
//! left half-written (an interrupted `dermis truth` leaves no partial image).

use std::path::Path;

use crate::error::{Error, Result};

fn atomic(path: &Path, write: impl FnOnce(&Path) -> std::result::Result<(), image::ImageError>) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    // The temporary keeps the extension: `image` picks the encoder from it.
    let tmp = dir.join(format!(".tmp-{}-{name}", std::process::id()));
    write(&tmp).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::asset(path, e)
    })?;
    std::fs::rename(&tmp, path).map_err(|e| Error::Io { path: path.to_path_buf(), source: e })
}

/// Writes a PNG atomically.
pub fn save_png_atomic(path: &Path, w: u32, h: u32, ct: image::ColorType, px: &[u8]) -> Result<()> {
    atomic(path, |tmp| image::save_buffer_with_format(tmp, px, w, h, ct, image::ImageFormat::Png))
}

/// Writes linear RGB floats (`w`×`h`, top row first) as an OpenEXR image, atomically.
pub fn save_exr_atomic(path: &Path, w: u32, h: u32, rgb: &[[f32; 3]]) -> Result<()> {
    let flat: Vec<f32> = rgb.iter().flatten().copied().collect();
    let img = image::Rgb32FImage::from_raw(w, h, flat)
        .ok_or_else(|| Error::invalid("exr", format!("{} pixels for a {w}×{h} image", rgb.len())))?;
    atomic(path, |tmp| img.save_with_format(tmp, image::ImageFormat::OpenExr))
}
