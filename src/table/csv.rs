//! CSV form of the tables, parsed from text and written to text.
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
//! A UTF-8 byte-order mark and blank space around cells are ignored; lines of blank cells
//! are skipped. The text is read by the `csv` crate (quoted cells, `\n`, `\r\n` or `\r` line
//! ends); line numbers are the text's physical lines ([`RecordLines`]).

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

/// Physical line numbers of the records the `csv` crate reads from one text.
///
/// The crate's own `Position::line` skips blank lines and counts a `\r\n` line end only when
/// the next record starts, so it can be one or more lines short. Its byte offset of a record is
/// exact up to the line ends before the record (it points at the first of them), so the line is
/// one more than the number of `\n` before the first byte that is no `\r` or `\n` from that
/// offset on. Offsets must be given in increasing order; the text is read once.
#[derive(Debug)]
pub struct RecordLines<R> {
    reader: R,
    /// Bytes of the text consumed so far.
    offset: u64,
    /// The `\n` among them.
    newlines: u64,
}

impl<R: std::io::BufRead> RecordLines<R> {
    /// Line numbers in the text `reader` yields.
    pub fn new(reader: R) -> Self {
        Self {
            reader,
            offset: 0,
            newlines: 0,
        }
    }

    /// The 1-based line of the record at byte `offset` (a record's `Position::byte`).
    pub fn line_at(&mut self, offset: u64) -> std::io::Result<u64> {
        while self.offset < offset {
            let buffer = self.reader.fill_buf()?;
            if buffer.is_empty() {
                break;
            }
            let wanted = usize::try_from(offset - self.offset).unwrap_or(usize::MAX);
            let taken = buffer.len().min(wanted);
            self.newlines += count_newlines(&buffer[..taken]);
            self.reader.consume(taken);
            self.offset += taken as u64;
        }
        // The line ends before the record.
        loop {
            let buffer = self.reader.fill_buf()?;
            let ends = buffer
                .iter()
                .take_while(|&&b| b == b'\r' || b == b'\n')
                .count();
            let more = ends == buffer.len() && ends > 0;
            self.newlines += count_newlines(&buffer[..ends]);
            self.reader.consume(ends);
            self.offset += ends as u64;
            if !more {
                return Ok(self.newlines + 1);
            }
        }
    }
}

fn count_newlines(bytes: &[u8]) -> u64 {
    bytes.iter().filter(|&&b| b == b'\n').count() as u64
}

/// Reads the text of a table: the header `header` first (blank space around cells and a UTF-8
/// byte-order mark ignored), then hands every data row to `row` as `(line, cells)`, the cells
/// trimmed. Lines whose cells are all empty are skipped; a row of another number of cells, a
/// text without a header or without data rows is refused here.
fn for_each_row<const N: usize>(
    ctx: &Ctx<'_>,
    text: &str,
    header: &[&str; N],
    mut row: impl FnMut(u64, [&str; N]) -> Result<(), CsvError>,
) -> Result<(), CsvError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // Cells are trimmed here as they are used: the crate's own trimming builds a new record
    // per row.
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(text.as_bytes());
    let mut lines = RecordLines::new(text.as_bytes());
    let mut line_of =
        |position: Option<&::csv::Position>| position.and_then(|p| lines.line_at(p.byte()).ok());
    let mut record = ::csv::StringRecord::new();
    let mut saw_header = false;
    let mut rows = 0usize;
    loop {
        match reader.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                let line = line_of(e.position());
                return Err(ctx.err(line, None, CsvErrorKind::Syntax(e.to_string())));
            }
        }
        if record.iter().all(|cell| cell.trim().is_empty()) {
            continue;
        }
        let line = line_of(record.position()).unwrap_or(0);
        if !saw_header {
            check_header(ctx, line, &record, header)?;
            saw_header = true;
            continue;
        }
        if record.len() != N {
            // A short row names its first missing column.
            return Err(ctx.err(
                Some(line),
                header.get(record.len()).copied(),
                CsvErrorKind::FieldCount {
                    expected: N,
                    found: record.len(),
                },
            ));
        }
        row(line, std::array::from_fn(|k| record[k].trim()))?;
        rows += 1;
    }
    if !saw_header {
        return Err(ctx.err(None, None, CsvErrorKind::Empty));
    }
    if rows == 0 {
        return Err(ctx.err(None, None, CsvErrorKind::NoRows));
    }
    Ok(())
}

/// Checks that the header record `found` (on line `line`) is `expected`, cell by cell.
fn check_header(
    ctx: &Ctx<'_>,
    line: u64,
    found: &::csv::StringRecord,
    expected: &[&str],
) -> Result<(), CsvError> {
    let refuse = |position: usize, column: &str, cell: Option<&str>| {
        ctx.err(
            Some(line),
            Some(column),
            CsvErrorKind::Header {
                expected: expected.join(","),
                position,
                found: cell.map(str::to_string),
            },
        )
    };
    for (i, name) in expected.iter().enumerate() {
        let cell = found.get(i).map(str::trim);
        if cell != Some(*name) {
            return Err(refuse(i + 1, name, cell));
        }
    }
    match found.get(expected.len()).map(str::trim) {
        Some(extra) => Err(refuse(expected.len() + 1, extra, Some(extra))),
        None => Ok(()),
    }
}

/// The finite number in `cell` (of column `column` on line `line`).
fn number(ctx: &Ctx<'_>, line: u64, column: &str, cell: &str) -> Result<f64, CsvError> {
    let found = || cell.to_string();
    match cell.parse::<f64>() {
        Ok(value) if value.is_finite() => Ok(value),
        Ok(_) => Err(ctx.err(
            Some(line),
            Some(column),
            CsvErrorKind::NotFinite { found: found() },
        )),
        Err(_) => Err(ctx.err(
            Some(line),
            Some(column),
            CsvErrorKind::NotANumber { found: found() },
        )),
    }
}

/// The integer in `cell` (of column `column` on line `line`).
fn integer(ctx: &Ctx<'_>, line: u64, column: &str, cell: &str) -> Result<i32, CsvError> {
    cell.parse().map_err(|_| {
        ctx.err(
            Some(line),
            Some(column),
            CsvErrorKind::NotAnInteger { found: cell.into() },
        )
    })
}

/// Parses a 1-D table `x,y` with `x` strictly increasing; `x_to_si` converts the axis.
fn parse_curve(
    source: &str,
    text: &str,
    header: [&str; 2],
    x_to_si: f64,
) -> Result<Curve, CsvError> {
    let ctx = Ctx { source };
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let mut previous: Option<(f64, u64)> = None;
    for_each_row(&ctx, text, &header, |line, [x_cell, y_cell]| {
        let xv = number(&ctx, line, header[0], x_cell)?;
        let yv = number(&ctx, line, header[1], y_cell)?;
        if let Some((p, first_line)) = previous {
            let kind = if xv == p {
                Some(CsvErrorKind::DuplicatePoint { first_line })
            } else if xv < p {
                Some(CsvErrorKind::NotIncreasing {
                    previous: p,
                    found: xv,
                })
            } else {
                None
            };
            if let Some(kind) = kind {
                return Err(ctx.err(Some(line), Some(header[0]), kind));
            }
        }
        previous = Some((xv, line));
        x.push(xv * x_to_si);
        y.push(yv);
        Ok(())
    })?;
    // Scaling by a positive factor keeps the order, but two distinct close values could
    // round to one: the curve refuses that.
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

/// One data row of a loss map: its line, axis values in the file's units and loss.
struct LossRow {
    line: u64,
    key: [f64; 3],
    loss: f64,
}

/// Parses a loss map (`gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm`); the axes
/// become K, rad/s and N·m.
///
/// The rows are checked in file order (a row's cells are read just before its order is
/// checked, so the first problem in the file is the one reported), then each gear's grid.
pub fn parse_loss_map(source: &str, text: &str) -> Result<LossMap, CsvError> {
    let ctx = Ctx { source };
    let h = LOSS_MAP_HEADER;
    let mut blocks: Vec<(i32, Vec<LossRow>)> = Vec::new();
    let mut previous: Option<(i32, [f64; 3], u64)> = None;
    for_each_row(&ctx, text, &LOSS_MAP_HEADER, |line, cells| {
        let gear = integer(&ctx, line, h[0], cells[0])?;
        let mut key = [0.0; 3];
        for d in 0..3 {
            key[d] = number(&ctx, line, h[d + 1], cells[d + 1])?;
        }
        let loss = number(&ctx, line, h[4], cells[4])?;
        if let Some(previous) = previous {
            check_row_order(&ctx, previous, (gear, key, line))?;
        }
        previous = Some((gear, key, line));
        let row = LossRow { line, key, loss };
        match blocks.last_mut() {
            Some((g, block)) if *g == gear => block.push(row),
            _ => blocks.push((gear, vec![row])),
        }
        Ok(())
    })?;
    let mut tables = Vec::with_capacity(blocks.len());
    for (gear, block) in blocks {
        tables.push((gear, gear_grid(&ctx, gear, &block)?));
    }
    LossMap::new(tables).map_err(|e| ctx.err(None, None, CsvErrorKind::Syntax(e.to_string())))
}

/// Checks that the row `(gear, key, line)` follows `previous` in strictly increasing order of
/// (`gear`, temperature, speed, torque).
fn check_row_order(
    ctx: &Ctx<'_>,
    (previous_gear, previous_key, first_line): (i32, [f64; 3], u64),
    (gear, key, line): (i32, [f64; 3], u64),
) -> Result<(), CsvError> {
    let h = LOSS_MAP_HEADER;
    if gear < previous_gear {
        return Err(ctx.err(
            Some(line),
            Some(h[0]),
            CsvErrorKind::NotIncreasing {
                previous: f64::from(previous_gear),
                found: f64::from(gear),
            },
        ));
    }
    if gear > previous_gear {
        return Ok(());
    }
    match (0..3).find(|&d| key[d] != previous_key[d]) {
        None => Err(ctx.err(
            Some(line),
            Some(h[3]),
            CsvErrorKind::DuplicatePoint { first_line },
        )),
        Some(d) if key[d] < previous_key[d] => Err(ctx.err(
            Some(line),
            Some(h[d + 1]),
            CsvErrorKind::NotIncreasing {
                previous: previous_key[d],
                found: key[d],
            },
        )),
        Some(_) => Ok(()),
    }
}

/// One gear's table in SI units from its rows (strictly increasing, in the file's units):
/// the axes are the distinct values of each column, and the rows must be exactly the grid
/// points in order; a gap is reported at the row where the missing point belonged.
fn gear_grid(ctx: &Ctx<'_>, gear: i32, block: &[LossRow]) -> Result<GridTable, CsvError> {
    let h = LOSS_MAP_HEADER;
    let mut axes: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for (d, axis) in axes.iter_mut().enumerate() {
        axis.extend(block.iter().map(|row| row.key[d]));
        axis.sort_by(f64::total_cmp);
        axis.dedup();
    }
    let mut rows = block.iter().peekable();
    let mut values = Vec::with_capacity(block.len());
    let last_line = block.last().map_or(0, |r| r.line);
    for &t in &axes[0] {
        for &w in &axes[1] {
            for &q in &axes[2] {
                let point = [t, w, q];
                match rows.peek() {
                    Some(row) if row.key == point => {
                        values.push(row.loss);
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
                        let point = format!(
                            "gear={gear}, oil_temperature_degC={t}, speed_rpm={w}, torque_Nm={q}"
                        );
                        return Err(ctx.err(
                            Some(line),
                            Some(column),
                            CsvErrorKind::MissingPoint { point },
                        ));
                    }
                }
            }
        }
    }
    let [t, w, q] = axes;
    let si_axes = vec![
        t.iter().map(|t| t + KELVIN_AT_0_DEGC).collect(),
        w.iter().map(|w| w * RAD_S_PER_RPM).collect(),
        q,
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

    #[test]
    fn other_text_forms_give_the_same_map() {
        let expected = loss_map_bits(&parse_loss_map("g.csv", GOOD).unwrap());
        let crlf = GOOD.replace('\n', "\r\n");
        let spaced = GOOD
            .replace(',', " ,\t")
            .replace("\n3,80", "\n\n  ,  \n3,80");
        let bom = format!("\u{feff}{GOOD}");
        let quoted = GOOD.replace("3,80,1000,100,5", "3,80,1000,\"100\",5");
        let nbsp = GOOD.replace("3,80,1000,100,5", "3,80,1000,\u{a0}100,5");
        let lone_cr = GOOD.replace("3,80,1000,100,5\n", "3,80,1000,100,5\r");
        let exponent = GOOD.replace("3,80,1000,100,5", "+3,8e1,1.0E3,100.000,0.5e1");
        let no_final_end = GOOD.trim_end().to_string();
        for text in [
            crlf,
            spaced,
            bom,
            quoted,
            nbsp,
            lone_cr,
            exponent,
            no_final_end,
        ] {
            let map = parse_loss_map("g.csv", &text).unwrap_or_else(|e| panic!("{text:?}: {e}"));
            assert_eq!(loss_map_bits(&map), expected, "{text:?}");
        }
    }

    #[test]
    fn errors_name_the_physical_line() {
        // CRLF line ends, blank lines and a byte-order mark: the bad cell is on line 8.
        let text = format!(
            "\u{feff}{}",
            GOOD.replace("3,20,1000,-100,6\n", "\n3,20,1000,-100,6\n\n \n")
                .replace("3,80,1000,100,5", "3,80,1000,100,x")
                .replace('\n', "\r\n")
        );
        let e = parse_loss_map("g.csv", &text).unwrap_err();
        assert_eq!(
            e.to_string(),
            r#"g.csv:8: column "loss_Nm": expected a number, found "x""#
        );
        let e = parse_residual(
            "r.csv",
            "\n\nspeed_rpm,residual_Nm\r\n800,-4\r\n\r\n700,1\r\n",
        )
        .unwrap_err();
        assert_eq!(e.line, Some(6), "{e}");
        let e = parse_converter("c.csv", "\r\n\r\nspeed,factor\r\n").unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
    }

    #[test]
    fn record_lines_count_every_line_end() {
        let text = b"a\r\n\r\nb\n\nc\rd";
        let mut lines = RecordLines::new(&text[..]);
        // The crate's offsets of `a`, `b`, `c` and `d` (at the line ends before them).
        assert_eq!(lines.line_at(0).unwrap(), 1);
        assert_eq!(lines.line_at(2).unwrap(), 3);
        assert_eq!(lines.line_at(7).unwrap(), 5);
        assert_eq!(lines.line_at(10).unwrap(), 5);
    }

    #[test]
    fn the_shipped_tables_hold_their_first_rows() {
        // First data rows of the files, read off by hand: gear 1, 20 °C, 0 rpm, −200 N·m.
        let text = include_str!("../../examples/vehicle/gearbox_loss.csv");
        let gearbox = parse_loss_map("gearbox_loss.csv", text).unwrap();
        let first: Vec<f64> = text
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|c| c.parse().unwrap())
            .collect();
        assert_eq!(first[..4], [1.0, 20.0, 0.0, -200.0]);
        let l = gearbox.lookup(1, 293.15, 0.0, -200.0).unwrap();
        assert_eq!(l.value, first[4]);
        let text = include_str!("../../examples/vehicle/converter.csv");
        let row: Vec<f64> = text
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .map(|c| c.parse().unwrap())
            .collect();
        let converter = parse_converter("converter.csv", text).unwrap();
        assert_eq!((converter.x()[0], converter.y()[0]), (row[0], row[1]));
    }

    proptest::proptest! {
        #[test]
        fn edited_tables_parse_or_name_a_line_of_the_text(
            edits in proptest::collection::vec(
                (0usize..200, proptest::sample::select(
                    vec!["", "0", "7", ".", ",", "-", "+", " ", "\t", "\r", "\n", "\r\n", "\"", "e", "\u{a0}"],
                )),
                1..4,
            ),
        ) {
            // A valid table with a few characters inserted or deleted ("" deletes the
            // character at the position): a map, or an error on a line the text has.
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
            let text: String = text.into_iter().collect();
            if let Err(e) = parse_loss_map("map.csv", &text) {
                let lines = text.matches('\n').count() as u64 + 1;
                if let Some(line) = e.line {
                    proptest::prop_assert!((1..=lines).contains(&line), "{} in {:?}", e, text);
                }
            }
        }
    }

    #[test]
    fn refuses_table_without_rows() {
        let e = parse_converter("converter.csv", "speed_ratio,factor\n").unwrap_err();
        assert_eq!(e.to_string(), "converter.csv: no data rows");
    }
}
