//! Triangle setup, clipping and scan conversion in f64.

use super::is_screen;
use crate::layers::Surface;
use crate::scene::Interpolation;
use glam::{DVec3, DVec4};

/// Bits of sub-pixel precision vertices are snapped to (Vulkan's `subPixelPrecisionBits`;
/// lavapipe has 8, as most GPUs do).
pub const SUBPIXEL_BITS: u32 = 8;

/// Vulkan's standard sample locations for 1, 2, 4 and 8 samples, in pixel units from the
/// pixel's top-left corner.
pub fn sample_positions(samples: u32) -> &'static [(f64, f64)] {
    match samples {
        2 => &[(0.75, 0.75), (0.25, 0.25)],
        4 => &[
            (0.375, 0.125),
            (0.875, 0.375),
            (0.125, 0.625),
            (0.625, 0.875),
        ],
        8 => &[
            (0.5625, 0.3125),
            (0.4375, 0.6875),
            (0.8125, 0.5625),
            (0.3125, 0.1875),
            (0.1875, 0.8125),
            (0.0625, 0.4375),
            (0.6875, 0.9375),
            (0.9375, 0.0625),
        ],
        _ => &[(0.5, 0.5)],
    }
}

/// Up to twenty-one interpolated values (four vec3s, texture coordinates, a vec4 and a
/// sixth vec3). Each component is interpolated on its own, so the ones the layers add never
/// change those colour is computed from.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Varyings([f64; 21]);

impl Varyings {
    pub fn from3(a: DVec3, b: DVec3, c: DVec3) -> Self {
        let mut v = [0.0; 21];
        v[..9].copy_from_slice(&[a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z]);
        Varyings(v)
    }
    /// These with a fourth vec3 and texture coordinates.
    pub fn with_texture(mut self, d: DVec3, uv: glam::DVec2) -> Self {
        self.0[9..14].copy_from_slice(&[d.x, d.y, d.z, uv.x, uv.y]);
        self
    }
    /// These with a vec4 (a tangent, or a third colour part).
    pub fn with_fifth(mut self, e: glam::DVec4) -> Self {
        self.0[14..18].copy_from_slice(&e.to_array());
        self
    }
    /// These with a sixth vec3 last (a vertex's barycentric coordinates, where shadows
    /// need the triangle's per-vertex shares at the fragment).
    pub fn with_sixth(mut self, f: DVec3) -> Self {
        self.0[18..].copy_from_slice(&f.to_array());
        self
    }
    pub fn sixth(&self) -> DVec3 {
        DVec3::new(self.0[18], self.0[19], self.0[20])
    }
    pub fn fifth(&self) -> glam::DVec4 {
        glam::DVec4::new(self.0[14], self.0[15], self.0[16], self.0[17])
    }
    pub fn fourth(&self) -> DVec3 {
        DVec3::new(self.0[9], self.0[10], self.0[11])
    }
    pub fn uv(&self) -> glam::DVec2 {
        glam::DVec2::new(self.0[12], self.0[13])
    }
    /// `self - other`, component by component.
    pub fn minus(&self, other: &Varyings) -> Varyings {
        Varyings(std::array::from_fn(|i| self.0[i] - other.0[i]))
    }
    pub fn first(&self) -> DVec3 {
        DVec3::new(self.0[0], self.0[1], self.0[2])
    }
    pub fn second(&self) -> DVec3 {
        DVec3::new(self.0[3], self.0[4], self.0[5])
    }
    pub fn third(&self) -> DVec3 {
        DVec3::new(self.0[6], self.0[7], self.0[8])
    }
    fn lerp(&self, other: &Varyings, t: f64) -> Varyings {
        Varyings(std::array::from_fn(|i| {
            self.0[i] + t * (other.0[i] - self.0[i])
        }))
    }
}

/// A vertex in clip space with its outputs.
#[derive(Clone, Copy, Debug)]
pub struct ClipVertex {
    pub clip: DVec4,
    pub varyings: Varyings,
}

/// What a fragment is: its colour, and the surface the output layers describe.
pub struct Fragment<'a> {
    /// The stored colour of the fragment with these (pixel-centre) varyings and, where
    /// `derivatives` asks for them, their differences across its 2x2 quad along x and y
    /// (zero otherwise); `None` where the fragment is discarded (a map's cut-out).
    pub color: &'a dyn Fn(&Varyings, &[Varyings; 2]) -> Option<DVec3>,
    /// Whether `color` and `surface` read the derivatives (a map's level of detail does).
    pub derivatives: bool,
    /// Its surface; called only where the target keeps surfaces, and for a fragment kept.
    pub surface: &'a dyn Fn(&Varyings, &[Varyings; 2]) -> Surface,
}

/// Colour and depth per sample, and the surface at sample 0 of each pixel where layers are
/// asked for.
pub struct Target {
    width: u32,
    height: u32,
    positions: &'static [(f64, f64)],
    color: Vec<[f64; 4]>,
    depth: Vec<f64>,
    /// Per pixel, the surface of the last fragment that passed the depth test at sample 0
    /// (the layers' sample, so ids are never averaged); `None` when no layer is asked for.
    surfaces: Option<Vec<Option<Surface>>>,
}

impl Target {
    pub fn new(width: u32, height: u32, samples: u32, background: DVec3) -> Self {
        let positions = sample_positions(samples);
        let n = width as usize * height as usize * positions.len();
        Target {
            width,
            height,
            positions,
            color: vec![[background.x, background.y, background.z, 0.0]; n],
            // Reverse-Z: cleared to 0 (the far plane), nearer is greater.
            depth: vec![0.0; n],
            surfaces: None,
        }
    }

    /// Also keeps the surface seen at sample 0 of every pixel.
    pub fn with_surfaces(mut self) -> Self {
        self.surfaces = Some(vec![None; self.width as usize * self.height as usize]);
        self
    }

    /// Whether surfaces are kept (layers were asked for).
    pub fn keeps_surfaces(&self) -> bool {
        self.surfaces.is_some()
    }

    /// The surface at sample 0 of each pixel, row-major (empty without
    /// [`Target::with_surfaces`]).
    pub fn surfaces(&self) -> &[Option<Surface>] {
        self.surfaces.as_deref().unwrap_or(&[])
    }

    /// The average over samples of every pixel, as f32 RGBA.
    pub fn resolve(&self) -> Vec<f32> {
        let s = self.positions.len();
        let mut out = Vec::with_capacity(self.color.len() / s * 4);
        for px in self.color.chunks_exact(s) {
            for c in 0..4 {
                let sum: f64 = px.iter().map(|v| v[c]).sum();
                out.push((sum / s as f64) as f32);
            }
        }
        out
    }
}

/// Clips against the near (`z <= w`) and far (`z >= 0`) planes and draws the pieces.
pub fn draw_triangle(
    target: &mut Target,
    v: [ClipVertex; 3],
    interp: Interpolation,
    frag: &Fragment,
) {
    let inside = |p: &DVec4| p.z >= 0.0 && p.z <= p.w;
    if v.iter().all(|x| inside(&x.clip)) {
        raster(target, v, interp, frag);
        return;
    }
    let mut poly: Vec<ClipVertex> = v.to_vec();
    let planes: [fn(&DVec4) -> f64; 2] = [|p| p.w - p.z, |p| p.z];
    for plane in planes {
        let mut out = Vec::with_capacity(poly.len() + 1);
        for i in 0..poly.len() {
            let a = poly[i];
            let b = poly[(i + 1) % poly.len()];
            let (da, db) = (plane(&a.clip), plane(&b.clip));
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                let clip = a.clip + (b.clip - a.clip) * t;
                // Perspective varyings are linear in clip space; screen-linear ones are linear
                // in window space, whose parameter along the edge is t wB / lerp(wA, wB, t).
                let s = if is_screen(interp) {
                    t * b.clip.w / (a.clip.w + t * (b.clip.w - a.clip.w))
                } else {
                    t
                };
                out.push(ClipVertex {
                    clip,
                    varyings: a.varyings.lerp(&b.varyings, s),
                });
            }
        }
        poly = out;
        if poly.len() < 3 {
            return;
        }
    }
    for i in 1..poly.len() - 1 {
        raster(target, [poly[0], poly[i], poly[i + 1]], interp, frag);
    }
}

fn snap(x: f64) -> f64 {
    let scale = f64::from(1u32 << SUBPIXEL_BITS);
    (x * scale).round_ties_even() / scale
}

/// `(b - a) x (p - a)` in window coordinates (y down): positive on the interior side of a
/// clockwise-on-screen triangle.
fn edge(a: (f64, f64), b: (f64, f64), p: (f64, f64)) -> f64 {
    (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0)
}

/// The top-left rule for an edge of a triangle with positive area: samples exactly on a top
/// edge (horizontal, interior below) or a left edge (going up) are covered.
fn owns_boundary(a: (f64, f64), b: (f64, f64)) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    dy < 0.0 || (dy == 0.0 && dx > 0.0)
}

fn raster(target: &mut Target, mut v: [ClipVertex; 3], interp: Interpolation, frag: &Fragment) {
    let (w, h) = (f64::from(target.width), f64::from(target.height));
    let window = |c: &DVec4| -> (f64, f64, f64) {
        let inv = 1.0 / c.w;
        (
            (c.x * inv + 1.0) * 0.5 * w,
            (c.y * inv + 1.0) * 0.5 * h,
            c.z * inv,
        )
    };
    // Coverage uses positions snapped to the sub-pixel grid, as the rasterizer does;
    // attributes and depth are interpolated from the unsnapped positions.
    let mut raw = v.map(|x| window(&x.clip));
    let mut p = raw.map(|q| (snap(q.0), snap(q.1)));
    let area = edge(p[0], p[1], p[2]);
    if !area.is_finite() || area == 0.0 {
        return;
    }
    if area < 0.0 {
        v.swap(1, 2);
        raw.swap(1, 2);
        p.swap(1, 2);
    }
    let r = raw.map(|q| (q.0, q.1));
    let raw_area = edge(r[0], r[1], r[2]);
    if !raw_area.is_finite() || raw_area == 0.0 {
        return;
    }
    let bias = [
        owns_boundary(p[1], p[2]),
        owns_boundary(p[2], p[0]),
        owns_boundary(p[0], p[1]),
    ];
    let min_x = p
        .iter()
        .map(|q| q.0)
        .fold(f64::INFINITY, f64::min)
        .floor()
        .max(0.0);
    let max_x = p
        .iter()
        .map(|q| q.0)
        .fold(f64::NEG_INFINITY, f64::max)
        .ceil()
        .min(w - 1.0);
    let min_y = p
        .iter()
        .map(|q| q.1)
        .fold(f64::INFINITY, f64::min)
        .floor()
        .max(0.0);
    let max_y = p
        .iter()
        .map(|q| q.1)
        .fold(f64::NEG_INFINITY, f64::max)
        .ceil()
        .min(h - 1.0);
    if min_x > max_x || min_y > max_y {
        return;
    }
    let coverage_edges = |q: (f64, f64)| {
        [
            edge(p[1], p[2], q),
            edge(p[2], p[0], q),
            edge(p[0], p[1], q),
        ]
    };
    let bary = |q: (f64, f64)| {
        [
            edge(r[1], r[2], q) / raw_area,
            edge(r[2], r[0], q) / raw_area,
            edge(r[0], r[1], q) / raw_area,
        ]
    };
    let covers = |e: &[f64; 3]| (0..3).all(|k| e[k] > 0.0 || (e[k] == 0.0 && bias[k]));
    let inv_w = v.map(|x| 1.0 / x.clip.w);
    let screen = is_screen(interp);
    let interpolate = |b: [f64; 3]| -> Varyings {
        let weights = if screen {
            b
        } else {
            let q = [b[0] * inv_w[0], b[1] * inv_w[1], b[2] * inv_w[2]];
            let sum = q[0] + q[1] + q[2];
            q.map(|x| x / sum)
        };
        Varyings(std::array::from_fn(|i| {
            weights[0] * v[0].varyings.0[i]
                + weights[1] * v[1].varyings.0[i]
                + weights[2] * v[2].varyings.0[i]
        }))
    };
    let n = target.positions.len();
    let (xs, ys) = (min_x as usize, min_y as usize);
    for py in ys..=(max_y as usize) {
        for px in xs..=(max_x as usize) {
            let pixel = py * target.width as usize + px;
            let base = pixel * n;
            let mut shaded: Option<(Varyings, [Varyings; 2], Option<DVec3>)> = None;
            for (k, &(ox, oy)) in target.positions.iter().enumerate() {
                let q = (px as f64 + ox, py as f64 + oy);
                if !covers(&coverage_edges(q)) {
                    continue;
                }
                let b = bary(q);
                let z = b[0] * raw[0].2 + b[1] * raw[1].2 + b[2] * raw[2].2;
                if z <= target.depth[base + k] {
                    continue;
                }
                // Attributes are evaluated at the pixel centre, once per pixel, as a
                // fragment shader without sample shading does.
                let (var, d, c) = *shaded.get_or_insert_with(|| {
                    let at =
                        |x: usize, y: usize| interpolate(bary((x as f64 + 0.5, y as f64 + 0.5)));
                    let var = at(px, py);
                    // A texture's level of detail comes from the differences across the
                    // pixel's 2x2 quad: one per quad, from its top-left pixel to the next
                    // along x and along y (coarse derivatives, as lavapipe takes them for
                    // every pixel of the quad), its neighbours shaded as helpers, off the
                    // triangle if need be.
                    let d = if frag.derivatives {
                        let (qx, qy) = (px & !1, py & !1);
                        let origin = at(qx, qy);
                        [at(qx + 1, qy).minus(&origin), at(qx, qy + 1).minus(&origin)]
                    } else {
                        [Varyings::default(); 2]
                    };
                    (var, d, (frag.color)(&var, &d))
                });
                // A discarded fragment writes nothing, depth included.
                let Some(c) = c else { break };
                target.depth[base + k] = z;
                target.color[base + k] = [c.x, c.y, c.z, 1.0];
                if k == 0 {
                    if let Some(surfaces) = &mut target.surfaces {
                        surfaces[pixel] = Some((frag.surface)(&var, &d));
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> ClipVertex {
        ClipVertex {
            clip: DVec4::new(x, y, 0.5, 1.0),
            varyings: Varyings::default(),
        }
    }

    fn white(_: &Varyings, _: &[Varyings; 2]) -> Option<DVec3> {
        Some(DVec3::ONE)
    }

    fn untagged(_: &Varyings, _: &[Varyings; 2]) -> Surface {
        Surface {
            position: DVec3::ZERO,
            normal: DVec3::ZERO,
            object_id: 0,
            material_id: 0,
            shadow: crate::layers::LIT,
        }
    }

    const WHITE: Fragment = Fragment {
        color: &white,
        derivatives: false,
        surface: &untagged,
    };

    fn coverage(t: &Target) -> Vec<bool> {
        t.color.iter().map(|c| c[3] > 0.0).collect()
    }

    #[test]
    fn shared_edge_pixels_are_drawn_exactly_once() {
        // Two triangles splitting a 4x4 image along its diagonal, which passes through pixel
        // centres; the top-left rule gives each such centre to exactly one of them.
        let mut a = Target::new(4, 4, 1, DVec3::ZERO);
        let mut count = [0u32; 16];
        let tris = [
            [v(-1.0, -1.0), v(1.0, -1.0), v(1.0, 1.0)],
            [v(-1.0, -1.0), v(1.0, 1.0), v(-1.0, 1.0)],
        ];
        for tri in tris {
            let mut t = Target::new(4, 4, 1, DVec3::ZERO);
            draw_triangle(&mut t, tri, Interpolation::Screen, &WHITE);
            for (i, c) in coverage(&t).iter().enumerate() {
                count[i] += u32::from(*c);
            }
            draw_triangle(&mut a, tri, Interpolation::Screen, &WHITE);
        }
        assert!(count.iter().all(|&c| c == 1), "{count:?}");
    }

    #[test]
    fn pixel_centres_are_at_half_integers() {
        // Window-space triangle (-3, -1), (1.5, -1), (1.5, 5) on a 4x1 image: at y = 0.5 it
        // spans x in [-1.875, 1.5]. Pixel 0's centre (0.5) is inside; pixel 1's (1.5) lies
        // on the right edge, which the top-left rule leaves out.
        let mut t = Target::new(4, 1, 1, DVec3::ZERO);
        let quad = [v(-2.5, -3.0), v(-0.25, -3.0), v(-0.25, 9.0)];
        draw_triangle(&mut t, quad, Interpolation::Screen, &WHITE);
        let cov = coverage(&t);
        assert_eq!(cov, vec![true, false, false, false]);
    }

    #[test]
    fn near_plane_clipping_keeps_the_visible_part() {
        let mut t = Target::new(8, 8, 1, DVec3::ZERO);
        let mut a = v(-1.0, -1.0);
        a.clip.z = 2.0; // nearer than the near plane: clipped away
        draw_triangle(
            &mut t,
            [a, v(1.0, -1.0), v(1.0, 1.0)],
            Interpolation::Perspective,
            &WHITE,
        );
        let n = coverage(&t).iter().filter(|c| **c).count();
        assert!(n > 0 && n < 32, "{n}");
    }

    /// A triangle at depth `z` given in window coordinates of a 1x1 target, whose first
    /// varying is its window position (so its value at the pixel centre is known).
    fn window_triangle(corners: [(f64, f64); 3], z: f64) -> [ClipVertex; 3] {
        corners.map(|(x, y)| ClipVertex {
            clip: DVec4::new(2.0 * x - 1.0, 2.0 * y - 1.0, z, 1.0),
            varyings: Varyings::from3(DVec3::new(x, y, 0.0), DVec3::ZERO, DVec3::Z),
        })
    }

    /// Draws `tri` with surfaces tagged `id`.
    fn draw_tagged(t: &mut Target, tri: [ClipVertex; 3], id: u32) {
        let surface = |var: &Varyings, _: &[Varyings; 2]| Surface {
            position: var.first(),
            normal: var.third(),
            object_id: id,
            material_id: id,
            shadow: crate::layers::LIT,
        };
        let frag = Fragment {
            color: &white,
            derivatives: false,
            surface: &surface,
        };
        draw_triangle(t, tri, Interpolation::Screen, &frag);
    }

    #[test]
    fn the_layers_surface_is_sample_zeros_and_taken_at_the_pixel_centre() {
        // 4 samples; the edge x + y = 0.6 leaves out sample 0 at (0.375, 0.125) and takes
        // the other three.
        let mut t = Target::new(1, 1, 4, DVec3::ZERO).with_surfaces();
        let corner = window_triangle([(1.2, -0.6), (-0.6, 1.2), (3.0, 3.0)], 0.5);
        draw_tagged(&mut t, corner, 1);
        assert_eq!(t.resolve()[3], 0.75);
        assert_eq!(t.surfaces(), &[None]);
        // Covering everything, nearer: it is sample 0's, its varyings at (0.5, 0.5).
        let all = [(-4.0, -4.0), (4.0, -4.0), (0.0, 4.0)];
        draw_tagged(&mut t, window_triangle(all, 0.6), 2);
        let s = t.surfaces()[0].expect("sample 0 is covered");
        assert_eq!((s.object_id, s.material_id), (2, 2));
        assert!(
            (s.position - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-15,
            "{s:?}"
        );
        assert!((s.normal - DVec3::Z).length() < 1e-15, "{s:?}");
        // Farther, and at equal depth: the depth test (GREATER) keeps the first.
        draw_tagged(&mut t, window_triangle(all, 0.55), 3);
        draw_tagged(&mut t, window_triangle(all, 0.6), 4);
        assert_eq!(t.surfaces()[0].map(|s| s.object_id), Some(2));
        // Nearer again: the last writer wins.
        draw_tagged(&mut t, window_triangle(all, 0.7), 5);
        assert_eq!(t.surfaces()[0].map(|s| s.object_id), Some(5));
    }

    #[test]
    fn without_layers_no_surface_is_kept() {
        let mut t = Target::new(2, 2, 4, DVec3::ZERO);
        let all = [(-4.0, -4.0), (4.0, -4.0), (0.0, 4.0)];
        draw_tagged(&mut t, window_triangle(all, 0.5), 1);
        assert!(!t.keeps_surfaces());
        assert!(t.surfaces().is_empty());
        assert_eq!(t.resolve()[3], 1.0);
    }
}
