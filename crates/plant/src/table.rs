//! Loss maps in long-form CSV: `gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm`.
//!
//! `gear` is matched exactly; for each gear the other three columns must form a full grid
//! (rows in any order, gears in any order). The text is read by the `csv` crate: cells are
//! trimmed, lines of blank cells skipped, numbers are what `str::parse` reads. Errors name the
//! source, the physical line and the 1-based column. Internally the axes are SI: K, rad/s, N·m.
//! Lookups are in [`lookup`].

mod lookup;

pub use lookup::{Lookup, LossPiece, LossSlice, SliceHint, SliceLocation};

use crate::{PlantError, degc_to_k, rpm_to_rad_s};
use std::collections::BTreeMap;

/// One gear's grid.
#[derive(Debug, Clone, PartialEq)]
struct GearGrid {
    gear: i32,
    temperatures_k: Vec<f64>,
    speeds_rad_s: Vec<f64>,
    torques_nm: Vec<f64>,
    /// Row-major: temperature, speed, torque.
    values_nm: Vec<f64>,
}

/// A loss map `L(gear, θ, ω, τ)` [N·m].
#[derive(Debug, Clone, PartialEq)]
pub struct LossTable {
    grids: Vec<GearGrid>,
}

const HEADER: [&str; 5] = [
    "gear",
    "oil_temperature_degC",
    "speed_rpm",
    "torque_Nm",
    "loss_Nm",
];

/// Physical line numbers of the records the `csv` crate reads from one text, asked for in
/// increasing order. A record's byte offset from the crate is exact up to the line ends before
/// the record (it points at the first of them), so its line is one more than the `\n` before
/// the first byte from there on that ends no line; the crate's own line numbers skip blank
/// lines and lag behind `\r\n`.
struct PhysicalLines<'a> {
    text: &'a [u8],
    /// Bytes counted so far and the `\n` among them.
    counted: usize,
    newlines: usize,
}

impl PhysicalLines<'_> {
    /// The 1-based line of the record at byte `offset`.
    fn of(&mut self, offset: u64) -> usize {
        let offset = usize::try_from(offset)
            .unwrap_or(usize::MAX)
            .min(self.text.len());
        let is_end = |b: &&u8| **b == b'\r' || **b == b'\n';
        let start = self.counted.max(offset);
        let ends = self.text[start..].iter().take_while(is_end).count();
        let upto = start + ends;
        if upto > self.counted {
            let fresh = &self.text[self.counted..upto];
            self.newlines += fresh.iter().filter(|&&b| b == b'\n').count();
            self.counted = upto;
        }
        self.newlines + 1
    }
}

/// The gear and the four numbers of one data row (five cells on line `line`, trimmed here).
fn row_values(
    cells: &csv::StringRecord,
    line: usize,
    error: &impl Fn(usize, usize, String) -> PlantError,
) -> Result<(i32, [f64; 4]), PlantError> {
    if cells.len() != 5 {
        let count = cells.len();
        return Err(error(
            line,
            count.min(5) + 1,
            format!("expected 5 columns, got {count}"),
        ));
    }
    let gear_cell = cells[0].trim();
    let gear: i32 = gear_cell
        .parse()
        .map_err(|_| error(line, 1, format!("`{gear_cell}` is not an integer gear")))?;
    let mut values = [0.0; 4];
    for (k, value) in values.iter_mut().enumerate() {
        let cell = cells[k + 1].trim();
        *value = match cell.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            Ok(_) => return Err(error(line, k + 2, format!("`{cell}` is not finite"))),
            Err(_) => return Err(error(line, k + 2, format!("`{cell}` is not a number"))),
        };
    }
    Ok((gear, values))
}

/// One gear's grid from its rows `(θ °C, ω rpm, τ N·m, L N·m)`: the axes are the distinct
/// values of each column, increasing; every grid point must have exactly one row.
fn gear_grid(gear: i32, points: &[[f64; 4]], source_name: &str) -> Result<GearGrid, PlantError> {
    let grid_error = |message| PlantError::TableGrid {
        source_name: source_name.to_string(),
        message,
    };
    let axis = |k: usize| {
        let mut axis: Vec<f64> = points.iter().map(|p| p[k]).collect();
        axis.sort_by(f64::total_cmp);
        axis.dedup();
        axis
    };
    let (t, s, q) = (axis(0), axis(1), axis(2));
    let size = t.len() * s.len() * q.len();
    let mut values = vec![f64::NAN; size];
    let index = |axis: &[f64], x: f64| axis.partition_point(|&v| v < x);
    for p in points {
        let at = (index(&t, p[0]) * s.len() + index(&s, p[1])) * q.len() + index(&q, p[2]);
        if !values[at].is_nan() {
            return Err(grid_error(format!(
                "gear {gear}: grid point ({} degC, {} rpm, {} N.m) appears twice",
                p[0], p[1], p[2]
            )));
        }
        values[at] = p[3];
    }
    if points.len() != size {
        return Err(grid_error(format!(
            "gear {gear}: expected a full grid of {} × {} × {} = {size} points, got {}",
            t.len(),
            s.len(),
            q.len(),
            points.len()
        )));
    }
    Ok(GearGrid {
        gear,
        temperatures_k: t.into_iter().map(degc_to_k).collect(),
        speeds_rad_s: s.into_iter().map(rpm_to_rad_s).collect(),
        torques_nm: q,
        values_nm: values,
    })
}

impl LossTable {
    /// Parses the CSV text; `source_name` (usually the file name) appears in every error.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, PlantError> {
        let error = |line: usize, column: usize, message: String| PlantError::Table {
            source_name: source_name.to_string(),
            line,
            column,
            message,
        };
        // Cells are trimmed as they are used: the crate's own trimming builds a new record
        // per row.
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(text.as_bytes());
        let mut lines = PhysicalLines {
            text: text.as_bytes(),
            counted: 0,
            newlines: 0,
        };
        let mut line_of =
            |position: Option<&csv::Position>| position.map_or(1, |p| lines.of(p.byte()));
        let mut record = csv::StringRecord::new();
        let mut header = None;
        // gear -> rows (temperature, speed, torque, value) in file order
        let mut rows: BTreeMap<i32, Vec<[f64; 4]>> = BTreeMap::new();
        loop {
            match reader.read_record(&mut record) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => return Err(error(line_of(e.position()), 1, e.to_string())),
            }
            if record.iter().all(|cell| cell.trim().is_empty()) {
                continue;
            }
            let line = line_of(record.position());
            if header.is_none() {
                if record.iter().map(str::trim).ne(HEADER) {
                    let found = record.iter().map(str::trim).collect::<Vec<_>>().join(",");
                    let expected = HEADER.join(",");
                    return Err(error(
                        line,
                        1,
                        format!("expected header `{expected}`, got `{found}`"),
                    ));
                }
                header = Some(line);
                continue;
            }
            let (gear, values) = row_values(&record, line, &error)?;
            rows.entry(gear).or_default().push(values);
        }
        let Some(header_line) = header else {
            return Err(error(1, 1, "empty table, expected a header row".into()));
        };
        if rows.is_empty() {
            return Err(error(
                header_line + 1,
                1,
                "the table has no data rows".into(),
            ));
        }
        let grids = rows
            .iter()
            .map(|(&gear, points)| gear_grid(gear, points, source_name))
            .collect::<Result<_, _>>()?;
        Ok(Self { grids })
    }

    /// The gears the table holds.
    pub fn gears(&self) -> impl Iterator<Item = i32> + '_ {
        self.grids.iter().map(|g| g.gear)
    }
}

/// A small table for the tests: one gear on a 2 × 2 × 2 grid.
#[cfg(test)]
const SMALL: &str = "gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm
3,20,0,0,1
3,20,0,100,3
3,20,1000,0,2
3,20,1000,100,6
3,80,0,0,0
3,80,0,100,1
3,80,1000,0,1
3,80,1000,100,2
";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_tables_name_line_and_column() {
        let text = SMALL.replace("3,80,0,100,1", "3,80,0,abc,1");
        match LossTable::parse(&text, "t.csv") {
            Err(PlantError::Table { line, column, .. }) => assert_eq!((line, column), (7, 4)),
            other => panic!("{other:?}"),
        }
        let missing: String = SMALL.lines().take(8).collect::<Vec<_>>().join("\n");
        assert!(matches!(
            LossTable::parse(&missing, "t.csv"),
            Err(PlantError::TableGrid { .. })
        ));
        assert!(matches!(
            LossTable::parse("a,b\n", "t.csv"),
            Err(PlantError::Table { line: 1, .. })
        ));
        // A row with a missing and one with an extra cell: the column after the last expected
        // cell (or the sixth) is named, with the count found.
        for (row, column, found) in [("3,80,0,100", 5, "got 4"), ("3,80,0,100,1,9", 6, "got 6")] {
            let text = SMALL.replace("3,80,0,100,1", row);
            match LossTable::parse(&text, "t.csv") {
                Err(PlantError::Table {
                    line,
                    column: c,
                    message,
                    ..
                }) => {
                    assert_eq!((line, c), (7, column), "{row}");
                    assert!(message.contains(found), "{message}");
                }
                other => panic!("{row}: {other:?}"),
            }
        }
    }

    /// Every axis and value of a table as bit patterns.
    fn bits(table: &LossTable) -> Vec<(i32, [Vec<u64>; 4])> {
        let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        table
            .grids
            .iter()
            .map(|g| {
                (
                    g.gear,
                    [
                        b(&g.temperatures_k),
                        b(&g.speeds_rad_s),
                        b(&g.torques_nm),
                        b(&g.values_nm),
                    ],
                )
            })
            .collect()
    }

    #[test]
    fn other_text_forms_read_as_the_generated_ones() {
        use crate::vehicle_data::{gearbox_loss_csv, oil_pump_loss_csv};
        for text in [gearbox_loss_csv(), oil_pump_loss_csv()] {
            let expected = bits(&LossTable::parse(&text, "t.csv").unwrap());
            // CRLF line ends, blank lines, padded and quoted cells, no line end at the end.
            let mut mixed = String::new();
            for (n, line) in text.lines().enumerate() {
                match n % 7 {
                    3 => mixed.push_str(&format!("{line}\r\n")),
                    4 => mixed.push_str(&format!("{}\n\n", line.replace(',', ", "))),
                    5 if n > 0 => mixed.push_str(&format!("\"{}\n", line.replacen(',', "\",", 1))),
                    _ => mixed.push_str(&format!("{line}\n")),
                }
            }
            let mixed = mixed.trim_end();
            assert_eq!(bits(&LossTable::parse(mixed, "t.csv").unwrap()), expected);
        }
    }

    #[test]
    fn numbers_are_what_str_parse_reads() {
        // Each row's loss cell, as `str::parse` reads it.
        for (row, loss) in [
            ("3,20,0,+100,1", "1"),
            ("3,20,0,1e2,1", "1"),
            ("3,20,0,100.,1", "1"),
            ("3,20,0,100,.5e1", ".5e1"),
            (
                "3,20,0,100,12345678901234567890e-19",
                "12345678901234567890e-19",
            ),
            ("3,20,0,100,12345678901234567.5", "12345678901234567.5"),
            ("+3,20,0,100,1", "1"),
            ("3 ,20,0,100,1", "1"),
            ("3,20,0,100, 1.000001 ", "1.000001"),
        ] {
            let text = SMALL.replace("3,20,0,100,3", row);
            let table = LossTable::parse(&text, "t.csv").unwrap();
            let expected: f64 = loss.parse().unwrap();
            assert_eq!(
                table.grids[0].values_nm[1].to_bits(),
                expected.to_bits(),
                "{row}"
            );
        }
    }

    #[test]
    fn interleaved_gears_read_as_grouped_ones() {
        // Gear 4 = gear 3 + 10 N.m; the rows of both alternate, in runs of one and two.
        let header = SMALL.lines().next().unwrap();
        let three: Vec<&str> = SMALL.lines().skip(1).collect();
        let four: Vec<String> = three
            .iter()
            .map(|row| {
                let (head, loss) = row.rsplit_once(',').unwrap();
                let loss: f64 = loss.parse().unwrap();
                format!("{},{}", head.replacen('3', "4", 1), loss + 10.0)
            })
            .collect();
        let grouped = format!("{header}\n{}\n{}\n", three.join("\n"), four.join("\n"));
        let mut interleaved = format!("{header}\n");
        for (k, (a, b)) in three.iter().zip(&four).enumerate() {
            if k % 3 == 0 {
                interleaved.push_str(&format!("{b}\n{a}\n"));
            } else {
                interleaved.push_str(&format!("{a}\n{b}\n"));
            }
        }
        let expected = bits(&LossTable::parse(&grouped, "t.csv").unwrap());
        assert_eq!(expected.len(), 2);
        assert_eq!(
            bits(&LossTable::parse(&interleaved, "t.csv").unwrap()),
            expected
        );
        // A point repeated in a later run of its gear is found.
        let repeated = format!("{interleaved}{}\n", three[2]);
        assert!(matches!(
            LossTable::parse(&repeated, "t.csv"),
            Err(PlantError::TableGrid { message, .. }) if message.contains("appears twice")
        ));
    }

    #[test]
    fn errors_name_line_and_column_in_any_line_form() {
        let at = |text: &str| match LossTable::parse(text, "t.csv") {
            Err(PlantError::Table {
                source_name,
                line,
                column,
                message,
            }) => {
                assert_eq!(source_name, "t.csv");
                (line, column, message)
            }
            other => panic!("{other:?}"),
        };
        let crlf = SMALL.replace('\n', "\r\n");
        // A row that starts plain and fails in its fourth cell; CRLF; blank lines before.
        let (line, column, message) = at(&crlf.replace("3,80,0,100,1", "3,80,0,1e,1"));
        assert_eq!((line, column), (7, 4));
        assert_eq!(message, "`1e` is not a number");
        let spaced = SMALL.replace("3,20,0,0,1\n", "3,20,0,0,1\n\n  \n");
        let (line, column, _) = at(&spaced.replace("3,80,0,100,1", "3,80,0,100,x"));
        assert_eq!((line, column), (9, 5));
        // The last line, without a line end.
        let (line, column, message) = at(&format!("{}3,90,0,0,inf", SMALL));
        assert_eq!(
            (line, column, message.as_str()),
            (10, 5, "`inf` is not finite")
        );
        let (line, column, message) = at(&format!("{}99999999999,90,0,0,1", SMALL));
        assert_eq!((line, column), (10, 1));
        assert_eq!(message, "`99999999999` is not an integer gear");
        let (line, column, _) = at(&format!("{}3,90,0,0,1,\r\n", SMALL));
        assert_eq!((line, column), (10, 6));
    }
}
