//! Output files: `processed.csv` (the chain's per-sample outputs under their spec §5 names)
//! and small formatting helpers for tables printed to the terminal and the report.

use crate::chain::ChainOutputs;
use std::path::Path;

/// The columns of `processed.csv` after `time`, in order: every output of spec §5.
pub const PROCESSED_COLUMNS: [&str; 19] = [
    "crankshaftTorque",
    "torque.wheelSum",
    "torque.gearboxOutput",
    "torque.gearboxInput",
    "torque.converterEfficiency",
    "torque.oilPump",
    "torque.converter",
    "crankshaftTorqueVariant[1]",
    "crankshaftTorqueVariant[2]",
    "crankshaftTorqueVariant[3]",
    "crankshaftTorqueVariant[4]",
    "referenceTorqueFiltered",
    "deviation",
    "relativeDeviation",
    "withinTolerance",
    "evaluationValid",
    "tableClamped",
    "inputValid",
    "gearboxLossIterations",
];

/// The spec §5 column names.
pub fn processed_columns() -> &'static [&'static str] {
    &PROCESSED_COLUMNS
}

/// A sample's values in the order of [`processed_columns`]; flags as 0/1.
fn row(o: &ChainOutputs) -> [f64; 19] {
    let s = &o.stages;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    [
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
        flag(o.within_tolerance),
        flag(o.evaluation_valid),
        flag(s.table_clamped),
        flag(o.input_valid),
        f64::from(s.gearbox_loss_iterations),
    ]
}

/// Writes `processed.csv`: `time`, then [`processed_columns`], one row per sample.
/// Numbers are written in Rust's shortest round-trip form (bit-exact when read back).
pub fn write_processed(
    path: &Path,
    time_s: &[f64],
    outputs: &[ChainOutputs],
) -> anyhow::Result<()> {
    use anyhow::Context;
    let mut writer = csv::Writer::from_path(path)
        .with_context(|| format!("{}: cannot create", path.display()))?;
    let mut header = vec!["time"];
    header.extend_from_slice(processed_columns());
    writer
        .write_record(&header)
        .with_context(|| format!("{}: cannot write", path.display()))?;
    let mut fields: Vec<String> = Vec::with_capacity(header.len());
    for (&t, o) in time_s.iter().zip(outputs) {
        fields.clear();
        fields.push(t.to_string());
        let values = row(o);
        for (k, v) in values.iter().enumerate() {
            // Flags and the iteration count are integers.
            if k >= 14 {
                fields.push(format!("{}", *v as i64));
            } else {
                fields.push(v.to_string());
            }
        }
        writer
            .write_record(&fields)
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    writer
        .flush()
        .with_context(|| format!("{}: cannot write", path.display()))?;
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
