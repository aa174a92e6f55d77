//! A table of values with named columns, read from CSV: the one reader of every recorded CSV
//! input of the runtime (`rescore`'s frames, `track`'s samples).
//!
//! Cells are trimmed; columns are found by name in the header (other columns are ignored); a
//! row with too few or too many fields, a cell that is not valid UTF-8, and a cell that is not
//! what its column holds are errors naming the file, the line (1-based, the header is line 1)
//! and the column.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Why a table could not be read.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A required column is missing from the header.
    #[error("{path}: line 1: missing column `{column}` (need {needed})")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The missing column.
        column: &'static str,
        /// All required columns, for the message.
        needed: String,
    },
    /// A cell is not what its column holds.
    #[error("{path}: line {line}, column `{column}`: {reason}")]
    Cell {
        /// The file.
        path: PathBuf,
        /// 1-based line number (the header is line 1).
        line: u64,
        /// The column's name.
        column: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The table is malformed as CSV (e.g. a row with too few fields).
    #[error("{path}: line {line}: {reason}")]
    Row {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        reason: String,
    },
}

/// Where the input's line-end bytes are, noted as the csv reader pulls bytes through: a record's
/// line is counted from them, because the csv crate's own line count is wrong for CRLF files and
/// blank lines (it counts a CRLF record as starting on the line before).
#[derive(Debug, Default)]
struct LineEnds {
    /// Offsets of the `\r` and `\n` bytes not yet passed (`true`: a `\n`), in order.
    marks: VecDeque<(u64, bool)>,
    /// `\n` bytes before the first mark still held.
    newlines_passed: u64,
}

impl LineEnds {
    /// The 1-based line of the record the csv crate places at byte `byte`: the crate puts a
    /// record's start just after the previous record's first terminator byte (on the `\n` of a
    /// CRLF, before any blank lines it skipped), so line-end bytes there are skipped first.
    /// Records come in order, so the marks before it are dropped as they are counted.
    fn line_at(&mut self, byte: u64) -> u64 {
        let mut at = byte;
        loop {
            while let Some(&(offset, newline)) = self.marks.front() {
                if offset >= at {
                    break;
                }
                self.marks.pop_front();
                self.newlines_passed += u64::from(newline);
            }
            match self.marks.front() {
                Some(&(offset, _)) if offset == at => at += 1,
                _ => break,
            }
        }
        1 + self.newlines_passed
    }
}

/// The input, noting its line ends into a shared [`LineEnds`].
struct Noting<R> {
    inner: R,
    offset: u64,
    ends: Rc<RefCell<LineEnds>>,
}

impl<R: Read> Read for Noting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        let mut ends = self.ends.borrow_mut();
        for (i, &b) in buf[..n].iter().enumerate() {
            if b == b'\n' || b == b'\r' {
                ends.marks.push_back((self.offset + i as u64, b == b'\n'));
            }
        }
        self.offset += n as u64;
        Ok(n)
    }
}

/// A CSV table being read row by row.
pub struct Table<R: Read> {
    reader: csv::Reader<Noting<R>>,
    ends: Rc<RefCell<LineEnds>>,
    headers: csv::StringRecord,
    path: PathBuf,
    record: csv::StringRecord,
    rows: u64,
}

impl Table<std::fs::File> {
    /// Open the table at `path`.
    pub fn open(path: &Path) -> Result<Self, TableError> {
        let file = std::fs::File::open(path).map_err(|e| TableError::Read { path: path.to_owned(), message: e.to_string() })?;
        Table::from_reader(file, path)
    }
}

impl<R: Read> Table<R> {
    /// Read a table from `input`; `path` names it in errors. Reads the header.
    pub fn from_reader(input: R, path: &Path) -> Result<Self, TableError> {
        let ends = Rc::new(RefCell::new(LineEnds::default()));
        let mut reader = csv::ReaderBuilder::new().has_headers(true).trim(csv::Trim::All).from_reader(Noting { inner: input, offset: 0, ends: ends.clone() });
        let headers = reader.headers().map_err(|e| csv_error(path, &e, 1, None))?.clone();
        Ok(Table { reader, ends, headers, path: path.to_owned(), record: csv::StringRecord::new(), rows: 0 })
    }

    /// The positions of `names` in the header; a missing one is an error naming all of them.
    pub fn columns<const N: usize>(&self, names: [&'static str; N]) -> Result<[usize; N], TableError> {
        let mut index = [0usize; N];
        for (slot, name) in index.iter_mut().zip(names) {
            *slot = self.column(name).ok_or_else(|| TableError::MissingColumn { path: self.path.clone(), column: name, needed: names.join(", ") })?;
        }
        Ok(index)
    }

    /// The position of an optional column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.headers.iter().position(|h| h == name)
    }

    /// Data rows read so far.
    pub fn rows_read(&self) -> u64 {
        self.rows
    }

    /// The next data row, or `None` at the end.
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>, TableError> {
        match self.reader.read_record(&mut self.record) {
            Ok(true) => {}
            Ok(false) => return Ok(None),
            Err(e) => {
                let line = e.position().map_or(self.rows + 2, |p| self.ends.borrow_mut().line_at(p.byte()));
                return Err(csv_error(&self.path, &e, line, Some(&self.headers)));
            }
        }
        let line = self.record.position().map_or(self.rows + 2, |p| self.ends.borrow_mut().line_at(p.byte()));
        self.rows += 1;
        Ok(Some(Row { record: &self.record, path: &self.path, line }))
    }

    /// Read the rest of the table (still checking that it is CSV); the data rows read in all.
    pub fn count_rows(&mut self) -> Result<u64, TableError> {
        while self.next_row()?.is_some() {}
        Ok(self.rows)
    }
}

/// One data row of a [`Table`].
pub struct Row<'a> {
    record: &'a csv::StringRecord,
    path: &'a Path,
    line: u64,
}

impl Row<'_> {
    /// The row's 1-based line in the file.
    pub fn line(&self) -> u64 {
        self.line
    }

    /// The text of the cell at `index`, of the column `column`.
    pub fn text(&self, index: usize, column: &str) -> Result<&str, TableError> {
        self.record.get(index).ok_or_else(|| TableError::Row { path: self.path.to_owned(), line: self.line, reason: format!("too few fields for column `{column}`") })
    }

    /// A finite number.
    pub fn number(&self, index: usize, column: &str) -> Result<f64, TableError> {
        let text = self.text(index, column)?;
        let value: f64 = text.parse().map_err(|_| self.bad(column, format!("`{text}` is not a number")))?;
        if !value.is_finite() {
            return Err(self.bad(column, format!("`{text}` is not a finite number")));
        }
        Ok(value)
    }

    /// An unsigned integer.
    pub fn unsigned(&self, index: usize, column: &str) -> Result<u64, TableError> {
        let text = self.text(index, column)?;
        text.parse::<u64>().map_err(|_| self.bad(column, format!("`{text}` is not an unsigned integer")))
    }

    /// The error of a cell of `column` that is not what the column holds.
    pub fn bad(&self, column: &str, reason: String) -> TableError {
        TableError::Cell { path: self.path.to_owned(), line: self.line, column: column.to_owned(), reason }
    }
}

/// The table error of a csv error at `line`; a cell that is not UTF-8 is named by its column
/// (from `headers`, once they are read).
fn csv_error(path: &Path, e: &csv::Error, line: u64, headers: Option<&csv::StringRecord>) -> TableError {
    match e.kind() {
        csv::ErrorKind::Io(io) => TableError::Read { path: path.to_owned(), message: io.to_string() },
        csv::ErrorKind::UnequalLengths { expected_len, len, .. } => TableError::Row {
            path: path.to_owned(),
            line,
            reason: format!("{len} fields, but the header has {expected_len}"),
        },
        csv::ErrorKind::Utf8 { err, .. } => match headers.and_then(|h| h.get(err.field())) {
            Some(column) => TableError::Cell { path: path.to_owned(), line, column: column.to_owned(), reason: "not valid UTF-8".into() },
            None => TableError::Row { path: path.to_owned(), line, reason: format!("field {} is not valid UTF-8", err.field() + 1) },
        },
        _ => TableError::Row { path: path.to_owned(), line, reason: e.to_string() },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The line of each data row of `text`, and the error line of a malformed one.
    fn lines(text: &str) -> Vec<Result<u64, u64>> {
        let mut t = Table::from_reader(text.as_bytes(), Path::new("t.csv")).unwrap();
        let mut out = Vec::new();
        loop {
            match t.next_row() {
                Ok(Some(row)) => out.push(Ok(row.line())),
                Ok(None) => break,
                Err(TableError::Row { line, .. }) => {
                    out.push(Err(line));
                    break;
                }
                Err(e) => panic!("{e}"),
            }
        }
        out
    }

    #[test]
    fn lines_are_counted_right_for_lf_crlf_blank_lines_and_quoted_newlines() {
        assert_eq!(lines("a,b\n1,2\n3,4\n"), [Ok(2), Ok(3)]);
        assert_eq!(lines("a,b\r\n1,2\r\n3,4\r\n"), [Ok(2), Ok(3)]);
        assert_eq!(lines("a,b\r\n\r\n1,2\r\n\r\n\r\n3,4"), [Ok(3), Ok(6)]);
        assert_eq!(lines("a,b\n\n1,2\n3,4\n"), [Ok(3), Ok(4)]);
        assert_eq!(lines("a,b\n\"x\ny\",2\n3,4\n"), [Ok(2), Ok(4)], "a quoted newline is inside its record");
        assert_eq!(lines("a,b\r\n1,2\r\n3\r\n"), [Ok(2), Err(3)], "a short row is named by its own line");
    }

    #[test]
    fn a_cell_that_is_not_utf8_is_named_by_line_and_column() {
        let mut t = Table::from_reader(&b"t,x\r\n0,1\r\n1,\xff\xfe\r\n"[..], Path::new("t.csv")).unwrap();
        assert!(t.next_row().is_ok());
        let e = t.next_row().err().expect("invalid UTF-8 is refused").to_string();
        assert!(e.contains("line 3, column `x`") && e.contains("UTF-8"), "{e}");
    }

    #[test]
    fn a_bad_cell_of_a_crlf_file_names_its_line_not_the_one_before() {
        let mut t = Table::from_reader("t,x\r\n0,1\r\n1,abc\r\n".as_bytes(), Path::new("t.csv")).unwrap();
        let [x] = t.columns(["x"]).unwrap();
        assert!(t.next_row().unwrap().unwrap().number(x, "x").is_ok());
        let e = t.next_row().unwrap().unwrap().number(x, "x").unwrap_err().to_string();
        assert!(e.contains("line 3, column `x`"), "{e}");
    }
}
