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
            Projection::Perspective => match c.intrinsics {
                None => DMat4::perspective_rh(c.fov_y_degrees.to_radians(), aspect, c.far, c.near),
                Some(k) => pinhole(k, width, height, c.near, c.far),
            },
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

/// The projection of pinhole intrinsics: a camera-space point `(x, y, z)` in front of the
/// camera (`d = -z > 0`) lands at pixel `(fx·x/d + cx, -fy·y/d + cy)`, pixel centres at
/// integers; before the y flip that is NDC `x = 2(u + ½)/W - 1`, `y = 1 - 2(v + ½)/H`.
/// The depth rows are the reverse-Z ones of the field-of-view camera.
fn pinhole([fx, fy, cx, cy]: [f64; 4], width: u32, height: u32, near: f64, far: f64) -> DMat4 {
    let (w, h) = (f64::from(width), f64::from(height));
    let mut m = DMat4::perspective_rh(std::f64::consts::FRAC_PI_2, 1.0, far, near);
    m.x_axis.x = 2.0 * fx / w;
    m.y_axis.y = 2.0 * fy / h;
    m.z_axis.x = 1.0 - 2.0 * (cx + 0.5) / w;
    m.z_axis.y = 2.0 * (cy + 0.5) / h - 1.0;
    m
}

/// The axes of a camera-to-world pose matrix.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PoseConvention {
    /// OpenGL's (pyrender, trimesh, Blender): x right, y up, the camera looks along -z.
    #[default]
    OpenGl,
    /// OpenCV's (most calibration and SLAM tools): x right, y down, it looks along +z.
    OpenCv,
}

impl Camera {
    /// This camera placed by a 4x4 camera-to-world `pose` (row-major, `pose[r][c]`; the
    /// last column is the eye, the last row `0 0 0 1`), its projection kept. The rotation
    /// must be orthonormal to 1e-6: a pose with scale or shear is refused rather than
    /// silently read as some other camera.
    pub fn with_pose(
        &self,
        pose: [[f64; 4]; 4],
        convention: PoseConvention,
    ) -> crate::Result<Camera> {
        let bad = |m: String| Err(crate::Error::Value(format!("pose: {m}")));
        if let Some((r, c)) = (0..16)
            .map(|k| (k / 4, k % 4))
            .find(|&(r, c)| !pose[r][c].is_finite())
        {
            return bad(format!("[{r}][{c}] = {} is not finite", pose[r][c]));
        }
        if pose[3] != [0.0, 0.0, 0.0, 1.0] {
            return bad(format!("the last row is {:?}, not [0, 0, 0, 1]", pose[3]));
        }
        let col = |c: usize| DVec3::new(pose[0][c], pose[1][c], pose[2][c]);
        let r = DMat3::from_cols(col(0), col(1), col(2));
        let off = (r.transpose() * r - DMat3::IDENTITY)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        if off > 1e-6 || r.determinant() < 0.0 {
            return bad(format!(
                "the rotation (the upper 3x3) is not a rotation (|RᵀR - I| = {off:.1e}, det = {:.3}): remove scale, shear and mirroring",
                r.determinant()
            ));
        }
        let (forward, up) = match convention {
            PoseConvention::OpenGl => (-col(2), col(1)),
            PoseConvention::OpenCv => (col(2), -col(1)),
        };
        let eye = col(3);
        Ok(Camera {
            position: eye.to_array(),
            look_at: (eye + forward).to_array(),
            up: up.to_array(),
            ..self.clone()
        })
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

    /// Framebuffer coordinates (pixel edges at integers, y down) of a world point.
    fn pixel(c: &CameraFrame, world: DVec3, w: u32, h: u32) -> (f64, f64) {
        let n = clip(c, world);
        (
            (n.x + 1.0) / 2.0 * f64::from(w),
            (n.y + 1.0) / 2.0 * f64::from(h),
        )
    }

    #[test]
    fn intrinsics_put_a_point_where_the_pinhole_formula_does() {
        let cam = Camera {
            position: [0.0; 3],
            look_at: [0.0, 0.0, -1.0],
            intrinsics: Some([100.0, 120.0, 30.5, 20.0]),
            ..Camera::default()
        };
        let f = CameraFrame::new(&cam, 64, 48);
        // u = fx x/d + cx = 100 (0.2 / 2) + 30.5; v = fy (-y)/d + cy = 120 (0.1 / 2) + 20,
        // and a pixel's centre is half a pixel in from its edge.
        let (x, y) = pixel(&f, DVec3::new(0.2, -0.1, -2.0), 64, 48);
        assert!(
            (x - (40.5 + 0.5)).abs() < 1e-9 && (y - (26.0 + 0.5)).abs() < 1e-9,
            "{x} {y}"
        );
        // Depth stays reverse-Z.
        assert!((clip(&f, DVec3::new(0.0, 0.0, -cam.near)).z - 1.0).abs() < 1e-12);
    }

    #[test]
    fn centred_intrinsics_are_the_field_of_view_camera() {
        let (w, h) = (80u32, 50u32);
        let base = Camera::default();
        let fy = f64::from(h) / 2.0 / (base.fov_y_degrees.to_radians() / 2.0).tan();
        let pinhole = Camera {
            intrinsics: Some([
                fy,
                fy,
                (f64::from(w) - 1.0) / 2.0,
                (f64::from(h) - 1.0) / 2.0,
            ]),
            ..base.clone()
        };
        let (a, b) = (
            CameraFrame::new(&base, w, h),
            CameraFrame::new(&pinhole, w, h),
        );
        assert!(
            a.view_proj.abs_diff_eq(b.view_proj, 1e-12),
            "{:?}\n{:?}",
            a.view_proj,
            b.view_proj
        );
    }

    #[test]
    fn a_pose_places_the_camera_in_either_convention() {
        // The camera at (1, 2, 3) turned 90 degrees about y: OpenGL's -z (its view) is world -x.
        let gl = [
            [0.0, 0.0, 1.0, 1.0],
            [0.0, 1.0, 0.0, 2.0],
            [-1.0, 0.0, 0.0, 3.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let c = Camera::default()
            .with_pose(gl, PoseConvention::OpenGl)
            .unwrap();
        assert_eq!(
            (c.position, c.look_at, c.up),
            ([1.0, 2.0, 3.0], [0.0, 2.0, 3.0], [0.0, 1.0, 0.0])
        );
        assert_eq!(c.fov_y_degrees, Camera::default().fov_y_degrees);
        // The same camera in OpenCV's axes: y and z flipped.
        let cv = [
            [0.0, 0.0, -1.0, 1.0],
            [0.0, -1.0, 0.0, 2.0],
            [-1.0, 0.0, 0.0, 3.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let d = Camera::default()
            .with_pose(cv, PoseConvention::OpenCv)
            .unwrap();
        assert_eq!((d.position, d.look_at, d.up), (c.position, c.look_at, c.up));
        let mut scaled = gl;
        scaled[0][2] = 2.0;
        let e = Camera::default()
            .with_pose(scaled, PoseConvention::OpenGl)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("pose: the rotation"), "{e}");
        let mut nan = gl;
        nan[1][3] = f64::NAN;
        let e = Camera::default()
            .with_pose(nan, PoseConvention::OpenGl)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("pose: [1][3] = NaN"), "{e}");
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
