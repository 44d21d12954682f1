//! Where each shadow map looks: the views the GPU renders shadow maps from, fitted per
//! frame to what can matter, and shared with the f64 mirror of the maps
//! ([`super::shadow_maps`]) so the two read the same maps.
//!
//! For each point source of a light with shadows (docs/shadows.md):
//!
//! - the **receivers** that matter are the parts of the objects that receive shadows which
//!   the camera can see (each object's box clipped to the camera's frustum), cut to where
//!   the source emits (a rect sample's front half-space, a spot's cone);
//! - a **directional** light gets one orthographic view along its direction, its window
//!   the receivers' extent across the light intersected with that of the casters that
//!   overlap it, so that a small object on a huge floor gets its texels;
//! - a **point-like** source (point, spot, a rect's or tube's quadrature point) gets one
//!   perspective view about the directions towards the receivers when they lie within
//!   [`SINGLE_VIEW_DEGREES`] of their mean, fitted to them and to the casters likewise;
//!   else six cube faces (each a 90° frustum with a margin), of which only the faces that
//!   hold both a receiver and a caster are rendered;
//! - every window is widened by [`MARGIN_TEXELS`] so the filter's taps near an edge read
//!   texels of the map; a point outside every window is lit, since no caster covers it.
//!
//! A view none of whose casters can reach a visible receiver is not made, and where no
//! view is made for any light, the frame draws without shadows at all.

#![forbid(unsafe_code)]

use super::bvh::Aabb;
use super::convex::{clip_planes, Plane, Polytope};
use super::Prepared;
use crate::scene::{LightSample, SampleKind, ShadowResolution};
use glam::{DMat4, DVec3, DVec4};

/// Texels beyond a fitted window on each side: the PCF footprint's two and one to spare.
pub const MARGIN_TEXELS: f64 = 3.0;

/// The widest half-angle a single perspective view covers before the cube's six faces
/// are used instead: past it, texels at the edge of one view are more than four times the
/// size of those at its centre.
pub const SINGLE_VIEW_DEGREES: f64 = 60.0;

/// A perspective view's near plane as a fraction of the distance to its farthest
/// receiver. Depth is stored reversed (`near / z`), whose relative precision does not
/// depend on `near`, so it can be this small and no occluder near the light is clipped.
pub const NEAR_FRACTION: f64 = 1e-7;

/// How a view projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Along the light's direction (directional lights).
    Orthographic,
    /// From the source's position.
    Perspective,
}

/// One shadow map's view, camera-relative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Orthographic or perspective.
    pub projection: Projection,
    /// The source's position (perspective), or the origin (orthographic).
    pub origin: DVec3,
    /// The map's x axis.
    pub right: DVec3,
    /// The map's y axis (texel rows grow along it).
    pub up: DVec3,
    /// The direction it looks along: depth grows along it.
    pub forward: DVec3,
    /// `[x0, x1, y0, y1]`: the window in the view's plane, in world units (orthographic)
    /// or as tangents of the angle off `forward` (perspective).
    pub window: [f64; 4],
    /// Distance of the near plane along `forward`.
    pub near: f64,
    /// Distance of the far plane (orthographic; a perspective view has none).
    pub far: f64,
    /// Texels per side.
    pub resolution: u32,
}

impl View {
    /// `p` in the view's frame: along right, up and forward from its origin.
    pub fn local(&self, p: DVec3) -> DVec3 {
        let q = p - self.origin;
        DVec3::new(q.dot(self.right), q.dot(self.up), q.dot(self.forward))
    }

    /// Camera-relative world space to the map's clip space: `x, y` in `[-1, 1]` over the
    /// window, and reversed depth, `z / w` 1 at the near plane and falling with distance
    /// (`near / z` for perspective, linear to 0 at the far plane for orthographic).
    pub fn clip(&self) -> DMat4 {
        let [x0, x1, y0, y1] = self.window;
        let (cx, hx) = (0.5 * (x0 + x1), 0.5 * (x1 - x0));
        let (cy, hy) = (0.5 * (y0 + y1), 0.5 * (y1 - y0));
        // Rows of the view matrix (translation folded in).
        let row = |a: DVec3| a.extend(-a.dot(self.origin));
        let (r, u, f) = (row(self.right), row(self.up), row(self.forward));
        let rows: [DVec4; 4] = match self.projection {
            Projection::Orthographic => [
                (r - DVec4::W * cx) / hx,
                (u - DVec4::W * cy) / hy,
                (DVec4::W * self.far - f) / (self.far - self.near),
                DVec4::W,
            ],
            Projection::Perspective => [
                (r - f * cx) / hx,
                (u - f * cy) / hy,
                DVec4::W * self.near,
                f,
            ],
        };
        DMat4::from_cols(rows[0], rows[1], rows[2], rows[3]).transpose()
    }

    /// The world size of one texel at `p`.
    pub fn texel_size(&self, p: DVec3) -> f64 {
        let [x0, x1, y0, y1] = self.window;
        let side = (x1 - x0).max(y1 - y0) / f64::from(self.resolution);
        match self.projection {
            Projection::Orthographic => side,
            Projection::Perspective => side * self.local(p).z.max(0.0),
        }
    }
}

/// How a source's views are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// One view (`faces[0]`).
    Single,
    /// Six cube faces, `faces[2a + s]` looking along `+axis a` (`s = 0`) or `-axis a`.
    Cube,
}

/// One view to render, and the objects to draw into it.
#[derive(Clone, Debug, PartialEq)]
pub struct Face {
    /// Where it looks.
    pub view: View,
    /// Indices of the casting objects that can cast into it.
    pub casters: Vec<usize>,
}

/// The views of one light sample.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleViews {
    /// Its index in [`Prepared::lights`].
    pub sample: usize,
    /// One view or a cube.
    pub layout: Layout,
    /// `Single`: `faces[0]`; `Cube`: one per face; `None` where none is rendered.
    pub faces: [Option<Face>; 6],
}

impl SampleViews {
    /// The view a point at camera-relative `p` reads, if any: the only one, or the cube
    /// face of `p - source`'s largest coordinate (ties to the lower axis, as the shaders
    /// break them).
    pub fn face_for(&self, p: DVec3, source: DVec3) -> Option<&Face> {
        match self.layout {
            Layout::Single => self.faces[0].as_ref(),
            Layout::Cube => self.faces[cube_face(p - source)].as_ref(),
        }
    }

    /// How many views are rendered.
    pub fn count(&self) -> usize {
        self.faces.iter().flatten().count()
    }
}

/// The face `2a + s` of direction `d`: `a` its largest coordinate's axis (ties to the lower
/// axis), `s` 1 where that coordinate is negative. Mirror: `cube_face` in shadows.glsl.
pub fn cube_face(d: DVec3) -> usize {
    let a = d.abs();
    let axis = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    2 * axis + usize::from(d[axis] < 0.0)
}

/// Every view of a frame, per shadowed light sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    /// One entry per light sample with shadows that has a view rendered.
    pub samples: Vec<SampleViews>,
    /// What was left out, and why, for `--explain` and the report.
    pub left_out: Vec<String>,
}

impl Plan {
    /// How many views are rendered.
    pub fn view_count(&self) -> usize {
        self.samples.iter().map(SampleViews::count).sum()
    }

    /// The views of light sample `sample`, if any is rendered.
    pub fn of_sample(&self, sample: usize) -> Option<&SampleViews> {
        self.samples.iter().find(|s| s.sample == sample)
    }
}

/// The resolution `[shadows] resolution` gives a source's maps in an image of
/// `width x height`: the number asked, or for `"auto"` (docs/shadows.md) twice the image's
/// larger side for a light's one directional or spot map, the side for a point light's
/// faces, and half of it for each of a rect's or tube's quadrature points, each a power of
/// two within 256 ..= 4096 (128 ..= 1024 for the quadrature points).
pub fn resolution_for(
    setting: ShadowResolution,
    sample: &LightSample,
    distributed: bool,
    width: u32,
    height: u32,
) -> u32 {
    match setting {
        ShadowResolution::Texels(n) => n,
        ShadowResolution::Auto => {
            let side = width.max(height).next_power_of_two();
            if distributed {
                (side / 2).clamp(128, 1024)
            } else if sample.kind == SampleKind::Directional || sample.cone.is_some() {
                (2 * side).clamp(256, 4096)
            } else {
                side.clamp(256, 4096)
            }
        }
    }
}

/// A casting object's box, camera-relative.
struct Caster {
    index: usize,
    shape: Polytope,
    flat: bool,
}

impl Caster {
    /// Whether it may cast onto receiver `r` (the object of that index).
    fn may_reach(&self, r: usize) -> bool {
        !(self.flat && r == self.index)
    }
}

/// An orthonormal frame whose third axis is `forward`.
fn frame(forward: DVec3) -> (DVec3, DVec3, DVec3) {
    let f = forward.normalize();
    let helper = if f.y.abs() < 0.9 { DVec3::Y } else { DVec3::X };
    let right = helper.cross(f).normalize();
    (right, f.cross(right), f)
}

/// The 2D box `[x0, x1, y0, y1]` of points.
fn rect_of(points: impl Iterator<Item = (f64, f64)>) -> Option<[f64; 4]> {
    let mut r = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for (x, y) in points {
        r = [r[0].min(x), r[1].max(x), r[2].min(y), r[3].max(y)];
    }
    (r[0] <= r[1] && r[2] <= r[3]).then_some(r)
}

fn overlap(a: &[f64; 4], b: &[f64; 4]) -> Option<[f64; 4]> {
    let r = [
        a[0].max(b[0]),
        a[1].min(b[1]),
        a[2].max(b[2]),
        a[3].min(b[3]),
    ];
    (r[0] <= r[1] && r[2] <= r[3]).then_some(r)
}

fn union(a: Option<[f64; 4]>, b: [f64; 4]) -> [f64; 4] {
    match a {
        None => b,
        Some(a) => [
            a[0].min(b[0]),
            a[1].max(b[1]),
            a[2].min(b[2]),
            a[3].max(b[3]),
        ],
    }
}

/// `window` widened by [`MARGIN_TEXELS`] of a map of `resolution` texels, which the
/// widened window spans; at least a tiny extent, so a flat receiver still has one.
fn widen(window: [f64; 4], resolution: u32, floor: f64) -> [f64; 4] {
    let side = (window[1] - window[0])
        .max(window[3] - window[2])
        .max(floor);
    let res = f64::from(resolution);
    let texel = side / (res - 2.0 * MARGIN_TEXELS).max(1.0);
    let m = MARGIN_TEXELS * texel;
    let (cx, cy) = (0.5 * (window[0] + window[1]), 0.5 * (window[2] + window[3]));
    let (hx, hy) = (
        0.5 * (window[1] - window[0]).max(floor) + m,
        0.5 * (window[3] - window[2]).max(floor) + m,
    );
    [cx - hx, cx + hx, cy - hy, cy + hy]
}

/// Plans the shadow views of a frame of `p`.
pub fn plan(p: &Prepared) -> Plan {
    let mut out = Plan::default();
    if !p.lights.iter().any(|l| l.shadow.is_some()) {
        return out;
    }
    let frustum = clip_planes(&p.camera.view_proj);
    let world_box = |o: &super::PreparedObject| Polytope::of_box(&o.bounds, &o.model);
    let receivers: Vec<(usize, Polytope)> = p
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| o.receive_shadows && !o.bounds.is_empty())
        .map(|(i, o)| (i, world_box(o).clip_all(&frustum)))
        .filter(|r| !r.1.is_empty())
        .collect();
    // A flat object (a plane, a quad) cannot shadow itself: its own box does not widen the
    // maps it casts into.
    let casters: Vec<Caster> = p
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| o.cast_shadows && !o.bounds.is_empty())
        .map(|(i, o)| {
            let d = o.bounds.max - o.bounds.min;
            Caster {
                index: i,
                shape: world_box(o),
                flat: d.min_element() <= 1e-12 * d.max_element(),
            }
        })
        .collect();
    // The scene's extent, below which a window is never taken to be.
    let extent = Aabb::of(receivers.iter().flat_map(|r| r.1.vertices()))
        .union(Aabb::of(casters.iter().flat_map(|c| c.shape.vertices())));
    let floor = 1e-9 * (1.0 + (extent.max - extent.min).length());
    let distributed = |s: &LightSample| {
        matches!(
            p.scene_lights.get(s.light as usize),
            Some(crate::scene::Light::Rect { .. } | crate::scene::Light::Tube { .. })
        )
    };
    let mut skipped: Vec<u32> = Vec::new();
    for (index, sample) in p.lights.iter().enumerate() {
        if sample.shadow.is_none() {
            continue;
        }
        let res = resolution_for(
            p.shadow_settings.resolution,
            sample,
            distributed(sample),
            p.width,
            p.height,
        );
        let views = match sample.kind {
            SampleKind::Directional => directional(index, sample, &receivers, &casters, res, floor),
            SampleKind::Point => point_like(index, sample, &receivers, &casters, res, floor),
        };
        match views {
            Some(v) if v.count() > 0 => out.samples.push(v),
            _ => {
                if !skipped.contains(&sample.light) {
                    skipped.push(sample.light);
                }
            }
        }
    }
    for light in skipped {
        if !out
            .samples
            .iter()
            .any(|s| p.lights[s.sample].light == light)
        {
            out.left_out.push(format!(
                "light[{light}]'s shadow maps: no caster can shadow a receiver the camera sees"
            ));
        }
    }
    out
}

fn directional(
    index: usize,
    sample: &LightSample,
    receivers: &[(usize, Polytope)],
    casters: &[Caster],
    res: u32,
    floor: f64,
) -> Option<SampleViews> {
    // The light travels against `position`, the unit vector towards it.
    let (right, up, forward) = frame(-sample.position);
    let mut view = View {
        projection: Projection::Orthographic,
        origin: DVec3::ZERO,
        right,
        up,
        forward,
        window: [0.0; 4],
        near: 0.0,
        far: 0.0,
        resolution: res,
    };
    // Each receiver's extent across the light and its deepest point.
    let rec: Vec<(usize, [f64; 4], f64)> = receivers
        .iter()
        .filter_map(|(i, r)| {
            let local: Vec<DVec3> = r.vertices().map(|v| view.local(v)).collect();
            let zmax = local.iter().map(|v| v.z).fold(f64::NEG_INFINITY, f64::max);
            Some((*i, rect_of(local.iter().map(|v| (v.x, v.y)))?, zmax))
        })
        .collect();
    let far = rec.iter().map(|r| r.2).fold(f64::NEG_INFINITY, f64::max);
    let mut window: Option<[f64; 4]> = None;
    let mut near = f64::INFINITY;
    let mut drawn = Vec::new();
    for c in casters {
        let local: Vec<DVec3> = c.shape.vertices().map(|v| view.local(v)).collect();
        let zmin = local.iter().map(|v| v.z).fold(f64::INFINITY, f64::min);
        let Some(r) = rect_of(local.iter().map(|v| (v.x, v.y))) else {
            continue;
        };
        let mut reaches = false;
        for (ri, rr, zmax) in &rec {
            if !c.may_reach(*ri) || zmin >= *zmax {
                continue;
            }
            if let Some(o) = overlap(&r, rr) {
                window = Some(union(window, o));
                reaches = true;
            }
        }
        if reaches {
            near = near.min(zmin);
            drawn.push(c.index);
        }
    }
    let window = window?;
    let depth = (far - near).max(floor);
    view.window = widen(window, res, floor);
    // A little room at both ends, so that nothing drawn sits exactly on a clip plane.
    view.near = near - 1e-3 * depth;
    view.far = far + 1e-3 * depth;
    Some(SampleViews {
        sample: index,
        layout: Layout::Single,
        faces: [
            Some(Face {
                view,
                casters: drawn,
            }),
            None,
            None,
            None,
            None,
            None,
        ],
    })
}

/// The planes of the pyramid from `apex` along `forward` whose sides lie `tan` off it
/// (kept side inside), across `right` and `up`.
fn pyramid(apex: DVec3, right: DVec3, up: DVec3, forward: DVec3, tan: f64) -> [Plane; 4] {
    [right, -right, up, -up].map(|side| Plane::through(apex, forward * tan - side))
}

fn point_like(
    index: usize,
    sample: &LightSample,
    receivers: &[(usize, Polytope)],
    casters: &[Caster],
    res: u32,
    floor: f64,
) -> Option<SampleViews> {
    let s = sample.position;
    // Where the source emits: a panel point's front, a spot's cone (its square pyramid).
    let mut emits: Vec<Plane> = Vec::new();
    if let Some(n) = sample.panel_normal {
        emits.push(Plane::through(s, n));
    }
    if let Some(cone) = sample.cone {
        let (r, u, f) = frame(cone.axis);
        let tan = cone.cos_outer.acos().tan();
        emits.extend(pyramid(s, r, u, f, tan));
    }
    let lit: Vec<(usize, Polytope)> = receivers
        .iter()
        .map(|(i, r)| (*i, r.clip_all(&emits)))
        .filter(|r| !r.1.is_empty())
        .collect();
    let dirs: Vec<DVec3> = lit
        .iter()
        .flat_map(|r| r.1.vertices())
        .map(|v| v - s)
        .filter(|d| d.length() > 0.0)
        .collect();
    if dirs.is_empty() {
        return None;
    }
    let reach = dirs.iter().map(|d| d.length()).fold(0.0, f64::max);
    let near = (NEAR_FRACTION * reach).max(f64::MIN_POSITIVE);
    let mean = dirs.iter().map(|d| d.normalize()).sum::<DVec3>();
    let single = mean.length() > 1e-9 && {
        let axis = mean.normalize();
        let cos_max = dirs
            .iter()
            .map(|d| d.normalize().dot(axis))
            .fold(1.0, f64::min);
        cos_max >= SINGLE_VIEW_DEGREES.to_radians().cos()
    };
    let mut faces: [Option<Face>; 6] = Default::default();
    if single {
        let (right, up, forward) = frame(mean);
        let mut view = View {
            projection: Projection::Perspective,
            origin: s,
            right,
            up,
            forward,
            window: [0.0; 4],
            near,
            far: 0.0,
            resolution: res,
        };
        // Only what lies in front of the source projects; behind it, nothing can cast.
        let front = [Plane::through(s + forward * near, forward)];
        let tangents = |shape: &Polytope| {
            let ahead = shape.clip_all(&front);
            rect_of(ahead.vertices().map(|v| {
                let l = view.local(v);
                (l.x / l.z, l.y / l.z)
            }))
        };
        let rec: Vec<(usize, [f64; 4])> = lit
            .iter()
            .filter_map(|(i, r)| Some((*i, tangents(r)?)))
            .collect();
        let mut window = None;
        let mut drawn = Vec::new();
        for c in casters {
            let Some(r) = tangents(&c.shape) else {
                continue;
            };
            let mut reaches = false;
            for (ri, rr) in &rec {
                if let (true, Some(o)) = (c.may_reach(*ri), overlap(&r, rr)) {
                    window = Some(union(window, o));
                    reaches = true;
                }
            }
            if reaches {
                drawn.push(c.index);
            }
        }
        view.window = widen(window?, res, floor / reach.max(floor));
        faces[0] = Some(Face {
            view,
            casters: drawn,
        });
        return Some(SampleViews {
            sample: index,
            layout: Layout::Single,
            faces,
        });
    }
    let tan = 1.0 + 2.0 * MARGIN_TEXELS / f64::from(res);
    for (f, face) in faces.iter_mut().enumerate() {
        let mut forward = DVec3::ZERO;
        forward[f / 2] = if f % 2 == 0 { 1.0 } else { -1.0 };
        let (right, up, _) = frame(forward);
        let walls = pyramid(s, right, up, forward, tan);
        let seen: Vec<usize> = lit
            .iter()
            .filter(|r| !r.1.clip_all(&walls).is_empty())
            .map(|r| r.0)
            .collect();
        let drawn: Vec<usize> = casters
            .iter()
            .filter(|c| {
                seen.iter().any(|&r| c.may_reach(r)) && !c.shape.clip_all(&walls).is_empty()
            })
            .map(|c| c.index)
            .collect();
        if drawn.is_empty() {
            continue;
        }
        *face = Some(Face {
            view: View {
                projection: Projection::Perspective,
                origin: s,
                right,
                up,
                forward,
                window: [-tan, tan, -tan, tan],
                near,
                far: 0.0,
                resolution: res,
            },
            casters: drawn,
        });
    }
    Some(SampleViews {
        sample: index,
        layout: Layout::Cube,
        faces,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(projection: Projection) -> View {
        View {
            projection,
            origin: DVec3::new(0.0, 4.0, 0.0),
            right: DVec3::X,
            up: DVec3::Z,
            forward: -DVec3::Y,
            window: [-1.0, 1.0, -0.5, 0.5],
            near: 0.5,
            far: 8.0,
            resolution: 256,
        }
    }

    #[test]
    fn clip_space_maps_the_window_and_reverses_depth() {
        let o = view(Projection::Orthographic).clip();
        let c = |m: &DMat4, p: DVec3| m.project_point3(p);
        // The window's corner at the near plane, and its centre at the far plane.
        let a = c(&o, DVec3::new(1.0, 3.5, 0.5));
        assert!((a - DVec3::new(1.0, 1.0, 1.0)).length() < 1e-12, "{a}");
        let b = c(&o, DVec3::new(0.0, -4.0, 0.0));
        assert!((b - DVec3::new(0.0, 0.0, 0.0)).length() < 1e-12, "{b}");
        let pv = view(Projection::Perspective);
        let m = pv.clip();
        // At depth 2, tangent (1, 0.5) is the window's corner; depth is near / z.
        let q = c(&m, DVec3::new(2.0, 2.0, 1.0));
        assert!((q - DVec3::new(1.0, 1.0, 0.25)).length() < 1e-12, "{q}");
        assert!((pv.texel_size(DVec3::new(0.0, 2.0, 0.0)) - 2.0 * 2.0 / 256.0).abs() < 1e-15);
    }

    #[test]
    fn cube_faces_go_to_the_largest_coordinate() {
        assert_eq!(cube_face(DVec3::new(2.0, 1.0, -1.0)), 0);
        assert_eq!(cube_face(DVec3::new(-2.0, 1.0, -1.0)), 1);
        assert_eq!(cube_face(DVec3::new(0.1, -3.0, 1.0)), 3);
        assert_eq!(cube_face(DVec3::new(0.1, 0.0, 1.0)), 4);
        // Ties go to the lower axis.
        assert_eq!(cube_face(DVec3::new(1.0, 1.0, 1.0)), 0);
    }
}
