//! The one error type of the library.
//!
//! Every failure a user can cause or meet names what was at fault — the file, the key, the
//! value, or the Vulkan call — in a single line, so the binary can print it as is.

use std::path::PathBuf;

/// Everything that can go wrong in sheen.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file (or scene built in code) is malformed or out of range.
    #[error("{}{}: {message}", file_label(.file), line_label(*.line, *.column))]
    Scene {
        /// The scene file, when the scene came from one.
        file: Option<PathBuf>,
        /// 1-based line of the offending text, when known.
        line: Option<usize>,
        /// 1-based column, when known.
        column: Option<usize>,
        /// What is wrong, naming the key and value.
        message: String,
    },
    /// A Wavefront OBJ file could not be used.
    #[error("{}: {message}", .path.display())]
    Obj {
        /// The OBJ file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// An image could not be decoded or encoded.
    #[error("{}: {message}", .path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// No usable Vulkan device was found.
    #[error("{0}")]
    NoDevice(String),
    /// The device lacks something sheen needs.
    #[error("{0}")]
    MissingFeature(String),
    /// A Vulkan call failed.
    #[error("{call} failed: {result}{}", hint(.result.0))]
    Vulkan {
        /// The Vulkan entry point that failed.
        call: &'static str,
        /// Its result code.
        result: VkCode,
    },
    /// The Vulkan loader itself could not be loaded.
    #[error("cannot load the Vulkan loader ({0}); install it with `apt-get install libvulkan1 mesa-vulkan-drivers`")]
    Loader(String),
    /// gpu-allocator refused an allocation.
    #[error(
        "GPU memory allocation for {what} failed: {message}; lower the resolution or the mesh size"
    )]
    Allocation {
        /// What was being allocated.
        what: String,
        /// gpu-allocator's message.
        message: String,
    },
    /// The validation layer reported problems (only when validation is on).
    #[error("Vulkan validation reported {} message(s); first: {}", .0.len(), .0.first().map(String::as_str).unwrap_or(""))]
    Validation(Vec<String>),
    /// A request that makes no sense for the chosen backend or inputs.
    #[error("{0}")]
    Usage(String),
}

/// A `VkResult` code, kept opaque so that no ash type appears in the library's API.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct VkCode(ash::vk::Result);

impl VkCode {
    /// The raw `VkResult` value (e.g. -2 for `VK_ERROR_OUT_OF_DEVICE_MEMORY`).
    pub fn as_raw(self) -> i32 {
        self.0.as_raw()
    }
}

impl From<ash::vk::Result> for VkCode {
    fn from(r: ash::vk::Result) -> Self {
        VkCode(r)
    }
}

impl std::fmt::Display for VkCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(&self.0, f)
    }
}

impl std::fmt::Debug for VkCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(&self.0, f)
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

fn file_label(file: &Option<PathBuf>) -> String {
    match file {
        Some(p) => p.display().to_string(),
        None => "scene".to_string(),
    }
}

fn line_label(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

fn hint(result: ash::vk::Result) -> &'static str {
    use ash::vk::Result as R;
    match result {
        R::ERROR_OUT_OF_DEVICE_MEMORY | R::ERROR_OUT_OF_HOST_MEMORY => {
            " (out of memory: lower the resolution, msaa or mesh size)"
        }
        R::ERROR_DEVICE_LOST => " (the device was lost: the driver crashed or reset; try again, or pick another device with --device)",
        R::ERROR_INITIALIZATION_FAILED | R::ERROR_INCOMPATIBLE_DRIVER => {
            " (no working Vulkan driver: install mesa-vulkan-drivers, or pick another device with --device)"
        }
        R::ERROR_LAYER_NOT_PRESENT => " (install vulkan-validationlayers, or run without --validate)",
        _ => "",
    }
}

impl Error {
    /// A scene error without a known position.
    pub fn scene(file: Option<PathBuf>, message: impl Into<String>) -> Self {
        Error::Scene {
            file,
            line: None,
            column: None,
            message: message.into(),
        }
    }

    /// An I/O error on a path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ash::vk::Result as R;

    #[test]
    fn vulkan_failures_say_what_to_do() {
        let msg = |result: R| {
            Error::Vulkan {
                call: "vkAllocateMemory",
                result: result.into(),
            }
            .to_string()
        };
        assert!(msg(R::ERROR_OUT_OF_DEVICE_MEMORY).contains("lower the resolution"));
        assert!(msg(R::ERROR_OUT_OF_HOST_MEMORY).contains("lower the resolution"));
        assert!(msg(R::ERROR_DEVICE_LOST).contains("--device"));
        assert!(msg(R::ERROR_INCOMPATIBLE_DRIVER).contains("mesa-vulkan-drivers"));
        assert!(msg(R::ERROR_DEVICE_LOST).starts_with("vkAllocateMemory failed: "));
        let alloc = Error::Allocation {
            what: "colour target".into(),
            message: "out of memory".into(),
        };
        assert!(alloc.to_string().contains("lower the resolution"));
    }
}
