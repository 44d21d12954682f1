//! The spread of a point's timings: the median of its frames with a distribution-free
//! confidence interval, from order statistics.
//!
//! Why this interval: the Pareto front and the summary compare *medians*, so what a reader
//! needs is how well each median is known, not how wide the frames scatter (a p10–p90 band
//! says the latter, and does not shrink with more frames). A bootstrap would give an interval
//! for the median too, but it is random, and with the few frames a study affords (15 by
//! default) its resampled medians take only a handful of values. The order-statistic interval
//! is exact for any continuous distribution, needs no resampling and no assumption of
//! normality (frame times on a CPU device are skewed, with a long tail of preempted frames):
//! for n frames sorted x(1) ≤ … ≤ x(n), the interval [x(k), x(n+1−k)] contains the true
//! median with probability 1 − 2·P(Binomial(n, ½) ≤ k − 1). We take the largest k whose
//! coverage is at least 95%; with fewer than 6 frames no such k exists, and the interval is
//! the whole range with its (lower) coverage stated.

use serde::{Deserialize, Serialize};

/// A median and the interval around it.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Interval {
    /// The median of the samples.
    pub median: f64,
    /// Lower end of the interval.
    pub lo: f64,
    /// Upper end of the interval.
    pub hi: f64,
    /// Probability that the interval holds the true median (0 for a single sample).
    pub coverage: f64,
}

/// The confidence the intervals aim at.
pub const CONFIDENCE: f64 = 0.95;

/// `P(Binomial(n, 1/2) <= j)`.
fn binomial_cdf_half(n: usize, j: usize) -> f64 {
    // Sum of C(n, i) / 2^n for i = 0..=j, built term by term to stay in f64's range.
    let mut term = 0.5f64.powi(n as i32);
    let mut sum = 0.0;
    for i in 0..=j.min(n) {
        if i > 0 {
            term *= (n - i + 1) as f64 / i as f64;
        }
        sum += term;
    }
    sum
}

/// The median of `samples` with its order-statistic interval (see the module docs).
pub fn median_interval(samples: &[f64]) -> Interval {
    let mut v: Vec<f64> = samples.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return Interval::default();
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    if n == 1 {
        return Interval {
            median,
            lo: median,
            hi: median,
            coverage: 0.0,
        };
    }
    // k is 1-based: [x(k), x(n+1-k)]; k = 1 (the whole range) when nothing narrower reaches
    // the confidence.
    let coverage = |k: usize| 1.0 - 2.0 * binomial_cdf_half(n, k - 1);
    let mut k = 1;
    while k < n / 2 && coverage(k + 1) >= CONFIDENCE {
        k += 1;
    }
    Interval {
        median,
        lo: v[k - 1],
        hi: v[n - k],
        coverage: coverage(k),
    }
}

impl Interval {
    /// Whether the two intervals share any value: their medians are not told apart.
    pub fn overlaps(&self, other: &Interval) -> bool {
        self.lo <= other.hi && other.lo <= self.hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_is_the_binomial_tail_computed_by_hand() {
        // n = 15: P(B <= 3) = (1 + 15 + 105 + 455) / 32768 = 576 / 32768, so [x(4), x(12)]
        // covers 1 - 1152/32768 = 0.96484375; k = 5 would cover 1 - 2*1941/32768 = 0.8815.
        let v: Vec<f64> = (1..=15).map(f64::from).collect();
        let i = median_interval(&v);
        assert_eq!((i.lo, i.median, i.hi), (4.0, 8.0, 12.0));
        assert!((i.coverage - 0.964_843_75).abs() < 1e-15, "{}", i.coverage);
        // n = 6: the whole range covers 1 - 2/64 = 0.96875; k = 2 covers 1 - 14/64 < 0.95.
        let i = median_interval(&[6.0, 1.0, 5.0, 2.0, 4.0, 3.0]);
        assert_eq!((i.lo, i.median, i.hi), (1.0, 3.5, 6.0));
        assert!((i.coverage - 0.968_75).abs() < 1e-15);
        // n = 5 cannot reach 95%: the range, with its coverage 1 - 2/32.
        let i = median_interval(&[5.0, 1.0, 3.0, 2.0, 4.0]);
        assert_eq!((i.lo, i.median, i.hi), (1.0, 3.0, 5.0));
        assert!((i.coverage - 0.9375).abs() < 1e-15);
        // One frame: no interval to speak of.
        assert_eq!(median_interval(&[2.5]).coverage, 0.0);
    }

    #[test]
    fn the_interval_holds_the_true_median_as_often_as_it_says() {
        // Exponential samples (skewed, like frame times), median ln 2, from a fixed LCG.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let trials = 4000;
        let mut held = 0;
        let mut coverage = 0.0;
        for _ in 0..trials {
            let v: Vec<f64> = (0..15).map(|_| -uniform().ln()).collect();
            let i = median_interval(&v);
            coverage = i.coverage;
            if i.lo <= std::f64::consts::LN_2 && std::f64::consts::LN_2 <= i.hi {
                held += 1;
            }
        }
        let rate = f64::from(held) / f64::from(trials);
        // 4000 trials: the rate's standard deviation is about 0.003.
        assert!(
            (rate - coverage).abs() < 0.015,
            "held {rate}, promised {coverage}"
        );
    }

    #[test]
    fn overlap() {
        let a = Interval {
            median: 1.0,
            lo: 0.9,
            hi: 1.1,
            coverage: 0.96,
        };
        let b = Interval {
            median: 1.2,
            lo: 1.1,
            hi: 1.3,
            coverage: 0.96,
        };
        let c = Interval {
            median: 1.5,
            lo: 1.4,
            hi: 1.6,
            coverage: 0.96,
        };
        assert!(a.overlaps(&b) && b.overlaps(&a));
        assert!(!a.overlaps(&c) && !c.overlaps(&a));
    }
}
