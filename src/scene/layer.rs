//! The output layers a scene names (`[output] layers`, `normal_space`): plain data on the
//! scene's floor. What each one holds and how the backends fill it is in `crate::layers`.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// One output layer.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Layer {
    /// The shaded image (always rendered; naming it is allowed).
    Color,
    /// View-space z along the camera's forward axis, positive, scene units (OpenCV's,
    /// pyrender's and Open3D's depth).
    Depth,
    /// Euclidean distance from the eye, scene units (a ray tracer's and Kubric's depth).
    Distance,
    /// The shading normal the technique uses, unit length, world or camera space.
    Normal,
    /// World-space position.
    Position,
    /// 1-based index of the object in the scene (0: background).
    ObjectId,
    /// 1-based index of the material in the scene's `crate::layers::IdTable` (0: background).
    MaterialId,
    /// Per light with shadows (in scene order), the fraction of its point sources that
    /// reach the surface: 1 lit, 0 umbra (0 on the background).
    Shadow,
}

impl Layer {
    /// Every layer, in the order the docs list them.
    pub const ALL: [Layer; 8] = [
        Layer::Color,
        Layer::Depth,
        Layer::Distance,
        Layer::Normal,
        Layer::Position,
        Layer::ObjectId,
        Layer::MaterialId,
        Layer::Shadow,
    ];

    /// The name in scene files, on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Layer::Color => "color",
            Layer::Depth => "depth",
            Layer::Distance => "distance",
            Layer::Normal => "normal",
            Layer::Position => "position",
            Layer::ObjectId => "object_id",
            Layer::MaterialId => "material_id",
            Layer::Shadow => "shadow",
        }
    }

    /// The layer of a name.
    pub fn parse(s: &str) -> Option<Layer> {
        Layer::ALL.into_iter().find(|l| l.name() == s)
    }

    /// Values per pixel; for `shadow` the most, one per light with shadows (an image of
    /// it has as many as the scene has such lights: `LayerImage::channels`).
    pub fn channels(self) -> usize {
        match self {
            Layer::Color | Layer::Shadow => 4,
            Layer::Normal | Layer::Position => 3,
            Layer::Depth | Layer::Distance | Layer::ObjectId | Layer::MaterialId => 1,
        }
    }

    /// Whether the values are integer ids (never averaged, never interpolated).
    pub fn is_id(self) -> bool {
        matches!(self, Layer::ObjectId | Layer::MaterialId)
    }

    /// The channel names in an EXR file.
    pub fn exr_channels(self) -> &'static [&'static str] {
        match self {
            Layer::Color => &["R", "G", "B", "A"],
            Layer::Depth => &["Z"],
            Layer::Distance => &["distance"],
            Layer::Normal => &["N.X", "N.Y", "N.Z"],
            Layer::Position => &["P.X", "P.Y", "P.Z"],
            Layer::ObjectId => &["object_id"],
            Layer::MaterialId => &["material_id"],
            // Channel k is the k-th light with shadows, in scene order.
            Layer::Shadow => &["shadow.0", "shadow.1", "shadow.2", "shadow.3"],
        }
    }

    /// Parses a comma-separated list (`depth,normal,object_id`); the error names the value.
    pub fn parse_list(s: &str) -> Result<Vec<Layer>> {
        s.split(',')
            .map(str::trim)
            .filter(|n| !n.is_empty())
            .map(|n| {
                Layer::parse(n).ok_or_else(|| {
                    Error::Usage(format!(
                        "--layers: unknown layer {n:?} (expected {})",
                        Layer::ALL.map(Layer::name).join(", ")
                    ))
                })
            })
            .collect()
    }
}

/// The space normals are written in.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum NormalSpace {
    /// World space (the scene file's axes).
    #[default]
    World,
    /// Camera space with OpenGL's axes: x right, y up, z towards the viewer (a surface
    /// facing the camera has normal `(0, 0, 1)`).
    Camera,
}
