//! `sheen._sheen`: the compiled half of the Python package, over sheen's library.
//!
//! Every call here is one library call with its arguments converted: nothing is rendered,
//! compared or checked here that the library does not do for the `sheen` command too. The
//! Python half (`sheen/__init__.py`) turns whatever array-likes it is given into the exact
//! dtypes and shapes these functions take, and wraps the results for numpy users.
//!
//! Every render runs with the interpreter released (`Python::detach`), so Python threads
//! sharing one `Renderer` render at once; a panic inside becomes `sheen.RenderError`.

mod arrays;
mod errors;
mod mesh;
mod renderer;
mod scene;

use pyo3::prelude::*;

/// The compiled module.
#[pymodule]
fn _sheen(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SceneError", py.get_type::<errors::SceneError>())?;
    m.add("DeviceError", py.get_type::<errors::DeviceError>())?;
    m.add("RenderError", py.get_type::<errors::RenderError>())?;
    m.add_class::<renderer::Renderer>()?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<mesh::Mesh>()?;
    m.add_function(wrap_pyfunction!(arrays::compare, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::encode_png, m)?)?;
    Ok(())
}
