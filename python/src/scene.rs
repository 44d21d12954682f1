//! `sheen.Scene`'s compiled half: a scene from a file, text or a dict of the scene file's
//! keys, changed in place by the calls a dataset script makes (pose, intrinsics, objects).

use crate::errors::{guarded, to_py, value};
use crate::mesh::Mesh;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use sheen::scene::PoseConvention;
use std::collections::HashMap;
use std::path::PathBuf;

/// A validated scene. Every change is validated before it is kept, so a scene in hand is
/// always one that renders.
#[pyclass(module = "sheen._sheen", name = "Scene", skip_from_py_object)]
#[derive(Clone)]
pub struct Scene {
    pub scene: sheen::Scene,
}

impl Scene {
    /// Applies `change` to a copy, validates it, and keeps it only if valid.
    fn change(&mut self, change: impl FnOnce(&mut sheen::Scene) -> PyResult<()>) -> PyResult<()> {
        let mut s = self.scene.clone();
        change(&mut s)?;
        guarded(|| s.validate())?;
        self.scene = s;
        Ok(())
    }
}

#[pymethods]
impl Scene {
    /// Reads a scene file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Scene {
            scene: guarded(|| sheen::Scene::load(&path))?,
        })
    }

    /// Parses scene text; relative mesh paths are resolved from `base_dir`.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_toml(text: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let mut scene = guarded(|| sheen::Scene::from_toml(text, None))?;
        scene.base_dir = base_dir.unwrap_or_default();
        Ok(Scene { scene })
    }

    /// A scene from a dict of the scene file's keys; `meshes` are held in memory under
    /// their names, for objects to name in `mesh`.
    #[staticmethod]
    #[pyo3(signature = (table, meshes, base_dir=None))]
    fn from_dict(
        table: &Bound<'_, PyDict>,
        meshes: HashMap<String, PyRef<'_, Mesh>>,
        base_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        let value = to_toml(table.as_any(), "")?;
        let base = base_dir.unwrap_or_default();
        let scene = guarded(|| {
            let mut s = sheen::Scene::from_value(value, &base)?;
            // `add_mesh` checks the one thing a held mesh can get wrong, its name.
            for (name, m) in &meshes {
                s.add_mesh(name.clone(), m.mesh.clone())?;
            }
            Ok(s)
        })?;
        Ok(Scene { scene })
    }

    /// The built-in default scene.
    #[staticmethod]
    fn default_scene() -> Self {
        Scene {
            scene: sheen::Scene::default_scene(),
        }
    }

    /// The scene as scene-file text (meshes held in memory are named, not written).
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.scene).map_err(|e| value("scene", e))
    }

    /// Image width in pixels.
    #[getter]
    fn width(&self) -> u32 {
        self.scene.output.width
    }

    #[setter]
    fn set_width(&mut self, w: u32) -> PyResult<()> {
        self.change(|s| {
            s.output.width = w;
            Ok(())
        })
    }

    /// Image height in pixels.
    #[getter]
    fn height(&self) -> u32 {
        self.scene.output.height
    }

    #[setter]
    fn set_height(&mut self, h: u32) -> PyResult<()> {
        self.change(|s| {
            s.output.height = h;
            Ok(())
        })
    }

    /// The number of objects.
    #[getter]
    fn object_count(&self) -> usize {
        self.scene.objects.len()
    }

    /// Holds `mesh` under `name` for objects to draw.
    fn add_mesh(&mut self, name: String, mesh: PyRef<'_, Mesh>) -> PyResult<()> {
        let m = mesh.mesh.clone();
        self.change(|s| guarded(|| s.add_mesh(name, m)))
    }

    /// Appends an `[[object]]` given as a dict of its keys.
    fn add_object(&mut self, table: &Bound<'_, PyDict>) -> PyResult<()> {
        let value = to_toml(table.as_any(), "object")?;
        let object: sheen::scene::Object = value
            .try_into()
            .map_err(|e: toml::de::Error| value_error("object", &e))?;
        self.change(|s| {
            s.objects.push(object);
            Ok(())
        })
    }

    /// Appends a `[[light]]` given as a dict of its keys.
    fn add_light(&mut self, table: &Bound<'_, PyDict>) -> PyResult<()> {
        let value = to_toml(table.as_any(), "light")?;
        let light: sheen::scene::Light = value
            .try_into()
            .map_err(|e: toml::de::Error| value_error("light", &e))?;
        self.change(|s| {
            s.lights.push(light);
            Ok(())
        })
    }

    /// Places the camera by a 4x4 camera-to-world pose, row-major (`opencv`: OpenCV's
    /// axes, else OpenGL's).
    #[pyo3(signature = (pose, opencv=false))]
    fn set_pose(&mut self, pose: [[f64; 4]; 4], opencv: bool) -> PyResult<()> {
        let camera = guarded(|| self.scene.camera.with_pose(pose, convention(opencv)))?;
        self.change(|s| {
            s.camera = camera;
            Ok(())
        })
    }

    /// Sets pinhole intrinsics in pixels (OpenCV's convention); `None` returns to the
    /// field of view.
    #[pyo3(signature = (intrinsics))]
    fn set_intrinsics(&mut self, intrinsics: Option<[f64; 4]>) -> PyResult<()> {
        self.change(|s| {
            s.camera.intrinsics = intrinsics;
            Ok(())
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "sheen.Scene({}x{}, {} objects, {} lights)",
            self.scene.output.width,
            self.scene.output.height,
            self.scene.objects.len(),
            self.scene.lights.len()
        )
    }
}

pub fn convention(opencv: bool) -> PoseConvention {
    if opencv {
        PoseConvention::OpenCv
    } else {
        PoseConvention::OpenGl
    }
}

fn value_error(what: &str, e: &toml::de::Error) -> PyErr {
    to_py(sheen::Error::scene(
        None,
        format!(
            "{what}: {}",
            e.message().split_whitespace().collect::<Vec<_>>().join(" ")
        ),
    ))
}

/// A Python value of the scene file's kinds (dict, list or tuple, str, bool, int, float, or
/// anything with `tolist()`, such as numpy arrays and scalars) as a TOML value; `key` names
/// where it sits, for errors (empty at the scene's root).
fn to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, item) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| value(key, format!("key {k} is not a string")))?;
            let path = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            let inner = to_toml(&item, &path)?;
            t.insert(k, inner);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.extract()?;
        return items
            .iter()
            .enumerate()
            .map(|(i, item)| to_toml(item, &format!("{key}[{i}]")))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v
            .extract()
            .map_err(|_| value(key, format!("{v} does not fit in 64 bits")))?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.hasattr("tolist")? {
        return to_toml(&v.call_method0("tolist")?, key);
    }
    if v.is_none() {
        return Err(value(
            key,
            "None: leave the key out for its default instead",
        ));
    }
    Err(value(
        key,
        format!(
            "a {} cannot be a scene value (expected dict, list, str, bool, int or float)",
            v.get_type().name()?
        ),
    ))
}
