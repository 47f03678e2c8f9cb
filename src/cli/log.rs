//! Reading measurement logs: CSV with a header row, one row per sample.
//!
//! Only the requested columns are kept (converted to SI as they are read), so memory grows with
//! the nominated signals, not with the width of the log. A cell that is not a number is refused
//! with the file, line and column; a missing column is refused with the close matches among the
//! log's headers; time must increase strictly, and a non-uniform sample rate is reported as a
//! warning (the filter is designed for the mean rate).

use super::error::InputError;
use super::units::Unit;
use super::vehicle::{Input, Vehicle};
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
    ) -> Result<(crate::params::ChainParameters, Option<(f64, f64)>), InputError> {
        let mut params = vehicle.parameters.clone();
        let Some((start_s, end_s)) = vehicle.auto_zero_window_s else {
            return Ok((params, None));
        };
        let time = self.time_s();
        let first = time.partition_point(|&t| t < start_s);
        let end = time.partition_point(|&t| t <= end_s);
        let wheel = crate::stages::conditioning::auto_zero(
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
    if super::mdf::is_mdf(path) {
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

/// Reads the requested columns of a CSV log with a header row.
///
/// A plain log (see [`read_plain`]) is split by this module itself; any other, and any log
/// with a problem, is read by the `csv` crate, which also words every error. Both give the
/// same columns bit for bit.
pub fn read_columns(path: &Path, requests: &[ColumnRequest]) -> Result<Columns, InputError> {
    if super::mdf::is_mdf(path) {
        return super::mdf::read_columns(path, requests);
    }
    match read_plain(path, requests) {
        Some(columns) => Ok(columns),
        None => read_with_csv(path, requests),
    }
}

/// The columns of a plain log, `None` for any other log and for any problem (the `csv`
/// reader then reads it again and reports the problem). Plain: printable ASCII and tabs
/// without quotes, `\n` or `\r\n` line ends, the header first, as many cells in every
/// non-empty line as in the header, every nominated cell readable, at least one data row.
/// Empty lines are skipped, as the `csv` reader does; lines are numbered as it numbers them.
fn read_plain(path: &Path, requests: &[ColumnRequest]) -> Option<Columns> {
    let file = std::fs::File::open(path).ok()?;
    let size = file.metadata().map(|m| m.len()).unwrap_or(0);
    let progress = progress_bar(path, size);
    let columns = split_plain(path, requests, size, progress.wrap_read(file));
    progress.finish_and_clear();
    columns
}

/// [`read_plain`] of the log text `log` (from `path`, `size` bytes).
fn split_plain(
    path: &Path,
    requests: &[ColumnRequest],
    size: u64,
    log: impl std::io::Read,
) -> Option<Columns> {
    use std::io::BufRead;
    let mut reader = std::io::BufReader::with_capacity(1 << 16, log);
    let mut text: Vec<u8> = Vec::with_capacity(256);
    // Where each cell of the current line ends (the index of its comma or the line's end).
    let mut cell_ends: Vec<usize> = Vec::with_capacity(64);
    // Per request: its cell index; the number of cells of the header.
    let mut indices: Vec<usize> = Vec::new();
    let mut header_cells = 0;
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); requests.len()];
    let mut line_number = 0u64;
    let mut first_data_line = 0;
    let mut data_rows = 0usize;
    loop {
        text.clear();
        if reader.read_until(b'\n', &mut text).ok()? == 0 {
            break;
        }
        line_number += 1;
        let mut line = text.as_slice();
        let mut crlf = false;
        if let Some(rest) = line.strip_suffix(b"\n") {
            line = rest;
            if let Some(rest) = line.strip_suffix(b"\r") {
                line = rest;
                crlf = true;
            }
        }
        if line.is_empty() {
            continue;
        }
        // One pass without early exit (vectorized) checks the line is plain, a second, free
        // of branches, records where each cell ends: every index is written, and the count
        // moves on at a comma.
        let plain = line.iter().fold(true, |plain, &b| {
            plain & (b == b'\t' || ((b' '..0x7f).contains(&b) && b != b'"'))
        });
        if !plain {
            return None;
        }
        cell_ends.resize(line.len() + 1, 0);
        let mut cells = 0;
        for (k, &b) in line.iter().enumerate() {
            cell_ends[cells] = k;
            cells += usize::from(b == b',');
        }
        cell_ends.truncate(cells);
        cell_ends.push(line.len());
        let cell = |i: usize| {
            let start = if i == 0 { 0 } else { cell_ends[i - 1] + 1 };
            &line[start..cell_ends[i]]
        };
        if header_cells == 0 {
            // The `csv` reader numbers a record by the line ends it has consumed when it starts
            // reading it: the header's `\n`, but of a `\r\n` only the `\r`. So the first data
            // row is "line" `header + 1` after a `\n` and `header` after a `\r\n`, whatever
            // empty lines follow.
            first_data_line = line_number + u64::from(!crlf);
            // ASCII only, so trimming ASCII white space is `str::trim`.
            header_cells = cell_ends.len();
            for request in requests {
                let wanted = request.column.as_bytes();
                indices.push((0..header_cells).position(|i| cell(i).trim_ascii() == wanted)?);
            }
            continue;
        }
        if cell_ends.len() != header_cells {
            return None;
        }
        if data_rows == 0 {
            // Room for as many rows as lines of this length fit in the log (given back below).
            let rows = usize::try_from(size / text.len() as u64).unwrap_or(0) + 16;
            for column in &mut values {
                column.reserve(rows);
            }
        }
        data_rows += 1;
        for ((request, &index), column) in requests.iter().zip(&indices).zip(values.iter_mut()) {
            let raw = cell(index);
            let value = crate::table::csv::parse_plain_decimal(raw.trim_ascii())
                .or_else(|| parse_cell_bytes(raw, request.flag))?;
            column.push(match request.unit {
                Some(unit) => unit.to_si(value),
                None => value,
            });
        }
    }
    if data_rows == 0 {
        return None;
    }
    for column in &mut values {
        column.shrink_to_fit();
    }
    Some(Columns {
        path: path.to_path_buf(),
        values,
        first_data_line,
    })
}

/// [`read_columns`] through the `csv` reader alone.
fn read_with_csv(path: &Path, requests: &[ColumnRequest]) -> Result<Columns, InputError> {
    let file = std::fs::File::open(path).map_err(|source| InputError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let size = file.metadata().map(|m| m.len()).unwrap_or(0);
    let progress = progress_bar(path, size);
    let reader = progress.wrap_read(file);
    // Fields are read as bytes and only the nominated cells are trimmed and parsed.
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(true)
        .buffer_capacity(1 << 16)
        .from_reader(reader);

    let csv_error = |error: csv::Error| match error.position() {
        Some(position) => InputError::Line {
            path: path.to_path_buf(),
            line: position.line(),
            message: csv_message(&error),
        },
        None => InputError::File {
            path: path.to_path_buf(),
            message: csv_message(&error),
        },
    };

    let headers: Vec<String> = csv
        .headers()
        .map_err(csv_error)?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    let mut indices = Vec::with_capacity(requests.len());
    for request in requests {
        match headers.iter().position(|h| *h == request.column) {
            Some(index) => indices.push(index),
            None => {
                return Err(InputError::MissingColumn {
                    path: path.to_path_buf(),
                    column: request.column.clone(),
                    nominated_as: request.nominated_as.clone(),
                    hint: close_matches_hint(&request.column, &headers),
                });
            }
        }
    }

    let mut values: Vec<Vec<f64>> = vec![Vec::new(); requests.len()];
    let mut record = csv::ByteRecord::new();
    let mut first_data_line = 0;
    while csv.read_byte_record(&mut record).map_err(csv_error)? {
        let line = record.position().map(|p| p.line()).unwrap_or(0);
        if first_data_line == 0 {
            first_data_line = line;
        }
        for ((request, &index), column) in requests.iter().zip(&indices).zip(values.iter_mut()) {
            let raw = record.get(index).unwrap_or(b"");
            let value = parse_cell_bytes(raw, request.flag).ok_or_else(|| {
                let text = String::from_utf8_lossy(raw);
                let cell = text.trim();
                InputError::Cell {
                    path: path.to_path_buf(),
                    line,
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
            })?;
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
        first_data_line,
    })
}

/// All header names of a log (for `spectrum` on a raw column).
pub fn headers(path: &Path) -> Result<Vec<String>, InputError> {
    if super::mdf::is_mdf(path) {
        return super::mdf::headers(path);
    }
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|error| InputError::File {
            path: path.to_path_buf(),
            message: csv_message(&error),
        })?;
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
/// Plain decimals (`12.5`, `-3`) are read without `str::parse`, to the same value.
fn parse_cell_bytes(raw: &[u8], flag: bool) -> Option<f64> {
    let trimmed = raw.trim_ascii();
    if let Some(value) = crate::table::csv::parse_plain_decimal(trimmed) {
        return Some(value);
    }
    let parsed = std::str::from_utf8(trimmed)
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
    use proptest::prelude::any;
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

    /// Both readers on the log `text`: the same columns bit for bit (or the `csv` reader's
    /// error); returns whether the plain reader read it.
    fn assert_readers_agree(text: &str, requests: &[ColumnRequest]) -> bool {
        let file = write(text);
        let by_csv = read_with_csv(file.path(), requests);
        let plain = read_plain(file.path(), requests);
        let read = read_columns(file.path(), requests);
        match (&by_csv, &read) {
            (Ok(a), Ok(b)) => {
                let bits = |c: &Columns| -> Vec<Vec<u64>> {
                    c.values
                        .iter()
                        .map(|v| v.iter().map(|x| x.to_bits()).collect())
                        .collect()
                };
                assert_eq!(bits(a), bits(b), "{text:?}");
                assert_eq!(a.first_data_line, b.first_data_line, "{text:?}");
            }
            (a, b) => assert_eq!(
                a.as_ref().map_err(ToString::to_string).err(),
                b.as_ref().map_err(ToString::to_string).err(),
                "{text:?}"
            ),
        }
        if let Some(columns) = &plain {
            assert!(
                by_csv.is_ok(),
                "the plain reader read what the csv reader refuses"
            );
            assert_eq!(columns.values.len(), requests.len());
        }
        plain.is_some()
    }

    fn log_requests() -> Vec<ColumnRequest> {
        let mut flag = request("lu", None);
        flag.flag = true;
        vec![
            request("n", Some(Unit::Rpm)),
            request("time", None),
            flag,
            request("T", Some(Unit::DegC)),
        ]
    }

    #[test]
    fn plain_logs_read_as_the_csv_reader_reads_them() {
        let requests = log_requests();
        for text in [
            "time,n,lu,T\n0.00,3000,1,82.5\n0.01,1500.25,0,-3\n",
            // CRLF, no final line end, padded cells and header names, empty lines.
            "time , n,lu,\tT\r\n\r\n0.00, 3000 ,1,82.5\r\n\n0.01,1e3,0,+7",
            "\n\ntime,n,lu,T\n0.00,3000,1,82.5\n\n\n0.01,-0,0,0.000000000000000000001\n",
            // Cells `str::parse` reads but the plain decimals do not: exponents, long digits.
            "time,n,lu,T\n1e-3,12345678901234567890,1,inf\n0.002,NaN,0,-1.5E2\n",
            // Flags as words.
            "time,n,lu,T\n0.00,3000,true,82\n0.01,3000,FALSE,82\n",
            // Line numbers as the csv reader counts them after a CRLF header and empty lines.
            "\r\n\ntime,n,lu,T\r\n\r\n\n0.00,3000,1,82\r\n",
            "\n\ntime,n,lu,T\n\r\n\n0.00,3000,1,82\r\n",
        ] {
            assert!(assert_readers_agree(text, &requests), "{text:?}");
        }
    }

    #[test]
    fn other_logs_are_left_to_the_csv_reader() {
        let requests = log_requests();
        for text in [
            // Quotes, a no-break space, a lone CR, a bad cell, a short row,
            // a missing column, no data rows, an empty file.
            "time,n,lu,T\n\"0.00\",3000,1,82\n",
            "time,n,lu,T\n0.00,\u{a0}3000,1,82\n",
            "time,n,lu,T\r0.00,3000,1,82\r",
            "time,n,lu,T\n0.00,3000,1,82\n0.01,abc,1,82\n",
            "time,n,lu,T\n0.00,3000,1,82\n0.01,3000,1\n",
            "time,N,lu,T\n0.00,3000,1,82\n",
            "time,n,lu,T\n",
            "",
        ] {
            assert!(!assert_readers_agree(text, &requests), "{text:?}");
        }
    }

    proptest::proptest! {
        #[test]
        fn random_logs_read_alike(
            rows in proptest::collection::vec(
                (proptest::collection::vec(-1e5f64..1e5, 4), 0usize..6, any::<bool>()),
                1..40,
            ),
            crlf: bool,
            blank_every in 2usize..9,
        ) {
            let end = if crlf { "\r\n" } else { "\n" };
            let mut text = format!("x,time,n, lu ,T{end}");
            for (k, (cells, decimals, flag)) in rows.iter().enumerate() {
                let d = *decimals;
                text.push_str(&format!(
                    "{:.d$},{k},{:.d$},{},{:e}{end}",
                    cells[0],
                    cells[1],
                    u8::from(*flag),
                    cells[2],
                ));
                if k % blank_every == 0 {
                    text.push_str(end);
                }
            }
            proptest::prop_assert!(assert_readers_agree(&text, &log_requests()));
        }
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
