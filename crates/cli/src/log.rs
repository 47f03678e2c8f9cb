//! Reading measurement logs: CSV with a header row, one row per sample.
//!
//! The log is read by the `csv` crate from a regular file of at most
//! [`input_file::MAX_INPUT_BYTES`]. Only the requested columns are kept (converted to SI as they
//! are read), so memory grows with the nominated signals, not with the width of the log. Two
//! columns of one name are refused with both positions; a cell that is not a number is refused
//! with the file, line and column; a missing column is refused with the close matches among the
//! log's headers; time must increase strictly, and a non-uniform sample rate is reported as a
//! warning (the filter is designed for the mean rate).

use super::error::InputError;
use super::input_file;
use super::units::Unit;
use super::vehicle::{Input, Vehicle};
use crankcheck::table::csv::RecordLines;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

/// Logs larger than this show a progress bar (on a terminal).
const PROGRESS_MIN_BYTES: u64 = 4 << 20;

/// One column to read from a log.
#[derive(Debug, Clone)]
pub struct ColumnRequest {
    /// The header name in the log.
    pub column: String,
    /// Its unit (`None`: kept as recorded).
    pub unit: Option<Unit>,
    /// Accept `true`/`false` as 1/0.
    pub flag: bool,
    /// Where the name comes from, for the missing-column message (`engineSpeed`).
    pub nominated_as: String,
}

/// The columns read from a log, in the order requested.
#[derive(Debug, Clone)]
pub struct Columns {
    pub path: PathBuf,
    pub values: Vec<Vec<f64>>,
    /// The log's line of the first data row (for messages about samples).
    pub first_data_line: u64,
}

/// The time base and every chain input of one log, SI units.
#[derive(Debug, Clone)]
pub struct NominatedLog {
    pub path: PathBuf,
    /// Indexed like [`Input::ALL`] (`[0]` is time).
    columns: Vec<Vec<f64>>,
    /// Problems that do not stop the run (non-uniform sampling).
    pub warnings: Vec<String>,
    /// The log's line of the first sample.
    pub first_data_line: u64,
}

impl NominatedLog {
    /// A log of `columns` indexed like [`Input::ALL`] (for logs not read from CSV).
    pub fn from_columns(path: PathBuf, columns: Vec<Vec<f64>>, warnings: Vec<String>) -> Self {
        NominatedLog {
            path,
            columns,
            warnings,
            first_data_line: 0,
        }
    }

    /// The samples of `input` (SI units; gear as a number; lock-up as 0/1).
    pub fn get(&self, input: Input) -> &[f64] {
        &self.columns[input.index()]
    }

    pub fn time_s(&self) -> &[f64] {
        self.get(Input::Time)
    }

    pub fn len(&self) -> usize {
        self.columns[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Mean sample step \[s\].
    pub fn mean_step_s(&self) -> f64 {
        mean_step(self.time_s())
    }
}

impl NominatedLog {
    /// The chain parameters for this log: `vehicle`'s, with the wheel sensor offsets taken
    /// from the standstill window when `auto_zero_window_s` is set (the offsets found are
    /// returned for reporting).
    pub fn parameters(
        &self,
        vehicle: &Vehicle,
    ) -> Result<(crankcheck::params::ChainParameters, Option<(f64, f64)>), InputError> {
        let mut params = vehicle.parameters.clone();
        let Some((start_s, end_s)) = vehicle.auto_zero_window_s else {
            return Ok((params, None));
        };
        let time = self.time_s();
        let first = time.partition_point(|&t| t < start_s);
        let end = time.partition_point(|&t| t <= end_s);
        let wheel = crankcheck::stages::conditioning::auto_zero(
            &params.wheel,
            self.get(Input::WheelTorqueLeft),
            self.get(Input::WheelTorqueRight),
            first..end,
        )
        .map_err(|error| InputError::File {
            path: self.path.clone(),
            message: format!(
                "auto-zero over {start_s}..{end_s} s (wheel_sensors.auto_zero_window_s in {}): \
                 {error}",
                vehicle.path.display()
            ),
        })?;
        params.wheel = wheel;
        Ok((params, Some((wheel.offset_left_nm, wheel.offset_right_nm))))
    }
}

/// Reads every nominated signal of `vehicle` from the log at `path`.
pub fn read_nominated(path: &Path, vehicle: &Vehicle) -> Result<NominatedLog, InputError> {
    if super::mdf::is_mdf(path)? {
        return super::mdf::read_nominated(path, vehicle);
    }
    let requests: Vec<ColumnRequest> = Input::ALL
        .iter()
        .map(|&input| {
            let n = vehicle.signal(input);
            ColumnRequest {
                column: n.column.clone(),
                unit: Some(n.unit),
                flag: input.is_flag(),
                nominated_as: format!("{} in {}", input.name(), vehicle.path.display()),
            }
        })
        .collect();
    let columns = read_columns(path, &requests)?;
    let warnings = check_time(&columns, 0)?;
    Ok(NominatedLog {
        path: columns.path,
        columns: columns.values,
        warnings,
        first_data_line: columns.first_data_line,
    })
}

/// Mean step of a time vector \[s\] (0 for fewer than two samples).
pub fn mean_step(time_s: &[f64]) -> f64 {
    match (time_s.first(), time_s.last()) {
        (Some(first), Some(last)) if time_s.len() > 1 => (last - first) / (time_s.len() - 1) as f64,
        _ => 0.0,
    }
}

/// Checks that column `index` of `columns` (time) increases strictly; returns a warning when
/// the step varies by more than 1 % around its median.
pub fn check_time(columns: &Columns, index: usize) -> Result<Vec<String>, InputError> {
    let time = &columns.values[index];
    if time.len() < 2 {
        return Err(InputError::File {
            path: columns.path.clone(),
            message: format!("{} sample(s): at least two are needed", time.len()),
        });
    }
    for (k, pair) in time.windows(2).enumerate() {
        if pair[1].partial_cmp(&pair[0]) != Some(std::cmp::Ordering::Greater) {
            return Err(InputError::Line {
                path: columns.path.clone(),
                line: columns.first_data_line + k as u64 + 1,
                message: format!(
                    "time does not increase: {} s follows {} s",
                    pair[1], pair[0]
                ),
            });
        }
    }
    let mut steps: Vec<f64> = time.windows(2).map(|p| p[1] - p[0]).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let (min, max) = (steps[0], steps[steps.len() - 1]);
    let mut warnings = Vec::new();
    if (max - median).abs() > 0.01 * median || (median - min).abs() > 0.01 * median {
        warnings.push(format!(
            "{}: non-uniform sampling: steps from {min:.6} s to {max:.6} s (median {median:.6} s); \
             the filter is designed for the mean rate",
            columns.path.display()
        ));
    }
    Ok(warnings)
}

/// A progress bar over the bytes of a log of `size` bytes (hidden for small logs).
fn progress_bar(path: &Path, size: u64) -> ProgressBar {
    if size < PROGRESS_MIN_BYTES {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(size);
    if let Ok(style) =
        ProgressStyle::with_template("{msg} {wide_bar} {bytes}/{total_bytes} ({eta})")
    {
        bar.set_style(style);
    }
    bar.set_message(format!("reading {}", path.display()));
    bar
}

/// Reads the requested columns of a CSV log with a header row (see [`super::input_file`] for
/// the files read).
///
/// The header names are trimmed and must be distinct; only the requested cells of each row are
/// trimmed and parsed. Every refusal names the log's physical line (see [`RecordLines`]).
pub fn read_columns(path: &Path, requests: &[ColumnRequest]) -> Result<Columns, InputError> {
    if super::mdf::is_mdf(path)? {
        return super::mdf::read_columns(path, requests);
    }
    let (file, size) = input_file::open(path)?;
    let progress = progress_bar(path, size);
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(true)
        .buffer_capacity(1 << 16)
        .from_reader(progress.wrap_read(file));
    let csv_error = |error: csv::Error| match error.position() {
        Some(position) => InputError::Line {
            path: path.to_path_buf(),
            line: physical_line(path, position),
            message: csv_message(&error),
        },
        None => InputError::File {
            path: path.to_path_buf(),
            message: csv_message(&error),
        },
    };
    let header = csv.headers().map_err(csv_error)?.clone();
    let headers: Vec<String> = header.iter().map(|h| h.trim().to_string()).collect();
    if let Some((first, second)) = duplicate(&headers) {
        return Err(InputError::Line {
            path: path.to_path_buf(),
            line: header.position().map_or(1, |p| physical_line(path, p)),
            message: format!(
                "columns {} and {} are both named `{}`, expected distinct names",
                first + 1,
                second + 1,
                headers[first]
            ),
        });
    }
    let indices = requests
        .iter()
        .map(|request| column_index(path, request, &headers))
        .collect::<Result<Vec<usize>, InputError>>()?;

    let mut values: Vec<Vec<f64>> = vec![Vec::new(); requests.len()];
    let mut record = csv::ByteRecord::new();
    let mut first_data_line = None;
    while csv.read_byte_record(&mut record).map_err(csv_error)? {
        if first_data_line.is_none() {
            first_data_line = Some(record.position().map_or(0, |p| physical_line(path, p)));
            // Room for as many rows as rows of this length fit in the log (given back below).
            let row_bytes = record.as_slice().len() + record.len();
            let rows = usize::try_from(size / row_bytes.max(1) as u64).unwrap_or(0) + 16;
            for column in &mut values {
                column.reserve(rows);
            }
        }
        for ((request, &index), column) in requests.iter().zip(&indices).zip(values.iter_mut()) {
            let raw = record.get(index).unwrap_or(b"");
            let value = parse_cell_bytes(raw, request.flag)
                .ok_or_else(|| cell_error(path, &record, index, request))?;
            column.push(match request.unit {
                Some(unit) => unit.to_si(value),
                None => value,
            });
        }
    }
    // Give back the spare capacity of the growing columns.
    for column in &mut values {
        column.shrink_to_fit();
    }
    progress.finish_and_clear();
    Ok(Columns {
        path: path.to_path_buf(),
        values,
        first_data_line: first_data_line.unwrap_or(0),
    })
}

/// The positions (0-based) of the first two equal names of `headers`, if any (empty names,
/// as trailing commas give, name no column and may repeat).
fn duplicate(headers: &[String]) -> Option<(usize, usize)> {
    let mut sorted: Vec<(&String, usize)> = headers
        .iter()
        .zip(0..)
        .filter(|(name, _)| !name.is_empty())
        .collect();
    sorted.sort();
    sorted
        .windows(2)
        .filter(|pair| pair[0].0 == pair[1].0)
        .map(|pair| (pair[0].1, pair[1].1))
        .min_by_key(|&(_, second)| second)
}

/// The index of the requested column among `headers`, or the missing-column error with the
/// close matches.
fn column_index(
    path: &Path,
    request: &ColumnRequest,
    headers: &[String],
) -> Result<usize, InputError> {
    headers
        .iter()
        .position(|h| *h == request.column)
        .ok_or_else(|| InputError::MissingColumn {
            path: path.to_path_buf(),
            column: request.column.clone(),
            nominated_as: request.nominated_as.clone(),
            hint: close_matches_hint(&request.column, headers),
        })
}

/// The error of cell `index` of `record` that is no number.
#[cold]
fn cell_error(
    path: &Path,
    record: &csv::ByteRecord,
    index: usize,
    request: &ColumnRequest,
) -> InputError {
    let text = String::from_utf8_lossy(record.get(index).unwrap_or(b""));
    let cell = text.trim();
    InputError::Cell {
        path: path.to_path_buf(),
        line: record.position().map_or(0, |p| physical_line(path, p)),
        column_index: index + 1,
        column: request.column.clone(),
        message: if cell.is_empty() {
            "empty cell, expected a number".to_string()
        } else if request.flag {
            format!("expected a number or true/false, found `{cell}`")
        } else {
            format!("expected a number, found `{cell}`")
        },
    }
}

/// The physical line of the record the `csv` crate places at `position` in the log at `path`
/// (its own line numbers skip blank lines and lag behind `\r\n`): the log is read again up to
/// there, which is done for messages and the first data row only. The crate's line if the log
/// cannot be read again.
fn physical_line(path: &Path, position: &csv::Position) -> u64 {
    input_file::open(path)
        .and_then(|(file, _)| {
            RecordLines::new(std::io::BufReader::new(file))
                .line_at(position.byte())
                .map_err(|source| InputError::Read {
                    path: path.to_path_buf(),
                    source,
                })
        })
        .unwrap_or(position.line())
}

/// All header names of a log, trimmed (for `spectrum` on a raw column).
pub fn headers(path: &Path) -> Result<Vec<String>, InputError> {
    if super::mdf::is_mdf(path)? {
        return super::mdf::headers(path);
    }
    let (file, _) = input_file::open(path)?;
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(file);
    Ok(csv
        .headers()
        .map_err(|error| InputError::File {
            path: path.to_path_buf(),
            message: csv_message(&error),
        })?
        .iter()
        .map(str::to_string)
        .collect())
}

fn csv_message(error: &csv::Error) -> String {
    match error.kind() {
        csv::ErrorKind::Io(io) => io.to_string(),
        csv::ErrorKind::Utf8 { err, .. } => format!("not UTF-8 text: {err}"),
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields, but the header has {expected_len}"),
        _ => error.to_string(),
    }
}

/// A cell's value from its bytes: surrounding ASCII white space is skipped; a cell that does
/// not parse so is tried again as UTF-8 text trimmed of any Unicode white space.
fn parse_cell_bytes(raw: &[u8], flag: bool) -> Option<f64> {
    let parsed = std::str::from_utf8(raw.trim_ascii())
        .ok()
        .and_then(|cell| parse_cell(cell, flag));
    parsed.or_else(|| {
        std::str::from_utf8(raw)
            .ok()
            .and_then(|cell| parse_cell(cell.trim(), flag))
    })
}

fn parse_cell(cell: &str, flag: bool) -> Option<f64> {
    if flag {
        if cell.eq_ignore_ascii_case("true") {
            return Some(1.0);
        }
        if cell.eq_ignore_ascii_case("false") {
            return Some(0.0);
        }
    }
    cell.parse::<f64>().ok()
}

/// "; close matches: `a`, `b`" from the headers most similar to `wanted` (or, for a short
/// header list without a close match, all of them).
pub fn close_matches_hint(wanted: &str, headers: &[String]) -> String {
    let wanted_lower = wanted.to_lowercase();
    let mut scored: Vec<(f64, &String)> = headers
        .iter()
        .map(|h| {
            let h_lower = h.to_lowercase();
            let mut score = strsim::jaro_winkler(&wanted_lower, &h_lower);
            if h_lower.contains(&wanted_lower) || wanted_lower.contains(&h_lower) {
                score = score.max(0.9);
            }
            (score, h)
        })
        .filter(|(score, _)| *score >= 0.8)
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then_with(|| a.1.cmp(b.1)));
    if !scored.is_empty() {
        let names: Vec<String> = scored
            .iter()
            .take(5)
            .map(|(_, h)| format!("`{h}`"))
            .collect();
        format!("; close matches: {}", names.join(", "))
    } else if headers.len() <= 20 {
        let names: Vec<String> = headers.iter().map(|h| format!("`{h}`")).collect();
        format!("; the log's columns are: {}", names.join(", "))
    } else {
        format!("; no close match among the log's {} columns", headers.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn write(text: &str) -> tempfile::NamedTempFile {
        let mut file = tempfile::NamedTempFile::new().expect("temp file");
        file.write_all(text.as_bytes()).expect("write");
        file
    }

    fn request(column: &str, unit: Option<Unit>) -> ColumnRequest {
        ColumnRequest {
            column: column.to_string(),
            unit,
            flag: false,
            nominated_as: "engineSpeed in vehicle.toml".to_string(),
        }
    }

    #[test]
    fn reads_requested_columns_in_si() {
        let file = write("time,nEng,other\n0.00,3000,x\n0.01, 1500 ,y\n");
        let columns = read_columns(
            file.path(),
            &[request("nEng", Some(Unit::Rpm)), request("time", None)],
        )
        .expect("readable");
        // 3000 rpm = 100π rad/s; 1500 rpm = 50π rad/s.
        assert!((columns.values[0][0] - 100.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!((columns.values[0][1] - 50.0 * std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(columns.values[1], vec![0.0, 0.01]);
        assert_eq!(columns.first_data_line, 2);
    }

    #[test]
    fn non_numeric_cell_names_line_and_column() {
        let file = write("time,nEng\n0.00,3000\n0.01,3000\n0.02,abc\n");
        let error = read_columns(file.path(), &[request("nEng", None)]).unwrap_err();
        let message = error.to_string();
        assert!(message.contains(":4: column 2 `nEng`"), "{message}");
        assert!(message.contains("found `abc`"), "{message}");
    }

    #[test]
    fn missing_column_lists_close_matches() {
        let file = write("time,sVcEc_n_Eng,sVcTc_n_Turb\n0,1,2\n");
        let message = read_columns(file.path(), &[request("sVcEc_n_Engine", None)])
            .unwrap_err()
            .to_string();
        assert!(message.contains("no column `sVcEc_n_Engine`"), "{message}");
        assert!(
            message.contains("close matches: `sVcEc_n_Eng`"),
            "{message}"
        );
        assert!(message.contains("engineSpeed"), "{message}");
    }

    #[test]
    fn ragged_row_names_its_line() {
        let file = write("time,a\n0,1\n0.01,2,3\n");
        let message = read_columns(file.path(), &[request("a", None)])
            .unwrap_err()
            .to_string();
        assert!(message.contains(":3:"), "{message}");
        assert!(
            message.contains("3 fields, but the header has 2"),
            "{message}"
        );
    }

    #[test]
    fn flags_accept_words() {
        let file = write("lu\ntrue\n0\nFALSE\n1\n");
        let mut r = request("lu", None);
        r.flag = true;
        let columns = read_columns(file.path(), &[r]).expect("readable");
        assert_eq!(columns.values[0], vec![1.0, 0.0, 0.0, 1.0]);
    }

    #[test]
    fn cells_are_trimmed_of_white_space() {
        // Tabs and spaces around ASCII numbers; a no-break space (U+00A0) around another.
        let file = write(" a ,b\n\t2.5 ,x\n\u{a0}-1e3\u{a0},y\n");
        let columns = read_columns(file.path(), &[request("a", None)]).expect("readable");
        assert_eq!(columns.values[0], vec![2.5, -1000.0]);
    }

    #[test]
    fn bad_cell_is_quoted_trimmed_and_empty_cell_named() {
        let file = write("time,a\n0,  x1 \n");
        let message = read_columns(file.path(), &[request("a", None)])
            .unwrap_err()
            .to_string();
        assert!(message.contains(":2: column 2 `a`"), "{message}");
        assert!(message.contains("found `x1`"), "{message}");
        let file = write("time,a\n0,1\n0.01,   \n");
        let message = read_columns(file.path(), &[request("a", None)])
            .unwrap_err()
            .to_string();
        assert!(message.contains(":3: column 2 `a`"), "{message}");
        assert!(message.contains("empty cell"), "{message}");
    }

    #[test]
    fn other_forms_of_numbers_and_line_ends_read_alike() {
        // CRLF and no final line end, padded header names, empty lines, exponents, a sign,
        // `inf` and `NaN` (refused later, by the time check and the chain), flags as words.
        let mut flag = request("lu", None);
        flag.flag = true;
        let requests = [request("time", None), request("n", None), flag];
        let file =
            write("time , n,lu\r\n\r\n1e-3, +3000 ,TRUE\r\n\n0.002,-1.5E2,0\r\n3e-3,inf,false");
        let columns = read_columns(file.path(), &requests).expect("readable");
        assert_eq!(columns.values[0], vec![0.001, 0.002, 0.003]);
        assert_eq!(columns.values[1], vec![3000.0, -150.0, f64::INFINITY]);
        assert_eq!(columns.values[2], vec![1.0, 0.0, 0.0]);
        assert_eq!(columns.first_data_line, 3);
        let file = write("time,n\n0,NaN\n");
        let columns = read_columns(file.path(), &requests[..2]).expect("readable");
        assert!(columns.values[1][0].is_nan());
    }

    #[test]
    fn errors_name_the_physical_line() {
        // The `csv` crate's own line numbers are short of 4 in each (it skips the blank lines
        // and counts a `\r\n` late).
        for text in [
            "time,a\r\n0,1\r\n0,2\r\n0.01,x\r\n",
            "time,a\n\n0,1\n0.01,x\n",
            "\ntime,a\n0,1\n0.01,x\n",
        ] {
            let file = write(text);
            let message = read_columns(file.path(), &[request("a", None)])
                .unwrap_err()
                .to_string();
            assert!(message.contains(":4: column 2 `a`"), "{text:?}: {message}");
        }
        let file = write("time,a\r\n\r\n0,1\r\n0,2,3\r\n");
        let message = read_columns(file.path(), &[request("a", None)])
            .unwrap_err()
            .to_string();
        assert!(message.contains(":4: 3 fields"), "{message}");
    }

    #[test]
    fn duplicate_column_names_are_refused_with_both_positions() {
        let file = write("time,a,b, a\n0,1,2,3\n");
        let message = read_columns(file.path(), &[request("time", None)])
            .unwrap_err()
            .to_string();
        assert!(
            message.ends_with(":1: columns 2 and 4 are both named `a`, expected distinct names"),
            "{message}"
        );
        // Empty names (trailing commas) name no column and may repeat.
        let file = write("time,a,,\n0,1,,\n");
        let columns = read_columns(file.path(), &[request("a", None)]).expect("readable");
        assert_eq!(columns.values[0], vec![1.0]);
    }

    #[cfg(unix)]
    #[test]
    fn only_regular_files_are_read() {
        let message = read_columns(Path::new("/dev/zero"), &[request("a", None)])
            .unwrap_err()
            .to_string();
        assert!(
            message.starts_with("/dev/zero: not a regular file"),
            "{message}"
        );
        let message = headers(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(
            message.starts_with("/dev/zero: not a regular file"),
            "{message}"
        );
    }

    #[test]
    fn time_must_increase() {
        let columns = Columns {
            path: PathBuf::from("log.csv"),
            values: vec![vec![0.0, 0.01, 0.02, 0.02]],
            first_data_line: 2,
        };
        // Samples are on lines 2..5; the repeated time is the fourth sample, line 5.
        let message = check_time(&columns, 0).unwrap_err().to_string();
        assert!(
            message.starts_with("log.csv:5: time does not increase"),
            "{message}"
        );
    }

    #[test]
    fn non_uniform_time_warns() {
        let columns = Columns {
            path: PathBuf::from("log.csv"),
            values: vec![vec![0.0, 0.01, 0.02, 0.04, 0.05]],
            first_data_line: 2,
        };
        let warnings = check_time(&columns, 0).expect("increasing");
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("non-uniform"));
        let uniform = Columns {
            values: vec![vec![0.0, 0.01, 0.02, 0.03]],
            ..columns
        };
        assert!(check_time(&uniform, 0).expect("increasing").is_empty());
    }
}
