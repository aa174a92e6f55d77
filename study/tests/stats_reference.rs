//! The statistics core against scipy, statsmodels and numpy.
//!
//! `study/fixtures/stats_reference.json` holds reference values written by
//! `study/fixtures/gen_stats_fixtures.py` (regenerate with
//! `python3 study/fixtures/gen_stats_fixtures.py`); these tests need no Python.
//!
//! Every value must agree to 1e-9 relative, or 1e-12 absolute for values near zero (a p-value
//! of 1e-37 is held to 1e-9 *relative*: the absolute floor only rescues exact zeros and
//! rounding-level residue). NaN must be NaN and infinities must match exactly.
//!
//! Where we deliberately differ from the reference, the fixture says so (`deviation`) and
//! gives the value we return (`expected`); the test checks that value and prints why.
//! For the ANOVAs the fixture also holds F computed in exact rational arithmetic (`f_exact`),
//! which we must match to 1e-12 relative: on offset data (`large_offset_1e6`) statsmodels'
//! least squares is only good to about 3e-10, and the exact value sides with ours.
//!
//! The deliberate differences are:
//! - `anova_rm`, `zero_error_*`: statsmodels reports rounding noise for an exactly zero error
//!   sum of squares; we report F = inf / NaN as scipy's f_oneway does for constant groups.
//! - `descriptive`, `n1`: numpy's sd and sem of one value are NaN; ours are errors
//!   (`TooFew`), and `describe` gives `None`.
//! - `pca`, `wide_5x8`: the fifth singular value is rounding noise (rank 4): it is compared
//!   against 0 on the scale of the largest singular value, and its direction is not compared.

use std::path::Path;

use fencing_study::stats::{self, PcaScaling, StatsError};
use serde_json::Value;

const RELATIVE: f64 = 1e-9;
const ABSOLUTE: f64 = 1e-12;
const EXACT_RELATIVE: f64 = 1e-12;

fn reference() -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/stats_reference.json");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    serde_json::from_str(&text).expect("stats_reference.json is valid JSON")
}

fn cases<'a>(reference: &'a Value, section: &str) -> &'a [Value] {
    let cases = reference[section]
        .as_array()
        .unwrap_or_else(|| panic!("fixture section {section} missing"));
    assert!(!cases.is_empty(), "fixture section {section} is empty");
    cases
}

/// A number from the fixture: JSON numbers, or "nan" / "inf" / "-inf".
fn num(value: &Value) -> f64 {
    match value {
        Value::Number(n) => n.as_f64().unwrap(),
        Value::String(s) if s == "nan" => f64::NAN,
        Value::String(s) if s == "inf" => f64::INFINITY,
        Value::String(s) if s == "-inf" => f64::NEG_INFINITY,
        other => panic!("not a number in the fixture: {other}"),
    }
}

fn vector(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .expect("an array")
        .iter()
        .map(num)
        .collect()
}

fn matrix(value: &Value) -> Vec<Vec<f64>> {
    value
        .as_array()
        .expect("an array of arrays")
        .iter()
        .map(vector)
        .collect()
}

fn name(case: &Value) -> &str {
    case["name"].as_str().unwrap()
}

/// Collects every mismatch of a test so that one run shows them all.
#[derive(Default)]
struct Mismatches(Vec<String>);

impl Mismatches {
    fn check_with(&mut self, what: String, ours: f64, expected: f64, absolute: f64) {
        let ok = if expected.is_nan() {
            ours.is_nan()
        } else if expected.is_infinite() || ours.is_infinite() {
            ours == expected
        } else {
            let difference = (ours - expected).abs();
            difference <= absolute || difference <= RELATIVE * ours.abs().max(expected.abs())
        };
        if !ok {
            let relative = (ours - expected).abs() / expected.abs();
            self.0.push(format!(
                "{what}: ours {ours:e}, reference {expected:e} (relative difference {relative:e})"
            ));
        }
    }

    fn check(&mut self, what: String, ours: f64, expected: f64) {
        self.check_with(what, ours, expected, ABSOLUTE);
    }

    /// Against the fixture's exact rational-arithmetic value: 1e-12 relative, three digits
    /// tighter than against scipy or statsmodels, whose sums lose digits on offset data.
    fn check_exact(&mut self, what: String, ours: f64, exact: f64) {
        let ok = if exact.is_nan() {
            ours.is_nan()
        } else if exact.is_infinite() || ours.is_infinite() {
            ours == exact
        } else {
            (ours - exact).abs() <= ABSOLUTE.max(EXACT_RELATIVE * exact.abs())
        };
        if !ok {
            self.0
                .push(format!("{what}: ours {ours:e}, exact {exact:e}"));
        }
    }

    fn fail(&mut self, what: String) {
        self.0.push(what);
    }

    fn assert_none(self, section: &str) {
        assert!(
            self.0.is_empty(),
            "{section}: {} mismatches:\n{}",
            self.0.len(),
            self.0.join("\n")
        );
    }
}

#[test]
fn f_oneway_matches_scipy() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "f_oneway") {
        let groups = matrix(&case["groups"]);
        let n = name(case);
        match stats::one_way_anova(&groups) {
            Ok(ours) => {
                mismatches.check(format!("{n} eta²"), ours.eta_squared, num(&case["eta_squared"]));
                mismatches.check(format!("{n} F"), ours.f, num(&case["f"]));
                mismatches.check(format!("{n} p"), ours.p, num(&case["p"]));
                mismatches.check(
                    format!("{n} df_between"),
                    ours.df_between as f64,
                    num(&case["df_between"]),
                );
                mismatches.check(
                    format!("{n} df_within"),
                    ours.df_within as f64,
                    num(&case["df_within"]),
                );
                mismatches.check_exact(
                    format!("{n} F against exact arithmetic"),
                    ours.f,
                    num(&case["f_exact"]),
                );
            }
            Err(e) => mismatches.fail(format!("{n}: {e}")),
        }
    }
    mismatches.assert_none("f_oneway");
}

#[test]
fn anova_rm_matches_statsmodels() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "anova_rm") {
        let by_subject = matrix(&case["by_subject"]);
        let n = name(case);
        // Deliberate deviation: see the fixture's "deviation" text; we check our documented value.
        let expected = match case.get("deviation") {
            Some(why) => {
                println!(
                    "anova_rm {n}: deliberately differs from statsmodels: {}",
                    why.as_str().unwrap()
                );
                &case["expected"]
            }
            None => case,
        };
        match stats::repeated_measures_anova(&by_subject) {
            Ok(ours) => {
                // The effect size is checked against the exact value, deviation or not.
                mismatches.check(format!("{n} partial eta²"), ours.partial_eta_squared, num(&case["partial_eta_squared"]));
                mismatches.check(format!("{n} Greenhouse–Geisser ε"), ours.greenhouse_geisser_epsilon, num(&expected["greenhouse_geisser_epsilon"]));
                mismatches.check(format!("{n} Greenhouse–Geisser p"), ours.p_greenhouse_geisser, num(&expected["p_greenhouse_geisser"]));
                mismatches.check(format!("{n} F"), ours.f, num(&expected["f"]));
                mismatches.check(format!("{n} p"), ours.p, num(&expected["p"]));
                mismatches.check(
                    format!("{n} num df"),
                    ours.df_levels as f64,
                    num(&expected["df_num"]),
                );
                mismatches.check(
                    format!("{n} den df"),
                    ours.df_error as f64,
                    num(&expected["df_den"]),
                );
                // Exact arithmetic also decides the deviations: it gives inf and NaN there.
                mismatches.check_exact(
                    format!("{n} F against exact arithmetic"),
                    ours.f,
                    num(&case["f_exact"]),
                );
            }
            Err(e) => mismatches.fail(format!("{n}: {e}")),
        }
    }
    mismatches.assert_none("anova_rm");
}

#[test]
fn ttest_rel_matches_scipy() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "ttest_rel") {
        let n = name(case);
        match stats::paired_t_test(&vector(&case["a"]), &vector(&case["b"])) {
            Ok(ours) => {
                mismatches.check(format!("{n} Cohen's d_z"), ours.cohen_dz, num(&case["cohen_dz"]));
                // Includes scipy's degenerate values: t = ±inf, p = 0 for a constant non-zero
                // difference; t = p = NaN when every difference is zero.
                mismatches.check(format!("{n} t"), ours.t, num(&case["t"]));
                mismatches.check(format!("{n} p"), ours.p, num(&case["p"]));
                mismatches.check(format!("{n} df"), ours.df as f64, num(&case["df"]));
            }
            Err(e) => mismatches.fail(format!("{n}: {e}")),
        }
    }
    mismatches.assert_none("ttest_rel");
}

#[test]
fn fisher_exact_matches_scipy() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "fisher_exact") {
        let n = name(case);
        let t: Vec<Vec<u32>> = serde_json::from_value(case["table"].clone()).unwrap();
        let ours = stats::fisher_exact([[t[0][0], t[0][1]], [t[1][0], t[1][1]]]);
        mismatches.check(format!("{n} odds ratio"), ours.odds_ratio, num(&case["odds_ratio"]));
        mismatches.check(format!("{n} p"), ours.p, num(&case["p"]));
    }
    mismatches.assert_none("fisher_exact");
}

#[test]
fn ttest_welch_matches_scipy() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "ttest_welch") {
        let n = name(case);
        match stats::welch_t_test(&vector(&case["a"]), &vector(&case["b"])) {
            Ok(ours) => {
                // Includes the degenerate cases: both samples constant (t = ±inf or NaN, and
                // scipy's df = 1 for Welch's 0/0).
                mismatches.check(format!("{n} t"), ours.t, num(&case["t"]));
                mismatches.check(format!("{n} p"), ours.p, num(&case["p"]));
                mismatches.check(format!("{n} df"), ours.df, num(&case["df"]));
                mismatches.check(format!("{n} Cohen's d"), ours.cohen_d, num(&case["cohen_d"]));
            }
            Err(e) => mismatches.fail(format!("{n}: {e}")),
        }
    }
    mismatches.assert_none("ttest_welch");
}

/// The mixed model's estimates come from a numerical optimum (ours by golden section to 1e-13
/// in ln γ, statsmodels' by BFGS to a gradient of 1e-12), so they agree to the optimisers'
/// precision, not to rounding: every estimate to 1e-6 relative, the group variance to 1e-6 of
/// the total variance (where statsmodels stops short of the boundary γ = 0, it reports a
/// group variance of 0.004 against a residual variance of 10⁴; ours is 0 there). The standard
/// errors, z and p are the GLS ones, σ²(X'V⁻¹X)⁻¹ at statsmodels' variances (numpy, in the
/// fixture script); statsmodels' own `bse_fe` take the observed Hessian over every parameter,
/// which equals them for balanced groups and differs by 1.6e-4 relative in `unbalanced_groups`
/// (both are in the fixture).
#[test]
fn mixedlm_matches_statsmodels() {
    const OPTIMUM: f64 = 1e-6;
    let reference = reference();
    let mut failures = Vec::new();
    for case in cases(&reference, "mixedlm") {
        let n = name(case);
        let groups: Vec<&str> = case["g"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        let ours = match stats::random_intercept_regression(&vector(&case["x"]), &vector(&case["y"]), &groups) {
            Ok(m) => m,
            Err(e) => {
                failures.push(format!("{n}: {e}"));
                continue;
            }
        };
        let total = num(&case["residual_variance"]) + num(&case["group_variance"]);
        for (what, value, scale) in [
            ("intercept", ours.intercept, 0.0),
            ("slope", ours.slope, 0.0),
            ("gls_intercept_stderr", ours.intercept_stderr, 0.0),
            ("gls_slope_stderr", ours.slope_stderr, 0.0),
            ("gls_slope_z", ours.slope_z, 0.0),
            ("gls_slope_p", ours.slope_p, 0.0),
            ("residual_variance", ours.residual_variance, 0.0),
            ("group_variance", ours.group_variance, total),
        ] {
            let expected = num(&case[what]);
            let difference = (value - expected).abs();
            if !(difference <= OPTIMUM * value.abs().max(expected.abs()) || difference <= OPTIMUM * scale) {
                failures.push(format!("{n} {what}: ours {value:e}, statsmodels {expected:e}"));
            }
        }
    }
    assert!(failures.is_empty(), "mixedlm:\n{}", failures.join("\n"));
}

#[test]
fn linregress_matches_scipy() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "linregress") {
        let n = name(case);
        match stats::linear_regression(&vector(&case["x"]), &vector(&case["y"])) {
            Ok(ours) => {
                mismatches.check(format!("{n} slope"), ours.slope, num(&case["slope"]));
                mismatches.check(
                    format!("{n} intercept"),
                    ours.intercept,
                    num(&case["intercept"]),
                );
                mismatches.check(format!("{n} r"), ours.r, num(&case["r"]));
                mismatches.check(format!("{n} p"), ours.p, num(&case["p"]));
                mismatches.check(
                    format!("{n} stderr"),
                    ours.slope_stderr,
                    num(&case["stderr"]),
                );
                mismatches.check(
                    format!("{n} intercept_stderr"),
                    ours.intercept_stderr,
                    num(&case["intercept_stderr"]),
                );
            }
            Err(e) => mismatches.fail(format!("{n}: {e}")),
        }
    }
    mismatches.assert_none("linregress");
}

#[test]
fn pearsonr_matches_scipy() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "pearsonr") {
        let n = name(case);
        match stats::pearson(&vector(&case["x"]), &vector(&case["y"])) {
            Ok(ours) => {
                mismatches.check(format!("{n} r"), ours.r, num(&case["r"]));
                mismatches.check(format!("{n} p"), ours.p, num(&case["p"]));
            }
            Err(e) => mismatches.fail(format!("{n}: {e}")),
        }
    }
    mismatches.assert_none("pearsonr");
}

#[test]
fn friedman_matches_scipy() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "friedman") {
        let n = name(case);
        match stats::friedman(&matrix(&case["by_subject"])) {
            Ok(ours) => {
                mismatches.check(format!("{n} statistic"), ours.statistic, num(&case["statistic"]));
                mismatches.check(format!("{n} p"), ours.p, num(&case["p"]));
                mismatches.check(format!("{n} df"), ours.df as f64, num(&case["df"]));
            }
            Err(e) => mismatches.fail(format!("{n}: {e}")),
        }
    }
    mismatches.assert_none("friedman");
}

#[test]
fn holm_matches_statsmodels() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "holm") {
        let n = name(case);
        let ours = stats::holm(&vector(&case["p"]));
        for (i, (o, e)) in ours.iter().zip(vector(&case["adjusted"])).enumerate() {
            mismatches.check(format!("{n}[{i}]"), *o, e);
        }
    }
    mismatches.assert_none("holm");
}

#[test]
fn descriptive_matches_numpy() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "descriptive") {
        let n = name(case);
        let values = vector(&case["values"]);
        let expected_sd = num(&case["sd"]);
        let expected_sem = num(&case["sem"]);
        mismatches.check(
            format!("{n} mean"),
            stats::mean(&values).unwrap(),
            num(&case["mean"]),
        );
        mismatches.check(
            format!("{n} median"),
            stats::median(&values).unwrap(),
            num(&case["median"]),
        );
        let summary = stats::describe(&values).unwrap();
        if values.len() < 2 {
            // Deliberate deviation: numpy gives NaN (with a warning) for the sd of one value;
            // we refuse, and describe() says "undefined" with None.
            assert!(
                expected_sd.is_nan() && expected_sem.is_nan(),
                "{n}: numpy's sd of one value is NaN"
            );
            assert!(
                matches!(stats::sample_sd(&values), Err(StatsError::TooFew { .. })),
                "{n}: sd of one value"
            );
            assert!(
                matches!(
                    stats::standard_error(&values),
                    Err(StatsError::TooFew { .. })
                ),
                "{n}: sem of one value"
            );
            assert_eq!(
                (summary.sd, summary.sem),
                (None, None),
                "{n}: describe of one value"
            );
            continue;
        }
        mismatches.check(
            format!("{n} sd"),
            stats::sample_sd(&values).unwrap(),
            expected_sd,
        );
        mismatches.check(
            format!("{n} sem"),
            stats::standard_error(&values).unwrap(),
            expected_sem,
        );
        mismatches.check(format!("{n} describe sd"), summary.sd.unwrap(), expected_sd);
        mismatches.check(
            format!("{n} describe sem"),
            summary.sem.unwrap(),
            expected_sem,
        );
        mismatches.check(
            format!("{n} describe mean"),
            summary.mean,
            num(&case["mean"]),
        );
        mismatches.check(
            format!("{n} describe median"),
            summary.median,
            num(&case["median"]),
        );
    }
    mismatches.assert_none("descriptive");
}

#[test]
fn pca_matches_numpy_svd() {
    let reference = reference();
    let mut mismatches = Mismatches::default();
    for case in cases(&reference, "pca") {
        let n = name(case);
        let rows = matrix(&case["rows"]);
        let scaling = match case["scaling"].as_str().unwrap() {
            "centre" => PcaScaling::Centre,
            "standardise" => PcaScaling::Standardise,
            other => panic!("unknown scaling {other}"),
        };
        let ours = match stats::pca(&rows, scaling) {
            Ok(ours) => ours,
            Err(e) => {
                mismatches.fail(format!("{n}: {e}"));
                continue;
            }
        };
        let compared = case["compared_components"].as_u64().unwrap() as usize;
        let singular_values = vector(&case["singular_values"]);
        let largest_singular_value = singular_values[0];
        for (j, (ours, expected)) in ours.mean.iter().zip(vector(&case["mean"])).enumerate() {
            mismatches.check(format!("{n} mean[{j}]"), *ours, expected);
        }
        for (j, (ours, expected)) in ours.scale.iter().zip(vector(&case["scale"])).enumerate() {
            mismatches.check(format!("{n} scale[{j}]"), *ours, expected);
        }
        if ours.singular_values.len() != singular_values.len() {
            mismatches.fail(format!(
                "{n}: {} components, numpy has {}",
                ours.singular_values.len(),
                singular_values.len()
            ));
            continue;
        }
        let variance = vector(&case["explained_variance"]);
        let ratio = vector(&case["explained_variance_ratio"]);
        let components = matrix(&case["components"]);
        let scores = matrix(&case["scores"]);
        for i in 0..singular_values.len() {
            if i >= compared {
                // Rank-deficient tail: the singular value is rounding noise in both; compare it
                // with 0 on the scale of the largest one, and skip its arbitrary direction.
                let noise = 1e-12 * largest_singular_value;
                mismatches.check_with(
                    format!("{n} singular value {i} (rank-deficient)"),
                    ours.singular_values[i],
                    singular_values[i],
                    noise,
                );
                continue;
            }
            mismatches.check(
                format!("{n} singular value {i}"),
                ours.singular_values[i],
                singular_values[i],
            );
            mismatches.check(
                format!("{n} explained variance {i}"),
                ours.explained_variance[i],
                variance[i],
            );
            mismatches.check(
                format!("{n} explained variance ratio {i}"),
                ours.explained_variance_ratio[i],
                ratio[i],
            );
            // Components are unit vectors: an entry near 0 is held to 1e-9 absolute, since
            // relative agreement of a 1e-14 entry would only compare rounding noise.
            for (j, (a, b)) in ours.components[i].iter().zip(&components[i]).enumerate() {
                mismatches.check_with(format!("{n} component {i}[{j}]"), *a, *b, RELATIVE);
            }
            // Scores: the same, on the scale of the largest singular value.
            for (r, (ours_row, expected_row)) in ours.scores.iter().zip(&scores).enumerate() {
                mismatches.check_with(
                    format!("{n} score [{r}][{i}]"),
                    ours_row[i],
                    expected_row[i],
                    RELATIVE * largest_singular_value,
                );
            }
        }
    }
    mismatches.assert_none("pca");
}
