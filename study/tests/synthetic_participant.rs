//! The synthetic participant answers from its experience: valid answers only; difficulty follows
//! the challenge felt (low scores, many penalty tones); a challenge seeker enjoys the harder
//! section and one who dislikes challenge the easier; comparisons of the same sections agree from
//! questionnaire to questionnaire; a raised heart rate shows in "physically demanding"; the same
//! seed answers the same.

use fencing_study::questionnaire::QuestionnaireKind;
use fencing_study::session::{ParticipantPopulation, Respondent, SectionHistory, SessionHistory, SyntheticParticipant};

/// Sections of five games each: (number, score of every game, penalties per game, peak bpm).
fn history(sections: &[(usize, i64, i64, u16)]) -> SessionHistory {
    SessionHistory {
        sections: sections
            .iter()
            .map(|&(number, s, pen, peak)| SectionHistory { number, scores: vec![s; 5], peak_heart_rates_bpm: vec![Some(peak); 5], penalties: vec![pen; 5] })
            .collect(),
        walking_baseline_bpm: Some(95.0),
    }
}

/// A participant of the fitted population with its challenge seeking set to `chi`.
fn participant(seed: u64, chi: f32) -> SyntheticParticipant {
    let mut t = ParticipantPopulation::fitted().draw(seed);
    t.response.challenge_seeking = chi;
    SyntheticParticipant::with_traits(t, &[])
}

#[test]
fn difficulty_follows_the_challenge_and_enjoyment_the_challenge_seeking() {
    // Section 1: easy (many points, few penalties); section 2: hard.
    let h = history(&[(1, 600, 2, 110), (2, -200, 30, 110)]);
    let cmp = QuestionnaireKind::PairwiseComparison.build("section-2", &[1, 2]);
    let (mut harder, mut seeker_enjoys_hard, mut avoider_enjoys_easy) = (0, 0, 0);
    let n = 200;
    for seed in 0..n {
        for (chi, counter) in [(1.5f32, &mut seeker_enjoys_hard), (-1.5, &mut avoider_enjoys_easy)] {
            let mut p = participant(seed, chi);
            let form = p.answer(&cmp, &h).unwrap();
            cmp.validate(&form).expect("comparisons validate");
            if form["compare.section-2.section-1.difficulty"] == vec!["more"] {
                harder += 1;
            }
            let enjoy = &form["compare.section-2.section-1.enjoyment"][0];
            if (chi > 0.0 && enjoy == "more") || (chi < 0.0 && enjoy == "less") {
                *counter += 1;
            }
        }
    }
    assert!(harder > 2 * n * 9 / 10, "the hard section was called more difficult {harder} times of {}", 2 * n);
    assert!(seeker_enjoys_hard > n * 8 / 10, "{seeker_enjoys_hard} of {n} challenge seekers enjoyed the hard section more");
    assert!(avoider_enjoys_easy > n * 8 / 10, "{avoider_enjoys_easy} of {n} challenge avoiders enjoyed the easy section more");
}

#[test]
fn comparisons_of_the_same_sections_agree_across_questionnaires() {
    // After section 3 the participant compares 3 with 1 and 2; after section 4 it compares 4
    // with 1, 2, 3. Nothing is asked twice, but the impression of a section must be the same
    // each time it is used: the ranks built from all comparisons are transitive.
    for seed in 0..100 {
        let mut p = SyntheticParticipant::new(seed, &[]);
        let h = history(&[(1, 300, 10, 110), (2, 250, 12, 112), (3, 320, 9, 108), (4, 100, 18, 115)]);
        let mut wins = [0.0f64; 5];
        for last in 2..=4usize {
            let earlier: Vec<usize> = (1..=last).collect();
            let q = QuestionnaireKind::PairwiseComparison.build(&format!("section-{last}"), &earlier);
            let form = p.answer(&q, &h).unwrap();
            q.validate(&form).expect("valid");
            for j in 1..last {
                match form[&format!("compare.section-{last}.section-{j}.difficulty")][0].as_str() {
                    "more" => wins[last] += 1.0,
                    "less" => wins[j] += 1.0,
                    _ => {
                        wins[last] += 0.5;
                        wins[j] += 0.5;
                    }
                }
            }
        }
        // Impressions are numbers, "more" means larger by the band: no cycle is possible, so
        // the Copeland points of four sections are a permutation-consistent ordering (no
        // section both beats and loses to the same pair).
        let again = SyntheticParticipant::new(seed, &[]);
        let e = |n: usize| again.experience(&h.sections[n - 1], h.walking_baseline_bpm);
        let d = |n: usize| again.impression(&e(n), fencing_study::synthetic::Aspect::Difficulty);
        for a in 1..=4 {
            for b in 1..=4 {
                if d(a) > d(b) + 0.5 {
                    assert!(wins[a] >= wins[b], "seed {seed}: section {a} felt harder than {b} but won fewer comparisons: {wins:?}");
                }
            }
        }
    }
}

#[test]
fn a_raised_heart_rate_is_felt_as_physically_demanding() {
    let adjectives = QuestionnaireKind::AdjectiveChecklist.build("section-1", &[1]);
    let (mut calm, mut raised) = (0, 0);
    for seed in 0..300 {
        for (peak, counter) in [(95u16, &mut calm), (140, &mut raised)] {
            let mut p = SyntheticParticipant::new(seed, &[]);
            let h = history(&[(1, 300, 10, peak)]);
            let a = adjectives.validate(&p.answer(&adjectives, &h).unwrap()).expect("adjectives validate");
            *counter += a.to_rows(&adjectives).iter().filter(|r| r.item == "adjectives.physically_demanding" && r.value_number == Some(1.0)).count();
        }
    }
    assert!(raised > 3 * calm, "physically demanding: {raised} at 1.47x walking vs {calm} at 1.0x");
}

#[test]
fn every_answer_validates_even_on_an_empty_or_odd_history() {
    let odd = [
        SessionHistory::default(),
        SessionHistory { sections: vec![SectionHistory { number: 1, ..Default::default() }], walking_baseline_bpm: None },
        history(&[(1, i64::MAX / 8, 0, 0), (2, i64::MIN / 8, 1_000_000, u16::MAX)]),
    ];
    for h in &odd {
        for seed in 0..20 {
            let mut p = SyntheticParticipant::new(seed, &[]);
            for kind in [QuestionnaireKind::Tam, QuestionnaireKind::AdjectiveChecklist, QuestionnaireKind::PairwiseComparison, QuestionnaireKind::ShortQuestion1, QuestionnaireKind::ShortQuestion2, QuestionnaireKind::ShortQuestion3, QuestionnaireKind::ShortQuestion4] {
                let q = kind.build("section-2", &[1, 2]);
                let form = p.answer(&q, h).unwrap();
                q.validate(&form).unwrap_or_else(|e| panic!("{kind} on {h:?}: {e}"));
            }
        }
    }
}

#[test]
fn the_same_seed_answers_the_same_and_another_differently() {
    let h = history(&[(1, 300, 10, 110), (2, 100, 20, 120)]);
    let tam = QuestionnaireKind::Tam.build("end", &[1, 2]);
    let answers = |seed| {
        let mut p = SyntheticParticipant::new(seed, &[]);
        (0..5).map(|_| p.answer(&tam, &h).unwrap()).collect::<Vec<_>>()
    };
    assert_eq!(answers(7), answers(7));
    assert!((0..20).any(|s| answers(s) != answers(7)));
}

#[test]
fn the_synthetic_attacker_is_a_known_strategy() {
    let mut p = SyntheticParticipant::new(4, &["stab".into(), "feint".into()]);
    let chosen: std::collections::BTreeSet<String> = (0..50).map(|i| p.attacker(Some(1), i)).collect();
    assert!(chosen.iter().all(|s| s == "stab" || s == "feint"));
    assert_eq!(chosen.len(), 2, "it explores");
}
