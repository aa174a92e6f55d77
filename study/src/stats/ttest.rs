//! Paired (related-samples) t-test, two-sided: `scipy.stats.ttest_rel(a, b)`; Welch's
//! two-sample t-test, two-sided: `scipy.stats.ttest_ind(a, b, equal_var=False)`.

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

/// Result of [`welch_t_test`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WelchTTest {
    /// t = (mean(a) − mean(b)) / sqrt(var(a)/n_a + var(b)/n_b).
    pub t: f64,
    /// Two-sided p-value, `P(|T(df)| > |t|)`.
    pub p: f64,
    /// Welch–Satterthwaite degrees of freedom (not an integer).
    pub df: f64,
    /// mean(a) − mean(b).
    pub mean_difference: f64,
    /// Cohen's d with the two samples' average variance, (mean(a) − mean(b)) / sqrt((var(a) +
    /// var(b)) / 2): the effect size that goes with Welch's test (unequal variances).
    pub cohen_d: f64,
    pub n_a: usize,
    pub n_b: usize,
}

/// Two-sided Welch's t-test of two independent samples (unequal variances).
///
/// Degenerate cases, as scipy: both samples constant gives t = ±inf (p = 0) for different
/// means and t = NaN (p = NaN) for equal ones; Welch's df is then 0/0, which scipy replaces by
/// 1, and so does this.
///
/// Errors: fewer than two values in either sample, NaN or infinite values.
pub fn welch_t_test(a: &[f64], b: &[f64]) -> StatsResult<WelchTTest> {
    check_len("Welch's t-test, first sample", a, 2)?;
    check_len("Welch's t-test, second sample", b, 2)?;
    check_finite("Welch's t-test, first sample", a)?;
    check_finite("Welch's t-test, second sample", b)?;
    let (n_a, n_b) = (a.len(), b.len());
    let (mean_a, mean_b) = (mean_unchecked(a), mean_unchecked(b));
    let var = |x: &[f64]| if is_constant(x) { 0.0 } else { sum_of_squares_unchecked(x) / (x.len() - 1) as f64 };
    let (va, vb) = (var(a), var(b));
    let mean_difference = mean_a - mean_b;
    let (sa, sb) = (va / n_a as f64, vb / n_b as f64);
    let (t, df, cohen_d) = if sa + sb == 0.0 {
        let v = if mean_difference == 0.0 { f64::NAN } else { f64::INFINITY.copysign(mean_difference) };
        (v, 1.0, v)
    } else {
        let df = (sa + sb).powi(2) / (sa * sa / (n_a - 1) as f64 + sb * sb / (n_b - 1) as f64);
        (mean_difference / (sa + sb).sqrt(), df, mean_difference / ((va + vb) / 2.0).sqrt())
    };
    Ok(WelchTTest { t, p: t_two_sided_p(t, df), df, mean_difference, cohen_d, n_a, n_b })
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
