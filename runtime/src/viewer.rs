//! The live view: a game's recording streamed to a rerun viewer as it is played, beside its
//! `.rrd` file, and the blueprint the viewer opens on.
//!
//! ```text
//! recorder thread ─► rerun batcher ─► MultiSink ─┬─► RrdFileSink ─► FILE.rrd
//!                                                └─► ViewerSink ─► bounded queue (try_send)
//!                                                                    │ full: dropped, counted
//!                                  forwarding thread (one per process) ◄┘
//!                                     └─► rerun's GrpcSink ─► viewer at rerun+http://…/proxy
//! ```
//!
//! rerun's own gRPC sink blocks its caller while it cannot connect (its channel holds 100
//! messages) and, put beside a file sink in rerun's `MultiSink`, would stall the file too; a
//! viewer that goes away mid-game makes it discard silently. So the recording never talks to it
//! directly: [`ViewerSink::send`] only tries to push into a bounded queue and counts what does
//! not fit, and one forwarding thread per process (shared by every game of a session) feeds the
//! gRPC sink and watches its connection, logging when the viewer connects and when it goes
//! away. The tick is two queues away from any of this (see [`crate::recorder`]); the file is
//! written whatever the viewer does.
//!
//! The blueprint ([`blueprint`]) lays the viewer out on the arena in 3D (target, safety line,
//! workspace, both bats, the arm), the score and its events, tracking and the arm's status,
//! lateness and compute time, the interventions, and the text logs. It is sent with every
//! recording, so the `.rrd` files open on the same layout.

use serde::Serialize;

#[cfg(feature = "recording")]
pub use live::{blueprint, Viewer, ViewerSink};
#[cfg(not(feature = "recording"))]
pub use unavailable::Viewer;

/// Where `--viewer` streams when given no address: the rerun viewer's default gRPC port on this
/// machine (`rerun` listens there when started with no arguments).
pub const DEFAULT_VIEWER_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// How a viewer connection went, for the command's report.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ViewerReport {
    /// The viewer's address.
    pub url: String,
    /// Messages handed to the gRPC sink.
    pub forwarded: u64,
    /// Messages dropped: the queue was full (the viewer was slow or not there yet) or the
    /// viewer had gone away.
    pub dropped: u64,
    /// `connecting`, `connected`, `disconnected` or `failed: …` (the connection as last seen).
    pub state: String,
}

/// A build without rerun (`fencing-runtime` without its `recording` feature, as the fuzzer
/// builds it): `--viewer` is refused with the reason, and no [`Viewer`] can exist.
#[cfg(not(feature = "recording"))]
mod unavailable {
    use super::ViewerReport;

    /// No viewer in this build.
    #[derive(Debug)]
    pub struct Viewer {
        never: std::convert::Infallible,
    }

    impl Viewer {
        /// Always refused: this build has no recording.
        pub fn connect(url: &str) -> Result<Self, String> {
            Err(format!("--viewer {url}: this build has no recording (fencing-runtime's `recording` feature)"))
        }
        /// Unreachable: no viewer exists.
        pub fn report(&self) -> ViewerReport {
            match self.never {}
        }
        /// Unreachable: no viewer exists.
        pub fn close(self, _timeout: std::time::Duration) -> ViewerReport {
            match self.never {}
        }
    }
}

#[cfg(feature = "recording")]
mod live {
use std::str::FromStr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rerun::blueprint::{Blueprint, Horizontal, Spatial3DView, Tabs, TextLogView, TimeSeriesView, Vertical};
use rerun::log::LogMsg;
use rerun::sink::{GrpcSink, GrpcSinkConnectionState, LogSink, SinkFlushError};
use super::ViewerReport;

/// Messages waiting for the forwarding thread. A 20 s game is about 2000 batches at most; 4096
/// lets a viewer that connects a moment late catch up on a whole game without a drop.
const QUEUE_MESSAGES: usize = 4096;

/// How often the forwarding thread looks at the connection when nothing is sent.
const WATCH_INTERVAL: Duration = Duration::from_millis(200);

#[derive(Debug, Default)]
struct Counters {
    forwarded: AtomicU64,
    dropped: AtomicU64,
    state: std::sync::Mutex<String>,
}

impl Counters {
    fn set_state(&self, s: String) {
        *self.state.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = s;
    }
    fn state(&self) -> String {
        self.state.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone()
    }
}

/// A connection to a live viewer, shared by every recording of the process.
pub struct Viewer {
    url: String,
    queue: SyncSender<LogMsg>,
    counters: Arc<Counters>,
    thread: std::thread::JoinHandle<()>,
}

impl Viewer {
    /// Start streaming to the viewer at `url` (`rerun+http://HOST:PORT/proxy`; a bare
    /// `HOST:PORT` is taken to mean that). Fails only on an address that does not parse: a
    /// viewer that is not there yet is waited for, and one that never comes costs the queue's
    /// messages, counted.
    pub fn connect(url: &str) -> Result<Self, String> {
        let url = if url.contains("://") { url.to_owned() } else { format!("rerun+http://{url}/proxy") };
        let uri = match rerun::external::re_uri::RedapUri::from_str(&url) {
            Ok(rerun::external::re_uri::RedapUri::Proxy(uri)) => uri,
            Ok(_) => return Err(format!("--viewer {url}: not a viewer's address (rerun+http://HOST:PORT/proxy)")),
            Err(e) => return Err(format!("--viewer {url}: {e}")),
        };
        let (queue, rx) = std::sync::mpsc::sync_channel(QUEUE_MESSAGES);
        let counters = Arc::new(Counters::default());
        counters.set_state("connecting".into());
        let c = Arc::clone(&counters);
        let name = url.clone();
        let thread = std::thread::Builder::new()
            .name("fencing-viewer".into())
            .spawn(move || forward(rx, GrpcSink::new(uri), &c, &name))
            .map_err(|e| format!("--viewer {url}: cannot start its thread: {e}"))?;
        tracing::info!(target: "fencing", "streaming to the viewer at {url}");
        Ok(Self { url, queue, counters, thread })
    }

    /// A sink for one recording.
    pub fn sink(&self) -> ViewerSink {
        ViewerSink { queue: self.queue.clone(), counters: Arc::clone(&self.counters) }
    }

    /// How it went so far.
    pub fn report(&self) -> ViewerReport {
        ViewerReport {
            url: self.url.clone(),
            forwarded: self.counters.forwarded.load(Ordering::Relaxed),
            dropped: self.counters.dropped.load(Ordering::Relaxed),
            state: self.counters.state(),
        }
    }

    /// End the stream at the end of a command: no more recordings come; the forwarding thread
    /// is given up to `timeout` to hand over what is queued and flush it to the viewer (it is
    /// left behind, not waited for, if the viewer does not take it), and the report is made.
    pub fn close(self, timeout: Duration) -> ViewerReport {
        let report_now = |c: &Counters, url: &str| ViewerReport { url: url.to_owned(), forwarded: c.forwarded.load(Ordering::Relaxed), dropped: c.dropped.load(Ordering::Relaxed), state: c.state() };
        let Viewer { url, queue, counters, thread } = self;
        drop(queue);
        let until = Instant::now() + timeout;
        while !thread.is_finished() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(20));
        }
        if thread.is_finished() {
            let _ = thread.join();
        } else {
            tracing::warn!(target: "fencing", "the viewer at {url} did not take the end of the stream within {:.0} s", timeout.as_secs_f64());
        }
        report_now(&counters, &url)
    }
}

impl std::fmt::Debug for Viewer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Viewer").field("url", &self.url).field("state", &self.counters.state()).finish()
    }
}

/// One recording's way to the viewer: never blocks, drops (and counts) what does not fit.
pub struct ViewerSink {
    queue: SyncSender<LogMsg>,
    counters: Arc<Counters>,
}

impl LogSink for ViewerSink {
    fn send(&self, msg: LogMsg) {
        match self.queue.try_send(msg) {
            Ok(()) => {}
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                self.counters.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// Never waits for the viewer: a recording ends when its file is written.
    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        Ok(())
    }
}

/// The forwarding thread: feeds the gRPC sink, watches its connection, and says when it
/// connects and when it goes away. Ends when every [`Viewer`] and [`ViewerSink`] is gone.
fn forward(rx: Receiver<LogMsg>, grpc: GrpcSink, counters: &Counters, url: &str) {
    let mut gone = false;
    let mut connected = false;
    let mut watch = |counters: &Counters, gone: &mut bool| match grpc.status() {
        GrpcSinkConnectionState::Connected => {
            if !connected {
                connected = true;
                counters.set_state("connected".into());
                tracing::info!(target: "fencing", "viewer at {url} connected");
            }
        }
        GrpcSinkConnectionState::Connecting { .. } => {}
        GrpcSinkConnectionState::Disconnected(result) => {
            if !*gone {
                *gone = true;
                let why = match result {
                    Ok(()) => "disconnected".to_owned(),
                    Err(e) => format!("failed: {e}"),
                };
                counters.set_state(why.clone());
                tracing::warn!(target: "fencing", "viewer at {url} went away ({why}); the games go on, recorded to their files");
            }
        }
    };
    loop {
        match rx.recv_timeout(WATCH_INTERVAL) {
            Ok(msg) => {
                watch(counters, &mut gone);
                if gone {
                    counters.dropped.fetch_add(1, Ordering::Relaxed);
                } else {
                    // Blocks while rerun's client cannot connect: only this thread waits.
                    grpc.send(msg);
                    counters.forwarded.fetch_add(1, Ordering::Relaxed);
                }
            }
            Err(RecvTimeoutError::Timeout) => watch(counters, &mut gone),
            Err(RecvTimeoutError::Disconnected) => break,
        }
    }
    if !gone {
        let _ = grpc.flush_blocking(Duration::from_secs(2));
    }
}

/// The layout the viewer opens on: the arena in 3D beside the score and status plots, the
/// timing and the interventions below, the text logs in tabs.
pub fn blueprint() -> Blueprint {
    let arena = Spatial3DView::new("arena").with_origin("world");
    let score = TimeSeriesView::new("score").with_origin("score");
    let status = TimeSeriesView::new("tracking, arm, pause").with_origin("status");
    let timing = TimeSeriesView::new("lateness and compute time (ms)").with_origin("timing");
    let interventions = TimeSeriesView::new("interventions").with_contents(["/interventions/**", "/contacts/**"]);
    let logs = Tabs::new([
        TextLogView::new("score events").with_origin("log/events").into(),
        TextLogView::new("status").with_origin("log/status").into(),
        TextLogView::new("interventions").with_origin("log/interventions").into(),
    ]);
    Blueprint::new(Vertical::new([
        Horizontal::new([arena.into(), Vertical::new([score.into(), status.into()]).into()]).into(),
        Horizontal::new([timing.into(), interventions.into(), logs.into()]).into(),
    ]))
    .with_auto_views(false)
}
}
