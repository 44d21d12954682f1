//! The validation layer's messages, collected so a render can fail on them.

use ash::vk;
use std::ffi::{c_void, CStr};
use std::sync::Mutex;

/// Warning and error messages reported through `VK_EXT_debug_utils`.
#[derive(Default)]
pub(crate) struct MessageLog {
    messages: Mutex<Vec<String>>,
}

impl MessageLog {
    /// Takes every message logged since the last call.
    pub fn take(&self) -> Vec<String> {
        match self.messages.lock() {
            Ok(mut m) => std::mem::take(&mut *m),
            Err(poisoned) => std::mem::take(&mut *poisoned.into_inner()),
        }
    }

    fn push(&self, message: String) {
        match self.messages.lock() {
            Ok(mut m) => m.push(message),
            Err(poisoned) => poisoned.into_inner().push(message),
        }
    }
}

/// The messenger's callback. `user_data` is the `MessageLog` owned (through an `Arc`) by the
/// instance wrapper, which outlives every messenger that points at it.
pub(crate) unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user_data.is_null() {
        return vk::FALSE;
    }
    // SAFETY: the loader passes a valid callback-data struct for the duration of the call.
    let data = unsafe { &*data };
    let text = if data.p_message.is_null() {
        String::from("(no message)")
    } else {
        // SAFETY: p_message is a NUL-terminated string valid for the duration of the call.
        unsafe { CStr::from_ptr(data.p_message) }
            .to_string_lossy()
            .into_owned()
    };
    // Printed as they come (the object tracker reports leaks at vkDestroyDevice, after the
    // last render could fail on them) and collected for Error::Validation.
    let line = format!("[{severity:?} {types:?}] {text}");
    eprintln!("sheen: vulkan: {line}");
    // SAFETY: user_data is the MessageLog the instance keeps alive (see above).
    let log = unsafe { &*(user_data as *const MessageLog) };
    log.push(line);
    vk::FALSE
}
