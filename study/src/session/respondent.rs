//! The participant's side: who holds the bat, and what the session remembers for the answers.

use serde::{Deserialize, Serialize};

use crate::questionnaire::{AnswerErrors, FormAnswers, Questionnaire};

/// One section's games so far, what a participant remembers when answering.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SectionHistory {
    /// Section number, from 1.
    pub number: usize,
    /// Scores of its completed games, in order.
    pub scores: Vec<i64>,
    /// Peak heart rates of its games, bpm.
    pub peak_heart_rates_bpm: Vec<Option<u16>>,
    /// Penalty tones of its games (the referee's penalty events), in order.
    #[serde(default)]
    pub penalties: Vec<i64>,
}

impl SectionHistory {
    /// Mean score, 0 if no game.
    pub fn mean_score(&self) -> f64 {
        if self.scores.is_empty() {
            0.0
        } else {
            self.scores.iter().sum::<i64>() as f64 / self.scores.len() as f64
        }
    }
}

/// What the session has seen so far.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SessionHistory {
    /// The sections played or being played.
    pub sections: Vec<SectionHistory>,
    /// The walking baseline, bpm.
    pub walking_baseline_bpm: Option<f64>,
}

/// The participant's side: who holds the bat, and answers when no web page is there.
pub trait Respondent {
    /// The attacker for a game: [`PARTICIPANT`](super::PARTICIPANT) for a real participant, a
    /// synthetic attacker of the policy library for a synthetic one.
    fn attacker(&mut self, section: Option<usize>, game_index: u32) -> String;
    /// Answers to a questionnaire as a form would post them; `None` if they come some other way
    /// (the web page calls
    /// [`SessionRunner::submit_answers`](super::SessionRunner::submit_answers) itself).
    fn answer(
        &mut self,
        questionnaire: &Questionnaire,
        history: &SessionHistory,
    ) -> Option<FormAnswers>;
    /// The answers just given were stored.
    fn answers_stored(&mut self, _questionnaire: &Questionnaire) {}
    /// The answers just given were refused, every problem named in `errors`. `true`: ask again
    /// (a person corrects the form); `false` (the default): the session stops with the errors,
    /// since a respondent that cannot correct itself would be asked for ever.
    fn answers_refused(&mut self, _questionnaire: &Questionnaire, _errors: &AnswerErrors) -> bool {
        false
    }
}
