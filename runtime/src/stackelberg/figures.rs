//! The experiment's figures and table from its run folders (issue 18): the counterparts of the
//! seed's Fig. 5.3 (the protector's average game score during co-evolution, per configuration)
//! and of the chapter's Fig. 4.1 a/b (each attacker's score against the heuristic protector, and
//! its aggressiveness: strikes on the target per game), as SVG, and one row per configuration.
//!
//! A run folder is one `fencing stackelberg train` run (its `config.json` names the configuration
//! and seed, `games.jsonl` holds its games); its attacker's evaluation is the
//! `evaluation-heuristic.json` that `fencing stackelberg evaluate` keeps there. A run without an
//! evaluation is drawn in Fig. 5.3 only.
//!
//! The classes of 5.6.4, in numbers of ours (the seed gives none): an attacker is
//! **conservative** when it strikes less than once a game on average against the heuristic and
//! its mean score is within ±[`NEUTRAL_POINTS`] of zero ("fewer attacking actions … game scores
//! close to neutral"), **aggressive** when it strikes at least [`AGGRESSIVE_STRIKES`] times a game.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fencing_study::report::figures::{colour, range, svg, FONT};
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::{read_config, read_evaluation, read_games, Evaluation, GameRecord, CONFIGURATIONS};

/// A mean score within this many points of zero is "close to neutral" (ours).
pub const NEUTRAL_POINTS: f64 = 50.0;
/// Strikes per game from which an attacker counts as aggressive (ours).
pub const AGGRESSIVE_STRIKES: f64 = 3.0;
/// Games in the running mean of Fig. 5.3 (ours).
pub const WINDOW: usize = 10;

/// One run folder, read.
#[derive(Debug, Clone)]
pub struct Run {
    /// The folder.
    pub dir: PathBuf,
    /// Its configuration's name.
    pub configuration: String,
    /// Its seed.
    pub seed: u64,
    /// Its games.
    pub games: Vec<GameRecord>,
    /// Its attacker against the heuristic protector, if evaluated.
    pub evaluation: Option<Evaluation>,
}

/// Read a run folder.
pub fn read_run(dir: &Path) -> Result<Run, String> {
    let config = read_config(dir)?;
    Ok(Run { dir: dir.to_path_buf(), configuration: config.configuration, seed: config.seed, games: read_games(dir)?, evaluation: read_evaluation(dir, "heuristic")? })
}

/// One configuration's row of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConfigurationRow {
    /// The configuration.
    pub configuration: String,
    /// Runs (seeds) of it.
    pub runs: usize,
    /// Games of co-evolution per run (the shortest run's).
    pub games: usize,
    /// The protector's mean score over the last [`WINDOW`] games of co-evolution, averaged over
    /// the runs.
    pub protector_final_mean: f64,
    /// Runs whose attacker was evaluated against the heuristic.
    pub evaluated: usize,
    /// Games per evaluation (the fewest).
    pub evaluation_games: usize,
    /// Each evaluated attacker's mean score against the heuristic, by seed.
    pub attacker_scores: Vec<(u64, f64)>,
    /// Each evaluated attacker's strikes per game, by seed.
    pub attacker_strikes: Vec<(u64, f64)>,
    /// Conservative attackers (see the module's documentation).
    pub conservative: usize,
    /// Aggressive attackers.
    pub aggressive: usize,
}

fn mean(v: impl IntoIterator<Item = f64>) -> f64 {
    let (s, n) = v.into_iter().fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// The runs by configuration: the seven of 5.6 in the seed's order first, then any other.
fn by_configuration(runs: &[Run]) -> Vec<(String, Vec<&Run>)> {
    let mut map: BTreeMap<(usize, String), Vec<&Run>> = BTreeMap::new();
    for r in runs {
        let order = CONFIGURATIONS.iter().position(|c| *c == r.configuration).unwrap_or(CONFIGURATIONS.len());
        map.entry((order, r.configuration.clone())).or_default().push(r);
    }
    map.into_iter().map(|((_, c), mut v)| {
        v.sort_by_key(|r| r.seed);
        (c, v)
    }).collect()
}

/// The table, one row per configuration.
pub fn table(runs: &[Run]) -> Vec<ConfigurationRow> {
    by_configuration(runs)
        .into_iter()
        .map(|(configuration, runs)| {
            let evaluated: Vec<(&Run, &Evaluation)> = runs.iter().filter_map(|r| r.evaluation.as_ref().map(|e| (*r, e))).collect();
            let conservative = evaluated.iter().filter(|(_, e)| e.mean_strikes < 1.0 && e.mean_score.abs() <= NEUTRAL_POINTS).count();
            let aggressive = evaluated.iter().filter(|(_, e)| e.mean_strikes >= AGGRESSIVE_STRIKES).count();
            let protector_final_mean = mean(runs.iter().map(|r| {
                let tail = &r.games[r.games.len().saturating_sub(WINDOW)..];
                mean(tail.iter().map(|g| -(g.attacker_score as f64)))
            }));
            ConfigurationRow {
                configuration,
                runs: runs.len(),
                games: runs.iter().map(|r| r.games.len()).min().unwrap_or(0),
                protector_final_mean,
                evaluated: evaluated.len(),
                evaluation_games: evaluated.iter().map(|(_, e)| e.scores.len()).min().unwrap_or(0),
                attacker_scores: evaluated.iter().map(|(r, e)| (r.seed, e.mean_score)).collect(),
                attacker_strikes: evaluated.iter().map(|(r, e)| (r.seed, e.mean_strikes)).collect(),
                conservative,
                aggressive,
            }
        })
        .collect()
}

/// The table as Markdown (the README's).
pub fn table_markdown(rows: &[ConfigurationRow]) -> String {
    let mut t = String::from("| configuration | runs | games each | protector, last 10 games | attackers evaluated (games) | attacker vs heuristic, mean (best) | strikes per game, mean (most) | conservative | aggressive |\n|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let best = r.attacker_scores.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
        let most = r.attacker_strikes.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
        let (score, strikes) = if r.evaluated == 0 {
            ("-".to_string(), "-".to_string())
        } else {
            (format!("{:.1} ({best:.1})", mean(r.attacker_scores.iter().map(|s| s.1))), format!("{:.2} ({most:.2})", mean(r.attacker_strikes.iter().map(|s| s.1))))
        };
        t += &format!("| {} | {} | {} | {:.1} | {} ({}) | {score} | {strikes} | {} | {} |\n", r.configuration, r.runs, r.games, r.protector_final_mean, r.evaluated, r.evaluation_games, r.conservative, r.aggressive);
    }
    t
}

/// The running mean over the last `window` values (fewer at the start).
fn running_mean(v: &[f64], window: usize) -> Vec<f64> {
    (0..v.len()).map(|i| mean(v[i + 1 - (i + 1).min(window)..=i].iter().copied())).collect()
}

/// The protector's score during co-evolution per configuration, averaged over the configuration's
/// runs game by game (as far as its shortest run goes), as a running mean of [`WINDOW`] games.
pub fn protector_curves(runs: &[Run]) -> Vec<(String, Vec<f64>)> {
    by_configuration(runs)
        .into_iter()
        .map(|(c, runs)| {
            let n = runs.iter().map(|r| r.games.len()).min().unwrap_or(0);
            let per_game: Vec<f64> = (0..n).map(|g| mean(runs.iter().map(|r| -(r.games[g].attacker_score as f64)))).collect();
            (c, running_mean(&per_game, WINDOW))
        })
        .collect()
}

/// Fig. 5.3's counterpart.
pub fn protector_figure(runs: &[Run]) -> String {
    let curves = protector_curves(runs);
    svg((900, 420), |root| {
        let n = curves.iter().map(|c| c.1.len()).max().unwrap_or(1).max(2);
        let (y0, y1) = range(curves.iter().flat_map(|c| c.1.iter().copied()));
        let mut chart = ChartBuilder::on(root)
            .caption(format!("Protector's average game score during co-evolution ({WINDOW}-game running mean; cf. the seed's Fig. 5.3)"), (FONT, 15))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..(n as f64), y0..y1)
            .map_err(|e| e.to_string())?;
        chart.configure_mesh().x_desc("game of co-evolution").y_desc("protector's score per game").label_style((FONT, 11)).draw().map_err(|e| e.to_string())?;
        for (i, (label, ys)) in curves.iter().enumerate() {
            let c = colour(i);
            chart
                .draw_series(LineSeries::new(ys.iter().enumerate().map(|(g, &y)| (g as f64 + 1.0, y)), c.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
        }
        chart.configure_series_labels().label_font((FONT, 11)).background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| e.to_string())?;
        Ok(())
    })
}

/// Fig. 4.1 a (`strikes` false: mean score against the heuristic) or b (`strikes` true: strikes
/// per game): one column per configuration, one point per attacker (labelled with its seed), the
/// configuration's mean as a bar.
pub fn attacker_figure(rows: &[ConfigurationRow], strikes: bool) -> String {
    svg((900, 420), |root| {
        let values = |r: &ConfigurationRow| if strikes { r.attacker_strikes.clone() } else { r.attacker_scores.clone() };
        // From zero up at least (the bars stand on it), and down to it for scores.
        let (y0, y1) = range(rows.iter().flat_map(|r| values(r).into_iter().map(|v| v.1)));
        let (y0, y1) = (y0.min(0.0), if strikes { y1 } else { y1.max(0.0) });
        let n = rows.len().max(1);
        let (title, y_desc) = if strikes {
            ("Attackers' aggressiveness against the heuristic protector (cf. the chapter's Fig. 4.1 b)", "strikes on the target per game")
        } else {
            ("Attackers' score against the heuristic protector (cf. the chapter's Fig. 4.1 a)", "attacker's mean score per game")
        };
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 15))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), y0..y1)
            .map_err(|e| e.to_string())?;
        let names: Vec<String> = rows.iter().map(|r| r.configuration.clone()).collect();
        chart
            .configure_mesh()
            .x_labels(n)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .disable_x_mesh()
            .x_desc("configuration")
            .y_desc(y_desc)
            .label_style((FONT, 11))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, r) in rows.iter().enumerate() {
            let v = values(r);
            if v.is_empty() {
                continue;
            }
            let x = i as f64;
            let m = mean(v.iter().map(|p| p.1));
            let c = colour(i);
            chart.draw_series(std::iter::once(Rectangle::new([(x - 0.3, 0.0f64.max(y0)), (x + 0.3, m)], c.mix(0.25).filled()))).map_err(|e| e.to_string())?;
            let k = v.len() as f64;
            chart
                .draw_series(v.iter().enumerate().map(|(j, &(seed, y))| {
                    let dx = if k > 1.0 { -0.2 + 0.4 * j as f64 / (k - 1.0) } else { 0.0 };
                    EmptyElement::at((x + dx, y)) + Circle::new((0, 0), 4, c.filled()) + Text::new(format!("{seed}"), (5, -5), (FONT, 9))
                }))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    })
}

/// What [`write`] wrote.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Written {
    /// The table.
    pub rows: Vec<ConfigurationRow>,
    /// The files written.
    pub files: Vec<PathBuf>,
}

/// Read `dirs`, and write the three figures and the table (`table.json`, `table.md`) into `out`.
pub fn write(dirs: &[PathBuf], out: &Path) -> Result<Written, String> {
    if dirs.is_empty() {
        return Err("no run folders given".to_string());
    }
    let runs = dirs.iter().map(|d| read_run(d)).collect::<Result<Vec<_>, _>>()?;
    let rows = table(&runs);
    std::fs::create_dir_all(out).map_err(|e| crate::train::io_error(out, e))?;
    let files = [
        ("fig-5-3-protector-score.svg", protector_figure(&runs)),
        ("fig-4-1a-attacker-score.svg", attacker_figure(&rows, false)),
        ("fig-4-1b-attacker-strikes.svg", attacker_figure(&rows, true)),
        ("table.md", table_markdown(&rows)),
        ("table.json", serde_json::to_string_pretty(&rows).map_err(|e| e.to_string())? + "\n"),
    ];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = out.join(name);
        crate::train::write_atomic(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(Written { rows, files: written })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(game: u32, attacker_score: i64) -> GameRecord {
        GameRecord { game, seed: 0, attacker_score, strikes: 0, updates: 0, critic_loss: None, mean_q: None, correction_norm: None, cg_residual: None, protector_step_norm: None, attacker_step_norm: None, wall_s: 0.0 }
    }

    fn run(configuration: &str, seed: u64, scores: &[i64], eval: Option<(f64, f64)>) -> Run {
        Run {
            dir: PathBuf::new(),
            configuration: configuration.to_string(),
            seed,
            games: scores.iter().enumerate().map(|(g, &s)| record(g as u32, s)).collect(),
            evaluation: eval.map(|(score, strikes)| Evaluation { defender: "heuristic".into(), scores: vec![score as i64; 4], strikes: vec![strikes as u32; 4], mean_score: score, mean_strikes: strikes }),
        }
    }

    #[test]
    fn the_table_orders_by_the_seeds_configurations_and_classes_the_attackers() {
        let runs = vec![
            run("la1-50", 2, &[10, 20], Some((0.0, 0.0))),
            run("normal", 1, &[100, -100, 40], Some((-30.0, 0.5))),
            run("normal", 2, &[0, 0, 0, 0], Some((400.0, 6.0))),
            run("la1-50", 1, &[0, 0], None),
        ];
        let rows = table(&runs);
        assert_eq!(rows.iter().map(|r| r.configuration.as_str()).collect::<Vec<_>>(), ["normal", "la1-50"]);
        let normal = &rows[0];
        assert_eq!((normal.runs, normal.games, normal.evaluated, normal.evaluation_games), (2, 3, 2, 4));
        assert_eq!((normal.conservative, normal.aggressive), (1, 1));
        // The protector's score is minus the attacker's: (-(100-100+40)/3 + 0) / 2.
        assert!((normal.protector_final_mean - (-40.0 / 3.0) / 2.0).abs() < 1e-9);
        assert_eq!(rows[1].attacker_scores, vec![(2, 0.0)]);
        assert_eq!((rows[1].conservative, rows[1].aggressive), (1, 0));
    }

    #[test]
    fn the_curves_average_the_runs_game_by_game_as_a_running_mean() {
        let runs = vec![run("normal", 1, &[10, 30, 50], None), run("normal", 2, &[30, 50], None)];
        let curves = protector_curves(&runs);
        assert_eq!(curves.len(), 1);
        // Per game (as far as the shorter run): -20, -40; running means -20, -30.
        assert_eq!(curves[0].1, vec![-20.0, -30.0]);
        assert_eq!(running_mean(&[1.0, 2.0, 3.0, 4.0], 2), vec![1.0, 1.5, 2.5, 3.5]);
    }

    #[test]
    fn the_figures_are_svg_with_every_configuration() {
        let runs = vec![run("normal", 1, &[10, 30], Some((5.0, 1.0))), run("la0-50", 1, &[-10, 0], Some((-5.0, 0.0)))];
        let rows = table(&runs);
        for s in [protector_figure(&runs), attacker_figure(&rows, false), attacker_figure(&rows, true)] {
            assert!(s.starts_with("<svg"), "{}", &s[..s.len().min(80)]);
        }
        assert!(protector_figure(&runs).contains("la0-50"));
        assert!(table_markdown(&rows).contains("| la0-50 | 1 | 2 |"));
    }
}
