//! `fencing track --in samples.csv --out states.csv [--smooth]`: filter (or smooth) a recorded
//! tracker stream offline, for analysis.
//!
//! Input: one row per tracker sample, with (at least) the columns of [`SAMPLE_CSV_COLUMNS`]:
//! `timestamp_ns` and `sequence` (unsigned integers), the tracker's position in metres and its
//! orientation quaternion (finite numbers), and `validity` — an OpenVR state by name
//! (`running_ok`, `running_out_of_range`, …) or by its code (200, 201, …). Other columns are
//! ignored. A cell that is missing, not a number, NaN or infinite is an error naming the file,
//! the line (1-based, the header is line 1) and the column: a recording with a NaN in it is
//! damaged, and filtering it quietly would hide that. (Online, the filter gates such samples
//! and counts them; offline, the file is refused.)
//!
//! Output: one row per estimate, at the time the sample's pose describes (the measurement
//! time, timestamp − the filter's assumed latency), with the filter's outcome for the sample:
//! - filter (default): a row per input sample; for a sample the filter did not use the row
//!   holds the prediction to its time (status `tracking`), the held last estimate (`stale`),
//!   or empty cells (`no_track`);
//! - `--smooth`: a row per accepted sample, RTS-smoothed within each track segment
//!   ([`fencing_tracking::smooth_samples`]); `segment` numbers the segments.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use fencing_tracking::{
    smooth_samples, BatFilter, BatFilterConfig, SampleOutcome, TrackStatus, TrackerSample, TrackingValidity,
};
use serde::Serialize;

use super::table::{Table, TableError};

/// The required input columns, in the order the recorder writes them.
pub const SAMPLE_CSV_COLUMNS: [&str; 10] = [
    "timestamp_ns",
    "sequence",
    "position_x_m",
    "position_y_m",
    "position_z_m",
    "orientation_x",
    "orientation_y",
    "orientation_z",
    "orientation_w",
    "validity",
];

/// The output columns.
pub const STATE_CSV_COLUMNS: [&str; 21] = [
    "timestamp_ns",
    "sequence",
    "estimate_time_ns",
    "outcome",
    "status",
    "segment",
    "tip_x_m",
    "tip_y_m",
    "tip_z_m",
    "grip_x_m",
    "grip_y_m",
    "grip_z_m",
    "tip_vx_m_per_s",
    "tip_vy_m_per_s",
    "tip_vz_m_per_s",
    "grip_vx_m_per_s",
    "grip_vy_m_per_s",
    "grip_vz_m_per_s",
    "tip_std_m",
    "grip_std_m",
    "measurement_age_s",
];

/// A validity state's name in the CSV (its serde name).
pub fn validity_name(v: TrackingValidity) -> &'static str {
    match v {
        TrackingValidity::NotConnected => "not_connected",
        TrackingValidity::Uninitialized => "uninitialized",
        TrackingValidity::CalibratingInProgress => "calibrating_in_progress",
        TrackingValidity::CalibratingOutOfRange => "calibrating_out_of_range",
        TrackingValidity::RunningOk => "running_ok",
        TrackingValidity::RunningOutOfRange => "running_out_of_range",
        TrackingValidity::FallbackRotationOnly => "fallback_rotation_only",
    }
}

fn parse_validity(text: &str) -> Option<TrackingValidity> {
    if let Ok(code) = text.parse::<u32>() {
        return TrackingValidity::from_code(code);
    }
    TrackingValidity::ALL.into_iter().find(|v| validity_name(*v) == text)
}

/// Why a stream could not be filtered.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// The input could not be read as a table of the sample columns.
    #[error(transparent)]
    Table(#[from] TableError),
    /// The output could not be written.
    #[error("{path}: cannot write: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// Read a recorded tracker stream; `path` names it in errors.
pub fn read_samples(input: impl Read, path: &Path) -> Result<Vec<TrackerSample>, TrackError> {
    Ok(read_table(Table::from_reader(input, path)?)?)
}

fn read_table(mut table: Table<impl Read>) -> Result<Vec<TrackerSample>, TableError> {
    let index = table.columns(SAMPLE_CSV_COLUMNS)?;
    let mut samples = Vec::new();
    while let Some(row) = table.next_row()? {
        let integer = |k: usize| row.unsigned(index[k], SAMPLE_CSV_COLUMNS[k]);
        let number = |k: usize| row.number(index[k], SAMPLE_CSV_COLUMNS[k]);
        let timestamp_ns = integer(0)?;
        let sequence = integer(1)?;
        let position_m = [number(2)?, number(3)?, number(4)?];
        let orientation_xyzw = [number(5)?, number(6)?, number(7)?, number(8)?];
        let text = row.text(index[9], SAMPLE_CSV_COLUMNS[9])?;
        let validity = parse_validity(text).ok_or_else(|| {
            row.bad(
                SAMPLE_CSV_COLUMNS[9],
                format!(
                    "`{text}` is not a validity state (one of {}, or its OpenVR code)",
                    TrackingValidity::ALL.map(validity_name).join(", ")
                ),
            )
        })?;
        samples.push(TrackerSample {
            timestamp_ns,
            sequence,
            position_m,
            orientation_xyzw,
            validity_code: validity.code(),
            padding: 0,
        });
    }
    Ok(samples)
}

/// Writes tracker samples in the input format of `fencing track`.
pub struct SampleCsvWriter {
    writer: csv::Writer<std::io::BufWriter<std::fs::File>>,
}

impl SampleCsvWriter {
    /// Create (truncate) `path` and write the header.
    pub fn create(path: &Path) -> Result<Self, String> {
        let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
        let mut writer = csv::Writer::from_writer(std::io::BufWriter::new(file));
        writer.write_record(SAMPLE_CSV_COLUMNS).map_err(|e| e.to_string())?;
        Ok(Self { writer })
    }

    /// Write one sample. f64 values are written in Rust's shortest round-trip form, so that
    /// reading the file back gives the same bits.
    pub fn write(&mut self, s: &TrackerSample) -> Result<(), String> {
        let validity = s.validity().map_or_else(|| s.validity_code.to_string(), |v| validity_name(v).to_owned());
        let p = s.position_m;
        let q = s.orientation_xyzw;
        self.writer
            .write_record([
                s.timestamp_ns.to_string(),
                s.sequence.to_string(),
                p[0].to_string(),
                p[1].to_string(),
                p[2].to_string(),
                q[0].to_string(),
                q[1].to_string(),
                q[2].to_string(),
                q[3].to_string(),
                validity,
            ])
            .map_err(|e| e.to_string())
    }

    /// Flush to the file.
    pub fn finish(mut self) -> Result<(), String> {
        self.writer.flush().map_err(|e| e.to_string())
    }
}

/// One output row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateRow {
    /// The sample's timestamp, ns.
    pub timestamp_ns: u64,
    /// The sample's sequence number.
    pub sequence: u64,
    /// The time the estimate is for (timestamp − assumed latency), ns.
    pub estimate_time_ns: i64,
    /// What the filter did with the sample (`accepted`, `initialised`, `rejected_gate`, …).
    pub outcome: &'static str,
    /// `tracking`, `stale`, `no_track`, or `smoothed`.
    pub status: &'static str,
    /// The smoother's track segment (smoothing only).
    pub segment: Option<u32>,
    /// tip xyz, grip xyz, tip v xyz, grip v xyz, tip std, grip std, measurement age; `None`
    /// with no track.
    pub values: Option<[f64; 15]>,
}

fn outcome_name(o: &SampleOutcome) -> &'static str {
    match o {
        SampleOutcome::Accepted { .. } => "accepted",
        SampleOutcome::Initialised => "initialised",
        SampleOutcome::Reacquired => "reacquired",
        SampleOutcome::RejectedInvalid => "rejected_invalid",
        SampleOutcome::RejectedNonFinite => "rejected_non_finite",
        SampleOutcome::RejectedGate { .. } => "rejected_gate",
        SampleOutcome::RejectedOutOfOrder => "rejected_out_of_order",
    }
}

fn estimate_time_ns(config: &BatFilterConfig, timestamp_ns: u64) -> i64 {
    let latency = if config.assumed_latency_s.is_finite() { (config.assumed_latency_s * 1e9).round() as i128 } else { 0 };
    (i128::from(timestamp_ns) - latency).clamp(i128::from(i64::MIN), i128::from(i64::MAX)) as i64
}

/// Filter `samples` forward: a row per sample.
pub fn filter_rows(config: &BatFilterConfig, samples: &[TrackerSample]) -> Vec<StateRow> {
    let mut filter = BatFilter::new(*config);
    samples
        .iter()
        .map(|s| {
            let outcome = filter.update(s);
            // The estimate is for the moment the sample was measured (its timestamp less the
            // assumed latency); the monotonic clock starts at 0, so a sample measured "before"
            // it is estimated at 0, and the row says so rather than a time it was not taken at.
            let t = estimate_time_ns(config, s.timestamp_ns).max(0);
            let e = filter.estimate_at(t as u64);
            let status = match e.status {
                TrackStatus::NoTrack => "no_track",
                TrackStatus::Tracking => "tracking",
                TrackStatus::Stale => "stale",
            };
            let values = (e.status != TrackStatus::NoTrack).then(|| {
                let (a, b, c, d) = (e.tip_position_m, e.grip_position_m, e.tip_velocity_m_per_s, e.grip_velocity_m_per_s);
                [
                    a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z, d.x, d.y, d.z, e.tip_position_std_m, e.grip_position_std_m,
                    e.measurement_age_s,
                ]
            });
            StateRow {
                timestamp_ns: s.timestamp_ns,
                sequence: s.sequence,
                estimate_time_ns: t,
                outcome: outcome_name(&outcome),
                status,
                segment: None,
                values,
            }
        })
        .collect()
}

/// Filter and RTS-smooth `samples`: a row per accepted sample.
pub fn smooth_rows(config: &BatFilterConfig, samples: &[TrackerSample]) -> Vec<StateRow> {
    smooth_samples(config, samples)
        .iter()
        .map(|p| {
            let (a, b, c, d) = (p.tip_position_m, p.grip_position_m, p.tip_velocity_m_per_s, p.grip_velocity_m_per_s);
            StateRow {
                timestamp_ns: p.timestamp_ns,
                sequence: p.sequence,
                estimate_time_ns: p.measurement_time_ns,
                outcome: "accepted",
                status: "smoothed",
                segment: Some(p.segment),
                values: Some([
                    a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2], d[0], d[1], d[2], p.tip_position_std_m,
                    p.grip_position_std_m, 0.0,
                ]),
            }
        })
        .collect()
}

/// Write rows as CSV with [`STATE_CSV_COLUMNS`].
pub fn write_rows(output: impl Write, rows: &[StateRow]) -> Result<(), String> {
    let mut w = csv::Writer::from_writer(output);
    w.write_record(STATE_CSV_COLUMNS).map_err(|e| e.to_string())?;
    let mut fields: Vec<String> = Vec::with_capacity(STATE_CSV_COLUMNS.len());
    for r in rows {
        fields.clear();
        fields.push(r.timestamp_ns.to_string());
        fields.push(r.sequence.to_string());
        fields.push(r.estimate_time_ns.to_string());
        fields.push(r.outcome.to_owned());
        fields.push(r.status.to_owned());
        fields.push(r.segment.map_or_else(String::new, |s| s.to_string()));
        match &r.values {
            Some(v) => fields.extend(v.iter().map(f64::to_string)),
            None => fields.extend(std::iter::repeat_n(String::new(), 15)),
        }
        w.write_record(&fields).map_err(|e| e.to_string())?;
    }
    w.flush().map_err(|e| e.to_string())
}

/// What `fencing track` did.
#[derive(Debug, Clone, Serialize)]
pub struct TrackSummary {
    /// The input.
    pub input: PathBuf,
    /// The output.
    pub output: PathBuf,
    /// Samples read.
    pub samples: usize,
    /// Rows written.
    pub rows: usize,
    /// Whether the rows are smoothed.
    pub smoothed: bool,
    /// The forward filter's counts.
    pub counters: fencing_tracking::FilterCounters,
}

/// Run `fencing track`: read `input`, filter or smooth with the default filter settings,
/// write `output`.
pub fn track_file(input: &Path, output: &Path, smooth: bool) -> Result<TrackSummary, TrackError> {
    let samples = read_table(Table::open(input)?)?;
    let config = BatFilterConfig::default();
    let rows = if smooth { smooth_rows(&config, &samples) } else { filter_rows(&config, &samples) };
    let mut counting = BatFilter::new(config);
    for s in &samples {
        counting.update(s);
    }
    let write_err = |message: String| TrackError::Write { path: output.to_owned(), message };
    let file = std::fs::File::create(output).map_err(|e| write_err(e.to_string()))?;
    write_rows(std::io::BufWriter::new(file), &rows).map_err(write_err)?;
    Ok(TrackSummary {
        input: input.to_owned(),
        output: output.to_owned(),
        samples: samples.len(),
        rows: rows.len(),
        smoothed: smooth,
        counters: counting.counters(),
    })
}
