//! The iceoryx2 services that carry tracker samples (`fencing/tracker/<name>`) and heart-rate
//! notifications (`fencing/heart_rate/<name>`): one generic publish-subscribe topic
//! ([`TopicPublisher`], [`TopicSubscriber`]) over a [`TopicPayload`].
//!
//! One service per tracker, publish-subscribe, payload [`TrackerSample`] (80 bytes, sent as it
//! is: zero-copy, the subscriber reads the publisher's shared memory). The same code works in
//! one process and across processes; iceoryx2's `ipc` service variant is used for both.
//!
//! - [`TrackerPublisher`]: the tracker's side. Exactly one per service
//!   ([`MAX_PUBLISHERS`]): two trackers on one name would interleave their sequence numbers.
//! - [`TrackerSubscriber`]: the runtime's side. It counts, per publisher, the samples lost
//!   (gaps in the sequence numbers) and the samples that arrived out of order
//!   ([`StreamCounters`], computed by the transport-free [`SequenceCounter`]).
//!
//! Clean start after a crashed peer. A process killed with SIGKILL leaves its iceoryx2 node's
//! resources behind (its port is still registered in the service, its shared memory still
//! exists). iceoryx2 detects such a node as dead (the node's monitoring lock is released by
//! the kernel when the process dies) and removes what it left with
//! `Node::try_cleanup_dead_nodes` / `DeadNodeView::blocking_remove_stale_resources` (see
//! iceoryx2's `node` module documentation). Both [`TrackerPublisher::open`] and
//! [`TrackerSubscriber::open`] call that ([`cleanup_dead_nodes`]) before they create their
//! node, and report what was removed. Without it a restarted tracker could not publish: the
//! dead publisher would still hold the service's one publisher slot.
//!
//! Not handled (iceoryx2 0.9 offers no public way): a process killed *while creating* the
//! service can leave a service that stays "in creation"; opening it then fails with a message
//! that says so, and the service's files under iceoryx2's root path must be removed by hand.

use std::time::{Duration, Instant};

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use serde::{Deserialize, Serialize};

use crate::sample::TrackerSample;

/// Every tracker service's name starts with this (the design's `fencing/…` services).
pub const TRACKER_SERVICE_PREFIX: &str = "fencing/tracker/";

/// The service of the person's bat tracker, the default of `fencing tracker --service`.
pub const DEFAULT_TRACKER_SERVICE: &str = "fencing/tracker/bat";

/// Samples a subscriber's queue holds before the oldest is overwritten (and then counted as
/// lost): 256, about 1 s at 250 Hz, so that a subscriber polling once per 10 ms tick never
/// loses one. Part of the service's definition: every process must agree on it.
pub const SUBSCRIBER_BUFFER_SAMPLES: usize = 256;

/// Publishers per service: one tracker per service.
pub const MAX_PUBLISHERS: usize = 1;

/// Subscribers per service (the runtime, a recorder, a viewer, tests).
pub const MAX_SUBSCRIBERS: usize = 8;

/// Nodes per service.
pub const MAX_NODES: usize = 16;

/// How long opening waits for a service that iceoryx2 reports as being removed (its last user
/// just left) before giving up.
const OPEN_RETRY_FOR: Duration = Duration::from_secs(2);

/// How long a dead node's cleanup waits for another process that is cleaning the same node.
const CLEANUP_WAIT: Duration = Duration::from_millis(200);

type Ipc = ipc::Service;

/// What a topic carries: plain `#[repr(C)]` data that iceoryx2 can share as it is, with a
/// sequence number so that the subscriber counts loss and reordering.
pub trait TopicPayload: ZeroCopySend + Copy + std::fmt::Debug + 'static {
    /// Every service of this payload is named `PREFIX<name>`.
    const PREFIX: &'static str;
    /// The kind of service, in messages.
    const KIND: &'static str;
    /// Samples a subscriber's queue holds before the oldest is overwritten (part of the
    /// service's definition: every process must agree on it).
    const BUFFER: usize;
    /// The node names of the two sides.
    const NODES: (&'static str, &'static str);
    /// The publisher's sequence number of this sample.
    fn sequence(&self) -> u64;
}

impl TopicPayload for TrackerSample {
    const PREFIX: &'static str = TRACKER_SERVICE_PREFIX;
    const KIND: &'static str = "tracker";
    const BUFFER: usize = SUBSCRIBER_BUFFER_SAMPLES;
    const NODES: (&'static str, &'static str) = ("fencing-tracker-publisher", "fencing-tracker-subscriber");
    fn sequence(&self) -> u64 {
        self.sequence
    }
}

/// A service's port factory.
type TopicService<T> = PortFactory<Ipc, T, ()>;

/// What went wrong with a service. Every variant names the kind of service and the service.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TopicError {
    /// The name is not a valid tracker service name.
    #[error("{kind} service `{name}`: {reason}")]
    InvalidName {
        /// `tracker`, `heart-rate`.
        kind: &'static str,
        /// The name given.
        name: String,
        /// Why it is refused.
        reason: String,
    },
    /// The iceoryx2 node could not be created.
    #[error("{kind} service `{name}`: cannot create the iceoryx2 node: {reason}")]
    Node {
        /// `tracker`, `heart-rate`.
        kind: &'static str,
        /// The service.
        name: String,
        /// iceoryx2's error.
        reason: String,
    },
    /// The service could not be opened or created.
    #[error("{kind} service `{name}`: cannot open or create: {reason}")]
    Service {
        /// `tracker`, `heart-rate`.
        kind: &'static str,
        /// The service.
        name: String,
        /// iceoryx2's error, with a hint where one helps.
        reason: String,
    },
    /// The publisher or subscriber port could not be created.
    #[error("{kind} service `{name}`: cannot create the {port}: {reason}")]
    Port {
        /// `tracker`, `heart-rate`.
        kind: &'static str,
        /// The service.
        name: String,
        /// "publisher" or "subscriber".
        port: &'static str,
        /// iceoryx2's error, with a hint where one helps.
        reason: String,
    },
    /// A sample could not be sent.
    #[error("{kind} service `{name}`: cannot send: {reason}")]
    Send {
        /// `tracker`, `heart-rate`.
        kind: &'static str,
        /// The service.
        name: String,
        /// iceoryx2's error.
        reason: String,
    },
    /// A sample could not be received.
    #[error("{kind} service `{name}`: cannot receive: {reason}")]
    Receive {
        /// `tracker`, `heart-rate`.
        kind: &'static str,
        /// The service.
        name: String,
        /// iceoryx2's error.
        reason: String,
    },
}

/// Check that `name` is a tracker service name: `fencing/tracker/` followed by at least one
/// character, printable ASCII, at most 200 bytes (well within iceoryx2's limit).
pub fn validate_service_name(name: &str) -> Result<(), TopicError> {
    validate_name::<TrackerSample>(name)
}

/// Check that `name` is a service name of payload `T`: its prefix followed by at least one
/// character, printable ASCII, at most 200 bytes.
pub fn validate_name<T: TopicPayload>(name: &str) -> Result<(), TopicError> {
    let kind = T::KIND;
    let refuse = |reason: &str| Err(TopicError::InvalidName { kind, name: name.to_owned(), reason: reason.to_owned() });
    if !name.starts_with(T::PREFIX) || name.len() == T::PREFIX.len() {
        return refuse(&format!("must be `{}<name>`", T::PREFIX));
    }
    if name.len() > 200 {
        return refuse("longer than 200 bytes");
    }
    if !name.bytes().all(|b| b.is_ascii_graphic()) {
        return refuse("only printable ASCII without spaces");
    }
    Ok(())
}

/// What a dead-node cleanup did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CleanupReport {
    /// Dead nodes whose stale resources were removed.
    pub removed: u64,
    /// Dead nodes that could not be removed (no permission, or another process was still
    /// cleaning them up).
    pub failed: u64,
}

/// Remove the stale resources of every dead iceoryx2 node on this machine (processes that
/// died without dropping their nodes, e.g. after SIGKILL), as iceoryx2's documentation
/// describes. Safe to call at any time and from several processes at once.
///
/// Since iceoryx2 0.10 the cleanup is a node's method: a short-lived node of its own does it (a
/// node that cannot be created, which leaves nothing to clean with, reports nothing removed).
pub fn cleanup_dead_nodes() -> CleanupReport {
    quiet_iceoryx2_log();
    match NodeBuilder::new().config(&counted_cleanup_config()).create::<Ipc>() {
        Ok(node) => cleanup_with(&node),
        Err(_) => CleanupReport::default(),
    }
}

/// The global configuration without iceoryx2 0.10's own cleanups when a node is created and
/// dropped: they would remove the dead nodes uncounted, and the report says how many there were.
fn counted_cleanup_config() -> Config {
    let mut config = Config::global_config().clone();
    config.global.node.cleanup_dead_nodes_on_creation = false;
    config.global.node.cleanup_dead_nodes_on_destruction = false;
    config
}

fn cleanup_with(node: &Node<Ipc>) -> CleanupReport {
    let state = node.blocking_cleanup_dead_nodes(CLEANUP_WAIT);
    CleanupReport { removed: state.cleanups, failed: state.failed_cleanups }
}

/// iceoryx2 logs warnings to the console (e.g. that no config file exists and its defaults
/// are used, on every start). Keep its errors only, unless `IOX2_LOG_LEVEL` says otherwise.
fn quiet_iceoryx2_log() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| set_log_level_from_env_or(LogLevel::Error));
}

/// The node and the service, shared by both sides.
fn open_service<T: TopicPayload>(
    name: &str,
    node_name: &str,
    signals: SignalHandlingMode,
) -> Result<(Node<Ipc>, TopicService<T>, CleanupReport), TopicError> {
    validate_name::<T>(name)?;
    quiet_iceoryx2_log();
    let service_name = ServiceName::new(name)
        .map_err(|e| TopicError::InvalidName { kind: T::KIND, name: name.to_owned(), reason: format!("{e:?}") })?;
    let node_name = NodeName::new(node_name)
        .map_err(|e| TopicError::Node { kind: T::KIND, name: name.to_owned(), reason: format!("{e:?}") })?;
    let node = NodeBuilder::new()
        .config(&counted_cleanup_config())
        .name(&node_name)
        .signal_handling_mode(signals)
        .create::<Ipc>()
        .map_err(|e| TopicError::Node { kind: T::KIND, name: name.to_owned(), reason: e.to_string() })?;
    let cleanup = cleanup_with(&node);
    let started = Instant::now();
    loop {
        let result = node
            .service_builder(&service_name)
            .publish_subscribe::<T>()
            .max_publishers(MAX_PUBLISHERS)
            .max_subscribers(MAX_SUBSCRIBERS)
            .max_nodes(MAX_NODES)
            .subscriber_max_buffer_size(T::BUFFER)
            .history_size(0)
            .enable_safe_overflow(true)
            .open_or_create();
        match result {
            Ok(service) => return Ok((node, service, cleanup)),
            // iceoryx2: the service is being removed since its last user left; "when the
            // creation call is repeated with a little delay the service should be
            // recreatable". SystemInFlux: another process creates and removes it quickly.
            Err(PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                PublishSubscribeOpenError::IsMarkedForDestruction,
            ))
            | Err(PublishSubscribeOpenOrCreateError::SystemInFlux)
                if started.elapsed() < OPEN_RETRY_FOR =>
            {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => {
                let hint = match e {
                    PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                        PublishSubscribeOpenError::IncompatibleTypes,
                    ) => " (the service exists with another payload: a different sample version?)",
                    PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                        PublishSubscribeOpenError::HangsInCreation,
                    ) => " (a process died while creating it; remove its files under iceoryx2's root path)",
                    _ => "",
                };
                return Err(TopicError::Service { kind: T::KIND, name: name.to_owned(), reason: format!("{e:?}{hint}") });
            }
        }
    }
}

/// The tracker's side of a tracker service.
pub type TrackerPublisher = TopicPublisher<TrackerSample>;
/// The runtime's side of a tracker service.
pub type TrackerSubscriber = TopicSubscriber<TrackerSample>;

/// The source's side of a service: publishes samples, zero-copy.
///
/// Not `Send`: create it on the thread that publishes (iceoryx2's `ipc` variant is
/// single-threaded; a process may hold any number of nodes on different threads).
pub struct TopicPublisher<T: TopicPayload> {
    // Field order is drop order: the port before the service before the node.
    publisher: Publisher<Ipc, T, ()>,
    _service: TopicService<T>,
    _node: Node<Ipc>,
    name: String,
    cleanup: CleanupReport,
    sent: u64,
}

impl<T: TopicPayload> std::fmt::Debug for TopicPublisher<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TopicPublisher").field("kind", &T::KIND).field("name", &self.name).field("sent", &self.sent).finish()
    }
}

impl<T: TopicPayload> TopicPublisher<T> {
    /// Open (or create) the service `name` and its one publisher, after removing the stale
    /// resources of dead nodes.
    /// No signal handler is installed (the embedding program handles signals).
    pub fn open(name: &str) -> Result<Self, TopicError> {
        Self::open_with(name, SignalHandlingMode::Disabled)
    }

    /// As [`TrackerPublisher::open`], and install iceoryx2's handlers for SIGINT and SIGTERM,
    /// so that a standalone tracker can stop cleanly (dropping its node and port) when asked:
    /// poll [`TrackerPublisher::termination_requested`].
    pub fn open_handling_signals(name: &str) -> Result<Self, TopicError> {
        let publisher = Self::open_with(name, SignalHandlingMode::HandleTerminationRequests)?;
        // iceoryx2 installs its handlers on the first query.
        let _ = publisher.termination_requested();
        Ok(publisher)
    }

    /// Whether SIGINT or SIGTERM arrived since the last call (always false for a publisher
    /// from [`TrackerPublisher::open`]).
    pub fn termination_requested(&self) -> bool {
        matches!(self._node.wait(Duration::ZERO), Err(iceoryx2::node::NodeWaitFailure::TerminationRequest))
    }

    fn open_with(name: &str, signals: SignalHandlingMode) -> Result<Self, TopicError> {
        let (node, service, cleanup) = open_service::<T>(name, T::NODES.0, signals)?;
        let publisher = service.publisher_builder().max_loaned_samples(2).create().map_err(|e| {
            let hint = if format!("{e:?}").contains("ExceedsMaxSupportedPublishers") {
                format!(" (another {} source is publishing on this service)", T::KIND)
            } else {
                String::new()
            };
            TopicError::Port { kind: T::KIND, name: name.to_owned(), port: "publisher", reason: format!("{e:?}{hint}") }
        })?;
        Ok(Self { publisher, _service: service, _node: node, name: name.to_owned(), cleanup, sent: 0 })
    }

    /// The service's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What the dead-node cleanup before opening removed.
    pub fn cleanup_report(&self) -> CleanupReport {
        self.cleanup
    }

    /// Samples sent so far.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// Publish one sample: loan a slot in shared memory, write the sample into it, send it.
    /// Returns how many subscribers it was delivered to (0 is not an error: a tracker
    /// streams whether anyone listens or not).
    pub fn publish(&mut self, sample: &T) -> Result<usize, TopicError> {
        let err = |e: String| TopicError::Send { kind: T::KIND, name: self.name.clone(), reason: e };
        let slot = self.publisher.loan_uninit().map_err(|e| err(format!("{e:?}")))?;
        let delivered = slot.write_payload(*sample).send().map_err(|e| err(format!("{e:?}")))?;
        self.sent += 1;
        Ok(delivered)
    }
}

/// Counts of a subscriber's stream, for the record and the watchdog.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StreamCounters {
    /// Samples received.
    pub received: u64,
    /// Samples missing by sequence number: the sum of the gaps between consecutive samples of
    /// one publisher (transport loss, or a queue overwritten because the subscriber was slow).
    pub lost: u64,
    /// Samples whose sequence number was not above the newest one seen from their publisher
    /// (late or repeated). A late sample whose gap was already counted in `lost` stays counted
    /// there too.
    pub out_of_order: u64,
    /// Times the stream came from a new publisher (the first one counts 1; a tracker that was
    /// restarted after a crash counts one more). The sequence numbering restarts with each.
    pub publishers: u64,
}

/// What one sequence number says about the stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SequenceEvent {
    /// The first sample of a publisher.
    First,
    /// The next one expected.
    InOrder,
    /// After a gap of `lost` samples.
    Gap {
        /// Samples missing before this one.
        lost: u64,
    },
    /// Not newer than the newest seen.
    OutOfOrder,
}

/// The transport-free loss/order counter behind [`TrackerSubscriber`]: feed it each sample's
/// publisher identity and sequence number.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SequenceCounter<P> {
    newest: Option<(P, u64)>,
    counters: StreamCounters,
}

impl<P: Copy + PartialEq> SequenceCounter<P> {
    /// A counter that has seen nothing.
    pub fn new() -> Self {
        Self { newest: None, counters: StreamCounters::default() }
    }

    /// The counts so far.
    pub fn counters(&self) -> StreamCounters {
        self.counters
    }

    /// Count one sample.
    pub fn observe(&mut self, publisher: P, sequence: u64) -> SequenceEvent {
        self.counters.received = self.counters.received.saturating_add(1);
        let event = match self.newest {
            Some((p, newest)) if p == publisher => {
                if sequence <= newest {
                    self.counters.out_of_order += 1;
                    return SequenceEvent::OutOfOrder;
                }
                let lost = sequence - newest - 1;
                self.counters.lost = self.counters.lost.saturating_add(lost);
                if lost == 0 {
                    SequenceEvent::InOrder
                } else {
                    SequenceEvent::Gap { lost }
                }
            }
            _ => {
                self.counters.publishers += 1;
                SequenceEvent::First
            }
        };
        self.newest = Some((publisher, sequence));
        event
    }
}

/// The runtime's side of a service: receives samples (copied out of shared memory, 80 bytes
/// each) and counts loss and reordering.
///
/// Not `Send`, like [`TrackerPublisher`].
pub struct TopicSubscriber<T: TopicPayload> {
    subscriber: Subscriber<Ipc, T, ()>,
    _service: TopicService<T>,
    _node: Node<Ipc>,
    name: String,
    cleanup: CleanupReport,
    counter: SequenceCounter<iceoryx2::identifiers::UniquePublisherId>,
}

impl<T: TopicPayload> std::fmt::Debug for TopicSubscriber<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TopicSubscriber")
            .field("kind", &T::KIND)
            .field("name", &self.name)
            .field("counters", &self.counter.counters())
            .finish()
    }
}

impl<T: TopicPayload> TopicSubscriber<T> {
    /// Open (or create) the service `name` and a subscriber on it, after removing the stale
    /// resources of dead nodes. Samples published before the subscriber connects are not
    /// received (the service keeps no history).
    pub fn open(name: &str) -> Result<Self, TopicError> {
        let (node, service, cleanup) = open_service::<T>(name, T::NODES.1, SignalHandlingMode::Disabled)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(T::BUFFER)
            .create()
            .map_err(|e| TopicError::Port { kind: T::KIND, name: name.to_owned(), port: "subscriber", reason: format!("{e:?}") })?;
        Ok(Self {
            subscriber,
            _service: service,
            _node: node,
            name: name.to_owned(),
            cleanup,
            counter: SequenceCounter::new(),
        })
    }

    /// The service's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What the dead-node cleanup before opening removed.
    pub fn cleanup_report(&self) -> CleanupReport {
        self.cleanup
    }

    /// The stream's counts so far.
    pub fn counters(&self) -> StreamCounters {
        self.counter.counters()
    }

    /// The next sample, if one is waiting; never blocks.
    pub fn receive(&mut self) -> Result<Option<T>, TopicError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => {
                let payload = *sample.payload();
                self.counter.observe(sample.origin(), payload.sequence());
                Ok(Some(payload))
            }
            Ok(None) => Ok(None),
            Err(e) => Err(TopicError::Receive { kind: T::KIND, name: self.name.clone(), reason: format!("{e:?}") }),
        }
    }

    /// Hand every waiting sample to `f`, in arrival order; returns how many. Never blocks.
    pub fn drain(&mut self, mut f: impl FnMut(T)) -> Result<usize, TopicError> {
        let mut n = 0;
        while let Some(sample) = self.receive()? {
            f(sample);
            n += 1;
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_must_be_under_fencing_tracker() {
        assert!(validate_service_name("fencing/tracker/bat").is_ok());
        for bad in ["fencing/tracker/", "tracker/bat", "fencing/heart/bat", "fencing/tracker/a b", ""] {
            let e = validate_service_name(bad).unwrap_err();
            assert!(e.to_string().contains("tracker service"), "{e}");
        }
    }

    #[test]
    fn the_counter_counts_gaps_reordering_and_new_publishers() {
        let mut c = SequenceCounter::<u32>::new();
        assert_eq!(c.observe(1, 0), SequenceEvent::First);
        assert_eq!(c.observe(1, 1), SequenceEvent::InOrder);
        assert_eq!(c.observe(1, 4), SequenceEvent::Gap { lost: 2 });
        assert_eq!(c.observe(1, 3), SequenceEvent::OutOfOrder);
        assert_eq!(c.observe(1, 4), SequenceEvent::OutOfOrder);
        assert_eq!(c.observe(1, 5), SequenceEvent::InOrder);
        // A restarted tracker: new publisher, numbering from 0 again, not "out of order".
        assert_eq!(c.observe(2, 0), SequenceEvent::First);
        assert_eq!(c.observe(2, 1), SequenceEvent::InOrder);
        assert_eq!(c.observe(2, u64::MAX), SequenceEvent::Gap { lost: u64::MAX - 2 });
        let k = c.counters();
        assert_eq!((k.received, k.lost, k.out_of_order, k.publishers), (9, u64::MAX, 2, 2));
    }
}
