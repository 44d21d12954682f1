//! Images and layers handed to numpy without a copy, and arrays handed back to the library.

use crate::errors::{guarded, value};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use sheen::image::{Format, Image, Pixels};
use sheen::layers::{LayerData, Layers};
use sheen::scene::Encoding;

/// `pixels` (owned) as an array of `shape`: the vector becomes the array's buffer.
pub fn owned<'py, T: numpy::Element>(
    py: Python<'py>,
    pixels: Vec<T>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(pixels.into_pyarray(py).reshape(shape)?.into_any())
}

/// An image's pixels as the dtype asked for: the 8-bit values `sheen render` writes to PNG,
/// or the linear values it writes to EXR. A backend that rendered the other kind (the CPU
/// reference keeps f32 for both) is converted as the writer converts it; the kind asked for
/// is handed over as it lies.
pub enum Pixels8Or32 {
    U8(Vec<u8>),
    F32(Vec<f32>),
}

pub fn pixels(img: Image, float: bool) -> Pixels8Or32 {
    match (img.pixels, float) {
        (Pixels::Rgba8(p), false) => Pixels8Or32::U8(p),
        (Pixels::Rgba32F(p), true) => Pixels8Or32::F32(p),
        (pixels, float) => {
            let img = Image { pixels, ..img };
            if float {
                Pixels8Or32::F32(img.linear())
            } else {
                Pixels8Or32::U8(img.rgba8())
            }
        }
    }
}

/// An image as `(H, W, 4)`: uint8, or float32 with `float`.
pub fn image<'py>(py: Python<'py>, img: Image, float: bool) -> PyResult<Bound<'py, PyAny>> {
    let shape = [img.height as usize, img.width as usize, 4];
    match pixels(img, float) {
        Pixels8Or32::U8(p) => owned(py, p, &shape),
        Pixels8Or32::F32(p) => owned(py, p, &shape),
    }
}

/// Layers as a dict of `(H, W)` or `(H, W, 3)` arrays by name (the shadow layer
/// `(H, W, K)`, one channel per light with shadows): float32, or uint32 for ids.
pub fn layers<'py>(py: Python<'py>, layers: Layers, into: &Bound<'py, PyDict>) -> PyResult<()> {
    for l in layers.images {
        let (h, w, c) = (l.height as usize, l.width as usize, l.channels());
        let shape = layer_shape(l.layer, &[h, w], c);
        let a = match l.data {
            LayerData::F32(v) => owned(py, v, &shape)?,
            LayerData::U32(v) => owned(py, v, &shape)?,
        };
        into.set_item(l.layer.name(), a)?;
    }
    Ok(())
}

/// The shape of a layer of `c` channels over `dims` (`[H, W]`, or `[K, H, W]` for a
/// sequence): one channel drops its axis, except the shadow layer's, which always has one
/// per light with shadows.
pub fn layer_shape(layer: sheen::Layer, dims: &[usize], c: usize) -> Vec<usize> {
    let mut shape = dims.to_vec();
    if c != 1 || layer == sheen::Layer::Shadow {
        shape.push(c);
    }
    shape
}

/// An `(H, W, 4)` array as an image: uint8 as stored in `encoding`, float32 linear.
fn to_image(a: &Bound<'_, PyAny>, name: &str, encoding: Encoding) -> PyResult<Image> {
    let shape_of = |s: &[usize]| -> PyResult<(u32, u32)> {
        if s.len() != 3 || s[2] != 4 {
            return Err(value(name, format!("shape {s:?}; expected (H, W, 4)")));
        }
        Ok((s[1] as u32, s[0] as u32))
    };
    if let Ok(a) = a.extract::<PyReadonlyArray3<'_, u8>>() {
        let (width, height) = shape_of(a.shape())?;
        return Ok(Image {
            width,
            height,
            pixels: Pixels::Rgba8(a.as_array().iter().copied().collect()),
            encoding,
        });
    }
    if let Ok(a) = a.extract::<PyReadonlyArray3<'_, f32>>() {
        let (width, height) = shape_of(a.shape())?;
        let pixels: Vec<f32> = a.as_array().iter().copied().collect();
        if let Some(i) = pixels.iter().position(|v| !v.is_finite()) {
            let (px, c) = (i / 4, i % 4);
            return Err(value(
                name,
                format!(
                    "[{}, {}, {c}] = {} is not finite",
                    px / width as usize,
                    px % width as usize,
                    pixels[i]
                ),
            ));
        }
        return Ok(Image {
            width,
            height,
            pixels: Pixels::Rgba32F(pixels),
            encoding,
        });
    }
    let dtype = a
        .cast::<PyArrayDyn<u8>>()
        .map(|_| "uint8".to_string())
        .or_else(|_| {
            a.getattr("dtype")
                .and_then(|d| d.str())
                .map(|d| d.to_string())
        })
        .unwrap_or_else(|_| "not an array".into());
    Err(value(
        name,
        format!("dtype {dtype}; expected a uint8 or float32 (H, W, 4) array"),
    ))
}

fn encoding(name: &str) -> PyResult<Encoding> {
    match name {
        "linear" => Ok(Encoding::Linear),
        "srgb" => Ok(Encoding::Srgb),
        _ => Err(value(
            "encoding",
            format!("{name:?}; expected linear or srgb"),
        )),
    }
}

/// The metrics of `sheen compare` for two images, as JSON.
#[pyfunction]
#[pyo3(signature = (a, b, encoding="linear"))]
pub fn compare(
    py: Python<'_>,
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    encoding: &str,
) -> PyResult<String> {
    let e = self::encoding(encoding)?;
    let (a, b) = (to_image(a, "a", e)?, to_image(b, "b", e)?);
    let c = py.detach(|| guarded(|| sheen::compare::compare(&a, &b)))?;
    serde_json_string(&c)
}

/// An `(H, W, 4)` image encoded as 8-bit PNG bytes (float32 quantized as `sheen render`
/// writes it).
#[pyfunction]
#[pyo3(signature = (image, encoding="linear"))]
pub fn encode_png<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    encoding: &str,
) -> PyResult<Bound<'py, PyBytes>> {
    let img = to_image(image, "image", self::encoding(encoding)?)?;
    let bytes = py.detach(|| guarded(|| img.encode(Format::Png, "image.png".as_ref())))?;
    Ok(PyBytes::new(py, &bytes))
}

pub fn serde_json_string(v: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| value("report", e))
}
