//! The questionnaires of the seed (section 4.4, Table 4.2) and the validation of every answer.
//!
//! A [`Questionnaire`] is a list of [`Item`]s. Answers arrive as a [`FormAnswers`] map, field
//! name → submitted strings, exactly what an HTML form posts, so that the web page, the command
//! line and the synthetic participant all go through one door: [`Questionnaire::validate`]. It
//! refuses anything that is not an answer to this questionnaire (a 6 on a 5-point item, a
//! missing required item, an adjective that is not on the list, an unknown field) and lists
//! every problem at once, each naming the item and the value.
//!
//! Field names: the item id for Likert, choice and text items (one value); for a checklist the
//! item id with one value per ticked option, and `<item id>.other` for the 'Others' text.
//!
//! What is asked when (the protocol says which, see [`crate::protocol`]):
//! - [`QuestionnaireKind::AdjectiveChecklist`]: after each section of study one.
//! - [`QuestionnaireKind::PairwiseComparison`]: after each section of study one, the section
//!   just played against each earlier one, for enjoyment and difficulty (less, equally, more).
//! - [`QuestionnaireKind::Tam`]: the modified TAM of Table 4.2 on a 5-point scale; at the end of
//!   study one, after each section of study two.
//! - [`QuestionnaireKind::ShortQuestion1`]: at the end of study one; 2, 3 and 4 at the end of
//!   study two (which section was more difficult, more enjoyable, more intelligent, and why).
//! - [`QuestionnaireKind::Demographics`]: before the baselines of both studies (the protocol's
//!   `[start]`): age, sex, weekly hours of exercise and its forms, what section 4.4 reports of
//!   its participants and splits Increased Engagement by.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use serde::{Deserialize, Serialize};

/// Submitted answers: field name → the strings submitted under it (an HTML form's shape).
pub type FormAnswers = BTreeMap<String, Vec<String>>;

/// One option of a choice or checklist item.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ItemOption {
    /// The value submitted and stored (`exciting`, `section-1`, `more`).
    pub value: String,
    /// What the participant reads.
    pub label: String,
}

fn opt(value: &str, label: &str) -> ItemOption {
    ItemOption {
        value: value.to_owned(),
        label: label.to_owned(),
    }
}

/// What kind of answer an item takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ItemKind {
    /// A point on a scale of `points` points, 1 to `points`; `anchors` label some points.
    Likert {
        /// Number of points (5 for the TAM).
        points: u8,
        /// Labels of some points, e.g. (1, "Strongly Disagree").
        anchors: Vec<(u8, String)>,
    },
    /// One or more of the options; with `other`, an 'Others' box with its own text.
    Checklist {
        /// The options.
        options: Vec<ItemOption>,
        /// Whether an 'Others' option with free text is offered.
        other: bool,
        /// At least this many must be ticked when the item is required.
        min_selected: usize,
    },
    /// Exactly one of the options.
    Choice {
        /// The options.
        options: Vec<ItemOption>,
    },
    /// Free text of at most `max_chars` characters.
    Text {
        /// Longest answer accepted, characters.
        max_chars: usize,
    },
    /// A number typed in: from `min` to `max`, in steps of `step` from `min` (1 for whole
    /// years, 0.5 for hours), in `unit`.
    Number {
        /// Smallest accepted.
        min: f64,
        /// Largest accepted.
        max: f64,
        /// The answer is `min` plus a whole multiple of this.
        step: f64,
        /// What the number counts (`years`, `hours per week`), shown beside the box.
        unit: String,
    },
}

/// One question.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Item {
    /// Stable id, the form field and the stored item name (`tam.pu`).
    pub id: String,
    /// The question as the participant reads it.
    pub prompt: String,
    /// Whether an answer must be given.
    pub required: bool,
    /// The kind of answer.
    pub kind: ItemKind,
}

/// The value of the 'Others' option of a checklist.
pub const OTHERS: &str = "others";

/// Longest free-text answer accepted, characters.
pub const MAX_TEXT_CHARS: usize = 2000;

/// A questionnaire as shown at one point of a session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Questionnaire {
    /// Where in the session it is asked and which one: `section-2/tam`, `end/short-question-2`.
    pub id: String,
    /// Which questionnaire of the catalogue.
    pub kind: QuestionnaireKind,
    /// Heading.
    pub title: String,
    /// What the participant is asked to do.
    pub instructions: String,
    /// The questions, in order.
    pub items: Vec<Item>,
}

/// A valid answer to one item.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", content = "value", rename_all = "snake_case")]
pub enum AnswerValue {
    /// A point on the scale.
    Likert(u8),
    /// The ticked options (in the questionnaire's order) and the 'Others' text, if ticked.
    Checklist {
        /// Ticked option values, `others` included if ticked.
        selected: Vec<String>,
        /// The 'Others' text.
        other_text: Option<String>,
    },
    /// The chosen option's value.
    Choice(String),
    /// Free text, trimmed.
    Text(String),
    /// A number in the item's range and steps.
    Number(f64),
}

/// A whole questionnaire's answers, every one checked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidAnswers {
    /// The questionnaire's id.
    pub questionnaire_id: String,
    /// Answered items, in the questionnaire's order (unanswered optional items are absent).
    pub answers: Vec<(String, AnswerValue)>,
}

/// One stored row: one item, or one option of a checklist (long format).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnswerRow {
    /// Item (`tam.pu`) or checklist option (`adjectives.exciting`, `adjectives.others_text`).
    pub item: String,
    /// The answer as text (`4`, `more`, `1`, the free text).
    pub value_text: String,
    /// The answer as a number where it is one (Likert point, 1/0 for a checklist option).
    pub value_number: Option<f64>,
}

impl ValidAnswers {
    /// The rows to store, one per item (a checklist gives one row per option, 1 or 0, and a
    /// row for the 'Others' text when given), so that analyses count options directly.
    pub fn to_rows(&self, questionnaire: &Questionnaire) -> Vec<AnswerRow> {
        let mut rows = Vec::new();
        for (item_id, value) in &self.answers {
            match value {
                AnswerValue::Likert(p) => rows.push(AnswerRow {
                    item: item_id.clone(),
                    value_text: p.to_string(),
                    value_number: Some(f64::from(*p)),
                }),
                AnswerValue::Number(x) => rows.push(AnswerRow {
                    item: item_id.clone(),
                    value_text: x.to_string(),
                    value_number: Some(*x),
                }),
                AnswerValue::Choice(v) | AnswerValue::Text(v) => rows.push(AnswerRow {
                    item: item_id.clone(),
                    value_text: v.clone(),
                    value_number: None,
                }),
                AnswerValue::Checklist {
                    selected,
                    other_text,
                } => {
                    let Some(ItemKind::Checklist { options, other, .. }) = questionnaire
                        .items
                        .iter()
                        .find(|i| &i.id == item_id)
                        .map(|i| &i.kind)
                    else {
                        continue;
                    };
                    let all = options
                        .iter()
                        .map(|o| o.value.as_str())
                        .chain(other.then_some(OTHERS));
                    for v in all {
                        let ticked = selected.iter().any(|s| s == v);
                        rows.push(AnswerRow {
                            item: format!("{item_id}.{v}"),
                            value_text: u8::from(ticked).to_string(),
                            value_number: Some(f64::from(u8::from(ticked))),
                        });
                    }
                    if let Some(text) = other_text {
                        rows.push(AnswerRow {
                            item: format!("{item_id}.others_text"),
                            value_text: text.clone(),
                            value_number: None,
                        });
                    }
                }
            }
        }
        rows
    }
}

/// One refused answer.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct AnswerError {
    /// The questionnaire's id.
    pub questionnaire: String,
    /// The field (item id, or an unknown field's name).
    pub field: String,
    /// The submitted value, if there was one.
    pub value: Option<String>,
    /// Why it was refused.
    pub reason: String,
}

impl fmt::Display for AnswerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.value {
            Some(v) => write!(
                f,
                "{}: item `{}` = `{}`: {}",
                self.questionnaire, self.field, v, self.reason
            ),
            None => write!(
                f,
                "{}: item `{}`: {}",
                self.questionnaire, self.field, self.reason
            ),
        }
    }
}

/// Every refused answer of one submission.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Serialize, Deserialize)]
pub struct AnswerErrors(pub Vec<AnswerError>);

impl fmt::Display for AnswerErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} answer(s) refused", self.0.len())?;
        for e in &self.0 {
            write!(f, "; {e}")?;
        }
        Ok(())
    }
}

impl Questionnaire {
    /// The section this questionnaire follows (its id is `section-N/…`), `None` for the end
    /// questionnaires (`end/…`).
    pub fn section_number(&self) -> Option<usize> {
        self.id.strip_prefix("section-")?.split('/').next()?.parse().ok()
    }

    /// Check a submission and return the answers as values, or every problem with it.
    ///
    /// Never panics on any input: the strings come from outside.
    pub fn validate(&self, form: &FormAnswers) -> Result<ValidAnswers, AnswerErrors> {
        let mut errors = Vec::new();
        let mut err = |field: &str, value: Option<&str>, reason: String| {
            errors.push(AnswerError {
                questionnaire: self.id.clone(),
                field: field.to_owned(),
                value: value.map(str::to_owned),
                reason,
            });
        };
        let known: BTreeSet<String> = self
            .items
            .iter()
            .flat_map(|i| {
                let other = matches!(i.kind, ItemKind::Checklist { other: true, .. })
                    .then(|| format!("{}.other", i.id));
                std::iter::once(i.id.clone()).chain(other)
            })
            .collect();
        for field in form.keys() {
            if !known.contains(field) {
                err(field, None, "no such item in this questionnaire".into());
            }
        }
        let mut answers = Vec::new();
        for item in &self.items {
            let values: Vec<&str> = form
                .get(&item.id)
                .map(|v| {
                    v.iter()
                        .map(|s| s.trim())
                        .filter(|s| !s.is_empty())
                        .collect()
                })
                .unwrap_or_default();
            match &item.kind {
                ItemKind::Likert { points, .. } => match values.as_slice() {
                    [] => {
                        if item.required {
                            err(
                                &item.id,
                                None,
                                format!("required: choose a point from 1 to {points}"),
                            );
                        }
                    }
                    [v] => match v.parse::<i64>() {
                        Ok(p) if p >= 1 && p <= i64::from(*points) => {
                            answers.push((item.id.clone(), AnswerValue::Likert(p as u8)))
                        }
                        Ok(_) => err(
                            &item.id,
                            Some(v),
                            format!("not on the {points}-point scale (1 to {points})"),
                        ),
                        Err(_) => err(
                            &item.id,
                            Some(v),
                            format!("not a whole number from 1 to {points}"),
                        ),
                    },
                    _ => err(&item.id, Some(&values.join(",")), "one point only".into()),
                },
                ItemKind::Choice { options } => match values.as_slice() {
                    [] => {
                        if item.required {
                            err(
                                &item.id,
                                None,
                                format!("required: choose one of {}", option_list(options)),
                            );
                        }
                    }
                    [v] if options.iter().any(|o| o.value == *v) => {
                        answers.push((item.id.clone(), AnswerValue::Choice((*v).to_owned())))
                    }
                    [v] => err(
                        &item.id,
                        Some(v),
                        format!("not one of {}", option_list(options)),
                    ),
                    _ => err(
                        &item.id,
                        Some(&values.join(",")),
                        "choose one option only".into(),
                    ),
                },
                ItemKind::Text { max_chars } => match values.as_slice() {
                    [] => {
                        if item.required {
                            err(&item.id, None, "required: please write an answer".into());
                        }
                    }
                    [v] if v.chars().count() <= *max_chars => {
                        answers.push((item.id.clone(), AnswerValue::Text((*v).to_owned())))
                    }
                    [v] => err(
                        &item.id,
                        Some(&format!("{}…", v.chars().take(20).collect::<String>())),
                        format!("longer than {max_chars} characters"),
                    ),
                    _ => err(&item.id, None, "one text only".into()),
                },
                ItemKind::Number { min, max, step, unit } => match values.as_slice() {
                    [] => {
                        if item.required {
                            err(&item.id, None, format!("required: a number from {min} to {max} ({unit})"));
                        }
                    }
                    [v] => match number_answer(v, *min, *max, *step) {
                        Ok(x) => answers.push((item.id.clone(), AnswerValue::Number(x))),
                        Err(why) => err(&item.id, Some(v), format!("{why} ({unit})")),
                    },
                    _ => err(&item.id, Some(&values.join(",")), "one number only".into()),
                },
                ItemKind::Checklist {
                    options,
                    other,
                    min_selected,
                } => {
                    let other_field = format!("{}.other", item.id);
                    let other_text: Vec<&str> = form
                        .get(&other_field)
                        .map(|v| {
                            v.iter()
                                .map(|s| s.trim())
                                .filter(|s| !s.is_empty())
                                .collect()
                        })
                        .unwrap_or_default();
                    let mut ok = true;
                    let mut seen = BTreeSet::new();
                    for v in &values {
                        let valid =
                            options.iter().any(|o| o.value == *v) || (*other && *v == OTHERS);
                        if !valid {
                            err(
                                &item.id,
                                Some(v),
                                format!(
                                    "not one of {}{}",
                                    option_list(options),
                                    if *other { ", others" } else { "" }
                                ),
                            );
                            ok = false;
                        } else if !seen.insert(*v) {
                            err(&item.id, Some(v), "ticked twice".into());
                            ok = false;
                        }
                    }
                    let others_ticked = seen.contains(OTHERS);
                    if others_ticked && other_text.is_empty() {
                        err(
                            &other_field,
                            None,
                            "'Others' is ticked: please say what".into(),
                        );
                        ok = false;
                    }
                    if !others_ticked && !other_text.is_empty() {
                        err(
                            &other_field,
                            Some(other_text[0]),
                            "text for 'Others' but 'Others' is not ticked".into(),
                        );
                        ok = false;
                    }
                    if other_text.len() > 1
                        || other_text
                            .iter()
                            .any(|t| t.chars().count() > MAX_TEXT_CHARS)
                    {
                        err(
                            &other_field,
                            None,
                            format!("one text of at most {MAX_TEXT_CHARS} characters"),
                        );
                        ok = false;
                    }
                    if item.required && seen.len() < *min_selected {
                        err(
                            &item.id,
                            None,
                            format!("required: tick at least {min_selected}"),
                        );
                        ok = false;
                    }
                    if ok && !seen.is_empty() {
                        // The questionnaire's order, not the submission's, so records compare.
                        let selected = options
                            .iter()
                            .map(|o| o.value.as_str())
                            .chain(other.then_some(OTHERS))
                            .filter(|v| seen.contains(v))
                            .map(str::to_owned)
                            .collect();
                        answers.push((
                            item.id.clone(),
                            AnswerValue::Checklist {
                                selected,
                                other_text: other_text.first().map(|s| (*s).to_owned()),
                            },
                        ));
                    }
                }
            }
        }
        if errors.is_empty() {
            Ok(ValidAnswers {
                questionnaire_id: self.id.clone(),
                answers,
            })
        } else {
            Err(AnswerErrors(errors))
        }
    }

    /// Whether there is nothing to ask (a comparison after the first section).
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

/// A typed number checked against its item: finite (`inf` and `NaN` parse as floats but are no
/// answer), in [min, max], on a step (within a millionth of one, for decimal input).
fn number_answer(v: &str, min: f64, max: f64, step: f64) -> Result<f64, String> {
    let x: f64 = match v.parse() {
        Ok(x) if f64::is_finite(x) => x,
        _ => return Err(format!("not a number from {min} to {max}")),
    };
    if x < min || x > max {
        return Err(format!("not from {min} to {max}"));
    }
    if step > 0.0 {
        let k = ((x - min) / step).round();
        if ((x - min) / step - k).abs() > 1e-6 {
            return Err(format!("not a step of {step} from {min}"));
        }
        // Snap to the step, so that 28.0000001 is stored as 28.
        return Ok((min + k * step).clamp(min, max));
    }
    Ok(x)
}

fn option_list(options: &[ItemOption]) -> String {
    options
        .iter()
        .map(|o| o.value.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The questionnaires a protocol can ask for, by their names in the TOML file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QuestionnaireKind {
    /// The adjectives describing the section just played, with 'Others'.
    AdjectiveChecklist,
    /// The section just played against each earlier one: enjoyment and difficulty.
    PairwiseComparison,
    /// The modified TAM of Table 4.2, 5-point scale.
    Tam,
    /// "Are there anything you would like to change to improve the interaction experience?"
    #[serde(rename = "short-question-1")]
    ShortQuestion1,
    /// Which section was more challenging/difficult, and why.
    #[serde(rename = "short-question-2")]
    ShortQuestion2,
    /// Which section was more enjoyable/fun, and why.
    #[serde(rename = "short-question-3")]
    ShortQuestion3,
    /// Which section's robot was more intelligent, and why.
    #[serde(rename = "short-question-4")]
    ShortQuestion4,
    /// Age, sex, weekly hours of exercise and its forms (section 4.4's participants).
    Demographics,
}

impl QuestionnaireKind {
    /// Every questionnaire of the catalogue.
    pub const ALL: [QuestionnaireKind; 8] = [
        QuestionnaireKind::AdjectiveChecklist,
        QuestionnaireKind::PairwiseComparison,
        QuestionnaireKind::Tam,
        QuestionnaireKind::ShortQuestion1,
        QuestionnaireKind::ShortQuestion2,
        QuestionnaireKind::ShortQuestion3,
        QuestionnaireKind::ShortQuestion4,
        QuestionnaireKind::Demographics,
    ];

    /// The name used in protocols and ids.
    pub fn name(self) -> &'static str {
        match self {
            QuestionnaireKind::AdjectiveChecklist => "adjective-checklist",
            QuestionnaireKind::PairwiseComparison => "pairwise-comparison",
            QuestionnaireKind::Tam => "tam",
            QuestionnaireKind::ShortQuestion1 => "short-question-1",
            QuestionnaireKind::ShortQuestion2 => "short-question-2",
            QuestionnaireKind::ShortQuestion3 => "short-question-3",
            QuestionnaireKind::ShortQuestion4 => "short-question-4",
            QuestionnaireKind::Demographics => "demographics",
        }
    }

    /// The questionnaire as asked at `scope` (`section-2`, `end`) after the sections in
    /// `sections_played` (1-based section numbers, the last one just played).
    pub fn build(self, scope: &str, sections_played: &[usize]) -> Questionnaire {
        let id = format!("{scope}/{}", self.name());
        let (title, instructions, items) = match self {
            QuestionnaireKind::AdjectiveChecklist => (
                "How were these games?",
                "Choose one or more words that describe the games you just played. If none fits, tick 'Others' and write your own.",
                vec![Item {
                    id: "adjectives".into(),
                    prompt: "The games in this section were…".into(),
                    required: true,
                    kind: ItemKind::Checklist { options: adjective_options(), other: true, min_selected: 1 },
                }],
            ),
            QuestionnaireKind::PairwiseComparison => {
                let current = sections_played.last().copied();
                let mut items = Vec::new();
                if let Some(k) = current {
                    for &j in sections_played.iter().filter(|&&j| j != k) {
                        for (aspect, adjective) in [("enjoyment", "enjoyable"), ("difficulty", "challenging")] {
                            items.push(Item {
                                id: format!("compare.section-{k}.section-{j}.{aspect}"),
                                prompt: format!("Compared with section {j}, the games of section {k} were … {adjective}."),
                                required: true,
                                kind: ItemKind::Choice { options: vec![opt("less", "less"), opt("equal", "equally"), opt("more", "more")] },
                            });
                        }
                    }
                }
                ("Compare the sections", "Compare the section you just played with each earlier one.", items)
            }
            QuestionnaireKind::Tam => ("Your view of a competitive robot", "1 = Strongly Disagree, 3 = Neutral, 5 = Strongly Agree.", tam_items()),
            QuestionnaireKind::ShortQuestion1 => (
                "One more question",
                "Write as much or as little as you like.",
                vec![Item {
                    id: "sq1.change".into(),
                    prompt: "Are there anything you would like to change to improve the interaction experience?".into(),
                    required: false,
                    kind: ItemKind::Text { max_chars: MAX_TEXT_CHARS },
                }],
            ),
            QuestionnaireKind::ShortQuestion2 => ("Which robot?", "Choose one and say why.", which_section_items("sq2", "more challenging/difficult to play against", sections_played)),
            QuestionnaireKind::ShortQuestion3 => ("Which robot?", "Choose one and say why.", which_section_items("sq3", "more enjoyable/fun to play against", sections_played)),
            QuestionnaireKind::ShortQuestion4 => ("Which robot?", "Choose one and say why.", which_section_items("sq4", "more intelligent", sections_played)),
            QuestionnaireKind::Demographics => ("About you", "These answers are stored with your participant number, not your name.", demographics_items()),
        };
        Questionnaire {
            id,
            kind: self,
            title: title.into(),
            instructions: instructions.into(),
            items,
        }
    }
}

impl fmt::Display for QuestionnaireKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The exercise hours at and above which a participant counts as exercising three hours or
/// more a week. The seed splits its 16 participants into "more than three hours" (9) and "less
/// than three hours" (7) and does not say where exactly three falls; here it falls above.
pub const EXERCISE_SPLIT_HOURS: f64 = 3.0;

/// The forms of exercise offered (value, label): the seed's four most frequent ("jogging,
/// walking, cardio, and weight training") first, then others common enough to offer (ours).
pub const EXERCISE_FORMS: [(&str, &str); 8] = [
    ("jogging", "Jogging / running"),
    ("walking", "Walking"),
    ("cardio", "Cardio (machines, classes)"),
    ("weight_training", "Weight training"),
    ("cycling", "Cycling"),
    ("swimming", "Swimming"),
    ("team_sports", "Team or racket sports"),
    ("yoga", "Yoga / pilates"),
];

/// The values of the sex item, in order.
pub const SEX_OPTIONS: [(&str, &str); 4] = [("female", "Female"), ("male", "Male"), ("another", "Another term"), ("no_answer", "Prefer not to say")];

/// The demographics of section 4.4's participants: `demo.age` (years), `demo.sex`,
/// `demo.exercise_hours` (hours of physical exercise in a typical week) and
/// `demo.exercise_forms` (a checklist with 'Others'; optional, so a person who does not
/// exercise can leave it).
pub fn demographics_items() -> Vec<Item> {
    vec![
        Item {
            id: "demo.age".into(),
            prompt: "How old are you?".into(),
            required: true,
            kind: ItemKind::Number { min: 18.0, max: 99.0, step: 1.0, unit: "years".into() },
        },
        Item {
            id: "demo.sex".into(),
            prompt: "What is your sex?".into(),
            required: true,
            kind: ItemKind::Choice { options: SEX_OPTIONS.iter().map(|(v, l)| opt(v, l)).collect() },
        },
        Item {
            id: "demo.exercise_hours".into(),
            prompt: "About how many hours of physical exercise do you do in a typical week?".into(),
            required: true,
            kind: ItemKind::Number { min: 0.0, max: 80.0, step: 0.5, unit: "hours per week".into() },
        },
        Item {
            id: "demo.exercise_forms".into(),
            prompt: "Which forms of exercise do you do? Tick all that apply.".into(),
            required: false,
            kind: ItemKind::Checklist { options: EXERCISE_FORMS.iter().map(|(v, l)| opt(v, l)).collect(), other: true, min_selected: 1 },
        },
    ]
}

/// The adjectives of section 4.4, in the seed's order (Fig. 4.5 b).
pub fn adjective_options() -> Vec<ItemOption> {
    vec![
        opt("exciting", "Exciting"),
        opt("joyful", "Joyful"),
        opt("frustrating", "Frustrating"),
        opt("motivating", "Motivating"),
        opt("amusing", "Amusing"),
        opt("intimidating", "Intimidating"),
        opt("physically_demanding", "Physically Demanding"),
        opt("cognitively_demanding", "Cognitively Demanding"),
        opt("boring", "Boring"),
    ]
}

/// The seven 5-point items of the modified TAM, Table 4.2, ids `tam.<code>`.
pub fn tam_items() -> Vec<Item> {
    let anchors = vec![
        (1, "Strongly Disagree".to_owned()),
        (2, "Disagree".to_owned()),
        (3, "Neutral".to_owned()),
        (4, "Agree".to_owned()),
        (5, "Strongly Agree".to_owned()),
    ];
    [
        ("pu", "Having a competitive robot companion would improve the quality of my physical exercise."),
        ("peou", "Learning to earn higher score (make progress) in the games with a competitive robot would be easy for me."),
        ("att", "Using a competitive robot exercise partner to improve my exercise quality is a good idea."),
        ("itu", "Assuming I had access to a competitive robot for exercise, I would intend to use it."),
        ("penj", "I would find competitive human-robot gameplays are entertaining."),
        ("de", "Based on your experience today, future physical exercises and games with a competitive robot will be desirable."),
        ("ie", "Having a competitive robot companion would make me more likely to engage in physical exercise."),
    ]
    .into_iter()
    .map(|(code, prompt)| Item { id: format!("tam.{code}"), prompt: prompt.into(), required: true, kind: ItemKind::Likert { points: 5, anchors: anchors.clone() } })
    .collect()
}

fn which_section_items(prefix: &str, what: &str, sections_played: &[usize]) -> Vec<Item> {
    let mut options: Vec<ItemOption> = sections_played
        .iter()
        .map(|s| opt(&format!("section-{s}"), &format!("Section {s}")))
        .collect();
    options.push(opt("equally", "Equally"));
    let names = sections_played
        .iter()
        .map(|s| format!("Section {s}"))
        .collect::<Vec<_>>()
        .join(", ");
    vec![
        Item {
            id: format!("{prefix}.choice"),
            prompt: format!("Which robot ({names}, or equally) do you think is {what}?"),
            required: true,
            kind: ItemKind::Choice { options },
        },
        Item {
            id: format!("{prefix}.why"),
            prompt: "And why?".into(),
            required: false,
            kind: ItemKind::Text {
                max_chars: MAX_TEXT_CHARS,
            },
        },
    ]
}
