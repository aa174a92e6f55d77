//! The lab: what a researcher runs around the games.
//!
//! - [`protocol`]: study protocols as TOML (baselines, familiarisation, practice, sections of
//!   games against one policy each, questionnaires), checked against the policy library before
//!   anything starts, with counterbalancing across participants.
//! - [`questionnaire`]: the questionnaires of the seed (adjective checklist, pairwise
//!   comparisons, modified TAM, short questions) and the validation of every answer.
//! - [`heart_rate`]: the 0x2A37 parser, heart-rate samples, a simulated sensor.
//! - [`store`]: the SQLite store (WAL, migrations) that loses nothing completed.
//! - [`session`]: the session runner, the [`session::GamePlayer`] trait the runtime implements,
//!   the experimenter's commands and the synthetic participant of testing mode.
//! - [`scripted_game`]: a kinematic stand-in for the game loop (a [`session::GamePlayer`]) for
//!   the session tests and the report's benchmark.
//! - [`export`]: long-format CSV for pandas, R and DuckDB.
//! - [`stats`]: the statistics core.
//!
//! - [`web`]: the participant's questionnaire page and the experimenter's console (axum), a
//!   layer over [`questionnaire`] and [`session`].
//!
//! It never depends on the runtime: it defines a trait for playing a game and the runtime
//! implements it.

pub mod clock;
pub mod export;
pub mod heart_rate;
pub mod participant;
pub mod protocol;
pub mod questionnaire;
pub mod report;
pub mod scripted_game;
pub mod session;
pub mod stats;
pub mod store;
pub mod synthetic;
pub mod web;
