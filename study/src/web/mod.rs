//! The questionnaire page and the experimenter's console: a local web server (axum).
//!
//! One server serves one session. It runs on a thread of its own with a single-threaded tokio
//! runtime, so the session runner stays plain blocking code; the two meet through channels:
//!
//! - The participant's page (`/p/<key>/`, the key random per session) shows the questionnaire
//!   the runner awaits, one at a time, and posts the answers. The runner validates and stores
//!   them ([`SessionRunner::submit_answers`](crate::session::SessionRunner::submit_answers), the
//!   one validating door) and only then does the page say they were saved; a refused form comes
//!   back with every problem named beside its item. The page sees nothing but the questionnaire
//!   awaited now and this participant's own scores: no other session, no stored data.
//! - The same flow as JSON (`/p/<key>/api/questionnaire`, `/p/<key>/api/answers`), which the
//!   synthetic participant of testing mode uses ([`client`]), so tests go through HTTP too.
//! - The experimenter's console (`/console?token=…`, the token random per session and printed
//!   at start) shows the session and the live game through server-sent events and sends the
//!   session commands (start, pause, resume, repeat a game, abort, note).
//!
//! Bound to 127.0.0.1 by default: the tablet and the console are on the lab's machine or
//! reach it through a tunnel the lab controls; nothing here is meant for an open network.

pub mod client;
mod pages;

use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use rand::Rng;
use serde::{Deserialize, Serialize};
use tokio::sync::oneshot;

use crate::questionnaire::{AnswerErrors, FormAnswers, Questionnaire};
use crate::session::{
    Checkpoint, Command, CommandSource, ConsoleClosed, GaugeReading, Respondent, SessionHistory,
    SessionLive, SessionView,
};

/// The form field that names the questionnaire a page posts (not an item).
const QUESTIONNAIRE_FIELD: &str = "_questionnaire";
/// How often the console's event stream looks for a change.
const EVENT_PERIOD: Duration = Duration::from_millis(200);
/// How long a paused or not-yet-started session waits for a command before looking again.
const COMMAND_WAIT: Duration = Duration::from_millis(100);
/// The largest request body the server reads, bytes: a questionnaire's answers, open answers
/// included, are a few kilobytes.
const BODY_LIMIT: usize = 256 * 1024;
/// How long a client may take to send a request's body.
const BODY_DEADLINE: Duration = Duration::from_secs(10);

/// A request body read under [`BODY_LIMIT`] and [`BODY_DEADLINE`]: a client that declares a
/// longer body is refused before any of it is read (413), one that sends more than it declared
/// or goes over the limit is refused as it crosses it (413), one that trickles its body is cut
/// off at the deadline (408). Found by the hostile-client test: with axum's `Bytes` a declared
/// 8 MB body held its handler waiting for the bytes, without an answer, as long as the client
/// liked.
struct LimitedBody(Bytes);

impl<S: Send + Sync> axum::extract::FromRequest<S> for LimitedBody {
    type Rejection = Response;

    async fn from_request(req: axum::extract::Request, _: &S) -> Result<Self, Response> {
        let too_large = || (StatusCode::PAYLOAD_TOO_LARGE, format!("a request body is at most {BODY_LIMIT} bytes")).into_response();
        // A Content-Length that is not a number is the client's error, not "no length".
        let declared = match req.headers().get(header::CONTENT_LENGTH) {
            None => None,
            Some(v) => match v.to_str().ok().and_then(|v| v.trim().parse::<u64>().ok()) {
                Some(n) => Some(n),
                None => return Err((StatusCode::BAD_REQUEST, "the Content-Length header is not a number").into_response()),
            },
        };
        if declared.is_some_and(|n| n > BODY_LIMIT as u64) {
            return Err(too_large());
        }
        match tokio::time::timeout(BODY_DEADLINE, axum::body::to_bytes(req.into_body(), BODY_LIMIT)).await {
            Ok(Ok(bytes)) => Ok(LimitedBody(bytes)),
            Ok(Err(_)) => Err(too_large()),
            Err(_) => Err((StatusCode::REQUEST_TIMEOUT, "the request body came too slowly").into_response()),
        }
    }
}

/// The server could not start or stop.
#[derive(Debug, thiserror::Error)]
pub enum WebError {
    /// The address could not be bound.
    #[error("web console: cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// The server's runtime failed.
    #[error("web console: {0}")]
    Runtime(String),
}

/// What became of a submission.
#[derive(Debug, Clone, PartialEq)]
pub enum SubmitOutcome {
    /// Validated and stored.
    Stored,
    /// Refused, nothing stored.
    Refused(AnswerErrors),
    /// No such questionnaire is awaited now (already answered, or not yet asked).
    NotAwaited,
    /// The session is over or its runner is gone.
    Closed,
}

enum Submission {
    Form {
        questionnaire_id: String,
        form: FormAnswers,
        reply: oneshot::Sender<SubmitOutcome>,
    },
    /// Stop waiting for answers (the experimenter aborted).
    Cancel,
}

/// The questionnaire on the participant's page now.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Awaited {
    /// The questionnaire.
    pub questionnaire: Questionnaire,
    /// The participant's own games so far.
    pub history: SessionHistory,
}

/// What the participant API says is happening.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "state", rename_all = "snake_case")]
pub enum ParticipantState {
    /// Nothing to answer now.
    Waiting,
    /// A questionnaire to answer.
    Questionnaire(Awaited),
    /// The session is over.
    Ended,
}

/// A submission through the JSON API.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AnswerSubmission {
    /// The questionnaire answered.
    pub questionnaire_id: String,
    /// Item id → the submitted strings.
    pub answers: FormAnswers,
}

/// The console's snapshot: the runner's view and the loop's gauges.
#[derive(Debug, Clone, Serialize)]
pub struct ConsoleState {
    /// The session.
    pub session: SessionView,
    /// The game being played.
    pub game: GaugeReading,
}

struct Shared {
    token: String,
    participant_key: String,
    live: Arc<SessionLive>,
    awaited: Mutex<Option<Awaited>>,
    forms: mpsc::Sender<Submission>,
    commands: mpsc::Sender<Command>,
    ended: AtomicBool,
    stopping: AtomicBool,
}

impl Shared {
    fn awaited(&self) -> Option<Awaited> {
        self.awaited
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    fn set_awaited(&self, a: Option<Awaited>) {
        *self.awaited.lock().unwrap_or_else(|e| e.into_inner()) = a;
    }

    fn participant_state(&self) -> ParticipantState {
        match self.awaited() {
            Some(a) => ParticipantState::Questionnaire(a),
            None if self.ended.load(Ordering::Acquire) => ParticipantState::Ended,
            None => ParticipantState::Waiting,
        }
    }

    async fn submit(&self, questionnaire_id: String, form: FormAnswers) -> SubmitOutcome {
        if self
            .awaited()
            .is_none_or(|a| a.questionnaire.id != questionnaire_id)
        {
            return SubmitOutcome::NotAwaited;
        }
        let (reply, outcome) = oneshot::channel();
        let sent = self.forms.send(Submission::Form {
            questionnaire_id,
            form,
            reply,
        });
        if sent.is_err() {
            return SubmitOutcome::Closed;
        }
        outcome.await.unwrap_or(SubmitOutcome::Closed)
    }

    fn console_state(&self) -> ConsoleState {
        ConsoleState {
            session: self.live.view(),
            game: self.live.gauges.read(),
        }
    }

    fn authorised(&self, parts: &axum::http::request::Parts) -> bool {
        let from_query = parts.uri.query().and_then(|q| {
            form_urlencoded::parse(q.as_bytes())
                .find(|(k, _)| k == "token")
                .map(|(_, v)| v.into_owned())
        });
        let bearer = parts
            .headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .map(str::to_owned);
        let given = from_query.or(bearer).unwrap_or_default();
        constant_time_eq(given.as_bytes(), self.token.as_bytes())
    }
}

/// Proof that a request carries the experimenter's token (`?token=` or `Authorization:
/// Bearer`); every console route takes one, so none can forget the check.
struct Experimenter;

impl axum::extract::FromRequestParts<AppState> for Experimenter {
    type Rejection = Response;

    async fn from_request_parts(
        parts: &mut axum::http::request::Parts,
        s: &AppState,
    ) -> Result<Self, Self::Rejection> {
        if s.authorised(parts) {
            Ok(Experimenter)
        } else {
            Err(unauthorised())
        }
    }
}

/// Compare secrets without leaking where they differ through timing.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn random_hex(bytes: usize) -> String {
    let mut rng = rand::rng();
    (0..bytes)
        .map(|_| format!("{:02x}", rng.random::<u8>()))
        .collect()
}

/// The running server of one session.
pub struct WebConsole {
    addr: SocketAddr,
    shared: Arc<Shared>,
    stop: Option<oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<Result<(), String>>>,
}

impl WebConsole {
    /// Listen on `bind` (port 0: any free port) and serve the session whose live state is
    /// `live`. Returns the server, the [`Respondent`] the runner asks for answers (it asks
    /// `attacker` who holds the bat) and the [`CommandSource`] of the console's commands
    /// (with `autostart`, the session starts without waiting for the console's start).
    pub fn start(
        bind: SocketAddr,
        live: Arc<SessionLive>,
        attacker: Box<dyn Respondent>,
        autostart: bool,
    ) -> Result<(WebConsole, WebRespondent, WebCommands), WebError> {
        let listener = std::net::TcpListener::bind(bind)
            .map_err(|source| WebError::Bind { addr: bind, source })?;
        listener
            .set_nonblocking(true)
            .map_err(|source| WebError::Bind { addr: bind, source })?;
        let addr = listener
            .local_addr()
            .map_err(|source| WebError::Bind { addr: bind, source })?;
        let (forms_tx, forms_rx) = mpsc::channel();
        let (commands_tx, commands_rx) = mpsc::channel();
        let shared = Arc::new(Shared {
            token: random_hex(16),
            participant_key: random_hex(12),
            live,
            awaited: Mutex::new(None),
            forms: forms_tx,
            commands: commands_tx,
            ended: AtomicBool::new(false),
            stopping: AtomicBool::new(false),
        });
        let router = router(shared.clone());
        let (stop_tx, stop_rx) = oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("web-console".into())
            .spawn(move || -> Result<(), String> {
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()
                    .map_err(|e| e.to_string())?;
                rt.block_on(async move {
                    let listener =
                        tokio::net::TcpListener::from_std(listener).map_err(|e| e.to_string())?;
                    axum::serve(listener, router)
                        .with_graceful_shutdown(async {
                            let _ = stop_rx.await;
                        })
                        .await
                        .map_err(|e| e.to_string())
                })
            })
            .map_err(|e| WebError::Runtime(format!("cannot start the server thread: {e}")))?;
        let respondent = WebRespondent {
            shared: shared.clone(),
            forms: forms_rx,
            attacker,
            pending: None,
        };
        let commands = WebCommands {
            commands: commands_rx,
            autostart,
            started: false,
        };
        Ok((
            WebConsole {
                addr,
                shared,
                stop: Some(stop_tx),
                thread: Some(thread),
            },
            respondent,
            commands,
        ))
    }

    /// Where the server listens.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The experimenter's token.
    pub fn token(&self) -> &str {
        &self.shared.token
    }

    /// The participant's page.
    pub fn participant_url(&self) -> String {
        format!("http://{}/p/{}/", self.addr, self.shared.participant_key)
    }

    /// The experimenter's console, token included.
    pub fn console_url(&self) -> String {
        format!("http://{}/console?token={}", self.addr, self.shared.token)
    }

    /// A handle that aborts the session from another thread (a synthetic participant that
    /// failed, a test whose client broke), so that nothing waits for ever on answers or a Start
    /// that will not come.
    pub fn aborter(&self) -> SessionAborter {
        SessionAborter(self.shared.clone())
    }

    /// The session is over: the participant's page says so.
    pub fn session_ended(&self) {
        self.shared.ended.store(true, Ordering::Release);
    }

    /// Stop serving (open event streams end first).
    pub fn stop(mut self) -> Result<(), WebError> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> Result<(), WebError> {
        self.shared.ended.store(true, Ordering::Release);
        self.shared.stopping.store(true, Ordering::Release);
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(Err(e))) => Err(WebError::Runtime(e)),
            Some(Err(_)) => Err(WebError::Runtime("the server thread panicked".into())),
            _ => Ok(()),
        }
    }
}

impl Drop for WebConsole {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}

/// Aborts the session, as the console's Abort does; see [`WebConsole::aborter`].
#[derive(Clone)]
pub struct SessionAborter(Arc<Shared>);

impl SessionAborter {
    /// Abort with `reason` (recorded with the session).
    pub fn abort(&self, reason: &str) {
        let _ = self.0.commands.send(Command::Abort { reason: reason.to_owned() });
        let _ = self.0.forms.send(Submission::Cancel);
    }
}

/// The runner's side of the participant's page: each questionnaire goes up on the page and the
/// runner waits for a submission; refused answers are asked for again.
pub struct WebRespondent {
    shared: Arc<Shared>,
    forms: mpsc::Receiver<Submission>,
    attacker: Box<dyn Respondent>,
    pending: Option<oneshot::Sender<SubmitOutcome>>,
}

impl WebRespondent {
    fn reply(&mut self, outcome: SubmitOutcome) {
        if let Some(tx) = self.pending.take() {
            let _ = tx.send(outcome);
        }
    }
}

impl Respondent for WebRespondent {
    fn attacker(&mut self, section: Option<usize>, game_index: u32) -> String {
        self.attacker.attacker(section, game_index)
    }

    fn answer(&mut self, q: &Questionnaire, history: &SessionHistory) -> Option<FormAnswers> {
        self.reply(SubmitOutcome::NotAwaited);
        self.shared.set_awaited(Some(Awaited {
            questionnaire: q.clone(),
            history: history.clone(),
        }));
        loop {
            match self.forms.recv() {
                Ok(Submission::Form {
                    questionnaire_id,
                    form,
                    reply,
                }) => {
                    if questionnaire_id == q.id {
                        self.pending = Some(reply);
                        return Some(form);
                    }
                    let _ = reply.send(SubmitOutcome::NotAwaited);
                }
                Ok(Submission::Cancel) | Err(_) => {
                    self.shared.set_awaited(None);
                    return None;
                }
            }
        }
    }

    fn answers_stored(&mut self, _q: &Questionnaire) {
        self.shared.set_awaited(None);
        self.reply(SubmitOutcome::Stored);
    }

    fn answers_refused(&mut self, _q: &Questionnaire, errors: &AnswerErrors) -> bool {
        self.reply(SubmitOutcome::Refused(errors.clone()));
        true
    }
}

impl Drop for WebRespondent {
    fn drop(&mut self) {
        self.shared.set_awaited(None);
        self.reply(SubmitOutcome::Closed);
    }
}

/// The console's commands, as the runner polls them.
pub struct WebCommands {
    commands: mpsc::Receiver<Command>,
    autostart: bool,
    started: bool,
}

impl CommandSource for WebCommands {
    fn poll(&mut self, at: &Checkpoint<'_>) -> Result<Vec<Command>, ConsoleClosed> {
        let mut out = Vec::new();
        if self.autostart && !self.started {
            out.push(Command::Start);
        }
        self.started = true;
        let idle = (!at.started || at.paused) && out.is_empty();
        if idle {
            // Waiting for the experimenter: block a little in real time, so that a session on
            // the simulated clock does not spin.
            match self.commands.recv_timeout(COMMAND_WAIT) {
                Ok(c) => out.push(c),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => return Err(ConsoleClosed),
            }
        }
        loop {
            match self.commands.try_recv() {
                Ok(c) => out.push(c),
                Err(mpsc::TryRecvError::Empty) => return Ok(out),
                Err(mpsc::TryRecvError::Disconnected) if out.is_empty() => {
                    return Err(ConsoleClosed)
                }
                Err(mpsc::TryRecvError::Disconnected) => return Ok(out),
            }
        }
    }
}

type AppState = Arc<Shared>;

fn router(shared: Arc<Shared>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/p/{key}/", get(participant_page).post(participant_post))
        .route("/p/{key}/api/questionnaire", get(participant_api_state))
        .route("/p/{key}/api/answers", post(participant_api_answers))
        .route("/console", get(console_page))
        .route("/console/events", get(console_events))
        .route("/console/api/state", get(console_api_state))
        .route("/console/api/command", post(console_api_command))
        .with_state(shared)
}

async fn index() -> Html<String> {
    Html(pages::index())
}

fn participant_key_ok(s: &Shared, key: &str) -> bool {
    constant_time_eq(key.as_bytes(), s.participant_key.as_bytes())
}

fn not_found() -> Response {
    (StatusCode::NOT_FOUND, Html(pages::not_found())).into_response()
}

async fn participant_page(State(s): State<AppState>, Path(key): Path<String>) -> Response {
    if !participant_key_ok(&s, &key) {
        return not_found();
    }
    Html(pages::participant(&key, &s.participant_state(), None, None)).into_response()
}

/// An HTML form body as [`FormAnswers`]; repeated keys (a checklist's ticks) keep every value.
/// The questionnaire's id is the `_questionnaire` field, if the form has one.
pub fn parse_form(body: &[u8]) -> (Option<String>, FormAnswers) {
    let mut form = FormAnswers::new();
    let mut questionnaire = None;
    for (k, v) in form_urlencoded::parse(body) {
        if k == QUESTIONNAIRE_FIELD {
            questionnaire = Some(v.into_owned());
        } else {
            form.entry(k.into_owned()).or_default().push(v.into_owned());
        }
    }
    (questionnaire, form)
}

async fn participant_post(
    State(s): State<AppState>,
    Path(key): Path<String>,
    LimitedBody(body): LimitedBody,
) -> Response {
    if !participant_key_ok(&s, &key) {
        return not_found();
    }
    let (qid, form) = parse_form(&body);
    let Some(qid) = qid else {
        return (
            StatusCode::BAD_REQUEST,
            Html(pages::message(
                "Not a questionnaire",
                "The form did not say which questionnaire it answers.",
            )),
        )
            .into_response();
    };
    match s.submit(qid, form.clone()).await {
        SubmitOutcome::Stored => Redirect::to(&format!("/p/{key}/?saved=1")).into_response(),
        SubmitOutcome::Refused(errors) => (
            StatusCode::UNPROCESSABLE_ENTITY,
            Html(pages::participant(
                &key,
                &s.participant_state(),
                Some(&errors),
                Some(&form),
            )),
        )
            .into_response(),
        SubmitOutcome::NotAwaited => (
            StatusCode::CONFLICT,
            Html(pages::message(
                "This questionnaire is closed",
                &format!(
                    "It has been answered already or is not open yet. <a href=\"/p/{key}/\">Go on</a>."
                ),
            )),
        )
            .into_response(),
        SubmitOutcome::Closed => (
            StatusCode::GONE,
            Html(pages::message(
                "The session is over",
                "Nothing more can be answered.",
            )),
        )
            .into_response(),
    }
}

async fn participant_api_state(State(s): State<AppState>, Path(key): Path<String>) -> Response {
    if !participant_key_ok(&s, &key) {
        return StatusCode::NOT_FOUND.into_response();
    }
    Json(s.participant_state()).into_response()
}

#[derive(Serialize)]
struct ApiOutcome {
    stored: bool,
    errors: Vec<crate::questionnaire::AnswerError>,
    message: String,
}

async fn participant_api_answers(
    State(s): State<AppState>,
    Path(key): Path<String>,
    LimitedBody(body): LimitedBody,
) -> Response {
    if !participant_key_ok(&s, &key) {
        return StatusCode::NOT_FOUND.into_response();
    }
    let submission: AnswerSubmission = match serde_json::from_slice(&body) {
        Ok(v) => v,
        Err(e) => {
            return (
                StatusCode::BAD_REQUEST,
                Json(ApiOutcome {
                    stored: false,
                    errors: Vec::new(),
                    message: format!("body is not an answer submission: {e}"),
                }),
            )
                .into_response()
        }
    };
    let (status, outcome) = match s
        .submit(submission.questionnaire_id.clone(), submission.answers)
        .await
    {
        SubmitOutcome::Stored => (
            StatusCode::OK,
            ApiOutcome {
                stored: true,
                errors: Vec::new(),
                message: "stored".into(),
            },
        ),
        SubmitOutcome::Refused(errors) => (
            StatusCode::UNPROCESSABLE_ENTITY,
            ApiOutcome {
                stored: false,
                message: errors.to_string(),
                errors: errors.0,
            },
        ),
        SubmitOutcome::NotAwaited => (
            StatusCode::CONFLICT,
            ApiOutcome {
                stored: false,
                errors: Vec::new(),
                message: format!(
                    "questionnaire `{}` is not awaited now",
                    submission.questionnaire_id
                ),
            },
        ),
        SubmitOutcome::Closed => (
            StatusCode::GONE,
            ApiOutcome {
                stored: false,
                errors: Vec::new(),
                message: "the session is over".into(),
            },
        ),
    };
    (status, Json(outcome)).into_response()
}

fn unauthorised() -> Response {
    (
        StatusCode::UNAUTHORIZED,
        Html(pages::message(
            "Token needed",
            "The experimenter's console needs the token printed when the session started.",
        )),
    )
        .into_response()
}

async fn console_page(State(s): State<AppState>, _: Experimenter) -> Response {
    Html(pages::console(&s.token)).into_response()
}

async fn console_api_state(State(s): State<AppState>, _: Experimenter) -> Response {
    Json(s.console_state()).into_response()
}

async fn console_events(State(s): State<AppState>, _: Experimenter) -> Response {
    let stream = futures_util::stream::unfold((s, None::<String>), |(s, last)| async move {
        let mut first = last.is_none();
        loop {
            if s.stopping.load(Ordering::Acquire) {
                return None;
            }
            if !first {
                tokio::time::sleep(EVENT_PERIOD).await;
            }
            first = false;
            let json = serde_json::to_string(&s.console_state()).unwrap_or_default();
            if last.as_deref() != Some(json.as_str()) {
                let event = Event::default().event("state").data(json.clone());
                return Some((Ok::<_, Infallible>(event), (s, Some(json))));
            }
        }
    });
    Sse::new(stream)
        .keep_alive(KeepAlive::default())
        .into_response()
}

async fn console_api_command(
    State(s): State<AppState>,
    _: Experimenter,
    LimitedBody(body): LimitedBody,
) -> Response {
    let command: Command = match serde_json::from_slice(&body) {
        Ok(c) => c,
        Err(e) => {
            return (
                StatusCode::BAD_REQUEST,
                format!("not a command ({e}); expected e.g. {{\"command\":\"pause\"}} or {{\"command\":\"abort\",\"reason\":\"…\"}}"),
            )
                .into_response()
        }
    };
    let abort = matches!(command, Command::Abort { .. });
    if s.commands.send(command).is_err() {
        return (StatusCode::GONE, "the session is over").into_response();
    }
    if abort {
        // The runner may be waiting for answers; stop the wait so the abort is seen now.
        let _ = s.forms.send(Submission::Cancel);
    }
    StatusCode::ACCEPTED.into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_keep_repeated_keys_and_take_out_the_questionnaire_field() {
        let (q, form) = parse_form(
            b"_questionnaire=section-1%2Fadjective-checklist&adj=fun&adj=exciting&adj.other=&x=1+2",
        );
        assert_eq!(q.as_deref(), Some("section-1/adjective-checklist"));
        assert_eq!(form["adj"], vec!["fun", "exciting"]);
        assert_eq!(form["adj.other"], vec![""]);
        assert_eq!(form["x"], vec!["1 2"]);
        assert!(!form.contains_key(QUESTIONNAIRE_FIELD));
    }

    #[test]
    fn tokens_compare_whole() {
        assert!(constant_time_eq(b"abc", b"abc"));
        assert!(!constant_time_eq(b"abc", b"abd"));
        assert!(!constant_time_eq(b"abc", b"ab"));
        assert!(!constant_time_eq(b"", b"a"));
        let t = random_hex(16);
        assert_eq!(t.len(), 32);
        assert_ne!(t, random_hex(16), "tokens are random");
    }
}
