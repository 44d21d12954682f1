//! How a shadow map is read, once for the GPU and its f64 mirror: the automatic bias, the
//! filters, and the mirror itself, which builds the GPU's maps by casting a ray through
//! each texel's centre and reads them by the same rules, so that a disagreement between the
//! two is a bug rather than the method's error (docs/shadows.md).
//!
//! **The bias.** A map stores, per texel, the depth along its axis (`z`, the view's
//! forward direction) of the nearest caster on the ray through the texel's centre; a
//! receiver at `P` is compared with the texels of its filter's footprint, whose centres lie
//! up to `r` texels from `P`'s own ray (`w` world units each at `P`'s depth). Where the
//! receiver's plane is tilted by `β` from the map's axis (the angle between its geometric
//! normal `g` and the axis), its depth under a texel centre `r w` across can be
//! `r w tan β` nearer (in `z`) than under `P`, which is acne. sheen moves the point it looks
//! up along `g` (turned towards the light) by
//!
//! `o = w (r + 1/2) sin β + 2 e / cos φ`
//!
//! where `e` is the depth format's error at `P` (32-bit float depth: `2^-20` of the
//! orthographic depth range, or of `z` for a perspective view, whose depth is stored as
//! `near / z`) and `φ` the angle between `P`'s ray and the axis (0 for orthographic). Along
//! its ray, moved by `o`, the point is `o cos φ / cos θ` nearer in `z` than the receiver's
//! plane (`θ` the angle between `g` and the ray), while the plane under the farthest tap is
//! at most `r w sin β cos φ / cos θ` nearer than under `P`: the move beats it by
//! `(w sin β / 2) cos φ / cos θ + 2 e / cos θ`. So a planar receiver never shadows itself,
//! at any angle and map size, and no number is left for the user to tune. `r` is `√2 / 2`
//! for `hard` (the nearest texel's centre) and `2√2` for `pcf` (its 4x4 footprint). For an
//! orthographic map the rays are the axis: `β = θ`, `φ = 0`.

#![forbid(unsafe_code)]

use super::bvh::Bvh;
use super::shadow_views::{Plan, Projection, View};
use super::Prepared;
use crate::scene::{LightSample, SampleKind, ShadowFilter};
use glam::DVec3;
use std::collections::HashMap;
use std::sync::Mutex;

/// The depth format's relative error the bias allows for: 32-bit float depth holds
/// 24 bits, and rasterization's interpolation of it loses a few more.
pub const DEPTH_ERROR: f64 = 1.0 / (1u64 << 20) as f64;

/// How far (in texels) from the looked-up point's ray the farthest texel centre a filter
/// compares lies.
pub fn footprint(filter: ShadowFilter) -> f64 {
    match filter {
        ShadowFilter::Hard => std::f64::consts::FRAC_1_SQRT_2,
        ShadowFilter::Pcf => 2.0 * std::f64::consts::SQRT_2,
    }
}

/// The normal offset `o` of the module's rule for a point of geometric normal `g` (unit)
/// in a map whose axis is `axis` (unit), where a texel is `texel` world units, the depth
/// format's error is `e` world units and `cos_ray` is the cosine of the angle between the
/// point's ray and the axis. Mirror: `normal_offset` in shadows.glsl.
pub fn normal_offset(
    g: DVec3,
    axis: DVec3,
    texel: f64,
    e: f64,
    cos_ray: f64,
    filter: ShadowFilter,
) -> f64 {
    let cos = g.dot(axis).abs().min(1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    texel * (footprint(filter) + 0.5) * sin + 2.0 * e / cos_ray.max(0.25)
}

/// The depth error of a view at a point `z` along it: what [`DEPTH_ERROR`] is in world
/// units there.
pub fn depth_error(view: &View, z: f64) -> f64 {
    match view.projection {
        Projection::Orthographic => DEPTH_ERROR * (view.far - view.near),
        Projection::Perspective => DEPTH_ERROR * z.abs(),
    }
}

/// The 4x4 texel weights of `pcf` along one axis, for a point whose texel coordinate (in
/// texel units, centres at half-integers) is `t`: texels `floor(t - 1/2) - 1 + k` for
/// `k = 0..4`, weighted `1 - f, 1, 1, f` (of 3) with `f` the fraction of `t - 1/2` taken
/// to 1/256 of a texel, as a sampler's bilinear weights are. The sum of three bilinear taps
/// one texel apart: a tent over three texels. The quantized weights make every product and
/// sum exact in f32 too, so a footprint that lets the point through everywhere is exactly
/// 1 on the GPU. Mirror: `pcf_weights` in shadows.glsl.
pub fn pcf_weights(t: f64) -> (i64, [f64; 4]) {
    let s = t - 0.5;
    let base = s.floor();
    let f = ((s - base) * 256.0).round() / 256.0;
    (base as i64 - 1, [1.0 - f, 1.0, 1.0, f])
}

/// The direction towards `sample` from `p`, unit.
fn towards(p: DVec3, sample: &LightSample) -> DVec3 {
    match sample.kind {
        SampleKind::Directional => sample.position,
        SampleKind::Point => (sample.position - p).normalize_or_zero(),
    }
}

/// A visibility that may lie anywhere between two values: where the GPU's arithmetic can
/// round one texel's comparison or one tap's choice either way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// The least it can be.
    pub lo: f64,
    /// The most.
    pub hi: f64,
}

impl Bounds {
    const LIT: Bounds = Bounds { lo: 1.0, hi: 1.0 };

    /// The middle, what the mirror renders with.
    pub fn mid(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }
}

/// One view's casters and the texels read so far.
struct MirrorView {
    view: View,
    casters: Bvh,
    /// Per texel, the depth interval the GPU can have stored there (reversed: greater is
    /// nearer; 0 where nothing is).
    texels: Mutex<HashMap<(i64, i64), (f64, f64)>>,
}

/// The f64 mirror of a frame's shadow maps: the same views ([`super::shadow_views::plan`]),
/// each texel's depth by a ray through its centre against the view's casters, read with
/// the same bias and filter.
pub struct MapMirror {
    filter: ShadowFilter,
    /// Per light sample index: its layout and views.
    views: HashMap<usize, (super::shadow_views::Layout, Vec<Option<MirrorView>>)>,
}

impl MapMirror {
    /// The maps the GPU renders for the frame of `p` whose views are `plan`.
    pub fn new(p: &Prepared, plan: &Plan) -> MapMirror {
        let views = plan
            .samples
            .iter()
            .map(|s| {
                let faces = s
                    .faces
                    .iter()
                    .map(|f| {
                        let f = f.as_ref()?;
                        let triangles = f
                            .casters
                            .iter()
                            .flat_map(|&i| {
                                let o = &p.objects[i];
                                o.mesh.triangles.iter().map(move |t| {
                                    t.map(|k| {
                                        o.model.transform_point3(o.mesh.positions[k as usize])
                                    })
                                })
                            })
                            .collect();
                        Some(MirrorView {
                            view: f.view,
                            casters: Bvh::new(triangles),
                            texels: Mutex::new(HashMap::new()),
                        })
                    })
                    .collect();
                (s.sample, (s.layout, faces))
            })
            .collect();
        MapMirror {
            filter: p.shadow_settings.filter,
            views,
        }
    }

    /// How much of light sample `index` reaches camera-relative `p` whose geometric normal
    /// is `g`, as the GPU's maps say.
    pub fn visibility(&self, index: usize, sample: &LightSample, p: DVec3, g: DVec3) -> Bounds {
        let Some((layout, faces)) = self.views.get(&index) else {
            return Bounds::LIT;
        };
        let face = match layout {
            super::shadow_views::Layout::Single => 0,
            super::shadow_views::Layout::Cube => {
                super::shadow_views::cube_face(p - sample.position)
            }
        };
        let Some(Some(mv)) = faces.get(face) else {
            return Bounds::LIT;
        };
        let l = towards(p, sample);
        let g = if g.dot(l) < 0.0 { -g } else { g };
        let view = &mv.view;
        let z = view.local(p).z;
        let cos_ray = match view.projection {
            Projection::Orthographic => 1.0,
            Projection::Perspective => z / (p - view.origin).length().max(f64::MIN_POSITIVE),
        };
        let offset = normal_offset(
            g,
            view.forward,
            view.texel_size(p),
            depth_error(view, z),
            cos_ray,
            self.filter,
        );
        let q = p + g * offset;
        let c = view.clip().project_point3(q);
        let res = f64::from(view.resolution);
        let (tx, ty) = ((c.x + 1.0) * 0.5 * res, (c.y + 1.0) * 0.5 * res);
        let reference = c.z;
        if !(0.0..=res).contains(&tx) || !(0.0..=res).contains(&ty) || !reference.is_finite() {
            return Bounds::LIT;
        }
        // Each texel's comparison: 1 lit, 0 shadowed, or either where the stored depth's
        // interval straddles the reference.
        let compare = |x: i64, y: i64| -> (f64, f64) {
            let (lo, hi) = mv.depth(x, y);
            let slack = 1e-6 * reference.abs();
            if hi <= reference - slack {
                (1.0, 1.0)
            } else if lo > reference + slack {
                (0.0, 0.0)
            } else {
                (0.0, 1.0)
            }
        };
        // A texel coordinate within this of a texel boundary may be rounded to either side.
        const CHOICE: f64 = 1e-3;
        match self.filter {
            ShadowFilter::Hard => {
                let pick = |t: f64| {
                    let k = t.floor();
                    let f = t - k;
                    let mut ks = vec![k as i64];
                    if f < CHOICE {
                        ks.push(k as i64 - 1);
                    }
                    if f > 1.0 - CHOICE {
                        ks.push(k as i64 + 1);
                    }
                    ks
                };
                let (mut lo, mut hi) = (1.0f64, 0.0f64);
                for x in pick(tx) {
                    for y in pick(ty) {
                        let (a, b) = compare(x, y);
                        lo = lo.min(a);
                        hi = hi.max(b);
                    }
                }
                Bounds { lo, hi }
            }
            ShadowFilter::Pcf => {
                // The weights move continuously with the coordinate; the rounding of the
                // base texel is the one choice (a weight of 0 against one of 1/3 there).
                let mut options = vec![(tx, ty)];
                for (dx, dy) in [(CHOICE, 0.0), (-CHOICE, 0.0), (0.0, CHOICE), (0.0, -CHOICE)] {
                    let (a, b) = (tx + dx, ty + dy);
                    if pcf_weights(a).0 != pcf_weights(tx).0
                        || pcf_weights(b).0 != pcf_weights(ty).0
                    {
                        options.push((a, b));
                    }
                }
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for (ax, ay) in options {
                    let ((bx, wx), (by, wy)) = (pcf_weights(ax), pcf_weights(ay));
                    // The lit taps' share of the weight, 9 in all.
                    let (mut a, mut b) = (0.0, 0.0);
                    for (j, wyj) in wy.iter().enumerate() {
                        for (i, wxi) in wx.iter().enumerate() {
                            let (c0, c1) = compare(bx + i as i64, by + j as i64);
                            a += wxi * wyj * c0;
                            b += wxi * wyj * c1;
                        }
                    }
                    lo = lo.min(a / 9.0);
                    hi = hi.max(b / 9.0);
                }
                Bounds { lo, hi }
            }
        }
    }
}

impl MirrorView {
    /// The depth interval at texel `(x, y)`: the nearest caster along the rays through its
    /// centre and four points 1/64 texel from it, so a centre the rasterizer's snapped edges
    /// may cover or not has both; nothing (0) past the map's edge, as the GPU reads it.
    fn depth(&self, x: i64, y: i64) -> (f64, f64) {
        let n = i64::from(self.view.resolution);
        if !(0..n).contains(&x) || !(0..n).contains(&y) {
            return (0.0, 0.0);
        }
        if let Some(d) = self
            .texels
            .lock()
            .ok()
            .and_then(|t| t.get(&(x, y)).copied())
        {
            return d;
        }
        let res = f64::from(self.view.resolution);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (ox, oy) in [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let u = (x as f64 + 0.5 + ox / 64.0) / res * 2.0 - 1.0;
            let v = (y as f64 + 0.5 + oy / 64.0) / res * 2.0 - 1.0;
            let d = self.ray_depth(u, v);
            lo = lo.min(d);
            hi = hi.max(d);
        }
        if let Ok(mut t) = self.texels.lock() {
            t.insert((x, y), (lo, hi));
        }
        (lo, hi)
    }

    /// The stored depth along the map's ray at normalized `(u, v)`: `near / z` (perspective)
    /// or `(far - z) / (far - near)` (orthographic) of the nearest caster within the view's
    /// depth range, 0 where none is.
    fn ray_depth(&self, u: f64, v: f64) -> f64 {
        let w = &self.view;
        let [x0, x1, y0, y1] = w.window;
        let (x, y) = (
            x0 + (u + 1.0) * 0.5 * (x1 - x0),
            y0 + (v + 1.0) * 0.5 * (y1 - y0),
        );
        match w.projection {
            Projection::Orthographic => {
                let o = w.origin + w.right * x + w.up * y;
                match self.casters.nearest(o, w.forward, w.near, w.far) {
                    Some(z) => (w.far - z) / (w.far - w.near),
                    None => 0.0,
                }
            }
            Projection::Perspective => {
                let d = w.right * x + w.up * y + w.forward;
                match self.casters.nearest(w.origin, d, w.near, f64::INFINITY) {
                    Some(z) => w.near / z,
                    None => 0.0,
                }
            }
        }
    }
}
