//! The statistics core of the post-study report: the tests the seed's two studies report
//! (sections 4.4.1 and 4.4.2), implemented here and checked value by value against scipy,
//! statsmodels and numpy (`study/fixtures/gen_stats_fixtures.py` writes the reference values,
//! `study/tests/stats_reference.rs` compares them).
//!
//! | function                        | reference                                   |
//! |---------------------------------|---------------------------------------------|
//! | [`one_way_anova`]               | `scipy.stats.f_oneway`                      |
//! | [`repeated_measures_anova`]     | `statsmodels` `AnovaRM`, one within factor  |
//! | [`paired_t_test`]               | `scipy.stats.ttest_rel`, two-sided          |
//! | [`linear_regression`]           | `scipy.stats.linregress`                    |
//! | [`pearson`]                     | `scipy.stats.pearsonr`, two-sided           |
//! | [`mean`], [`sample_sd`], [`standard_error`], [`median`], [`describe`] | numpy / `scipy.stats.sem` |
//! | [`pca()`]                       | numpy: centred columns, `numpy.linalg.svd`  |
//! | [`friedman`], [`average_ranks`] | `scipy.stats.friedmanchisquare`, `rankdata` |
//! | [`holm`]                        | `statsmodels` `multipletests(method="holm")` |
//! | [`welch_t_test`]                | `scipy.stats.ttest_ind(equal_var=False)`    |
//! | [`random_intercept_regression`] | `statsmodels` `mixedlm(...).fit(reml=True)` |
//! | [`fisher_exact`]                | `scipy.stats.fisher_exact`, two-sided       |
//!
//! Conventions shared by every function:
//!
//! - Input that no statistic can be computed from (no values, a group without values,
//!   sequences of different lengths, NaN or infinite values, too few observations) is an
//!   [`StatsError`], never a panic and never a silent NaN.
//! - Data that is valid but degenerate (zero variance, ties everywhere) gives the values scipy
//!   gives, NaN and infinities included, so that the report can say "undefined" exactly where
//!   scipy would. Each function's documentation lists its degenerate cases.
//! - Tail probabilities come from statrs's regularised incomplete beta function (see
//!   [`distributions`]); the test statistics are computed here.

pub mod anova;
pub mod contingency;
pub mod correlation;
pub mod descriptive;
pub mod distributions;
pub mod mixed;
pub mod pca;
pub mod rank;
pub mod regression;
pub mod ttest;

pub use anova::{one_way_anova, repeated_measures_anova, OneWayAnova, RepeatedMeasuresAnova};
pub use contingency::{fisher_exact, FisherExact};
pub use correlation::{pearson, Pearson};
pub use descriptive::{
    describe, mean, median, sample_sd, sample_variance, standard_error, Summary,
};
pub use mixed::{random_intercept_regression, MixedSlope};
pub use pca::{pca, Pca, PcaScaling};
pub use rank::{average_ranks, friedman, holm, Friedman};
pub use regression::{linear_regression, LinearRegression};
pub use ttest::{paired_t_test, welch_t_test, PairedTTest, WelchTTest};

/// Why a statistic could not be computed from the given data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    /// A sequence (or a group of an ANOVA) holds no values.
    #[error("{what} holds no values")]
    Empty { what: String },
    /// Fewer observations than the statistic needs (e.g. one value for a sample sd).
    #[error("{what} needs at least {needed} values, got {got}")]
    TooFew {
        what: String,
        needed: usize,
        got: usize,
    },
    /// Two sequences that must pair up value by value have different lengths.
    #[error("{what}: lengths differ ({left} and {right})")]
    LengthMismatch {
        what: String,
        left: usize,
        right: usize,
    },
    /// A NaN or infinite value in the input.
    #[error("{what}: value at index {index} is not finite ({value})")]
    NonFinite {
        what: String,
        index: usize,
        value: f64,
    },
    /// A statistic that is not defined when every value is the same (scipy raises here too,
    /// e.g. `linregress` with identical x values).
    #[error("{what}: every value is identical ({value}), so {why}")]
    ConstantInput {
        what: String,
        value: f64,
        why: &'static str,
    },
    /// The SVD's iteration did not converge (not expected for finite input).
    #[error("PCA: the singular value decomposition did not converge")]
    NoConvergence,
}

/// Shorthand for results of this module.
pub type StatsResult<T> = Result<T, StatsError>;

/// Refuses NaN and infinities, naming the first offending value.
pub(crate) fn check_finite(what: &str, values: &[f64]) -> StatsResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(StatsError::NonFinite {
            what: what.to_owned(),
            index,
            value: values[index],
        }),
    }
}

/// Refuses fewer than `needed` values (an empty sequence gets its own, clearer error).
pub(crate) fn check_len(what: &str, values: &[f64], needed: usize) -> StatsResult<()> {
    if values.is_empty() {
        return Err(StatsError::Empty {
            what: what.to_owned(),
        });
    }
    if values.len() < needed {
        return Err(StatsError::TooFew {
            what: what.to_owned(),
            needed,
            got: values.len(),
        });
    }
    Ok(())
}

/// Refuses two sequences that must pair up but have different lengths.
pub(crate) fn check_paired(what: &str, left: &[f64], right: &[f64]) -> StatsResult<()> {
    if left.len() != right.len() {
        return Err(StatsError::LengthMismatch {
            what: what.to_owned(),
            left: left.len(),
            right: right.len(),
        });
    }
    Ok(())
}

/// True when every value equals the first exactly, the test scipy uses to detect constant input.
pub(crate) fn is_constant(values: &[f64]) -> bool {
    values.iter().all(|&v| v == values[0])
}

/// Compensated (Neumaier) sum: as accurate as numpy's pairwise summation or better, so that
/// our means do not drift from numpy's on long or offset data.
pub(crate) fn accurate_sum(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut sum = 0.0_f64;
    let mut compensation = 0.0_f64;
    for v in values {
        let t = sum + v;
        if sum.abs() >= v.abs() {
            compensation += (sum - t) + v;
        } else {
            compensation += (v - t) + sum;
        }
        sum = t;
    }
    sum + compensation
}
