//! `fencing track`: offline filtering and smoothing of a recorded stream; bad input is an
//! error naming the line and the column, never a panic.

use std::path::Path;
use std::process::Command;

use fencing_runtime::offline::track::{filter_rows, read_samples, smooth_rows, SAMPLE_CSV_COLUMNS, STATE_CSV_COLUMNS};
use fencing_runtime::topics::tracker::{write_samples_csv, SyntheticTrackerStream};
use fencing_policies::attackers::Strategy;
use fencing_tracking::{smooth_samples, BatFilterConfig, SimulatedTrackerConfig, TrackerSample};

const FENCING: &str = env!("CARGO_BIN_EXE_fencing");

fn stream(n: usize) -> (Vec<TrackerSample>, SyntheticTrackerStream) {
    let config = SimulatedTrackerConfig { seed: 8, start_time_ns: 1_000_000_000, ..SimulatedTrackerConfig::default() };
    let mut s = SyntheticTrackerStream::new(Strategy::Stab, 8, config).unwrap();
    ((0..n).map(|_| s.next_sample()).collect(), s)
}

fn fencing(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(FENCING).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(str::to_owned).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(str::to_owned).collect()).collect();
    (header, rows)
}

#[test]
fn a_recording_reads_back_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("samples.csv");
    let (samples, _) = stream(1000);
    write_samples_csv(&path, &samples).unwrap();
    let back = read_samples(std::fs::File::open(&path).unwrap(), &path).unwrap();
    assert_eq!(back, samples);
}

#[test]
fn track_filters_and_smooths_a_recording_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let samples_csv = dir.path().join("samples.csv");
    let (ok, _, err) = fencing(&["tracker", "--simulated-clock", "--record", samples_csv.to_str().unwrap(), "--duration", "6", "--seed", "2", "--strategy", "feint"]);
    assert!(ok, "{err}");
    let samples = read_samples(std::fs::File::open(&samples_csv).unwrap(), &samples_csv).unwrap();
    assert_eq!(samples.len(), 1500);

    let filtered = dir.path().join("filtered.csv");
    let (ok, out, err) = fencing(&["track", "--in", samples_csv.to_str().unwrap(), "--out", filtered.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("1500 samples") && out.contains("1500 rows"), "{out}");
    let (header, rows) = read_csv(&filtered);
    assert_eq!(header, STATE_CSV_COLUMNS);
    assert_eq!(rows.len(), 1500, "a row per sample");

    let smoothed = dir.path().join("smoothed.csv");
    let (ok, _, err) = fencing(&["track", "--in", samples_csv.to_str().unwrap(), "--out", smoothed.to_str().unwrap(), "--smooth"]);
    assert!(ok, "{err}");
    let (_, srows) = read_csv(&smoothed);
    let config = BatFilterConfig::default();
    let reference = smooth_samples(&config, &samples);
    assert_eq!(srows.len(), reference.len(), "a row per accepted sample");
    // The file holds the smoother's numbers exactly (shortest round-trip formatting).
    for (row, p) in srows.iter().zip(&reference) {
        assert_eq!(row[1].parse::<u64>().unwrap(), p.sequence);
        assert_eq!(row[6].parse::<f64>().unwrap(), p.tip_position_m[0]);
        assert_eq!(row[18].parse::<f64>().unwrap(), p.tip_position_std_m);
    }
    // Smoothing uses the future too: its position uncertainty is below the filter's.
    let f = filter_rows(&config, &samples);
    let s = smooth_rows(&config, &samples);
    let mean_std = |rows: &[fencing_runtime::offline::track::StateRow]| {
        let v: Vec<f64> = rows.iter().filter(|r| r.outcome == "accepted").filter_map(|r| r.values.map(|v| v[12])).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(mean_std(&s) < mean_std(&f), "smoothed {} < filtered {}", mean_std(&s), mean_std(&f));
}

/// A small valid recording with one cell replaced.
fn bad_file(dir: &Path, column: &str, value: &str, drop_column: bool) -> std::path::PathBuf {
    let (samples, _) = stream(5);
    let good = dir.join("good.csv");
    write_samples_csv(&good, &samples).unwrap();
    let text = std::fs::read_to_string(&good).unwrap();
    let k = SAMPLE_CSV_COLUMNS.iter().position(|c| *c == column).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let mut cells: Vec<String> = line.split(',').map(str::to_owned).collect();
        if drop_column {
            cells.remove(k);
        } else if i == 3 {
            cells[k] = value.to_owned(); // line 4 of the file (the header is line 1)
        }
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    let path = dir.join(format!("bad-{column}-{}.csv", value.len()));
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn bad_input_is_an_error_naming_line_and_column_never_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let cases: [(&str, &str, bool, &[&str]); 8] = [
        ("validity", "", true, &["line 1", "missing column `validity`"]),
        ("position_y_m", "", true, &["line 1", "missing column `position_y_m`"]),
        ("position_y_m", "NaN", false, &["line 4", "column `position_y_m`", "not a finite number"]),
        ("orientation_w", "inf", false, &["line 4", "column `orientation_w`", "not a finite number"]),
        ("position_x_m", "abc", false, &["line 4", "column `position_x_m`", "`abc` is not a number"]),
        ("timestamp_ns", "1.5e9", false, &["line 4", "column `timestamp_ns`", "not an unsigned integer"]),
        ("sequence", "-1", false, &["line 4", "column `sequence`", "not an unsigned integer"]),
        ("validity", "sort_of_ok", false, &["line 4", "column `validity`", "not a validity state"]),
    ];
    for (column, value, drop, expect) in cases {
        let path = bad_file(dir.path(), column, value, drop);
        let (ok, _, err) = fencing(&["track", "--in", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(!ok, "{column}={value:?} refused");
        assert!(!err.contains("panicked"), "{err}");
        assert!(err.contains(path.to_str().unwrap()), "names the file: {err}");
        for e in expect {
            assert!(err.contains(e), "{column}={value:?}: `{e}` in {err}");
        }
    }
    // A row with too few fields, an empty file, a missing file, a non-UTF-8 file.
    let short = dir.path().join("short.csv");
    std::fs::write(&short, format!("{}\n1,2,3\n", SAMPLE_CSV_COLUMNS.join(","))).unwrap();
    let empty = dir.path().join("empty.csv");
    std::fs::write(&empty, "").unwrap();
    let binary = dir.path().join("binary.csv");
    std::fs::write(&binary, [SAMPLE_CSV_COLUMNS.join(",").as_bytes(), b"\n\xff\xfe,1,2\n"].concat()).unwrap();
    for (path, expect) in [
        (short.clone(), "line 2"),
        (empty.clone(), "missing column `timestamp_ns`"),
        (dir.path().join("nope.csv"), "cannot read"),
        (binary.clone(), "line 2"),
    ] {
        let (ok, _, err) = fencing(&["track", "--in", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert!(!ok && !err.contains("panicked") && err.contains(expect), "{}: {err}", path.display());
    }
    // Numeric OpenVR codes are accepted as validity.
    let coded = bad_file(dir.path(), "validity", "201", false);
    let (ok, _, err) = fencing(&["track", "--in", coded.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
}

#[test]
fn a_recording_starting_near_zero_says_when_its_estimates_were_taken() {
    // Samples from 0 ns: the first ones were measured (timestamp − 20 ms latency) before the
    // clock's zero. Their rows carry the time the estimate was taken at, never a negative time
    // with numbers taken at 0.
    let config = SimulatedTrackerConfig { seed: 3, start_time_ns: 0, ..SimulatedTrackerConfig::default() };
    let mut s = SyntheticTrackerStream::new(Strategy::Stab, 3, config).unwrap();
    let samples: Vec<TrackerSample> = (0..50).map(|_| s.next_sample()).collect();
    let filter = BatFilterConfig::default();
    let latency_ns = (filter.assumed_latency_s * 1e9).round() as i64;
    assert!(latency_ns > 0 && (samples[0].timestamp_ns as i64) < latency_ns, "the recording starts within the latency");
    for (row, sample) in filter_rows(&filter, &samples).iter().zip(&samples) {
        assert!(row.estimate_time_ns >= 0, "row at {} ns: estimate time {}", sample.timestamp_ns, row.estimate_time_ns);
        assert_eq!(row.estimate_time_ns, (sample.timestamp_ns as i64 - latency_ns).max(0));
    }
}
