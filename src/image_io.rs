//! Image files dermis writes (PNGs; the lab adds linear OpenEXR), each written through a
//! temporary file in the same folder and then renamed, so that an existing file is never
//! left half-written (an interrupted `dermis truth` leaves no partial image).

use std::path::Path;

use crate::error::{Error, Result};

/// Writes `path` through a temporary file beside it (same extension, so that `image` picks
/// the encoder from it), then renames it over `path`.
pub fn save_atomic(path: &Path, write: impl FnOnce(&Path) -> std::result::Result<(), image::ImageError>) -> Result<()> {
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
    save_atomic(path, |tmp| image::save_buffer_with_format(tmp, px, w, h, ct, image::ImageFormat::Png))
}
