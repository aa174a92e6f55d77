//! Where the session stands right now, for the experimenter's console.
//!
//! Two parts with two writers. [`LiveGauges`] are written by the game loop on every tick, so
//! they are atomics: a store per field, no lock, no allocation, nothing a reader can hold up.
//! [`SessionView`] is written by the runner between steps (it holds strings), behind a mutex
//! that nobody holds for longer than a clone. The console reads both a few times a second.

use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use serde::Serialize;

/// Figures of the game being played, written by the loop each tick.
#[derive(Debug, Default)]
pub struct LiveGauges {
    in_game: AtomicBool,
    round_tick: AtomicU32,
    round_ticks: AtomicU32,
    score: AtomicI64,
    paused: AtomicBool,
    late_ticks: AtomicU32,
    last_lateness_ns: AtomicU64,
    max_lateness_ns: AtomicU64,
    last_compute_ns: AtomicU64,
    arm_holding: AtomicBool,
}

/// A copy of the gauges at one moment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct GaugeReading {
    /// Whether a game is being played.
    pub in_game: bool,
    /// Round tick reached.
    pub round_tick: u32,
    /// Ticks in the round.
    pub round_ticks: u32,
    /// Score so far.
    pub score: i64,
    /// Whether scoring is paused (the arm holds).
    pub paused: bool,
    /// Ticks that started late so far.
    pub late_ticks: u32,
    /// Lateness of the last tick, ns.
    pub last_lateness_ns: u64,
    /// Largest lateness so far, ns.
    pub max_lateness_ns: u64,
    /// Work time of the last tick, ns.
    pub last_compute_ns: u64,
    /// Whether the arm is in its safe hold.
    pub arm_holding: bool,
}

impl LiveGauges {
    /// A game of `round_ticks` ticks begins.
    pub fn begin_game(&self, round_ticks: u32) {
        self.round_ticks.store(round_ticks, Ordering::Relaxed);
        self.round_tick.store(0, Ordering::Relaxed);
        self.score.store(0, Ordering::Relaxed);
        self.late_ticks.store(0, Ordering::Relaxed);
        self.max_lateness_ns.store(0, Ordering::Relaxed);
        self.in_game.store(true, Ordering::Release);
    }

    /// One tick's figures (called from the tick: atomics only).
    #[allow(clippy::too_many_arguments)]
    pub fn tick(
        &self,
        round_tick: u32,
        score: i64,
        paused: bool,
        lateness_ns: u64,
        late: bool,
        compute_ns: u64,
        arm_holding: bool,
    ) {
        self.round_tick.store(round_tick, Ordering::Relaxed);
        self.score.store(score, Ordering::Relaxed);
        self.paused.store(paused, Ordering::Relaxed);
        self.last_lateness_ns.store(lateness_ns, Ordering::Relaxed);
        self.max_lateness_ns
            .fetch_max(lateness_ns, Ordering::Relaxed);
        if late {
            self.late_ticks.fetch_add(1, Ordering::Relaxed);
        }
        self.last_compute_ns.store(compute_ns, Ordering::Relaxed);
        self.arm_holding.store(arm_holding, Ordering::Relaxed);
    }

    /// The game is over.
    pub fn end_game(&self) {
        self.in_game.store(false, Ordering::Release);
    }

    /// The gauges now. Fields are read one by one, so a reading may mix two adjacent ticks.
    pub fn read(&self) -> GaugeReading {
        GaugeReading {
            in_game: self.in_game.load(Ordering::Acquire),
            round_tick: self.round_tick.load(Ordering::Relaxed),
            round_ticks: self.round_ticks.load(Ordering::Relaxed),
            score: self.score.load(Ordering::Relaxed),
            paused: self.paused.load(Ordering::Relaxed),
            late_ticks: self.late_ticks.load(Ordering::Relaxed),
            last_lateness_ns: self.last_lateness_ns.load(Ordering::Relaxed),
            max_lateness_ns: self.max_lateness_ns.load(Ordering::Relaxed),
            last_compute_ns: self.last_compute_ns.load(Ordering::Relaxed),
            arm_holding: self.arm_holding.load(Ordering::Relaxed),
        }
    }
}

/// The session's state as the runner last wrote it.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SessionView {
    /// Session row id, once opened.
    pub session_id: Option<i64>,
    /// Participant id.
    pub participant: String,
    /// Protocol name.
    pub protocol: String,
    /// `waiting_for_start`, `running`, `paused`, `awaiting_answers`, `completed`, `aborted`,
    /// `suspended`.
    pub state: String,
    /// The step being run or next, by key.
    pub step: Option<String>,
    /// Steps done of all steps.
    pub steps_done: usize,
    /// Steps in the plan.
    pub steps_total: usize,
    /// The questionnaire awaited, if any.
    pub awaiting: Option<String>,
    /// Recorded games completed in this run.
    pub games_completed: u32,
    /// The last recorded game: its step key and score.
    pub last_game: Option<(String, i64)>,
    /// The last heart-rate reading, bpm (`None`: none yet, or the sensor dropped out).
    pub heart_rate_bpm: Option<u16>,
    /// Session time, seconds.
    pub session_time_s: f64,
    /// Why the session stopped, if it did.
    pub reason: Option<String>,
    /// The last few events, newest last.
    pub recent_events: Vec<String>,
}

/// How many events the view keeps.
const RECENT_EVENTS: usize = 12;

/// The live state of one session: shared by the runner, the game loop and the console.
#[derive(Debug, Default)]
pub struct SessionLive {
    /// The game loop's figures.
    pub gauges: LiveGauges,
    view: Mutex<SessionView>,
}

impl SessionLive {
    /// A fresh, shareable live state, `opening` until the runner has opened the session.
    pub fn new() -> Arc<Self> {
        let live = Self::default();
        live.update(|v| v.state = "opening".into());
        Arc::new(live)
    }

    /// Change the view.
    pub fn update(&self, f: impl FnOnce(&mut SessionView)) {
        // A poisoned lock means a reader panicked mid-clone; the view is still whole.
        let mut v = self.view.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut v);
    }

    /// Add an event line to the view.
    pub fn event(&self, line: String) {
        self.update(|v| {
            v.recent_events.push(line);
            let excess = v.recent_events.len().saturating_sub(RECENT_EVENTS);
            v.recent_events.drain(..excess);
        });
    }

    /// A copy of the view.
    pub fn view(&self) -> SessionView {
        self.view.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauges_track_a_game() {
        let g = LiveGauges::default();
        g.begin_game(2000);
        g.tick(1, 0, false, 100, false, 50, false);
        g.tick(2, 10, false, 7_000_000, true, 60, false);
        g.tick(3, 10, true, 200, false, 70, true);
        let r = g.read();
        assert!(r.in_game);
        assert_eq!((r.round_tick, r.round_ticks, r.score), (3, 2000, 10));
        assert_eq!(
            (r.late_ticks, r.max_lateness_ns, r.last_lateness_ns),
            (1, 7_000_000, 200)
        );
        assert!(r.paused && r.arm_holding);
        g.end_game();
        assert!(!g.read().in_game);
        g.begin_game(1000);
        assert_eq!(
            g.read().late_ticks,
            0,
            "a new game starts its counts afresh"
        );
    }

    #[test]
    fn the_view_keeps_the_latest_events() {
        let live = SessionLive::new();
        for i in 0..20 {
            live.event(format!("e{i}"));
        }
        let v = live.view();
        assert_eq!(v.recent_events.len(), RECENT_EVENTS);
        assert_eq!(v.recent_events.last().map(String::as_str), Some("e19"));
    }
}
