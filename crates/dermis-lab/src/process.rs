//! Facts about this process that long runs report: its resident set.

/// This process's resident set in bytes, from `VmRSS` in /proc/self/status (Linux); `None`
/// where that file does not exist or has no such line.
pub fn resident_set_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kib =
        status.lines().find_map(|l| l.strip_prefix("VmRSS:"))?.trim().strip_suffix("kB")?.trim().parse::<u64>().ok()?;
    Some(kib * 1024)
}
