//! The one error type of dermis.

use std::path::PathBuf;

use ash::vk;

/// Everything that can go wrong in dermis. Loaders name the file and the problem;
/// Vulkan failures name the call.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The Vulkan loader could not be opened.
    #[error("cannot load Vulkan: {0}")]
    Loader(String),
    /// A Vulkan call returned an error code.
    #[error("{call} failed: {result}")]
    Vk {
        /// The Vulkan entry point.
        call: &'static str,
        /// What it returned.
        result: vk::Result,
    },
    /// No physical device qualified; the message lists why each was rejected.
    #[error("no usable Vulkan device: {0}")]
    NoDevice(String),
    /// The device was lost (`VK_ERROR_DEVICE_LOST`: a driver reset, a hang, a removed GPU).
    /// Nothing recorded since can be trusted and no further submit will run. What the host
    /// does: drop its `Renderer`s and then the `Context` (both are safe to drop; they wait for
    /// nothing on a lost device), recreate its own device (or have dermis make one), then a
    /// new `Context` and new renderers. Scenes are CPU data and stay valid.
    #[error("the Vulkan device was lost in {call}: drop the renderers and the context, recreate the device")]
    DeviceLost {
        /// The Vulkan entry point that reported it.
        call: &'static str,
    },
    /// The device lacks an extension or feature dermis needs.
    #[error("device does not support {0}")]
    Unsupported(String),
    /// gpu-allocator refused an allocation (out of device memory, among others). Whatever
    /// the call that failed had allocated is freed again before it returns.
    #[error("GPU memory allocation '{name}' failed: {source}")]
    Alloc {
        /// The allocation's name.
        name: String,
        /// The allocator's error.
        source: gpu_allocator::AllocationError,
    },
    /// A file (mesh, texture, scene) could not be read or is malformed.
    #[error("{}: {msg}", path.display())]
    Asset {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        msg: String,
    },
    /// A parameter is out of range.
    #[error("invalid {what}: {msg}")]
    Invalid {
        /// The parameter.
        what: &'static str,
        /// Why.
        msg: String,
    },
    /// Writing an output failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// dermis's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A malformed or unreadable asset.
    pub fn asset(path: impl Into<PathBuf>, msg: impl std::fmt::Display) -> Self {
        Error::Asset { path: path.into(), msg: msg.to_string() }
    }
    /// An out-of-range parameter.
    pub fn invalid(what: &'static str, msg: impl std::fmt::Display) -> Self {
        Error::Invalid { what, msg: msg.to_string() }
    }
}

/// Attaches the Vulkan entry point's name to a `vk::Result`.
pub(crate) trait VkResultExt<T> {
    fn vk(self, call: &'static str) -> Result<T>;
}

impl<T> VkResultExt<T> for Result<T, vk::Result> {
    fn vk(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::from_vk(call, result))
    }
}

impl Error {
    /// A Vulkan call's error: [`Error::DeviceLost`] for `VK_ERROR_DEVICE_LOST`, else
    /// [`Error::Vk`].
    pub(crate) fn from_vk(call: &'static str, result: vk::Result) -> Error {
        match result {
            vk::Result::ERROR_DEVICE_LOST => Error::DeviceLost { call },
            result => Error::Vk { call, result },
        }
    }
}
