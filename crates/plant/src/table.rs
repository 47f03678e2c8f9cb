//! Loss maps in the long-form CSV of spec §4: `gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm`.
//!
//! `gear` is matched exactly; for each gear the other three columns must form a full grid with
//! strictly increasing axes. Lookup is trilinear in (oil temperature, speed, torque); outside
//! an axis the value at its end is used (clamp) and the lookup says so.
//! Internally the axes are SI: K, rad/s, N·m.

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

/// Result of a table lookup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lookup {
    pub value_nm: f64,
    /// An argument was outside its axis and was clamped.
    pub clamped: bool,
}

const HEADER: [&str; 5] = [
    "gear",
    "oil_temperature_degC",
    "speed_rpm",
    "torque_Nm",
    "loss_Nm",
];

fn axis_position(axis: &[f64], x: f64) -> (usize, f64, bool) {
    let last = axis.len() - 1;
    if last == 0 {
        return (0, 0.0, x != axis[0]);
    }
    if x <= axis[0] {
        return (0, 0.0, x < axis[0]);
    }
    if x >= axis[last] {
        return (last - 1, 1.0, x > axis[last]);
    }
    // Binary search for the cell: axis[i] <= x < axis[i + 1].
    let i = axis.partition_point(|&a| a <= x) - 1;
    let w = (x - axis[i]) / (axis[i + 1] - axis[i]);
    (i, w, false)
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
        let mut lines = text.lines().enumerate();
        let header = lines
            .next()
            .ok_or_else(|| error(1, 1, "empty table, expected a header row".into()))?;
        let fields: Vec<&str> = header.1.split(',').map(str::trim).collect();
        if fields != HEADER {
            return Err(error(
                1,
                1,
                format!("expected header `{}`, got `{}`", HEADER.join(","), header.1),
            ));
        }
        // gear -> (temperature, speed, torque) keyed by bit patterns -> value
        let mut rows: BTreeMap<i32, Vec<[f64; 4]>> = BTreeMap::new();
        for (index, line) in lines {
            let number = index + 1;
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != 5 {
                return Err(error(
                    number,
                    cells.len().min(5) + 1,
                    format!("expected 5 columns, got {}", cells.len()),
                ));
            }
            let gear: i32 = cells[0]
                .parse()
                .map_err(|_| error(number, 1, format!("`{}` is not an integer gear", cells[0])))?;
            let mut values = [0.0; 4];
            for (k, cell) in cells[1..].iter().enumerate() {
                let value: f64 = cell
                    .parse()
                    .map_err(|_| error(number, k + 2, format!("`{cell}` is not a number")))?;
                if !value.is_finite() {
                    return Err(error(number, k + 2, format!("`{cell}` is not finite")));
                }
                values[k] = value;
            }
            rows.entry(gear).or_default().push(values);
        }
        if rows.is_empty() {
            return Err(error(2, 1, "the table has no data rows".into()));
        }
        let mut grids = Vec::with_capacity(rows.len());
        for (gear, points) in rows {
            let axis = |k: usize| {
                let mut a: Vec<f64> = points.iter().map(|p| p[k]).collect();
                a.sort_by(f64::total_cmp);
                a.dedup();
                a
            };
            let (t, s, q) = (axis(0), axis(1), axis(2));
            let size = t.len() * s.len() * q.len();
            let mut values = vec![f64::NAN; size];
            for p in &points {
                let find = |a: &[f64], x: f64| a.partition_point(|&v| v < x);
                let (i, j, k) = (find(&t, p[0]), find(&s, p[1]), find(&q, p[2]));
                let at = (i * s.len() + j) * q.len() + k;
                if !values[at].is_nan() {
                    return Err(PlantError::TableGrid {
                        source_name: source_name.to_string(),
                        message: format!(
                            "gear {gear}: grid point ({} degC, {} rpm, {} N.m) appears twice",
                            p[0], p[1], p[2]
                        ),
                    });
                }
                values[at] = p[3];
            }
            if points.len() != size {
                return Err(PlantError::TableGrid {
                    source_name: source_name.to_string(),
                    message: format!(
                        "gear {gear}: expected a full grid of {} × {} × {} = {size} points, got {}",
                        t.len(),
                        s.len(),
                        q.len(),
                        points.len()
                    ),
                });
            }
            grids.push(GearGrid {
                gear,
                temperatures_k: t.into_iter().map(degc_to_k).collect(),
                speeds_rad_s: s.into_iter().map(rpm_to_rad_s).collect(),
                torques_nm: q,
                values_nm: values,
            });
        }
        Ok(Self { grids })
    }

    /// The gears the table holds.
    pub fn gears(&self) -> impl Iterator<Item = i32> + '_ {
        self.grids.iter().map(|g| g.gear)
    }

    /// Looks up the loss; `None` if the gear is not in the table.
    pub fn lookup(
        &self,
        gear: i32,
        temperature_k: f64,
        speed_rad_s: f64,
        torque_nm: f64,
    ) -> Option<Lookup> {
        let grid = self.grids.iter().find(|g| g.gear == gear)?;
        let (i, wi, ci) = axis_position(&grid.temperatures_k, temperature_k);
        let (j, wj, cj) = axis_position(&grid.speeds_rad_s, speed_rad_s);
        let (k, wk, ck) = axis_position(&grid.torques_nm, torque_nm);
        let (ns, nq) = (grid.speeds_rad_s.len(), grid.torques_nm.len());
        let value = |a: usize, b: usize, c: usize| {
            let a = a.min(grid.temperatures_k.len() - 1);
            let b = b.min(ns - 1);
            let c = c.min(nq - 1);
            grid.values_nm[(a * ns + b) * nq + c]
        };
        let mut sum = 0.0;
        for (da, fa) in [(0, 1.0 - wi), (1, wi)] {
            for (db, fb) in [(0, 1.0 - wj), (1, wj)] {
                for (dc, fc) in [(0, 1.0 - wk), (1, wk)] {
                    let f = fa * fb * fc;
                    if f != 0.0 {
                        sum += f * value(i + da, j + db, k + dc);
                    }
                }
            }
        }
        Some(Lookup {
            value_nm: sum,
            clamped: ci || cj || ck,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    #[test]
    fn trilinear_matches_hand_calculation() {
        let table = LossTable::parse(SMALL, "small.csv").unwrap();
        // Midpoint of every axis: mean of the eight corners = 16/8 = 2.
        let mid = table
            .lookup(3, degc_to_k(50.0), rpm_to_rad_s(500.0), 50.0)
            .unwrap();
        assert!((mid.value_nm - 2.0).abs() < 1e-12, "{mid:?}");
        assert!(!mid.clamped);
        // 20 °C, 250 rpm, 100 N·m: 3 + 0.25·(6 − 3) = 3.75.
        let edge = table
            .lookup(3, degc_to_k(20.0), rpm_to_rad_s(250.0), 100.0)
            .unwrap();
        assert!((edge.value_nm - 3.75).abs() < 1e-12);
        // Clamped above the torque axis.
        let clamped = table
            .lookup(3, degc_to_k(20.0), rpm_to_rad_s(250.0), 900.0)
            .unwrap();
        assert!((clamped.value_nm - 3.75).abs() < 1e-12 && clamped.clamped);
        assert_eq!(table.lookup(4, 300.0, 0.0, 0.0), None);
    }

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
    }

    #[test]
    fn generated_tables_reproduce_the_formulas_on_the_grid() {
        use crate::vehicle_data::{gearbox_loss_csv, gearbox_loss_nm};
        let table = LossTable::parse(&gearbox_loss_csv(), "gearbox_loss.csv").unwrap();
        // Between grid points in speed and torque the formula is linear, so the interpolation
        // is exact (to the 1e-6 rounding of the file) at a grid temperature.
        let (t, w, q) = (degc_to_k(80.0), rpm_to_rad_s(2345.0), 123.0);
        let looked = table.lookup(3, t, w, q).unwrap().value_nm;
        let formula = gearbox_loss_nm(3, t, w, q).unwrap();
        assert!((looked - formula).abs() < 2e-6, "{looked} vs {formula}");
    }
}
