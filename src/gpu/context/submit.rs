//! Submitting: the queue lock, one-shot submits that wait, and waiting for the device.

use ash::vk;

use super::Context;
use crate::error::{Result, VkResultExt};

/// The command pool, command buffer and fence of [`Context::one_shot`] (buffer and fence
/// made on first use).
pub(crate) struct OneShot {
    pub(super) pool: vk::CommandPool,
    pub(super) cb: vk::CommandBuffer,
    pub(super) fence: vk::Fence,
}

impl Context {
    /// Holds the queue for a submit or present of code inside `src/gpu` (one-shots may
    /// submit from another thread).
    pub(crate) fn lock_queue(&self) -> std::sync::MutexGuard<'_, ()> {
        self.0.queue_lock.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Submits one command buffer recorded by `record` and waits for it.
    /// For uploads, readbacks and tests; frames are recorded into caller-owned buffers.
    ///
    /// One command buffer and one fence serve every call, reset and reused: allocating a
    /// command buffer and creating a fence per call grew the process by about 3 KB a call
    /// under the validation layer, though both were freed (tests/soak.rs).
    pub fn one_shot<R>(&self, record: impl FnOnce(&crate::gpu::Cmd<'_>) -> Result<R>) -> Result<R> {
        let d = self.device();
        let mut one = self.0.one_shot.lock().unwrap_or_else(|e| e.into_inner());
        if one.cb == vk::CommandBuffer::null() {
            let info = vk::CommandBufferAllocateInfo::default()
                .command_pool(one.pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            // SAFETY: the pool is ours and externally synchronised by the mutex held here.
            one.cb = unsafe { d.allocate_command_buffers(&info) }.vk("vkAllocateCommandBuffers")?[0];
            self.name(one.cb, "dermis.one_shot");
        }
        if one.fence == vk::Fence::null() {
            // SAFETY: plain create info, no pointers.
            one.fence = unsafe { d.create_fence(&vk::FenceCreateInfo::default(), None) }.vk("vkCreateFence")?;
            self.name(one.fence, "dermis.one_shot");
        }
        let (cb, fence) = (one.cb, one.fence);
        let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the buffer is not pending (every call waits for its fence, or for the
        // device, before returning), and its pool allows resetting it by beginning it.
        unsafe { d.begin_command_buffer(cb, &begin) }.vk("vkBeginCommandBuffer")?;
        let cmd = crate::gpu::Cmd { ctx: self, raw: cb };
        let out = record(&cmd).and_then(|o| {
            // SAFETY: the buffer is recording; the fence is unsignalled (reset after each wait).
            unsafe { d.end_command_buffer(cb) }.vk("vkEndCommandBuffer")?;
            let cbs = [vk::CommandBufferSubmitInfo::default().command_buffer(cb)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cbs)];
            {
                #[cfg(feature = "fault-injection")]
                if self.0.faults.submit_fails() {
                    return Err(crate::error::Error::DeviceLost { call: "vkQueueSubmit2 (injected)" });
                }
                let _q = self.lock_queue();
                // SAFETY: the queue lock is held; `submit` points to locals alive for the call.
                unsafe { d.queue_submit2(self.0.queue, &submit, fence) }.vk("vkQueueSubmit2")?;
            }
            // SAFETY: the fence is ours and was submitted above.
            let waited = unsafe { d.wait_for_fences(&[fence], true, u64::MAX) }.vk("vkWaitForFences");
            // SAFETY: the fence is signalled (or the wait failed and the device is idled below).
            let reset = unsafe { d.reset_fences(&[fence]) }.vk("vkResetFences");
            waited.and(reset).map(|_| o)
        });
        if out.is_err() {
            // Make sure nothing recorded is still executing before the buffer is reused.
            // SAFETY: plain device call; errors here leave nothing else to undo.
            let _ = unsafe { d.device_wait_idle() };
            // SAFETY: the device is idle, so the fence is in no pending submission.
            let _ = unsafe { d.reset_fences(&[fence]) };
        }
        out
    }

    /// Waits until the device is idle (shutdown and tests only; never per frame).
    pub fn wait_idle(&self) -> Result<()> {
        let _q = self.lock_queue();
        // SAFETY: the queue lock is held, so no submit races this.
        unsafe { self.device().device_wait_idle() }.vk("vkDeviceWaitIdle")
    }
}
