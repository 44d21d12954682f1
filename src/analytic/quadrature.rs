//! Adaptive Gauss–Kronrod quadrature (G7/K15) in one dimension, nested for two.
//!
//! The distributed lights' terms that have no closed form are integrated here to an absolute
//! tolerance. Each interval is accepted when the 7-point Gauss and 15-point Kronrod estimates
//! agree to within its share of the tolerance, else it is halved (each half gets half the
//! tolerance, so the accepted errors sum to at most the tolerance). The integrands are
//! vector-valued so that one pass converges every term at once.

/// Kronrod nodes on [-1, 1] (positive half; the last is 0).
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Kronrod weights.
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_18,
    0.140_653_259_715_525_92,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_83,
];
/// Gauss weights of the 7-point rule, at `XGK[1]`, `XGK[3]`, `XGK[5]`, `XGK[7]`.
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// Deepest bisection: 2^-40 of the interval is far below any feature of a light.
const MAX_DEPTH: u32 = 40;

/// One G7/K15 pass on `[a, b]`: the Kronrod estimate and `|K - G|` (largest component).
fn gk15<const N: usize>(f: &mut dyn FnMut(f64) -> [f64; N], a: f64, b: f64) -> ([f64; N], f64) {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    let mut k = [0.0; N];
    let mut g = [0.0; N];
    for (i, (&x, &w)) in XGK.iter().zip(&WGK).enumerate() {
        let pts: &[f64] = if x == 0.0 { &[0.0] } else { &[x, -x] };
        for &s in pts {
            let v = f(c + h * s);
            for j in 0..N {
                k[j] += w * v[j];
                if i % 2 == 1 {
                    g[j] += WG[i / 2] * v[j];
                }
            }
        }
    }
    let mut err = 0.0f64;
    for j in 0..N {
        k[j] *= h;
        g[j] *= h;
        err = err.max((k[j] - g[j]).abs());
    }
    (k, err)
}

/// `∫_a^b f` to an absolute tolerance `tol` per component.
pub fn integrate<const N: usize>(
    f: &mut dyn FnMut(f64) -> [f64; N],
    a: f64,
    b: f64,
    tol: f64,
) -> [f64; N] {
    adapt(f, a, b, tol, 0)
}

fn adapt<const N: usize>(
    f: &mut dyn FnMut(f64) -> [f64; N],
    a: f64,
    b: f64,
    tol: f64,
    depth: u32,
) -> [f64; N] {
    let (k, err) = gk15(f, a, b);
    if err <= tol || depth >= MAX_DEPTH || !err.is_finite() {
        return k;
    }
    let m = 0.5 * (a + b);
    let l = adapt(f, a, m, 0.5 * tol, depth + 1);
    let r = adapt(f, m, b, 0.5 * tol, depth + 1);
    std::array::from_fn(|j| l[j] + r[j])
}

/// `∫_a^b f` to an absolute tolerance `tol` per component, globally: the interval whose
/// error estimate is largest is halved until the estimates sum to at most `tol`, or until
/// `max_intervals` are held, when the estimate is returned as it is. For integrands that
/// may hold jumps or noise the split points missed, where halving each half's tolerance
/// would refine without end: their work is bounded, 30 evaluations an interval.
pub fn integrate_bounded<const N: usize>(
    f: &mut dyn FnMut(f64) -> [f64; N],
    a: f64,
    b: f64,
    tol: f64,
    max_intervals: usize,
) -> [f64; N] {
    let (k, err) = gk15(f, a, b);
    let mut parts = vec![(a, b, k, err)];
    while parts.len() < max_intervals {
        let total: f64 = parts.iter().map(|p| p.3).sum();
        if total <= tol || !total.is_finite() {
            break;
        }
        let worst = (0..parts.len())
            .max_by(|&i, &j| parts[i].3.total_cmp(&parts[j].3))
            .expect("invariant: at least one interval");
        let (a, b, _, _) = parts.swap_remove(worst);
        let m = 0.5 * (a + b);
        if !(a < m && m < b) {
            break;
        }
        let (kl, el) = gk15(f, a, m);
        let (kr, er) = gk15(f, m, b);
        parts.push((a, m, kl, el));
        parts.push((m, b, kr, er));
    }
    let mut sum = [0.0; N];
    for p in &parts {
        for (total, part) in sum.iter_mut().zip(&p.2) {
            *total += part;
        }
    }
    sum
}

/// `∫_0^1 ∫_0^1 f(s, t) ds dt` to an absolute tolerance `tol`: the inner integral is
/// converged to a tenth of the outer tolerance, so its residue does not mislead the outer
/// error estimate.
pub fn integrate_unit_square<const N: usize>(
    f: &mut dyn FnMut(f64, f64) -> [f64; N],
    tol: f64,
) -> [f64; N] {
    integrate(
        &mut |t| integrate(&mut |s| f(s, t), 0.0, 1.0, 0.1 * tol),
        0.0,
        1.0,
        tol,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bounded_form_converges_and_stops_at_its_bound() {
        let mut n = 0;
        let v = integrate_bounded(
            &mut |x| {
                n += 1;
                [(x - 0.3).abs()]
            },
            0.0,
            1.0,
            1e-10,
            1_000,
        );
        assert!((v[0] - 0.29).abs() < 1e-10, "{v:?}");
        // Noise no rule can integrate: the bound holds the work, the estimate stays close.
        let mut m = 0;
        let noisy = integrate_bounded(
            &mut |x| {
                m += 1;
                [x + 1e-6 * ((x * 1e9).sin())]
            },
            0.0,
            1.0,
            1e-12,
            16,
        );
        assert!(m <= 16 * 30 + 15, "{m} evaluations");
        assert!((noisy[0] - 0.5).abs() < 1e-5, "{noisy:?}");
        assert!(n < 2_000, "{n} evaluations");
    }

    #[test]
    fn integrates_smooth_and_kinked_functions_to_tolerance() {
        let v = integrate(&mut |x| [x.exp(), (x - 0.3).abs()], 0.0, 1.0, 1e-10);
        assert!((v[0] - (1f64.exp() - 1.0)).abs() < 1e-10, "{v:?}");
        // ∫|x - 0.3| = 0.3²/2 + 0.7²/2 = 0.29.
        assert!((v[1] - 0.29).abs() < 1e-10, "{v:?}");
        // A peaked lobe: ∫_0^1 cos(πx/2)^200 dx ≈ sqrt(2/(π·200)) · ... checked by symmetry
        // against a fine midpoint sum.
        let n = 200_000;
        let mid: f64 = (0..n)
            .map(|i| {
                ((f64::from(i) + 0.5) / f64::from(n) * std::f64::consts::FRAC_PI_2)
                    .cos()
                    .powi(200)
            })
            .sum::<f64>()
            / f64::from(n);
        let q = integrate(
            &mut |x| [(x * std::f64::consts::FRAC_PI_2).cos().powi(200)],
            0.0,
            1.0,
            1e-9,
        );
        assert!((q[0] - mid).abs() < 1e-8, "{} vs {mid}", q[0]);
    }

    #[test]
    fn unit_square() {
        let v = integrate_unit_square(&mut |s, t| [s * t, (s + t).sin()], 1e-10);
        assert!((v[0] - 0.25).abs() < 1e-10);
        // ∫∫ sin(s + t) = 2 sin(1) - sin(2).
        let e = 2.0 * 1f64.sin() - 2f64.sin();
        assert!((v[1] - e).abs() < 1e-10, "{v:?}");
    }
}
