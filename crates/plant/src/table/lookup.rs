//! Lookups in a [`LossTable`]: trilinear in (oil temperature, speed, torque) with clamping at
//! the axis ends, and slices at a fixed temperature and speed for repeated lookups over the
//! torque (the driveline's implicit loss solve).

use super::{GearGrid, LossTable};

/// Result of a table lookup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lookup {
    pub value_nm: f64,
    /// An argument was outside its axis and was clamped.
    pub clamped: bool,
}

/// The cell of `x` on a strictly increasing `axis`: `(i, w, clamped)` with
/// `x = axis[i] + w·(axis[i + 1] − axis[i])`, `w ∈ [0, 1]`. `hint` is a cell to try first (the
/// previous lookup's); the result does not depend on it, only the search time does.
#[inline]
fn axis_position(axis: &[f64], x: f64, hint: usize) -> (usize, f64, bool) {
    // The hinted cell axis[hint] <= x < axis[hint + 1] first: what the general case below
    // finds for such an x (at x = axis[0] too: w = +0).
    if hint + 1 < axis.len() && axis[hint] <= x && x < axis[hint + 1] {
        let w = (x - axis[hint]) / (axis[hint + 1] - axis[hint]);
        return (hint, w, false);
    }
    axis_position_searched(axis, x)
}

/// [`axis_position`] without a usable hint.
#[inline(never)]
fn axis_position_searched(axis: &[f64], x: f64) -> (usize, f64, bool) {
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
    // The cell axis[i] <= x < axis[i + 1].
    let i = axis.partition_point(|&a| a <= x).saturating_sub(1);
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
    /// Where this slice was found and the torque cell of the previous lookup.
    hint: SliceHint,
    location: SliceLocation,
}

/// Where a slice was last found (gear grid, temperature, speed and torque cells): a place for
/// the next search to start. Only the search time depends on it, never a result.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SliceHint {
    grid: usize,
    temperature: usize,
    speed: usize,
    torque: usize,
}

/// One linear piece of a slice's loss over the torque:
/// `L(τ) = value_nm + slope·(τ − anchor_nm)` for `lower_nm ≤ τ ≤ upper_nm`.
///
/// Inside the torque axis a piece is one cell `[τ_k, τ_{k+1}]` (the trilinear interpolation is
/// linear in the torque there); below and above the axis the clamped loss is constant
/// (`slope = 0`, an infinite bound). A one-point torque axis is one constant piece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LossPiece {
    pub lower_nm: f64,
    pub upper_nm: f64,
    pub anchor_nm: f64,
    pub value_nm: f64,
    /// `dL/dτ` \[1\].
    pub slope: f64,
}

impl LossPiece {
    /// The piece of a table that has no data: zero everywhere.
    pub const ZERO: Self = Self {
        lower_nm: f64::NEG_INFINITY,
        upper_nm: f64::INFINITY,
        anchor_nm: 0.0,
        value_nm: 0.0,
        slope: 0.0,
    };

    /// The loss of this piece's line at `torque_nm` (its extension outside the piece).
    pub fn value_at(&self, torque_nm: f64) -> f64 {
        self.value_nm + self.slope * (torque_nm - self.anchor_nm)
    }

    /// `torque_nm` lies in the piece, its bounds widened by `tolerance_nm`.
    pub fn holds(&self, torque_nm: f64, tolerance_nm: f64) -> bool {
        torque_nm >= self.lower_nm - tolerance_nm && torque_nm <= self.upper_nm + tolerance_nm
    }
}

impl LossSlice<'_> {
    /// The loss at `torque_nm`.
    pub fn at(&mut self, torque_nm: f64) -> Lookup {
        let (k, wk, ck) = axis_position(self.torques_nm, torque_nm, self.hint.torque);
        self.hint.torque = k;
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

    /// The loss at torque grid point `k`: `Σ f_temperature·f_speed·L[row, k]` over the four
    /// corner rows.
    fn column(&self, k: usize) -> f64 {
        let mut sum = 0.0;
        for (row, w) in self.rows.into_iter().zip(self.weights) {
            sum += w * self.values_nm[row + k];
        }
        sum
    }

    /// [`LossSlice::column`] at `k` and `k + 1` (`k + 1` a grid point), summed alike.
    #[inline(always)]
    fn columns(&self, k: usize) -> (f64, f64) {
        let (mut low, mut high) = (0.0, 0.0);
        for (row, w) in self.rows.into_iter().zip(self.weights) {
            if let [a, b, ..] = self.values_nm[row + k..] {
                low += w * a;
                high += w * b;
            }
        }
        (low, high)
    }

    /// The linear piece of the loss that holds `torque_nm` (see [`LossPiece`]); its line
    /// agrees with [`LossSlice::at`] inside the piece to rounding. A NaN torque gives the
    /// first cell.
    #[inline]
    pub fn piece(&mut self, torque_nm: f64) -> LossPiece {
        let q = self.torques_nm;
        // The cell of the previous call first: q[k] <= torque < q[k + 1] is the cell the
        // search below finds for such a torque.
        let hint = self.hint.torque;
        if let (Some(&lower), Some(&upper)) = (q.get(hint), q.get(hint + 1))
            && lower <= torque_nm
            && torque_nm < upper
        {
            return self.cell_piece(hint, lower, upper);
        }
        self.piece_searched(torque_nm)
    }

    /// The piece of cell `k` (`q[k] = lower_nm`, `q[k + 1] = upper_nm`).
    #[inline(always)]
    fn cell_piece(&self, k: usize, lower_nm: f64, upper_nm: f64) -> LossPiece {
        let (low, high) = self.columns(k);
        LossPiece {
            lower_nm,
            upper_nm,
            anchor_nm: lower_nm,
            value_nm: low,
            slope: (high - low) / (upper_nm - lower_nm),
        }
    }

    /// [`LossSlice::piece`] away from the previous call's cell.
    #[inline(never)]
    fn piece_searched(&mut self, torque_nm: f64) -> LossPiece {
        let q = self.torques_nm;
        let last = q.len() - 1;
        let constant = |lower_nm, upper_nm, k: usize| LossPiece {
            lower_nm,
            upper_nm,
            anchor_nm: q[k],
            value_nm: self.column(k),
            slope: 0.0,
        };
        if last == 0 {
            return constant(f64::NEG_INFINITY, f64::INFINITY, 0);
        }
        if torque_nm < q[0] {
            return constant(f64::NEG_INFINITY, q[0], 0);
        }
        if torque_nm > q[last] {
            return constant(q[last], f64::INFINITY, last);
        }
        // q[0] <= torque <= q[last] (or NaN): the cell q[k] <= torque < q[k + 1], the last
        // one at q[last].
        let k = q
            .partition_point(|&a| a <= torque_nm)
            .saturating_sub(1)
            .min(last - 1);
        self.hint.torque = k;
        self.cell_piece(k, q[k], q[k + 1])
    }

    /// Whether a lookup at `torque_nm` is clamped (as [`Lookup::clamped`] of [`LossSlice::at`]).
    #[inline(always)]
    pub fn clamped_at(&self, torque_nm: f64) -> bool {
        let q = self.torques_nm;
        self.clamped || torque_nm < q[0] || torque_nm > q[q.len() - 1]
    }

    /// Where this slice lies in its table, for the next [`LossTable::slice_near`].
    #[inline(always)]
    pub fn hint(&self) -> SliceHint {
        self.hint
    }

    /// The temperature and speed position of this slice, for [`LossTable::slice_located`].
    #[inline(always)]
    pub fn location(&self) -> SliceLocation {
        self.location
    }
}

/// A slice's position on the temperature and speed axes (cells and weights), to take the
/// slice of another table on the same axes without locating them again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliceLocation {
    temperature: (usize, f64),
    speed: (usize, f64),
    clamped: bool,
}

impl LossTable {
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
        self.slice_near(gear, temperature_k, speed_rad_s, SliceHint::default())
    }

    /// The index of `gear`'s grid, trying `hint`'s first; `None` if the gear is not in the
    /// table.
    #[inline(always)]
    fn grid_index(&self, gear: i32, hint: SliceHint) -> Option<usize> {
        match self.grids.get(hint.grid) {
            Some(g) if g.gear == gear => Some(hint.grid),
            _ => self.grids.iter().position(|g| g.gear == gear),
        }
    }

    /// [`LossTable::slice`], its searches starting at `hint` (usually the [`LossSlice::hint`]
    /// of a slice at a nearby temperature and speed); the result does not depend on `hint`.
    #[inline(always)]
    pub fn slice_near(
        &self,
        gear: i32,
        temperature_k: f64,
        speed_rad_s: f64,
        hint: SliceHint,
    ) -> Option<LossSlice<'_>> {
        let index = self.grid_index(gear, hint)?;
        let grid = &self.grids[index];
        let (i, wi, ci) = axis_position(&grid.temperatures_k, temperature_k, hint.temperature);
        let (j, wj, cj) = axis_position(&grid.speeds_rad_s, speed_rad_s, hint.speed);
        let location = SliceLocation {
            temperature: (i, wi),
            speed: (j, wj),
            clamped: ci || cj,
        };
        Some(Self::slice_in(grid, index, location, hint.torque))
    }

    /// The slice of `gear` at `location`, a position found by a slice of a table with the same
    /// temperature and speed axes as this one (see [`LossTable::same_axes`]); the result is
    /// then bit for bit that of [`LossTable::slice`] at the same temperature and speed.
    /// `None` if the gear is not in the table.
    #[inline(always)]
    pub fn slice_located(
        &self,
        gear: i32,
        location: SliceLocation,
        hint: SliceHint,
    ) -> Option<LossSlice<'_>> {
        let index = self.grid_index(gear, hint)?;
        Some(Self::slice_in(
            &self.grids[index],
            index,
            location,
            hint.torque,
        ))
    }

    /// Whether `gear` has the same temperature and speed axes in both tables (then a
    /// [`LossSlice::location`] of one is valid in the other).
    pub fn same_axes(&self, other: &LossTable, gear: i32) -> bool {
        fn find(t: &LossTable, gear: i32) -> Option<&GearGrid> {
            t.grids.iter().find(|g| g.gear == gear)
        }
        match (find(self, gear), find(other, gear)) {
            (Some(a), Some(b)) => {
                a.temperatures_k == b.temperatures_k && a.speeds_rad_s == b.speeds_rad_s
            }
            _ => false,
        }
    }

    #[inline(always)]
    fn slice_in(
        grid: &GearGrid,
        index: usize,
        location: SliceLocation,
        torque_hint: usize,
    ) -> LossSlice<'_> {
        let ((i, wi), (j, wj)) = (location.temperature, location.speed);
        let (nt, ns, nq) = (
            grid.temperatures_k.len(),
            grid.speeds_rad_s.len(),
            grid.torques_nm.len(),
        );
        // The clamps keep every row inside the grid even for a location from other axes.
        let row = |a: usize, b: usize| (a.min(nt - 1) * ns + b.min(ns - 1)) * nq;
        let (fa, fb) = ([1.0 - wi, wi], [1.0 - wj, wj]);
        LossSlice {
            torques_nm: &grid.torques_nm,
            values_nm: &grid.values_nm,
            rows: [row(i, j), row(i, j + 1), row(i + 1, j), row(i + 1, j + 1)],
            weights: [fa[0] * fb[0], fa[0] * fb[1], fa[1] * fb[0], fa[1] * fb[1]],
            clamped: location.clamped,
            hint: SliceHint {
                grid: index,
                temperature: i,
                speed: j,
                torque: torque_hint,
            },
            location,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::SMALL;
    use super::*;
    use crate::{degc_to_k, rpm_to_rad_s};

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
        let mut uniform = crate::uniform_source(0x9e37_79b9_7f4a_7c15_u64);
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
    fn pieces_do_not_depend_on_the_previous_cell() {
        use crate::vehicle_data::gearbox_loss_csv;
        let table = LossTable::parse(&gearbox_loss_csv(), "gearbox_loss.csv").unwrap();
        let mut uniform = crate::uniform_source(0x853c_49e6_748f_ea9b_u64);
        let grid_points = [-200.0, -150.0, -100.0, -50.0, 0.0, 250.0, 500.0];
        for case in 0..300 {
            let (t, w) = (
                degc_to_k(uniform(0.0, 140.0)),
                rpm_to_rad_s(uniform(0.0, 7000.0)),
            );
            let mut walked = table.slice(3, t, w).unwrap();
            for step in 0..20 {
                let q = if step % 5 == 0 {
                    grid_points[(uniform(0.0, 7.0) as usize).min(6)]
                } else {
                    uniform(-700.0, 700.0)
                };
                let fresh = table.slice(3, t, w).unwrap().piece(q);
                let piece = walked.piece(q);
                let b = |p: LossPiece| {
                    [p.lower_nm, p.upper_nm, p.anchor_nm, p.value_nm, p.slope].map(f64::to_bits)
                };
                assert_eq!(b(piece), b(fresh), "case {case}, torque {q}");
            }
        }
    }

    #[test]
    fn a_location_carries_over_to_a_table_on_the_same_axes() {
        use crate::vehicle_data::{gearbox_loss_csv, oil_pump_loss_csv};
        let gearbox = LossTable::parse(&gearbox_loss_csv(), "gearbox_loss.csv").unwrap();
        let pump = LossTable::parse(&oil_pump_loss_csv(), "oil_pump_loss.csv").unwrap();
        let small = LossTable::parse(SMALL, "small.csv").unwrap();
        assert!(gearbox.same_axes(&pump, 3) && pump.same_axes(&gearbox, 8));
        assert!(!gearbox.same_axes(&small, 3), "other axes");
        assert!(!gearbox.same_axes(&small, 4), "a gear missing in one");
        for (t, w) in [
            (20.0, 0.0),
            (85.0, 2345.0),
            (-10.0, 8000.0),
            (120.0, 7000.0),
        ] {
            let (t, w) = (degc_to_k(t), rpm_to_rad_s(w));
            let located = gearbox.slice(3, t, w).unwrap().location();
            let mut carried = pump
                .slice_located(3, located, SliceHint::default())
                .unwrap();
            let mut own = pump.slice(3, t, w).unwrap();
            for q in [-250.0, -100.0, 0.0, 37.5, 333.0, 600.0] {
                assert_eq!(carried.at(q), own.at(q), "{t} {w} {q}");
            }
            assert!(
                pump.slice_located(9, located, SliceHint::default())
                    .is_none()
            );
        }
    }

    #[test]
    fn pieces_are_the_lines_of_the_lookup() {
        use crate::vehicle_data::gearbox_loss_csv;
        let table = LossTable::parse(&gearbox_loss_csv(), "gearbox_loss.csv").unwrap();
        let mut slice = table
            .slice(3, degc_to_k(85.0), rpm_to_rad_s(2345.0))
            .unwrap();
        let torques = [-200.0, -150.0, -100.0, -50.0, 0.0, 50.0, 100.0, 150.0];
        for q in [
            -700.0, -200.0, -123.0, 0.0, 49.9, 50.0, 250.0, 499.0, 500.0, 800.0,
        ] {
            let piece = slice.piece(q);
            assert!(piece.holds(q, 0.0), "{q}: {piece:?}");
            // Inside its bounds the piece's line is the lookup, to rounding.
            let (lo, hi) = (piece.lower_nm.max(-900.0), piece.upper_nm.min(900.0));
            for x in [lo, 0.3 * lo + 0.7 * hi, 0.5 * (lo + hi), hi] {
                let looked = slice.at(x).value_nm;
                assert!((piece.value_at(x) - looked).abs() < 1e-12, "{q} {x}");
            }
            if !(-200.0..=500.0).contains(&q) {
                assert_eq!(piece.slope, 0.0, "clamped beyond the axis");
                assert!(slice.clamped_at(q));
            } else {
                assert!(piece.upper_nm - piece.lower_nm == 50.0, "one 50 N.m cell");
                assert!(!slice.clamped_at(q));
            }
        }
        // Pieces meet at the grid points (the loss is continuous).
        for q in torques {
            let below = slice.piece(q - 1e-9);
            let above = slice.piece(q + 1e-9);
            assert!((below.value_at(q) - above.value_at(q)).abs() < 1e-12, "{q}");
        }
        // A one-point torque axis is one constant piece.
        let flat = LossTable::parse(
            "gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm\n3,20,0,0,4\n3,80,0,0,2\n",
            "flat.csv",
        )
        .unwrap();
        let mut s = flat.slice(3, degc_to_k(50.0), 0.0).unwrap();
        let piece = s.piece(123.0);
        assert_eq!((piece.slope, piece.value_nm), (0.0, 3.0));
        assert!(piece.lower_nm == f64::NEG_INFINITY && piece.upper_nm == f64::INFINITY);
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
