//! The validation gate: a debug-utils messenger that records every warning and error.

use std::ffi::{c_void, CStr};
use std::sync::Mutex;

use ash::vk;

/// Every validation-layer (and other debug-utils) warning or error seen since the
/// last [`ValidationLog::take`]. Shared between the messenger callback and the caller.
#[derive(Debug, Default)]
pub struct ValidationLog {
    messages: Mutex<Vec<String>>,
}

impl ValidationLog {
    /// Removes and returns every message recorded so far.
    pub fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.messages.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// How many messages are waiting.
    pub fn len(&self) -> usize {
        self.messages.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    /// True when no message is waiting.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub(crate) fn push(&self, msg: String) {
        self.messages.lock().unwrap_or_else(|e| e.into_inner()).push(msg);
    }
}

/// Messenger callback: records the message in the [`ValidationLog`] behind `user_data`.
///
/// # Safety
/// Called by the Vulkan loader only: `data` must point to valid callback data for the
/// duration of the call, and `user_data` to a `ValidationLog` that outlives the messenger
/// (the context destroys the messenger before dropping its log).
pub(super) unsafe extern "system" fn messenger_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the loader passes valid callback data for the duration of the call, and
    // `user_data` is the `ValidationLog` owned by the context, destroyed after the messenger.
    let (data, log) = unsafe { (&*data, &*(user_data as *const ValidationLog)) };
    let text = |p: *const std::ffi::c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: non-null strings from the layer are NUL-terminated.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let msg = format!("[{severity:?} {kind:?}] {}: {}", text(data.p_message_id_name), text(data.p_message));
    log::warn!("{msg}");
    log.push(msg);
    vk::FALSE
}

/// Whether `DERMIS_VALIDATION` asks for the Khronos validation layer.
pub fn validation_requested() -> bool {
    matches!(std::env::var("DERMIS_VALIDATION").as_deref(), Ok("1") | Ok("true") | Ok("on"))
}
