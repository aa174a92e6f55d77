//! Gameplay style (section 4.3.3): a defender's style is the mean of the eight trajectory
//! features of the robot bat over its tournament games (the study report's own definitions,
//! `fencing_study::report::features`, so that a trained defender's style and a recorded game's
//! are the same numbers), PCA on the styles, and the choice of the three most distinct.
//!
//! "Most distinct": PCA of the standardised styles (the features are in different units),
//! three components kept (the seed: "less than 2 % information loss"), and the three defenders
//! whose smallest pairwise Euclidean distance in those three components is largest (ties: the
//! larger sum of the three distances). A defender's own spread is the largest distance between
//! the projections of its style measured on disjoint blocks of its games (different seeds).

use fencing_study::report::features::FEATURE_NAMES;
use fencing_study::stats::pca::{pca, PcaScaling};
use serde::Serialize;

/// Number of style features.
pub const FEATURES: usize = FEATURE_NAMES.len();

/// Components kept.
pub const COMPONENTS: usize = 3;

/// The mean of per-game feature vectors.
pub fn mean_style(games: &[[f64; FEATURES]]) -> [f64; FEATURES] {
    let mut m = [0.0; FEATURES];
    for g in games {
        for k in 0..FEATURES {
            m[k] += g[k];
        }
    }
    m.map(|x| x / games.len().max(1) as f64)
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

/// One defender's place in the style space.
#[derive(Debug, Clone, Serialize)]
pub struct DefenderStyle {
    /// Its name in the pipeline (`run-0`, …, `warm-start`).
    pub name: String,
    /// Mean features over its games.
    pub features: [f64; FEATURES],
    /// Its coordinates on the kept components.
    pub components: Vec<f64>,
    /// Its own spread: the largest distance between the projections of block styles.
    pub seed_spread: f64,
    /// Games its style is the mean of.
    pub games: usize,
}

/// The result of the selection.
#[derive(Debug, Clone, Serialize)]
pub struct StyleSelection {
    /// The feature names.
    pub feature_names: Vec<&'static str>,
    /// Explained-variance ratio of every component of the fit.
    pub explained_variance_ratio: Vec<f64>,
    /// Of it, what the kept components retain.
    pub retained_variance: f64,
    /// The kept components' loadings (standardised features).
    pub loadings: Vec<Vec<f64>>,
    /// Every candidate defender (the PCA is fitted on these).
    pub candidates: Vec<DefenderStyle>,
    /// Defenders projected onto the fit without being part of it (the warm-start).
    pub others: Vec<DefenderStyle>,
    /// The chosen three, by index into `candidates`, in order of their first component.
    pub chosen: Vec<usize>,
    /// Their pairwise distances on the kept components: (i, j, distance).
    pub chosen_distances: Vec<(usize, usize, f64)>,
    /// The smallest of them.
    pub min_chosen_distance: f64,
    /// The largest single-defender spread among the candidates.
    pub max_seed_spread: f64,
    /// Whether the chosen three are further apart than any defender is from itself.
    pub distinct_beyond_spread: bool,
}

/// Why the selection could not be made.
#[derive(Debug, thiserror::Error)]
pub enum StyleError {
    /// Too few candidates.
    #[error("style selection needs at least 3 candidate defenders, found {0}")]
    TooFew(usize),
    /// The PCA failed (e.g. a feature constant across every defender).
    #[error("style PCA: {0}")]
    Pca(String),
}

/// Select the three most distinct of `candidates` (name, per-game features in seed order),
/// projecting `others` too. `blocks` disjoint blocks of games give each defender's spread.
pub fn select(candidates: &[(String, Vec<[f64; FEATURES]>)], others: &[(String, Vec<[f64; FEATURES]>)], blocks: usize) -> Result<StyleSelection, StyleError> {
    if candidates.len() < 3 {
        return Err(StyleError::TooFew(candidates.len()));
    }
    let styles: Vec<[f64; FEATURES]> = candidates.iter().map(|(_, g)| mean_style(g)).collect();
    // A feature constant across the candidates carries no style and cannot be standardised
    // (sd 0): it is left out of the fit (its loading is reported as 0).
    let varying: Vec<usize> = (0..FEATURES)
        .filter(|&k| {
            let first = styles[0][k];
            styles.iter().any(|s| (s[k] - first).abs() > 1e-12 * first.abs().max(1.0))
        })
        .collect();
    let pick = |s: &[f64; FEATURES]| varying.iter().map(|&k| s[k]).collect::<Vec<f64>>();
    let rows: Vec<Vec<f64>> = styles.iter().map(pick).collect();
    let fit = pca(&rows, PcaScaling::Standardise).map_err(|e| StyleError::Pca(e.to_string()))?;
    let kept = COMPONENTS.min(fit.components.len());
    let project = |s: &[f64; FEATURES]| -> Result<Vec<f64>, StyleError> {
        let mut p = fit.project(&pick(s)).map_err(|e| StyleError::Pca(e.to_string()))?;
        p.truncate(kept);
        p.resize(COMPONENTS, 0.0);
        Ok(p)
    };
    let describe = |name: &str, games: &[[f64; FEATURES]]| -> Result<DefenderStyle, StyleError> {
        let features = mean_style(games);
        let components = project(&features)?;
        let b = blocks.clamp(1, games.len().max(1));
        let mut block_points = Vec::new();
        for k in 0..b {
            let block: Vec<[f64; FEATURES]> = games.iter().skip(k).step_by(b).copied().collect();
            if !block.is_empty() {
                block_points.push(project(&mean_style(&block))?);
            }
        }
        let mut seed_spread: f64 = 0.0;
        for i in 0..block_points.len() {
            for j in i + 1..block_points.len() {
                seed_spread = seed_spread.max(distance(&block_points[i], &block_points[j]));
            }
        }
        Ok(DefenderStyle { name: name.to_owned(), features, components, seed_spread, games: games.len() })
    };
    let described: Vec<DefenderStyle> = candidates.iter().map(|(n, g)| describe(n, g)).collect::<Result<_, _>>()?;
    let others: Vec<DefenderStyle> = others.iter().map(|(n, g)| describe(n, g)).collect::<Result<_, _>>()?;

    let n = described.len();
    let mut best: Option<(f64, f64, [usize; 3])> = None;
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                let d = [
                    distance(&described[a].components, &described[b].components),
                    distance(&described[a].components, &described[c].components),
                    distance(&described[b].components, &described[c].components),
                ];
                let min = d.iter().copied().fold(f64::INFINITY, f64::min);
                let sum: f64 = d.iter().sum();
                if best.is_none_or(|(m, s, _)| min > m || (min == m && sum > s)) {
                    best = Some((min, sum, [a, b, c]));
                }
            }
        }
    }
    let (min_chosen_distance, _, mut chosen) = best.expect("three or more candidates give a triple");
    chosen.sort_by(|&i, &j| described[i].components[0].total_cmp(&described[j].components[0]));
    let mut chosen_distances = Vec::new();
    for x in 0..3 {
        for y in x + 1..3 {
            let (i, j) = (chosen[x], chosen[y]);
            chosen_distances.push((i, j, distance(&described[i].components, &described[j].components)));
        }
    }
    let max_seed_spread = described.iter().map(|d| d.seed_spread).fold(0.0, f64::max);
    let mut loadings = Vec::new();
    for comp in fit.components.iter().take(kept) {
        let mut full = vec![0.0; FEATURES];
        for (v, &k) in varying.iter().enumerate() {
            full[k] = comp[v];
        }
        loadings.push(full);
    }
    Ok(StyleSelection {
        feature_names: FEATURE_NAMES.to_vec(),
        retained_variance: fit.retained_variance(kept),
        explained_variance_ratio: fit.explained_variance_ratio.clone(),
        loadings,
        candidates: described,
        others,
        chosen: chosen.to_vec(),
        chosen_distances,
        min_chosen_distance,
        max_seed_spread,
        distinct_beyond_spread: min_chosen_distance > max_seed_spread,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three clusters of defenders: the selection takes one from each, and they are further
    /// apart than any defender's own spread.
    #[test]
    fn selection_picks_one_of_each_cluster() {
        let games = |centre: [f64; FEATURES], wobble: f64| -> Vec<[f64; FEATURES]> {
            (0..12).map(|g| centre.map(|c| c * (1.0 + wobble * ((g as f64 * 2.1).sin())))).collect()
        };
        let base = [1.0, 2.0, 3.0, 0.5, 4.0, 90.0, 30.0, -8.0];
        let scaled = |f: f64, k: usize| {
            let mut c = base;
            c[k] *= f;
            c[(k + 3) % FEATURES] *= 2.0 - f;
            c
        };
        let candidates = vec![
            ("a1".to_owned(), games(scaled(1.5, 0), 0.01)),
            ("a2".to_owned(), games(scaled(1.52, 0), 0.01)),
            ("b1".to_owned(), games(scaled(1.5, 2), 0.01)),
            ("b2".to_owned(), games(scaled(1.49, 2), 0.01)),
            ("c1".to_owned(), games(scaled(0.6, 5), 0.01)),
            ("c2".to_owned(), games(scaled(0.61, 5), 0.01)),
        ];
        let s = select(&candidates, &[], 4).unwrap();
        let mut clusters: Vec<char> = s.chosen.iter().map(|&i| candidates[i].0.chars().next().unwrap()).collect();
        clusters.sort();
        assert_eq!(clusters, vec!['a', 'b', 'c'], "{:?}", s.chosen);
        assert!(s.distinct_beyond_spread, "min {} spread {}", s.min_chosen_distance, s.max_seed_spread);
        assert!(s.retained_variance > 0.9);
    }
}
