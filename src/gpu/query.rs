//! Timestamp queries.

use ash::vk;

use super::Context;
use crate::error::{Result, VkResultExt};

/// A pool of timestamp queries.
pub struct TimestampPool {
    ctx: Context,
    pub(crate) raw: vk::QueryPool,
    // Read-only outside the crate ([`TimestampPool::count`]): query indices are checked
    // against it.
    pub(crate) count: u32,
    /// Nanoseconds per tick.
    pub period_ns: f64,
}

impl TimestampPool {
    /// Creates `count` timestamp queries.
    pub fn new(ctx: &Context, name: &str, count: u32) -> Result<Self> {
        let info = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(count);
        // SAFETY: valid device and create info.
        let raw = unsafe { ctx.device().create_query_pool(&info, None) }.vk("vkCreateQueryPool")?;
        ctx.name(raw, name);
        Ok(TimestampPool { ctx: ctx.clone(), raw, count, period_ns: ctx.properties().limits.timestamp_period as f64 })
    }

    /// Number of queries.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Panics unless queries `first..first + n` are in the pool.
    pub(crate) fn check_range(&self, first: u32, n: u32) {
        assert!(
            first.checked_add(n).is_some_and(|end| end <= self.count),
            "queries {first}..{first}+{n} outside a pool of {}",
            self.count
        );
    }

    /// Reads `n` results starting at `first`, waiting until they are available. Call only
    /// after the submission that wrote them has completed (or is about to). Panics if the
    /// range is outside the pool.
    pub fn read(&self, first: u32, n: u32) -> Result<Vec<u64>> {
        self.check_range(first, n);
        let mut out = vec![0u64; n as usize];
        // SAFETY: the range is within the pool (checked above); WAIT makes the driver block
        // until the queries are written.
        unsafe {
            self.ctx.device().get_query_pool_results(
                self.raw,
                first,
                &mut out,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .vk("vkGetQueryPoolResults")?;
        Ok(out)
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        // SAFETY: see the resource ownership rule.
        unsafe { self.ctx.device().destroy_query_pool(self.raw, None) };
    }
}
