//! The `fault-injection` feature: make the Nth GPU allocation fail as out of device memory,
//! or the Nth submit report a lost device, so that tests can walk every failure path.
//!
//! `DERMIS_FAIL_ALLOCATION=N` (read when the `Context` is made) fails the Nth allocation
//! request counted from the context's creation, through dermis's own allocator or a host's;
//! `DERMIS_LOSE_DEVICE=N` the Nth submit. [`Context::fail_allocation`] and
//! [`Context::lose_device_at_submit`] arm the same from the next request on, for tests that
//! walk N in one process. Each armed failure fires once. Without the feature none of this is
//! compiled.

use std::sync::atomic::{AtomicU64, Ordering};

use super::Context;

/// The counters and the armed failures (0: none).
#[derive(Default)]
pub(crate) struct Faults {
    allocations: AtomicU64,
    fail_allocation: AtomicU64,
    submits: AtomicU64,
    fail_submit: AtomicU64,
}

fn env(name: &str) -> u64 {
    std::env::var(name).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(0)
}

/// Counts one event and says whether the armed failure fires on it (once).
fn fires(count: &AtomicU64, armed: &AtomicU64) -> bool {
    let n = count.fetch_add(1, Ordering::SeqCst) + 1;
    armed.compare_exchange(n, 0, Ordering::SeqCst, Ordering::SeqCst).is_ok()
}

impl Faults {
    pub(crate) fn from_env() -> Faults {
        let f = Faults::default();
        f.fail_allocation.store(env("DERMIS_FAIL_ALLOCATION"), Ordering::SeqCst);
        f.fail_submit.store(env("DERMIS_LOSE_DEVICE"), Ordering::SeqCst);
        f
    }

    /// Counts an allocation request; true if it is to fail.
    pub(crate) fn allocation_fails(&self) -> bool {
        fires(&self.allocations, &self.fail_allocation)
    }

    /// Counts a submit; true if it is to report a lost device.
    pub(crate) fn submit_fails(&self) -> bool {
        fires(&self.submits, &self.fail_submit)
    }
}

impl Context {
    /// GPU allocation requests since the context was made (failed ones included).
    pub fn allocation_requests(&self) -> u64 {
        self.0.faults.allocations.load(Ordering::SeqCst)
    }

    /// Submits since the context was made.
    pub fn submits(&self) -> u64 {
        self.0.faults.submits.load(Ordering::SeqCst)
    }

    /// Makes the `n`th allocation request from now (1: the next) fail as out of device
    /// memory; 0 disarms it.
    pub fn fail_allocation(&self, n: u64) {
        let at = if n == 0 { 0 } else { self.allocation_requests() + n };
        self.0.faults.fail_allocation.store(at, Ordering::SeqCst);
    }

    /// Makes the `n`th submit from now (1: the next) report [`crate::Error::DeviceLost`]
    /// without submitting; 0 disarms it.
    pub fn lose_device_at_submit(&self, n: u64) {
        let at = if n == 0 { 0 } else { self.submits() + n };
        self.0.faults.fail_submit.store(at, Ordering::SeqCst);
    }
}
