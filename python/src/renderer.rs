//! `sheen.Renderer`'s compiled half: one library `Renderer`, shared by every Python thread.

use crate::arrays;
use crate::errors::{guarded, value};
use crate::scene::{convention, Scene};
use numpy::{PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sheen::gpu::PixelPool;
use sheen::image::{Format, Pixels};
use sheen::layers::{Layer, LayerData, Layers};
use sheen::{Backend, MemoryPath, RenderOptions};

/// A renderer: for the GPU backend it holds the Vulkan device, so make one and render
/// many scenes with it, from any number of threads.
#[pyclass(frozen, module = "sheen._sheen", name = "Renderer")]
pub struct Renderer {
    inner: sheen::Renderer,
    /// Frame buffers of `render_poses`, reused across calls.
    pool: PixelPool,
}

#[pymethods]
impl Renderer {
    /// Opens the backend (for "gpu", the Vulkan instance and device).
    #[new]
    #[pyo3(signature = (backend="gpu", device=None, memory="auto", validate=false, gpu_timeout=None))]
    fn new(
        py: Python<'_>,
        backend: &str,
        device: Option<String>,
        memory: &str,
        validate: bool,
        gpu_timeout: Option<f64>,
    ) -> PyResult<Self> {
        let gpu_timeout = gpu_timeout
            .map(|t| {
                sheen::render::seconds(t).ok_or_else(|| {
                    value("gpu_timeout", format!("{t}; expected seconds, at least 0"))
                })
            })
            .transpose()?;
        let backend = Backend::parse(backend).ok_or_else(|| {
            value(
                "backend",
                format!("{backend:?}; expected gpu, cpu or analytic"),
            )
        })?;
        let memory = MemoryPath::parse(memory).ok_or_else(|| {
            value(
                "memory",
                format!("{memory:?}; expected auto, staged or host"),
            )
        })?;
        let options = RenderOptions {
            backend,
            device,
            memory: Some(memory),
            validate,
            gpu_timeout,
            ..RenderOptions::default()
        };
        let inner = py.detach(|| guarded(|| sheen::Renderer::new(&options)))?;
        Ok(Renderer {
            inner,
            pool: PixelPool::default(),
        })
    }

    /// "gpu", "cpu" or "analytic".
    #[getter]
    fn backend(&self) -> &'static str {
        self.inner.backend().name()
    }

    /// The device that renders.
    #[getter]
    fn device(&self) -> String {
        self.inner.device_name()
    }

    /// Renders `scene`: `(image, layers, report_json)`.
    #[pyo3(signature = (scene, float=false, layers=None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        scene: &Bound<'py, Scene>,
        float: bool,
        layers: Option<Vec<String>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>, String)> {
        let scene = with_layers(&scene.borrow().scene, layers)?;
        let format = format(float);
        let out = py.detach(|| guarded(|| self.inner.render(&scene, format)))?;
        let dict = PyDict::new(py);
        arrays::layers(py, out.layers, &dict)?;
        let report = arrays::serde_json_string(&out.report)?;
        Ok((arrays::image(py, out.image, float)?, dict, report))
    }

    /// Renders `scene` from each of `poses` (`(K, 4, 4)` camera-to-world, float64) through
    /// the library's frames-in-flight path: `(images (K, H, W, 4), layers)`.
    #[pyo3(signature = (scene, poses, opencv=false, float=false, layers=None))]
    fn render_poses<'py>(
        &self,
        py: Python<'py>,
        scene: &Bound<'py, Scene>,
        poses: PyReadonlyArray3<'py, f64>,
        opencv: bool,
        float: bool,
        layers: Option<Vec<String>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        let scene = with_layers(&scene.borrow().scene, layers)?;
        let shape = poses.shape().to_vec();
        if shape.len() != 3 || shape[1] != 4 || shape[2] != 4 {
            return Err(value(
                "poses",
                format!("shape {shape:?}; expected (K, 4, 4)"),
            ));
        }
        let poses = poses.as_array();
        let mut cameras = Vec::with_capacity(shape[0]);
        for k in 0..shape[0] {
            let m: [[f64; 4]; 4] =
                std::array::from_fn(|r| std::array::from_fn(|c| poses[[k, r, c]]));
            let camera = scene.camera.with_pose(m, convention(opencv)).map_err(|e| {
                value(
                    &format!("poses[{k}]"),
                    e.to_string().trim_start_matches("pose: "),
                )
            })?;
            cameras.push(camera);
        }
        let (w, h) = (scene.output.width as usize, scene.output.height as usize);
        let format = format(float);
        let (frames, stacked) = py.detach(|| {
            guarded(|| {
                let mut frames = Stack::new(cameras.len(), w * h * 4, float);
                let mut stacked: Vec<(Layer, Stack, usize)> = Vec::new();
                self.inner.render_cameras_with_layers(
                    &scene,
                    &cameras,
                    format,
                    &self.pool,
                    |i, img, layers| {
                        stack_layers(&mut stacked, cameras.len(), i, &layers);
                        match &img.pixels {
                            Pixels::Rgba8(p) if !float => frames.put_u8(i, p),
                            Pixels::Rgba32F(p) if float => frames.put_f32(i, p),
                            // The other kind: converted as the writer converts it.
                            _ if float => frames.put_f32(i, &img.linear()),
                            _ => frames.put_u8(i, &img.rgba8()),
                        }
                        self.pool.recycle(img);
                        Ok(())
                    },
                )?;
                Ok((frames, stacked))
            })
        })?;
        let k = cameras.len();
        let images = frames.into_array(py, &[k, h, w, 4])?;
        let dict = PyDict::new(py);
        for (layer, s, c) in stacked {
            let shape = crate::arrays::layer_shape(layer, &[k, h, w], c);
            dict.set_item(layer.name(), s.into_array(py, &shape)?)?;
        }
        Ok((images, dict))
    }

    /// The GPU backend's live Vulkan objects by kind and its allocator's bytes, as JSON
    /// (`None` for the other backends).
    fn live_objects(&self) -> PyResult<Option<String>> {
        self.inner
            .gpu()
            .map(|g| arrays::serde_json_string(&g.live_objects()))
            .transpose()
    }

    /// What the renderer holds now (`sheen::RendererStats`), as JSON.
    fn stats(&self) -> PyResult<String> {
        arrays::serde_json_string(&self.inner.stats())
    }

    /// How many prepared scenes are kept for their next render, and the bytes they hold.
    fn kept_scenes(&self) -> (usize, u64) {
        self.inner.kept_scenes()
    }

    /// Lets every kept scene go.
    fn forget_kept_scenes(&self) {
        self.inner.forget_kept_scenes()
    }

    fn __repr__(&self) -> String {
        format!(
            "sheen.Renderer(backend={:?}, device={:?})",
            self.backend(),
            self.device()
        )
    }
}

fn format(float: bool) -> Format {
    if float {
        Format::Exr
    } else {
        Format::Png
    }
}

/// `scene` with `layers` (names) in place of its own, where given.
fn with_layers(scene: &sheen::Scene, layers: Option<Vec<String>>) -> PyResult<sheen::Scene> {
    let mut s = scene.clone();
    if let Some(names) = layers {
        s.output.layers = names
            .iter()
            .map(|n| {
                Layer::parse(n).ok_or_else(|| {
                    value(
                        "layers",
                        format!(
                            "{n:?}; expected any of {}",
                            Layer::ALL.map(|l| l.name()).join(", ")
                        ),
                    )
                })
            })
            .collect::<PyResult<_>>()?;
    }
    Ok(s)
}

/// Frames of one kind, one after another in one buffer that becomes the array.
enum Stack {
    U8(Vec<u8>),
    F32(Vec<f32>),
    U32(Vec<u32>),
}

impl Stack {
    fn new(frames: usize, per_frame: usize, float: bool) -> Stack {
        if float {
            Stack::F32(vec![0.0; frames * per_frame])
        } else {
            Stack::U8(vec![0; frames * per_frame])
        }
    }

    fn put_u8(&mut self, i: usize, p: &[u8]) {
        if let Stack::U8(v) = self {
            copy(v, i, p);
        }
    }

    fn put_f32(&mut self, i: usize, p: &[f32]) {
        if let Stack::F32(v) = self {
            copy(v, i, p);
        }
    }

    fn into_array<'py>(self, py: Python<'py>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
        match self {
            Stack::U8(v) => arrays::owned(py, v, shape),
            Stack::F32(v) => arrays::owned(py, v, shape),
            Stack::U32(v) => arrays::owned(py, v, shape),
        }
    }
}

fn copy<T: Copy>(all: &mut [T], i: usize, frame: &[T]) {
    all[i * frame.len()..(i + 1) * frame.len()].copy_from_slice(frame);
}

fn stack_layers(
    stacked: &mut Vec<(Layer, Stack, usize)>,
    frames: usize,
    i: usize,
    layers: &Layers,
) {
    for (j, l) in layers.images.iter().enumerate() {
        if stacked.len() <= j {
            let n = l.width as usize * l.height as usize * l.channels();
            let s = match l.data {
                LayerData::F32(_) => Stack::F32(vec![0.0; frames * n]),
                LayerData::U32(_) => Stack::U32(vec![0; frames * n]),
            };
            stacked.push((l.layer, s, l.channels()));
        }
        match (&mut stacked[j].1, &l.data) {
            (Stack::F32(v), LayerData::F32(d)) => copy(v, i, d),
            (Stack::U32(v), LayerData::U32(d)) => copy(v, i, d),
            _ => unreachable!("a layer keeps its type across frames"),
        }
    }
}
