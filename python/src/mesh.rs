//! `sheen.Mesh`'s compiled half: a mesh held in memory, checked once when it is made.

use crate::errors::{guarded, value};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::sync::Arc;

/// A polygon mesh from arrays (the Python `sheen.Mesh` converts what it is given to these
/// dtypes first). Immutable, so one mesh may sit in many scenes and threads.
#[pyclass(frozen, module = "sheen._sheen", name = "Mesh")]
pub struct Mesh {
    pub mesh: Arc<sheen::scene::Mesh>,
}

#[pymethods]
impl Mesh {
    /// `vertices`: float64 `(N, 3)`; `faces`: uint32, `arity` indices per face, flat;
    /// `normals`: float64 `(N, 3)` or `None`; `uvs`: float64 `(N, 2)` or `None`.
    #[new]
    #[pyo3(signature = (vertices, faces, arity, normals=None, uvs=None))]
    fn new(
        vertices: PyReadonlyArray2<'_, f64>,
        faces: PyReadonlyArray1<'_, u32>,
        arity: usize,
        normals: Option<PyReadonlyArray2<'_, f64>>,
        uvs: Option<PyReadonlyArray2<'_, f64>>,
    ) -> PyResult<Self> {
        if let Some(a) = uvs.as_ref().filter(|a| a.shape()[1] != 2) {
            return Err(value(
                "uvs",
                format!("shape {:?}; expected (N, 2)", a.shape()),
            ));
        }
        let uv_rows: Option<Vec<[f64; 2]>> = uvs.as_ref().map(|a| {
            a.as_array()
                .rows()
                .into_iter()
                .map(|r| [r[0], r[1]])
                .collect()
        });
        for (name, a) in [("vertices", Some(&vertices)), ("normals", normals.as_ref())] {
            if let Some(a) = a.filter(|a| a.shape()[1] != 3) {
                return Err(value(
                    name,
                    format!("shape {:?}; expected (N, 3)", a.shape()),
                ));
            }
        }
        let rows = |a: &PyReadonlyArray2<'_, f64>| -> Vec<[f64; 3]> {
            a.as_array()
                .rows()
                .into_iter()
                .map(|r| [r[0], r[1], r[2]])
                .collect()
        };
        let positions = rows(&vertices);
        let normals = normals.as_ref().map(rows);
        let faces: Vec<u32> = faces.as_array().iter().copied().collect();
        let mesh = guarded(|| {
            let m = sheen::scene::Mesh::from_arrays(&positions, &faces, arity, normals.as_deref())?;
            match &uv_rows {
                Some(t) => m.with_uvs(t),
                None => Ok(m),
            }
        })?;
        Ok(Mesh {
            mesh: Arc::new(mesh),
        })
    }

    /// The built-in shape `name` at `subdivisions`, as an object of it draws it.
    #[staticmethod]
    #[pyo3(signature = (name, subdivisions=32))]
    fn builtin(name: &str, subdivisions: u32) -> PyResult<Self> {
        if !(3..=4096).contains(&subdivisions) {
            return Err(value(
                "subdivisions",
                format!("{subdivisions} is outside 3 ..= 4096"),
            ));
        }
        let mesh = sheen::scene::builtin_mesh(name, subdivisions).ok_or_else(|| {
            value(
                "name",
                format!("{name:?}; expected sphere, plane, cube or torus"),
            )
        })?;
        Ok(Mesh {
            mesh: Arc::new(mesh),
        })
    }

    /// `(vertices (N, 3) float64, faces (M, 3) uint32)`: the polygons fanned into the
    /// triangles the renderers draw.
    fn triangles<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let v: Vec<f64> = self
            .mesh
            .positions
            .iter()
            .flat_map(|p| p.to_array())
            .collect();
        let f: Vec<u32> = self.mesh.fan_triangles().into_iter().flatten().collect();
        let (n, m) = (v.len() / 3, f.len() / 3);
        Ok((
            crate::arrays::owned(py, v, &[n, 3])?,
            crate::arrays::owned(py, f, &[m, 3])?,
        ))
    }

    /// The number of vertices.
    #[getter]
    fn vertex_count(&self) -> usize {
        self.mesh.positions.len()
    }

    /// The number of faces (polygons).
    #[getter]
    fn face_count(&self) -> usize {
        self.mesh.polygon_count()
    }

    fn __repr__(&self) -> String {
        format!(
            "sheen.Mesh({} vertices, {} faces{})",
            self.vertex_count(),
            self.face_count(),
            if self.mesh.has_normals() {
                ", with normals"
            } else {
                ""
            }
        )
    }
}
