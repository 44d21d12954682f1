//! Ray–torus intersection by a robust quartic solve.
//!
//! The ray is re-parametrised by arc length from the point nearest the torus's centre, which
//! keeps the quartic's coefficients of order 1 (its roots lie within `R + r` of that point), and
//! the real roots are isolated by recursion on derivatives: the roots of `p'` split the window
//! into intervals where `p` is monotonic, and each interval with a sign change holds exactly one
//! root, found by Newton's method safeguarded by bisection. Nothing is tessellated and no
//! root is missed for want of a good starting guess; only a tangent (double) root, a grazing
//! ray of measure zero, can be passed over.

use glam::DVec3;

/// The nearest hit in `[t0, t1]` of `o + t d` with the torus of radii `major`, `minor` about
/// the y axis: `(t, unit normal from the tube's centre line)`.
pub fn intersect(
    o: DVec3,
    d: DVec3,
    t0: f64,
    t1: f64,
    major: f64,
    minor: f64,
) -> Option<(f64, DVec3)> {
    let len = d.length();
    if len == 0.0 {
        return None;
    }
    let dir = d / len;
    let uc = -o.dot(dir);
    let oc = o + uc * dir;
    let bound = major + minor;
    if oc.length_squared() > bound * bound * (1.0 + 1e-12) {
        return None;
    }
    // s = u - uc, u = t len; the window in s.
    let lo = (t0 * len - uc).max(-bound * 1.001);
    let hi = (t1 * len - uc).min(bound * 1.001);
    if lo > hi {
        return None;
    }
    let k = oc.length_squared() + major * major - minor * minor;
    let r2 = 4.0 * major * major;
    let coeffs = [
        k * k - r2 * (oc.x * oc.x + oc.z * oc.z),
        -2.0 * r2 * (oc.x * dir.x + oc.z * dir.z),
        2.0 * k - r2 * (dir.x * dir.x + dir.z * dir.z),
        0.0,
        1.0,
    ];
    let s = first_root(&coeffs, lo, hi)?;
    let t = (uc + s) / len;
    let p = o + t * d;
    let ring = DVec3::new(p.x, 0.0, p.z);
    let centre = if ring.length_squared() > 0.0 {
        ring.normalize() * major
    } else {
        DVec3::ZERO
    };
    Some((t, (p - centre).normalize_or_zero()))
}

/// `p(x)` for coefficients in ascending order.
fn eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

fn derivative(c: &[f64]) -> Vec<f64> {
    c.iter()
        .enumerate()
        .skip(1)
        .map(|(i, &k)| i as f64 * k)
        .collect()
}

/// The smallest real root of `c` in `[lo, hi]`.
pub fn first_root(c: &[f64], lo: f64, hi: f64) -> Option<f64> {
    roots(c, lo, hi).into_iter().next()
}

/// All real roots of `c` in `[lo, hi]` where `c` changes sign (or vanishes), ascending.
pub fn roots(c: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let deg = c.iter().rposition(|&k| k != 0.0).unwrap_or(0);
    let c = &c[..=deg];
    match deg {
        0 => Vec::new(),
        1 => {
            let x = -c[0] / c[1];
            if (lo..=hi).contains(&x) {
                vec![x]
            } else {
                Vec::new()
            }
        }
        _ => {
            let mut cuts = vec![lo];
            cuts.extend(roots(&derivative(c), lo, hi));
            cuts.push(hi);
            let mut out: Vec<f64> = Vec::new();
            for w in cuts.windows(2) {
                let (a, b) = (w[0], w[1]);
                let (fa, fb) = (eval(c, a), eval(c, b));
                let root = if fa == 0.0 {
                    Some(a)
                } else if fa.signum() != fb.signum() {
                    Some(if fb == 0.0 { b } else { bracketed(c, a, b, fa) })
                } else {
                    None
                };
                if let Some(r) = root {
                    if out.last().is_none_or(|&l| r > l) {
                        out.push(r);
                    }
                }
            }
            out
        }
    }
}

/// Newton's method kept inside `[a, b]`, where `p(a)` and `p(b)` differ in sign.
fn bracketed(c: &[f64], mut a: f64, mut b: f64, fa: f64) -> f64 {
    let dc = derivative(c);
    let rising = fa < 0.0;
    let mut x = 0.5 * (a + b);
    for _ in 0..200 {
        let fx = eval(c, x);
        if fx == 0.0 {
            return x;
        }
        if (fx < 0.0) == rising {
            a = x;
        } else {
            b = x;
        }
        let dfx = eval(&dc, x);
        let newton = x - fx / dfx;
        let next = if dfx != 0.0 && newton > a && newton < b {
            newton
        } else {
            0.5 * (a + b)
        };
        if (next - x).abs() <= 1e-15 * (1.0 + x.abs()) || b - a <= 1e-15 * (1.0 + x.abs()) {
            return next;
        }
        x = next;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 1.0;
    const RR: f64 = 0.25;

    fn implicit(p: DVec3) -> f64 {
        let k = p.length_squared() + R * R - RR * RR;
        k * k - 4.0 * R * R * (p.x * p.x + p.z * p.z)
    }

    #[test]
    fn hand_computed_hits() {
        // Straight at the outer equator: the tube's outside at z = 1.25, normal +z.
        let (t, n) = intersect(DVec3::new(0.0, 0.0, 5.0), -DVec3::Z, 0.0, 10.0, R, RR).unwrap();
        assert!(
            (t - 3.75).abs() < 1e-12 && (n - DVec3::Z).length() < 1e-12,
            "{t} {n}"
        );
        // Down onto the top of the tube at x = 1: y = 0.25, normal +y; d of length 2.
        let (t, n) = intersect(
            DVec3::new(1.0, 5.0, 0.0),
            DVec3::new(0.0, -2.0, 0.0),
            0.0,
            10.0,
            R,
            RR,
        )
        .unwrap();
        assert!((t - 2.375).abs() < 1e-12 && (n - DVec3::Y).length() < 1e-12);
        // Down through the hole: a miss.
        assert!(intersect(DVec3::new(0.0, 5.0, 0.0), -DVec3::Y, 0.0, 10.0, R, RR).is_none());
        // Along x through the tube centres: the outer wall at x = -1.25, then (window
        // starting past it) the inner wall at x = -0.75, normal +x (towards the hole).
        let o = DVec3::new(-5.0, 0.0, 0.0);
        let (t, _) = intersect(o, DVec3::X, 0.0, 10.0, R, RR).unwrap();
        assert!((t - 3.75).abs() < 1e-12);
        let (t, n) = intersect(o, DVec3::X, 4.0, 10.0, R, RR).unwrap();
        assert!(
            (t - 4.25).abs() < 1e-12 && (n - DVec3::X).length() < 1e-12,
            "{t} {n}"
        );
    }

    #[test]
    fn oblique_rays_hit_the_first_zero_of_the_implicit_function() {
        // Against a dense march along each ray (an independent, slow root finder).
        for i in 0..40 {
            let a = f64::from(i) * 0.157;
            let o = DVec3::new(3.0 * a.cos(), 1.5 * (a * 1.7).sin(), 3.0 * a.sin());
            let target = DVec3::new(0.9 * (a * 2.3).cos(), 0.1, 0.6 * (a * 0.7).sin());
            let d = target - o;
            let hit = intersect(o, d, 0.0, 4.0, R, RR);
            let n = 400_000;
            let march = (0..n).find_map(|j| {
                let (ta, tb) = (
                    4.0 * f64::from(j) / f64::from(n),
                    4.0 * f64::from(j + 1) / f64::from(n),
                );
                (implicit(o + ta * d).signum() != implicit(o + tb * d).signum()).then_some(ta)
            });
            match (hit, march) {
                (Some((t, nrm)), Some(tm)) => {
                    assert!((t - tm).abs() < 2e-5, "ray {i}: {t} vs march {tm}");
                    assert!(implicit(o + t * d).abs() < 1e-9);
                    assert!((nrm.length() - 1.0).abs() < 1e-12);
                }
                (None, None) => {}
                other => panic!("ray {i}: {other:?}"),
            }
        }
    }
}
