//! Distributed lights with shadows in the limit of infinitely many samples: the light that
//! reaches a point integrated over the visible part of the source only.
//!
//! Visibility makes the integrand jump where an occluder's silhouette crosses the source,
//! which adaptive quadrature converges to slowly. So the integral is taken along lines of
//! the source whose visible stretches are found first: along each line, visibility is cast
//! at [`LINE_SAMPLES`] midpoints, every change between neighbours is located by bisection to
//! 2^-40 of the line, and the smooth integrand is integrated over each visible stretch to
//! the tolerance (adaptive G7/K15). A rect's lines are then integrated across by the same
//! adaptive quadrature: the integrand is continuous (stretches grow and shrink with the
//! line) but not smooth where a stretch appears or vanishes (a round occluder's stretch
//! grows as a square root there), which adaptivity resolves to the tolerance. What this
//! can miss is a shadow feature narrower than a [`LINE_SAMPLES`]th of the source seen from
//! the point (docs/shadows.md).

#![forbid(unsafe_code)]

use super::quadrature::integrate;

/// Visibility casts along each line of a source before its changes are located.
pub const LINE_SAMPLES: usize = 48;

/// Bisections that locate a change of visibility between two samples.
const BISECTIONS: u32 = 40;

/// `∫_0^1 f(s) ds` over the `s` where `visible(s)`, to `tol` per component, and the
/// visible length.
pub fn visible_line<const N: usize>(
    visible: &mut dyn FnMut(f64) -> bool,
    f: &mut dyn FnMut(f64) -> [f64; N],
    tol: f64,
) -> ([f64; N], f64) {
    let m = LINE_SAMPLES;
    let at = |i: usize| (i as f64 + 0.5) / m as f64;
    let seen: Vec<bool> = (0..m).map(|i| visible(at(i))).collect();
    // The visible stretches: from 0 (or a change) to a change (or 1).
    let mut stretches: Vec<(f64, f64)> = Vec::new();
    let mut start = seen[0].then_some(0.0);
    for i in 0..m - 1 {
        if seen[i] == seen[i + 1] {
            continue;
        }
        let (mut lo, mut hi) = (at(i), at(i + 1));
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if visible(mid) == seen[i] {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let change = 0.5 * (lo + hi);
        match start.take() {
            Some(a) => stretches.push((a, change)),
            None => start = Some(change),
        }
    }
    if let Some(a) = start {
        stretches.push((a, 1.0));
    }
    let mut sum = [0.0; N];
    let mut length = 0.0;
    let share = tol / stretches.len().max(1) as f64;
    for (a, b) in stretches {
        length += b - a;
        let part = integrate(f, a, b, share);
        for j in 0..N {
            sum[j] += part[j];
        }
    }
    (sum, length)
}

/// `∫_0^1 g(t) dt` to `tol` per component, adaptively.
pub fn across<const N: usize>(g: &mut dyn FnMut(f64) -> [f64; N], tol: f64) -> [f64; N] {
    integrate(g, 0.0, 1.0, tol)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_half_in_shadow_integrates_its_visible_half() {
        // Visible for s < 0.3 and s > 0.7; f = s: ∫ = 0.3²/2 + (1 - 0.7²)/2 = 0.3.
        let (v, len) = visible_line(&mut |s| !(0.3..=0.7).contains(&s), &mut |s| [s, 1.0], 1e-12);
        assert!((v[0] - 0.3).abs() < 1e-11, "{v:?}");
        assert!((len - 0.6).abs() < 1e-11 && (v[1] - 0.6).abs() < 1e-11);
        // All visible, none visible.
        assert!(
            (visible_line(&mut |_| true, &mut |s| [s * s], 1e-12).0[0] - 1.0 / 3.0).abs() < 1e-12
        );
        assert_eq!(
            visible_line(&mut |_| false, &mut |s| [s], 1e-12),
            ([0.0], 0.0)
        );
    }

    #[test]
    fn a_disc_shadow_on_the_unit_square_has_its_area() {
        // The square minus a disc of radius 0.3 at its centre: area 1 - 0.09 pi. The
        // kinks where the disc's lines begin and end are what the outer rule meets.
        let r2 = 0.09;
        let area = across(
            &mut |t| {
                let (_, len) = visible_line(
                    &mut |s| (s - 0.5).powi(2) + (t - 0.5).powi(2) > r2,
                    &mut |_| [0.0],
                    1e-12,
                );
                [len]
            },
            1e-6,
        );
        let exact = 1.0 - r2 * std::f64::consts::PI;
        assert!((area[0] - exact).abs() < 2e-5, "{} vs {exact}", area[0]);
    }
}
