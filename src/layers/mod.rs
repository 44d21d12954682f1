//! Output layers beside colour: depth, distance, normals, positions and object and material
//! ids.
//!
//! A layer is data, not a mode: [`Layer`] says once what each one is (its channels, its
//! value type, its background, its file channel names), and the GPU, the f64 reference and
//! the analytic backend each fill a [`LayerImage`] per requested layer by the same rules:
//!
//! - every value is computed from the surface point that the pixel's colour comes from, not
//!   reconstructed from a depth buffer: `depth` is view-space z along the camera's forward
//!   axis and `distance` the Euclidean distance from the eye, both in scene units, from the
//!   interpolated camera-relative position (perspective and orthographic alike);
//! - with MSAA every layer is taken from **sample 0** of the pixel (Vulkan's standard
//!   locations: the pixel centre at 1 sample, `(0.375, 0.125)` from the top-left corner at
//!   4), so that ids are never averaged and all layers of a pixel describe one surface; the
//!   value stored there is the fragment's, evaluated at the pixel centre as colour is;
//! - the background holds `+inf` (or `background_depth`) in `depth` and `distance`, and 0
//!   in every other layer.
//!
//! [`LayerSpec`] is what a render asks for; [`Layers`] is what it gives back, in the order
//! asked. [`IdTable`] names every id.

#![forbid(unsafe_code)]

pub mod compare;
pub mod files;

use crate::scene::Scene;
pub use crate::scene::{Layer, NormalSpace};
use crate::shading::Prepared;
use serde::Serialize;

/// What a render asks for besides colour, resolved from the scene's `[output]` and the
/// render's options.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerSpec {
    /// The layers other than colour, each once, in the order asked.
    pub layers: Vec<Layer>,
    /// The space of the `normal` layer.
    pub normal_space: NormalSpace,
    /// What `depth` and `distance` hold where nothing was drawn.
    pub background_depth: f32,
    /// How many lights have shadows: the `shadow` layer's channels.
    pub shadow_lights: usize,
}

impl Default for LayerSpec {
    fn default() -> Self {
        LayerSpec {
            layers: Vec::new(),
            normal_space: NormalSpace::World,
            background_depth: f32::INFINITY,
            shadow_lights: 0,
        }
    }
}

impl LayerSpec {
    /// The layers of `scene`'s `[output]`, or `layers` where given (`--layers`).
    pub fn of(scene: &Scene, layers: Option<&[Layer]>) -> LayerSpec {
        let asked = layers.unwrap_or(&scene.output.layers);
        let mut out: Vec<Layer> = Vec::new();
        for &l in asked {
            if l != Layer::Color && !out.contains(&l) {
                out.push(l);
            }
        }
        LayerSpec {
            layers: out,
            normal_space: scene.output.normal_space,
            background_depth: scene
                .output
                .background_depth
                .map_or(f32::INFINITY, |d| d as f32),
            shadow_lights: scene.lights.iter().filter(|l| l.shadows()).count(),
        }
    }

    /// Refuses what cannot be rendered: the `shadow` layer of a scene where no light has
    /// shadows (it would have no channel).
    pub fn check(&self) -> crate::Result<()> {
        if self.has(Layer::Shadow) && self.shadow_lights == 0 {
            return Err(crate::Error::Usage(
                "layers: shadow: no light has shadows = true, so the layer has no channel; set shadows = true on a [[light]] or leave the layer out"
                    .into(),
            ));
        }
        Ok(())
    }

    /// Values per pixel of `layer` in this render (the `shadow` layer's, one per light
    /// with shadows).
    pub fn channels(&self, layer: Layer) -> usize {
        match layer {
            Layer::Shadow => self.shadow_lights,
            _ => layer.channels(),
        }
    }

    /// Whether no layer besides colour is asked for.
    pub fn is_empty(&self) -> bool {
        self.layers.is_empty()
    }

    /// Whether `layer` is asked for.
    pub fn has(&self, layer: Layer) -> bool {
        self.layers.contains(&layer)
    }

    /// The background value of each channel of `layer`.
    pub fn background(&self, layer: Layer) -> f32 {
        match layer {
            Layer::Depth | Layer::Distance => self.background_depth,
            _ => 0.0,
        }
    }
}

/// The pixels of one layer, row 0 at the top, channels interleaved.
#[derive(Clone, Debug, PartialEq)]
pub enum LayerData {
    /// Depth, distance, normal, position.
    F32(Vec<f32>),
    /// Ids.
    U32(Vec<u32>),
}

/// One rendered layer.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerImage {
    /// Which layer.
    pub layer: Layer,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * layer.channels()` values.
    pub data: LayerData,
}

impl LayerImage {
    /// A layer of `width` x `height` pixels, every channel at `spec`'s background.
    pub fn background(layer: Layer, width: u32, height: u32, spec: &LayerSpec) -> LayerImage {
        let n = width as usize * height as usize * spec.channels(layer);
        let data = if layer.is_id() {
            LayerData::U32(vec![0; n])
        } else {
            LayerData::F32(vec![spec.background(layer); n])
        };
        LayerImage {
            layer,
            width,
            height,
            data,
        }
    }

    /// Values per pixel: the layer's (the `shadow` layer's, one per light with shadows).
    pub fn channels(&self) -> usize {
        let pixels = self.width as usize * self.height as usize;
        let len = match &self.data {
            LayerData::F32(v) => v.len(),
            LayerData::U32(v) => v.len(),
        };
        len.checked_div(pixels).unwrap_or(self.layer.channels())
    }

    /// The values of pixel `(x, y)` as f64 (ids converted exactly).
    pub fn at(&self, x: u32, y: u32) -> Vec<f64> {
        let c = self.channels();
        let i = (y as usize * self.width as usize + x as usize) * c;
        match &self.data {
            LayerData::F32(v) => v[i..i + c].iter().map(|&x| f64::from(x)).collect(),
            LayerData::U32(v) => v[i..i + c].iter().map(|&x| f64::from(x)).collect(),
        }
    }

    /// The f32 values, or `None` for an id layer.
    pub fn f32s(&self) -> Option<&[f32]> {
        match &self.data {
            LayerData::F32(v) => Some(v),
            LayerData::U32(_) => None,
        }
    }

    /// The ids, or `None` for a float layer.
    pub fn u32s(&self) -> Option<&[u32]> {
        match &self.data {
            LayerData::U32(v) => Some(v),
            LayerData::F32(_) => None,
        }
    }
}

/// What one pixel's surface gives every layer: the backends fill one of these per covered
/// pixel and [`Layers::write`] stores what was asked. Values in f64, camera-relative
/// position; the spec's normal space is applied here, once for every backend.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Camera-relative position of the surface point.
    pub position: glam::DVec3,
    /// The shading normal in world space (unit, or zero where the technique has none).
    pub normal: glam::DVec3,
    /// 1-based object id.
    pub object_id: u32,
    /// 1-based material id.
    pub material_id: u32,
    /// Per shadow slot, the fraction of that light's point sources that reach the point
    /// (1 for slots without a light, and where nothing casts shadows).
    pub shadow: [f64; crate::scene::MAX_SHADOWED_LIGHTS],
}

/// A surface's `shadow` where nothing casts shadows.
pub const LIT: [f64; crate::scene::MAX_SHADOWED_LIGHTS] = [1.0; crate::scene::MAX_SHADOWED_LIGHTS];

/// The layers of one render, in the order asked (colour is the render's image, not here).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layers {
    /// One image per requested layer.
    pub images: Vec<LayerImage>,
}

impl Layers {
    /// Every layer of `spec` at its background.
    pub fn background(spec: &LayerSpec, width: u32, height: u32) -> Layers {
        Layers {
            images: spec
                .layers
                .iter()
                .map(|&l| LayerImage::background(l, width, height, spec))
                .collect(),
        }
    }

    /// The image of `layer`, if it was asked for.
    pub fn get(&self, layer: Layer) -> Option<&LayerImage> {
        self.images.iter().find(|i| i.layer == layer)
    }

    /// Whether no layer was asked for.
    pub fn is_empty(&self) -> bool {
        self.images.is_empty()
    }

    /// Stores `s` at pixel `(x, y)` of every layer: `camera` turns the camera-relative
    /// position into depth, distance and world position, and the normal into camera space
    /// where asked.
    pub fn write(
        &mut self,
        x: u32,
        y: u32,
        s: &Surface,
        camera: &crate::scene::CameraFrame,
        spec: &LayerSpec,
    ) {
        for img in &mut self.images {
            let c = img.channels();
            let i = (y as usize * img.width as usize + x as usize) * c;
            match (&mut img.data, img.layer) {
                (LayerData::F32(v), Layer::Depth) => {
                    v[i] = s.position.dot(camera.forward()) as f32;
                }
                (LayerData::F32(v), Layer::Distance) => v[i] = s.position.length() as f32,
                (LayerData::F32(v), Layer::Normal) => {
                    let n = match spec.normal_space {
                        NormalSpace::World => s.normal,
                        NormalSpace::Camera => camera.view * s.normal,
                    };
                    v[i..i + 3].copy_from_slice(&n.as_vec3().to_array());
                }
                (LayerData::F32(v), Layer::Position) => {
                    v[i..i + 3].copy_from_slice(&(s.position + camera.eye).as_vec3().to_array());
                }
                (LayerData::U32(v), Layer::ObjectId) => v[i] = s.object_id,
                (LayerData::U32(v), Layer::MaterialId) => v[i] = s.material_id,
                (LayerData::F32(v), Layer::Shadow) => {
                    for k in 0..c {
                        v[i + k] = s.shadow[k] as f32;
                    }
                }
                _ => {}
            }
        }
    }
}

/// What each id of a scene names: the JSON report's `ids`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct IdTable {
    /// Object `i + 1`.
    pub objects: Vec<ObjectName>,
    /// Material `i + 1`.
    pub materials: Vec<MaterialName>,
}

/// An object id's entry.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectName {
    /// The id.
    pub id: u32,
    /// The object's `name`, or its mesh.
    pub name: String,
    /// The scene's `mesh` value.
    pub mesh: String,
}

/// A material id's entry.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MaterialName {
    /// The id.
    pub id: u32,
    /// The MTL material's name, or `"NAME.material"` for an object's own `[object.material]`.
    pub name: String,
    /// The id of the object it was first used by.
    pub object: u32,
}

impl IdTable {
    /// The ids of a resolved scene: objects in scene order; materials in the order the
    /// objects' parts first use them, an object's own material and each MTL material (by
    /// mesh file and name) counted once.
    pub fn of(scene: &Scene, prepared: &Prepared) -> IdTable {
        let objects = object_names(scene);
        let mut materials: Vec<MaterialName> = Vec::new();
        for (i, o) in prepared.objects.iter().enumerate() {
            for part in &o.parts {
                let id = part.material_id as usize;
                if id > materials.len() {
                    materials.push(MaterialName {
                        id: part.material_id,
                        name: part.material_name.clone(),
                        object: i as u32 + 1,
                    });
                }
            }
        }
        IdTable { objects, materials }
    }

    /// The ids of a scene of built-in shapes only (the analytic backend's): one material
    /// per object, as [`IdTable::of`] gives them.
    pub fn of_builtins(scene: &Scene) -> IdTable {
        let objects = object_names(scene);
        let materials = objects
            .iter()
            .map(|o| MaterialName {
                id: o.id,
                name: format!("{}.material", o.name),
                object: o.id,
            })
            .collect();
        IdTable { objects, materials }
    }
}

/// Every object's id entry, in scene order.
fn object_names(scene: &Scene) -> Vec<ObjectName> {
    scene
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| ObjectName {
            id: i as u32 + 1,
            name: o.display_name(),
            mesh: o.mesh.clone(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_lists_name_the_bad_value() {
        for l in Layer::ALL {
            assert_eq!(Layer::parse(l.name()), Some(l));
            assert_eq!(l.exr_channels().len(), l.channels());
        }
        assert_eq!(
            Layer::parse_list("depth, normal,object_id").unwrap(),
            vec![Layer::Depth, Layer::Normal, Layer::ObjectId]
        );
        let e = Layer::parse_list("depth,nromal").unwrap_err().to_string();
        assert!(e.contains("\"nromal\""), "{e}");
    }

    #[test]
    fn a_spec_drops_colour_and_repeats_and_keeps_the_order() {
        let mut scene = Scene::default();
        scene.output.layers = vec![Layer::Normal, Layer::Color, Layer::Depth, Layer::Normal];
        let spec = LayerSpec::of(&scene, None);
        assert_eq!(spec.layers, vec![Layer::Normal, Layer::Depth]);
        assert_eq!(spec.background(Layer::Depth), f32::INFINITY);
        let spec = LayerSpec::of(&scene, Some(&[Layer::ObjectId]));
        assert_eq!(spec.layers, vec![Layer::ObjectId]);
        scene.output.background_depth = Some(0.0);
        assert_eq!(LayerSpec::of(&scene, None).background(Layer::Distance), 0.0);
    }

    #[test]
    fn a_surface_gives_depth_along_the_axis_and_distance_from_the_eye() {
        // Camera at (0, 0, 5) looking at the origin: a point 3 to the side and 4 ahead.
        let scene = Scene::default();
        let cam = crate::scene::CameraFrame::new(&scene.camera, 4, 4);
        let spec = LayerSpec {
            layers: vec![
                Layer::Depth,
                Layer::Distance,
                Layer::Position,
                Layer::Normal,
            ],
            normal_space: NormalSpace::Camera,
            ..LayerSpec::default()
        };
        let mut layers = Layers::background(&spec, 4, 4);
        let s = Surface {
            position: glam::DVec3::new(3.0, 0.0, -4.0),
            normal: glam::DVec3::X,
            object_id: 1,
            material_id: 1,
            shadow: crate::layers::LIT,
        };
        layers.write(1, 2, &s, &cam, &spec);
        assert_eq!(layers.get(Layer::Depth).unwrap().at(1, 2), vec![4.0]);
        assert_eq!(layers.get(Layer::Distance).unwrap().at(1, 2), vec![5.0]);
        assert_eq!(
            layers.get(Layer::Position).unwrap().at(1, 2),
            vec![3.0, 0.0, 1.0]
        );
        // World +x is the camera's right.
        let n = layers.get(Layer::Normal).unwrap().at(1, 2);
        assert!((n[0] - 1.0).abs() < 1e-7 && n[1].abs() < 1e-7 && n[2].abs() < 1e-7);
        assert_eq!(
            layers.get(Layer::Depth).unwrap().at(0, 0),
            vec![f64::INFINITY]
        );
    }
}
