//! Output files: `processed.csv` (the chain's per-sample outputs under their FMU interface names)
//! and small formatting helpers for tables printed to the terminal and the report.

use crankcheck::chain::ChainOutputs;
use std::path::Path;

/// The columns of `processed.csv` after `time`, in order: every output of the DVM FMU.
pub const PROCESSED_COLUMNS: [&str; 19] = crankcheck::chain::OUTPUT_NAMES;

/// The FMU interface's column names.
pub fn processed_columns() -> &'static [&'static str] {
    &PROCESSED_COLUMNS
}

/// Appends `v` as `zmij` writes it: the shortest digits that read back to the same `f64`
/// (`str::parse`, Python's `float`), in decimal notation for moderate exponents and in
/// scientific notation beyond them: `0.0`, `-0.0`, `1.0`, `-2.5`, `0.01`, `1e-7`, `1e+16`,
/// `1.2345e+16`, `5e-324`, `NaN`, `inf`, `-inf`. Nothing is allocated.
fn push_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(zmij::Buffer::new().format(v).as_bytes());
}

/// Appends one `processed.csv` row (without its line end): `time`, then the values of
/// [`processed_columns`]; flags as 0/1, the iteration count as an integer.
fn push_row(out: &mut Vec<u8>, t: f64, o: &ChainOutputs) {
    let s = &o.stages;
    push_f64(out, t);
    // (bits, text in `out`) of the column before and of the first torque column.
    let mut previous: Option<(u64, std::ops::Range<usize>)> = None;
    let mut first: Option<(u64, std::ops::Range<usize>)> = None;
    for v in o.real_outputs() {
        out.push(b',');
        // Several columns repeat another (a variant is the chosen torque, the converter
        // torque is variant 1 …): a value bit-identical to the column before or to the first
        // torque column is copied as text, which is the text it would be written as.
        let bits = v.to_bits();
        let start = out.len();
        let same = [&previous, &first]
            .into_iter()
            .flatten()
            .find(|(b, _)| *b == bits)
            .map(|(_, text)| text.clone());
        match same {
            Some(text) => out.extend_from_within(text),
            None => push_f64(out, v),
        }
        previous = Some((bits, start..out.len()));
        if first.is_none() {
            first = previous.clone();
        }
    }
    for flag in o.flag_outputs() {
        out.extend_from_slice(if flag { b",1" } else { b",0" });
    }
    out.push(b',');
    out.extend_from_slice(
        itoa::Buffer::new()
            .format(s.gearbox_loss_iterations)
            .as_bytes(),
    );
}

/// Writes `processed.csv` row by row: the header on creation, one [`write_row`] per sample,
/// [`finish`] to flush. Each row is formatted into one reused buffer behind a buffered writer,
/// so writing allocates nothing per row once the buffer has grown to a row's length.
///
/// ```no_run
/// # fn demo(time_s: &[f64], outputs: &[crankcheck::chain::ChainOutputs]) -> anyhow::Result<()> {
/// use crankcheck_cli::output::ProcessedWriter;
/// let mut writer = ProcessedWriter::create(std::path::Path::new("processed.csv"))?;
/// for (&t, o) in time_s.iter().zip(outputs) {
///     writer.write_row(t, o)?;
/// }
/// writer.finish()?;
/// # Ok(()) }
/// ```
///
/// [`write_row`]: ProcessedWriter::write_row
/// [`finish`]: ProcessedWriter::finish
pub struct ProcessedWriter<W: std::io::Write> {
    writer: W,
    /// Names the destination in error messages (the file's path).
    name: String,
    line: Vec<u8>,
}

impl ProcessedWriter<std::io::BufWriter<std::fs::File>> {
    /// Creates (truncates) the file at `path` behind a 64 KiB buffer and writes the header.
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        use anyhow::Context;
        let file = std::fs::File::create(path)
            .with_context(|| format!("{}: cannot create", path.display()))?;
        Self::new(
            std::io::BufWriter::with_capacity(1 << 16, file),
            path.display().to_string(),
        )
    }
}

impl<W: std::io::Write> ProcessedWriter<W> {
    /// Writes the header (`time`, then [`processed_columns`]) to `writer`; `name` names the
    /// destination in error messages (`<name>: cannot write`). `writer` should be buffered:
    /// every row is one `write_all` call.
    pub fn new(writer: W, name: impl Into<String>) -> anyhow::Result<Self> {
        let mut this = Self {
            writer,
            name: name.into(),
            line: Vec::with_capacity(512),
        };
        this.line.extend_from_slice(b"time");
        for column in processed_columns() {
            this.line.push(b',');
            this.line.extend_from_slice(column.as_bytes());
        }
        this.line.push(b'\n');
        this.flush_line()?;
        Ok(this)
    }

    fn flush_line(&mut self) -> anyhow::Result<()> {
        use anyhow::Context;
        let name = &self.name;
        self.writer
            .write_all(&self.line)
            .with_context(|| format!("{name}: cannot write"))
    }

    /// Writes one sample: `time_s`, then the outputs in the order of [`processed_columns`].
    pub fn write_row(&mut self, time_s: f64, outputs: &ChainOutputs) -> anyhow::Result<()> {
        self.line.clear();
        push_row(&mut self.line, time_s, outputs);
        self.line.push(b'\n');
        self.flush_line()
    }

    /// Flushes the buffered rows and returns the underlying writer.
    pub fn finish(mut self) -> anyhow::Result<W> {
        use anyhow::Context;
        let name = &self.name;
        self.writer
            .flush()
            .with_context(|| format!("{name}: cannot write"))?;
        Ok(self.writer)
    }
}

/// Writes `processed.csv` from whole columns: `time`, then [`processed_columns`], one row per
/// sample (through [`ProcessedWriter`]). Numbers are written in the shortest form that reads
/// back to the same `f64`.
pub fn write_processed(
    path: &Path,
    time_s: &[f64],
    outputs: &[ChainOutputs],
) -> anyhow::Result<()> {
    let mut writer = ProcessedWriter::create(path)?;
    for (&t, o) in time_s.iter().zip(outputs) {
        writer.write_row(t, o)?;
    }
    writer.finish()?;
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
    use crankcheck::chain::{StageInputs, StageOutputs};

    #[test]
    fn the_column_list_matches_the_spec() {
        let columns = processed_columns();
        assert_eq!(columns.len(), 19);
        assert_eq!(columns[0], "crankshaftTorque");
        assert_eq!(columns[18], "gearboxLossIterations");
    }

    fn written(v: f64) -> String {
        let mut out = Vec::new();
        push_f64(&mut out, v);
        String::from_utf8(out).expect("ASCII")
    }

    #[test]
    fn numbers_are_written_in_the_shortest_round_trip_form() {
        // Each expected text written out by hand: the shortest decimal digits of the value,
        // plain for moderate exponents, scientific beyond them.
        for (v, text) in [
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (1.0, "1.0"),
            (-5.0, "-5.0"),
            (-2.5, "-2.5"),
            (0.1, "0.1"),
            (0.01, "0.01"),
            (1e-7, "1e-7"),
            (-1.5e-7, "-1.5e-7"),
            (1e15, "1000000000000000.0"),
            (1e16, "1e+16"),
            (1e20, "1e+20"),
            (1.2345e16, "1.2345e+16"),
            (1e-5, "0.00001"),
            (123.456, "123.456"),
            (5e-324, "5e-324"),
            (f64::MAX, "1.7976931348623157e+308"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(written(v), text, "{v:e}");
        }
    }

    /// The significant digits of a decimal text (no sign, point, exponent or leading and
    /// trailing zeros).
    fn significant_digits(text: &str) -> String {
        let mantissa = text.split(['e', 'E']).next().unwrap_or("");
        let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
        digits.trim_matches('0').to_string()
    }

    /// Reads `text` back and checks it is `v` bit for bit and no longer than `Display`'s
    /// shortest digits (both are shortest; they may differ in the last digit of a tie).
    fn assert_round_trip(v: f64) {
        let text = written(v);
        let back: f64 = text.parse().expect("parses");
        if v.is_nan() {
            assert!(back.is_nan(), "{text}");
            return;
        }
        assert_eq!(back.to_bits(), v.to_bits(), "{v:e} written as {text}");
        if v.is_finite() && v != 0.0 {
            assert_eq!(
                significant_digits(&text).len(),
                significant_digits(&format!("{v:e}")).len(),
                "{v:e} written as {text}"
            );
        }
    }

    #[test]
    fn edge_values_read_back_bit_identical() {
        for v in [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::from_bits(1),
            -f64::from_bits(1),
            f64::from_bits(0x000f_ffff_ffff_ffff),
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            1e15,
            1e16,
            1e-5,
            1e-6,
            1e-7,
            9_007_199_254_740_993.0,
            // The exact tie on which an earlier writer and `Display` differed (the sum is
            // exact: the spacing of doubles there is 0.25).
            -(1_677_556_000_000_000.0 + 0.25),
            0.1 + 0.2,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            assert_round_trip(v);
        }
    }

    #[test]
    fn every_exponent_reads_back_bit_identical() {
        // Each of the 2048 biased exponents with the smallest, largest and two middle
        // mantissas, of either sign: zeros, subnormals, normals from 2^-1022 to 2^1023,
        // infinities and NaNs.
        for exponent in 0u64..2048 {
            for mantissa in [0, 1, 0x8_0000_0000_0001, 0x5_5555_5555_5555, (1 << 52) - 1] {
                for sign in [0, 1u64 << 63] {
                    assert_round_trip(f64::from_bits(sign | exponent << 52 | mantissa));
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(20_000))]

        #[test]
        fn every_bit_pattern_reads_back_identical(bits in proptest::prelude::any::<u64>()) {
            assert_round_trip(f64::from_bits(bits));
        }

        #[test]
        fn subnormals_read_back_identical(bits in 1u64..(1u64 << 52), negative: bool) {
            let v = f64::from_bits(bits);
            assert_round_trip(if negative { -v } else { v });
        }

        #[test]
        fn measured_magnitudes_read_back_identical(v in -1e5f64..1e5) {
            assert_round_trip(v);
        }
    }

    /// Outputs whose written values are `first`, `first + 1`, … in column order (the 14
    /// numbers after `time`), then the flags and the count given.
    fn outputs_with(first: f64, flags: [bool; 4], iterations: u32) -> ChainOutputs {
        let v = |k: u32| first + f64::from(k);
        let inputs = StageInputs {
            time_s: 0.0,
            wheel_torque_nm: 0.0,
            engine_speed_rad_s: 0.0,
            turbine_speed_rad_s: 0.0,
            output_speed_rad_s: 0.0,
            engine_acceleration_rad_s2: 0.0,
            turbine_acceleration_rad_s2: 0.0,
            output_acceleration_rad_s2: 0.0,
            gear: 1,
            oil_temperature_k: 350.0,
            lockup_closed: false,
        };
        let stages = StageOutputs {
            wheel_sum_nm: v(1),
            gearbox_output_nm: v(2),
            gearbox_mesh_nm: f64::NAN,
            gearbox_loss_nm: f64::NAN,
            gearbox_input_nm: v(3),
            speed_ratio: f64::NAN,
            converter_efficiency_nm: v(4),
            oil_pump_loss_nm: f64::NAN,
            oil_pump_nm: v(5),
            converter_nm: v(6),
            residual_nm: f64::NAN,
            engine_inertia_nm: f64::NAN,
            variants_nm: [v(7), v(8), v(9), v(10)],
            crankshaft_torque_nm: v(0),
            gearbox_loss_iterations: iterations,
            gearbox_loss_converged: true,
            gearbox_loss_fallback: false,
            oil_pump_loss_iterations: 0,
            oil_pump_loss_fallback: false,
            table_clamped: flags[2],
            gear_supported: true,
            loss_table_missing: false,
        };
        ChainOutputs {
            inputs,
            stages,
            reference_filtered_nm: v(11),
            deviation_nm: v(12),
            relative_deviation: v(13),
            within_tolerance: flags[0],
            evaluation_valid: flags[1],
            input_valid: flags[3],
        }
    }

    #[test]
    fn the_row_writer_writes_the_header_and_one_line_per_row() {
        let mut writer = ProcessedWriter::new(Vec::new(), "memory").expect("header");
        writer
            .write_row(0.25, &outputs_with(0.5, [true, false, true, false], 7))
            .expect("row 1");
        writer
            .write_row(0.75, &outputs_with(-20.5, [false, true, false, true], 12))
            .expect("row 2");
        let text = String::from_utf8(writer.finish().expect("flush")).expect("ASCII");
        let expected = concat!(
            "time,crankshaftTorque,torque.wheelSum,torque.gearboxOutput,torque.gearboxInput,",
            "torque.converterEfficiency,torque.oilPump,torque.converter,",
            "crankshaftTorqueVariant[1],crankshaftTorqueVariant[2],crankshaftTorqueVariant[3],",
            "crankshaftTorqueVariant[4],referenceTorqueFiltered,deviation,relativeDeviation,",
            "withinTolerance,evaluationValid,tableClamped,inputValid,gearboxLossIterations\n",
            "0.25,0.5,1.5,2.5,3.5,4.5,5.5,6.5,7.5,8.5,9.5,10.5,11.5,12.5,13.5,1,0,1,0,7\n",
            "0.75,-20.5,-19.5,-18.5,-17.5,-16.5,-15.5,-14.5,-13.5,-12.5,-11.5,-10.5,-9.5,-8.5,",
            "-7.5,0,1,0,1,12\n",
        );
        assert_eq!(text, expected);
    }

    #[test]
    fn repeated_values_are_written_as_the_value_itself() {
        // Variants 1, 2 equal to the converter torque, 3, 4 to the chosen torque, the
        // efficiency term to the gearbox input, and a deviation of −0 after a +0 reference
        // (equal as numbers, not as bits); NaN repeated.
        let mut o = outputs_with(0.1, [true, true, false, true], 3);
        o.stages.crankshaft_torque_nm = 123.456;
        o.stages.gearbox_input_nm = f64::NAN;
        o.stages.converter_efficiency_nm = f64::NAN;
        o.stages.converter_nm = 1e-7;
        o.stages.variants_nm = [1e-7, 1e-7, 123.456, 123.456];
        o.reference_filtered_nm = 0.0;
        o.deviation_nm = -0.0;
        o.relative_deviation = -0.0;
        let mut line = Vec::new();
        push_row(&mut line, 2.5, &o);
        let text = String::from_utf8(line).expect("ASCII");
        // wheelSum 1.1 and gearboxOutput 2.1 and oilPump 5.1 are `outputs_with`'s.
        assert_eq!(
            text,
            "2.5,123.456,1.1,2.1,NaN,NaN,5.1,1e-7,1e-7,1e-7,123.456,123.456,0.0,-0.0,-0.0,1,1,0,1,3"
        );
    }

    /// A destination that refuses every write.
    struct Refusing;

    impl std::io::Write for Refusing {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::Error::other("disk full"))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_failed_write_names_the_destination() {
        let error = match ProcessedWriter::new(Refusing, "out/processed.csv") {
            Ok(_) => panic!("the header write must fail"),
            Err(error) => format!("{error:#}"),
        };
        assert_eq!(error, "out/processed.csv: cannot write: disk full");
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
