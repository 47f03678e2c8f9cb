//! CSV input files that drive component inputs.
//!
//! Format: a header row; the first column is the time in s (any name, values non-decreasing);
//! each further column is named `component.variable` (for a single FMU, the plain variable name
//! also works). Cells are numbers; `true`/`false` are read as 1/0. A column that drives a
//! String variable holds text (taken as it is, quoted or not) and is sampled and held.
//!
//! Sampling at a communication point `t` follows `fmpy.simulate_fmu`'s `Input` class, so the
//! same file gives the same inputs in both tools:
//! - Real variables with variability `continuous`: linear interpolation
//!   `v = w0·v0 + w1·v1`, `w0 = (t1 − t)/(t1 − t0)`, `w1 = 1 − w0`; at a repeated time stamp
//!   (a step in the signal) the value *after* the step is used;
//! - all others (Integer, Boolean, Enumeration, discrete or tunable Real): sample-and-hold of the
//!   last sample at or before `t` (the last of repeated time stamps);
//! - before the first sample the first value, after the last sample the last value is held.
//!
//! Times are compared with `math.isclose` semantics (relative tolerance 1e-9).

use std::path::{Path, PathBuf};

/// Errors reading an input file.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be read or is not CSV.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// A cell is not a number.
    #[error(
        "{path}: line {line}, column {column} (\"{name}\"): cannot read \"{text}\" as a number"
    )]
    Cell {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        column: usize,
        /// Column name.
        name: String,
        /// The cell.
        text: String,
    },
    /// The time column goes backwards or is not finite.
    #[error(
        "{path}: line {line}: time {} is not finite or smaller than the previous time {}",
        crate::num::short(*.time),
        crate::num::short(*.previous)
    )]
    Time {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u64,
        /// The offending time.
        time: f64,
        /// The time before.
        previous: f64,
    },
}

/// A table read from an input file.
#[derive(Debug, Clone, PartialEq)]
pub struct InputTable {
    /// The file.
    pub path: PathBuf,
    /// Time column.
    pub time: Vec<f64>,
    /// `(column name, values)` for every other numeric column, in file order.
    pub columns: Vec<(String, Vec<f64>)>,
    /// `(column name, texts)` for every column read as text (see [`InputTable::read_with`]),
    /// in file order.
    pub texts: Vec<(String, Vec<String>)>,
}

/// `text.trim()`, without the Unicode scan when both ends are printable ASCII (a number's are).
fn trim(text: &str) -> &str {
    match (text.as_bytes().first(), text.as_bytes().last()) {
        (Some(a), Some(b)) if a.is_ascii_graphic() && b.is_ascii_graphic() => text,
        _ => text.trim(),
    }
}

fn parse_cell(text: &str) -> Option<f64> {
    let t = trim(text);
    match t {
        "true" | "True" | "TRUE" => Some(1.0),
        "false" | "False" | "FALSE" => Some(0.0),
        _ => t.parse::<f64>().ok(),
    }
}

impl InputTable {
    /// Reads an input CSV file whose columns are all numbers.
    pub fn read(path: &Path) -> Result<Self, InputError> {
        Self::read_with(path, &|_| false)
    }

    /// Reads an input CSV file; the columns whose name `is_text` accepts (those driving
    /// String variables) are kept as text, every other cell must be a number.
    ///
    /// Cells are read as bytes into one reused record; each is trimmed (like `str::trim`) and
    /// parsed on its own, so no numeric row allocates.
    pub fn read_with(path: &Path, is_text: &dyn Fn(&str) -> bool) -> Result<Self, InputError> {
        let read_err = |message: String| InputError::Read {
            path: path.to_path_buf(),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(path)
            .map_err(|e| read_err(e.to_string()))?;
        let headers: Vec<String> = reader
            .headers()
            .map_err(|e| read_err(e.to_string()))?
            .iter()
            .map(|h| h.trim().to_string())
            .collect();
        if headers.len() < 2 {
            return Err(read_err(
                "expected a time column and at least one input column in the header".into(),
            ));
        }
        let mut time = Vec::new();
        // Where each file column goes: `Err(j)` the j-th text column, `Ok(j)` the j-th numeric.
        let mut places = vec![Ok(0)];
        let (mut columns, mut texts) = (Vec::new(), Vec::new());
        for h in &headers[1..] {
            if is_text(h) {
                places.push(Err(texts.len()));
                texts.push((h.clone(), Vec::new()));
            } else {
                places.push(Ok(columns.len()));
                columns.push((h.clone(), Vec::new()));
            }
        }
        let mut record = csv::ByteRecord::new();
        while reader
            .read_byte_record(&mut record)
            .map_err(|e| read_err(e.to_string()))?
        {
            let line = record.position().map_or(0, |p| p.line());
            // One UTF-8 check per row; a cell is then a slice of the row's text (`None` where a
            // cell is not valid UTF-8 on its own).
            let row = std::str::from_utf8(record.as_slice()).ok();
            for (i, cell) in record.iter().enumerate() {
                let text = match (row, record.range(i)) {
                    (Some(row), Some(range)) => row.get(range),
                    _ => std::str::from_utf8(cell).ok(),
                };
                if let Some(Err(j)) = places.get(i) {
                    let texts: &mut Vec<String> = &mut texts[*j].1;
                    texts.push(String::from_utf8_lossy(cell).into_owned());
                    continue;
                }
                let value = text.and_then(parse_cell).ok_or_else(|| InputError::Cell {
                    path: path.to_path_buf(),
                    line,
                    column: i + 1,
                    name: headers[i].clone(),
                    text: String::from_utf8_lossy(cell).trim().to_string(),
                })?;
                if i == 0 {
                    let previous = time.last().copied().unwrap_or(f64::NEG_INFINITY);
                    if !value.is_finite() || value < previous {
                        return Err(InputError::Time {
                            path: path.to_path_buf(),
                            line,
                            time: value,
                            previous,
                        });
                    }
                    time.push(value);
                } else if let Some(Ok(j)) = places.get(i) {
                    columns[*j].1.push(value);
                }
            }
        }
        if time.is_empty() {
            return Err(read_err("the file has no data rows".into()));
        }
        Ok(Self {
            path: path.to_path_buf(),
            time,
            columns,
            texts,
        })
    }
}

/// How a column is sampled between its time stamps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Linear (continuous Real inputs).
    Linear,
    /// Sample-and-hold (everything else).
    Hold,
}

/// `math.isclose(a, b)` with the default relative tolerance 1e-9.
pub fn isclose(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// Where a time `t` falls in a time column: what [`sample`] needs of it, found once for every
/// column of the same table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    linear: Pick,
    hold: Pick,
}

/// Which value, or which blend of two neighbours, a column gives at a [`Position`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pick {
    /// The first value (`NaN` for an empty column).
    First,
    /// The value at this index.
    At(usize),
    /// `w0·values[i − 1] + w1·values[i]`.
    Blend { i: usize, w0: f64, w1: f64 },
}

/// Locates `t` in `time`; `cursor` remembers the position between calls with non-decreasing
/// `t` (it is reset when `t` goes back).
pub fn locate(time: &[f64], t: f64, cursor: &mut usize) -> Position {
    let n = time.len();
    if n < 2 {
        return Position {
            linear: Pick::First,
            hold: Pick::First,
        };
    }
    // i0 = first index with time[i0] >= t (numpy.searchsorted, side='left').
    if *cursor > n || (*cursor > 0 && time[*cursor - 1] >= t) {
        *cursor = 0;
    }
    while *cursor < n && time[*cursor] < t {
        *cursor += 1;
    }
    let mut i0 = *cursor;
    if i0 == 0 {
        return Position {
            linear: Pick::At(0),
            hold: Pick::At(0),
        };
    }
    if i0 == n {
        return Position {
            linear: Pick::At(n - 1),
            hold: Pick::At(n - 1),
        };
    }
    let mut i = i0 - 1;
    while i + 1 < n && (time[i + 1] < t || isclose(t, time[i + 1])) {
        i += 1;
    }
    let hold = Pick::At(i);
    let linear = if isclose(t, time[i0]) && i0 < n - 1 && isclose(time[i0], time[i0 + 1]) {
        while i0 < n - 1 && isclose(time[i0], time[i0 + 1]) {
            i0 += 1;
        }
        Pick::At(i0)
    } else {
        let (t0, t1) = (time[i0 - 1], time[i0]);
        let w0 = (t1 - t) / (t1 - t0);
        let w1 = 1.0 - w0;
        Pick::Blend { i: i0, w0, w1 }
    };
    Position { linear, hold }
}

/// The value of the column `values` at `position` (found by [`locate`] in its table's time
/// column).
pub fn value_at(values: &[f64], position: &Position, how: Interpolation) -> f64 {
    let pick = match how {
        Interpolation::Linear => position.linear,
        Interpolation::Hold => position.hold,
    };
    match pick {
        Pick::First => values.first().copied().unwrap_or(f64::NAN),
        Pick::At(i) => values[i],
        Pick::Blend { i, w0, w1 } => w0 * values[i - 1] + w1 * values[i],
    }
}

/// The text of a String column at `position`: sample-and-hold, like every non-Real column.
pub fn text_at<'a>(values: &'a [String], position: &Position) -> &'a str {
    match position.hold {
        Pick::First => values.first().map_or("", String::as_str),
        Pick::At(i) | Pick::Blend { i, .. } => &values[i],
    }
}

/// Samples `values` (over `time`) at `t`; `cursor` remembers the position between calls with
/// non-decreasing `t` (it is reset when `t` goes back).
pub fn sample(time: &[f64], values: &[f64], t: f64, how: Interpolation, cursor: &mut usize) -> f64 {
    value_at(values, &locate(time, t, cursor), how)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_and_hold_follow_fmpy() {
        // A ramp 0 → 1 over [0, 1], a step to 5 at t = 2 (repeated time stamp), then 5 held.
        let time = [0.0, 1.0, 2.0, 2.0, 3.0];
        let v = [0.0, 1.0, 1.0, 5.0, 5.0];
        let mut c = 0;
        let lin = |t: f64, c: &mut usize| sample(&time, &v, t, Interpolation::Linear, c);
        assert_eq!(lin(-1.0, &mut c), 0.0); // before the first sample: first value
        assert_eq!(lin(0.25, &mut c), 0.25); // w0 = 0.75, w1 = 0.25
        assert_eq!(lin(1.0, &mut c), 1.0);
        assert_eq!(lin(1.5, &mut c), 1.0);
        assert_eq!(lin(2.0, &mut c), 5.0); // at the step: value after it
        assert_eq!(lin(2.5, &mut c), 5.0);
        assert_eq!(lin(9.0, &mut c), 5.0); // after the last sample: last value
        let mut c = 0;
        let hold = |t: f64, c: &mut usize| sample(&time, &v, t, Interpolation::Hold, c);
        assert_eq!(hold(0.5, &mut c), 0.0);
        assert_eq!(hold(0.999, &mut c), 0.0);
        assert_eq!(hold(1.0, &mut c), 1.0);
        assert_eq!(hold(2.0, &mut c), 5.0);
        // Going back in time resets the cursor.
        assert_eq!(hold(0.5, &mut c), 0.0);
    }

    #[test]
    fn reads_and_checks_files() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("in.csv");
        std::fs::write(&p, "time,a.u,a.flag\n0,1.5,true\n0.1,2,false\n").unwrap();
        let t = InputTable::read(&p).unwrap();
        assert_eq!(t.time, [0.0, 0.1]);
        assert_eq!(t.columns[0], ("a.u".to_string(), vec![1.5, 2.0]));
        assert_eq!(t.columns[1].1, [1.0, 0.0]);

        // Headers and cells are trimmed (also inside quotes and of Unicode white space).
        std::fs::write(
            &p,
            " time , a.u ,\"b.v\"\n 0 ,\" 1.5\t\",\u{a0}2\u{2003}\n0.5,-3e-1 ,\u{0b}7\u{0b}\n",
        )
        .unwrap();
        let t = InputTable::read(&p).unwrap();
        assert_eq!(t.time, [0.0, 0.5]);
        assert_eq!(t.columns[0], ("a.u".to_string(), vec![1.5, -0.3]));
        assert_eq!(t.columns[1], ("b.v".to_string(), vec![2.0, 7.0]));
        assert_eq!(trim(" x "), "x");
        assert_eq!(trim("1.5"), "1.5");
        assert_eq!(trim(""), "");

        // Blank lines are skipped, quoted cells read like plain ones, line numbers are the
        // file's, and so is the last line without a newline.
        std::fs::write(&p, "time,a.u\n\n0, 1.5\n0.25,-2e-3\n\n0.5,7").unwrap();
        let plain = InputTable::read(&p).unwrap();
        std::fs::write(&p, "time,\"a.u\"\n\n0, 1.5\n0.25,\"-2e-3\"\n\n0.5,7\n").unwrap();
        let quoted = InputTable::read(&p).unwrap();
        assert_eq!(plain.time, [0.0, 0.25, 0.5]);
        assert_eq!(plain.columns, [("a.u".to_string(), vec![1.5, -0.002, 7.0])]);
        assert_eq!(quoted.time, plain.time);
        assert_eq!(quoted.columns, plain.columns);
        std::fs::write(&p, "time,a.u\n\n0,1\n0.1,x\n").unwrap();
        let msg = InputTable::read(&p).unwrap_err().to_string();
        assert!(msg.contains("line 4, column 2 (\"a.u\")"), "{msg}");
        std::fs::write(&p, "time,a.u\n0,1\n0.1,2,3\n").unwrap();
        let msg = InputTable::read(&p).unwrap_err().to_string();
        assert!(msg.contains("line: 3") && msg.contains("3 fields"), "{msg}");

        std::fs::write(&p, "time,a.u\n0,1\n0.1,x\n").unwrap();
        let msg = InputTable::read(&p).unwrap_err().to_string();
        assert!(
            msg.contains("line 3, column 2 (\"a.u\")") && msg.contains("\"x\""),
            "{msg}"
        );
        std::fs::write(&p, "time,a.u\n0.2,1\n0.1,1\n").unwrap();
        let msg = InputTable::read(&p).unwrap_err().to_string();
        assert!(msg.contains("line 3") && msg.contains("0.2"), "{msg}");
    }

    #[test]
    fn text_columns_are_kept_as_they_are_and_held() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("in.csv");
        std::fs::write(&p, "time,a.u,a.name\n0,1,\" Ann, Lee\"\n1,2,Bo\n").unwrap();
        let t = InputTable::read_with(&p, &|name| name == "a.name").unwrap();
        assert_eq!(t.columns, [("a.u".to_string(), vec![1.0, 2.0])]);
        assert_eq!(
            t.texts,
            [(
                "a.name".to_string(),
                vec![" Ann, Lee".to_string(), "Bo".to_string()]
            )]
        );
        let values = &t.texts[0].1;
        let mut c = 0;
        for (time, expected) in [
            (-1.0, " Ann, Lee"),
            (0.5, " Ann, Lee"),
            (1.0, "Bo"),
            (7.0, "Bo"),
        ] {
            assert_eq!(text_at(values, &locate(&t.time, time, &mut c)), expected);
        }
        // Read as numbers, the same column is refused with its cell.
        let msg = InputTable::read(&p).unwrap_err().to_string();
        assert!(
            msg.contains("cannot read \"Ann, Lee\" as a number"),
            "{msg}"
        );
    }
}
