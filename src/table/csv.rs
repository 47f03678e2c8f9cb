//! CSV form of the tables (spec §4), parsed from text and written to text.
//!
//! Long form, a header row, one row per grid point, so engineers can edit them in a
//! spreadsheet:
//!
//! * loss maps (gearbox loss, oil pump loss): `gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm`
//! * converter factor: `speed_ratio,factor`
//! * residual loss: `speed_rpm,residual_Nm`
//!
//! Display units in the files (°C, rpm) are converted to SI on parsing (K, rad/s) and back
//! on writing.
//!
//! Rules checked, each refusal naming the source, the line and the column (header name):
//! exact header; a number in every number column (an integer in `gear`); finite values;
//! rows in strictly increasing order of the axis columns — for a loss map lexicographically
//! by (`gear`, `oil_temperature_degC`, `speed_rpm`, `torque_Nm`), the last fastest, so an
//! axis that goes backwards is "not increasing" and a repeated point is a "duplicate grid
//! point"; and a complete grid per gear (every combination of that gear's temperature,
//! speed and torque values present; a gap is reported at the row where the missing point
//! should have been). Different gears may have different grids.
//! A UTF-8 byte-order mark and blank space around cells are ignored.

use std::fmt::{self, Write as _};

use thiserror::Error;

use super::{Axis, Curve, GridTable, LossMap};

/// Header of a loss map file.
pub const LOSS_MAP_HEADER: [&str; 5] = [
    "gear",
    "oil_temperature_degC",
    "speed_rpm",
    "torque_Nm",
    "loss_Nm",
];
/// Header of a converter factor file.
pub const CONVERTER_HEADER: [&str; 2] = ["speed_ratio", "factor"];
/// Header of a residual loss file.
pub const RESIDUAL_HEADER: [&str; 2] = ["speed_rpm", "residual_Nm"];

const KELVIN_AT_0_DEGC: f64 = 273.15;
const RAD_S_PER_RPM: f64 = std::f64::consts::PI / 30.0;

/// What is wrong with a table file.
#[derive(Debug, Clone, PartialEq)]
pub enum CsvErrorKind {
    /// The text has no header row.
    Empty,
    /// A header cell differs from the expected header (`found` is `None` when the header
    /// is too short); the error's column is the expected name (or the unexpected one).
    Header {
        /// The whole expected header row.
        expected: String,
        /// 1-based position of the cell.
        position: usize,
        found: Option<String>,
    },
    /// A row has the wrong number of fields.
    FieldCount { expected: usize, found: usize },
    /// A cell that should hold a number holds something else.
    NotANumber { found: String },
    /// A cell of the `gear` column is not an integer.
    NotAnInteger { found: String },
    /// A number that is infinite or NaN.
    NotFinite { found: String },
    /// An axis value that does not increase where it must.
    NotIncreasing { previous: f64, found: f64 },
    /// The same grid point twice.
    DuplicatePoint { first_line: u64 },
    /// A grid point without a row.
    MissingPoint { point: String },
    /// No data rows.
    NoRows,
    /// The CSV reader itself failed (e.g. bad quoting, invalid UTF-8).
    Syntax(String),
}

impl fmt::Display for CsvErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "empty file, expected a header row"),
            Self::Header {
                expected,
                position,
                found: Some(found),
            } => write!(
                f,
                "header cell {position} is {found:?}, expected the header {expected:?}"
            ),
            Self::Header {
                expected,
                found: None,
                ..
            } => write!(
                f,
                "missing from the header, expected the header {expected:?}"
            ),
            Self::FieldCount { expected, found } => {
                write!(f, "expected {expected} fields, found {found}")
            }
            Self::NotANumber { found } => write!(f, "expected a number, found {found:?}"),
            Self::NotAnInteger { found } => write!(f, "expected an integer, found {found:?}"),
            Self::NotFinite { found } => write!(f, "expected a finite number, found {found:?}"),
            Self::NotIncreasing { previous, found } => write!(
                f,
                "axis not strictly increasing: {found} follows {previous}"
            ),
            Self::DuplicatePoint { first_line } => {
                write!(f, "duplicate grid point (first given on line {first_line})")
            }
            Self::MissingPoint { point } => {
                write!(f, "incomplete grid: no row for grid point {point}")
            }
            Self::NoRows => write!(f, "no data rows"),
            Self::Syntax(message) => write!(f, "{message}"),
        }
    }
}

/// A refused table file: `source:line: column "name": what`.
#[derive(Debug, Clone, PartialEq, Error)]
pub struct CsvError {
    /// The name the caller gave the text (normally the file name).
    pub source_name: String,
    /// 1-based line number, when the problem has one.
    pub line: Option<u64>,
    /// The column's header name, when the problem is in one column.
    pub column: Option<String>,
    pub kind: CsvErrorKind,
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source_name)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": ")?;
        if let Some(column) = &self.column {
            write!(f, "column {column:?}: ")?;
        }
        write!(f, "{}", self.kind)
    }
}

struct Ctx<'a> {
    source: &'a str,
}

impl Ctx<'_> {
    fn err(&self, line: Option<u64>, column: Option<&str>, kind: CsvErrorKind) -> CsvError {
        CsvError {
            source_name: self.source.to_string(),
            line,
            column: column.map(str::to_string),
            kind,
        }
    }
}

/// Rows of the text after a checked header: `(line, fields)`.
fn read_rows(
    ctx: &Ctx<'_>,
    text: &str,
    header: &[&str],
) -> Result<Vec<(u64, Vec<String>)>, CsvError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(::csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut rows = Vec::new();
    let mut saw_header = false;
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map(|p| p.line());
            ctx.err(line, None, CsvErrorKind::Syntax(e.to_string()))
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let fields: Vec<String> = record.iter().map(str::to_string).collect();
        if fields.iter().all(String::is_empty) {
            continue;
        }
        if !saw_header {
            saw_header = true;
            let expected = header.join(",");
            for (i, name) in header.iter().enumerate() {
                let found = fields.get(i);
                if found.map(String::as_str) != Some(*name) {
                    return Err(ctx.err(
                        Some(line),
                        Some(name),
                        CsvErrorKind::Header {
                            expected,
                            position: i + 1,
                            found: found.cloned(),
                        },
                    ));
                }
            }
            if let Some(extra) = fields.get(header.len()) {
                return Err(ctx.err(
                    Some(line),
                    Some(extra),
                    CsvErrorKind::Header {
                        expected,
                        position: header.len() + 1,
                        found: Some(extra.clone()),
                    },
                ));
            }
            continue;
        }
        if fields.len() != header.len() {
            // A short row names its first missing column.
            return Err(ctx.err(
                Some(line),
                header.get(fields.len()).copied(),
                CsvErrorKind::FieldCount {
                    expected: header.len(),
                    found: fields.len(),
                },
            ));
        }
        rows.push((line, fields));
    }
    if !saw_header {
        return Err(ctx.err(None, None, CsvErrorKind::Empty));
    }
    if rows.is_empty() {
        return Err(ctx.err(None, None, CsvErrorKind::NoRows));
    }
    Ok(rows)
}

/// The rows of `text` when it is plain: ASCII without quotes and without control characters
/// other than tabs and line ends (`\n`, `\r\n`), a blank-free header equal to `header` first,
/// `N` cells in every other non-blank row. Cells are trimmed of spaces and tabs and rows whose
/// cells are all empty are skipped, as [`read_rows`] does; the rows are `(line, cells)` as
/// [`read_rows`] numbers them. `None` otherwise (also for a text without data rows): that text
/// goes through the CSV reader, which also words the errors.
fn simple_rows<'t, const N: usize>(
    text: &'t str,
    header: &[&str; N],
) -> Option<Vec<(u64, [&'t str; N])>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let bytes = text.as_bytes();
    // One pass without early exit (vectorized): printable ASCII but `"`, tabs, line ends.
    let plain = bytes.iter().fold(true, |plain, &b| {
        plain & (matches!(b, b'\t' | b'\n' | b'\r') || ((b' '..=b'~').contains(&b) && b != b'"'))
    });
    if !plain {
        return None;
    }
    let mut rows = Vec::with_capacity(bytes.iter().filter(|&&b| b == b'\n').count());
    let mut saw_header = false;
    let mut line = 0u64;
    let mut pos = 0;
    while pos < bytes.len() {
        line += 1;
        let (cells, count, next) = line_cells::<N>(bytes, pos)?;
        pos = next;
        if cells.iter().all(|c| c.is_empty()) {
            continue;
        }
        if count != N {
            return None;
        }
        // The text is ASCII, so every cell is text.
        let mut row = [""; N];
        for (text, cell) in row.iter_mut().zip(cells) {
            *text = std::str::from_utf8(cell).ok()?;
        }
        if saw_header {
            rows.push((line, row));
        } else if row == *header {
            saw_header = true;
        } else {
            return None;
        }
    }
    (!rows.is_empty()).then_some(rows)
}

/// Builds a table from the data rows of `text`: from [`simple_rows`] when the text is plain
/// and `build` accepts it, otherwise from the CSV reader's [`read_rows`], so that every
/// refusal is worded by one path.
fn with_rows<T, const N: usize>(
    source: &str,
    text: &str,
    header: &[&str; N],
    build: impl Fn(&Ctx<'_>, &[(u64, [&str; N])]) -> Result<T, CsvError>,
) -> Result<T, CsvError> {
    let ctx = Ctx { source };
    if let Some(rows) = simple_rows(text, header)
        && let Ok(table) = build(&ctx, &rows)
    {
        return Ok(table);
    }
    by_csv_reader(&ctx, text, header, build)
}

/// [`with_rows`] through the CSV reader alone.
fn by_csv_reader<T, const N: usize>(
    ctx: &Ctx<'_>,
    text: &str,
    header: &[&str; N],
    build: impl Fn(&Ctx<'_>, &[(u64, [&str; N])]) -> Result<T, CsvError>,
) -> Result<T, CsvError> {
    let owned = read_rows(ctx, text, header)?;
    // `read_rows` returns rows of exactly `N` fields.
    let rows: Vec<(u64, [&str; N])> = owned
        .iter()
        .map(|(line, fields)| (*line, std::array::from_fn(|k| fields[k].as_str())))
        .collect();
    build(ctx, &rows)
}

/// Powers of ten that are exact in `f64`: `10^0 … 10^22`.
const EXACT_POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The value of a plain decimal `[+-]digits[.digits]` (at least one digit) whose digits,
/// read as an integer `m`, are at most 2^53 and which has at most 22 digits after the
/// point: `±m / 10^f`, both operands exact, so the one correctly rounded division gives the
/// correctly rounded value, the one `str::parse::<f64>` gives. `None` for every other text
/// (exponents, more digits, `inf`, white space, anything invalid): parse those with
/// `str::parse`. Measurement logs and tables written with fixed decimals take this path.
#[inline]
pub fn parse_plain_decimal(cell: &[u8]) -> Option<f64> {
    let (negative, text) = match cell.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, cell),
    };
    // Up to 19 digits fit in a u64 (< 10^19 < 2^64); the limit 2^53 is checked after.
    if text.len() > 20 {
        return None;
    }
    let mut mantissa: u64 = 0;
    let mut digits = 0usize;
    let mut digits_before_point = None;
    for &c in text {
        let d = c.wrapping_sub(b'0');
        if d < 10 {
            mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
            digits += 1;
        } else if c == b'.' && digits_before_point.is_none() {
            digits_before_point = Some(digits);
        } else {
            return None;
        }
    }
    if digits == 0 || digits > 19 || mantissa > 1 << 53 {
        return None;
    }
    let fraction_digits = digits - digits_before_point.unwrap_or(digits);
    let scale = EXACT_POWERS_OF_TEN.get(fraction_digits)?;
    // `mantissa` ≤ 2^53 converts exactly.
    let magnitude = mantissa as f64 / scale;
    Some(if negative { -magnitude } else { magnitude })
}

/// `str::parse::<f64>` of `cell`, through [`parse_plain_decimal`] when it applies.
fn parse_f64(cell: &str) -> Option<f64> {
    parse_plain_decimal(cell.as_bytes()).or_else(|| cell.parse().ok())
}

#[inline]
fn number(ctx: &Ctx<'_>, line: u64, column: &str, cell: &str) -> Result<f64, CsvError> {
    match parse_f64(cell) {
        Some(value) if value.is_finite() => Ok(value),
        other => Err(not_a_number(ctx, line, column, cell, other.is_some())),
    }
}

/// The error of a cell that is no finite number (`parsed`: it is a number, not finite).
#[cold]
#[inline(never)]
fn not_a_number(ctx: &Ctx<'_>, line: u64, column: &str, cell: &str, parsed: bool) -> CsvError {
    let found = cell.to_string();
    let kind = if parsed {
        CsvErrorKind::NotFinite { found }
    } else {
        CsvErrorKind::NotANumber { found }
    };
    ctx.err(Some(line), Some(column), kind)
}

#[inline]
fn integer(ctx: &Ctx<'_>, line: u64, column: &str, cell: &str) -> Result<i32, CsvError> {
    cell.parse()
        .map_err(|_| not_an_integer(ctx, line, column, cell))
}

#[cold]
#[inline(never)]
fn not_an_integer(ctx: &Ctx<'_>, line: u64, column: &str, cell: &str) -> CsvError {
    ctx.err(
        Some(line),
        Some(column),
        CsvErrorKind::NotAnInteger {
            found: cell.to_string(),
        },
    )
}

/// Parses a 1-D table `x,y` with `x` strictly increasing; `x_to_si` converts the axis.
fn parse_curve(
    source: &str,
    text: &str,
    header: [&str; 2],
    x_to_si: f64,
) -> Result<Curve, CsvError> {
    with_rows(source, text, &header, |ctx, rows| {
        curve_from_rows(ctx, rows, header, x_to_si)
    })
}

fn curve_from_rows(
    ctx: &Ctx<'_>,
    rows: &[(u64, [&str; 2])],
    header: [&str; 2],
    x_to_si: f64,
) -> Result<Curve, CsvError> {
    let mut x: Vec<f64> = Vec::with_capacity(rows.len());
    let mut y = Vec::with_capacity(rows.len());
    let mut previous: Option<(f64, u64)> = None;
    for (line, fields) in rows {
        let xv = number(ctx, *line, header[0], fields[0])?;
        let yv = number(ctx, *line, header[1], fields[1])?;
        if let Some((p, first_line)) = previous {
            if xv == p {
                return Err(ctx.err(
                    Some(*line),
                    Some(header[0]),
                    CsvErrorKind::DuplicatePoint { first_line },
                ));
            }
            if xv < p {
                return Err(ctx.err(
                    Some(*line),
                    Some(header[0]),
                    CsvErrorKind::NotIncreasing {
                        previous: p,
                        found: xv,
                    },
                ));
            }
        }
        previous = Some((xv, *line));
        x.push(xv * x_to_si);
        y.push(yv);
    }
    // Scaling by a positive factor keeps the order, but two distinct close values could
    // round to one: report that as a duplicate at the later row.
    Curve::new(x, y)
        .map_err(|e| ctx.err(None, Some(header[0]), CsvErrorKind::Syntax(e.to_string())))
}

/// Parses a converter factor table (`speed_ratio,factor`).
pub fn parse_converter(source: &str, text: &str) -> Result<Curve, CsvError> {
    parse_curve(source, text, CONVERTER_HEADER, 1.0)
}

/// Parses a residual loss table (`speed_rpm,residual_Nm`); the axis becomes rad/s.
pub fn parse_residual(source: &str, text: &str) -> Result<Curve, CsvError> {
    parse_curve(source, text, RESIDUAL_HEADER, RAD_S_PER_RPM)
}

struct LossRow {
    line: u64,
    key: [f64; 3],
    loss: f64,
}

/// One data row of a loss map as numbers: its line, gear, axis values in the file's units
/// and loss.
#[derive(Debug, Clone, Copy)]
struct LossPoint {
    line: u64,
    gear: i32,
    key: [f64; 3],
    loss: f64,
}

/// Parses a loss map (`gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm`); the axes
/// become K, rad/s and N·m.
///
/// Tables as they are written (plain numbers, see [`plain_loss_points`]) are read in one
/// pass over the text; any other text, and every refusal, goes through [`with_rows`], so the
/// result and the wording of each error do not depend on the path.
pub fn parse_loss_map(source: &str, text: &str) -> Result<LossMap, CsvError> {
    let ctx = Ctx { source };
    if let Some(points) = plain_loss_points(text)
        && let Ok(map) = loss_map_from_points(&ctx, points.into_iter().map(Ok))
    {
        return Ok(map);
    }
    with_rows(source, text, &LOSS_MAP_HEADER, loss_map_from_rows)
}

/// Spaces and tabs around a cell (the blank space [`simple_rows`] trims in a plain text).
fn trim_blank(mut cell: &[u8]) -> &[u8] {
    while let [b' ' | b'\t', rest @ ..] = cell {
        cell = rest;
    }
    while let [rest @ .., b' ' | b'\t'] = cell {
        cell = rest;
    }
    cell
}

/// The first position from `pos` on that is not a space or a tab.
#[inline(always)]
fn skip_blank(bytes: &[u8], mut pos: usize) -> usize {
    while let Some(b' ' | b'\t') = bytes.get(pos) {
        pos += 1;
    }
    pos
}

/// The optional sign at `pos`: whether it is `-`, and the position after it.
#[inline(always)]
fn scan_sign(bytes: &[u8], pos: usize) -> (bool, usize) {
    match bytes.get(pos) {
        Some(b'-') => (true, pos + 1),
        Some(b'+') => (false, pos + 1),
        _ => (false, pos),
    }
}

/// The number cell that starts at `pos`, read in place: spaces and tabs, the text
/// [`parse_plain_decimal`] reads (with the same limits, to the same value), spaces and tabs.
/// Returns the value and the position of the first byte after the cell, which the caller
/// checks is the cell's end (a comma, a line end or the end of the text); `None` for any
/// other cell.
#[inline(always)]
fn scan_decimal(bytes: &[u8], pos: usize) -> Option<(f64, usize)> {
    let (negative, start) = scan_sign(bytes, skip_blank(bytes, pos));
    let mut pos = start;
    let mut mantissa: u64 = 0;
    let mut digits = 0usize;
    let mut digits_before_point = None;
    loop {
        match bytes.get(pos) {
            Some(&c) if c.is_ascii_digit() => {
                mantissa = mantissa
                    .wrapping_mul(10)
                    .wrapping_add(u64::from(c.wrapping_sub(b'0')));
                digits += 1;
            }
            Some(b'.') if digits_before_point.is_none() => digits_before_point = Some(digits),
            _ => break,
        }
        pos += 1;
    }
    if pos - start > 20 || digits == 0 || digits > 19 || mantissa > 1 << 53 {
        return None;
    }
    let fraction_digits = digits - digits_before_point.unwrap_or(digits);
    let scale = EXACT_POWERS_OF_TEN.get(fraction_digits)?;
    let magnitude = mantissa as f64 / scale;
    Some((
        if negative { -magnitude } else { magnitude },
        skip_blank(bytes, pos),
    ))
}

/// The `gear` cell that starts at `pos`, read in place: spaces and tabs, an optional sign
/// and one to nine digits (as `str::parse::<i32>` reads them), spaces and tabs; the value and
/// the position after the cell, as [`scan_decimal`].
#[inline(always)]
fn scan_gear(bytes: &[u8], pos: usize) -> Option<(i32, usize)> {
    let (negative, start) = scan_sign(bytes, skip_blank(bytes, pos));
    let mut pos = start;
    let mut value = 0i32;
    while let Some(&c) = bytes.get(pos)
        && c.is_ascii_digit()
        && pos - start < 9
    {
        value = value * 10 + i32::from(c - b'0');
        pos += 1;
    }
    if pos == start || bytes.get(pos).is_some_and(u8::is_ascii_digit) {
        return None;
    }
    Some((
        if negative { -value } else { value },
        skip_blank(bytes, pos),
    ))
}

/// The data row that starts at `pos` when it is five plain cells ([`scan_gear`], then four
/// [`scan_decimal`]) separated by commas and ended by `\n`, `\r\n` or the end of the text:
/// the row and the position of the next line.
#[inline]
fn scan_loss_point(bytes: &[u8], pos: usize, line: u64) -> Option<(LossPoint, usize)> {
    let comma = |at: usize| (bytes.get(at) == Some(&b',')).then_some(at + 1);
    let (gear, pos) = scan_gear(bytes, pos)?;
    let mut pos = comma(pos)?;
    let mut key = [0.0; 3];
    for k in &mut key {
        let (value, end) = scan_decimal(bytes, pos)?;
        *k = value;
        pos = comma(end)?;
    }
    let (loss, end) = scan_decimal(bytes, pos)?;
    let next = match bytes.get(end) {
        None => end,
        Some(b'\n') => end + 1,
        Some(b'\r') if bytes.get(end + 1) == Some(&b'\n') => end + 2,
        Some(_) => return None,
    };
    Some((
        LossPoint {
            line,
            gear,
            key,
            loss,
        },
        next,
    ))
}

/// The cells of the line that starts at `pos` (at most `N`, trimmed of spaces and tabs),
/// their number and the position of the next line; `None` for a line of more than `N`
/// cells or with a carriage return that is not part of `\r\n`.
fn line_cells<const N: usize>(bytes: &[u8], mut pos: usize) -> Option<([&[u8]; N], usize, usize)> {
    let mut cells = [&[][..]; N];
    let mut count = 0;
    let mut start = pos;
    let (end, next) = loop {
        match bytes.get(pos) {
            Some(b',') => {
                *cells.get_mut(count)? = trim_blank(bytes.get(start..pos)?);
                count += 1;
                pos += 1;
                start = pos;
            }
            Some(b'\n') => break (pos, pos + 1),
            Some(b'\r') if bytes.get(pos + 1) == Some(&b'\n') => break (pos, pos + 2),
            Some(b'\r') => return None,
            Some(_) => pos += 1,
            None => break (pos, pos),
        }
    };
    *cells.get_mut(count)? = trim_blank(bytes.get(start..end)?);
    Some((cells, count + 1, next))
}

/// The data rows of a loss map whose text is of the plainest form: lines ending in `\n` or
/// `\r\n`, an optional byte-order mark, blank lines (cells of spaces and tabs only, at most
/// five of them) anywhere, the header first, then rows of five cells trimmed of spaces and
/// tabs, the `gear` a signed integer of up to nine digits and every other cell a number
/// [`parse_plain_decimal`] reads. The lines are numbered as [`simple_rows`] numbers them and
/// the values are those [`loss_map_from_rows`] reads from the same cells. `None` for any
/// other text (also one without data rows).
fn plain_loss_points(text: &str) -> Option<Vec<LossPoint>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let bytes = text.as_bytes();
    let mut points = Vec::with_capacity(bytes.len() / 24 + 1);
    let mut saw_header = false;
    let mut line = 0u64;
    let mut pos = 0;
    while pos < bytes.len() {
        line += 1;
        if saw_header && let Some((point, next)) = scan_loss_point(bytes, pos, line) {
            points.push(point);
            pos = next;
            continue;
        }
        // The header, a blank line, or a line that is not plain.
        let (cells, count, next) = line_cells::<5>(bytes, pos)?;
        pos = next;
        if cells.iter().all(|c| c.is_empty()) {
            continue;
        }
        if saw_header
            || count != 5
            || cells
                .iter()
                .zip(LOSS_MAP_HEADER)
                .any(|(cell, name)| *cell != name.as_bytes())
        {
            return None;
        }
        saw_header = true;
    }
    (!points.is_empty()).then_some(points)
}

fn loss_map_from_rows(ctx: &Ctx<'_>, rows: &[(u64, [&str; 5])]) -> Result<LossMap, CsvError> {
    let h = LOSS_MAP_HEADER;
    // Lazily: a row's cells are read just before its order is checked, so the first
    // problem in the file is the one reported.
    let points = rows.iter().map(|(line, fields)| {
        let line = *line;
        let gear = integer(ctx, line, h[0], fields[0])?;
        let mut key = [0.0; 3];
        for d in 0..3 {
            key[d] = number(ctx, line, h[d + 1], fields[d + 1])?;
        }
        let loss = number(ctx, line, h[4], fields[4])?;
        Ok(LossPoint {
            line,
            gear,
            key,
            loss,
        })
    });
    loss_map_from_points(ctx, points)
}

/// The loss map of the rows `points` in file order: the order rules checked row by row,
/// then each gear's grid.
fn loss_map_from_points(
    ctx: &Ctx<'_>,
    points: impl Iterator<Item = Result<LossPoint, CsvError>>,
) -> Result<LossMap, CsvError> {
    let h = LOSS_MAP_HEADER;
    let mut blocks: Vec<(i32, Vec<LossRow>)> = Vec::new();
    let mut previous: Option<(i32, [f64; 3], u64)> = None;
    for point in points {
        let LossPoint {
            line,
            gear,
            key,
            loss,
        } = point?;
        if let Some((pg, pk, first_line)) = previous {
            if gear < pg {
                return Err(ctx.err(
                    Some(line),
                    Some(h[0]),
                    CsvErrorKind::NotIncreasing {
                        previous: f64::from(pg),
                        found: f64::from(gear),
                    },
                ));
            }
            if gear == pg {
                match (0..3).find(|&d| key[d] != pk[d]) {
                    None => {
                        return Err(ctx.err(
                            Some(line),
                            Some(h[3]),
                            CsvErrorKind::DuplicatePoint { first_line },
                        ));
                    }
                    Some(d) if key[d] < pk[d] => {
                        return Err(ctx.err(
                            Some(line),
                            Some(h[d + 1]),
                            CsvErrorKind::NotIncreasing {
                                previous: pk[d],
                                found: key[d],
                            },
                        ));
                    }
                    Some(_) => {}
                }
            }
        }
        previous = Some((gear, key, line));
        let row = LossRow { line, key, loss };
        match blocks.last_mut() {
            Some((g, block)) if *g == gear => block.push(row),
            _ => blocks.push((gear, vec![row])),
        }
    }

    let mut tables = Vec::with_capacity(blocks.len());
    for (gear, block) in blocks {
        if let Some((axes, values)) = complete_grid(&block) {
            tables.push((gear, grid_table(ctx, &block, &axes, values)?));
            continue;
        }
        // The axes are the distinct values seen for this gear, increasing.
        let mut axes: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        for row in &block {
            for (axis, &v) in axes.iter_mut().zip(&row.key) {
                axis.push(v);
            }
        }
        for axis in &mut axes {
            axis.sort_by(f64::total_cmp);
            axis.dedup();
        }
        let expected = axes[0].len() * axes[1].len() * axes[2].len();
        // Rows are strictly increasing, so the grid is complete iff the rows are exactly
        // the grid points in order; the first mismatch is the first missing point.
        let mut rows = block.iter();
        let mut values = Vec::with_capacity(expected);
        let last_line = block.last().map_or(0, |r| r.line);
        for &t in &axes[0] {
            for &w in &axes[1] {
                for &q in &axes[2] {
                    let point = [t, w, q];
                    let row = rows.clone().next();
                    match row {
                        Some(r) if r.key == point => {
                            values.push(r.loss);
                            rows.next();
                        }
                        other => {
                            let (line, column) = match other {
                                Some(r) => {
                                    let d = (0..3).find(|&d| r.key[d] != point[d]).unwrap_or(2);
                                    (r.line, h[d + 1])
                                }
                                None => (last_line, h[3]),
                            };
                            return Err(ctx.err(
                                Some(line),
                                Some(column),
                                CsvErrorKind::MissingPoint {
                                    point: format!(
                                        "gear={gear}, oil_temperature_degC={t}, speed_rpm={w}, torque_Nm={q}"
                                    ),
                                },
                            ));
                        }
                    }
                }
            }
        }
        tables.push((gear, grid_table(ctx, &block, &axes, values)?));
    }
    LossMap::new(tables).map_err(|e| ctx.err(None, None, CsvErrorKind::Syntax(e.to_string())))
}

/// The axes and values of one gear's rows when they are exactly the grid points in order,
/// as the rows of a complete table are: the temperatures as they come, the speeds of the
/// first temperature, the torques of the first speed, every row checked bit for bit against
/// its grid point. `None` for any other block (the general code then finds the first
/// missing point). The axes are those the distinct values of each column give, increasing.
fn complete_grid(block: &[LossRow]) -> Option<([Vec<f64>; 3], Vec<f64>)> {
    let first = block.first()?;
    let mut axes: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for row in block {
        if axes[0].last() != Some(&row.key[0]) {
            axes[0].push(row.key[0]);
        }
    }
    for row in block.iter().take_while(|r| r.key[0] == first.key[0]) {
        if axes[1].last() != Some(&row.key[1]) {
            axes[1].push(row.key[1]);
        }
    }
    axes[2] = block
        .iter()
        .take_while(|r| r.key[0] == first.key[0] && r.key[1] == first.key[1])
        .map(|r| r.key[2])
        .collect();
    let (n_w, n_q) = (axes[1].len(), axes[2].len());
    if block.len() != axes[0].len() * n_w * n_q {
        return None;
    }
    // As many rows as grid points: walk both in order.
    let mut rows = block.iter();
    let on_grid = axes[0].iter().all(|&t| {
        axes[1].iter().all(|&w| {
            axes[2].iter().all(|&q| {
                rows.next()
                    .is_some_and(|row| row.key.map(f64::to_bits) == [t, w, q].map(f64::to_bits))
            })
        })
    });
    on_grid.then(|| (axes, block.iter().map(|r| r.loss).collect()))
}

/// One gear's table in SI units from the axes in the file's units (°C, rpm, N·m).
fn grid_table(
    ctx: &Ctx<'_>,
    block: &[LossRow],
    axes: &[Vec<f64>; 3],
    values: Vec<f64>,
) -> Result<GridTable, CsvError> {
    let si_axes = vec![
        axes[0].iter().map(|t| t + KELVIN_AT_0_DEGC).collect(),
        axes[1].iter().map(|w| w * RAD_S_PER_RPM).collect(),
        axes[2].clone(),
    ];
    GridTable::from_points(si_axes, values).map_err(|e| {
        ctx.err(
            block.first().map(|r| r.line),
            None,
            CsvErrorKind::Syntax(e.to_string()),
        )
    })
}

/// Writes a loss map in the CSV form [`parse_loss_map`] reads (°C, rpm, N·m).
pub fn write_loss_map(map: &LossMap) -> String {
    let mut out = LOSS_MAP_HEADER.join(",");
    out.push('\n');
    for (gear, table) in map.entries() {
        write_grid(&mut out, *gear, table);
    }
    out
}

fn write_grid(out: &mut String, gear: i32, table: &GridTable) {
    let axes: &[Axis] = table.axes();
    let (t, w, q) = (axes[0].points(), axes[1].points(), axes[2].points());
    let mut values = table.values().iter();
    for &tk in t {
        for &ws in w {
            for &qn in q {
                let loss = values.next().copied().unwrap_or(f64::NAN);
                // Writing to a String cannot fail.
                let _ = writeln!(
                    out,
                    "{gear},{},{},{qn},{loss}",
                    tk - KELVIN_AT_0_DEGC,
                    ws / RAD_S_PER_RPM
                );
            }
        }
    }
}

fn write_curve(curve: &Curve, header: [&str; 2], x_from_si: f64) -> String {
    let mut out = header.join(",");
    out.push('\n');
    for (x, y) in curve.x().iter().zip(curve.y()) {
        let _ = writeln!(out, "{},{y}", x * x_from_si);
    }
    out
}

/// Writes a converter factor table (`speed_ratio,factor`).
pub fn write_converter(curve: &Curve) -> String {
    write_curve(curve, CONVERTER_HEADER, 1.0)
}

/// Writes a residual loss table (`speed_rpm,residual_Nm`) from a curve over rad/s.
pub fn write_residual(curve: &Curve) -> String {
    write_curve(curve, RESIDUAL_HEADER, 1.0 / RAD_S_PER_RPM)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm
3,20,1000,-100,6
3,20,1000,100,8
3,80,1000,-100,3
3,80,1000,100,5
4,80,2000,0,2
";

    #[test]
    fn parses_loss_map_in_si() {
        let map = parse_loss_map("gearbox_loss.csv", GOOD).unwrap();
        assert_eq!(map.gears().collect::<Vec<_>>(), vec![3, 4]);
        let t = map.table(3).unwrap();
        assert_eq!(t.axes()[0].points(), &[293.15, 353.15]);
        let w = 1000.0 * std::f64::consts::PI / 30.0;
        assert_eq!(t.axes()[1].points(), &[w]);
        // At 50 °C (halfway), τ = 0 (halfway): mean of 6, 8, 3, 5 = 5.5.
        let l = map.lookup(3, 323.15, w, 0.0).unwrap();
        assert!((l.value - 5.5).abs() < 1e-12, "{l:?}");
        assert!(!l.clamped);
        let l = map.lookup(4, 0.0, 0.0, 0.0).unwrap();
        assert_eq!(l.value, 2.0);
    }

    #[test]
    fn loss_map_round_trips_through_writer() {
        let map = parse_loss_map("a.csv", GOOD).unwrap();
        let text = write_loss_map(&map);
        let again = parse_loss_map("b.csv", &text).unwrap();
        for gear in [3, 4] {
            let (a, b) = (map.table(gear).unwrap(), again.table(gear).unwrap());
            assert_eq!(a.values(), b.values());
            for d in 0..3 {
                for (x, y) in a.axes()[d].points().iter().zip(b.axes()[d].points()) {
                    assert!((x - y).abs() < 1e-9 * x.abs().max(1.0));
                }
            }
        }
    }

    #[test]
    fn curves_parse_and_write() {
        let c = parse_converter("converter.csv", "speed_ratio,factor\n0,0.5\n0.86,1\n").unwrap();
        assert_eq!(c.x(), &[0.0, 0.86]);
        assert_eq!(parse_converter("x", &write_converter(&c)).unwrap(), c);
        let r = parse_residual(
            "residual.csv",
            "\u{feff}speed_rpm, residual_Nm\n800,-4\n5500,-2\n",
        )
        .unwrap();
        assert!((r.x()[0] - 800.0 * std::f64::consts::PI / 30.0).abs() < 1e-12);
        let again = parse_residual("x", &write_residual(&r)).unwrap();
        assert!((again.x()[1] - r.x()[1]).abs() < 1e-9);
    }

    fn refuse(text: &str) -> String {
        let e = parse_loss_map("gearbox_loss.csv", text).unwrap_err();
        e.to_string()
    }

    #[test]
    fn refuses_text_in_number_column() {
        let text = GOOD.replace("3,80,1000,100,5", "3,80,1000,100,abc");
        assert_eq!(
            refuse(&text),
            r#"gearbox_loss.csv:5: column "loss_Nm": expected a number, found "abc""#
        );
    }

    #[test]
    fn refuses_non_integer_gear_and_non_finite_value() {
        let text = GOOD.replace("4,80,2000", "4.5,80,2000");
        assert_eq!(
            refuse(&text),
            r#"gearbox_loss.csv:6: column "gear": expected an integer, found "4.5""#
        );
        let text = GOOD.replace("3,20,1000,100,8", "3,20,1000,100,inf");
        assert_eq!(
            refuse(&text),
            r#"gearbox_loss.csv:3: column "loss_Nm": expected a finite number, found "inf""#
        );
        let text = GOOD.replace("3,80,1000,-100,3", "3,NaN,1000,-100,3");
        assert_eq!(
            refuse(&text),
            r#"gearbox_loss.csv:4: column "oil_temperature_degC": expected a finite number, found "NaN""#
        );
    }

    #[test]
    fn refuses_wrong_or_missing_header() {
        let text = GOOD.replace("speed_rpm", "speed");
        assert_eq!(
            refuse(&text),
            "gearbox_loss.csv:1: column \"speed_rpm\": header cell 3 is \"speed\", expected the \
             header \"gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm\""
        );
        // No header at all: the first data row is read as the header.
        let text = GOOD.lines().skip(1).collect::<Vec<_>>().join("\n");
        let e = refuse(&text);
        assert!(
            e.starts_with("gearbox_loss.csv:1: column \"gear\": header cell 1 is \"3\""),
            "{e}"
        );
        let text = GOOD.replace(",loss_Nm\n", "\n");
        let e = refuse(&text);
        assert!(
            e.starts_with("gearbox_loss.csv:1: column \"loss_Nm\": missing from the header"),
            "{e}"
        );
        let e = parse_loss_map("gearbox_loss.csv", "").unwrap_err();
        assert_eq!(
            e.to_string(),
            "gearbox_loss.csv: empty file, expected a header row"
        );
        let e = parse_converter("converter.csv", "speed_ratio,factor,extra\n0,1,2\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "converter.csv:1: column \"extra\": header cell 3 is \"extra\", expected the header \
             \"speed_ratio,factor\""
        );
    }

    #[test]
    fn refuses_wrong_field_count() {
        let text = GOOD.replace("3,80,1000,100,5", "3,80,1000,100");
        assert_eq!(
            refuse(&text),
            "gearbox_loss.csv:5: column \"loss_Nm\": expected 5 fields, found 4"
        );
        let text = GOOD.replace("3,80,1000,100,5", "3,80,1000,100,5,7");
        assert_eq!(
            refuse(&text),
            "gearbox_loss.csv:5: expected 5 fields, found 6"
        );
    }

    #[test]
    fn refuses_non_monotone_axis() {
        // Temperature goes back from 80 to 20 within gear 3.
        let text = "gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm
3,80,1000,-100,3
3,20,1000,100,8
";
        assert_eq!(
            refuse(text),
            r#"gearbox_loss.csv:3: column "oil_temperature_degC": axis not strictly increasing: 20 follows 80"#
        );
        let text = "gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm
3,20,1000,100,3
3,20,1000,-100,8
";
        assert_eq!(
            refuse(text),
            r#"gearbox_loss.csv:3: column "torque_Nm": axis not strictly increasing: -100 follows 100"#
        );
        let e = parse_residual(
            "residual.csv",
            "speed_rpm,residual_Nm\n800,-4\n3000,3\n2000,-2\n",
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            r#"residual.csv:4: column "speed_rpm": axis not strictly increasing: 2000 follows 3000"#
        );
        let e =
            parse_loss_map("g.csv", &GOOD.replace("4,80,2000,0,2", "2,80,2000,0,2")).unwrap_err();
        assert_eq!(e.line, Some(6));
        assert_eq!(e.column.as_deref(), Some("gear"));
    }

    #[test]
    fn refuses_duplicate_grid_point() {
        let text = GOOD.replace("3,20,1000,100,8", "3,20,1000,-100,8");
        assert_eq!(
            refuse(&text),
            r#"gearbox_loss.csv:3: column "torque_Nm": duplicate grid point (first given on line 2)"#
        );
        let e = parse_converter("converter.csv", "speed_ratio,factor\n0,0.5\n0,0.6\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            r#"converter.csv:3: column "speed_ratio": duplicate grid point (first given on line 2)"#
        );
    }

    #[test]
    fn refuses_incomplete_grid() {
        // Gear 3 lacks (20 °C, 1000 rpm, +100 N·m): the next row (line 3) is where it belonged.
        let text = GOOD.replace("3,20,1000,100,8\n", "");
        assert_eq!(
            refuse(&text),
            r#"gearbox_loss.csv:3: column "oil_temperature_degC": incomplete grid: no row for grid point gear=3, oil_temperature_degC=20, speed_rpm=1000, torque_Nm=100"#
        );
        // The last point of a gear missing: reported at that gear's last row.
        let text = GOOD.replace("3,80,1000,100,5\n", "");
        let e = parse_loss_map("gearbox_loss.csv", &text).unwrap_err();
        assert_eq!(e.line, Some(4));
        assert!(matches!(e.kind, CsvErrorKind::MissingPoint { .. }));
    }

    proptest::proptest! {
        #[test]
        fn written_loss_map_parses_back(
            gears in proptest::collection::btree_set(-1i32..9, 1..4),
            temps in proptest::collection::btree_set(-30i32..150, 1..4),
            speeds in proptest::collection::btree_set(0i32..8000, 1..4),
            torques in proptest::collection::btree_set(-600i32..1500, 1..5),
            seed in 0.0f64..10.0,
        ) {
            let axis = |s: &std::collections::BTreeSet<i32>, scale: f64, offset: f64| {
                Axis::new(s.iter().map(|&v| f64::from(v) * scale + offset).collect()).unwrap()
            };
            let gears: Vec<i32> = gears.into_iter().collect();
            let map = LossMap::from_fn(
                &gears,
                axis(&temps, 1.0, 273.15),
                axis(&speeds, RAD_S_PER_RPM, 0.0),
                axis(&torques, 1.0, 0.0),
                |g, t, w, q| seed + 0.1 * f64::from(g) + 0.01 * t + 0.002 * w + 0.03 * q.abs(),
            )
            .unwrap();
            let again = parse_loss_map("map.csv", &write_loss_map(&map)).unwrap();
            proptest::prop_assert_eq!(again.gears().collect::<Vec<_>>(), gears.clone());
            for &g in &gears {
                let (a, b) = (map.table(g).unwrap(), again.table(g).unwrap());
                proptest::prop_assert_eq!(a.values(), b.values());
                for d in 0..3 {
                    for (x, y) in a.axes()[d].points().iter().zip(b.axes()[d].points()) {
                        proptest::prop_assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0));
                    }
                }
            }
        }
    }

    /// Every number of a loss map as bits: gears, axes, values.
    fn loss_map_bits(map: &LossMap) -> Vec<(i32, Vec<Vec<u64>>, Vec<u64>)> {
        map.entries()
            .iter()
            .map(|(gear, table)| {
                let axes = table
                    .axes()
                    .iter()
                    .map(|a| a.points().iter().map(|v| v.to_bits()).collect())
                    .collect();
                let values = table.values().iter().map(|v| v.to_bits()).collect();
                (*gear, axes, values)
            })
            .collect()
    }

    fn curve_bits(curve: &Curve) -> (Vec<u64>, Vec<u64>) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect();
        (bits(curve.x()), bits(curve.y()))
    }

    /// `parse_loss_map` and the CSV reader's path alone give the same map bit for bit, or the
    /// same error; returns whether the plain-text path produced the map.
    fn assert_loss_map_paths_agree(text: &str) -> bool {
        let ctx = Ctx { source: "map.csv" };
        let by_reader = by_csv_reader(&ctx, text, &LOSS_MAP_HEADER, loss_map_from_rows);
        let parsed = parse_loss_map("map.csv", text);
        match (&parsed, &by_reader) {
            (Ok(a), Ok(b)) => assert_eq!(loss_map_bits(a), loss_map_bits(b), "{text}"),
            (a, b) => assert_eq!(a, b, "{text}"),
        }
        // The plain-cells path agrees too wherever it gives a map.
        if let Some(rows) = simple_rows(text, &LOSS_MAP_HEADER)
            && let Ok(map) = loss_map_from_rows(&ctx, &rows)
        {
            let reader = by_reader
                .as_ref()
                .expect("the reader's path gives a map too");
            assert_eq!(loss_map_bits(&map), loss_map_bits(reader), "{text}");
        }
        plain_loss_points(text)
            .is_some_and(|points| loss_map_from_points(&ctx, points.into_iter().map(Ok)).is_ok())
    }

    #[test]
    fn plain_numbers_take_the_one_pass_path() {
        let signed = GOOD.replace("\n3,", "\n+3,");
        let negative = GOOD.replace("\n3,", "\n-3,").replace("\n4,80", "\n-2,80");
        let padded = GOOD.replace("gear,", " gear\t,").replace(",5\n", " , 5 \n");
        for text in [&signed, &negative, &padded] {
            assert!(assert_loss_map_paths_agree(text), "{text:?}");
        }
        // A ten-digit gear, an exponent, a carriage return beside a cell and a form feed
        // (which the reader trims) go the other way, to the same result or error.
        let long_gear = GOOD.replace("\n4,80", "\n4000000000,80");
        let exponent = GOOD.replace("3,80,1000,100,5", "3,80,1e3,100,5");
        let inner_cr = GOOD.replace("3,80,1000,100,5", "3,80\r,1000,100,5");
        let form_feed = GOOD.replace("3,80,1000,100,5", "3,80,1000,100,\u{c}5");
        for text in [&long_gear, &exponent, &inner_cr, &form_feed] {
            assert!(!assert_loss_map_paths_agree(text), "{text:?}");
        }
    }

    #[test]
    fn a_zero_of_the_other_sign_is_no_grid_point() {
        let row = |line, key| LossRow {
            line,
            key,
            loss: 1.0,
        };
        let block = [
            row(2, [20.0, 0.0, -0.0]),
            row(3, [20.0, 0.0, 10.0]),
            row(4, [20.0, 100.0, 0.0]),
            row(5, [20.0, 100.0, 10.0]),
        ];
        assert!(complete_grid(&block).is_none());
        let block = [
            row(2, [20.0, 0.0, 0.0]),
            row(3, [20.0, 0.0, 10.0]),
            row(4, [20.0, 100.0, 0.0]),
            row(5, [20.0, 100.0, 10.0]),
        ];
        assert!(complete_grid(&block).is_some());
    }

    #[test]
    fn the_shipped_tables_parse_the_same_by_both_paths() {
        for text in [
            include_str!("../../examples/vehicle/gearbox_loss.csv"),
            include_str!("../../examples/vehicle/oil_pump_loss.csv"),
        ] {
            assert!(assert_loss_map_paths_agree(text), "plain path not taken");
        }
        for (text, header) in [
            (
                include_str!("../../examples/vehicle/converter.csv"),
                CONVERTER_HEADER,
            ),
            (
                include_str!("../../examples/vehicle/residual_loss.csv"),
                RESIDUAL_HEADER,
            ),
        ] {
            let ctx = Ctx {
                source: "curve.csv",
            };
            let scale = if header == RESIDUAL_HEADER {
                RAD_S_PER_RPM
            } else {
                1.0
            };
            let build = |ctx: &Ctx<'_>, rows: &[(u64, [&str; 2])]| {
                curve_from_rows(ctx, rows, header, scale)
            };
            let rows = simple_rows(text, &header).expect("plain text");
            let plain = build(&ctx, &rows).expect("valid");
            let reader = by_csv_reader(&ctx, text, &header, build).expect("valid");
            assert_eq!(curve_bits(&plain), curve_bits(&reader));
        }
    }

    #[test]
    fn irregular_text_takes_the_csv_reader_and_keeps_its_errors() {
        let crlf = GOOD.replace('\n', "\r\n");
        let spaced = GOOD
            .replace(',', " ,\t")
            .replace("\n3,80", "\n\n  ,  \n3,80");
        let bom = format!("\u{feff}{GOOD}");
        for text in [crlf.as_str(), spaced.as_str(), bom.as_str(), GOOD] {
            assert!(assert_loss_map_paths_agree(text), "{text:?}");
        }
        // Quotes, a no-break space, a lone carriage return: the reader's path (which accepts
        // them all).
        let quoted = GOOD.replace("3,80,1000,100,5", "3,80,1000,\"100\",5");
        let nbsp = GOOD.replace("3,80,1000,100,5", "3,80,1000,\u{a0}100,5");
        let lone_cr = GOOD.replace("3,80,1000,100,5\n", "3,80,1000,100,5\r");
        // A carriage return that ends the text, with no line end after it.
        let final_cr = format!("{}\r", GOOD.trim_end());
        // A blank row of more commas than the header has cells.
        let wide_blank = GOOD.replace("3,80,1000,-100,3\n", "3,80,1000,-100,3\n,,,,,,\n");
        for text in [&quoted, &nbsp, &lone_cr, &final_cr, &wide_blank] {
            assert!(!assert_loss_map_paths_agree(text), "{text:?}");
        }
        // Each refusal of the tests above, through both paths.
        for text in [
            GOOD.replace("3,80,1000,100,5", "3,80,1000,100,abc"),
            GOOD.replace("4,80,2000", "4.5,80,2000"),
            GOOD.replace("3,20,1000,100,8", "3,20,1000,100,inf"),
            GOOD.replace("speed_rpm", "speed"),
            GOOD.replace("3,80,1000,100,5", "3,80,1000,100"),
            GOOD.replace("3,80,1000,100,5", "3,80,1000,100,5,7"),
            GOOD.replace("3,20,1000,100,8", "3,20,1000,-100,8"),
            GOOD.replace("3,20,1000,100,8\n", ""),
            "gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm\n".to_string(),
            String::new(),
        ] {
            assert!(!assert_loss_map_paths_agree(&text), "{text:?}");
        }
        let e = parse_loss_map(
            "gearbox_loss.csv",
            &GOOD.replace("3,20,1000,100,8", "3,20,1000,100,1e999"),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            r#"gearbox_loss.csv:3: column "loss_Nm": expected a finite number, found "1e999""#
        );
    }

    proptest::proptest! {
        #[test]
        fn random_tables_parse_the_same_by_both_paths(
            gears in proptest::collection::btree_set(-1i32..9, 1..4),
            temps in proptest::collection::btree_set(-3000i32..15000, 1..4),
            speeds in proptest::collection::btree_set(0i32..80000, 1..4),
            torques in proptest::collection::btree_set(-6000i32..15000, 1..5),
            losses in proptest::collection::vec(-1e4f64..1e4, 80),
            decimals in 0usize..19,
            crlf: bool,
            padded: bool,
            drop_row in proptest::option::of(0usize..200),
        ) {
            // Axis values with up to two decimals, losses with `decimals` of them (beyond
            // 2^53 significant digits the plain path hands over to `str::parse`).
            let mut text = LOSS_MAP_HEADER.join(",");
            text.push('\n');
            let mut k = 0;
            for g in &gears {
                for t in &temps {
                    for w in &speeds {
                        for q in &torques {
                            if drop_row != Some(k) {
                                let loss = losses[k % losses.len()];
                                text.push_str(&format!(
                                    "{g},{},{},{},{loss:.decimals$}\n",
                                    f64::from(*t) / 100.0,
                                    f64::from(*w) / 10.0,
                                    f64::from(*q) / 10.0,
                                ));
                            }
                            k += 1;
                        }
                    }
                }
            }
            if padded {
                text = text.replace(',', " ,\t").replace('\n', " \n");
            }
            if crlf {
                text = text.replace('\n', "\r\n");
            }
            // Up to 15 significant digits every number is a plain decimal.
            let plain = assert_loss_map_paths_agree(&text);
            if decimals <= 9 && drop_row.is_none() {
                proptest::prop_assert!(plain, "{}", text);
            }
        }

        #[test]
        fn edited_tables_parse_the_same_by_every_path(
            edits in proptest::collection::vec(
                (0usize..200, proptest::sample::select(
                    vec!["", "0", "7", ".", ",", "-", "+", " ", "\t", "\r", "\n", "\r\n", "\"", "e", "\u{a0}"],
                )),
                1..4,
            ),
        ) {
            // A valid table with a few characters inserted or deleted ("" deletes the
            // character at the position): each path gives the same map or the same error.
            let mut text: Vec<char> = GOOD.chars().collect();
            for (at, insert) in edits {
                let at = at % (text.len() + 1);
                if insert.is_empty() {
                    if at < text.len() {
                        text.remove(at);
                    }
                } else {
                    for (k, c) in insert.chars().enumerate() {
                        text.insert(at + k, c);
                    }
                }
            }
            assert_loss_map_paths_agree(&text.into_iter().collect::<String>());
        }

        #[test]
        fn a_complete_grid_has_the_sorted_distinct_values_as_axes(
            temps in proptest::collection::btree_set(-300i32..1500, 1..5),
            speeds in proptest::collection::btree_set(0i32..8000, 1..5),
            torques in proptest::collection::btree_set(-600i32..1500, 1..6),
            drop_row in proptest::option::of(0usize..150),
        ) {
            let mut block = Vec::new();
            for t in &temps {
                for w in &speeds {
                    for q in &torques {
                        let key = [f64::from(*t) / 10.0, f64::from(*w), f64::from(*q) / 4.0];
                        let line = block.len() as u64 + 2;
                        block.push(LossRow { line, key, loss: key[2] * 0.01 + 1.0 });
                    }
                }
            }
            // A gear's block has at least one row (the parser makes a block from a row).
            if let Some(k) = drop_row.filter(|k| *k < block.len() && block.len() > 1) {
                block.remove(k);
            }
            // The distinct values of each column, increasing; the rows are a complete grid
            // iff there are as many as the axes' product (they are increasing and distinct).
            let expected: Vec<Vec<f64>> = (0..3)
                .map(|d| {
                    let mut axis: Vec<f64> = block.iter().map(|r| r.key[d]).collect();
                    axis.sort_by(f64::total_cmp);
                    axis.dedup();
                    axis
                })
                .collect();
            let complete = block.len() == expected.iter().map(Vec::len).product::<usize>();
            match complete_grid(&block) {
                Some((axes, values)) => {
                    proptest::prop_assert!(complete);
                    proptest::prop_assert_eq!(axes.to_vec(), expected);
                    let losses: Vec<f64> = block.iter().map(|r| r.loss).collect();
                    proptest::prop_assert_eq!(values, losses);
                }
                None => proptest::prop_assert!(!complete),
            }
        }

        #[test]
        fn plain_decimals_are_what_str_parse_reads(
            text in "[+-]?[0-9]{0,20}(\\.[0-9]{0,25})?",
        ) {
            match parse_plain_decimal(text.as_bytes()) {
                Some(v) => {
                    let expected: f64 = text.parse().expect("str::parse accepts it");
                    proptest::prop_assert_eq!(v.to_bits(), expected.to_bits(), "{}", text);
                }
                None => {
                    // Refused only when out of the fast path's reach or invalid.
                    let digits = text.bytes().filter(u8::is_ascii_digit).count();
                    let fraction = text.split('.').nth(1).map_or(0, str::len);
                    proptest::prop_assert!(
                        digits == 0 || digits > 15 || fraction > 22,
                        "{} refused",
                        text
                    );
                }
            }
        }

        #[test]
        fn arbitrary_text_is_never_read_otherwise(text in "[-+.0-9eE ]{0,12}") {
            if let Some(v) = parse_plain_decimal(text.as_bytes()) {
                let expected: f64 = text.parse().expect("str::parse accepts it");
                proptest::prop_assert_eq!(v.to_bits(), expected.to_bits(), "{}", text);
            }
        }

        #[test]
        fn fixed_decimals_of_any_value_read_back_as_str_parse_does(
            v in proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
            decimals in 0usize..23,
        ) {
            let text = format!("{v:.decimals$}");
            if let Some(parsed) = parse_plain_decimal(text.as_bytes()) {
                let expected: f64 = text.parse().expect("str::parse accepts it");
                proptest::prop_assert_eq!(parsed.to_bits(), expected.to_bits(), "{}", text);
            }
        }
    }

    #[test]
    fn refuses_table_without_rows() {
        let e = parse_converter("converter.csv", "speed_ratio,factor\n").unwrap_err();
        assert_eq!(e.to_string(), "converter.csv: no data rows");
    }
}
