//! The result rows of a run: collected by the stepping loop, formatted and written by a writer
//! thread.
//!
//! The stepping loop only copies each row's raw values (time, every recorded column, status)
//! into a [`Batch`]; a full batch is handed to the writer thread, which formats its rows (Reals
//! in the shortest text that reads back to the same `f64`, see [`push_real`]; Integers with
//! `itoa`; Booleans as `0`/`1`; Strings as quoted CSV cells) while the loop goes on filling the other batch. Two batches are passed
//! back and forth, so after the start neither side allocates. The rows reach the output in the
//! order they were recorded, so the file is the same byte for byte as one written row by row.

use std::io::Write;
use std::sync::{Condvar, Mutex, MutexGuard};

/// Appends `v` in the shortest text that reads back to the same `f64`, as `ryu` writes it
/// (`0.1`, `1.0`, `1e-7`, `1e16`, `NaN`, `inf`, `-inf`). The digits come from `zmij` (about
/// three times cheaper than `ryu`); the one difference in its text, the `+` of a positive
/// exponent (`1e+16`), is left out.
pub(crate) fn push_real(line: &mut Vec<u8>, v: f64) {
    let mut buffer = zmij::Buffer::new();
    let text = buffer.format(v).as_bytes();
    // A `+` can only be that of an exponent, `e+N` to `e+NNN` at the end.
    let tail = text.len().saturating_sub(4);
    match text[tail..].iter().position(|&c| c == b'+') {
        None => line.extend_from_slice(text),
        Some(i) => {
            line.extend_from_slice(&text[..tail + i]);
            line.extend_from_slice(&text[tail + i + 1..]);
        }
    }
}

/// Appends `text` as a quoted CSV cell (`"` doubled inside).
pub(crate) fn push_text(line: &mut Vec<u8>, text: &str) {
    line.push(b'"');
    for &b in text.as_bytes() {
        if b == b'"' {
            line.push(b'"');
        }
        line.push(b);
    }
    line.push(b'"');
}

/// What a recorded column holds and where it is among a row's values of its kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum CellKind {
    /// A Real (`f64`): index into the row's Reals.
    Real(usize),
    /// An Integer or Enumeration (`i32`): index into the row's Integers.
    Integer(usize),
    /// A Boolean: index into the row's Booleans.
    Boolean(usize),
    /// A String: index into the row's Strings, written as a quoted CSV cell.
    Text(usize),
}

/// How many values of each kind one row holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct RowWidth {
    /// Reals per row.
    pub(crate) reals: usize,
    /// Integers per row.
    pub(crate) ints: usize,
    /// Booleans per row.
    pub(crate) bools: usize,
    /// Strings per row.
    pub(crate) texts: usize,
}

/// Rows per batch: large enough that handing a batch over is rare, small enough that the
/// writer starts early.
const ROWS_PER_BATCH: usize = 256;

/// The raw values of up to [`ROWS_PER_BATCH`] rows, each kind in row-major order (a row's
/// values are whole output buffers, copied as they are; the columns pick from them).
pub(crate) struct Batch {
    times: Vec<f64>,
    status: Vec<i32>,
    reals: Vec<f64>,
    ints: Vec<i32>,
    bools: Vec<bool>,
    /// The Strings of every row, one after another; `text_ends[i]` is where the i-th ends.
    texts: String,
    text_ends: Vec<usize>,
}

impl Batch {
    fn new(width: RowWidth) -> Self {
        Self {
            times: Vec::with_capacity(ROWS_PER_BATCH),
            status: Vec::with_capacity(ROWS_PER_BATCH),
            reals: Vec::with_capacity(width.reals * ROWS_PER_BATCH),
            ints: Vec::with_capacity(width.ints * ROWS_PER_BATCH),
            bools: Vec::with_capacity(width.bools * ROWS_PER_BATCH),
            texts: String::new(),
            text_ends: Vec::with_capacity(width.texts * ROWS_PER_BATCH),
        }
    }

    /// Starts a row at `t`; its values follow with [`Batch::reals`], [`Batch::integers`] and
    /// [`Batch::booleans`] (as many of each kind as the [`RowWidth`] says), then
    /// [`Batch::end_row`].
    pub(crate) fn start_row(&mut self, t: f64) {
        self.times.push(t);
    }

    pub(crate) fn reals(&mut self, v: &[f64]) {
        self.reals.extend_from_slice(v);
    }

    pub(crate) fn integers(&mut self, v: &[i32]) {
        self.ints.extend_from_slice(v);
    }

    pub(crate) fn booleans(&mut self, v: &[bool]) {
        self.bools.extend_from_slice(v);
    }

    pub(crate) fn texts(&mut self, v: &[String]) {
        for text in v {
            self.texts.push_str(text);
            self.text_ends.push(self.texts.len());
        }
    }

    /// The `i`-th String of the batch.
    fn text(&self, i: usize) -> &str {
        let start = if i == 0 { 0 } else { self.text_ends[i - 1] };
        &self.texts[start..self.text_ends[i]]
    }

    /// Ends the row with its status code.
    pub(crate) fn end_row(&mut self, status: i32) {
        self.status.push(status);
    }

    fn is_full(&self) -> bool {
        self.times.len() >= ROWS_PER_BATCH
    }

    fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    fn clear(&mut self) {
        self.times.clear();
        self.status.clear();
        self.reals.clear();
        self.ints.clear();
        self.bools.clear();
        self.texts.clear();
        self.text_ends.clear();
    }
}

/// Formats the rows of batches into one reused line buffer.
pub(crate) struct RowFormatter {
    columns: Vec<CellKind>,
    width: RowWidth,
    line: Vec<u8>,
}

impl RowFormatter {
    /// A formatter of rows `width` wide whose cells are `columns`.
    pub(crate) fn new(columns: Vec<CellKind>, width: RowWidth) -> Self {
        let line = Vec::with_capacity(32 * (columns.len() + 2));
        Self {
            columns,
            width,
            line,
        }
    }

    /// Writes every row of `batch`: `time,cell,…,cell,status\n`.
    fn write(&mut self, batch: &Batch, out: &mut impl Write) -> std::io::Result<()> {
        let w = self.width;
        for (row, (&t, &status)) in batch.times.iter().zip(&batch.status).enumerate() {
            let reals = &batch.reals[row * w.reals..(row + 1) * w.reals];
            let ints = &batch.ints[row * w.ints..(row + 1) * w.ints];
            let bools = &batch.bools[row * w.bools..(row + 1) * w.bools];
            let line = &mut self.line;
            line.clear();
            push_real(line, t);
            for column in &self.columns {
                line.push(b',');
                match *column {
                    CellKind::Real(k) => push_real(line, reals[k]),
                    CellKind::Integer(k) => {
                        line.extend_from_slice(itoa::Buffer::new().format(ints[k]).as_bytes())
                    }
                    CellKind::Boolean(k) => line.push(if bools[k] { b'1' } else { b'0' }),
                    CellKind::Text(k) => push_text(line, batch.text(row * w.texts + k)),
                }
            }
            line.push(b',');
            line.extend_from_slice(itoa::Buffer::new().format(status).as_bytes());
            line.push(b'\n');
            out.write_all(line)?;
        }
        Ok(())
    }
}

/// The two batches' meeting point between the stepping loop and the writer thread.
#[derive(Default)]
struct Slots {
    /// A filled batch for the writer.
    full: Option<Batch>,
    /// A written (cleared) batch for the stepping loop.
    empty: Option<Batch>,
    /// The stepping loop has handed over its last batch.
    closed: bool,
    /// The writer stopped on an error.
    failed: bool,
}

/// The hand-over of batches between the stepping loop and the writer thread.
pub(crate) struct Exchange {
    slots: Mutex<Slots>,
    changed: Condvar,
}

impl Exchange {
    /// A hand-over holding the spare batch, and the batch the stepping loop fills first.
    pub(crate) fn new(width: RowWidth) -> (Self, Batch) {
        let exchange = Self {
            slots: Mutex::new(Slots {
                empty: Some(Batch::new(width)),
                ..Slots::default()
            }),
            changed: Condvar::new(),
        };
        (exchange, Batch::new(width))
    }

    fn lock(&self) -> MutexGuard<'_, Slots> {
        // A poisoned lock only means the other side panicked; its panic is reported by `join`.
        self.slots.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn wait<'a>(&self, guard: MutexGuard<'a, Slots>) -> MutexGuard<'a, Slots> {
        self.changed.wait(guard).unwrap_or_else(|e| e.into_inner())
    }

    /// Called after each row: hands `batch` to the writer once it is full and takes the
    /// writer's empty one instead. `false` when the writer has failed (its error is returned
    /// by [`Exchange::writer`]); the stepping loop then stops.
    pub(crate) fn row_done(&self, batch: &mut Batch) -> bool {
        if !batch.is_full() {
            return true;
        }
        self.hand_over(batch)
    }

    fn hand_over(&self, batch: &mut Batch) -> bool {
        let mut slots = self.lock();
        while slots.full.is_some() && !slots.failed {
            slots = self.wait(slots);
        }
        if slots.failed {
            return false;
        }
        while slots.empty.is_none() && !slots.failed {
            slots = self.wait(slots);
        }
        let Some(empty) = slots.empty.take() else {
            return false;
        };
        slots.full = Some(std::mem::replace(batch, empty));
        self.changed.notify_all();
        true
    }

    /// Hands over the last, partly filled batch and tells the writer to finish.
    pub(crate) fn close(&self, mut batch: Batch) {
        if !batch.is_empty() {
            self.hand_over(&mut batch);
        }
        let mut slots = self.lock();
        slots.closed = true;
        self.changed.notify_all();
    }

    /// The writer thread's work: formats and writes every batch handed over until
    /// [`Exchange::close`]; stops at the first error.
    pub(crate) fn writer(
        &self,
        mut formatter: RowFormatter,
        out: &mut impl Write,
    ) -> std::io::Result<()> {
        let mut slots = self.lock();
        loop {
            if let Some(mut batch) = slots.full.take() {
                drop(slots);
                let written = formatter.write(&batch, out);
                batch.clear();
                slots = self.lock();
                if let Err(e) = written {
                    slots.failed = true;
                    self.changed.notify_all();
                    return Err(e);
                }
                slots.empty = Some(batch);
                self.changed.notify_all();
            } else if slots.closed {
                return Ok(());
            } else {
                slots = self.wait(slots);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `push_real` writes `ryu`'s text: for special values, the powers of ten around the
    /// switches to exponent notation, and random bit patterns and values of the usual size.
    #[test]
    fn reals_are_written_as_ryu_writes_them() {
        let mut values = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            0.1,
            1.0 / 3.0,
            123456.789,
            -2.5e-310,
        ];
        for e in -30..=30 {
            let p = 10f64.powi(e);
            values.extend([
                p,
                -p,
                p * 1.5,
                p * 0.999_999_999,
                p.next_up(),
                p.next_down(),
            ]);
        }
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..300_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            values.push(f64::from_bits(x));
            values.push((x >> 11) as f64 / (1u64 << 53) as f64 * 1000.0 - 500.0);
        }
        let mut line = Vec::new();
        for v in values {
            line.clear();
            push_real(&mut line, v);
            assert_eq!(
                std::str::from_utf8(&line).unwrap(),
                ryu::Buffer::new().format(v),
                "{v:e}"
            );
        }
    }

    /// Columns of the tests: a Real, an Integer, a Boolean and another Real, picked out of rows
    /// of 3 Reals (the third not recorded), 1 Integer and 1 Boolean.
    const COLUMNS: [CellKind; 4] = [
        CellKind::Real(1),
        CellKind::Integer(0),
        CellKind::Boolean(0),
        CellKind::Real(0),
    ];
    const WIDTH: RowWidth = RowWidth {
        reals: 3,
        ints: 1,
        bools: 1,
        texts: 0,
    };

    fn rows(n: usize) -> Vec<u8> {
        let (exchange, mut batch) = Exchange::new(WIDTH);
        let mut out = Vec::new();
        std::thread::scope(|s| {
            let writer =
                s.spawn(|| exchange.writer(RowFormatter::new(COLUMNS.to_vec(), WIDTH), &mut out));
            for k in 0..n {
                batch.start_row(k as f64 * 0.1);
                batch.reals(&[1.0 / (k + 4) as f64, 1.0 / (k + 1) as f64, -7.0]);
                batch.integers(&[k as i32 - 3]);
                batch.booleans(&[k % 2 == 1]);
                batch.end_row(i32::from(k == 2));
                assert!(exchange.row_done(&mut batch));
            }
            exchange.close(batch);
            writer.join().unwrap().unwrap();
        });
        out
    }

    #[test]
    fn rows_are_written_in_order_as_formatted_one_by_one() {
        // Three rows written out by hand: 1/(k+1), k − 3, k odd, 1/(k+4), status 1 at k = 2.
        let text = String::from_utf8(rows(3)).unwrap();
        assert_eq!(
            text,
            "0.0,1.0,-3,0,0.25,0\n\
             0.1,0.5,-2,1,0.2,0\n\
             0.2,0.3333333333333333,-1,0,0.16666666666666666,1\n"
        );
        // Several batches: every row once, in order, each as it would be formatted alone.
        let n = 3 * ROWS_PER_BATCH + 7;
        let text = String::from_utf8(rows(n)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), n);
        for (k, line) in lines.iter().enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), 6, "{line}");
            assert_eq!(cells[0].parse::<f64>().unwrap(), k as f64 * 0.1, "{line}");
            assert_eq!(
                cells[1].parse::<f64>().unwrap(),
                1.0 / (k + 1) as f64,
                "{line}"
            );
            assert_eq!(cells[2], (k as i32 - 3).to_string(), "{line}");
            assert_eq!(cells[3], if k % 2 == 1 { "1" } else { "0" }, "{line}");
            assert_eq!(
                cells[4].parse::<f64>().unwrap(),
                1.0 / (k + 4) as f64,
                "{line}"
            );
            assert_eq!(cells[5], if k == 2 { "1" } else { "0" }, "{line}");
        }
    }

    struct Failing(usize);

    impl Write for Failing {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.0 == 0 {
                return Err(std::io::Error::other("disk full"));
            }
            self.0 -= 1;
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_write_error_stops_the_stepping_loop_and_is_returned() {
        let width = RowWidth {
            reals: 1,
            ..RowWidth::default()
        };
        let (exchange, mut batch) = Exchange::new(width);
        let mut out = Failing(10);
        let (accepted, result) = std::thread::scope(|s| {
            let writer = s.spawn(|| {
                exchange.writer(RowFormatter::new(vec![CellKind::Real(0)], width), &mut out)
            });
            let mut accepted = 0usize;
            for k in 0..100 * ROWS_PER_BATCH {
                batch.start_row(k as f64);
                batch.reals(&[1.0]);
                batch.end_row(0);
                if !exchange.row_done(&mut batch) {
                    break;
                }
                accepted += 1;
            }
            exchange.close(batch);
            (accepted, writer.join().unwrap())
        });
        assert_eq!(result.unwrap_err().to_string(), "disk full");
        // The loop learns of the error at a hand-over, long before all rows are recorded.
        assert!(accepted < 100 * ROWS_PER_BATCH, "{accepted}");
    }

    #[test]
    fn strings_are_quoted_cells() {
        let width = RowWidth {
            reals: 1,
            texts: 2,
            ..RowWidth::default()
        };
        let columns = vec![CellKind::Text(1), CellKind::Real(0), CellKind::Text(0)];
        let (exchange, mut batch) = Exchange::new(width);
        let mut out = Vec::new();
        std::thread::scope(|s| {
            let writer = s.spawn(|| exchange.writer(RowFormatter::new(columns, width), &mut out));
            for (k, (a, b)) in [("x", "say \"hi\", then go"), ("", "ü\nnext")]
                .into_iter()
                .enumerate()
            {
                batch.start_row(k as f64);
                batch.reals(&[0.5]);
                batch.texts(&[a.to_string(), b.to_string()]);
                batch.end_row(0);
                assert!(exchange.row_done(&mut batch));
            }
            exchange.close(batch);
            writer.join().unwrap().unwrap();
        });
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "0.0,\"say \"\"hi\"\", then go\",0.5,\"x\",0\n1.0,\"ü\nnext\",0.5,\"\",0\n"
        );
    }
}
