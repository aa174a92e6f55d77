//! The bodies of the fuzz targets: one function per parser of outside input, each handing the
//! bytes to the very reader the project uses (no copy of it) and then checking what a caller
//! relies on in what came back. A target fails by panicking (libFuzzer reports the input).
//!
//! Each returns whether the reader accepted the input (the corpus replay checks that its seeds
//! reach past the readers, so that fuzzing them mutates inputs that get somewhere).
//!
//! `fuzz_targets/*.rs` wrap each in `libfuzzer_sys::fuzz_target!` (feature `libfuzzer`, run by
//! `fuzz/run.sh` on nightly); `tests/corpus.rs` replays the committed corpus and every input a
//! fuzzer once crashed on through the same functions under `cargo test`, on stable.
//!
//! Every target returns quickly on any input (no reader here loops over its input more than a
//! few times); the heavy ones (the report, the ONNX loader) are bounded by the size of what
//! they are given, and libFuzzer's `-max_len` bounds that.

use std::path::Path;

use fencing_game::{Arena, Rules};
use fencing_policies::onnx::OnnxPolicy;
use fencing_policies::{Library, Role, OBSERVATION_V1_LEN};
use fencing_study::heart_rate::parse_heart_rate_measurement;
use fencing_study::protocol::Protocol;
use fencing_study::questionnaire::{FormAnswers, QuestionnaireKind};
use fencing_study::report::{report_with, ReportInput};
use fencing_study::session::Command;
use fencing_study::web::{parse_form, AnswerSubmission};
use fencing_tracking::filter::{BatFilter, BatFilterConfig, TrackStatus};
use fencing_tracking::heart_rate::HeartRateNotification;
use fencing_tracking::topics::SequenceCounter;
use fencing_tracking::TrackerSample;

/// The targets, by name: what `run.sh`, the corpus replay and the README's table list.
pub const TARGETS: [(&str, fn(&[u8]) -> bool); 10] = [
    ("frame_csv", frame_csv),
    ("tracker_csv", tracker_csv),
    ("sysid_csv", sysid_csv),
    ("export_csv", export_csv),
    ("protocol_toml", protocol_toml),
    ("config_toml", config_toml),
    ("heart_rate_packet", heart_rate_packet),
    ("onnx_policy", onnx_policy),
    ("web_body", web_body),
    ("ipc_payload", ipc_payload),
];

/// The separator of the export target's three files in one input (see [`export_csv`]).
pub const FILE_SEPARATOR: &[u8] = b"\n==> ";

/// A recorded game's frames (`fencing rescore --frames`), re-scored under the default arena and
/// rules, whole and `--partial`.
pub fn frame_csv(data: &[u8]) -> bool {
    let arena = Arena::default();
    let rules = Rules::default();
    let mut accepted = false;
    for partial in [false, true] {
        if let Ok(r) = fencing_runtime::offline::rescore::rescore_reader(data, Path::new("fuzz/frames.csv"), &arena, &rules, partial) {
            let s = r.summary;
            assert!(s.score_events <= s.ticks && s.penalty_events <= s.ticks && s.attacker_in_target_ticks <= s.ticks, "more events than ticks: {s:?}");
            accepted = true;
        }
    }
    accepted
}

/// Tracker samples (`fencing track --in`), then filtered and smoothed as `track` does. What
/// the tick relies on: an estimate that has a track has finite numbers.
pub fn tracker_csv(data: &[u8]) -> bool {
    let Ok(samples) = fencing_runtime::offline::track::read_samples(data, Path::new("fuzz/samples.csv")) else { return false };
    let config = BatFilterConfig::default();
    let filtered = fencing_runtime::offline::track::filter_rows(&config, &samples);
    assert_eq!(filtered.len(), samples.len(), "filtering gives one row per sample");
    for row in &filtered {
        assert!(row.estimate_time_ns >= 0, "an estimate before the clock's zero: {row:?}");
    }
    // Smoothing gives a row per accepted sample (a rejected one has no smoothed state), in order.
    let smoothed = fencing_runtime::offline::track::smooth_rows(&config, &samples);
    let accepted = filtered.iter().filter(|r| matches!(r.outcome, "accepted" | "initialised" | "reacquired")).count();
    assert_eq!(smoothed.len(), accepted, "smoothing gives one row per accepted sample");
    let mut sequences = samples.iter().map(|s| s.sequence);
    assert!(smoothed.iter().all(|r| sequences.any(|q| q == r.sequence)), "smoothed rows are the samples', in order");
    assert!(smoothed.windows(2).all(|w| w[0].estimate_time_ns <= w[1].estimate_time_ns), "smoothed times go forward");
    let mut filter = BatFilter::new(config);
    for s in &samples {
        filter.update(s);
        check_estimate(&filter, s.timestamp_ns);
    }
    true
}

/// A system-identification recording (`fencing sysid fit --recordings`).
pub fn sysid_csv(data: &[u8]) -> bool {
    let Ok(r) = fencing_runtime::sysid::recording::read_recording_from(data, Path::new("fuzz/recording.csv")) else { return false };
    assert!(r.samples.len() >= 2);
    for w in r.samples.windows(2) {
        assert!(w[1].command.time_s > w[0].command.time_s, "times must increase");
    }
    for s in &r.samples {
        assert!(s.joints.position_rad.iter().chain(&s.joints.velocity_radps).all(|x| x.is_finite()));
    }
    true
}

/// An export (`fencing report --csv DIR`): the input is `games.csv`, then `answers.csv`, then
/// `frames.csv`, separated by [`FILE_SEPARATOR`] (a missing part is an empty file); the whole
/// report is made from them, as the command does, in a fresh directory.
pub fn export_csv(data: &[u8]) -> bool {
    let mut parts = split(data, FILE_SEPARATOR);
    let games = parts.next().unwrap_or_default();
    let answers = parts.next().unwrap_or_default();
    let frames = parts.next().unwrap_or_default();
    let dir = scratch_dir();
    let input = dir.path().join("export");
    std::fs::create_dir(&input).expect("scratch directory");
    for (name, bytes) in [("games.csv", games), ("answers.csv", answers), ("frames.csv", frames)] {
        std::fs::write(input.join(name), bytes).expect("scratch file");
    }
    let out = dir.path().join("report");
    let made = report_with(ReportInput::Csv(input), &out, false).is_ok();
    if !made {
        // Refused input writes nothing (issue 21): no partial report.
        assert!(!out.join("report.html").exists(), "a refused export left a report behind");
    }
    made
}

/// A study protocol TOML, checked against the shipped library's defenders, then planned for a
/// few participants (the plan is what a session runs).
pub fn protocol_toml(data: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(data) else { return false };
    let library = Library::shipped();
    let known = library.names(Role::Defender);
    let Ok(protocol) = Protocol::parse(text, Path::new("fuzz/protocol.toml"), &known) else { return false };
    for participant in 1..=4 {
        let _ = protocol.plan(participant, 7);
    }
    let _ = protocol.recorded_games();
    true
}

/// The other TOML configurations: the first byte picks arena, rules, arm parameters, person
/// population, participant population or policy library manifest; the rest is the file's text.
/// A manifest's policies are then made from the shipped library's folder, as `--library` does.
pub fn config_toml(data: &[u8]) -> bool {
    let Some((&which, rest)) = data.split_first() else { return false };
    let Ok(text) = std::str::from_utf8(rest) else { return false };
    let path = Path::new("fuzz/config.toml");
    match which % 6 {
        0 => fencing_runtime::config::parse_arena(text, path).is_ok(),
        1 => fencing_runtime::config::parse_rules(text, path).is_ok(),
        2 => {
            let Ok(params) = fencing_runtime::sysid::ArmParams::parse(text) else { return false };
            assert!(params.validate().is_ok(), "parse accepted parameters that validate refuses");
            let _ = params.plant_params();
            let _ = params.gains();
            true
        }
        3 => {
            let Ok(population) = fencing_policies::attackers::PersonPopulation::parse(text, path) else { return false };
            // Drawing persons is what a study does with a population.
            for seed in 0..4 {
                let _ = population.draw(seed);
            }
            true
        }
        4 => fencing_study::synthetic::ParticipantPopulation::parse(text, path).is_ok(),
        _ => {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../policies/library");
            let Ok(library) = Library::parse(text, path, Some(dir)) else { return false };
            let arena = Arena::default();
            for e in library.entries() {
                let _ = library.instantiate(&e.name, e.role, &arena, 0.01);
            }
            true
        }
    }
}

/// One Heart Rate Measurement (0x2A37) notification. A packet that parses re-encodes to one
/// that parses to the same measurement.
pub fn heart_rate_packet(data: &[u8]) -> bool {
    let Ok(m) = parse_heart_rate_measurement(data) else { return false };
    let again = parse_heart_rate_measurement(&m.encode()).expect("a re-encoded measurement parses");
    assert_eq!(again, m, "re-encoding changed the measurement");
    true
}

/// An ONNX policy file's bytes through the policy loader (contract check, tract's plan, the
/// dense evaluator's agreement), then evaluated as the tick would.
pub fn onnx_policy(data: &[u8]) -> bool {
    let Ok(mut policy) = OnnxPolicy::from_bytes(data, Path::new("fuzz/policy.onnx")) else { return false };
    for x in [0.0f32, 1.0, -1.0, f32::NAN, 1e30] {
        // An evaluation may fail (a non-finite output is an error the tick counts); it may not
        // panic.
        let _ = policy.evaluate(&[x; OBSERVATION_V1_LEN]);
    }
    true
}

/// Bodies of the web layer: the first byte picks a questionnaire form (then validated against
/// every questionnaire), the JSON answer submission (validated against its questionnaire), or
/// the console's JSON command.
pub fn web_body(data: &[u8]) -> bool {
    let Some((&which, body)) = data.split_first() else { return false };
    let sections = [1usize, 2];
    let questionnaires = QuestionnaireKind::ALL.map(|k| k.build("section-2", &sections));
    // Whether some questionnaire (the one named, or any) accepts the answers.
    let validate = |id: Option<&str>, form: &FormAnswers| {
        let mut accepted = false;
        for q in questionnaires.iter().filter(|q| id.is_none_or(|id| id == q.id)) {
            if let Ok(valid) = q.validate(form) {
                // Every required item is stored (an optional one left blank stores no row).
                let rows = valid.to_rows(q);
                for item in q.items.iter().filter(|i| i.required) {
                    let prefix = format!("{}.", item.id);
                    assert!(rows.iter().any(|r| r.item == item.id || r.item.starts_with(&prefix)), "accepted answers without the required {}", item.id);
                }
                accepted = true;
            }
        }
        accepted
    };
    match which % 3 {
        0 => {
            let (id, form) = parse_form(body);
            validate(id.as_deref(), &form)
        }
        1 => serde_json::from_slice::<AnswerSubmission>(body).is_ok_and(|s| validate(Some(&s.questionnaire_id), &s.answers)),
        _ => serde_json::from_slice::<Command>(body).is_ok(),
    }
}

/// iceoryx2 payloads as a subscriber reads them: the input is a run of tracker samples
/// (80 bytes each) or, if the first byte is odd, of heart-rate notifications, each exactly the
/// bytes a publisher (a corrupted or hostile one too) could leave in shared memory. The tracker
/// samples go through the subscriber's sequence counter and the tick's filter; the
/// notifications through the study's packet parser.
pub fn ipc_payload(data: &[u8]) -> bool {
    let Some((&which, rest)) = data.split_first() else { return false };
    if which % 2 == 0 {
        let mut counter = SequenceCounter::<u8>::new();
        let mut filter = BatFilter::new(BatFilterConfig::default());
        for chunk in rest.chunks_exact(size_of::<TrackerSample>()) {
            let s: TrackerSample = from_shared_memory(chunk);
            counter.observe(0, s.sequence);
            filter.update(&s);
            check_estimate(&filter, s.timestamp_ns);
            check_estimate(&filter, s.timestamp_ns.saturating_add(10_000_000));
        }
        filter.counters().accepted > 0
    } else {
        let mut parsed = false;
        for chunk in rest.chunks_exact(size_of::<HeartRateNotification>()) {
            let n: HeartRateNotification = from_shared_memory(chunk);
            parsed |= heart_rate_packet(n.value());
        }
        parsed
    }
}

/// What the tick relies on in an estimate: with a track, every number is finite.
fn check_estimate(filter: &BatFilter, now_ns: u64) {
    let e = filter.estimate_at(now_ns);
    if e.status != TrackStatus::NoTrack {
        let v = [e.tip_position_m, e.grip_position_m, e.tip_velocity_m_per_s, e.grip_velocity_m_per_s];
        assert!(v.iter().all(|d| d.is_finite()) && e.measurement_age_s.is_finite(), "an estimate with a track and a non-finite number: {e:?}");
    }
}

/// A payload from its bytes in shared memory, copied out as `TopicSubscriber::receive` does.
///
/// Both payloads are `#[repr(C)]` plain data (integers, floats and byte arrays; no enum, bool
/// or padding the reader interprets), so every byte pattern is a valid value: that is the
/// property that makes reading another process's memory sound, and what this target relies on.
fn from_shared_memory<T: PlainPayload>(bytes: &[u8]) -> T {
    assert_eq!(bytes.len(), size_of::<T>());
    // SAFETY: `bytes` holds exactly size_of::<T>() bytes; T is plain data (PlainPayload), so any
    // bit pattern is a valid T; read_unaligned needs no alignment.
    unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) }
}

/// Payloads for which every byte pattern is a valid value.
trait PlainPayload: Copy {}
impl PlainPayload for TrackerSample {}
impl PlainPayload for HeartRateNotification {}

/// The pieces of `data` between `sep`s.
fn split<'a>(data: &'a [u8], sep: &'a [u8]) -> impl Iterator<Item = &'a [u8]> + 'a {
    let mut rest = Some(data);
    std::iter::from_fn(move || {
        let r = rest?;
        match r.windows(sep.len()).position(|w| w == sep) {
            Some(i) => {
                rest = Some(&r[i + sep.len()..]);
                Some(&r[..i])
            }
            None => {
                rest = None;
                Some(r)
            }
        }
    })
}

/// A fresh directory, in memory where the machine has one (`/dev/shm`): the export target
/// writes three files per input.
fn scratch_dir() -> tempfile::TempDir {
    let shm = Path::new("/dev/shm");
    if shm.is_dir() {
        if let Ok(d) = tempfile::Builder::new().prefix("fencing-fuzz-").tempdir_in(shm) {
            return d;
        }
    }
    tempfile::tempdir().expect("a temporary directory")
}
