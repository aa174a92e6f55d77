//! One-way ANOVA (scipy's `f_oneway`) and one-way repeated-measures ANOVA (statsmodels'
//! `AnovaRM` with one within-subject factor).
//!
//! The seed (4.4.1) runs one-way ANOVAs across the five game positions of each policy and
//! across the policies. Those games repeat within participants, so the report also gives the
//! repeated-measures ANOVA, which removes between-participant variance from the error term.

use serde::Serialize;

use super::descriptive::mean_unchecked;
use super::distributions::f_sf;
use super::{accurate_sum, check_finite, is_constant, StatsError, StatsResult};

/// Result of [`one_way_anova`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OneWayAnova {
    /// F = mean square between groups / mean square within groups.
    pub f: f64,
    /// `P(F(df_between, df_within) > f)`.
    pub p: f64,
    /// Number of groups - 1.
    pub df_between: usize,
    /// Number of values - number of groups.
    pub df_within: usize,
    /// η² = SS_between / SS_total = F·df1 / (F·df1 + df2) (1 for F = inf, NaN for F = NaN).
    pub eta_squared: f64,
}

/// One-way ANOVA of two or more independent groups, possibly of different sizes
/// (`scipy.stats.f_oneway(*groups)`).
///
/// Degenerate cases, as scipy:
/// - every group constant, not all with the same value: F = +inf, p = 0;
/// - every value identical: F = NaN, p = NaN;
/// - some groups constant, others not: the ordinary F.
///
/// Errors: fewer than two groups (scipy raises too); an empty group, a NaN or infinite value,
/// every group holding a single value (no within-group degrees of freedom) — for these three
/// scipy returns F = p = NaN, and a report must say why a test is missing rather than print
/// NaN.
pub fn one_way_anova<G: AsRef<[f64]>>(groups: &[G]) -> StatsResult<OneWayAnova> {
    if groups.len() < 2 {
        return Err(StatsError::TooFew {
            what: "one-way ANOVA groups".into(),
            needed: 2,
            got: groups.len(),
        });
    }
    for (index, group) in groups.iter().enumerate() {
        let group = group.as_ref();
        if group.is_empty() {
            return Err(StatsError::Empty {
                what: format!("one-way ANOVA group {index}"),
            });
        }
        check_finite(&format!("one-way ANOVA group {index}"), group)?;
    }
    let n_groups = groups.len();
    let n_total: usize = groups.iter().map(|g| g.as_ref().len()).sum();
    if n_total == n_groups {
        return Err(StatsError::TooFew {
            what: "one-way ANOVA (every group has one value, so no within-group variance)".into(),
            needed: n_groups + 1,
            got: n_total,
        });
    }
    let df_between = n_groups - 1;
    let df_within = n_total - n_groups;

    // Centre every value on the grand mean first (as scipy does): on offset data (scores of
    // 1e6 + small differences) a group mean minus the grand mean, each rounded at the scale of
    // 1e6, would lose digits; differences of nearby values are exact.
    let grand_mean =
        accurate_sum(groups.iter().flat_map(|g| g.as_ref().iter().copied())) / n_total as f64;
    let centred: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| g.as_ref().iter().map(|v| v - grand_mean).collect())
        .collect();
    let centred_grand_mean = accurate_sum(centred.iter().flatten().copied()) / n_total as f64;
    let mut ss_between_terms = Vec::with_capacity(n_groups);
    let mut ss_within_terms = Vec::with_capacity(n_total);
    for group in &centred {
        let group_mean = mean_unchecked(group);
        let offset = group_mean - centred_grand_mean;
        ss_between_terms.push(group.len() as f64 * offset * offset);
        ss_within_terms.extend(group.iter().map(|v| (v - group_mean) * (v - group_mean)));
    }
    let ss_between = accurate_sum(ss_between_terms);
    let ss_within = accurate_sum(ss_within_terms);

    // scipy decides these by exact comparison of the values (scipy issue 11669), not from the
    // sums of squares, which are rounding noise rather than 0 for constant non-integer groups.
    let all_groups_constant = groups.iter().all(|g| is_constant(g.as_ref()));
    let first = groups[0].as_ref()[0];
    let all_identical = groups
        .iter()
        .all(|g| g.as_ref().iter().all(|&v| v == first));
    let f = if all_identical {
        f64::NAN
    } else if all_groups_constant {
        f64::INFINITY
    } else {
        (ss_between / df_between as f64) / (ss_within / df_within as f64)
    };
    Ok(OneWayAnova {
        f,
        p: f_sf(f, df_between as f64, df_within as f64),
        df_between,
        df_within,
        eta_squared: eta_squared_of(f, df_between, df_within),
    })
}

/// Result of [`repeated_measures_anova`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RepeatedMeasuresAnova {
    /// F = mean square of the levels / mean square of the error (level × subject interaction).
    pub f: f64,
    /// `P(F(df_levels, df_error) > f)`.
    pub p: f64,
    /// Numerator degrees of freedom: levels - 1 (statsmodels' "Num DF").
    pub df_levels: usize,
    /// Denominator degrees of freedom: (levels - 1)(subjects - 1) (statsmodels' "Den DF").
    pub df_error: usize,
    /// Partial η² = SS_levels / (SS_levels + SS_error) = F·df1 / (F·df1 + df2) (1 for F = inf,
    /// NaN for F = NaN).
    pub partial_eta_squared: f64,
    /// Greenhouse–Geisser's sphericity ε = tr(S*)² / ((k − 1) tr(S*²)), S* the double-centred
    /// sample covariance of the levels (1 for two levels; NaN where the levels do not vary).
    pub greenhouse_geisser_epsilon: f64,
    /// The p-value with both dfs multiplied by ε.
    pub p_greenhouse_geisser: f64,
}

/// Greenhouse–Geisser's ε of a balanced design (rows = subjects, columns = levels).
fn greenhouse_geisser<R: AsRef<[f64]>>(by_subject: &[R]) -> f64 {
    let n = by_subject.len();
    let k = by_subject.first().map_or(0, |r| r.as_ref().len());
    if n < 2 || k < 2 {
        return f64::NAN;
    }
    let means: Vec<f64> = (0..k).map(|j| by_subject.iter().map(|r| r.as_ref()[j]).sum::<f64>() / n as f64).collect();
    let mut cov = vec![vec![0.0; k]; k];
    for (j, row) in cov.iter_mut().enumerate() {
        for (l, c) in row.iter_mut().enumerate() {
            *c = by_subject.iter().map(|r| (r.as_ref()[j] - means[j]) * (r.as_ref()[l] - means[l])).sum::<f64>() / (n - 1) as f64;
        }
    }
    let row_means: Vec<f64> = cov.iter().map(|r| r.iter().sum::<f64>() / k as f64).collect();
    let grand = row_means.iter().sum::<f64>() / k as f64;
    let (mut trace, mut trace_sq) = (0.0, 0.0);
    for j in 0..k {
        for l in 0..k {
            // S is symmetric, so its column means are its row means.
            let centred = cov[j][l] - row_means[j] - row_means[l] + grand;
            if j == l {
                trace += centred;
            }
            trace_sq += centred * centred;
        }
    }
    // No structure left after double-centring (exactly additive data: every covariance equal)
    // is 0/0; rounding in the column means leaves residue of the order of ε·scale, not 0.
    let scale = cov.iter().flatten().fold(0.0f64, |m, c| m.max(c.abs()));
    if trace_sq <= (1e-10 * scale).powi(2) || scale == 0.0 {
        return f64::NAN;
    }
    (trace * trace / ((k - 1) as f64 * trace_sq)).min(1.0)
}

/// The share of variance an F with these degrees of freedom stands for: F·d1 / (F·d1 + d2),
/// which is η² for a one-way ANOVA and partial η² for a repeated-measures one.
pub fn eta_squared_of(f: f64, df1: usize, df2: usize) -> f64 {
    if f == f64::INFINITY {
        return 1.0;
    }
    let effect = f * df1 as f64;
    effect / (effect + df2 as f64)
}

/// One-way repeated-measures ANOVA on a balanced design: `by_subject[i][j]` is subject i's
/// value at level j of the within-subject factor (e.g. participant i's mean score against
/// policy j). Matches statsmodels' `AnovaRM(data, depvar, subject, within=[factor]).fit()`.
///
/// The error sum of squares is `Σ (x_ij - subject_mean_i - level_mean_j + grand_mean)²`.
///
/// Degenerate cases, where we deliberately differ from statsmodels (which reports rounding
/// noise: an F of 1e30, or a negative F) and follow what scipy's `f_oneway` does for constant
/// groups instead:
/// - exactly additive data (every subject's row is the first row plus a constant, compared
///   exactly, so the error is exactly 0) with differing level means: F = +inf, p = 0;
/// - every subject constant across the levels (no level effect and no error): F = NaN, p = NaN.
///
/// Data that is additive only up to rounding gets the ordinary (very large) F.
///
/// Errors: fewer than two subjects or two levels; rows of different lengths (unbalanced: the
/// report must say what was excluded and why before calling this); NaN or infinite values.
pub fn repeated_measures_anova<R: AsRef<[f64]>>(
    by_subject: &[R],
) -> StatsResult<RepeatedMeasuresAnova> {
    let n_subjects = by_subject.len();
    if n_subjects < 2 {
        return Err(StatsError::TooFew {
            what: "repeated-measures ANOVA subjects".into(),
            needed: 2,
            got: n_subjects,
        });
    }
    let n_levels = by_subject[0].as_ref().len();
    for (index, row) in by_subject.iter().enumerate() {
        let row = row.as_ref();
        let what = format!("repeated-measures ANOVA subject {index}");
        if row.len() != n_levels {
            return Err(StatsError::LengthMismatch {
                what: format!("{what} against subject 0"),
                left: row.len(),
                right: n_levels,
            });
        }
        check_finite(&what, row)?;
    }
    if n_levels < 2 {
        return Err(StatsError::TooFew {
            what: "repeated-measures ANOVA levels".into(),
            needed: 2,
            got: n_levels,
        });
    }
    let df_levels = n_levels - 1;
    let df_error = (n_levels - 1) * (n_subjects - 1);

    // Centred on the grand mean first, for the reason given in one_way_anova.
    let n_values = (n_subjects * n_levels) as f64;
    let raw_grand_mean =
        accurate_sum(by_subject.iter().flat_map(|r| r.as_ref().iter().copied())) / n_values;
    let centred: Vec<Vec<f64>> = by_subject
        .iter()
        .map(|r| r.as_ref().iter().map(|v| v - raw_grand_mean).collect())
        .collect();
    let grand_mean = accurate_sum(centred.iter().flatten().copied()) / n_values;
    let subject_means: Vec<f64> = centred.iter().map(|r| mean_unchecked(r)).collect();
    let level_means: Vec<f64> = (0..n_levels)
        .map(|j| accurate_sum(centred.iter().map(|r| r[j])) / n_subjects as f64)
        .collect();

    let ss_levels = n_subjects as f64
        * accurate_sum(
            level_means
                .iter()
                .map(|m| (m - grand_mean) * (m - grand_mean)),
        );
    let ss_error = accurate_sum(centred.iter().zip(&subject_means).flat_map(
        |(row, subject_mean)| {
            row.iter().zip(&level_means).map(move |(x, level_mean)| {
                let residual = x - subject_mean - level_mean + grand_mean;
                residual * residual
            })
        },
    ));

    let first_row = by_subject[0].as_ref();
    let exactly_additive = by_subject.iter().all(|row| {
        let row = row.as_ref();
        let shift = row[0] - first_row[0];
        row.iter().zip(first_row).all(|(x, x0)| x - x0 == shift)
    });
    let f = if exactly_additive && is_constant(first_row) {
        f64::NAN
    } else if exactly_additive {
        f64::INFINITY
    } else {
        (ss_levels / df_levels as f64) / (ss_error / df_error as f64)
    };
    let epsilon = greenhouse_geisser(by_subject);
    Ok(RepeatedMeasuresAnova {
        f,
        p: f_sf(f, df_levels as f64, df_error as f64),
        df_levels,
        df_error,
        partial_eta_squared: eta_squared_of(f, df_levels, df_error),
        greenhouse_geisser_epsilon: epsilon,
        p_greenhouse_geisser: f_sf(f, epsilon * df_levels as f64, epsilon * df_error as f64),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_way_refuses_bad_input() {
        assert!(matches!(
            one_way_anova(&[vec![1.0, 2.0]]),
            Err(StatsError::TooFew { .. })
        ));
        assert!(matches!(
            one_way_anova(&[vec![1.0, 2.0], vec![]]),
            Err(StatsError::Empty { .. })
        ));
        assert!(matches!(
            one_way_anova(&[vec![1.0], vec![2.0]]),
            Err(StatsError::TooFew { .. })
        ));
        assert!(matches!(
            one_way_anova(&[vec![1.0, f64::NAN], vec![2.0]]),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
        let no_groups: [Vec<f64>; 0] = [];
        assert!(one_way_anova(&no_groups).is_err());
    }

    #[test]
    fn repeated_measures_refuses_bad_input() {
        assert!(matches!(
            repeated_measures_anova(&[vec![1.0, 2.0]]),
            Err(StatsError::TooFew { .. })
        ));
        assert!(matches!(
            repeated_measures_anova(&[vec![1.0, 2.0], vec![1.0]]),
            Err(StatsError::LengthMismatch { .. })
        ));
        assert!(matches!(
            repeated_measures_anova(&[vec![1.0], vec![2.0]]),
            Err(StatsError::TooFew { .. })
        ));
        assert!(matches!(
            repeated_measures_anova(&[vec![1.0, 2.0], vec![f64::INFINITY, 1.0]]),
            Err(StatsError::NonFinite { .. })
        ));
        let empty_rows: [Vec<f64>; 2] = [vec![], vec![]];
        assert!(repeated_measures_anova(&empty_rows).is_err());
    }

    #[test]
    fn two_level_repeated_measures_is_the_square_of_the_paired_t() {
        let rows = [[3.0, 5.0], [2.0, 2.5], [7.0, 9.0], [4.0, 4.0], [1.0, 3.5]];
        let rm = repeated_measures_anova(&rows).unwrap();
        let a: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        let b: Vec<f64> = rows.iter().map(|r| r[1]).collect();
        let t = crate::stats::paired_t_test(&a, &b).unwrap();
        assert!((rm.f - t.t * t.t).abs() < 1e-12 * rm.f);
        assert!((rm.p - t.p).abs() < 1e-12);
    }
}
