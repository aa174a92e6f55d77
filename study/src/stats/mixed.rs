//! A linear mixed model with a random intercept per group, fitted by REML:
//! `statsmodels.formula.api.mixedlm("y ~ x", data, groups=g).fit(reml=True)`.
//!
//! Study two's learning slope (score on the game's position) with the participants as a random
//! effect: each participant has a level of their own, and the slope is what they share. The
//! pooled regression ([`super::linear_regression`]) treats a participant's ten games as ten
//! independent people; this model does not.
//!
//! The model, for observation j of group i: `y_ij = β0 + β1 x_ij + u_i + e_ij`, with
//! `u_i ~ N(0, τ²)` and `e_ij ~ N(0, σ²)`. With `γ = τ²/σ²` the covariance of group i is
//! `σ² (I + γ J)`, whose inverse is `(I − c_i J) / σ²` with `c_i = γ / (1 + n_i γ)`, so for a
//! given γ the fixed effects are a weighted least-squares solution in closed form and σ² is
//! profiled out. What is left is the restricted (REML) log-likelihood of γ alone, up to a
//! constant:
//!
//! `−½ [ (N − p) ln(Q(γ) / (N − p)) + Σ_i ln(1 + n_i γ) + ln det(X'WX) ]`,
//!
//! with `Q` the weighted residual sum of squares and p = 2. It is maximised over γ ≥ 0 by a
//! grid over ln γ and golden-section refinement (a one-dimensional problem; the grid guards
//! against a second local maximum), with γ = 0 (no group variance) as a candidate too.
//! Standard errors are the GLS ones, `sqrt(σ² (X'V⁻¹X)⁻¹)` (what nlme and lme4 report);
//! statsmodels' `bse_fe` come from the observed Hessian over the fixed effects and the
//! variance together, which is the same for balanced groups and differs slightly otherwise
//! (1.6e-4 relative in the fixture's unbalanced case). As statsmodels, the fixed effects' tests
//! are z tests (normal two-sided p).

use serde::Serialize;

use super::{check_finite, check_paired, StatsError, StatsResult};

/// Result of [`random_intercept_regression`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MixedSlope {
    pub intercept: f64,
    pub slope: f64,
    pub intercept_stderr: f64,
    pub slope_stderr: f64,
    /// slope / its standard error.
    pub slope_z: f64,
    /// Two-sided p of the slope's z (normal), as statsmodels reports it.
    pub slope_p: f64,
    /// The groups' variance τ² (statsmodels' "Group Var", `cov_re`).
    pub group_variance: f64,
    /// The residual variance σ² (statsmodels' `scale`).
    pub residual_variance: f64,
    /// Observations and groups.
    pub n: usize,
    pub groups: usize,
}

/// One group's (x, y) observations.
struct Group {
    rows: Vec<(f64, f64)>,
}

/// For a given γ: (X'WX as [a11, a12, a22], β, Q).
fn weighted_fit(groups: &[Group], gamma: f64) -> Option<([f64; 3], [f64; 2], f64)> {
    let (mut a11, mut a12, mut a22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for g in groups {
        let n = g.rows.len() as f64;
        let c = gamma / (1.0 + n * gamma);
        let (sx, sy) = g.rows.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
        let (sxx, sxy) = g.rows.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x * x, b + x * y));
        a11 += n - c * n * n;
        a12 += sx - c * n * sx;
        a22 += sxx - c * sx * sx;
        b1 += sy - c * n * sy;
        b2 += sxy - c * sx * sy;
    }
    let det = a11 * a22 - a12 * a12;
    if !(det > 0.0) {
        return None;
    }
    let beta = [(a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det];
    // Q from the residuals themselves, not y'Wy − b'β (no cancellation).
    let mut q = 0.0;
    for g in groups {
        let n = g.rows.len() as f64;
        let c = gamma / (1.0 + n * gamma);
        let (ss, s) = g.rows.iter().fold((0.0, 0.0), |(ss, s), &(x, y)| {
            let r = y - beta[0] - beta[1] * x;
            (ss + r * r, s + r)
        });
        q += ss - c * s * s;
    }
    Some(([a11, a12, a22], beta, q))
}

/// The profiled REML criterion to minimise (minus twice the log-likelihood, up to a constant).
fn criterion(groups: &[Group], n: usize, gamma: f64) -> f64 {
    let Some((a, _, q)) = weighted_fit(groups, gamma) else { return f64::INFINITY };
    let dof = (n - 2) as f64;
    if !(q > 0.0) {
        return f64::INFINITY;
    }
    let log_det_v: f64 = groups.iter().map(|g| (1.0 + g.rows.len() as f64 * gamma).ln()).sum();
    dof * (q / dof).ln() + log_det_v + (a[0] * a[2] - a[1] * a[1]).ln()
}

/// Fit `y ~ x` with a random intercept per `group` (labels compared for equality) by REML.
///
/// Errors: lengths that differ, NaN or infinite values, fewer than two groups, fewer than
/// three observations, every x identical (no slope), or a perfect fit (no residual variance).
pub fn random_intercept_regression<G: PartialEq>(x: &[f64], y: &[f64], group: &[G]) -> StatsResult<MixedSlope> {
    check_paired("mixed model, x and y", x, y)?;
    if group.len() != x.len() {
        return Err(StatsError::LengthMismatch { what: "mixed model, x and the groups".into(), left: x.len(), right: group.len() });
    }
    check_finite("mixed model, x", x)?;
    check_finite("mixed model, y", y)?;
    let mut groups: Vec<(usize, Group)> = Vec::new();
    for (k, label) in group.iter().enumerate() {
        match groups.iter_mut().find(|(first, _)| group[*first] == *label) {
            Some((_, g)) => g.rows.push((x[k], y[k])),
            None => groups.push((k, Group { rows: vec![(x[k], y[k])] })),
        }
    }
    let groups: Vec<Group> = groups.into_iter().map(|(_, g)| g).collect();
    let n = x.len();
    if groups.len() < 2 {
        return Err(StatsError::TooFew { what: "mixed model, groups".into(), needed: 2, got: groups.len() });
    }
    if n < 3 {
        return Err(StatsError::TooFew { what: "mixed model, observations".into(), needed: 3, got: n });
    }
    if x.iter().all(|&v| v == x[0]) {
        return Err(StatsError::ConstantInput { what: "mixed model, x".into(), value: x[0], why: "the slope is not defined" });
    }
    if weighted_fit(&groups, 0.0).is_none_or(|(_, _, q)| !(q > 0.0)) {
        return Err(StatsError::ConstantInput { what: "mixed model, residuals".into(), value: 0.0, why: "the residual variance is zero" });
    }

    // Grid over ln γ, then golden-section search in the best cell's neighbourhood.
    let f = |ln_gamma: f64| criterion(&groups, n, ln_gamma.exp());
    let (lo, hi, steps) = (-25.0f64, 12.0f64, 148);
    let grid: Vec<(f64, f64)> = (0..=steps).map(|k| lo + (hi - lo) * k as f64 / steps as f64).map(|t| (t, f(t))).collect();
    let best = grid.iter().enumerate().min_by(|a, b| a.1 .1.total_cmp(&b.1 .1)).map_or(0, |(k, _)| k);
    let (mut a, mut b) = (grid[best.saturating_sub(1)].0, grid[(best + 1).min(steps)].0);
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - phi * (b - a), a + phi * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a).abs() < 1e-13 {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - phi * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + phi * (b - a);
            fd = f(d);
        }
    }
    let ln_gamma = (a + b) / 2.0;
    // γ = 0 (the boundary: no variance between groups) when it is at least as good.
    let gamma = if criterion(&groups, n, 0.0) <= f(ln_gamma) { 0.0 } else { ln_gamma.exp() };

    let (xtwx, beta, q) = weighted_fit(&groups, gamma).ok_or(StatsError::ConstantInput { what: "mixed model".into(), value: 0.0, why: "X'V⁻¹X is singular" })?;
    let sigma2 = q / (n - 2) as f64;
    let det = xtwx[0] * xtwx[2] - xtwx[1] * xtwx[1];
    let intercept_stderr = (sigma2 * xtwx[2] / det).sqrt();
    let slope_stderr = (sigma2 * xtwx[0] / det).sqrt();
    let slope_z = beta[1] / slope_stderr;
    let slope_p = statrs::function::erf::erfc(slope_z.abs() / std::f64::consts::SQRT_2);
    Ok(MixedSlope {
        intercept: beta[0],
        slope: beta[1],
        intercept_stderr,
        slope_stderr,
        slope_z,
        slope_p,
        group_variance: gamma * sigma2,
        residual_variance: sigma2,
        n,
        groups: groups.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_what_has_no_model() {
        assert!(random_intercept_regression(&[1.0, 2.0, 3.0], &[1.0, 2.0, 4.0], &[1, 1, 1]).is_err(), "one group");
        assert!(random_intercept_regression(&[1.0, 1.0, 1.0, 1.0], &[1.0, 2.0, 4.0, 3.0], &[1, 1, 2, 2]).is_err(), "constant x");
        assert!(random_intercept_regression(&[1.0, 2.0], &[1.0, 2.0, 4.0], &[1, 2]).is_err(), "lengths");
        assert!(random_intercept_regression(&[1.0, 2.0, 3.0, 4.0], &[1.0, f64::NAN, 4.0, 3.0], &[1, 1, 2, 2]).is_err(), "NaN");
    }
}
