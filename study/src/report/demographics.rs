//! Who took part (section 4.4: "16 participants (10 males and 6 females, with an average age of
//! M = 28.8 years and a standard deviation of SD = 5.56) … nine participants reported engaging
//! in more than three hours of physical exercise per week, while the remaining seven indicated
//! they participated in less than three hours"), from the demographics questionnaire, and the
//! seed's split of Increased Engagement by exercise group ("71 % of those who exercise less than
//! three hours a week").
//!
//! A participant who agrees is one whose IE answer is 4 or 5 (Agree, Strongly Agree), the
//! convention of Table 4.1's shares. The split's test is Fisher's exact (two-sided) of agreeing
//! against the exercise group: with 16 participants the counts are too small for χ².

use std::collections::{BTreeMap, BTreeSet};

use serde::Serialize;

use super::data::AnswerRec;
use super::prepare::{Exclusion, Prepared};
use super::{outcome, Outcome};
use crate::questionnaire::{EXERCISE_FORMS, EXERCISE_SPLIT_HOURS, SEX_OPTIONS};
use crate::stats::{describe, fisher_exact, FisherExact, Summary};

/// The demographics of one study's participants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Demographics {
    /// Participants of the study.
    pub participants: usize,
    /// Of them, those who answered the demographics questionnaire.
    pub respondents: usize,
    /// Age, years.
    pub age: Outcome<Summary>,
    /// Each answer to the sex item ([`SEX_OPTIONS`] order) and how many gave it.
    pub sex: Vec<(String, usize)>,
    /// Hours of exercise in a typical week.
    pub exercise_hours: Outcome<Summary>,
    /// Respondents exercising less than [`EXERCISE_SPLIT_HOURS`] a week.
    pub exercise_below_split: usize,
    /// Respondents exercising [`EXERCISE_SPLIT_HOURS`] or more.
    pub exercise_at_or_above_split: usize,
    /// Each form of exercise ([`EXERCISE_FORMS`] order, then `others`) and how many ticked it.
    pub exercise_forms: Vec<(String, usize)>,
    /// Increased Engagement by exercise group; `None` where the study has no end TAM (study
    /// two asks the TAM after each section).
    pub ie_by_exercise: Option<IeSplit>,
}

/// One exercise group's Increased Engagement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IeGroup {
    /// `< 3 h a week`, `>= 3 h a week`, `all`.
    pub group: String,
    /// Participants with both an exercise answer and an IE answer.
    pub n: usize,
    /// Of them, IE ≥ 4.
    pub agree: usize,
    /// agree / n (NaN for n = 0).
    pub share_agree: f64,
    /// Their IE answers.
    pub ie: Outcome<Summary>,
}

/// Increased Engagement split by exercise group, with Fisher's exact test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IeSplit {
    /// Below the split, at or above it, all.
    pub groups: Vec<IeGroup>,
    /// `[[below: agree, not], [at or above: agree, not]]`.
    pub fisher: FisherExact,
}

fn answer<'a>(answers: &[&'a AnswerRec], who: &str, item: &str) -> Option<&'a AnswerRec> {
    answers.iter().copied().find(|a| a.participant == who && a.kind == "demographics" && a.item == item)
}

/// The study's demographics from its counted sessions' answers (`answers` are already those);
/// `ie` maps a participant to their IE answer where the split applies. A participant without
/// demographics answers is noted in `exclusions`.
pub fn analyse(p: &Prepared<'_>, answers: &[&AnswerRec], ie: Option<&BTreeMap<String, f64>>, exclusions: &mut Vec<Exclusion>) -> Demographics {
    let respondents: BTreeSet<&str> = answers.iter().filter(|a| a.kind == "demographics").map(|a| a.participant.as_str()).collect();
    for who in &p.participants {
        if !respondents.contains(who.as_str()) {
            exclusions.push(Exclusion {
                study: p.name.clone(),
                participant: who.clone(),
                what: "demographics questionnaire".into(),
                action: "excluded".into(),
                analyses: "demographics, IE by exercise group".into(),
                reason: "not answered (the protocol has no [start] demographics, or the session ended before it)".into(),
            });
        }
    }
    let number = |who: &str, item: &str| answer(answers, who, item).and_then(|a| a.value_number);
    let ages: Vec<f64> = respondents.iter().filter_map(|w| number(w, "demo.age")).collect();
    let hours: BTreeMap<&str, f64> = respondents.iter().filter_map(|w| number(w, "demo.exercise_hours").map(|h| (*w, h))).collect();
    let sex = SEX_OPTIONS
        .iter()
        .map(|(v, _)| ((*v).to_owned(), respondents.iter().filter(|w| answer(answers, w, "demo.sex").is_some_and(|a| a.value_text == *v)).count()))
        .collect();
    let forms = EXERCISE_FORMS
        .iter()
        .map(|(v, _)| *v)
        .chain(["others"])
        .map(|v| {
            let item = format!("demo.exercise_forms.{v}");
            (v.to_owned(), respondents.iter().filter(|w| number(w, &item) == Some(1.0)).count())
        })
        .collect();
    let below = |h: f64| h < EXERCISE_SPLIT_HOURS;
    let hour_values: Vec<f64> = hours.values().copied().collect();
    let ie_by_exercise = ie.map(|ie| {
        let group = |name: &str, keep: &dyn Fn(f64) -> bool| {
            let values: Vec<f64> = hours.iter().filter(|(_, &h)| keep(h)).filter_map(|(w, _)| ie.get(*w).copied()).collect();
            let agree = values.iter().filter(|&&v| v >= 4.0).count();
            IeGroup {
                group: name.to_owned(),
                n: values.len(),
                agree,
                share_agree: if values.is_empty() { f64::NAN } else { agree as f64 / values.len() as f64 },
                ie: outcome(describe(&values)),
            }
        };
        let split = EXERCISE_SPLIT_HOURS;
        let groups = vec![group(&format!("< {split} h a week"), &below), group(&format!(">= {split} h a week"), &|h| !below(h)), group("all", &|_| true)];
        let count = |g: &IeGroup| [g.agree as u32, (g.n - g.agree) as u32];
        let fisher = fisher_exact([count(&groups[0]), count(&groups[1])]);
        IeSplit { groups, fisher }
    });
    Demographics {
        participants: p.participants.len(),
        respondents: respondents.len(),
        age: outcome(describe(&ages)),
        sex,
        exercise_hours: outcome(describe(&hour_values)),
        exercise_below_split: hour_values.iter().filter(|&&h| below(h)).count(),
        exercise_at_or_above_split: hour_values.iter().filter(|&&h| !below(h)).count(),
        exercise_forms: forms,
        ie_by_exercise,
    }
}
