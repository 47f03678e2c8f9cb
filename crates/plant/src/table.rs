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

/// The cell of `x` on a strictly increasing `axis`: `(i, w, clamped)` with
/// `x = axis[i] + w·(axis[i + 1] − axis[i])`, `w ∈ [0, 1]`. `hint` is a cell to try first (the
/// previous lookup's); the result does not depend on it, only the search time does.
fn axis_position(axis: &[f64], x: f64, hint: usize) -> (usize, f64, bool) {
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
    // The cell axis[i] <= x < axis[i + 1]: the hint if it holds x, else a binary search.
    let i = if hint < last && axis[hint] <= x && x < axis[hint + 1] {
        hint
    } else {
        axis.partition_point(|&a| a <= x).saturating_sub(1)
    };
    let w = (x - axis[i]) / (axis[i + 1] - axis[i]);
    (i, w, false)
}

/// One gear's table at a fixed oil temperature and speed: a function of the torque alone.
///
/// [`LossSlice::at`] returns bit for bit what [`LossTable::lookup`] returns for the same
/// arguments (the same products and the same order of summation); it only skips locating the
/// gear, temperature and speed on every call, and starts the torque search at the cell of the
/// previous call.
#[derive(Debug, Clone)]
pub struct LossSlice<'a> {
    torques_nm: &'a [f64],
    values_nm: &'a [f64],
    /// Offsets of the four (temperature, speed) corner rows, in the order of the trilinear sum.
    rows: [usize; 4],
    /// `f_temperature · f_speed` of each corner row.
    weights: [f64; 4],
    /// The temperature or the speed was outside its axis.
    clamped: bool,
    /// Torque cell of the previous lookup.
    hint: usize,
}

impl LossSlice<'_> {
    /// The loss at `torque_nm`.
    pub fn at(&mut self, torque_nm: f64) -> Lookup {
        let (k, wk, ck) = axis_position(self.torques_nm, torque_nm, self.hint);
        self.hint = k;
        let top = self.torques_nm.len() - 1;
        let columns = [(k, 1.0 - wk), ((k + 1).min(top), wk)];
        // Corners of weight 0 add ±0 (the values are finite), which leaves the sum as it is:
        // it starts at +0 and a sum of finite numbers is never −0 unless every term is, so no
        // term needs to be left out.
        let mut sum = 0.0;
        for (row, fab) in self.rows.into_iter().zip(self.weights) {
            let line = &self.values_nm[row..row + self.torques_nm.len()];
            for (c, fc) in columns {
                sum += fab * fc * line[c];
            }
        }
        Lookup {
            value_nm: sum,
            clamped: self.clamped || ck,
        }
    }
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
        Some(self.slice(gear, temperature_k, speed_rad_s)?.at(torque_nm))
    }

    /// The table of `gear` at a fixed temperature and speed, for repeated lookups over the
    /// torque; `None` if the gear is not in the table.
    pub fn slice(&self, gear: i32, temperature_k: f64, speed_rad_s: f64) -> Option<LossSlice<'_>> {
        let grid = self.grids.iter().find(|g| g.gear == gear)?;
        let (i, wi, ci) = axis_position(&grid.temperatures_k, temperature_k, 0);
        let (j, wj, cj) = axis_position(&grid.speeds_rad_s, speed_rad_s, 0);
        let (nt, ns, nq) = (
            grid.temperatures_k.len(),
            grid.speeds_rad_s.len(),
            grid.torques_nm.len(),
        );
        let row = |a: usize, b: usize| (a.min(nt - 1) * ns + b.min(ns - 1)) * nq;
        let (fa, fb) = ([1.0 - wi, wi], [1.0 - wj, wj]);
        Some(LossSlice {
            torques_nm: &grid.torques_nm,
            values_nm: &grid.values_nm,
            rows: [row(i, j), row(i, j + 1), row(i + 1, j), row(i + 1, j + 1)],
            weights: [fa[0] * fb[0], fa[0] * fb[1], fa[1] * fb[0], fa[1] * fb[1]],
            clamped: ci || cj,
            hint: 0,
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

    /// The trilinear sum written out over the eight corners in the order (temperature, speed,
    /// torque), each weight the product of its three axis weights, corners of weight 0 left out.
    fn corner_sum(table: &LossTable, gear: i32, t: f64, w: f64, q: f64) -> f64 {
        let grid = table.grids.iter().find(|g| g.gear == gear).unwrap();
        let cell = |axis: &[f64], x: f64| -> (usize, f64) {
            let last = axis.len() - 1;
            if x <= axis[0] {
                return (0, 0.0);
            }
            if x >= axis[last] {
                return (last - 1, 1.0);
            }
            let i = (0..last)
                .find(|&i| axis[i] <= x && x < axis[i + 1])
                .unwrap();
            (i, (x - axis[i]) / (axis[i + 1] - axis[i]))
        };
        let (i, wi) = cell(&grid.temperatures_k, t);
        let (j, wj) = cell(&grid.speeds_rad_s, w);
        let (k, wk) = cell(&grid.torques_nm, q);
        let (ns, nq) = (grid.speeds_rad_s.len(), grid.torques_nm.len());
        let mut sum = 0.0;
        for (a, fa) in [(i, 1.0 - wi), (i + 1, wi)] {
            for (b, fb) in [(j, 1.0 - wj), (j + 1, wj)] {
                for (c, fc) in [(k, 1.0 - wk), (k + 1, wk)] {
                    let f = fa * fb * fc;
                    if f != 0.0 {
                        sum += f * grid.values_nm[(a * ns + b) * nq + c];
                    }
                }
            }
        }
        sum
    }

    #[test]
    fn slice_lookups_equal_the_corner_sum_bit_for_bit_in_any_order() {
        use crate::vehicle_data::gearbox_loss_csv;
        let table = LossTable::parse(&gearbox_loss_csv(), "gearbox_loss.csv").unwrap();
        // A fixed pseudo-random walk (xorshift) over and beyond the axes, so that the torque
        // search starts from every kind of previous cell: the same, a neighbour, far away.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = |lo: f64, hi: f64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            lo + (hi - lo) * (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let gear = uniform(1.0, 9.0) as i32;
            let t = degc_to_k(uniform(0.0, 140.0));
            let w = rpm_to_rad_s(uniform(-100.0, 7500.0));
            let mut slice = table.slice(gear, t, w).unwrap();
            let mut q = uniform(-600.0, 600.0);
            for _ in 0..20 {
                q = if uniform(0.0, 1.0) < 0.5 {
                    q + uniform(-5.0, 5.0)
                } else {
                    uniform(-700.0, 700.0)
                };
                let expected = corner_sum(&table, gear, t, w, q);
                let got = slice.at(q).value_nm;
                assert_eq!(got.to_bits(), expected.to_bits(), "{gear} {t} {w} {q}");
                let fresh = table.lookup(gear, t, w, q).unwrap().value_nm;
                assert_eq!(fresh.to_bits(), expected.to_bits());
            }
        }
        assert!(table.slice(9, 300.0, 0.0).is_none());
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
