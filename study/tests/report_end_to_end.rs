//! The post-study report end to end: a synthetic study one (16 participants) and study two
//! (10 participants) through the session runner into one store, with missing data of each kind;
//! the report from the store and from its CSV export; its numbers checked against the stats
//! functions on the same data, read back from the store independently; the exclusions listed;
//! the figures in report.html; a headless-Chromium screenshot when Chromium is installed.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::ScriptedGame;
use fencing_study::export::export;
use fencing_study::participant::ParticipantId;
use fencing_study::protocol::Protocol;
use fencing_study::report::{report, ReportInput};
use fencing_study::session::{run_session, Command, ScriptedCommands, SessionOptions};
use fencing_study::stats::{
    linear_regression, mean, one_way_anova, paired_t_test, pearson, random_intercept_regression, repeated_measures_anova, welch_t_test,
    sample_sd, sample_variance,
};
use fencing_study::store::Store;
use serde_json::Value;

const LIBRARY: [&str; 5] = [
    "heuristic",
    "warm-start",
    "characterized-1",
    "characterized-2",
    "characterized-3",
];
/// The participant who leaves after section two.
const LEAVER: &str = "SYN-016";
/// The participant one of whose games the watchdog aborts (then replayed).
const ABORTED: &str = "SYN-003";
/// The participant with a whole-game heart-rate dropout and a tracker gap.
const DROPOUT: &str = "SYN-005";

fn protocol(name: &str) -> Protocol {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("protocols")
        .join(name);
    Protocol::load(&path, &LIBRARY).unwrap()
}

fn build_store(db: &Path) {
    let one = protocol("study-one.toml");
    let two = protocol("study-two.toml");
    let mut store = Store::open(db).unwrap();
    for i in 1..=16 {
        let id = format!("SYN-{i:03}");
        let participant = ParticipantId::parse(&id).unwrap();
        let commands = if id == LEAVER {
            ScriptedCommands::new(vec![(
                "section-3/game-1".into(),
                Command::Abort {
                    reason: "participant left after section two".into(),
                },
            )])
        } else {
            ScriptedCommands::autostart()
        };
        let mut player = ScriptedGame {
            abort_once: if id == ABORTED { vec![7] } else { vec![] },
            ..ScriptedGame::default()
        };
        let options = SessionOptions::synthetic(&one, &participant, None, commands);
        run_session(&one, &participant, &mut store, &mut player, options).unwrap();
    }
    for i in 1..=10 {
        let participant = ParticipantId::parse(&format!("TWO-{i:03}")).unwrap();
        let mut player = ScriptedGame::default();
        let options =
            SessionOptions::synthetic(&two, &participant, None, ScriptedCommands::autostart());
        run_session(&two, &participant, &mut store, &mut player, options).unwrap();
    }
    // A heart-rate dropout over a whole game, and a tracker gap, written into the store as the
    // runner would have recorded them.
    let c = store.connection();
    let game: i64 = c
        .query_row(
            "SELECT g.id FROM games g JOIN sessions s ON s.id = g.session_id WHERE s.participant_id = ?1 AND g.status = 'completed' ORDER BY g.id LIMIT 1 OFFSET 4",
            [DROPOUT],
            |r| r.get(0),
        )
        .unwrap();
    c.execute(
        "UPDATE games SET peak_heart_rate_bpm = NULL, heart_rate_dropouts = 20 WHERE id = ?1",
        [game],
    )
    .unwrap();
    c.execute(
        "UPDATE heart_rate_samples SET rate_bpm = NULL, dropout = 1, sensor_contact = 'not_detected' WHERE game_id = ?1",
        [game],
    )
    .unwrap();
    c.execute(
        "UPDATE frames SET attacker_tip_x = NULL, attacker_tip_y = NULL, attacker_tip_z = NULL WHERE game_id = ?1 + 1 AND tick BETWEEN 500 AND 540",
        [game],
    )
    .unwrap();
}

/// Counted games of a study from the store: (participant, policy, game_number, score).
fn counted(store: &Store, study: &str) -> Vec<(String, String, i64, f64)> {
    let mut stmt = store
        .connection()
        .prepare(
            "SELECT s.participant_id, g.policy, g.game_number, g.score FROM games g JOIN sessions s ON s.id = g.session_id
             JOIN studies st ON st.id = s.study_id
             WHERE st.name = ?1 AND g.status = 'completed' AND g.repeated_reason IS NULL AND g.score IS NOT NULL
             ORDER BY g.session_id, g.order_in_session",
        )
        .unwrap();
    stmt.query_map([study], |r| {
        Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get::<_, i64>(3)? as f64))
    })
    .unwrap()
    .collect::<Result<_, _>>()
    .unwrap()
}

fn close(a: f64, b: &Value, what: &str) {
    let b = b
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: not a number in summary.json: {b}"));
    let tol = 1e-9 * a.abs().max(b.abs()).max(1e-300);
    assert!((a - b).abs() <= tol, "{what}: stats {a} vs summary {b}");
}

fn study<'a>(summary: &'a Value, name: &str) -> &'a Value {
    summary["studies"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["analyses"]["study"] == name)
        .map(|s| &s["analyses"])
        .unwrap_or_else(|| panic!("no study {name}"))
}

fn by_policy<'a>(list: &'a Value, policy: &str) -> &'a Value {
    list.as_array()
        .unwrap()
        .iter()
        .find(|x| x["policy"] == policy)
        .unwrap_or_else(|| panic!("no policy {policy}"))
}

fn screenshot(html: &Path) {
    let Some(chromium) = ["chromium", "chromium-browser"].into_iter().find(|c| {
        std::process::Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    }) else {
        println!("note: chromium is not installed; no screenshot of report.html taken (apt-get install -y chromium)");
        return;
    };
    let profile = tempfile::tempdir().unwrap();
    let png = html.with_file_name("report.png");
    let status = std::process::Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("--screenshot={}", png.display()))
        .arg("--window-size=1280,2000")
        .arg(format!("file://{}", html.display()))
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"), "a PNG screenshot");
    assert!(
        bytes.len() > 20_000,
        "the screenshot shows something ({} bytes)",
        bytes.len()
    );
    println!("screenshot of report.html: {}", png.display());
}

/// Where the report is written: `FENCING_REPORT_TEST_OUT` if set (to keep it), else a temp dir.
fn out_dir(tmp: &Path) -> PathBuf {
    std::env::var_os("FENCING_REPORT_TEST_OUT").map_or_else(|| tmp.join("report"), PathBuf::from)
}

#[test]
fn a_synthetic_study_is_reported_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let db = tmp.path().join("study.sqlite");
    build_store(&db);
    let out = out_dir(tmp.path());
    let result = report(ReportInput::Db(db.clone()), &out).unwrap();
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(&result.summary_json).unwrap()).unwrap();
    let store = Store::open(&db).unwrap();

    // ---- Study one.
    let s1 = study(&summary, "study-one");
    let games = counted(&store, "study-one");
    assert_eq!(s1["participants"], 16);
    assert_eq!(s1["participants_complete"], 15, "the leaver is incomplete");
    assert_eq!(s1["games_counted"].as_u64().unwrap() as usize, games.len());
    assert_eq!(games.len(), 15 * 20 + 10, "the leaver played two sections");

    // One-way ANOVA across positions per policy, and the RM ANOVA of complete participants.
    let policies = [
        "warm-start",
        "characterized-1",
        "characterized-2",
        "characterized-3",
    ];
    let mut means: BTreeMap<&str, BTreeMap<String, f64>> = BTreeMap::new();
    for policy in policies {
        let groups: Vec<Vec<f64>> = (1..=5)
            .map(|pos| {
                games
                    .iter()
                    .filter(|g| g.1 == policy && g.2 == pos)
                    .map(|g| g.3)
                    .collect()
            })
            .collect();
        let a = one_way_anova(&groups).unwrap();
        let sp = by_policy(&s1["scores"], policy);
        close(a.f, &sp["anova_positions"]["value"]["f"], "ANOVA F");
        close(a.p, &sp["anova_positions"]["value"]["p"], "ANOVA p");
        let mut per: BTreeMap<String, Vec<(i64, f64)>> = BTreeMap::new();
        for g in games.iter().filter(|g| g.1 == policy) {
            per.entry(g.0.clone()).or_default().push((g.2, g.3));
        }
        let rows: Vec<Vec<f64>> = per
            .iter()
            .filter(|(who, _)| *who != LEAVER)
            .map(|(_, v)| {
                let mut v = v.clone();
                v.sort_by_key(|x| x.0);
                v.into_iter().map(|x| x.1).collect()
            })
            .collect();
        let rm = repeated_measures_anova(&rows).unwrap();
        close(rm.f, &sp["rm_anova_positions"]["value"]["f"], "RM ANOVA F");
        close(rm.p, &sp["rm_anova_positions"]["value"]["p"], "RM ANOVA p");
        assert_eq!(sp["rm_subjects"], 15);
        // Mean ± SE per position, the best participant's mean.
        let pos1: Vec<f64> = groups[0].clone();
        close(
            mean(&pos1).unwrap(),
            &sp["positions"][0]["mean"],
            "position mean",
        );
        let m: BTreeMap<String, f64> = per
            .iter()
            .map(|(w, v)| {
                (
                    w.clone(),
                    mean(&v.iter().map(|x| x.1).collect::<Vec<_>>()).unwrap(),
                )
            })
            .collect();
        let best = m.values().cloned().fold(f64::NEG_INFINITY, f64::max);
        close(
            best,
            &sp["best_participant_mean"],
            "best participant's mean",
        );
        means.insert(policy, m);
    }
    let groups: Vec<Vec<f64>> = policies
        .iter()
        .map(|p| means[p].values().copied().collect())
        .collect();
    let a = one_way_anova(&groups).unwrap();
    close(
        a.f,
        &s1["anova_policies"]["value"]["f"],
        "ANOVA across policies F",
    );
    close(
        a.p,
        &s1["anova_policies"]["value"]["p"],
        "ANOVA across policies p",
    );
    let rows: Vec<Vec<f64>> = means["warm-start"]
        .keys()
        .filter(|w| *w != LEAVER)
        .map(|w| policies.iter().map(|p| means[p][w]).collect())
        .collect();
    let rm = repeated_measures_anova(&rows).unwrap();
    close(
        rm.f,
        &s1["rm_anova_policies"]["value"]["f"],
        "RM ANOVA across policies F",
    );

    // Policies × game positions on the positions' means: the design of the seed's F, df (3, 12).
    let by_position: Vec<Vec<f64>> = (1..=5)
        .map(|pos| {
            policies
                .iter()
                .map(|p| mean(&games.iter().filter(|g| g.1 == *p && g.2 == pos).map(|g| g.3).collect::<Vec<_>>()).unwrap())
                .collect()
        })
        .collect();
    let rm = repeated_measures_anova(&by_position).unwrap();
    let reported = &s1["rm_anova_policies_by_position"]["value"];
    close(rm.f, &reported["f"], "RM ANOVA policies x positions F");
    close(rm.p, &reported["p"], "RM ANOVA policies x positions p");
    assert_eq!((reported["df_levels"].as_u64(), reported["df_error"].as_u64()), (Some(3), Some(12)));
    assert_eq!(s1["positions_blocked"], 5);

    // Score variance against max and mean.
    let mut per: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for g in &games {
        per.entry(g.0.as_str()).or_default().push(g.3);
    }
    let var: Vec<f64> = per.values().map(|v| sample_variance(v).unwrap()).collect();
    let max: Vec<f64> = per
        .values()
        .map(|v| v.iter().cloned().fold(f64::NEG_INFINITY, f64::max))
        .collect();
    let avg: Vec<f64> = per.values().map(|v| mean(v).unwrap()).collect();
    let r = pearson(&var, &max).unwrap();
    close(
        r.r,
        &s1["variance_vs_max"]["value"]["r"],
        "variance vs max r",
    );
    close(
        r.p,
        &s1["variance_vs_max"]["value"]["p"],
        "variance vs max p",
    );
    close(
        pearson(&var, &avg).unwrap().r,
        &s1["variance_vs_mean"]["value"]["r"],
        "variance vs mean r",
    );

    // TAM, Table 4.1: the leaver never reached the end questionnaire.
    let tam: Vec<f64> = store
        .connection()
        .prepare("SELECT a.value_number FROM questionnaire_answers a JOIN sessions s ON s.id = a.session_id WHERE s.protocol_name = 'study-one' AND a.item = 'tam.pu'")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(tam.len(), 15);
    assert_eq!(s1["tam"][0]["n"], 15);
    for point in 1..=5 {
        let share = tam.iter().filter(|&&v| v == f64::from(point)).count() as f64 / 15.0;
        close(
            share,
            &s1["tam"][0]["shares"][point as usize - 1],
            "TAM share",
        );
    }

    // Demographics (asked at [start], so the leaver answered them too), recomputed from the store.
    let per_session = |item: &str| -> Vec<(i64, f64)> {
        store
            .connection()
            .prepare("SELECT a.session_id, a.value_number FROM questionnaire_answers a JOIN sessions s ON s.id = a.session_id WHERE s.protocol_name = 'study-one' AND a.item = ?1 ORDER BY a.session_id")
            .unwrap()
            .query_map([item], |r| Ok((r.get(0)?, r.get(1)?)))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap()
    };
    let d = &s1["demographics"];
    assert_eq!((d["participants"].as_u64(), d["respondents"].as_u64()), (Some(16), Some(16)), "{d}");
    let ages: Vec<f64> = per_session("demo.age").into_iter().map(|r| r.1).collect();
    assert_eq!(ages.len(), 16);
    let age = fencing_study::stats::describe(&ages).unwrap();
    close(age.mean, &d["age"]["value"]["mean"], "mean age");
    close(age.sd.unwrap(), &d["age"]["value"]["sd"], "age sd");
    assert!((18.0..=60.0).contains(&age.min) && (18.0..=60.0).contains(&age.max), "{age:?}");
    let hours = per_session("demo.exercise_hours");
    let below = hours.iter().filter(|h| h.1 < 3.0).count();
    assert_eq!(d["exercise_below_split"].as_u64(), Some(below as u64));
    assert_eq!(d["exercise_at_or_above_split"].as_u64(), Some((16 - below) as u64));
    let sex_total: u64 = d["sex"].as_array().unwrap().iter().map(|x| x[1].as_u64().unwrap()).sum();
    assert_eq!(sex_total, 16, "every respondent has one answer to the sex item");
    // The IE split: participants with both answers (the leaver has no end TAM).
    let ie = per_session("tam.ie");
    let (mut table, mut n) = ([[0u32; 2]; 2], [0u64; 2]);
    for (session, h) in &hours {
        if let Some((_, v)) = ie.iter().find(|(s, _)| s == session) {
            let g = usize::from(*h >= 3.0);
            n[g] += 1;
            table[g][usize::from(*v < 4.0)] += 1;
        }
    }
    let split = &d["ie_by_exercise"];
    for g in 0..2 {
        assert_eq!(split["groups"][g]["n"].as_u64(), Some(n[g]), "{split}");
        assert_eq!(split["groups"][g]["agree"].as_u64(), Some(u64::from(table[g][0])), "{split}");
    }
    assert_eq!(split["groups"][2]["n"].as_u64(), Some(15));
    close(fencing_study::stats::fisher_exact(table).p, &split["fisher"]["p"], "IE split Fisher p");
    assert_eq!(study(&summary, "study-two")["demographics"]["respondents"].as_u64(), Some(10));
    assert!(study(&summary, "study-two")["demographics"]["ie_by_exercise"].is_null());

    // Heart rate: share of counted games above the walking baseline, the dropout game left out.
    let (above, compared): (i64, i64) = store
        .connection()
        .query_row(
            "SELECT SUM(g.peak_heart_rate_bpm > s.walking_baseline_bpm), COUNT(*) FROM games g JOIN sessions s ON s.id = g.session_id
             WHERE s.protocol_name = 'study-one' AND g.status = 'completed' AND g.repeated_reason IS NULL AND g.peak_heart_rate_bpm IS NOT NULL",
            [],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .unwrap();
    assert_eq!(compared as usize, games.len() - 1);
    let hr = &s1["heart_rate"];
    assert_eq!(hr["games_compared_with_walking"], compared);
    close(
        above as f64 / compared as f64,
        &hr["share_above_walking"],
        "share above walking",
    );
    let sections: u64 = hr["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["sections"].as_u64().unwrap())
        .sum();
    assert_eq!(
        sections,
        15 * 4 + 2,
        "every section with a peak is in one group"
    );

    // The per-policy summary: n, mean, sd, median, min, max of every counted game's score.
    for ps in s1["scores"].as_array().unwrap() {
        let policy = ps["policy"].as_str().unwrap();
        let values: Vec<f64> = counted(&store, "study-one").iter().filter(|g| g.1 == policy).map(|g| g.3).collect();
        let d = &ps["summary"]["value"];
        assert_eq!(d["n"], values.len());
        close(mean(&values).unwrap(), &d["mean"], "policy mean");
        close(sample_sd(&values).unwrap(), &d["sd"], "policy sd");
        close(values.iter().cloned().fold(f64::INFINITY, f64::min), &d["min"], "policy min");
    }

    // Style: eight features, top/bottom five, three components.
    let style = &s1["style"];
    assert_eq!(style["feature_names"].as_array().unwrap().len(), 8);
    assert_eq!(style["top_five"].as_array().unwrap().len(), 5);
    assert_eq!(style["bottom_five"].as_array().unwrap().len(), 5);
    let robot = &style["robot"]["value"];
    assert_eq!(
        robot["policies"].as_array().unwrap().len(),
        4,
        "{}",
        style["robot"]
    );
    let kept = robot["retained_variance_3"].as_f64().unwrap();
    assert!(kept > 0.0 && kept <= 1.0 + 1e-12);

    // Rankings: 15 participants with complete comparisons; correlation defined.
    let rk = &s1["rankings"]["value"];
    assert_eq!(rk["participants"], 15);
    assert_eq!(rk["per_policy"].as_array().unwrap().len(), 4);
    assert_eq!(
        rk["paired_sections"].as_array().unwrap().len(),
        12,
        "6 pairs x 2 aspects"
    );
    let n_ranks = 15 * 4;
    assert_eq!(rk["difficulty_vs_enjoyment"]["value"]["n"], n_ranks);
    // The omnibus tests: each aspect across policies and sections (and their subsets), on the
    // 15 participants, Friedman's df and the RM-ANOVA's dfs those of the levels compared.
    let omnibus = rk["omnibus"].as_array().unwrap();
    assert!(omnibus.len() >= 4, "{omnibus:?}");
    for o in omnibus {
        let levels = o["levels"].as_array().unwrap().len() as i64;
        assert_eq!(o["n"], 15, "{o}");
        let f = &o["friedman"]["value"];
        assert_eq!(f["df"], levels - 1, "{o}");
        let p = f["p"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&p), "{o}");
        let rm = &o["rm_anova_on_ranks"]["value"];
        assert_eq!(rm["df_levels"], levels - 1);
        assert_eq!(rm["df_error"], (levels - 1) * 14);
    }
    for aspect in ["enjoyment", "difficulty"] {
        assert!(omnibus.iter().any(|o| o["aspect"] == aspect && o["across"] == "policies"));
        assert!(omnibus.iter().any(|o| o["aspect"] == aspect && o["across"] == "sections"));
    }

    // ---- Study two.
    let s2 = study(&summary, "study-two");
    let games2 = counted(&store, "study-two");
    assert_eq!(s2["participants"], 10);
    for policy in ["heuristic", "characterized-1"] {
        let pts: Vec<&(String, String, i64, f64)> =
            games2.iter().filter(|g| g.1 == policy).collect();
        assert_eq!(pts.len(), 100);
        let x: Vec<f64> = pts.iter().map(|g| g.2 as f64).collect();
        let y: Vec<f64> = pts.iter().map(|g| g.3).collect();
        let lr = linear_regression(&x, &y).unwrap();
        let sp = by_policy(&s2["scores"], policy);
        close(lr.slope, &sp["regression"]["value"]["slope"], "slope");
        close(lr.r, &sp["regression"]["value"]["r"], "r");
        close(lr.p, &sp["regression"]["value"]["p"], "regression p");
        close(
            mean(&y).unwrap(),
            &sp["summary"]["value"]["mean"],
            "study two mean",
        );
        close(
            y.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            &sp["summary"]["value"]["max"],
            "max",
        );
        close(
            y.iter().cloned().fold(f64::INFINITY, f64::min),
            &sp["summary"]["value"]["min"],
            "min",
        );
    }
    // TAM paired t-test on each item, policy a against policy b.
    let (pa, pb) = (
        s2["policy_a"].as_str().unwrap(),
        s2["policy_b"].as_str().unwrap(),
    );
    let mut stmt = store
        .connection()
        .prepare(
            "SELECT s.participant_id, sec.policy, a.value_number FROM questionnaire_answers a JOIN sessions s ON s.id = a.session_id
             JOIN sections sec ON sec.session_id = a.session_id AND sec.number = a.section_number
             WHERE s.protocol_name = 'study-two' AND a.item = ?1",
        )
        .unwrap();
    for (i, item) in [
        "tam.pu", "tam.peou", "tam.att", "tam.itu", "tam.penj", "tam.de", "tam.ie",
    ]
    .iter()
    .enumerate()
    {
        let rows: Vec<(String, String, f64)> = stmt
            .query_map([item], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        let mut by: BTreeMap<&str, BTreeMap<&str, f64>> = BTreeMap::new();
        for (w, p, v) in &rows {
            by.entry(w).or_default().insert(p, *v);
        }
        let a: Vec<f64> = by.values().map(|m| m[pa]).collect();
        let b: Vec<f64> = by.values().map(|m| m[pb]).collect();
        let entry = &s2["tam"][i];
        assert_eq!(entry["item"], *item);
        assert_eq!(entry["pairs"], 10);
        // Signed by role: a is the heuristic (the baseline) whatever the order in the data;
        // each policy's mean and sd are reported beside its median.
        assert_eq!(pa, "heuristic");
        close(mean(&a).unwrap(), &entry["mean_a"], "TAM mean a");
        close(mean(&b).unwrap(), &entry["mean_b"], "TAM mean b");
        close(sample_sd(&b).unwrap(), &entry["sd_b"], "TAM sd b");
        match paired_t_test(&a, &b) {
            Ok(t) if t.t.is_finite() => {
                close(t.t, &entry["test"]["value"]["t"], "TAM t");
                close(t.p, &entry["test"]["value"]["p"], "TAM p");
            }
            // NaN (0/0) is null; an infinite t (no spread of the differences) is "inf"/"-inf".
            Ok(t) if t.t.is_nan() => assert!(entry["test"]["value"]["t"].is_null(), "undefined t is null"),
            Ok(t) => assert_eq!(entry["test"]["value"]["t"], if t.t > 0.0 { "inf" } else { "-inf" }, "an infinite t is a string"),
            Err(e) => assert!(entry["test"]["undefined"].is_string(), "{e}"),
        }
    }
    let answered: u64 = s2["short_questions"][2]["choices"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(answered, 10, "every participant answered short question 4");

    // ---- Open answers: every free-text answer of study two's sessions, from the store, each
    // reason beside the choice it explains.
    let mut stmt = store
        .connection()
        .prepare(
            "SELECT s.participant_id, a.questionnaire, a.item, a.value_text,
                    (SELECT c.value_text FROM questionnaire_answers c WHERE c.session_id = a.session_id AND c.questionnaire = a.questionnaire AND c.item = replace(a.item, '.why', '.choice'))
             FROM questionnaire_answers a JOIN sessions s ON s.id = a.session_id JOIN studies st ON st.id = s.study_id
             WHERE st.name = 'study-two' AND (a.item = 'sq1.change' OR a.item LIKE 'sq%.why') AND trim(a.value_text) <> ''
             ORDER BY s.participant_id, a.id",
        )
        .unwrap();
    let stored: Vec<(String, String, String, String, Option<String>)> = stmt
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?)))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    let listed: Vec<(String, String, String, String, Option<String>)> = s2["open_answers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            let text = |k: &str| a[k].as_str().unwrap().to_owned();
            (text("participant"), text("questionnaire"), text("item"), text("text"), a["choice"].as_str().map(str::to_owned))
        })
        .collect();
    assert!(stored.len() >= 10, "each participant wrote at least short question 1: {}", stored.len());
    assert_eq!(listed, stored, "the open answers are the store's free-text answers");
    assert!(listed.iter().filter(|a| a.2.ends_with(".why")).all(|a| a.4.is_some()), "every reason has its choice");

    // ---- The crossover: the policies compared directly, and the order checked, recomputed
    // from the store's counted games (each participant's mean per policy; the order is the
    // policy of their first counted game).
    let (pa, pb) = (s2["policy_a"].as_str().unwrap(), s2["policy_b"].as_str().unwrap());
    let mut per: BTreeMap<String, (BTreeMap<String, Vec<f64>>, String)> = BTreeMap::new();
    for (who, policy, _, score) in counted(&store, "study-two") {
        let e = per.entry(who).or_insert_with(|| (BTreeMap::new(), policy.clone()));
        e.0.entry(policy).or_default().push(score);
    }
    let (mut xa, mut xb, mut d_a_first, mut d_b_first, mut m_a_first, mut m_b_first) = (vec![], vec![], vec![], vec![], vec![], vec![]);
    for (scores, first) in per.values() {
        let (a, b) = (mean(&scores[pa]).unwrap(), mean(&scores[pb]).unwrap());
        xa.push(a);
        xb.push(b);
        if first == pa {
            d_a_first.push(a - b);
            m_a_first.push((a + b) / 2.0);
        } else {
            d_b_first.push(a - b);
            m_b_first.push((a + b) / 2.0);
        }
    }
    // The learning slope with the participants as a random effect, per policy.
    for policy in [pa, pb] {
        let games: Vec<(String, String, i64, f64)> = counted(&store, "study-two").into_iter().filter(|g| g.1 == policy).collect();
        let x: Vec<f64> = games.iter().map(|g| g.2 as f64).collect();
        let y: Vec<f64> = games.iter().map(|g| g.3).collect();
        let who: Vec<&str> = games.iter().map(|g| g.0.as_str()).collect();
        let m = random_intercept_regression(&x, &y, &who).unwrap();
        let entry = by_policy(&s2["scores"], policy);
        close(m.slope, &entry["mixed_regression"]["value"]["slope"], "mixed slope");
        close(m.slope_p, &entry["mixed_regression"]["value"]["slope_p"], "mixed slope p");
        close(m.group_variance, &entry["mixed_regression"]["value"]["group_variance"], "participants' variance");
        assert_eq!(entry["mixed_regression"]["value"]["groups"], 10);
    }
    let c = &s2["crossover"];
    assert_eq!(c["participants"], 10);
    assert_eq!((c["a_first"].as_u64().unwrap(), c["b_first"].as_u64().unwrap()), (d_a_first.len() as u64, d_b_first.len() as u64));
    assert!(!d_a_first.is_empty() && !d_b_first.is_empty(), "both orders were played (counterbalanced)");
    let t = paired_t_test(&xa, &xb).unwrap();
    close(t.t, &c["policy_difference"]["value"]["t"], "crossover paired t");
    close(t.p, &c["policy_difference"]["value"]["p"], "crossover paired p");
    close(t.mean_difference, &c["policy_difference"]["value"]["mean_difference"], "crossover mean difference");
    for (key, x, y) in [("period_effect", &d_a_first, &d_b_first), ("carryover", &m_a_first, &m_b_first)] {
        let w = welch_t_test(x, y).unwrap();
        close(w.t, &c[key]["value"]["t"], key);
        close(w.p, &c[key]["value"]["p"], key);
        close(w.df, &c[key]["value"]["df"], key);
    }

    // ---- Exclusions, listed with their reasons.
    let ex = summary["exclusions"].as_array().unwrap();
    let has = |who: &str, needle: &str| {
        ex.iter()
            .any(|x| x["participant"] == who && x["reason"].as_str().unwrap().contains(needle))
    };
    assert!(
        has(ABORTED, "game aborted: watchdog"),
        "the aborted game is listed"
    );
    assert!(has(LEAVER, "slots"), "the leaver is listed");
    assert!(
        has(LEAVER, "participant left after section two"),
        "with the session's abort reason"
    );
    assert!(
        has(DROPOUT, "heart-rate dropout: no valid sample"),
        "the HR dropout is listed"
    );
    assert!(has(DROPOUT, "tracker dropout"), "the tracker gap is listed");

    // ---- The page and the tables.
    let html = std::fs::read_to_string(&result.html).unwrap();
    for id in [
        "fig-4-5a",
        "fig-4-5b",
        "fig-4-5c",
        "fig-4-6",
        "fig-style",
        "fig-study-two-regression",
    ] {
        assert!(html.contains(&format!("id=\"{id}\"")), "figure {id}");
    }
    assert!(html.matches("<svg").count() >= 6);
    assert!(!html.contains("figure not drawn"), "every figure drew");
    assert!(!html.contains("src=\"http"), "self-contained");
    assert!(html.contains("game aborted: watchdog"));
    // Long tables are collapsed with their CSV linked; short ones are shown.
    assert!(html.contains("<details class=\"long\"><summary>Open-ended answers"), "the open answers are collapsed");
    assert!(html.contains("<a href=\"tables/study-two_open_answers.csv\">"), "and link their CSV");
    assert!(!html.contains("<details class=\"long\"><summary>Game scores per policy"), "a four-row table is not collapsed");
    assert!(result.tables.iter().all(|p| p.exists()));
    // Findings first: the seed's headline numbers beside this study's, then the figures, then
    // the tables, the missing-data rules last.
    let at = |needle: &str| html.find(needle).unwrap_or_else(|| panic!("{needle} not on the page"));
    assert!(at("id=\"findings\"") < at("<h2>Figures</h2>") && at("<h2>Figures</h2>") < at("study one (section 4.4.1)") && at("study one (section 4.4.1)") < at("<h2>Missing data</h2>"));
    assert!(!html[..at("<h2>Figures</h2>")].contains("<details"), "the findings are not collapsed");
    let findings = summary["findings"].as_array().unwrap();
    let finding = |what: &str| findings.iter().find(|f| f["finding"].as_str().unwrap().starts_with(what)).unwrap_or_else(|| panic!("{what}: {findings:?}"));
    let rm = &s1["rm_anova_policies_by_position"]["value"];
    let across = finding("scores across the policies");
    assert_eq!(across["seed"], "F = 1.51, p = 0.26 (fits df 3, 12)");
    assert!(across["this_study"].as_str().unwrap().starts_with(&format!("F({}, {}) = ", rm["df_levels"], rm["df_error"])), "{across}");
    assert_eq!(finding("score against heuristic")["seed"], "mean 383.5, max 929, min −291");
    assert_eq!(finding("IE agree among those exercising less")["seed"], "71 %");
    assert!(finding("participants")["this_study"].as_str().unwrap().starts_with("16 ("));
    assert!(result.tables.iter().any(|p| p.ends_with("findings.csv")));
    // Every figure is also a standalone SVG file, linked from its caption.
    assert_eq!(result.figures.len(), 6, "{:?}", result.figures);
    for f in &result.figures {
        let svg = std::fs::read_to_string(f).unwrap();
        assert!(svg.starts_with("<?xml") && svg.contains("<svg") && svg.trim_end().ends_with("</svg>"), "{}", f.display());
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        assert!(html.contains(&format!("<a href=\"figures/{name}\">")), "{name} is linked");
    }
    assert!(result.figures.iter().any(|p| p.ends_with("study-two_fig-study-two-regression.svg")));
    assert!(result
        .tables
        .iter()
        .any(|p| p.ends_with("study-two_tam_paired.csv")));

    // ---- The same report from the CSV export.
    let csv_dir = tmp.path().join("export");
    export(&db, &csv_dir).unwrap();
    let from_csv = report(ReportInput::Csv(csv_dir), &tmp.path().join("report-csv")).unwrap();
    let csv_summary: Value =
        serde_json::from_str(&std::fs::read_to_string(&from_csv.summary_json).unwrap()).unwrap();
    assert_eq!(
        csv_summary["studies"], summary["studies"],
        "store and CSV give the same analyses"
    );
    assert_eq!(
        csv_summary["exclusions"].as_array().unwrap().len(),
        ex.len(),
        "and the same exclusions"
    );

    screenshot(&result.html);
}

/// The timing figure `fencing bench` reports (no wall time asserted). Ignored by default: it
/// builds a 16-participant store and runs the report five times; run it with `--ignored`.
#[test]
#[ignore]
fn report_bench_gives_a_median() {
    let v = fencing_study::report::report_bench();
    println!("{}", serde_json::to_string_pretty(&v).unwrap());
    assert!(v.get("error").is_none(), "{v}");
    assert!(v["median_s"].as_f64().unwrap() > 0.0);
    assert_eq!(v["games_counted"], 16 * 20);
}
