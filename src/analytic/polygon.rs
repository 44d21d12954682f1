//! The exact irradiance of a polygonal Lambertian source: Lambert's edge formula.
//!
//! For a point P with unit normal N and a planar polygon seen from P, the point-to-polygon
//! form factor is `F = (1 / 2π) Σ_i θ_i (Γ_i · N)` (Lambert 1760; see e.g. Baum, Rushmeier and
//! Winget, SIGGRAPH 1989), where, with `r_i` the corners relative to P in the polygon's winding,
//! `θ_i` is the angle `r_i` to `r_{i+1}` subtends at P and `Γ_i` the unit normal of the plane
//! through P and that edge. It equals `(1/π) ∫ cos θ_P cos θ_light / d² dA`, the limit of the
//! spec's rect quadrature for attenuation `[0, 0, 1]`. It holds only for the part of the
//! polygon above P's horizon (where `N · r > 0`); the polygon is clipped to that half-space
//! first, so a panel that straddles the tangent plane is handled exactly too.

use glam::DVec3;
use std::f64::consts::TAU;

/// `F` for the polygon `corners` (counter-clockwise about its emitting normal, i.e. clockwise
/// as seen from a point it shines on), seen from `p` with unit normal `n`. The caller has
/// already checked that `p` is on the emitting side.
pub fn form_factor(p: DVec3, n: DVec3, corners: &[DVec3]) -> f64 {
    let rel: Vec<DVec3> = corners.iter().map(|&c| c - p).collect();
    let clipped = clip_to_horizon(&rel, n);
    let mut sum = 0.0;
    for i in 0..clipped.len() {
        let (a, b) = (clipped[i], clipped[(i + 1) % clipped.len()]);
        let cross = b.cross(a);
        let len = cross.length();
        if len == 0.0 {
            continue;
        }
        let theta = len.atan2(a.dot(b));
        sum += theta * cross.dot(n) / len;
    }
    (sum / TAU).max(0.0)
}

/// Sutherland–Hodgman against the half-space `n · r >= 0`.
fn clip_to_horizon(poly: &[DVec3], n: DVec3) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (da, db) = (n.dot(a), n.dot(b));
        if da >= 0.0 {
            out.push(a);
        }
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            out.push(a + t * (b - a));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A square of side `2a` at height `h` above the origin, facing down, wound
    /// counter-clockwise about -y.
    fn square(a: f64, h: f64, shift: DVec3) -> Vec<DVec3> {
        // u = +x, v = +z: u x v = -y (facing down); corners c ± u/2 ± v/2 in grid order.
        [(-a, -a), (a, -a), (a, a), (-a, a)]
            .iter()
            .map(|&(x, z)| DVec3::new(x, h, z) + shift)
            .collect()
    }

    #[test]
    fn square_directly_above_matches_the_closed_form() {
        // Parallel square of side 2a centred above P at height h: the classic result
        // F = (2/π) [ X/sqrt(1+X²) atan(X/sqrt(1+X²))·2 ... ] for the quarter: with
        // X = a/h, each quarter (a rectangle a x a with a corner above P) gives
        // F_q = (1/2π) [ X/sqrt(1+X²) atan(X/sqrt(1+X²)) * 2 ], so F = 4 F_q.
        for &(a, h) in &[(0.5, 1.0), (1.0, 1.0), (2.0, 0.5)] {
            let x: f64 = a / h;
            let s = x / (1.0 + x * x).sqrt();
            let expect = 4.0 * (2.0 * s * s.atan()) / TAU;
            let f = form_factor(DVec3::ZERO, DVec3::Y, &square(a, h, DVec3::ZERO));
            assert!((f - expect).abs() < 1e-14, "a {a} h {h}: {f} vs {expect}");
        }
        // An infinite panel covers the hemisphere: F → 1.
        let f = form_factor(DVec3::ZERO, DVec3::Y, &square(1e6, 1.0, DVec3::ZERO));
        assert!((f - 1.0).abs() < 1e-5, "{f}");
    }

    #[test]
    fn small_distant_panel_is_a_point_light() {
        // Area A at distance d, normal at angle: F ≈ A cos θ_P cos θ_L / (π d²).
        let a = 1e-3;
        let h = 3.0;
        let shift = DVec3::new(4.0, 0.0, 0.0);
        let f = form_factor(DVec3::ZERO, DVec3::Y, &square(a, h, shift));
        let c = DVec3::new(4.0, h, 0.0);
        let d2 = c.length_squared();
        let cos_p = h / d2.sqrt();
        let cos_l = h / d2.sqrt();
        let expect = (2.0 * a) * (2.0 * a) * cos_p * cos_l / (PI * d2);
        assert!(((f - expect) / expect).abs() < 1e-5, "{f} vs {expect}");
    }

    #[test]
    fn panel_below_the_horizon_is_clipped() {
        // Tilt the receiver so its horizon cuts the panel in half: N = +x, panel centred
        // above it. By symmetry the half with x > 0 gives the whole result, and the formula
        // applied to that half by hand must agree.
        let poly = square(1.0, 1.0, DVec3::ZERO);
        let f = form_factor(DVec3::ZERO, DVec3::X, &poly);
        let half: Vec<DVec3> = [(0.0, -1.0), (1.0, -1.0), (1.0, 1.0), (0.0, 1.0)]
            .iter()
            .map(|&(x, z)| DVec3::new(x, 1.0, z))
            .collect();
        let g = form_factor(DVec3::new(0.0, 0.0, 0.0), DVec3::X, &half);
        assert!((f - g).abs() < 1e-15 && f > 0.0, "{f} {g}");
        // Entirely below the horizon: nothing.
        assert_eq!(form_factor(DVec3::ZERO, -DVec3::Y, &poly), 0.0);
    }
}
