//! Friedman's test across related samples (`scipy.stats.friedmanchisquare`): the omnibus test
//! on rankings the seed reports for Fig. 4.6 ("no difference among the three characterized
//! policies", p = 0.40 and 0.35).

use serde::Serialize;
use statrs::function::gamma::checked_gamma_ur;

use super::{check_finite, StatsError, StatsResult};

/// Result of [`friedman`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Friedman {
    /// The tie-corrected chi-square statistic.
    pub statistic: f64,
    /// `P(χ²(df) > statistic)`.
    pub p: f64,
    /// Levels - 1.
    pub df: usize,
    /// Subjects (rows).
    pub subjects: usize,
    /// Levels (columns).
    pub levels: usize,
}

/// The average ranks of `values` (1 = smallest; ties share the mean of their ranks), as
/// `scipy.stats.rankdata(method="average")`.
pub fn average_ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        // Positions i..=j (0-based) share the mean rank (i + 1 + j + 1) / 2.
        let rank = (i + j + 2) as f64 / 2.0;
        for &k in &order[i..=j] {
            ranks[k] = rank;
        }
        i = j + 1;
    }
    ranks
}

/// Friedman's test of `by_subject` (one row per subject, one column per level; the values are
/// ranked within each row, so they may be ranks already or any scores), with scipy's tie
/// correction: χ² = (12 / (n k (k + 1)) Σ_j R_j² − 3 n (k + 1)) / (1 − Σ (t³ − t) / (n k (k² − 1))),
/// R_j the column sums of the within-row ranks, t the sizes of the tie groups.
///
/// Degenerate: every row tied throughout gives χ² = NaN, p = NaN (0/0, as scipy).
///
/// Errors: fewer than two subjects or three levels (scipy needs three); rows of different
/// lengths; NaN or infinite values.
pub fn friedman<R: AsRef<[f64]>>(by_subject: &[R]) -> StatsResult<Friedman> {
    let n = by_subject.len();
    if n < 2 {
        return Err(StatsError::TooFew { what: "Friedman test subjects".into(), needed: 2, got: n });
    }
    let k = by_subject[0].as_ref().len();
    for (index, row) in by_subject.iter().enumerate() {
        let row = row.as_ref();
        let what = format!("Friedman test subject {index}");
        if row.len() != k {
            return Err(StatsError::LengthMismatch { what: format!("{what} against subject 0"), left: row.len(), right: k });
        }
        check_finite(&what, row)?;
    }
    if k < 3 {
        return Err(StatsError::TooFew { what: "Friedman test levels".into(), needed: 3, got: k });
    }
    let mut column_sums = vec![0.0; k];
    let mut ties = 0.0;
    for row in by_subject {
        let row = row.as_ref();
        for (sum, r) in column_sums.iter_mut().zip(average_ranks(row)) {
            *sum += r;
        }
        let mut sorted = row.to_vec();
        sorted.sort_by(f64::total_cmp);
        let mut i = 0;
        while i < sorted.len() {
            let mut j = i;
            while j + 1 < sorted.len() && sorted[j + 1] == sorted[i] {
                j += 1;
            }
            let t = (j - i + 1) as f64;
            ties += t * (t * t - 1.0);
            i = j + 1;
        }
    }
    let (nf, kf) = (n as f64, k as f64);
    let correction = 1.0 - ties / (kf * (kf * kf - 1.0) * nf);
    let ssbn: f64 = column_sums.iter().map(|s| s * s).sum();
    let statistic = (12.0 / (kf * nf * (kf + 1.0)) * ssbn - 3.0 * nf * (kf + 1.0)) / correction;
    Ok(Friedman { statistic, p: chi_square_sf(statistic, (k - 1) as f64), df: k - 1, subjects: n, levels: k })
}

/// `P(X > x)` for `X ~ χ²(df)`: the regularised upper incomplete gamma Q(df/2, x/2) (statrs).
/// NaN gives NaN, x ≤ 0 gives 1, +inf gives 0.
pub fn chi_square_sf(x: f64, df: f64) -> f64 {
    if x.is_nan() || !(df > 0.0) {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 1.0;
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    checked_gamma_ur(df / 2.0, x / 2.0).unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_share_ties_as_scipy_does() {
        assert_eq!(average_ranks(&[3.0, 1.0, 2.0]), vec![3.0, 1.0, 2.0]);
        assert_eq!(average_ranks(&[2.0, 1.0, 2.0, 5.0]), vec![2.5, 1.0, 2.5, 4.0]);
        assert_eq!(average_ranks(&[7.0, 7.0, 7.0]), vec![2.0, 2.0, 2.0]);
    }

    #[test]
    fn bad_input_is_refused_and_ties_throughout_are_undefined() {
        assert!(matches!(friedman(&[vec![1.0, 2.0, 3.0]]), Err(StatsError::TooFew { .. })));
        assert!(matches!(friedman(&[vec![1.0, 2.0], vec![2.0, 1.0]]), Err(StatsError::TooFew { .. })));
        assert!(matches!(friedman(&[vec![1.0, 2.0, 3.0], vec![1.0, 2.0]]), Err(StatsError::LengthMismatch { .. })));
        assert!(friedman(&[vec![1.0, f64::NAN, 3.0], vec![1.0, 2.0, 3.0]]).is_err());
        let tied = friedman(&[vec![1.0, 1.0, 1.0], vec![2.0, 2.0, 2.0]]).unwrap();
        assert!(tied.statistic.is_nan() && tied.p.is_nan());
    }
}

/// Holm's step-down adjustment of a family of p-values (`statsmodels.stats.multitest.
/// multipletests(p, method="holm")`): sorted ascending, p_(i) becomes the running maximum of
/// min(1, (m − i) p_(i)) (0-based i), returned in the input's order. A NaN p (a test that
/// could not be run) stays NaN and is not counted in the family.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}
