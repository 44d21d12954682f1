//! Turning `VkResult`s into [`Error`]s that name the call.

use crate::{Error, Result};
use ash::vk;

/// `.ctx("vkCreateFence")?` on any ash result.
pub(crate) trait VkResultExt<T> {
    /// Maps a failed `VkResult` to [`Error::Vulkan`] naming `call`.
    fn ctx(self, call: &'static str) -> Result<T>;
}

impl<T> VkResultExt<T> for std::result::Result<T, vk::Result> {
    fn ctx(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vulkan {
            call,
            result: result.into(),
        })
    }
}

impl From<vk::Result> for crate::VkCode {
    fn from(r: vk::Result) -> Self {
        crate::VkCode::from_raw(r.as_raw())
    }
}

/// Maps gpu-allocator's errors, which are about memory, not about a Vulkan call.
pub(crate) fn allocation(what: &str, e: gpu_allocator::AllocationError) -> Error {
    Error::Allocation {
        what: what.to_string(),
        message: e.to_string(),
    }
}
