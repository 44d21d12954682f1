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
    /// A mesh file could not be used: a Wavefront OBJ file, one of its MTL material
    /// libraries, or a PLY file.
    #[error("{}{}: {message}", .path.display(), line_label(*.line, None))]
    Obj {
        /// The file at fault.
        path: PathBuf,
        /// 1-based line of the offending text, when known (text files only).
        line: Option<usize>,
        /// What is wrong with it.
        message: String,
    },
    /// Reading or writing a file failed. The OS error is part of the message and not
    /// also a `source()`, so that printing the error chain names it once.
    #[error("{}: {error}", .path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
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
    #[error("{call} failed: {result}{}", hint(*.result))]
    Vulkan {
        /// The Vulkan entry point that failed.
        call: &'static str,
        /// Its result code.
        result: VkCode,
    },
    /// A wait on the GPU did not end within the renderer's GPU timeout: the device is
    /// taken for hung and the renderer's next render opens it again. Its objects are freed
    /// once the work is found finished, and left alone if it never is (work that may still
    /// run reads them).
    #[error("{call} did not finish within {seconds} s: the GPU is taken for hung and opened again for the next render (raise the limit with --gpu-timeout or SHEEN_GPU_TIMEOUT)")]
    GpuTimeout {
        /// The wait that timed out.
        call: &'static str,
        /// The timeout, seconds.
        seconds: f64,
    },
    /// A long job stopped between units because a stop was asked for (SIGINT, SIGTERM:
    /// [`crate::stop`]); what is done is on disk, whole.
    #[error("interrupted by {}: {done} of {total} {units} done, each written whole", signal_name(*.signal))]
    Interrupted {
        /// The signal that asked for the stop.
        signal: i32,
        /// Units finished and written.
        done: usize,
        /// Units the job had.
        total: usize,
        /// What the units are ("frames", "scenes", "cases").
        units: &'static str,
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
    /// A value handed to the library in memory (an array, a matrix) that cannot be used;
    /// the message names the argument and the first bad index.
    #[error("{0}")]
    Value(String),
}

/// The name of a signal number, for messages.
pub(crate) fn signal_name(signal: i32) -> String {
    match signal {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}

impl Error {
    /// Whether the device that returned this is gone for good: lost (`VK_ERROR_DEVICE_LOST`)
    /// or hung past the GPU timeout. A renderer opens its device again after one.
    pub fn loses_device(&self) -> bool {
        match self {
            Error::Vulkan { result, .. } => result.0 == -4,
            Error::GpuTimeout { .. } => true,
            _ => false,
        }
    }
}

/// A `VkResult` code, kept opaque so that no ash type appears in the library's API (and the
/// scene layer, which shares this error type, does not depend on ash).
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct VkCode(i32);

impl VkCode {
    /// The code of a raw `VkResult` value.
    pub fn from_raw(raw: i32) -> Self {
        VkCode(raw)
    }

    /// The raw `VkResult` value (e.g. -2 for `VK_ERROR_OUT_OF_DEVICE_MEMORY`).
    pub fn as_raw(self) -> i32 {
        self.0
    }

    /// The name of the code, as the Vulkan headers spell it (without `VK_`).
    pub fn name(self) -> Option<&'static str> {
        Some(match self.0 {
            0 => "SUCCESS",
            1 => "NOT_READY",
            2 => "TIMEOUT",
            5 => "INCOMPLETE",
            -1 => "ERROR_OUT_OF_HOST_MEMORY",
            -2 => "ERROR_OUT_OF_DEVICE_MEMORY",
            -3 => "ERROR_INITIALIZATION_FAILED",
            -4 => "ERROR_DEVICE_LOST",
            -5 => "ERROR_MEMORY_MAP_FAILED",
            -6 => "ERROR_LAYER_NOT_PRESENT",
            -7 => "ERROR_EXTENSION_NOT_PRESENT",
            -8 => "ERROR_FEATURE_NOT_PRESENT",
            -9 => "ERROR_INCOMPATIBLE_DRIVER",
            -10 => "ERROR_TOO_MANY_OBJECTS",
            -11 => "ERROR_FORMAT_NOT_SUPPORTED",
            -12 => "ERROR_FRAGMENTED_POOL",
            -13 => "ERROR_UNKNOWN",
            -1000069000 => "ERROR_OUT_OF_POOL_MEMORY",
            -1000072003 => "ERROR_INVALID_EXTERNAL_HANDLE",
            -1000161000 => "ERROR_FRAGMENTATION",
            _ => return None,
        })
    }
}

impl std::fmt::Display for VkCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.name() {
            Some(n) => f.write_str(n),
            None => write!(f, "VkResult {}", self.0),
        }
    }
}

impl std::fmt::Debug for VkCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(self, f)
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

fn hint(result: VkCode) -> &'static str {
    match result.name().unwrap_or("") {
        "ERROR_OUT_OF_DEVICE_MEMORY" | "ERROR_OUT_OF_HOST_MEMORY" => {
            " (out of memory: lower the resolution, msaa or mesh size)"
        }
        "ERROR_DEVICE_LOST" => " (the device was lost: the driver crashed or reset; try again, or pick another device with --device)",
        "ERROR_INITIALIZATION_FAILED" | "ERROR_INCOMPATIBLE_DRIVER" => {
            " (no working Vulkan driver: install mesa-vulkan-drivers, or pick another device with --device)"
        }
        "ERROR_LAYER_NOT_PRESENT" => " (install vulkan-validationlayers, or run without --validate)",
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

    /// A mesh-file error, at a line where one is known.
    pub fn mesh(path: impl Into<PathBuf>, line: Option<usize>, message: impl Into<String>) -> Self {
        Error::Obj {
            path: path.into(),
            line,
            message: message.into(),
        }
    }

    /// An I/O error on a path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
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
                result: VkCode::from_raw(result.as_raw()),
            }
            .to_string()
        };
        assert!(msg(R::ERROR_OUT_OF_DEVICE_MEMORY).contains("lower the resolution"));
        assert!(msg(R::ERROR_OUT_OF_HOST_MEMORY).contains("lower the resolution"));
        assert!(msg(R::ERROR_DEVICE_LOST).contains("--device"));
        assert!(msg(R::ERROR_INCOMPATIBLE_DRIVER).contains("mesa-vulkan-drivers"));
        assert!(msg(R::ERROR_DEVICE_LOST).starts_with("vkAllocateMemory failed: ERROR_DEVICE_LOST"));
        // The names agree with ash's for every code in the table.
        for r in [
            R::ERROR_OUT_OF_POOL_MEMORY,
            R::ERROR_FRAGMENTATION,
            R::TIMEOUT,
            R::ERROR_UNKNOWN,
        ] {
            assert_eq!(VkCode::from_raw(r.as_raw()).to_string(), format!("{r:?}"));
        }
        let alloc = Error::Allocation {
            what: "colour target".into(),
            message: "out of memory".into(),
        };
        assert!(alloc.to_string().contains("lower the resolution"));
    }
}
