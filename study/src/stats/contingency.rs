//! Fisher's exact test of a 2 × 2 table, as `scipy.stats.fisher_exact` (two-sided).
//!
//! The report's Increased Engagement split asks whether agreeing (IE ≥ 4) goes with exercising
//! less than three hours a week; with 16 participants the counts are small and a χ² test's
//! approximation does not hold, so the test is the exact one.

use serde::Serialize;
use statrs::function::factorial::ln_binomial;


/// Fisher's exact test of `[[a, b], [c, d]]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FisherExact {
    /// The sample odds ratio a·d / (b·c), as scipy: +∞ when b·c = 0, NaN when a row or a column
    /// is empty.
    pub odds_ratio: f64,
    /// Two-sided p: the probability, under the hypergeometric distribution of `a` with the
    /// margins fixed, of every table no more probable than this one (scipy's relative
    /// tolerance of 10⁻¹⁴ on "no more"); 1 when a row or a column is empty.
    pub p: f64,
    /// The table, `[[a, b], [c, d]]`.
    pub table: [[u32; 2]; 2],
}

/// Fisher's exact test, two-sided, of the 2 × 2 table `[[a, b], [c, d]]` (rows: groups,
/// columns: outcome). Every table of counts has one (u32 counts cannot overflow the sums).
pub fn fisher_exact(table: [[u32; 2]; 2]) -> FisherExact {
    let [[a, b], [c, d]] = table.map(|r| r.map(u64::from));
    let (n1, n2, n) = (a + b, c + d, a + c);
    if n1 == 0 || n2 == 0 || n == 0 || b + d == 0 {
        return FisherExact { odds_ratio: f64::NAN, p: 1.0, table };
    }
    let odds_ratio = if b > 0 && c > 0 { (a as f64 * d as f64) / (b as f64 * c as f64) } else { f64::INFINITY };
    // P(X = x) for X ~ Hypergeometric(N = n1 + n2, K = n1, draws n): the first row's count.
    let ln_all = ln_binomial(n1 + n2, n);
    let pmf = |x: u64| (ln_binomial(n1, x) + ln_binomial(n2, n - x) - ln_all).exp();
    let lo = n.saturating_sub(n2);
    let hi = n.min(n1);
    let mode = ((n + 1) as f64 * (n1 + 1) as f64 / (n1 + n2 + 2) as f64).floor() as u64;
    let (p_exact, p_mode) = (pmf(a), pmf(mode.clamp(lo, hi)));
    const EPSILON: f64 = 1e-14;
    if (p_exact - p_mode).abs() / p_exact.max(p_mode) <= EPSILON {
        return FisherExact { odds_ratio, p: 1.0, table };
    }
    let bound = p_exact * (1.0 + EPSILON);
    let p: f64 = (lo..=hi).map(pmf).filter(|&q| q <= bound).sum();
    FisherExact { odds_ratio, p: p.min(1.0), table }
}
