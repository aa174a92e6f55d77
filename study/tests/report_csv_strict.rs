//! The report's CSV reader is strict: a cell of an export that does not parse is an error naming
//! the file, the line (right for LF and CRLF files and blank lines) and the column, never a
//! default; an empty cell is a missing value only where the column has them; nothing of the
//! report is written when its input is refused.

mod common;

use std::path::{Path, PathBuf};

use common::ScriptedGame;
use fencing_study::export::export;
use fencing_study::participant::ParticipantId;
use fencing_study::report::{report_with, ReportInput};
use fencing_study::session::{run_session, ScriptedCommands, SessionOptions};
use fencing_study::store::Store;

/// An export of one synthetic session of the shortest protocol with a questionnaire.
fn exported(dir: &Path) -> PathBuf {
    let db = dir.join("s.sqlite");
    let protocol = common::tam_only();
    let participant = ParticipantId::parse("P1").unwrap();
    let mut store = Store::open(&db).unwrap();
    run_session(&protocol, &participant, &mut store, &mut ScriptedGame::default(), SessionOptions::synthetic(&protocol, &participant, Some(1), ScriptedCommands::autostart())).unwrap();
    let out = dir.join("export");
    export(&db, &out).unwrap();
    out
}

/// `file`'s text with the cell of `column` on data row `row` (0 = first after the header)
/// replaced by `value`.
fn with_cell(text: &str, column: &str, row: usize, value: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let i = lines[0].split(',').position(|h| h == column).unwrap_or_else(|| panic!("no column {column}"));
    let mut cells: Vec<String> = lines[row + 1].split(',').map(str::to_owned).collect();
    cells[i] = value.to_owned();
    lines[row + 1] = cells.join(",");
    lines.join("\n") + "\n"
}

fn refused(csv: &Path, out: &Path) -> String {
    let e = report_with(ReportInput::Csv(csv.to_owned()), out, false).expect_err("the input is refused").to_string();
    assert!(!out.exists(), "nothing of the report is written when its input is refused: {e}");
    e
}

#[test]
fn a_cell_that_does_not_parse_is_an_error_naming_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let csv = exported(dir.path());
    let games = std::fs::read_to_string(csv.join("games.csv")).unwrap();
    let answers = std::fs::read_to_string(csv.join("answers.csv")).unwrap();
    let frames = std::fs::read_to_string(csv.join("frames.csv")).unwrap();
    // The export as written is read.
    report_with(ReportInput::Csv(csv.clone()), &dir.path().join("ok"), false).expect("the export as written is read");

    let cases: [(&str, &str, &str, usize, &str, &str); 6] = [
        ("games.csv", &games, "score", 0, "abc", "`abc` is not a number"),
        ("games.csv", &games, "game_number", 0, "x1", "`x1` is not an integer"),
        ("games.csv", &games, "peak_heart_rate_bpm", 0, "fast", "`fast` is not a number"),
        ("games.csv", &games, "session_id", 0, "", "is empty"),
        ("answers.csv", &answers, "value_number", 2, "four", "`four` is not a number"),
        ("frames.csv", &frames, "attacker_tip_x", 1500, "NaN", "not a finite number"),
    ];
    for (k, (file, text, column, row, value, why)) in cases.into_iter().enumerate() {
        let bad = dir.path().join(format!("bad-{k}"));
        std::fs::create_dir_all(&bad).unwrap();
        for f in ["games.csv", "answers.csv", "frames.csv"] {
            std::fs::copy(csv.join(f), bad.join(f)).unwrap();
        }
        std::fs::write(bad.join(file), with_cell(text, column, row, value)).unwrap();
        let e = refused(&bad, &dir.path().join(format!("out-{k}")));
        let line = row + 2;
        assert!(e.contains(file) && e.contains(&format!("line {line},")) && e.contains(&format!("column `{column}`")) && e.contains(why), "{file} {column}={value:?}: {e}");
    }
}

#[test]
fn line_numbers_are_right_for_crlf_files_and_blank_lines() {
    let dir = tempfile::tempdir().unwrap();
    let csv = exported(dir.path());
    let games = std::fs::read_to_string(csv.join("games.csv")).unwrap();
    // A bad score in the first data row of a CRLF file is on line 2, not the header's line 1.
    std::fs::write(csv.join("games.csv"), with_cell(&games, "score", 0, "abc").replace('\n', "\r\n")).unwrap();
    let e = refused(&csv, &dir.path().join("out-crlf"));
    assert!(e.contains("line 2,") && e.contains("column `score`"), "{e}");
    // A blank line before it moves it to line 3.
    let mut lines: Vec<String> = with_cell(&games, "score", 0, "abc").lines().map(str::to_owned).collect();
    lines.insert(1, String::new());
    std::fs::write(csv.join("games.csv"), lines.join("\r\n") + "\r\n").unwrap();
    let e = refused(&csv, &dir.path().join("out-blank"));
    assert!(e.contains("line 3,") && e.contains("column `score`"), "{e}");
}

#[test]
fn an_empty_cell_is_a_missing_value_where_the_column_has_them() {
    let dir = tempfile::tempdir().unwrap();
    let csv = exported(dir.path());
    let games = std::fs::read_to_string(csv.join("games.csv")).unwrap();
    // A heart-rate dropout over a whole game: no peak. That is data, not an error.
    std::fs::write(csv.join("games.csv"), with_cell(&games, "peak_heart_rate_bpm", 0, "")).unwrap();
    report_with(ReportInput::Csv(csv), &dir.path().join("out"), false).expect("an empty peak is a missing value");
}
