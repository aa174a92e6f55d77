//! Paired (related-samples) t-test, two-sided: `scipy.stats.ttest_rel(a, b)`.

use serde::Serialize;

use super::descriptive::{mean_unchecked, sum_of_squares_unchecked};
use super::distributions::t_two_sided_p;
use super::{check_finite, check_len, check_paired, is_constant, StatsResult};

/// Result of [`paired_t_test`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairedTTest {
    /// t = mean(a - b) / (sd(a - b) / sqrt(n)).
    pub t: f64,
    /// Two-sided p-value, `P(|T(df)| > |t|)`.
    pub p: f64,
    /// Degrees of freedom, n - 1.
    pub df: usize,
    /// mean(a - b), the estimate the test is about.
    pub mean_difference: f64,
    /// Cohen's d_z, the effect size of a paired design: the mean difference over the sample SD
    /// of the differences (±inf where the differences are constant and not zero, NaN where they
    /// are all zero, as t).
    pub cohen_dz: f64,
}

/// Two-sided paired t-test of `a` against `b` (pair i is `a[i]`, `b[i]`).
///
/// Degenerate cases, as scipy (which divides by a zero standard error):
/// - every difference identical and non-zero: t = ±inf, p = 0;
/// - every difference zero (identical samples, or every pair tied): t = NaN, p = NaN.
///
/// The zero-variance case is decided by exact comparison of the differences, so differences
/// like `0.1, 0.1, 0.1` count as constant even where numpy's variance is rounding noise.
///
/// Errors: different lengths, fewer than two pairs, NaN or infinite values.
pub fn paired_t_test(a: &[f64], b: &[f64]) -> StatsResult<PairedTTest> {
    check_paired("paired t-test", a, b)?;
    check_len("paired t-test", a, 2)?;
    check_finite("paired t-test, first sample", a)?;
    check_finite("paired t-test, second sample", b)?;
    let differences: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let n = differences.len();
    let df = n - 1;
    let mean_difference = mean_unchecked(&differences);
    let (t, cohen_dz) = if is_constant(&differences) {
        // 0/0 or ±d/0, as numpy's division gives.
        let v = if differences[0] == 0.0 { f64::NAN } else { f64::INFINITY.copysign(differences[0]) };
        (v, v)
    } else {
        let variance = sum_of_squares_unchecked(&differences) / df as f64;
        (mean_difference / (variance / n as f64).sqrt(), mean_difference / variance.sqrt())
    };
    Ok(PairedTTest {
        t,
        p: t_two_sided_p(t, df as f64),
        df,
        mean_difference,
        cohen_dz,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::StatsError;

    #[test]
    fn refuses_bad_input() {
        assert!(matches!(
            paired_t_test(&[1.0, 2.0], &[1.0]),
            Err(StatsError::LengthMismatch {
                left: 2,
                right: 1,
                ..
            })
        ));
        assert!(matches!(
            paired_t_test(&[1.0], &[2.0]),
            Err(StatsError::TooFew { .. })
        ));
        assert!(matches!(
            paired_t_test(&[], &[]),
            Err(StatsError::Empty { .. })
        ));
        assert!(matches!(
            paired_t_test(&[1.0, 2.0], &[f64::NAN, 1.0]),
            Err(StatsError::NonFinite { .. })
        ));
    }

    #[test]
    fn constant_non_integer_differences_are_zero_variance() {
        let r = paired_t_test(&[0.3, 1.3, 2.3], &[0.2, 1.2, 2.2]).unwrap();
        // 0.3 - 0.2 and 1.3 - 1.2 differ in the last bits, so this is not exactly constant.
        assert!(r.t.is_finite());
        let r = paired_t_test(&[0.1, 0.1, 0.1], &[0.0, 0.0, 0.0]).unwrap();
        assert_eq!((r.t, r.p), (f64::INFINITY, 0.0));
    }
}
