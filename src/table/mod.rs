//! Lookup tables: validated axes, multilinear interpolation, explicit clamping, CSV.
//!
//! * [`Axis`]: finite, strictly increasing break points (at least one).
//! * [`GridTable`]: an n-dimensional grid (n ≤ [`MAX_DIMENSIONS`]) with multilinear
//!   interpolation. Outside an axis the query is **clamped** to the axis end and the lookup
//!   says so: every lookup returns a [`Lookup`] `{ value, clamped }`.
//!   An axis with a single point means "independent of this variable": it never clamps.
//! * [`LossMap`]: one 3-D grid per gear over (oil temperature \[K\], speed [rad/s], input-side
//!   torque [N·m]), the gear matched exactly (gearbox loss and oil pump loss).
//! * [`Curve`]: a 1-D table (converter factor over speed ratio, residual loss over engine
//!   speed [rad/s]).
//!
//! Tables are built programmatically ([`GridTable::from_fn`], [`LossMap::from_fn`],
//! [`Curve::new`]) or parsed from CSV text ([`csv`]); the library never opens files.

pub mod csv;

use thiserror::Error;

/// The largest number of dimensions a [`GridTable`] may have (lookups use fixed-size stack
/// buffers, so they never allocate).
pub const MAX_DIMENSIONS: usize = 6;

/// The result of a table lookup: the interpolated value and whether any axis was clamped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lookup {
    pub value: f64,
    /// `true` when the query lay outside at least one axis (the value is that of the
    /// nearest axis end), or a query coordinate was NaN (the value is then NaN).
    pub clamped: bool,
}

impl Lookup {
    /// A value that did not come from a clamped lookup.
    pub fn exact(value: f64) -> Self {
        Self {
            value,
            clamped: false,
        }
    }
}

/// Why a table could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TableError {
    #[error("axis {axis}: has no points")]
    EmptyAxis { axis: usize },
    #[error("axis {axis}: point {index} is not finite ({value})")]
    NonFiniteAxis {
        axis: usize,
        index: usize,
        value: f64,
    },
    #[error(
        "axis {axis}: not strictly increasing at point {index} ({previous} followed by {value})"
    )]
    NotIncreasing {
        axis: usize,
        index: usize,
        previous: f64,
        value: f64,
    },
    #[error("a table has 1 to {MAX_DIMENSIONS} axes, found {found}")]
    Dimensions { found: usize },
    #[error("grid of {expected} points, found {found} values")]
    ValueCount { expected: usize, found: usize },
    #[error("value {index} is not finite ({value})")]
    NonFiniteValue { index: usize, value: f64 },
    #[error("gear {gear} appears twice in the loss map")]
    DuplicateGear { gear: i32 },
    #[error("a loss map needs at least one gear")]
    NoGears,
    #[error("a loss map grid has 3 axes (oil temperature, speed, torque), found {found}")]
    LossMapDimensions { found: usize },
}

/// Finite, strictly increasing break points of one table axis (at least one point).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    points: Vec<f64>,
}

/// Where a coordinate falls on an axis: interpolate between `lower` and `lower + 1` with
/// weight `fraction` on the upper point.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Position {
    lower: usize,
    fraction: f64,
    clamped: bool,
}

impl Axis {
    /// Validates the points (axis number 0 in the error; [`GridTable::new`] renumbers).
    pub fn new(points: Vec<f64>) -> Result<Self, TableError> {
        Self::validated(points, 0)
    }

    fn validated(points: Vec<f64>, axis: usize) -> Result<Self, TableError> {
        if points.is_empty() {
            return Err(TableError::EmptyAxis { axis });
        }
        for (index, &value) in points.iter().enumerate() {
            if !value.is_finite() {
                return Err(TableError::NonFiniteAxis { axis, index, value });
            }
            if index > 0 && value <= points[index - 1] {
                return Err(TableError::NotIncreasing {
                    axis,
                    index,
                    previous: points[index - 1],
                    value,
                });
            }
        }
        Ok(Self { points })
    }

    /// The break points.
    pub fn points(&self) -> &[f64] {
        &self.points
    }

    /// Number of break points (≥ 1).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always `false` (an axis has at least one point); present for API symmetry.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// First break point.
    pub fn min(&self) -> f64 {
        self.points[0]
    }

    /// Last break point.
    pub fn max(&self) -> f64 {
        self.points[self.points.len() - 1]
    }

    fn locate(&self, x: f64) -> Position {
        let p = &self.points;
        let n = p.len();
        if n == 1 {
            // Independent of this variable.
            return Position {
                lower: 0,
                fraction: 0.0,
                clamped: x.is_nan(),
            };
        }
        if x.is_nan() {
            return Position {
                lower: 0,
                fraction: f64::NAN,
                clamped: true,
            };
        }
        if x <= p[0] {
            return Position {
                lower: 0,
                fraction: 0.0,
                clamped: x < p[0],
            };
        }
        if x >= p[n - 1] {
            return Position {
                lower: n - 2,
                fraction: 1.0,
                clamped: x > p[n - 1],
            };
        }
        // p[0] < x < p[n-1]: the last point ≤ x.
        let lower = p.partition_point(|&q| q <= x) - 1;
        let fraction = (x - p[lower]) / (p[lower + 1] - p[lower]);
        Position {
            lower,
            fraction,
            clamped: false,
        }
    }

    /// [`Axis::locate`] with the search started at the cell `hint` (the lower index of a
    /// previous, nearby coordinate's cell): the same position, found without a search
    /// when the coordinate lies in that cell or one of its two neighbours. The cell of an
    /// interior coordinate is unique (`p[lower] ≤ x < p[lower + 1]`), so any hint gives
    /// the result of [`Axis::locate`].
    #[inline(always)]
    fn locate_from(&self, x: f64, hint: usize) -> Position {
        let p = &self.points;
        // The hinted cell first: `p[h] ≤ x < p[h + 1]` (false for NaN). For `x = p[0]` this
        // gives `lower = 0, fraction = +0`, as the end case of `locate` does.
        if let (Some(&lo), Some(&hi)) = (p.get(hint), p.get(hint.wrapping_add(1)))
            && lo <= x
            && x < hi
        {
            return Position {
                lower: hint,
                fraction: (x - lo) / (hi - lo),
                clamped: false,
            };
        }
        self.locate_near(x, hint)
    }

    /// [`Axis::locate_from`] when `x` is not in the hinted cell.
    #[inline(never)]
    fn locate_near(&self, x: f64, hint: usize) -> Position {
        let p = &self.points;
        let n = p.len();
        if n == 1 || x.is_nan() || x <= p[0] || x >= p[n - 1] {
            return self.locate(x);
        }
        // p[0] < x < p[n-1], n ≥ 2: find `lower` with p[lower] ≤ x < p[lower + 1].
        let h = hint.min(n - 2);
        let lower = if p[h] <= x {
            if x < p[h + 1] {
                h
            } else if x < p[(h + 2).min(n - 1)] {
                h + 1
            } else {
                p.partition_point(|&q| q <= x) - 1
            }
        } else if h >= 1 && p[h - 1] <= x {
            h - 1
        } else {
            p.partition_point(|&q| q <= x) - 1
        };
        let fraction = (x - p[lower]) / (p[lower + 1] - p[lower]);
        Position {
            lower,
            fraction,
            clamped: false,
        }
    }
}

/// An n-dimensional grid table with multilinear interpolation and clamping.
///
/// Values are stored row-major: the last axis varies fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct GridTable {
    axes: Vec<Axis>,
    values: Vec<f64>,
    /// `strides[d]`: distance in `values` between neighbours along axis `d`.
    strides: Vec<usize>,
    /// `steps[d]`: distance to the upper neighbour along axis `d` (0 for a one-point axis).
    steps: [usize; MAX_DIMENSIONS],
    /// A 3-D table's values rearranged for [`GridTable::slice`]: per cell of the two leading
    /// axes and break point of the last, the four values its bilinear interpolation over
    /// the leading axes takes, side by side ([`Quads`]); empty for other tables.
    quads: Quads,
}

/// The corners of [`GridTable::slice`]'s interpolations in one place: for the leading cell
/// `(i, j)` and break point `k` of the last axis, `[v(i, j, k), v(i, j + 1, k),
/// v(i + 1, j, k), v(i + 1, j + 1, k)]` (an upper neighbour along a one-point axis is the
/// point itself), at `i·strides[0] + j·strides[1] + k`.
#[derive(Debug, Clone, PartialEq)]
struct Quads {
    corners: Vec<[f64; 4]>,
    strides: [usize; 2],
}

impl Quads {
    /// The corners of a 3-D table (`values` row-major with `strides`; `steps` 0 along a
    /// one-point axis).
    fn new(lens: [usize; 3], values: &[f64], strides: [usize; 3], steps: [usize; 3]) -> Self {
        // A cell's lower index along an axis of n points is below max(n − 1, 1).
        let [c0, c1] = [
            lens[0].saturating_sub(1).max(1),
            lens[1].saturating_sub(1).max(1),
        ];
        let mut corners = Vec::with_capacity(c0 * c1 * lens[2]);
        for i in 0..c0 {
            for j in 0..c1 {
                for k in 0..lens[2] {
                    let o = i * strides[0] + j * strides[1] + k * strides[2];
                    corners.push([
                        values[o],
                        values[o + steps[1]],
                        values[o + steps[0]],
                        values[o + steps[0] + steps[1]],
                    ]);
                }
            }
        }
        Self {
            corners,
            strides: [c1 * lens[2], lens[2]],
        }
    }
}

/// The bilinear interpolation over the two leading axes of one [`Quads`] entry with the
/// weights `t` of their upper neighbours: axis 0 first, then axis 1, the arithmetic of
/// [`LeadingFixed::bilinear`].
#[inline(always)]
fn quad_bilinear(q: &[f64; 4], t: [f64; 2]) -> f64 {
    let [t0, t1] = t;
    lerp(t1, lerp(t0, q[0], q[2]), lerp(t0, q[1], q[3]))
}

impl GridTable {
    /// A table from its axes and its values (row-major, last axis fastest).
    pub fn new(axes: Vec<Axis>, values: Vec<f64>) -> Result<Self, TableError> {
        if axes.is_empty() || axes.len() > MAX_DIMENSIONS {
            return Err(TableError::Dimensions { found: axes.len() });
        }
        let expected: usize = axes.iter().map(Axis::len).product();
        if values.len() != expected {
            return Err(TableError::ValueCount {
                expected,
                found: values.len(),
            });
        }
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(TableError::NonFiniteValue { index, value });
        }
        let mut strides = vec![1; axes.len()];
        for d in (0..axes.len().saturating_sub(1)).rev() {
            strides[d] = strides[d + 1] * axes[d + 1].len();
        }
        let mut steps = [0; MAX_DIMENSIONS];
        for (d, step) in steps.iter_mut().enumerate().take(axes.len()) {
            *step = if axes[d].len() > 1 { strides[d] } else { 0 };
        }
        let quads = match (axes.as_slice(), strides.as_slice()) {
            ([a0, a1, a2], &[s0, s1, s2]) => Quads::new(
                [a0.len(), a1.len(), a2.len()],
                &values,
                [s0, s1, s2],
                [steps[0], steps[1], steps[2]],
            ),
            _ => Quads {
                corners: Vec::new(),
                strides: [0; 2],
            },
        };
        Ok(Self {
            axes,
            values,
            strides,
            steps,
            quads,
        })
    }

    /// A table from raw axis points, validating each axis (axis numbers in errors are the
    /// position in `axes`).
    pub fn from_points(axes: Vec<Vec<f64>>, values: Vec<f64>) -> Result<Self, TableError> {
        let axes = axes
            .into_iter()
            .enumerate()
            .map(|(i, p)| Axis::validated(p, i))
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(axes, values)
    }

    /// A table whose value at each grid point is `f(coordinates)` (coordinates in axis order).
    pub fn from_fn(axes: Vec<Axis>, f: impl Fn(&[f64]) -> f64) -> Result<Self, TableError> {
        if axes.is_empty() || axes.len() > MAX_DIMENSIONS {
            return Err(TableError::Dimensions { found: axes.len() });
        }
        let count: usize = axes.iter().map(Axis::len).product();
        let mut values = Vec::with_capacity(count);
        let mut coords = vec![0.0; axes.len()];
        for flat in 0..count {
            let mut rest = flat;
            for d in (0..axes.len()).rev() {
                let n = axes[d].len();
                coords[d] = axes[d].points[rest % n];
                rest /= n;
            }
            values.push(f(&coords));
        }
        Self::new(axes, values)
    }

    /// The axes.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// The values, row-major (last axis fastest).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Smallest and largest value of the table. A clamped multilinear lookup never leaves
    /// this range.
    pub fn value_range(&self) -> (f64, f64) {
        self.values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Multilinear interpolation at `x` (one coordinate per axis), clamped at the axis ends.
    ///
    /// A wrong number of coordinates gives `Lookup { value: NaN, clamped: true }`.
    pub fn lookup(&self, x: &[f64]) -> Lookup {
        let dims = self.axes.len();
        if x.len() != dims {
            return Lookup {
                value: f64::NAN,
                clamped: true,
            };
        }
        match *x {
            [x0] => self.lookup_1d(x0),
            [x0, x1, x2] => self.fix_leading(x0, x1).lookup(x2),
            _ => self.lookup_nd(x),
        }
    }

    /// A 3-D table with its first two coordinates fixed, for many lookups that differ only in
    /// the last one (the loss inversions: oil temperature and speed are fixed within a
    /// sample, the torque is iterated). The two leading axes are located once here.
    ///
    /// `fix_leading(x0, x1).lookup(x2)` equals `lookup(&[x0, x1, x2])` bit for bit: the same
    /// corners are interpolated in the same order (axis 0, then 1, then 2). On a table that
    /// is not 3-D every lookup of the result gives `Lookup { value: NaN, clamped: true }`,
    /// as [`GridTable::lookup`] does for a wrong number of coordinates.
    pub fn fix_leading(&self, x0: f64, x1: f64) -> LeadingFixed<'_> {
        if self.axes.len() != 3 {
            return LeadingFixed {
                values: &[],
                last: None,
                base: 0,
                step: [0; 3],
                fraction: [f64::NAN; 2],
                clamped: true,
            };
        }
        let p0 = self.axes[0].locate(x0);
        let p1 = self.axes[1].locate(x1);
        LeadingFixed {
            values: &self.values,
            last: Some(&self.axes[2]),
            base: p0.lower * self.strides[0] + p1.lower * self.strides[1],
            step: [self.step(0), self.step(1), self.step(2)],
            fraction: [p0.fraction, p1.fraction],
            clamped: p0.clamped | p1.clamped,
        }
    }

    /// [`GridTable::fix_leading`] for a run of lookups from sample to sample (the loss
    /// inversions of one sample after another): the leading axes are searched from the
    /// cells in `hints`, and the result keeps the interpolated values at the two torque
    /// break points of the last cell it used, so a lookup in the same cell is one
    /// interpolation along the last axis. [`TorqueSlice::hints`] gives the cells for the next
    /// sample.
    ///
    /// `slice(x0, x1, h).lookup(x2)` equals `lookup(&[x0, x1, x2])` bit for bit for any
    /// hints: the same cells are found, and the same corners interpolated in the same
    /// order.
    ///
    /// The values of the hinted torque cell are computed here, so a first lookup in that
    /// cell (the common case: the previous sample's torque) needs no search.
    #[inline(always)]
    pub fn slice(&self, x0: f64, x1: f64, hints: &CellHints) -> TorqueSlice<'_> {
        let [h0, h1, h2] = hints.cells;
        let ([a0, a1, a2], [s0, s1, _]) = (self.axes.as_slice(), self.strides.as_slice()) else {
            return TorqueSlice {
                fixed: self.fix_leading(x0, x1),
                quads: &[],
                quad_base: 0,
                leading: [h0, h1],
                hint: h2,
                cell: usize::MAX,
                bounds: [f64::NAN; 2],
                corners: [f64::NAN; 2],
            };
        };
        let p0 = a0.locate_from(x0, h0);
        let p1 = a1.locate_from(x1, h1);
        let fixed = LeadingFixed {
            values: &self.values,
            last: Some(a2),
            base: p0.lower * s0 + p1.lower * s1,
            step: [self.steps[0], self.steps[1], self.steps[2]],
            fraction: [p0.fraction, p1.fraction],
            clamped: p0.clamped | p1.clamped,
        };
        let [q0, q1] = self.quads.strides;
        let mut slice = TorqueSlice {
            fixed,
            quads: &self.quads.corners,
            quad_base: p0.lower * q0 + p1.lower * q1,
            leading: [p0.lower, p1.lower],
            hint: h2,
            cell: usize::MAX,
            bounds: [f64::NAN; 2],
            corners: [0.0; 2],
        };
        // The hinted cell `p[h2] ≤ x < p[h2 + 1]` is what `Axis::locate_from` tries first.
        let p = a2.points();
        if let (Some(&lo), Some(&hi)) = (p.get(h2), p.get(h2.wrapping_add(1))) {
            slice.corners = slice.corners_of(h2);
            slice.cell = h2;
            slice.bounds = [lo, hi];
        }
        slice
    }

    /// Distance in `values` to the upper neighbour along axis `d` (0 for a one-point axis).
    #[inline(always)]
    fn step(&self, d: usize) -> usize {
        self.steps[d]
    }

    /// [`GridTable::lookup`] of a 1-D table (the same arithmetic as the n-D case).
    fn lookup_1d(&self, x0: f64) -> Lookup {
        let p = self.axes[0].locate(x0);
        let a = self.values[p.lower];
        let b = self.values[p.lower + self.step(0)];
        Lookup {
            value: lerp(p.fraction, a, b),
            clamped: p.clamped,
        }
    }

    /// [`GridTable::lookup`] for any number of dimensions (`x.len()` equals it).
    fn lookup_nd(&self, x: &[f64]) -> Lookup {
        let dims = self.axes.len();
        // Per axis: the cell's lower corner and the weight of its upper neighbour. An axis
        // with one point has no upper neighbour: its step is 0 (both corners coincide).
        let mut fraction = [0.0; MAX_DIMENSIONS];
        let mut step = [0usize; MAX_DIMENSIONS];
        let mut clamped = false;
        let mut base = 0;
        for d in 0..dims {
            let p = self.axes[d].locate(x[d]);
            clamped |= p.clamped;
            base += p.lower * self.strides[d];
            fraction[d] = p.fraction;
            step[d] = self.step(d);
        }
        // Gather the 2^dims corners (bit d of the index = upper along axis d), then
        // interpolate away one axis after the other: `(1 − t)·a + t·b`, exact at t = 0 and 1.
        let corners = 1usize << dims;
        let mut buf = [0.0; 1 << MAX_DIMENSIONS];
        for (c, slot) in buf[..corners].iter_mut().enumerate() {
            let mut offset = base;
            for (d, &s) in step[..dims].iter().enumerate() {
                if (c >> d) & 1 == 1 {
                    offset += s;
                }
            }
            *slot = self.values[offset];
        }
        let mut len = corners;
        for &t in &fraction[..dims] {
            len /= 2;
            for i in 0..len {
                buf[i] = lerp(t, buf[2 * i], buf[2 * i + 1]);
            }
        }
        let value = buf[0];
        Lookup { value, clamped }
    }
}

/// `(1 − t)·a + t·b`: exact at `t = 0` and `t = 1`. Every lookup interpolates with this one
/// expression, so the specialized lookups equal the n-D one bit for bit.
#[inline(always)]
fn lerp(t: f64, a: f64, b: f64) -> f64 {
    (1.0 - t) * a + t * b
}

/// A 3-D [`GridTable`] with its first two coordinates fixed ([`GridTable::fix_leading`]).
#[derive(Debug, Clone, Copy)]
pub struct LeadingFixed<'a> {
    values: &'a [f64],
    /// The last axis; `None` when the table is not 3-D.
    last: Option<&'a Axis>,
    /// Offset of the lower corner along the two leading axes.
    base: usize,
    /// Distance to the upper neighbour along each axis (0 for a one-point axis).
    step: [usize; 3],
    /// Weights of the upper neighbours along the two leading axes.
    fraction: [f64; 2],
    /// Whether a leading coordinate was clamped.
    clamped: bool,
}

impl LeadingFixed<'_> {
    /// The interpolated value at the fixed leading coordinates and `x2` on the last axis,
    /// clamped at the axis ends (the clamp flag covers all three coordinates).
    #[inline]
    pub fn lookup(&self, x2: f64) -> Lookup {
        let Some(axis) = self.last else {
            return Lookup {
                value: f64::NAN,
                clamped: true,
            };
        };
        let p2 = axis.locate(x2);
        // Corner (i, j, k) at `base + i·s0 + j·s1 + k·s2`; axis 0 is interpolated first,
        // then axis 1, then axis 2, as in the n-D lookup.
        // The last axis varies fastest: its stride is 1.
        let lower = self.base + p2.lower;
        let value = lerp(
            p2.fraction,
            self.bilinear(lower),
            self.bilinear(lower + self.step[2]),
        );
        Lookup {
            value,
            clamped: self.clamped | p2.clamped,
        }
    }
}

impl LeadingFixed<'_> {
    /// The bilinear interpolation over the two leading axes at the torque break point
    /// whose offset in `values` is `o` (axis 0 first, then axis 1).
    #[inline(always)]
    fn bilinear(&self, o: usize) -> f64 {
        let [s0, s1, _] = self.step;
        let [t0, t1] = self.fraction;
        let v = self.values;
        lerp(
            t1,
            lerp(t0, v[o], v[o + s0]),
            lerp(t0, v[o + s1], v[o + s1 + s0]),
        )
    }
}

/// The cells where the previous lookups of a 3-D table fell, one per axis, to start the
/// next search from ([`GridTable::slice`]). Any value is valid: a hint only makes the search
/// shorter, it never changes the result.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CellHints {
    cells: [usize; 3],
    /// Position of the previous gear in a [`LossMap`] ([`LossMap::table_from`]).
    gear: usize,
}

/// A 3-D [`GridTable`] with its first two coordinates fixed, for repeated lookups along the
/// last axis ([`GridTable::slice`]).
#[derive(Debug, Clone, Copy)]
pub struct TorqueSlice<'a> {
    fixed: LeadingFixed<'a>,
    /// The table's [`Quads`] (empty when it is not 3-D) and the entry of the leading cell at
    /// the first torque break point.
    quads: &'a [[f64; 4]],
    quad_base: usize,
    /// Cells of the two leading coordinates.
    leading: [usize; 2],
    /// Where the next search along the last axis starts.
    hint: usize,
    /// The last-axis cell whose two interpolated values `corners` holds (`usize::MAX`:
    /// none yet).
    cell: usize,
    /// The break points `[p[cell], p[cell + 1]]` of the last axis (NaN while there is no
    /// such cell): a coordinate `p[cell] ≤ x < p[cell + 1]` is looked up without a search.
    bounds: [f64; 2],
    /// The bilinear values at the lower and upper torque break point of `cell`.
    corners: [f64; 2],
}

impl TorqueSlice<'_> {
    /// The interpolated value at the fixed leading coordinates and `x2` on the last axis,
    /// clamped at the axis ends (the clamp flag covers all three coordinates); bit for bit
    /// [`LeadingFixed::lookup`].
    ///
    /// A coordinate in the cell of the previous lookup is one interpolation between the
    /// kept values (what [`Axis::locate_from`] finds first from that cell); any other goes
    /// through the search and computes the new cell's values.
    #[inline(always)]
    pub fn lookup(&mut self, x2: f64) -> Lookup {
        let [lo, hi] = self.bounds;
        if lo <= x2 && x2 < hi {
            return Lookup {
                value: lerp((x2 - lo) / (hi - lo), self.corners[0], self.corners[1]),
                clamped: self.fixed.clamped,
            };
        }
        self.lookup_in_new_cell(x2)
    }

    /// [`TorqueSlice::lookup`] of a coordinate outside the kept cell.
    #[inline(never)]
    fn lookup_in_new_cell(&mut self, x2: f64) -> Lookup {
        let Some(axis) = self.fixed.last else {
            return Lookup {
                value: f64::NAN,
                clamped: true,
            };
        };
        let p2 = axis.locate_from(x2, self.hint);
        self.hint = p2.lower;
        if p2.lower != self.cell {
            self.corners = self.corners_of(p2.lower);
            self.cell = p2.lower;
            let p = axis.points();
            self.bounds = match (p.get(p2.lower), p.get(p2.lower + 1)) {
                (Some(&lo), Some(&hi)) => [lo, hi],
                _ => [f64::NAN; 2],
            };
        }
        Lookup {
            value: lerp(p2.fraction, self.corners[0], self.corners[1]),
            clamped: self.fixed.clamped | p2.clamped,
        }
    }

    /// The bilinear values at the lower and upper break point of the torque cell `cell`
    /// (what [`LeadingFixed::bilinear`] gives at their offsets).
    #[inline(always)]
    fn corners_of(&self, cell: usize) -> [f64; 2] {
        let q = self.quad_base + cell;
        let t = self.fixed.fraction;
        // The last axis varies fastest: the upper break point is the next entry.
        [
            quad_bilinear(&self.quads[q], t),
            quad_bilinear(&self.quads[q + self.fixed.step[2]], t),
        ]
    }

    /// The cells of the last lookups, to start the next sample's searches from.
    pub fn hints(&self) -> CellHints {
        CellHints {
            cells: [self.leading[0], self.leading[1], self.hint],
            gear: 0,
        }
    }
}

impl CellHints {
    /// The position hint for [`LossMap::table_from`].
    pub fn gear_mut(&mut self) -> &mut usize {
        &mut self.gear
    }

    /// These hints with the cells of `slice` (the gear position kept).
    pub fn with_cells_of(self, slice: &TorqueSlice<'_>) -> Self {
        Self {
            cells: slice.hints().cells,
            gear: self.gear,
        }
    }
}

/// The result of a [`LossMap`] lookup for a gear the map does not hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("gear {gear} is not in the loss map")]
pub struct UnknownGear {
    pub gear: i32,
}

/// A loss map: per gear (matched exactly) a 3-D grid over
/// (oil temperature \[K\], speed [rad/s], input-side torque [N·m]) of the loss [N·m].
///
/// Losses are positive numbers the engine side must supply, when driving and when coasting.
/// Gears are kept in increasing order, so iteration and CSV output are deterministic.
#[derive(Debug, Clone, PartialEq)]
pub struct LossMap {
    gears: Vec<(i32, GridTable)>,
}

impl LossMap {
    /// A map from one 3-D grid per gear.
    pub fn new(mut gears: Vec<(i32, GridTable)>) -> Result<Self, TableError> {
        if gears.is_empty() {
            return Err(TableError::NoGears);
        }
        for (_, table) in &gears {
            if table.axes().len() != 3 {
                return Err(TableError::LossMapDimensions {
                    found: table.axes().len(),
                });
            }
        }
        gears.sort_by_key(|(g, _)| *g);
        for pair in gears.windows(2) {
            if pair[0].0 == pair[1].0 {
                return Err(TableError::DuplicateGear { gear: pair[0].0 });
            }
        }
        Ok(Self { gears })
    }

    /// The same grid for every gear in `gears`, valued `f(gear, oil_temperature_k,
    /// speed_rad_s, torque_nm)`.
    pub fn from_fn(
        gears: &[i32],
        oil_temperature_k: Axis,
        speed_rad_s: Axis,
        torque_nm: Axis,
        f: impl Fn(i32, f64, f64, f64) -> f64,
    ) -> Result<Self, TableError> {
        let mut tables = Vec::with_capacity(gears.len());
        for &gear in gears {
            let table = GridTable::from_fn(
                vec![
                    oil_temperature_k.clone(),
                    speed_rad_s.clone(),
                    torque_nm.clone(),
                ],
                |c| f(gear, c[0], c[1], c[2]),
            )?;
            tables.push((gear, table));
        }
        Self::new(tables)
    }

    /// The gears held, increasing.
    pub fn gears(&self) -> impl Iterator<Item = i32> + '_ {
        self.gears.iter().map(|(g, _)| *g)
    }

    /// [`LossMap::table`], tried first at the position `hint` (updated) where the previous
    /// sample's gear was found: the same result for any hint.
    #[inline]
    pub fn table_from(&self, gear: i32, hint: &mut usize) -> Result<&GridTable, UnknownGear> {
        if let Some((g, table)) = self.gears.get(*hint)
            && *g == gear
        {
            return Ok(table);
        }
        let i = self
            .gears
            .binary_search_by_key(&gear, |(g, _)| *g)
            .map_err(|_| UnknownGear { gear })?;
        *hint = i;
        Ok(&self.gears[i].1)
    }

    /// The grid of `gear`.
    pub fn table(&self, gear: i32) -> Result<&GridTable, UnknownGear> {
        self.gears
            .binary_search_by_key(&gear, |(g, _)| *g)
            .map(|i| &self.gears[i].1)
            .map_err(|_| UnknownGear { gear })
    }

    /// The loss of `gear` at (oil temperature \[K\], speed [rad/s], input-side torque [N·m]).
    pub fn lookup(
        &self,
        gear: i32,
        oil_temperature_k: f64,
        speed_rad_s: f64,
        torque_nm: f64,
    ) -> Result<Lookup, UnknownGear> {
        Ok(self
            .table(gear)?
            .lookup(&[oil_temperature_k, speed_rad_s, torque_nm]))
    }

    pub(crate) fn entries(&self) -> &[(i32, GridTable)] {
        &self.gears
    }

    /// Parses the CSV text of a loss map ([`csv::parse_loss_map`]); `source` names the text
    /// in errors (normally the file name).
    pub fn from_csv(source: &str, text: &str) -> Result<Self, csv::CsvError> {
        csv::parse_loss_map(source, text)
    }

    /// The map as CSV text ([`csv::write_loss_map`]).
    pub fn to_csv(&self) -> String {
        csv::write_loss_map(self)
    }
}

/// A 1-D table `y(x)` (converter factor over speed ratio; residual loss [N·m] over engine
/// speed [rad/s]).
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    table: GridTable,
}

impl Curve {
    /// A curve through the points `(x[i], y[i])`; `x` strictly increasing.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self, TableError> {
        Ok(Self {
            table: GridTable::from_points(vec![x], y)?,
        })
    }

    /// A curve with `y = f(x)` at the points of `x`.
    pub fn from_fn(x: Axis, f: impl Fn(f64) -> f64) -> Result<Self, TableError> {
        Ok(Self {
            table: GridTable::from_fn(vec![x], |c| f(c[0]))?,
        })
    }

    /// A constant curve (one point): `y = value` everywhere, never clamped.
    pub fn constant(value: f64) -> Result<Self, TableError> {
        Self::new(vec![0.0], vec![value])
    }

    /// The break points.
    pub fn x(&self) -> &[f64] {
        self.table.axes()[0].points()
    }

    /// The values at the break points.
    pub fn y(&self) -> &[f64] {
        self.table.values()
    }

    /// Parses a converter factor table (`speed_ratio,factor`, [`csv::parse_converter`]).
    pub fn converter_from_csv(source: &str, text: &str) -> Result<Self, csv::CsvError> {
        csv::parse_converter(source, text)
    }

    /// Parses a residual loss table (`speed_rpm,residual_Nm`, [`csv::parse_residual`]).
    pub fn residual_from_csv(source: &str, text: &str) -> Result<Self, csv::CsvError> {
        csv::parse_residual(source, text)
    }

    /// This curve as a converter factor table ([`csv::write_converter`]).
    pub fn to_converter_csv(&self) -> String {
        csv::write_converter(self)
    }

    /// This curve (over rad/s) as a residual loss table ([`csv::write_residual`]).
    pub fn to_residual_csv(&self) -> String {
        csv::write_residual(self)
    }

    /// Linear interpolation at `x`, clamped at the ends.
    pub fn lookup(&self, x: f64) -> Lookup {
        self.table.lookup(&[x])
    }

    /// [`Curve::lookup`] with the search started at the cell `hint` of a previous lookup,
    /// which is updated to this lookup's cell: the same result for any hint.
    #[inline(always)]
    pub fn lookup_from(&self, x: f64, hint: &mut usize) -> Lookup {
        let t = &self.table;
        let p = t.axes[0].locate_from(x, *hint);
        *hint = p.lower;
        let a = t.values[p.lower];
        let b = t.values[p.lower + t.step(0)];
        Lookup {
            value: lerp(p.fraction, a, b),
            clamped: p.clamped,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn axis_refuses_bad_points() {
        assert_eq!(Axis::new(vec![]), Err(TableError::EmptyAxis { axis: 0 }));
        assert!(matches!(
            Axis::new(vec![0.0, f64::NAN]),
            Err(TableError::NonFiniteAxis { index: 1, .. })
        ));
        assert!(matches!(
            Axis::new(vec![0.0, 1.0, 1.0]),
            Err(TableError::NotIncreasing { index: 2, .. })
        ));
        assert!(matches!(
            GridTable::from_points(vec![vec![0.0], vec![2.0, 1.0]], vec![0.0, 0.0]),
            Err(TableError::NotIncreasing { axis: 1, .. })
        ));
    }

    #[test]
    fn grid_refuses_wrong_value_count_and_nan() {
        assert_eq!(
            GridTable::from_points(vec![vec![0.0, 1.0], vec![0.0, 1.0]], vec![0.0; 3]),
            Err(TableError::ValueCount {
                expected: 4,
                found: 3
            })
        );
        assert!(matches!(
            GridTable::from_points(vec![vec![0.0, 1.0]], vec![0.0, f64::INFINITY]),
            Err(TableError::NonFiniteValue { index: 1, .. })
        ));
    }

    #[test]
    fn bilinear_hand_calculation() {
        // x ∈ {0, 2}, y ∈ {0, 10}; values v(0,0)=1, v(0,10)=3, v(2,0)=5, v(2,10)=11.
        let t = GridTable::from_points(
            vec![vec![0.0, 2.0], vec![0.0, 10.0]],
            vec![1.0, 3.0, 5.0, 11.0],
        )
        .unwrap();
        // At (0.5, 2.5): tx = 0.25, ty = 0.25.
        // (1−tx)(1−ty)·1 + (1−tx)ty·3 + tx(1−ty)·5 + tx·ty·11
        // = 0.5625 + 0.5625 + 0.9375 + 0.6875 = 2.75
        let l = t.lookup(&[0.5, 2.5]);
        assert!((l.value - 2.75).abs() < 1e-15);
        assert!(!l.clamped);
        // Clamped in x above: x → 2, ty = 0.5: 5 + 0.5·(11 − 5) = 8.
        let l = t.lookup(&[7.0, 5.0]);
        assert!((l.value - 8.0).abs() < 1e-15);
        assert!(l.clamped);
        // Exactly at the axis end is not clamped.
        assert!(!t.lookup(&[2.0, 0.0]).clamped);
        assert!(t.lookup(&[0.0, -1e-9]).clamped);
        assert!(t.lookup(&[f64::NAN, 0.0]).value.is_nan());
        assert!(t.lookup(&[1.0]).clamped);
    }

    #[test]
    fn single_point_axis_is_constant_and_never_clamps() {
        let t = GridTable::from_points(vec![vec![5.0], vec![0.0, 1.0]], vec![2.0, 4.0]).unwrap();
        let l = t.lookup(&[-100.0, 0.25]);
        assert_eq!(l.value, 2.5);
        assert!(!l.clamped);
        let c = Curve::constant(-3.0).unwrap();
        assert_eq!(c.lookup(1e6), Lookup::exact(-3.0));
    }

    #[test]
    fn loss_map_matches_gear_exactly() {
        let ax = |p: Vec<f64>| Axis::new(p).unwrap();
        let map = LossMap::from_fn(
            &[3, 1],
            ax(vec![300.0, 350.0]),
            ax(vec![0.0, 100.0]),
            ax(vec![-100.0, 100.0]),
            |g, _, w, t| g as f64 + 0.01 * w + 0.02 * t.abs(),
        )
        .unwrap();
        assert_eq!(map.gears().collect::<Vec<_>>(), vec![1, 3]);
        // gear 3 at ω = 50, τ = 100: 3 + 0.5 + 2 = 5.5.
        let l = map.lookup(3, 320.0, 50.0, 100.0).unwrap();
        assert!((l.value - 5.5).abs() < 1e-12);
        assert_eq!(
            map.lookup(2, 320.0, 50.0, 0.0),
            Err(UnknownGear { gear: 2 })
        );
        // From any position hint: the same table, and the hint moves to the gear's position.
        for start in [0, 1, 7] {
            let mut hint = start;
            assert!(std::ptr::eq(
                map.table_from(3, &mut hint).unwrap(),
                map.table(3).unwrap()
            ));
            assert_eq!(hint, 1);
            assert!(std::ptr::eq(
                map.table_from(1, &mut hint).unwrap(),
                map.table(1).unwrap()
            ));
            assert_eq!(hint, 0);
            assert_eq!(map.table_from(2, &mut hint), Err(UnknownGear { gear: 2 }));
        }
        assert!(LossMap::new(vec![]).is_err());
    }

    fn axis_strategy() -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(0.1f64..10.0, 2..5).prop_flat_map(|steps| {
            (-50.0f64..50.0).prop_map(move |start| {
                let mut p = vec![start];
                for s in &steps {
                    let last = *p.last().unwrap();
                    p.push(last + s);
                }
                p
            })
        })
    }

    fn table_strategy() -> impl Strategy<Value = GridTable> {
        (axis_strategy(), axis_strategy()).prop_flat_map(|(a, b)| {
            let n = a.len() * b.len();
            prop::collection::vec(-100.0f64..100.0, n)
                .prop_map(move |v| GridTable::from_points(vec![a.clone(), b.clone()], v).unwrap())
        })
    }

    /// 1 to 4 points per axis (a one-point axis is "independent of this variable").
    fn short_axis() -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(0.1f64..10.0, 0..4).prop_flat_map(|steps| {
            (-50.0f64..50.0).prop_map(move |start| {
                let mut p = vec![start];
                for s in &steps {
                    let last = *p.last().unwrap();
                    p.push(last + s);
                }
                p
            })
        })
    }

    fn table_3d() -> impl Strategy<Value = GridTable> {
        (short_axis(), short_axis(), short_axis()).prop_flat_map(|(a, b, c)| {
            let n = a.len() * b.len() * c.len();
            prop::collection::vec(-100.0f64..100.0, n).prop_map(move |v| {
                GridTable::from_points(vec![a.clone(), b.clone(), c.clone()], v).unwrap()
            })
        })
    }

    /// A coordinate inside, outside or at the ends of the range, or NaN.
    fn coordinate() -> impl Strategy<Value = f64> {
        prop_oneof![
            8 => -80.0f64..80.0,
            1 => Just(f64::NAN),
            1 => Just(-50.0),
        ]
    }

    fn same(a: Lookup, b: Lookup) -> bool {
        a.clamped == b.clamped && a.value.to_bits() == b.value.to_bits()
    }

    #[test]
    fn three_d_hand_calculation() {
        // v(x, y, z) = x + 10·y + 100·z on {0, 1}³ is trilinear, so the interpolation
        // reproduces it: at (0.25, 0.5, 0.75): 0.25 + 5 + 75 = 80.25.
        let t = GridTable::from_fn(
            vec![
                Axis::new(vec![0.0, 1.0]).unwrap(),
                Axis::new(vec![0.0, 1.0]).unwrap(),
                Axis::new(vec![0.0, 1.0]).unwrap(),
            ],
            |c| c[0] + 10.0 * c[1] + 100.0 * c[2],
        )
        .unwrap();
        let l = t.lookup(&[0.25, 0.5, 0.75]);
        assert!((l.value - 80.25).abs() < 1e-12 && !l.clamped, "{l:?}");
        let f = t.fix_leading(0.25, 0.5);
        assert_eq!(f.lookup(0.75), l);
        // Clamped in the last axis only (z → 1): 0.25 + 5 + 100.
        let l = f.lookup(3.0);
        assert!((l.value - 105.25).abs() < 1e-12 && l.clamped, "{l:?}");
        // Clamped in a leading axis (x → 0), the flag carries into every lookup.
        let f = t.fix_leading(-1.0, 0.5);
        let l = f.lookup(0.0);
        assert!((l.value - 5.0).abs() < 1e-12 && l.clamped, "{l:?}");
        // Not a 3-D table.
        let c = Curve::new(vec![0.0, 1.0], vec![0.0, 1.0]).unwrap();
        let l = c.table.fix_leading(0.0, 0.0).lookup(0.5);
        assert!(l.value.is_nan() && l.clamped);
        let l = c.table.slice(0.0, 0.0, &CellHints::default()).lookup(0.5);
        assert!(l.value.is_nan() && l.clamped);
        // A slice: 0.25 + 5 + 100·z, in the same cell and after a clamp.
        let mut s = t.slice(0.25, 0.5, &CellHints::default());
        assert!((s.lookup(0.75).value - 80.25).abs() < 1e-12);
        assert!((s.lookup(0.5).value - 55.25).abs() < 1e-12);
        let l = s.lookup(-2.0);
        assert!((l.value - 5.25).abs() < 1e-12 && l.clamped, "{l:?}");
    }

    proptest! {
        #[test]
        fn three_d_lookups_equal_the_n_d_lookup_bit_for_bit(
            t in table_3d(), x0 in coordinate(), x1 in coordinate(),
            x2 in prop::collection::vec(coordinate(), 1..5),
        ) {
            let fixed = t.fix_leading(x0, x1);
            for &z in &x2 {
                let reference = t.lookup_nd(&[x0, x1, z]);
                prop_assert!(same(t.lookup(&[x0, x1, z]), reference));
                prop_assert!(same(fixed.lookup(z), reference));
            }
        }

        /// Slices from any hints, over a run of samples that carry their hints on, give the
        /// n-D lookup's values and flags bit for bit.
        #[test]
        fn slices_equal_the_n_d_lookup_bit_for_bit(
            t in table_3d(),
            start in prop::array::uniform3(0usize..8),
            samples in prop::collection::vec(
                (coordinate(), coordinate(), prop::collection::vec(coordinate(), 1..6)),
                1..6,
            ),
        ) {
            let mut hints = CellHints { cells: start, gear: 0 };
            for (x0, x1, x2) in &samples {
                let mut slice = t.slice(*x0, *x1, &hints);
                for &z in x2 {
                    let reference = t.lookup_nd(&[*x0, *x1, z]);
                    prop_assert!(same(slice.lookup(z), reference));
                }
                hints = slice.hints();
            }
        }

        #[test]
        fn curve_lookup_from_equals_the_n_d_lookup_bit_for_bit(
            x in short_axis(), hint in 0usize..8, q in prop::collection::vec(coordinate(), 1..6),
        ) {
            let y: Vec<f64> = x.iter().map(|v| v * v - 3.0).collect();
            let c = Curve::new(x, y).unwrap();
            let mut h = hint;
            for &v in &q {
                prop_assert!(same(c.lookup_from(v, &mut h), c.table.lookup_nd(&[v])));
            }
        }

        #[test]
        fn one_d_lookup_equals_the_n_d_lookup_bit_for_bit(x in short_axis(), q in coordinate()) {
            let y: Vec<f64> = x.iter().map(|v| v * v - 3.0).collect();
            let t = GridTable::from_points(vec![x], y).unwrap();
            prop_assert!(same(t.lookup(&[q]), t.lookup_nd(&[q])));
        }

        #[test]
        fn interpolation_reproduces_grid_points(t in table_strategy()) {
            let a = t.axes()[0].points().to_vec();
            let b = t.axes()[1].points().to_vec();
            for (i, &x) in a.iter().enumerate() {
                for (j, &y) in b.iter().enumerate() {
                    let l = t.lookup(&[x, y]);
                    prop_assert_eq!(l.value, t.values()[i * b.len() + j]);
                    prop_assert!(!l.clamped);
                }
            }
        }

        #[test]
        fn interpolation_is_linear_between_grid_points(
            t in table_strategy(), s in 0.0f64..1.0, i in 0usize..10, j in 0usize..10,
        ) {
            // Along an edge of a cell (second coordinate on a grid line) the value is the
            // straight line between the two grid values.
            let a = t.axes()[0].points().to_vec();
            let b = t.axes()[1].points().to_vec();
            let i = i % (a.len() - 1);
            let j = j % b.len();
            let x = a[i] + s * (a[i + 1] - a[i]);
            let v0 = t.values()[i * b.len() + j];
            let v1 = t.values()[(i + 1) * b.len() + j];
            let expected = v0 + (x - a[i]) / (a[i + 1] - a[i]) * (v1 - v0);
            let l = t.lookup(&[x, b[j]]);
            prop_assert!((l.value - expected).abs() < 1e-9 * (1.0 + expected.abs()));
            prop_assert!(!l.clamped);
        }

        #[test]
        fn clamped_lookup_stays_in_value_range(t in table_strategy(), x in -200.0f64..200.0, y in -200.0f64..200.0) {
            let (lo, hi) = t.value_range();
            let l = t.lookup(&[x, y]);
            prop_assert!(l.value >= lo - 1e-9 && l.value <= hi + 1e-9);
        }
    }
}
