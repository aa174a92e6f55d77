//! How long work shows where it is, and the log, both on stderr.
//!
//! - **Progress** ([`Progress`]): on a terminal, and when the command prints no JSON, an
//!   indicatif bar with the count, the rate and the time left; otherwise no bar, and one log line
//!   per stage (the stage's name, then its count and time when it ends), so that a log file or a
//!   CI log gets a readable line per stage instead of carriage returns.
//! - **The log** ([`init_logging`]): `tracing` events from every crate of the workspace, written
//!   to stderr with their time, level by `RUST_LOG` (e.g. `RUST_LOG=fencing_study=debug`) or
//!   else by the command's `-v` (info by default, `-v` debug, `-vv` trace); other crates log at
//!   warn. A line logged while a bar is shown is written above the bar (the bar is suspended for
//!   it), so neither garbles the other. A lab can keep a session's log beside its data with
//!   `fencing session … 2> session.log`.
//!
//! Nothing here is on the tick's path: bars and log lines come from the commands' own threads.

use std::io::{IsTerminal, Write};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Every bar is drawn through this, so that log lines can be written above the bars.
static BARS: OnceLock<MultiProgress> = OnceLock::new();

fn bars() -> &'static MultiProgress {
    BARS.get_or_init(|| MultiProgress::with_draw_target(ProgressDrawTarget::stderr()))
}

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Display {
    /// A bar on the terminal.
    Bar,
    /// A log line per stage.
    Lines,
}

impl Display {
    /// A bar when stderr is a terminal and the command prints no JSON (`json`); lines otherwise.
    pub fn for_command(json: bool) -> Self {
        if !json && std::io::stderr().is_terminal() {
            Display::Bar
        } else {
            Display::Lines
        }
    }
}

/// The progress of one long piece of work, counted in `unit`s (games, candidates, steps).
pub struct Progress {
    bar: Option<ProgressBar>,
    what: String,
    unit: &'static str,
    total: u64,
    stage: std::sync::Mutex<(String, u64, Instant)>,
    start: Instant,
}

impl Progress {
    /// Start showing the progress of `what` (`training`, `simulate`), `total` `unit`s in all.
    pub fn new(what: &str, unit: &'static str, total: u64, display: Display) -> Self {
        let bar = (display == Display::Bar).then(|| {
            let bar = bars().add(ProgressBar::new(total));
            bar.set_style(
                ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg}  {per_sec}  elapsed {elapsed}  eta {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("#>."),
            );
            bar.set_prefix(what.to_owned());
            bar.enable_steady_tick(Duration::from_millis(250));
            bar
        });
        tracing::info!(target: "fencing", "{what}: {total} {unit}");
        Self { bar, what: what.to_owned(), unit, total, stage: std::sync::Mutex::new((String::new(), 0, Instant::now())), start: Instant::now() }
    }

    /// `n` more done (resumed work counts too).
    pub fn inc(&self, n: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(n);
        }
        self.lock().1 += n;
    }

    /// The work has moved on to `stage`: the bar's message, or a log line (the stage before it
    /// ends with its count and time).
    pub fn stage(&self, stage: &str) {
        let mut s = self.lock();
        if s.0 == stage {
            return;
        }
        if !s.0.is_empty() {
            tracing::info!(target: "fencing", "{}: {} done, {} {} in {:.1} s", self.what, s.0, s.1, self.unit, s.2.elapsed().as_secs_f64());
        }
        *s = (stage.to_owned(), 0, Instant::now());
        if stage.is_empty() {
            return;
        }
        if let Some(bar) = &self.bar {
            bar.set_message(stage.to_owned());
        } else {
            tracing::info!(target: "fencing", "{}: {stage}", self.what);
        }
    }

    /// Done: the bar is cleared and the whole is logged.
    pub fn finish(&self) {
        self.stage("");
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
            bars().remove(bar);
        }
        let done = self.bar.as_ref().map_or(self.total, ProgressBar::position);
        tracing::info!(target: "fencing", "{}: finished, {done} of {} {} in {:.1} s", self.what, self.total, self.unit, self.start.elapsed().as_secs_f64());
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, (String, u64, Instant)> {
        self.stage.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            if !bar.is_finished() {
                bar.abandon();
            }
        }
    }
}

/// The log's writer: stderr, with the bars lifted off while a line is written.
#[derive(Clone, Copy)]
struct AboveBars;

impl Write for AboveBars {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        // The formatter writes each event in one call, so a line is never split by a bar.
        bars().suspend(|| std::io::stderr().lock().write_all(buf))?;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        std::io::stderr().flush()
    }
}

/// The default filter for `-v` given `verbosity` times: the workspace's crates at info, debug
/// or trace, everything else at warn.
pub fn default_filter(verbosity: u8) -> String {
    let level = match verbosity {
        0 => "info",
        1 => "debug",
        _ => "trace",
    };
    let ours = ["fencing", "fencing_runtime", "fencing_study", "fencing_training", "fencing_policies", "fencing_tracking", "fencing_game", "fencing_audio"];
    std::iter::once("warn".to_owned()).chain(ours.iter().map(|c| format!("{c}={level}"))).collect::<Vec<_>>().join(",")
}

/// Install the log (once per process; later calls do nothing): `RUST_LOG` if set, else
/// [`default_filter`]`(verbosity)`. A `RUST_LOG` that does not parse is said, and the default
/// used.
pub fn init_logging(verbosity: u8) {
    use tracing_subscriber::EnvFilter;
    let (filter, bad) = match std::env::var("RUST_LOG") {
        Ok(s) if !s.trim().is_empty() => match EnvFilter::try_new(&s) {
            Ok(f) => (f, None),
            Err(e) => (EnvFilter::new(default_filter(verbosity)), Some(format!("RUST_LOG={s:?} is not a filter ({e}); logging at the default"))),
        },
        _ => (EnvFilter::new(default_filter(verbosity)), None),
    };
    let installed = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(|| AboveBars)
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .try_init()
        .is_ok();
    if let (true, Some(why)) = (installed, bad) {
        tracing::warn!(target: "fencing", "{why}");
    }
}
