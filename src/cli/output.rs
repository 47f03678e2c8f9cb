//! Output files: `processed.csv` (the chain's per-sample outputs under their spec §5 names)
//! and small formatting helpers for tables printed to the terminal and the report.

use crate::chain::ChainOutputs;
use std::path::Path;

/// The columns of `processed.csv` after `time`, in order: every output of spec §5.
pub const PROCESSED_COLUMNS: [&str; 19] = crate::chain::OUTPUT_NAMES;

/// The spec §5 column names.
pub fn processed_columns() -> &'static [&'static str] {
    &PROCESSED_COLUMNS
}

/// Appends `v` as Rust's `Display` for `f64` writes it (`{v}`): the shortest digits that read
/// back to the same `f64`, in plain decimal notation (`1`, `-0`, `0.0000001`,
/// `100000000000000000000`, `NaN`, `inf`). Writing into the reused buffer does not allocate
/// once the buffer has grown to a row's length.
fn push_f64(out: &mut Vec<u8>, v: f64) {
    use std::io::Write;
    // Writing into a `Vec` cannot fail.
    let _ = write!(out, "{v}");
}

/// Appends one `processed.csv` row (without its line end): `time`, then the values of
/// [`processed_columns`]; flags as 0/1, the iteration count as an integer.
fn push_row(out: &mut Vec<u8>, t: f64, o: &ChainOutputs) {
    let s = &o.stages;
    push_f64(out, t);
    for v in [
        s.crankshaft_torque_nm,
        s.wheel_sum_nm,
        s.gearbox_output_nm,
        s.gearbox_input_nm,
        s.converter_efficiency_nm,
        s.oil_pump_nm,
        s.converter_nm,
        s.variants_nm[0],
        s.variants_nm[1],
        s.variants_nm[2],
        s.variants_nm[3],
        o.reference_filtered_nm,
        o.deviation_nm,
        o.relative_deviation,
    ] {
        out.push(b',');
        push_f64(out, v);
    }
    for flag in [
        o.within_tolerance,
        o.evaluation_valid,
        s.table_clamped,
        o.input_valid,
    ] {
        out.extend_from_slice(if flag { b",1" } else { b",0" });
    }
    out.push(b',');
    out.extend_from_slice(
        itoa::Buffer::new()
            .format(s.gearbox_loss_iterations)
            .as_bytes(),
    );
}

/// Writes `processed.csv`: `time`, then [`processed_columns`], one row per sample.
/// Numbers are written in Rust's shortest round-trip form (bit-exact when read back), rows
/// into one reused buffer through a buffered writer.
pub fn write_processed(
    path: &Path,
    time_s: &[f64],
    outputs: &[ChainOutputs],
) -> anyhow::Result<()> {
    use anyhow::Context;
    use std::io::Write;
    let file = std::fs::File::create(path)
        .with_context(|| format!("{}: cannot create", path.display()))?;
    let mut writer = std::io::BufWriter::with_capacity(1 << 16, file);
    let mut line: Vec<u8> = Vec::with_capacity(512);
    line.extend_from_slice(b"time");
    for name in processed_columns() {
        line.push(b',');
        line.extend_from_slice(name.as_bytes());
    }
    line.push(b'\n');
    let write_error = || format!("{}: cannot write", path.display());
    writer.write_all(&line).with_context(write_error)?;
    for (&t, o) in time_s.iter().zip(outputs) {
        line.clear();
        push_row(&mut line, t, o);
        line.push(b'\n');
        writer.write_all(&line).with_context(write_error)?;
    }
    writer.flush().with_context(write_error)?;
    Ok(())
}

/// A text table with right-aligned columns (first column left-aligned), for the terminal;
/// `markdown` adds the pipes and the rule of a Markdown table.
pub fn format_table(header: &[&str], rows: &[Vec<String>], markdown: bool) -> String {
    let columns = header.len();
    let mut widths: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for row in rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: Vec<&str>| -> String {
        let mut out = String::new();
        for (k, cell) in cells.iter().enumerate().take(columns) {
            let pad = widths[k].saturating_sub(cell.chars().count());
            if markdown {
                out.push_str("| ");
            } else if k > 0 {
                out.push_str("  ");
            }
            if k == 0 {
                out.push_str(cell);
                out.push_str(&" ".repeat(pad));
            } else {
                out.push_str(&" ".repeat(pad));
                out.push_str(cell);
            }
            if markdown {
                out.push(' ');
            }
        }
        if markdown {
            out.push('|');
        }
        out.trim_end().to_string() + "\n"
    };
    let mut out = line(header.to_vec());
    if markdown {
        let mut rule = String::new();
        for (k, w) in widths.iter().enumerate() {
            rule.push_str(if k == 0 { "|:" } else { "|" });
            rule.push_str(&"-".repeat(*w + 1));
            rule.push_str(if k == 0 { "" } else { ":" });
        }
        rule.push_str("|\n");
        out.push_str(&rule);
    }
    for row in rows {
        out.push_str(&line(row.iter().map(String::as_str).collect()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_column_list_matches_the_spec() {
        let columns = processed_columns();
        assert_eq!(columns.len(), 19);
        assert_eq!(columns[0], "crankshaftTorque");
        assert_eq!(columns[18], "gearboxLossIterations");
    }

    fn display_form(v: f64) -> String {
        let mut out = Vec::new();
        push_f64(&mut out, v);
        String::from_utf8(out).expect("ASCII")
    }

    #[test]
    fn numbers_are_written_as_display_writes_them() {
        // Each expected text is Rust's `Display` of the value, written out by hand.
        for (v, text) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (1.0, "1"),
            (-2.5, "-2.5"),
            (0.01, "0.01"),
            (1e-7, "0.0000001"),
            (-1.5e-7, "-0.00000015"),
            (1e20, "100000000000000000000"),
            (1.2345e16, "12345000000000000"),
            (123.456, "123.456"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(display_form(v), text, "{v:e}");
        }
        // The smallest subnormal, 4.94e-324, shortest form 5e-324: 323 zeros after the point.
        assert_eq!(display_form(5e-324), format!("0.{}5", "0".repeat(323)));
    }

    #[test]
    fn plain_table_aligns_columns() {
        let text = format_table(
            &["level", "pass"],
            &[
                vec!["250".to_string(), "yes".to_string()],
                vec!["1000".to_string(), "no".to_string()],
            ],
            false,
        );
        assert_eq!(text, "level  pass\n250     yes\n1000     no\n");
    }

    #[test]
    fn markdown_table_has_a_rule() {
        let text = format_table(&["a", "b"], &[vec!["1".to_string(), "2".to_string()]], true);
        assert_eq!(text, "| a | b |\n|:--|--:|\n| 1 | 2 |\n");
    }
}
