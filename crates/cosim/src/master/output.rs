//! The output CSV's text outside the rows the writer thread formats: the header, where each
//! column's value sits in a row, and the stop row.

use std::io::Write;

use super::component::{Cell, Column, Comp, Kind};
use crate::record::{Batch, CellKind, RowWidth};

/// Quotes a header cell if it holds a comma, quote or line break.
pub(super) fn csv_escape(name: &str) -> String {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

/// Writes the header line.
pub(super) fn write_header(out: &mut impl Write, header: &[String]) -> std::io::Result<()> {
    let cells: Vec<String> = header.iter().map(|h| csv_escape(h)).collect();
    writeln!(out, "{}", cells.join(","))
}

/// A row's width and where each column's value sits in it: a row's values are every
/// component's output buffers, one after another.
pub(super) fn row_layout(comps: &[Comp], columns: &[Column]) -> (RowWidth, Vec<CellKind>) {
    let mut width = RowWidth::default();
    let mut starts = Vec::with_capacity(comps.len());
    for c in comps {
        starts.push(width);
        width.reals += c.outputs.real.len();
        width.ints += c.outputs.int.len();
        width.bools += c.outputs.boolean.len();
        width.texts += c.text_outputs.values.len();
    }
    let cells = columns
        .iter()
        .map(|c| {
            let start = starts[c.comp];
            match c.kind {
                Cell::Number(Kind::Real) => CellKind::Real(start.reals + c.slot),
                Cell::Number(Kind::Integer) => CellKind::Integer(start.ints + c.slot),
                Cell::Number(Kind::Boolean) => CellKind::Boolean(start.bools + c.slot),
                Cell::Text => CellKind::Text(start.texts + c.slot),
            }
        })
        .collect();
    (width, cells)
}

/// Copies one row's values (every component's output buffers) into the batch the writer
/// thread formats.
pub(super) fn record_row(batch: &mut Batch, t: f64, comps: &[Comp], status: i32) {
    batch.start_row(t);
    for c in comps {
        batch.reals(&c.outputs.real);
        batch.integers(&c.outputs.int);
        batch.booleans(&c.outputs.boolean);
        batch.texts(&c.text_outputs.values);
    }
    batch.end_row(status);
}

/// Writes a real in the shortest form that reads back to the same `f64` (`NaN`, `inf` and
/// `-inf` for non-finite values, which Python, numpy and pandas read); see
/// [`crate::record::push_real`].
pub(super) fn write_real(out: &mut impl Write, v: f64) -> std::io::Result<()> {
    let mut text = Vec::with_capacity(24);
    crate::record::push_real(&mut text, v);
    out.write_all(&text)
}

/// Writes the row that marks a stop: the time, `NaN` in every column, the status code.
pub(super) fn write_stop_row(
    out: &mut impl Write,
    t: f64,
    columns: usize,
    status: i32,
) -> std::io::Result<()> {
    write_real(out, t)?;
    for _ in 0..columns {
        out.write_all(b",NaN")?;
    }
    writeln!(out, ",{status}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_are_written_to_read_back_exactly() {
        for v in [
            0.1,
            1.0 / 3.0,
            1e-7,
            1e300,
            -2.5e-310,
            123456.789,
            0.0,
            1e16,
        ] {
            let mut s = Vec::new();
            write_real(&mut s, v).unwrap();
            let text = String::from_utf8(s).unwrap();
            assert_eq!(text.parse::<f64>().unwrap(), v, "{text}");
            assert!(text.len() < 30, "{text}");
        }
    }
}
