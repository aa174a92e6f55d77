//! The synthetic participant of testing mode, answering through the participant's HTTP API
//! exactly as the page would, so that a synthetic session exercises the web layer too.

use std::time::{Duration, Instant};

use serde::Serialize;

use crate::session::{Respondent, SyntheticParticipant};

use super::{AnswerSubmission, ParticipantState};

/// How often the participant looks for a questionnaire.
const POLL: Duration = Duration::from_millis(5);

/// What the HTTP participant did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct HttpParticipantReport {
    /// Questionnaires answered and stored.
    pub answered: u32,
    /// Requests made.
    pub requests: u64,
}

/// The participant could not go on.
#[derive(Debug, thiserror::Error)]
pub enum HttpParticipantError {
    /// A request failed at the transport.
    #[error("participant API {url}: {reason}")]
    Transport {
        /// The address.
        url: String,
        /// Why.
        reason: String,
    },
    /// The server refused the synthetic participant's answers (a bug in one of them).
    #[error("participant API {url}: answers to `{questionnaire}` refused ({status}): {body}")]
    Refused {
        /// The address.
        url: String,
        /// The questionnaire.
        questionnaire: String,
        /// HTTP status.
        status: u16,
        /// The server's reply.
        body: String,
    },
    /// Nothing to answer and no end for too long.
    #[error("participant API {url}: no questionnaire and no end within {0:?}", .waited)]
    Timeout {
        /// The address.
        url: String,
        /// How long it waited.
        waited: Duration,
    },
}

/// Answer every questionnaire the page at `participant_url` shows, with `participant`'s
/// answers, until the session ends; give up after `patience` without anything to do.
pub fn answer_until_ended(
    participant_url: &str,
    mut participant: SyntheticParticipant,
    patience: Duration,
) -> Result<HttpParticipantReport, HttpParticipantError> {
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .timeout_global(Some(Duration::from_secs(30)))
        .http_status_as_error(false)
        .build()
        .into();
    let state_url = format!("{participant_url}api/questionnaire");
    let answers_url = format!("{participant_url}api/answers");
    let transport = |url: &str, e: &dyn std::fmt::Display| HttpParticipantError::Transport {
        url: url.to_owned(),
        reason: e.to_string(),
    };
    let mut report = HttpParticipantReport::default();
    let mut last_activity = Instant::now();
    let mut answered_ids: Vec<String> = Vec::new();
    loop {
        report.requests += 1;
        let mut resp = agent
            .get(&state_url)
            .call()
            .map_err(|e| transport(&state_url, &e))?;
        if resp.status() != 200 {
            return Err(transport(&state_url, &format!("status {}", resp.status())));
        }
        let state: ParticipantState = resp
            .body_mut()
            .read_json()
            .map_err(|e| transport(&state_url, &e))?;
        match state {
            ParticipantState::Ended => return Ok(report),
            ParticipantState::Questionnaire(a) if !answered_ids.contains(&a.questionnaire.id) => {
                let form = participant
                    .answer(&a.questionnaire, &a.history)
                    .unwrap_or_default();
                let submission = AnswerSubmission {
                    questionnaire_id: a.questionnaire.id.clone(),
                    answers: form,
                };
                report.requests += 1;
                let mut resp = agent
                    .post(&answers_url)
                    .send_json(&submission)
                    .map_err(|e| transport(&answers_url, &e))?;
                let status = resp.status().as_u16();
                let body = resp.body_mut().read_to_string().unwrap_or_default();
                match status {
                    200 => {
                        report.answered += 1;
                        answered_ids.push(a.questionnaire.id);
                    }
                    // Closed meanwhile (the experimenter aborted): look again.
                    409 | 410 => {}
                    _ => {
                        return Err(HttpParticipantError::Refused {
                            url: answers_url,
                            questionnaire: a.questionnaire.id,
                            status,
                            body,
                        })
                    }
                }
                last_activity = Instant::now();
            }
            _ => {
                if last_activity.elapsed() > patience {
                    return Err(HttpParticipantError::Timeout {
                        url: state_url,
                        waited: patience,
                    });
                }
                std::thread::sleep(POLL);
            }
        }
    }
}
