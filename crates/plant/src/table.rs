//! Loss maps in the long-form CSV of spec §4: `gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm`.
//!
//! `gear` is matched exactly; for each gear the other three columns must form a full grid with
//! strictly increasing axes. Lookup is trilinear in (oil temperature, speed, torque); outside
//! an axis the value at its end is used (clamp) and the lookup says so.
//! Internally the axes are SI: K, rad/s, N·m.

use crate::{PlantError, degc_to_k, rpm_to_rad_s};
use std::cmp::Ordering;
use std::collections::BTreeMap;
use std::collections::btree_map::Entry;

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

/// `10^k` for `k ≤ 22`: every one exact in f64.
const POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Reads the digits at the start of `rest` into `mantissa` (`mantissa·10 + d` per digit,
/// wrapping: the caller refuses more than 19 digits, below which nothing wraps). Returns the
/// number of digits and the rest after them.
#[inline(always)]
fn digits<'a>(mut rest: &'a [u8], mantissa: &mut u64) -> (usize, &'a [u8]) {
    let start = rest.len();
    while let [b, tail @ ..] = rest {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
        rest = tail;
    }
    (start - rest.len(), rest)
}

/// Reads a plain decimal `[-]digits[.digits]` at the start of `rest`: its value and the rest
/// after it. `None` (the caller then reads the cell with `str::parse`) for any other form and
/// for numbers outside the exact range below.
///
/// With `m` the digits as an integer and `f` the number of fraction digits, the value is
/// `m / 10^f`. For `m ≤ 2^53` and `f ≤ 22` both are exact in f64, so the one division rounds
/// the exact decimal value correctly: the number `str::parse::<f64>` gives, bit for bit
/// (`-0` included).
#[inline(always)]
fn plain_decimal(rest: &[u8]) -> Option<(f64, &[u8])> {
    let (negative, rest) = match rest {
        [b'-', tail @ ..] => (true, tail),
        _ => (false, rest),
    };
    let mut mantissa = 0u64;
    let (integer, mut rest) = digits(rest, &mut mantissa);
    let mut fraction = 0;
    if let [b'.', tail @ ..] = rest {
        (fraction, rest) = digits(tail, &mut mantissa);
        if fraction == 0 {
            return None;
        }
    }
    if integer == 0 || integer + fraction > 19 || mantissa > 1 << 53 {
        return None;
    }
    let magnitude = mantissa as f64 / *POWERS_OF_TEN.get(fraction)?;
    Some((if negative { -magnitude } else { magnitude }, rest))
}

/// Reads the row at the start of `line` if it is plain: `gear,θ,ω,τ,L` with a gear of at
/// most nine digits, four plain decimals ([`plain_decimal`]) and the line's end (`\n`,
/// `\r\n` or the end of the text). Returns the gear, the four values and the text after the
/// line; `None` for any other line (blank lines included).
#[inline]
fn plain_row(line: &[u8]) -> Option<(i32, [f64; 4], &[u8])> {
    let mut gear = 0u64;
    let (count, rest) = digits(line, &mut gear);
    let [b',', tail @ ..] = rest else {
        return None;
    };
    let mut rest = tail;
    if count == 0 || count > 9 {
        return None;
    }
    let mut values = [0.0; 4];
    for (k, value) in values.iter_mut().enumerate() {
        let (v, after) = plain_decimal(rest)?;
        *value = v;
        rest = match after {
            [b',', tail @ ..] if k < 3 => tail,
            _ if k < 3 => return None,
            _ => after,
        };
    }
    let rest = match rest {
        [] => rest,
        [b'\n', tail @ ..] | [b'\r', b'\n', tail @ ..] => tail,
        _ => return None,
    };
    // Nine digits are below 2^31.
    Some((gear as i32, values, rest))
}

/// Reads one data line (without its line end) of any form: cells trimmed, numbers through
/// `str::parse`, every problem an error naming line `number` and the column. `None` for a
/// blank line.
fn general_row(
    line: &str,
    number: usize,
    error: &impl Fn(usize, usize, String) -> PlantError,
) -> Result<Option<(i32, [f64; 4])>, PlantError> {
    if line.trim().is_empty() {
        return Ok(None);
    }
    // The five cells into a fixed array (no allocation per row).
    let mut cells = [""; 5];
    let mut count = 0usize;
    for cell in line.split(',') {
        if let Some(slot) = cells.get_mut(count) {
            *slot = cell.trim();
        }
        count += 1;
    }
    if count != 5 {
        return Err(error(
            number,
            count.min(5) + 1,
            format!("expected 5 columns, got {count}"),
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
    Ok(Some((gear, values)))
}

/// The distinct values of column `k` of `points` in increasing order: what sorting the column
/// by `f64::total_cmp` and removing repeats (`dedup`) gives, of `−0` and `+0` the `−0` if
/// there is one. The values are finite.
fn axis(points: &[[f64; 4]], k: usize) -> Vec<f64> {
    let mut axis: Vec<f64> = Vec::new();
    let mut last = f64::NAN;
    // The index after the last value's: a grid in row order repeats its axes in order.
    let mut next = 0;
    let same = |a: Option<&f64>, x: f64| a.is_some_and(|a| a.to_bits() == x.to_bits());
    for p in points {
        let x = p[k];
        if x.to_bits() == last.to_bits() {
            continue;
        }
        last = x;
        if same(axis.get(next), x) {
            next += 1;
            continue;
        }
        if same(axis.first(), x) {
            next = 1;
            continue;
        }
        let order = |a: &f64| {
            if *a < x {
                Ordering::Less
            } else if *a > x {
                Ordering::Greater
            } else {
                Ordering::Equal
            }
        };
        next = match axis.binary_search_by(order) {
            // Equal values are equal bit for bit, but for the two zeros.
            Ok(i) => {
                if x.is_sign_negative() {
                    axis[i] = x;
                }
                i + 1
            }
            Err(i) => {
                axis.insert(i, x);
                i + 1
            }
        };
    }
    axis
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
    /// Parses the CSV text; `source_name` (usually the file name) appears in every error.
    ///
    /// A row in the plain form the table generators write (`3,20,0,-200,15.562500`: a gear of
    /// digits and four decimals `[-]digits[.digits]`, no blanks, signs `+`, exponents or
    /// quotes) is read in one pass over its bytes ([`plain_row`]); any other row, and any row
    /// with a problem, is read by [`general_row`], which trims the cells, takes every number
    /// `str::parse` takes and words every error with the line and column. Both readers give
    /// the same values bit for bit.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, PlantError> {
        let error = |line: usize, column: usize, message: String| PlantError::Table {
            source_name: source_name.to_string(),
            line,
            column,
            message,
        };
        let header = text
            .lines()
            .next()
            .ok_or_else(|| error(1, 1, "empty table, expected a header row".into()))?;
        let fields: Vec<&str> = header.split(',').map(str::trim).collect();
        if fields != HEADER {
            return Err(error(
                1,
                1,
                format!("expected header `{}`, got `{}`", HEADER.join(","), header),
            ));
        }
        // gear -> rows (temperature, speed, torque, value)
        let mut rows: BTreeMap<i32, Vec<[f64; 4]>> = BTreeMap::new();
        // Consecutive rows of one gear gather here first (a table lists its gears one after
        // another); each gear's rows keep the order of the file.
        let mut run: (i32, Vec<[f64; 4]>) = (0, Vec::new());
        let flush =
            |rows: &mut BTreeMap<i32, Vec<[f64; 4]>>, (gear, points): (i32, Vec<_>)| match rows
                .entry(gear)
            {
                Entry::Vacant(entry) => {
                    entry.insert(points);
                }
                Entry::Occupied(mut entry) => entry.get_mut().extend(points),
            };
        let bytes = text.as_bytes();
        // The lines after the header, numbered from 2, as `str::lines` splits them.
        let mut start = text.find('\n').map_or(text.len(), |at| at + 1);
        let mut number = 1;
        while start < bytes.len() {
            number += 1;
            let (row, next) = match plain_row(&bytes[start..]) {
                Some((gear, values, rest)) => (Some((gear, values)), bytes.len() - rest.len()),
                None => {
                    let end = bytes[start..]
                        .iter()
                        .position(|&b| b == b'\n')
                        .map_or(bytes.len(), |at| start + at);
                    let mut line = &text[start..end];
                    if end < bytes.len() {
                        line = line.strip_suffix('\r').unwrap_or(line);
                    }
                    (general_row(line, number, &error)?, end + 1)
                }
            };
            if let Some((gear, values)) = row {
                if gear != run.0 && !run.1.is_empty() {
                    let next_run = (gear, Vec::with_capacity(run.1.len()));
                    flush(&mut rows, std::mem::replace(&mut run, next_run));
                }
                run.0 = gear;
                run.1.push(values);
            }
            start = next;
        }
        if !run.1.is_empty() {
            flush(&mut rows, run);
        }
        if rows.is_empty() {
            return Err(error(2, 1, "the table has no data rows".into()));
        }
        let mut grids = Vec::with_capacity(rows.len());
        for (gear, points) in rows {
            let (t, s, q) = (axis(&points, 0), axis(&points, 1), axis(&points, 2));
            let size = t.len() * s.len() * q.len();
            let mut values = vec![f64::NAN; size];
            // The index of `x` on `axis` (it is there), trying the previous point's first.
            let find = |axis: &[f64], x: f64, hint: &mut usize| {
                if axis.get(*hint) != Some(&x) {
                    *hint = axis.partition_point(|&v| v < x);
                }
                *hint
            };
            let mut hints = [0usize; 3];
            for p in &points {
                let i = find(&t, p[0], &mut hints[0]);
                let j = find(&s, p[1], &mut hints[1]);
                let k = find(&q, p[2], &mut hints[2]);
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

    /// The table text with every data row in a form only the general reader takes (blanks
    /// around the cells), so that it alone reads the values.
    fn general_form(text: &str) -> String {
        let mut lines = text.lines();
        let mut out = format!("{}\n", lines.next().unwrap());
        for line in lines {
            out.push_str(&format!(" {}\n", line.replace(',', " , ")));
        }
        out
    }

    #[test]
    fn plain_rows_read_as_the_general_reader_reads_them() {
        use crate::vehicle_data::{gearbox_loss_csv, oil_pump_loss_csv};
        for text in [gearbox_loss_csv(), oil_pump_loss_csv()] {
            let expected = bits(&LossTable::parse(&general_form(&text), "t.csv").unwrap());
            let plain = LossTable::parse(&text, "t.csv").unwrap();
            assert_eq!(bits(&plain), expected);
            // CRLF line ends, blank lines, rows of both forms and no line end at the end.
            let mut mixed = String::new();
            for (n, line) in text.lines().enumerate() {
                match n % 7 {
                    3 => mixed.push_str(&format!("{line}\r\n")),
                    4 => mixed.push_str(&format!("{}\n\n", line.replace(',', ", "))),
                    _ => mixed.push_str(&format!("{line}\n")),
                }
            }
            let mixed = mixed.trim_end();
            assert_eq!(bits(&LossTable::parse(mixed, "t.csv").unwrap()), expected);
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
    fn forms_beyond_the_plain_one_go_through_the_general_reader() {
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
            ("3,20,0,100,1 ", "1"),
        ] {
            assert!(plain_row(row.as_bytes()).is_none(), "{row}");
            let text = SMALL.replace("3,20,0,100,3", row);
            let table = LossTable::parse(&text, "t.csv").unwrap();
            let expected: f64 = loss.parse().unwrap();
            assert_eq!(
                table.grids[0].values_nm[1].to_bits(),
                expected.to_bits(),
                "{row}"
            );
        }
        for row in ["3,20,0,100,3", "3,20,0,100,3\n", "3,20,0,100,3\r\n"] {
            let (gear, values, rest) = plain_row(row.as_bytes()).unwrap();
            assert_eq!((gear, values, rest.len()), (3, [20.0, 0.0, 100.0, 3.0], 0));
        }
        assert!(
            plain_row(b"1234567890,20,0,100,3").is_none(),
            "a gear beyond i32"
        );
        let (_, _, rest) = plain_row(b"3,20,0,100,3\n4,").unwrap();
        assert_eq!(rest, b"4,");
        assert!(plain_row(b"3,20,0,100,3\r").is_none());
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

    proptest::proptest! {
        /// Plain decimals read bit for bit as `str::parse` reads them, and every plain decimal
        /// of up to 15 digits is read by the plain path.
        #[test]
        fn plain_decimals_are_str_parse(
            negative in proptest::bool::ANY,
            integer in "[0-9]{1,20}",
            fraction in proptest::option::of("[0-9]{0,24}"),
        ) {
            let mut text = String::new();
            if negative {
                text.push('-');
            }
            text.push_str(&integer);
            if let Some(f) = &fraction {
                text.push('.');
                text.push_str(f);
            }
            let expected: Option<f64> = text.parse().ok();
            let with_end = format!("{text},");
            match plain_decimal(with_end.as_bytes()) {
                Some((value, rest)) => {
                    proptest::prop_assert_eq!(rest, b",");
                    let expected = expected.expect("str::parse takes every plain decimal");
                    proptest::prop_assert_eq!(value.to_bits(), expected.to_bits(), "{}", text);
                }
                None => {
                    let digits = integer.len() + fraction.as_ref().map_or(0, String::len);
                    let empty_fraction = fraction.as_ref().is_some_and(String::is_empty);
                    proptest::prop_assert!(digits > 15 || empty_fraction, "{}", text);
                }
            }
        }

        /// Decimals as the generators print them (`{:.6}`) and shortest round trips (`{}`).
        #[test]
        fn printed_numbers_are_str_parse(x in -1e6f64..1e6, e in -12i32..12) {
            let x = x * 10f64.powi(e);
            for text in [format!("{x:.6}"), format!("{x}")] {
                if let Some((value, rest)) = plain_decimal(text.as_bytes()) {
                    proptest::prop_assert!(rest.is_empty());
                    let parsed: f64 = text.parse().unwrap();
                    proptest::prop_assert_eq!(value.to_bits(), parsed.to_bits(), "{}", text);
                }
            }
            let six = format!("{:.6}", x.clamp(-1e9, 1e9));
            proptest::prop_assert!(plain_decimal(six.as_bytes()).is_some(), "{}", six);
        }

        /// The axes are what sorting by `total_cmp` and `dedup` give, zeros included.
        #[test]
        fn axes_are_sorted_distinct_values(
            picks in proptest::collection::vec(0usize..8, 1..60),
        ) {
            const VALUES: [f64; 8] = [-0.0, 0.0, -5.5, 1.0, 2.5, 100.0, -200.0, 7.25];
            let points: Vec<[f64; 4]> = picks.iter().map(|&k| [VALUES[k], 0.0, 0.0, 0.0]).collect();
            let mut reference: Vec<f64> = points.iter().map(|p| p[0]).collect();
            reference.sort_by(f64::total_cmp);
            reference.dedup();
            let got: Vec<u64> = axis(&points, 0).iter().map(|x| x.to_bits()).collect();
            let want: Vec<u64> = reference.iter().map(|x| x.to_bits()).collect();
            proptest::prop_assert_eq!(got, want);
        }
    }
}
