//! dermis's on-disk caches (the ground truth, the diffusion atlas): where they live and the
//! hash that keys them.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// FNV-1a, 64-bit: stable across Rust releases and machines, unlike `DefaultHasher`, so a
/// cache key means the same thing tomorrow.
#[derive(Clone, Copy, Debug)]
pub struct Fnv(pub u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    /// Hashes bytes in.
    pub fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= x as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }

    /// Hashes a u64 in (little-endian).
    pub fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
}

/// The folder of one cache: `$DERMIS_CACHE_DIR`, else `$XDG_CACHE_HOME/dermis`, else
/// `~/.cache/dermis`, else the system's temporary folder; then `kind`.
pub fn dir(kind: &str) -> PathBuf {
    let base = std::env::var_os("DERMIS_CACHE_DIR")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("XDG_CACHE_HOME").map(|p| PathBuf::from(p).join("dermis")))
        .or_else(|| std::env::var_os("HOME").map(|p| PathBuf::from(p).join(".cache/dermis")))
        .unwrap_or_else(|| std::env::temp_dir().join("dermis"));
    base.join(kind)
}

/// Writes a cache entry atomically (a temporary file renamed into place), so that an
/// interrupted run never leaves a half-written entry.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |e| Error::Io { path: path.to_path_buf(), source: e };
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(io)?;
    }
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| Error::Io { path: tmp.clone(), source: e })?;
    std::fs::rename(&tmp, path).map_err(io)
}
