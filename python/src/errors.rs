//! sheen's errors as the exceptions a Python user can act on.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::PyErr;
use std::panic::{catch_unwind, AssertUnwindSafe};

create_exception!(
    sheen,
    SceneError,
    PyException,
    "A scene that cannot be rendered: a bad key or value, a mesh file that cannot be read. The message is the one `sheen render` prints."
);
create_exception!(
    sheen,
    DeviceError,
    PyException,
    "No Vulkan device could be opened (no loader, no driver, or no device matching `device`)."
);
create_exception!(
    sheen,
    RenderError,
    PyException,
    "The device failed while rendering (a Vulkan error, memory exhausted), or sheen itself did."
);

/// What a user without a Vulkan driver is told to do.
const DEVICE_HINT: &str = "install a Vulkan driver (Debian and Ubuntu: `apt-get install libvulkan1 mesa-vulkan-drivers`, which brings lavapipe, a CPU Vulkan device), or use backend=\"cpu\", which needs no Vulkan at all";

/// The exception for `e`: `ValueError` for values handed in (arrays, names), `SceneError`
/// for the scene, `DeviceError` where no device opens, `RenderError` for the rest.
pub fn to_py(e: sheen::Error) -> PyErr {
    use sheen::Error as E;
    let message = e.to_string();
    match e {
        E::Scene { .. } | E::Obj { .. } | E::Io { .. } | E::Image { .. } => {
            SceneError::new_err(message)
        }
        E::NoDevice(_) | E::Loader(_) | E::MissingFeature(_) => {
            DeviceError::new_err(format!("{message}; {DEVICE_HINT}"))
        }
        E::Value(_) | E::Usage(_) => PyValueError::new_err(message),
        _ => RenderError::new_err(message),
    }
}

/// Runs `f`, its error converted and a panic turned into `RenderError`, so that no input
/// takes the interpreter down.
pub fn guarded<T>(f: impl FnOnce() -> sheen::Result<T>) -> Result<T, PyErr> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(to_py),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into());
            Err(RenderError::new_err(format!(
                "internal error in sheen (please report it): {what}"
            )))
        }
    }
}

/// `ValueError` naming `argument`.
pub fn value(argument: &str, message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{argument}: {message}"))
}
