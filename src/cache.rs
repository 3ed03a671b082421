//! dermis's on-disk caches (the ground truth, the diffusion atlas, the geometry bakes): where
//! they live, the hash that keys them, and the envelope every entry is written in
//! ([`write_entry`], [`read_entry`]): a header with the payload's length and checksum, so that
//! a truncated or corrupt file is detected and recomputed, never trusted.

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

/// The first bytes of every cache entry.
const ENTRY_MAGIC: &[u8; 8] = b"dermis\x01C";

/// Writes `payload` as a cache entry at `path`, atomically: eight magic bytes, the payload's
/// length (u64 LE), its FNV-1a (u64 LE), then the payload.
pub fn write_entry(path: &Path, payload: &[u8]) -> Result<()> {
    let mut h = Fnv::default();
    h.bytes(payload);
    let mut bytes = Vec::with_capacity(24 + payload.len());
    bytes.extend_from_slice(ENTRY_MAGIC);
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&h.0.to_le_bytes());
    bytes.extend_from_slice(payload);
    write_atomic(path, &bytes)
}

/// The payload of the cache entry at `path`: `None` where there is none, or where the file is
/// truncated, longer than it says, or fails its checksum (that is logged; the caller then
/// recomputes and writes the entry anew).
pub fn read_entry(path: &Path) -> Option<Vec<u8>> {
    let bytes = std::fs::read(path).ok()?;
    let payload = check_entry(&bytes);
    if payload.is_none() {
        log::warn!("{}: a damaged cache entry (truncated or corrupt): recomputing it", path.display());
    }
    payload.map(<[u8]>::to_vec)
}

/// The value cached at `path`: its entry, decoded; or, where there is none or it does not
/// decode, `make`'s, written there as `encode` gives it. The cache is an optimisation: failing
/// to write the entry is not an error.
pub fn read_or_make<T>(
    path: &Path,
    decode: impl FnOnce(Vec<u8>) -> Option<T>,
    make: impl FnOnce() -> T,
    encode: impl FnOnce(&T) -> Vec<u8>,
) -> T {
    if let Some(value) = read_entry(path).and_then(decode) {
        return value;
    }
    let value = make();
    let _ = write_entry(path, &encode(&value));
    value
}

fn check_entry(bytes: &[u8]) -> Option<&[u8]> {
    let rest = bytes.strip_prefix(ENTRY_MAGIC)?;
    let len = u64::from_le_bytes(rest.get(..8)?.try_into().ok()?);
    let sum = u64::from_le_bytes(rest.get(8..16)?.try_into().ok()?);
    let payload = &rest[16..];
    if payload.len() as u64 != len {
        return None;
    }
    let mut h = Fnv::default();
    h.bytes(payload);
    (h.0 == sum).then_some(payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_entries_read_back_and_damaged_ones_are_refused() {
        let dir = std::env::temp_dir().join(format!("dermis-cache-test-{}", std::process::id()));
        let p = dir.join("e.bin");
        let payload: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        write_entry(&p, &payload).unwrap();
        assert_eq!(read_entry(&p).as_deref(), Some(&payload[..]));
        let whole = std::fs::read(&p).unwrap();
        // Truncated anywhere, one byte flipped anywhere, one byte too many: refused.
        for cut in [0, 5, 8, 20, 24, whole.len() / 2, whole.len() - 1] {
            std::fs::write(&p, &whole[..cut]).unwrap();
            assert_eq!(read_entry(&p), None, "cut at {cut}");
        }
        for at in [0, 9, 17, 24, whole.len() / 2, whole.len() - 1] {
            let mut b = whole.clone();
            b[at] ^= 0x10;
            std::fs::write(&p, &b).unwrap();
            assert_eq!(read_entry(&p), None, "flipped byte {at}");
        }
        let mut longer = whole.clone();
        longer.push(0);
        std::fs::write(&p, &longer).unwrap();
        assert_eq!(read_entry(&p), None);
        assert_eq!(read_entry(&dir.join("missing")), None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
