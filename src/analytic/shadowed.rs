//! Distributed lights with shadows in the limit of infinitely many samples: the light that
//! reaches a point integrated over the visible part of the source only.
//!
//! Visibility makes the integrand jump where an occluder's silhouette crosses the source,
//! which adaptive quadrature converges to slowly. So the integral is taken along lines of
//! the source whose visible stretches are found first: along each line, visibility is cast
//! at [`LINE_SAMPLES`] midpoints, every change between neighbours is located by bisection to
//! 2^-40 of the line, and the smooth integrand is integrated over each visible stretch to
//! the tolerance (adaptive G7/K15). A rect's lines are then integrated across the same way:
//! the integrand is smooth between the lines where the stretches' pattern (how many changes,
//! and whether the line starts visible) changes, and there it may jump (an edge parallel to
//! the lines) or grow as a square root (a round occluder's stretch appearing). So those
//! lines are located first ([`LINE_SAMPLES`] lines, then bisection), each piece between them
//! is integrated on its own, and within a piece the smoothstep substitution
//! `t = a + (b - a)(3u² - 2u³)` flattens the square roots at its ends, where halving
//! adaptive quadrature would otherwise refine to its depth limit for every such pixel; a
//! piece's refinement is global and bounded ([`PIECE_INTERVALS`]). What this can miss is a
//! shadow feature narrower than a [`LINE_SAMPLES`]th of the source seen from the point
//! (docs/shadows.md).

#![forbid(unsafe_code)]

use super::quadrature::{integrate, integrate_bounded};

/// Visibility casts along each line of a source before its changes are located.
pub const LINE_SAMPLES: usize = 48;

/// Bisections that locate a change of visibility between two samples.
const BISECTIONS: u32 = 40;

/// Bisections that locate a change of the stretches' pattern between two lines: 2^-32 of
/// the source, each one a whole line cast again.
const LINE_BISECTIONS: u32 = 32;

/// The most intervals a piece of [`across`] is split into: where a piece holds what the
/// pattern did not show (a shadow feature between two sample lines, an occluder's
/// grazing ray whose visibility flickers), its estimate is returned at this bound rather
/// than refined without end.
pub const PIECE_INTERVALS: usize = 64;

/// A line's visible stretches, as [`visible_line`] finds them: the integral over them, the
/// visible length, and their pattern (twice the changes of visibility, plus 1 if the line
/// starts visible), which is constant wherever the integral is smooth in the line.
pub struct Line<const N: usize> {
    /// The integral over the visible stretches.
    pub sum: [f64; N],
    /// Their total length (of 1).
    pub length: f64,
    /// Twice the changes of visibility, plus 1 if the line starts visible.
    pub pattern: u32,
}

/// Visibility at a line's [`LINE_SAMPLES`] midpoints.
fn line_samples(visible: &mut dyn FnMut(f64) -> bool) -> Vec<bool> {
    let m = LINE_SAMPLES;
    (0..m)
        .map(|i| visible((i as f64 + 0.5) / m as f64))
        .collect()
}

/// The pattern of `seen`'s stretches: twice its changes, plus 1 if it starts visible.
fn pattern_of(seen: &[bool]) -> u32 {
    let changes = seen.windows(2).filter(|w| w[0] != w[1]).count() as u32;
    2 * changes + u32::from(seen[0])
}

/// The pattern [`visible_line`] finds for the same line, from its samples alone (no
/// bisection, no integral): what [`across`] locates its breaks with.
pub fn line_pattern(visible: &mut dyn FnMut(f64) -> bool) -> u32 {
    pattern_of(&line_samples(visible))
}

/// `∫_0^1 f(s) ds` over the `s` where `visible(s)`, to `tol` per component, the visible
/// length and the stretches' pattern.
pub fn visible_line<const N: usize>(
    visible: &mut dyn FnMut(f64) -> bool,
    f: &mut dyn FnMut(f64) -> [f64; N],
    tol: f64,
) -> Line<N> {
    let m = LINE_SAMPLES;
    let at = |i: usize| (i as f64 + 0.5) / m as f64;
    let seen = line_samples(visible);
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
    Line {
        sum,
        length,
        pattern: pattern_of(&seen),
    }
}

/// `∫_0^1 g(t) dt` to `tol` per component, `g` a line's integral and `pattern` its
/// stretches' pattern ([`line_pattern`]): split where the pattern changes, each piece
/// integrated adaptively under the smoothstep substitution.
pub fn across<const N: usize>(
    pattern: &mut dyn FnMut(f64) -> u32,
    g: &mut dyn FnMut(f64) -> [f64; N],
    tol: f64,
) -> [f64; N] {
    let m = LINE_SAMPLES;
    let at = |i: usize| (i as f64 + 0.5) / m as f64;
    let patterns: Vec<u32> = (0..m).map(|i| pattern(at(i))).collect();
    let mut breaks = vec![0.0];
    for i in 0..m - 1 {
        if patterns[i] == patterns[i + 1] {
            continue;
        }
        let (mut lo, mut hi) = (at(i), at(i + 1));
        for _ in 0..LINE_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if pattern(mid) == patterns[i] {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        breaks.push(0.5 * (lo + hi));
    }
    breaks.push(1.0);
    let share = tol / (breaks.len() - 1) as f64;
    let mut sum = [0.0; N];
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        let part = integrate_bounded(
            &mut |u| {
                let t = a + (b - a) * u * u * (3.0 - 2.0 * u);
                let dt = (b - a) * 6.0 * u * (1.0 - u);
                g(t).map(|x| x * dt)
            },
            0.0,
            1.0,
            share,
            PIECE_INTERVALS,
        );
        for j in 0..N {
            sum[j] += part[j];
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_half_in_shadow_integrates_its_visible_half() {
        // Visible for s < 0.3 and s > 0.7; f = s: ∫ = 0.3²/2 + (1 - 0.7²)/2 = 0.3.
        let l = visible_line(&mut |s| !(0.3..=0.7).contains(&s), &mut |s| [s, 1.0], 1e-12);
        let (v, len) = (l.sum, l.length);
        assert!((v[0] - 0.3).abs() < 1e-11, "{v:?}");
        assert!((len - 0.6).abs() < 1e-11 && (v[1] - 0.6).abs() < 1e-11);
        assert_eq!(l.pattern, 2 * 2 + 1, "two changes, starting visible");
        // All visible, none visible.
        let all = visible_line(&mut |_| true, &mut |s| [s * s], 1e-12);
        assert!((all.sum[0] - 1.0 / 3.0).abs() < 1e-12 && all.pattern == 1);
        let none = visible_line(&mut |_| false, &mut |s| [s], 1e-12);
        assert_eq!((none.sum, none.length, none.pattern), ([0.0], 0.0, 0));
    }

    #[test]
    fn a_square_shadow_with_edges_along_the_lines_has_its_area() {
        // A square occluder [0.25, 0.6]² whose edges lie along and across the lines: the
        // integrand jumps at t = 0.25 and 0.6, which the split meets exactly.
        let shadowed = |s: f64, t: f64| (0.25..=0.6).contains(&s) && (0.25..=0.6).contains(&t);
        let mut lines = 0;
        let area = across(
            &mut |t| line_pattern(&mut |s| !shadowed(s, t)),
            &mut |t| {
                lines += 1;
                [visible_line(&mut |s| !shadowed(s, t), &mut |_| [0.0], 1e-12).length]
            },
            1e-8,
        );
        let exact = 1.0 - 0.35 * 0.35;
        assert!((area[0] - exact).abs() < 1e-8, "{} vs {exact}", area[0]);
        assert!(lines < 1_000, "{lines} lines cast");
    }

    #[test]
    fn a_disc_shadow_on_the_unit_square_has_its_area() {
        // The square minus a disc of radius 0.3 at its centre: area 1 - 0.09 pi. The
        // kinks where the disc's lines begin and end are what the outer rule meets.
        let r2 = 0.09;
        let lit = |s: f64, t: f64| (s - 0.5).powi(2) + (t - 0.5).powi(2) > r2;
        let mut lines = 0;
        let area = across(
            &mut |t| line_pattern(&mut |s| lit(s, t)),
            &mut |t| {
                lines += 1;
                [visible_line(&mut |s| lit(s, t), &mut |_| [0.0], 1e-12).length]
            },
            1e-6,
        );
        let exact = 1.0 - r2 * std::f64::consts::PI;
        assert!((area[0] - exact).abs() < 2e-5, "{} vs {exact}", area[0]);
        // (What it misses is the disc's chords shorter than a LINE_SAMPLES-th, near its
        // top and bottom.) The square roots where the disc's lines begin and end are split
        // at and flattened, not refined to the depth limit: a few hundred lines.
        assert!(lines < 1_000, "{lines} lines cast");
    }
}
