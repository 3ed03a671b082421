//! Device memory through gpu-allocator: every allocation named, counted while live, and
//! reported when the context goes.

use std::sync::atomic::Ordering;

use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc};

use super::{AllocatorSlot, Context};
use crate::error::{Error, Result};

impl Context {
    /// Allocates memory through gpu-allocator, recording the allocation as live.
    pub(crate) fn allocate(&self, desc: &AllocationCreateDesc<'_>) -> Result<(u64, Allocation)> {
        #[cfg(feature = "fault-injection")]
        if self.0.faults.allocation_fails() {
            let source = gpu_allocator::AllocationError::OutOfMemory;
            return Err(Error::Alloc { name: format!("{} (injected)", desc.name), source });
        }
        let r = match &self.0.allocator {
            AllocatorSlot::Owned(m) => {
                let mut g = m.lock().unwrap_or_else(|e| e.into_inner());
                g.as_mut().expect("allocator alive while context lives").allocate(desc)
            }
            AllocatorSlot::Host(a) => a.lock().unwrap_or_else(|e| e.into_inner()).allocate(desc),
        };
        let a = r.map_err(|e| Error::Alloc { name: desc.name.to_string(), source: e })?;
        let id = self.0.next_id.fetch_add(1, Ordering::Relaxed);
        self.0
            .live
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(id, (desc.name.to_string(), desc.requirements.size));
        Ok((id, a))
    }

    /// Frees an allocation made by [`Context::allocate`].
    pub(crate) fn free(&self, id: u64, allocation: Allocation) {
        let r = match &self.0.allocator {
            AllocatorSlot::Owned(m) => {
                let mut g = m.lock().unwrap_or_else(|e| e.into_inner());
                g.as_mut().expect("allocator alive while context lives").free(allocation)
            }
            AllocatorSlot::Host(a) => a.lock().unwrap_or_else(|e| e.into_inner()).free(allocation),
        };
        if let Err(e) = r {
            log::error!("freeing GPU allocation failed: {e}");
        }
        self.0.live.lock().unwrap_or_else(|e| e.into_inner()).remove(&id);
    }

    /// Names of dermis's live GPU allocations. Empty after every dermis object is dropped.
    pub fn live_allocations(&self) -> Vec<String> {
        self.0.live.lock().unwrap_or_else(|e| e.into_inner()).values().map(|(n, _)| n.clone()).collect()
    }

    /// Bytes dermis's live GPU allocations asked for (their memory requirements' sizes),
    /// with either allocator. Unlike [`Context::allocated_bytes`] it leaves out the padding
    /// gpu-allocator puts before an allocation to align it, which depends on where the
    /// allocation landed: the same set of allocations made in another order can report a
    /// few bytes more or less there, and the same here.
    pub fn live_bytes(&self) -> u64 {
        self.0.live.lock().unwrap_or_else(|e| e.into_inner()).values().map(|(_, b)| b).sum()
    }

    /// Bytes dermis has allocated right now, from gpu-allocator's report (own allocator only).
    pub fn allocated_bytes(&self) -> Option<u64> {
        match &self.0.allocator {
            AllocatorSlot::Owned(m) => {
                m.lock().unwrap_or_else(|e| e.into_inner()).as_ref().map(|a| a.generate_report().total_allocated_bytes)
            }
            AllocatorSlot::Host(_) => None,
        }
    }
}
