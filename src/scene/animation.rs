//! `[animation]`: a camera path, for rendering many frames of one scene in a batch.
//!
//! ```toml
//! [animation]
//! frames = 48                       # frames 0 ..= 47
//! [[animation.key]]
//! frame = 0
//! position = [0.0, 1.0, 5.0]
//! [[animation.key]]
//! frame = 47
//! position = [5.0, 1.0, 0.0]
//! look_at = [0.0, 0.5, 0.0]         # optional; the camera's look_at otherwise
//! ```
//!
//! Between keys the eye and the look-at point move linearly; before the first key and after
//! the last, the camera holds still. Everything else (`up`, projection, planes) stays as
//! in `[camera]`.

use super::Camera;
use serde::{Deserialize, Serialize};

/// The most frames one animation may have.
pub const MAX_FRAMES: u32 = 1_000_000;

/// A camera path.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Animation {
    /// Number of frames, 1 ..= 1e6.
    pub frames: u32,
    /// Camera keys, in increasing frame order.
    #[serde(default, rename = "key")]
    pub keys: Vec<CameraKey>,
}

/// The camera at one frame.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraKey {
    /// The frame this key holds for.
    pub frame: u32,
    /// Eye position.
    pub position: [f64; 3],
    /// The point looked at (default: the camera's).
    #[serde(default)]
    pub look_at: Option<[f64; 3]>,
}

impl Animation {
    /// The camera at `frame`.
    pub fn camera_at(&self, base: &Camera, frame: u32) -> Camera {
        let look = |k: &CameraKey| k.look_at.unwrap_or(base.look_at);
        let mut c = base.clone();
        let Some(first) = self.keys.first() else {
            return c;
        };
        let (a, b) = match self
            .keys
            .windows(2)
            .find(|w| w[0].frame <= frame && frame <= w[1].frame)
        {
            Some(w) => (&w[0], &w[1]),
            None if frame < first.frame => (first, first),
            None => {
                let last = self.keys.last().unwrap_or(first);
                (last, last)
            }
        };
        let t = if b.frame > a.frame {
            f64::from(frame - a.frame) / f64::from(b.frame - a.frame)
        } else {
            0.0
        };
        let lerp = |x: [f64; 3], y: [f64; 3]| std::array::from_fn(|i| x[i] + t * (y[i] - x[i]));
        c.position = lerp(a.position, b.position);
        c.look_at = lerp(look(a), look(b));
        c
    }

    /// Checks the path; the error names the key.
    pub fn check(&self, base: &Camera) -> Result<(), (String, String)> {
        if !(1..=MAX_FRAMES).contains(&self.frames) {
            return Err((
                "animation.frames".into(),
                format!("{} is outside 1 ..= {MAX_FRAMES}", self.frames),
            ));
        }
        if self.keys.is_empty() {
            return Err((
                "animation.key".into(),
                "an animation needs at least one [[animation.key]]".into(),
            ));
        }
        for (i, w) in self.keys.windows(2).enumerate() {
            if w[1].frame <= w[0].frame {
                return Err((
                    format!("animation.key[{}].frame", i + 1),
                    format!("{} does not come after {}", w[1].frame, w[0].frame),
                ));
            }
        }
        for (i, k) in self.keys.iter().enumerate() {
            if k.position
                .iter()
                .chain(k.look_at.iter().flatten())
                .any(|x| !x.is_finite())
            {
                return Err((
                    format!("animation.key[{i}]"),
                    "position and look_at must be finite".into(),
                ));
            }
            let cam = Camera {
                position: k.position,
                look_at: k.look_at.unwrap_or(base.look_at),
                ..base.clone()
            };
            super::validate::camera_only(&cam)
                .map_err(|(key, m)| (format!("animation.key[{i}] ({key})"), m))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_interpolate_linearly_and_hold_at_the_ends() {
        let a = Animation {
            frames: 11,
            keys: vec![
                CameraKey {
                    frame: 2,
                    position: [0.0, 0.0, 5.0],
                    look_at: None,
                },
                CameraKey {
                    frame: 6,
                    position: [4.0, 0.0, 5.0],
                    look_at: Some([1.0, 0.0, 0.0]),
                },
            ],
        };
        let base = Camera::default();
        assert_eq!(a.camera_at(&base, 0).position, [0.0, 0.0, 5.0]);
        assert_eq!(a.camera_at(&base, 4).position, [2.0, 0.0, 5.0]);
        assert_eq!(a.camera_at(&base, 4).look_at, [0.5, 0.0, 0.0]);
        assert_eq!(a.camera_at(&base, 10).position, [4.0, 0.0, 5.0]);
        assert!(a.check(&base).is_ok());
    }

    #[test]
    fn a_key_looking_along_up_is_refused() {
        let a = Animation {
            frames: 2,
            keys: vec![CameraKey {
                frame: 0,
                position: [0.0, 5.0, 0.0],
                look_at: None,
            }],
        };
        let e = a.check(&Camera::default()).unwrap_err();
        assert!(
            e.0.contains("animation.key[0]") && e.1.contains("parallel"),
            "{e:?}"
        );
    }
}
