//! The camera as matrices, in camera-relative world space.
//!
//! Everything sheen renders is first translated so the eye sits at the origin (in f64), and
//! only then rounded to f32 for the GPU. Far from the world origin this keeps vertex positions
//! small where precision matters: near the viewer.

use super::Camera;
use glam::{DMat3, DMat4, DVec3, DVec4};
use serde::{Deserialize, Serialize};

/// Perspective or orthographic projection.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Projection {
    /// Pinhole camera; V points from the surface to the eye.
    #[default]
    Perspective,
    /// Parallel projection; V is the same everywhere.
    Orthographic,
}

/// A camera resolved for one image size.
#[derive(Clone, Debug)]
pub struct CameraFrame {
    /// Eye position in world space; the origin of camera-relative space.
    pub eye: DVec3,
    /// Camera-relative world space to Vulkan clip space (y down, reverse-Z depth 1 at near).
    pub view_proj: DMat4,
    /// For orthographic cameras, the constant unit vector towards the viewer.
    pub ortho_view_dir: Option<DVec3>,
    /// Camera-relative world space to camera space, a rotation (OpenGL's camera axes: x
    /// right, y up, z towards the viewer); the output layers' `depth` is `-z` of it.
    pub view: DMat3,
}

impl CameraFrame {
    /// Resolves the camera for an image of `width` x `height` pixels.
    pub fn new(c: &Camera, width: u32, height: u32) -> Self {
        let eye = DVec3::from(c.position);
        let forward = (DVec3::from(c.look_at) - eye).normalize();
        let view = DMat4::look_to_rh(DVec3::ZERO, forward, DVec3::from(c.up));
        let aspect = f64::from(width) / f64::from(height);
        // Reverse-Z: near maps to depth 1 and far to 0, so float depth keeps its precision
        // where perspective squeezes it. glam's builders map their first plane to 0, hence
        // the swapped arguments.
        let proj = match c.projection {
            Projection::Perspective => {
                DMat4::perspective_rh(c.fov_y_degrees.to_radians(), aspect, c.far, c.near)
            }
            Projection::Orthographic => {
                let h = c.view_height / 2.0;
                let w = h * aspect;
                DMat4::orthographic_rh(-w, w, -h, h, c.far, c.near)
            }
        };
        // Vulkan's window y grows downwards; flipping clip y puts +y of the view at row 0.
        let flip = DMat4::from_diagonal(DVec4::new(1.0, -1.0, 1.0, 1.0));
        CameraFrame {
            eye,
            view_proj: flip * proj * view,
            ortho_view_dir: match c.projection {
                Projection::Perspective => None,
                Projection::Orthographic => Some(-forward),
            },
            view: DMat3::from_mat4(view),
        }
    }

    /// The unit vector the camera looks along, in world space.
    pub fn forward(&self) -> DVec3 {
        -self.view.row(2)
    }

    /// V at a camera-relative point `p`.
    pub fn view_dir(&self, p: DVec3) -> DVec3 {
        match self.ortho_view_dir {
            Some(v) => v,
            None => (-p).normalize_or_zero(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip(c: &CameraFrame, world: DVec3) -> DVec3 {
        let p = c.view_proj * (world - c.eye).extend(1.0);
        p.truncate() / p.w
    }

    #[test]
    fn reverse_z_and_y_down() {
        let cam = Camera::default();
        let f = CameraFrame::new(&cam, 100, 100);
        let near = clip(&f, DVec3::new(0.0, 0.0, 5.0 - cam.near));
        let far = clip(&f, DVec3::new(0.0, 0.0, 5.0 - cam.far));
        assert!((near.z - 1.0).abs() < 1e-12 && far.z.abs() < 1e-12);
        // A point above the look-at point lands in the top half: NDC y < 0 in Vulkan.
        assert!(clip(&f, DVec3::new(0.0, 0.5, 0.0)).y < 0.0);
        assert!(clip(&f, DVec3::new(0.5, 0.0, 0.0)).x > 0.0);
    }

    #[test]
    fn orthographic_view_height_fills_the_image() {
        let cam = Camera {
            projection: Projection::Orthographic,
            view_height: 4.0,
            ..Camera::default()
        };
        let f = CameraFrame::new(&cam, 200, 100);
        let top = clip(&f, DVec3::new(0.0, 2.0, 0.0));
        let right = clip(&f, DVec3::new(4.0, 0.0, 0.0));
        assert!((top.y + 1.0).abs() < 1e-12 && (right.x - 1.0).abs() < 1e-12);
        assert_eq!(f.view_dir(DVec3::new(3.0, 1.0, -7.0)), DVec3::Z);
    }
}
