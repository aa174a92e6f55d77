//! The shipped protocols load; malformed ones and unknown policies are refused with file, line
//! and reason; counterbalancing is recorded and balanced.

use std::path::{Path, PathBuf};

use fencing_study::protocol::{Protocol, Step};
use fencing_study::questionnaire::QuestionnaireKind;

const FULL_LIBRARY: [&str; 5] = [
    "heuristic",
    "warm-start",
    "characterized-1",
    "characterized-2",
    "characterized-3",
];

fn protocol_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("protocols")
        .join(name)
}

#[test]
fn study_one_is_four_sections_of_five_with_warm_start_first() {
    let p = Protocol::load(&protocol_path("study-one.toml"), &FULL_LIBRARY).unwrap();
    assert_eq!(
        (p.baseline_sit_s, p.baseline_walk_s, p.familiarisation_s),
        (180.0, 60.0, 300.0)
    );
    assert_eq!(p.practice_games, 2);
    assert!(p.practice_speed_scale < 1.0);
    assert_eq!(p.sections.len(), 4);
    assert!(p.sections.iter().all(|s| s.games == 5 && s.break_s == 30.0));
    assert_eq!(
        p.end_questionnaires,
        vec![QuestionnaireKind::Tam, QuestionnaireKind::ShortQuestion1]
    );
    // The demographics come first, before the baselines (`[start]`).
    assert_eq!(p.start_questionnaires, vec![QuestionnaireKind::Demographics]);
    let keys: Vec<String> = p.plan(0, 1).steps.iter().take(2).map(|s| s.key()).collect();
    assert_eq!(keys, ["start/demographics", "baseline-sit"]);
    let mut orders = std::collections::BTreeSet::new();
    for participant in 0..6 {
        let plan = p.plan(participant, 1);
        let order = plan.policy_order();
        assert_eq!(order[0], "warm-start");
        let mut rest = order[1..].to_vec();
        rest.sort();
        assert_eq!(
            rest,
            vec!["characterized-1", "characterized-2", "characterized-3"]
        );
        orders.insert(order);
        // Practice: two slowed games, not recorded, against the first section's policy.
        let practice: Vec<&Step> = plan
            .steps
            .iter()
            .filter(|s| matches!(s, Step::PracticeGame { .. }))
            .collect();
        assert_eq!(practice.len(), 2);
        assert!(
            matches!(practice[0], Step::PracticeGame { policy, speed_scale, .. } if policy == "warm-start" && *speed_scale < 1.0)
        );
        assert_eq!(
            plan.steps
                .iter()
                .filter(|s| matches!(s, Step::Game { .. }))
                .count(),
            20
        );
        assert_eq!(
            plan.steps
                .iter()
                .filter(|s| matches!(s, Step::Break { .. }))
                .count(),
            16
        );
    }
    // Six rows of the balanced Latin square for three conditions: all six orders.
    assert_eq!(orders.len(), 6);
}

#[test]
fn study_two_alternates_heuristic_and_characterized_1() {
    let p = Protocol::load(&protocol_path("study-two.toml"), &FULL_LIBRARY).unwrap();
    assert_eq!(p.sections.len(), 2);
    assert!(p.sections.iter().all(|s| s.games == 10
        && s.break_s == 15.0
        && s.questionnaires == vec![QuestionnaireKind::Tam]));
    assert_eq!(
        p.plan(0, 0).policy_order(),
        vec!["heuristic", "characterized-1"]
    );
    assert_eq!(
        p.plan(1, 0).policy_order(),
        vec!["characterized-1", "heuristic"]
    );
    assert_eq!(
        p.plan(2, 0).policy_order(),
        vec!["heuristic", "characterized-1"]
    );
    let end: Vec<String> = p
        .plan(0, 0)
        .steps
        .iter()
        .rev()
        .take(3)
        .map(Step::key)
        .collect();
    assert_eq!(
        end,
        vec![
            "end/short-question-4",
            "end/short-question-3",
            "end/short-question-2"
        ]
    );
}

#[test]
fn demo_plays_the_heuristic_and_characterized_1() {
    let p = Protocol::load(&protocol_path("demo.toml"), &["heuristic", "characterized-1"]).unwrap();
    let mut policies: Vec<&str> = p.sections.iter().map(|s| s.policy.as_str()).collect();
    policies.sort();
    assert_eq!(policies, vec!["characterized-1", "heuristic"]);
    assert!(Protocol::load(&protocol_path("demo.toml"), &["heuristic"]).is_err());
}

#[test]
fn a_policy_the_library_lacks_is_refused_with_file_and_line() {
    let path = protocol_path("study-one.toml");
    let e = Protocol::load(&path, &["heuristic"]).unwrap_err();
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text
        .lines()
        .position(|l| l.contains("policy = \"warm-start\""))
        .unwrap()
        + 1;
    assert_eq!(e.path, path);
    assert_eq!(e.line, line, "{e}");
    assert!(
        e.reason.contains("warm-start") && e.reason.contains("heuristic"),
        "{e}"
    );
    assert!(
        e.to_string()
            .starts_with(&format!("{}:{line}:", path.display())),
        "{e}"
    );
}

const MINIMAL: &str = r#"name = "t"
[baseline]
sit_s = 1.0
walk_s = 1.0
[familiarisation]
duration_s = 1.0
[practice]
games = 0
speed_scale = 0.5
[counterbalancing]
method = "none"
[[sections]]
name = "a"
policy = "heuristic"
games = 1
break_s = 0.0
"#;

fn refused(text: &str) -> fencing_study::protocol::ProtocolError {
    Protocol::parse(text, Path::new("bad.toml"), &["heuristic"]).unwrap_err()
}

#[test]
fn malformed_protocols_are_refused_with_line_and_reason() {
    assert!(Protocol::parse(MINIMAL, Path::new("ok.toml"), &["heuristic"]).is_ok());

    let e = refused(&MINIMAL.replace("games = 1\n", "games = 0\n"));
    assert_eq!(e.line, 15, "{e}");
    assert!(e.reason.contains("at least one game"), "{e}");

    let e = refused(&MINIMAL.replace("break_s = 0.0", "break_s = -3.0"));
    assert_eq!(e.line, 16, "{e}");

    let e = refused(&MINIMAL.replace("speed_scale = 0.5", "speed_scale = 2.0"));
    assert_eq!(e.line, 9, "{e}");

    let e = refused(&MINIMAL.replace("[[sections]]", "colour = \"red\"\n[[sections]]"));
    assert!(e.reason.contains("colour"), "{e}");
    assert_eq!(e.line, 12, "{e}");

    let e = refused(&format!(
        "{MINIMAL}questionnaires = [\"tam\", \"favourite-colour\"]\n"
    ));
    assert!(e.reason.contains("favourite-colour"), "{e}");
    assert_eq!(e.line, 17, "{e}");

    let e = refused(&format!("{MINIMAL}[testing]\nstrategies = [\"tickle\"]\n"));
    assert!(
        e.reason.contains("tickle") && e.reason.contains("stab"),
        "{e}"
    );
    assert_eq!(e.line, 18, "{e}");

    let e = refused("name = \"t\"\n[baseline\n");
    assert_eq!(e.line, 2, "{e}");

    let e = refused(&MINIMAL.replace("policy = \"heuristic\"", "policy = \"warm-start\""));
    assert_eq!(e.line, 14, "{e}");

    let e = refused(&MINIMAL.replace("break_s = 0.0", "break_s = 0.0\ncounterbalanced = true"));
    assert!(e.reason.contains("counterbalanced"), "{e}");

    let e = Protocol::load(Path::new("/nonexistent/protocol.toml"), &["heuristic"]).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/protocol.toml"), "{e}");
}

#[test]
fn seeded_permutation_depends_on_the_seed_only() {
    let text = std::fs::read_to_string(protocol_path("study-one.toml"))
        .unwrap()
        .replace("balanced-latin-square", "seeded-permutation");
    let p = Protocol::parse(&text, Path::new("x.toml"), &FULL_LIBRARY).unwrap();
    assert_eq!(p.plan(0, 42).policy_order(), p.plan(5, 42).policy_order());
    let orders: std::collections::BTreeSet<Vec<String>> =
        (0..40).map(|seed| p.plan(0, seed).policy_order()).collect();
    assert!(orders.len() > 1);
    assert!(orders.iter().all(|o| o[0] == "warm-start"));
}
