//! The participants' open-ended answers, listed per participant (seed 4.4: short question 1's
//! suggestions and the reasons given for each choice are quoted, not counted): every answer to
//! a free-text item of the catalogue (`sq1.change`, each `sqN.why`) and the text of a
//! checklist's 'Others', with the choice a reason explains beside it.

use std::collections::BTreeSet;

use serde::Serialize;

use super::data::{AnswerRec, StudyData};
use super::prepare::Prepared;
use crate::questionnaire::{ItemKind, QuestionnaireKind};

/// One open-ended answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OpenAnswer {
    pub participant: String,
    /// The questionnaire as asked (`end/short-question-2`, `section-1/adjective-checklist`).
    pub questionnaire: String,
    /// The section's policy, for a questionnaire asked after a section.
    pub section_policy: Option<String>,
    pub item: String,
    /// For a reason (`sqN.why`), the answer to the choice it explains (`sqN.choice`).
    pub choice: Option<String>,
    pub text: String,
}

/// The stored item names that hold free text: the catalogue's text items, and each checklist's
/// `<item>.others_text` (what [`crate::questionnaire::ValidAnswers::to_rows`] stores).
fn free_text_items() -> BTreeSet<String> {
    let mut items = BTreeSet::new();
    for kind in QuestionnaireKind::ALL {
        for item in kind.build("section-2", &[1, 2]).items {
            match item.kind {
                ItemKind::Text { .. } => {
                    items.insert(item.id);
                }
                ItemKind::Checklist { other: true, .. } => {
                    items.insert(format!("{}.others_text", item.id));
                }
                _ => {}
            }
        }
    }
    items
}

/// The open answers of the study's counted sessions, by participant, in the order given.
pub fn open_answers(p: &Prepared<'_>, data: &StudyData) -> Vec<OpenAnswer> {
    let free = free_text_items();
    let counted: Vec<&AnswerRec> = data.answers.iter().filter(|a| p.session_of.get(&a.participant) == Some(&a.session_id)).collect();
    let choice_for = |a: &AnswerRec| -> Option<String> {
        let stem = a.item.strip_suffix(".why")?;
        let choice = format!("{stem}.choice");
        counted.iter().find(|c| c.participant == a.participant && c.questionnaire == a.questionnaire && c.item == choice).map(|c| c.value_text.clone())
    };
    let mut out: Vec<OpenAnswer> = counted
        .iter()
        .filter(|a| free.contains(&a.item) && !a.value_text.trim().is_empty())
        .map(|a| OpenAnswer {
            participant: a.participant.clone(),
            questionnaire: a.questionnaire.clone(),
            section_policy: a.section_policy.clone(),
            item: a.item.clone(),
            choice: choice_for(a),
            text: a.value_text.trim().to_owned(),
        })
        .collect();
    // Stable: the answers keep their stored order within a participant.
    out.sort_by(|a, b| a.participant.cmp(&b.participant));
    out
}
