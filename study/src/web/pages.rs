//! The HTML of the participant's page and the console, rendered on the server.
//!
//! The participant's page works without JavaScript (a tablet's browser, kiosk mode): a plain
//! form, validated on the server. It carries no `required` attributes on purpose: the server is
//! the one judge of an answer, so what the browser would refuse is refused, and explained, there.

use std::fmt::Write as _;

use crate::questionnaire::{AnswerErrors, FormAnswers, Item, ItemKind, OTHERS};

use super::{ParticipantState, QUESTIONNAIRE_FIELD};

/// Text made safe for HTML content and attribute values (the report's escaping, one place).
use crate::report::markup::escape as esc;

const STYLE: &str = "body{font-family:system-ui,sans-serif;max-width:46rem;margin:1.5rem auto;padding:0 1rem;font-size:1.15rem;line-height:1.45}\
fieldset{border:1px solid #bbb;border-radius:.4rem;margin:0 0 1rem;padding:.6rem 1rem}\
fieldset.invalid{border:2px solid #b00020}legend{font-weight:600}\
label{display:inline-block;margin:.25rem 1rem .25rem 0;min-height:2.2rem}\
input[type=radio],input[type=checkbox]{transform:scale(1.4);margin-right:.5rem}\
.error{color:#b00020;font-weight:600}.saved{color:#1b5e20}\
button{font-size:1.2rem;padding:.6rem 2rem}textarea{width:100%;min-height:5rem;font-size:1rem}\
table{border-collapse:collapse}td,th{padding:.2rem .8rem;text-align:left;border-bottom:1px solid #ddd}";

fn page(title: &str, head_extra: &str, body: &str) -> String {
    format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
<meta name=\"viewport\" content=\"width=device-width,initial-scale=1\">{head_extra}\
<title>{}</title><style>{STYLE}</style></head><body>{body}</body></html>\n",
        esc(title)
    )
}

pub(super) fn index() -> String {
    page(
        "Fencing",
        "",
        "<h1>Fencing</h1><p>The study session's server. The participant's page and the experimenter's console have the addresses printed when the session started.</p>",
    )
}

pub(super) fn not_found() -> String {
    page("Not found", "", "<h1>Not found</h1>")
}

/// A page with a heading and a message (`html` is trusted markup).
pub(super) fn message(title: &str, html: &str) -> String {
    page(title, "", &format!("<h1>{}</h1><p>{html}</p>", esc(title)))
}

fn submitted<'a>(form: Option<&'a FormAnswers>, field: &str) -> &'a [String] {
    form.and_then(|f| f.get(field)).map_or(&[], Vec::as_slice)
}

fn item_html(item: &Item, errors: Option<&AnswerErrors>, form: Option<&FormAnswers>) -> String {
    let other_field = format!("{}.other", item.id);
    let item_errors: Vec<&str> = errors
        .map(|e| {
            e.0.iter()
                .filter(|e| e.field == item.id || e.field == other_field)
                .map(|e| e.reason.as_str())
                .collect()
        })
        .unwrap_or_default();
    let given = submitted(form, &item.id);
    let checked = |v: &str| {
        if given.iter().any(|g| g == v) {
            " checked"
        } else {
            ""
        }
    };
    let name = esc(&item.id);
    let mut h = String::new();
    let _ = write!(
        h,
        "<fieldset id=\"item-{name}\" data-item=\"{name}\"{}><legend>{}{}</legend>",
        if item_errors.is_empty() {
            ""
        } else {
            " class=\"invalid\""
        },
        esc(&item.prompt),
        if item.required {
            ""
        } else {
            " <small>(optional)</small>"
        }
    );
    match &item.kind {
        ItemKind::Likert { points, anchors } => {
            for p in 1..=*points {
                let v = p.to_string();
                let anchor = anchors
                    .iter()
                    .find(|(a, _)| *a == p)
                    .map(|(_, l)| format!(" {}", esc(l)))
                    .unwrap_or_default();
                let _ = write!(
                    h,
                    "<label><input type=\"radio\" name=\"{name}\" value=\"{v}\"{}>{v}{anchor}</label>",
                    checked(&v)
                );
            }
        }
        ItemKind::Choice { options } => {
            for o in options {
                let _ = write!(
                    h,
                    "<label><input type=\"radio\" name=\"{name}\" value=\"{}\"{}>{}</label>",
                    esc(&o.value),
                    checked(&o.value),
                    esc(&o.label)
                );
            }
        }
        ItemKind::Checklist { options, other, .. } => {
            for o in options {
                let _ = write!(
                    h,
                    "<label><input type=\"checkbox\" name=\"{name}\" value=\"{}\"{}>{}</label>",
                    esc(&o.value),
                    checked(&o.value),
                    esc(&o.label)
                );
            }
            if *other {
                let text = submitted(form, &other_field)
                    .first()
                    .cloned()
                    .unwrap_or_default();
                let _ = write!(
                    h,
                    "<label><input type=\"checkbox\" name=\"{name}\" value=\"{OTHERS}\"{}>Others:</label> \
<input type=\"text\" name=\"{}\" value=\"{}\" maxlength=\"{}\">",
                    checked(OTHERS),
                    esc(&other_field),
                    esc(&text),
                    crate::questionnaire::MAX_TEXT_CHARS
                );
            }
        }
        ItemKind::Number { min, max, step, unit } => {
            let text = given.first().cloned().unwrap_or_default();
            let _ = write!(
                h,
                "<input type=\"number\" name=\"{name}\" min=\"{min}\" max=\"{max}\" step=\"{step}\" value=\"{}\" inputmode=\"decimal\"> {}",
                esc(&text),
                esc(unit)
            );
        }
        ItemKind::Text { max_chars } => {
            let text = given.first().cloned().unwrap_or_default();
            let _ = write!(
                h,
                "<textarea name=\"{name}\" maxlength=\"{max_chars}\">{}</textarea>",
                esc(&text)
            );
        }
    }
    for e in item_errors {
        let _ = write!(h, "<p class=\"error\">{}</p>", esc(e));
    }
    h.push_str("</fieldset>");
    h
}

/// The participant's page: the awaited questionnaire, or a wait or thank-you message.
pub(super) fn participant(
    key: &str,
    state: &ParticipantState,
    errors: Option<&AnswerErrors>,
    form: Option<&FormAnswers>,
) -> String {
    match state {
        ParticipantState::Waiting => page(
            "Please wait",
            "<meta http-equiv=\"refresh\" content=\"2\">",
            "<h1 id=\"waiting\">Thank you</h1><p>Please wait: the experimenter will tell you what comes next. This page changes by itself.</p>",
        ),
        ParticipantState::Ended => page(
            "Thank you",
            "",
            "<h1 id=\"ended\">Thank you</h1><p>The session is over. Thank you for taking part.</p>",
        ),
        ParticipantState::Questionnaire(a) => {
            let q = &a.questionnaire;
            let mut body = format!(
                "<h1>{}</h1><p>{}</p>",
                esc(&q.title),
                esc(&q.instructions)
            );
            if let Some(e) = errors {
                let _ = write!(
                    body,
                    "<p class=\"error\" id=\"errors\">{} answer(s) need another look; see the marked questions.</p>",
                    e.0.len()
                );
                // Problems with fields that are not items (a tampered form) are named here.
                for e in e.0.iter().filter(|e| {
                    !q.items
                        .iter()
                        .any(|i| e.field == i.id || e.field == format!("{}.other", i.id))
                }) {
                    let _ = write!(body, "<p class=\"error\">{}</p>", esc(&e.to_string()));
                }
            }
            let _ = write!(
                body,
                "<form method=\"post\" action=\"/p/{}/\" id=\"answers\"><input type=\"hidden\" name=\"{QUESTIONNAIRE_FIELD}\" value=\"{}\">",
                esc(key),
                esc(&q.id)
            );
            for item in &q.items {
                body.push_str(&item_html(item, errors, form));
            }
            body.push_str("<button type=\"submit\" id=\"submit\">Submit</button></form>");
            page(&q.title, "", &body)
        }
    }
}

/// The experimenter's console: the session's state over server-sent events, and its controls.
pub(super) fn console(token: &str) -> String {
    let token_js = serde_json::to_string(token).unwrap_or_else(|_| "\"\"".into());
    let body = format!(
        r#"<h1>Fencing — experimenter</h1>
<p id="connection">connecting…</p>
<table>
<tr><th>Participant</th><td id="participant"></td></tr>
<tr><th>Protocol</th><td id="protocol"></td></tr>
<tr><th>State</th><td id="state"></td></tr>
<tr><th>Step</th><td id="step"></td></tr>
<tr><th>Progress</th><td id="progress"></td></tr>
<tr><th>Awaiting</th><td id="awaiting"></td></tr>
<tr><th>Game</th><td id="game"></td></tr>
<tr><th>Heart rate</th><td id="heart"></td></tr>
<tr><th>Timing</th><td id="timing"></td></tr>
<tr><th>Last game</th><td id="last"></td></tr>
</table>
<p>
<button data-command="start">Start</button>
<button data-command="pause">Pause</button>
<button data-command="resume">Resume</button>
<button data-command="repeat_game" data-ask="Why repeat the last game?">Repeat last game</button>
<button data-command="abort" data-ask="Why abort the session?">Abort</button>
<button data-command="note" data-ask="Note for the record:">Add note</button>
</p>
<p id="result"></p>
<h2>Events</h2><pre id="events"></pre>
<script>
const token = {token_js};
const q = '?token=' + encodeURIComponent(token);
const $ = id => document.getElementById(id);
function show(s) {{
  const v = s.session, g = s.game;
  $('participant').textContent = v.participant;
  $('protocol').textContent = v.protocol;
  $('state').textContent = v.state + (v.reason ? ' (' + v.reason + ')' : '');
  $('step').textContent = v.step || '—';
  $('progress').textContent = v.steps_done + ' / ' + v.steps_total + ' steps, ' + v.games_completed + ' games recorded';
  $('awaiting').textContent = v.awaiting || '—';
  $('game').textContent = g.in_game ? ('tick ' + g.round_tick + ' / ' + g.round_ticks + ', score ' + g.score + (g.paused ? ', PAUSED' : '') + (g.arm_holding ? ', arm holding' : '')) : 'not playing';
  $('heart').textContent = v.heart_rate_bpm == null ? '—' : v.heart_rate_bpm + ' bpm';
  $('timing').textContent = 'late ticks ' + g.late_ticks + ', max lateness ' + (g.max_lateness_ns / 1e6).toFixed(2) + ' ms, last tick ' + (g.last_compute_ns / 1e3).toFixed(0) + ' µs';
  $('last').textContent = v.last_game ? v.last_game[0] + ': ' + v.last_game[1] : '—';
  $('events').textContent = v.recent_events.join('\n');
}}
const events = new EventSource('/console/events' + q);
events.addEventListener('state', e => {{ $('connection').textContent = 'live'; show(JSON.parse(e.data)); }});
events.onerror = () => {{ $('connection').textContent = 'connection lost; retrying…'; }};
for (const b of document.querySelectorAll('button[data-command]')) {{
  b.addEventListener('click', async () => {{
    const body = {{ command: b.dataset.command }};
    if (b.dataset.ask) {{
      const answer = prompt(b.dataset.ask);
      if (answer === null || answer.trim() === '') return;
      body[b.dataset.command === 'note' ? 'text' : 'reason'] = answer;
    }}
    const r = await fetch('/console/api/command' + q, {{ method: 'POST', headers: {{ 'content-type': 'application/json' }}, body: JSON.stringify(body) }});
    $('result').textContent = b.dataset.command + ': ' + (r.ok ? 'sent' : 'refused (' + r.status + ') ' + await r.text());
  }});
}}
</script>"#
    );
    page("Fencing — experimenter", "", &body)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::questionnaire::QuestionnaireKind;
    use crate::session::SessionHistory;
    use crate::web::Awaited;

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            esc(r#"<a href="x">&'"#),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }

    #[test]
    fn a_refused_form_keeps_the_answers_and_marks_the_items() {
        let q = QuestionnaireKind::Tam.build("section-1", &[1]);
        let first = q.items[0].id.clone();
        let second = q.items[1].id.clone();
        let mut form = FormAnswers::new();
        form.insert(first.clone(), vec!["4".into()]);
        form.insert(second.clone(), vec!["6".into()]);
        let errors = q.validate(&form).unwrap_err();
        let state = ParticipantState::Questionnaire(Awaited {
            questionnaire: q.clone(),
            history: SessionHistory::default(),
        });
        let html = participant("k", &state, Some(&errors), Some(&form));
        assert!(
            html.contains(&format!("name=\"{first}\" value=\"4\" checked")),
            "the valid answer is kept"
        );
        assert!(html.contains(&format!(
            "id=\"item-{second}\" data-item=\"{second}\" class=\"invalid\""
        )));
        assert!(html.contains("not on the 5-point scale"));
        assert!(
            !html.contains(" required"),
            "the server, not the browser, judges answers"
        );
    }
}
