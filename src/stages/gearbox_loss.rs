//! Stage 4: gearbox loss, inverted by fixed-point iteration (thesis Fig. 14).
//!
//! The loss table `L_g(ω_in, τ_in, gear, θ_oil)` is referred to the gearbox input and indexed
//! by the *input* torque, but only the output side is known: the mesh torque before losses
//! is `b = τ_o / i_g`. The input torque solves `τ = b + L(τ)`:
//!
//! ```text
//! τ⁽⁰⁾ = b,   L⁽ᵏ⁾ = L(τ⁽ᵏ⁾),   τ⁽ᵏ⁺¹⁾ = b + L⁽ᵏ⁾,
//! stop at the first k ≥ 1 with |L⁽ᵏ⁾ − L⁽ᵏ⁻¹⁾| < tol (converged), or at k = k_max.
//! ```
//!
//! The result is `τ = τ⁽ᵏ⁺¹⁾ = b + L⁽ᵏ⁾` with `k` the stopping index. **Iterations used** is
//! that `k`: the number of loss re-evaluations after the initial lookup `L⁽⁰⁾` (so the table
//! is looked up `k + 1` times; a loss that does not depend on torque converges with `k = 1`).
//! When the loop stops at `k_max` without meeting the tolerance, the equation
//! `g(τ) = τ − b − L(τ) = 0` is solved instead by bisection on a bracket found by doubling
//! a window around `b + L⁽⁰⁾` (deterministic; since a clamped table is bounded, `g` changes
//! sign on a wide enough window), until `|g| < tol/2` or the bracket cannot shrink further;
//! the result then reports `fallback = true` and `iterations = k_max`.
//!
//! Losses are positive numbers the engine side supplies, also when coasting (`b < 0`), so
//! the input torque is `b` plus the loss in both cases. The tables cover negative torques.
//!
//! [`invert_loss`] takes the loss as a closure `τ ↦ Lookup`, so stage 7 (oil pump) reuses it.

use crate::params::LossIteration;
use crate::table::{CellHints, Lookup, LossMap, UnknownGear};

/// The gearbox input-side torque before gearbox inertia (the "mesh" torque) [N·m]:
/// inverts `L_g` of `gear` at turbine speed and oil temperature with `b = τ_o / i_g`.
pub fn gearbox_mesh_torque(
    output_torque_nm: f64,
    gear_ratio: f64,
    map: &LossMap,
    gear: i32,
    oil_temperature_k: f64,
    turbine_speed_rad_s: f64,
    settings: &LossIteration,
) -> Result<Inversion, UnknownGear> {
    gearbox_mesh_torque_from(
        output_torque_nm,
        gear_ratio,
        map,
        gear,
        oil_temperature_k,
        turbine_speed_rad_s,
        settings,
        &mut CellHints::default(),
    )
}

/// [`gearbox_mesh_torque`] with the table searches started from the cells of the previous
/// sample (`hints`, updated): the same result for any hints.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn gearbox_mesh_torque_from(
    output_torque_nm: f64,
    gear_ratio: f64,
    map: &LossMap,
    gear: i32,
    oil_temperature_k: f64,
    turbine_speed_rad_s: f64,
    settings: &LossIteration,
    hints: &mut CellHints,
) -> Result<Inversion, UnknownGear> {
    // Temperature and speed are fixed during the inversion: locate them once; the torque
    // cell is searched from the previous one and its two break-point values kept.
    let mut slice = map.table_from(gear, hints.gear_mut())?.slice(
        oil_temperature_k,
        turbine_speed_rad_s,
        hints,
    );
    let result = invert_loss(output_torque_nm / gear_ratio, settings, |t| slice.lookup(t));
    *hints = hints.with_cells_of(&slice);
    Ok(result)
}

/// The outcome of a loss inversion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inversion {
    /// The input-side torque `τ` [N·m] with `τ ≈ b + L(τ)`.
    pub torque_nm: f64,
    /// The loss `L` [N·m] that was added (`torque_nm − b`).
    pub loss_nm: f64,
    /// Fixed-point iterations used (see the module documentation).
    pub iterations: u32,
    /// `true` when the fixed-point loop met the tolerance.
    pub converged: bool,
    /// `true` when the bracketed solve was used instead.
    pub fallback: bool,
    /// The clamp flag of the lookup whose loss is in the result.
    pub clamped: bool,
}

/// Most bracket doublings and bisection steps of the fallback.
const MAX_BRACKET_DOUBLINGS: u32 = 64;
const MAX_BISECTIONS: u32 = 200;

/// Solves `τ = base + L(τ)` as described in the module documentation.
///
/// `max_iterations = 0` skips the fixed-point loop and goes straight to the fallback.
#[inline(always)]
pub fn invert_loss(
    base_nm: f64,
    settings: &LossIteration,
    mut loss: impl FnMut(f64) -> Lookup,
) -> Inversion {
    let tol = settings.tolerance_nm;
    let mut previous = loss(base_nm);
    let mut k = 0;
    while k < settings.max_iterations {
        k += 1;
        let current = loss(base_nm + previous.value);
        let change = (current.value - previous.value).abs();
        previous = current;
        if change < tol {
            return Inversion {
                torque_nm: base_nm + current.value,
                loss_nm: current.value,
                iterations: k,
                converged: true,
                fallback: false,
                clamped: current.clamped,
            };
        }
    }
    let start = base_nm + loss(base_nm).value;
    let (torque, last) = bracketed_root(base_nm, start, tol, &mut loss);
    Inversion {
        torque_nm: torque,
        loss_nm: torque - base_nm,
        iterations: k,
        converged: false,
        fallback: true,
        clamped: last.clamped,
    }
}

/// Bisection on `g(τ) = τ − base − L(τ)`; returns `τ` and the lookup at it.
#[inline(never)]
#[cold]
fn bracketed_root(
    base: f64,
    start: f64,
    tol: f64,
    loss: &mut impl FnMut(f64) -> Lookup,
) -> (f64, Lookup) {
    if !start.is_finite() {
        return (start, loss(start));
    }
    let mut g = |t: f64| {
        let l = loss(t);
        (t - base - l.value, l)
    };
    let mut width = start.abs().max(1.0);
    let (mut lo, mut hi) = (start - width, start + width);
    let (mut g_lo, _) = g(lo);
    let (mut g_hi, _) = g(hi);
    let mut doublings = 0;
    while !(g_lo <= 0.0 && g_hi >= 0.0) && doublings < MAX_BRACKET_DOUBLINGS {
        width *= 2.0;
        lo = start - width;
        hi = start + width;
        g_lo = g(lo).0;
        g_hi = g(hi).0;
        doublings += 1;
    }
    let mut mid = 0.5 * (lo + hi);
    let (mut g_mid, mut at_mid) = g(mid);
    for _ in 0..MAX_BISECTIONS {
        if g_mid.abs() < 0.5 * tol {
            break;
        }
        if g_mid < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        let next = 0.5 * (lo + hi);
        if next == mid {
            break;
        }
        mid = next;
        (g_mid, at_mid) = g(mid);
    }
    (mid, at_mid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{Curve, GridTable};
    use proptest::prelude::*;

    fn settings(max_iterations: u32, tolerance_nm: f64) -> LossIteration {
        LossIteration {
            max_iterations,
            tolerance_nm,
        }
    }

    #[test]
    fn linear_loss_hand_calculation() {
        // L(τ) = 4 + 0.03·τ, b = 100.
        // L0 = L(100) = 7;          τ1 = 107
        // L1 = L(107) = 7.21;       |ΔL| = 0.21 ≥ 0.1
        // L2 = L(107.21) = 7.2163;  |ΔL| = 0.0063 < 0.1 → k = 2, τ = 107.2163
        let l = |t: f64| Lookup::exact(4.0 + 0.03 * t);
        let r = invert_loss(100.0, &settings(5, 0.1), l);
        assert_eq!(r.iterations, 2);
        assert!(r.converged && !r.fallback);
        assert!((r.torque_nm - 107.2163).abs() < 1e-12, "{r:?}");
        assert!((r.loss_nm - 7.2163).abs() < 1e-12);
        // Exact fixed point: τ = (100 + 4)/0.97 = 107.216494...
        let r = invert_loss(100.0, &settings(50, 1e-12), l);
        assert!((r.torque_nm - 104.0 / 0.97).abs() < 1e-10);
    }

    #[test]
    fn gearbox_stage_hand_calculation() {
        // Gear 3, i_g = 1.95, τ_o = 390 → b = 200. L_g = 3 + 0.02·τ (temperature and speed
        // independent). Fixed point: τ = 200 + 3 + 0.02τ → τ = 203/0.98 = 207.142857...
        use crate::table::Axis;
        let ax = |p: Vec<f64>| Axis::new(p).unwrap();
        let map = LossMap::from_fn(
            &[3],
            ax(vec![300.0, 360.0]),
            ax(vec![0.0, 700.0]),
            ax(vec![-500.0, 500.0]),
            |_, _, _, t| 3.0 + 0.02 * t,
        )
        .unwrap();
        let r =
            gearbox_mesh_torque(390.0, 1.95, &map, 3, 353.15, 250.0, &settings(50, 1e-12)).unwrap();
        assert!((r.torque_nm - 203.0 / 0.98).abs() < 1e-9, "{r:?}");
        assert_eq!(
            gearbox_mesh_torque(390.0, 1.95, &map, 4, 353.15, 250.0, &settings(5, 0.1)),
            Err(UnknownGear { gear: 4 })
        );
    }

    #[test]
    fn constant_loss_converges_in_one_iteration() {
        let r = invert_loss(-50.0, &settings(5, 0.1), |_| Lookup::exact(3.0));
        assert_eq!((r.iterations, r.converged, r.torque_nm), (1, true, -47.0));
    }

    #[test]
    fn coasting_loss_is_added() {
        // L(τ) = 3 + 0.02·|τ|, b = −100 (coasting). Fixed point on the τ < 0 branch:
        // τ = −100 + 3 − 0.02·τ → 1.02·τ = −97 → τ = −95.098039...
        let r = invert_loss(-100.0, &settings(50, 1e-12), |t| {
            Lookup::exact(3.0 + 0.02 * t.abs())
        });
        assert!((r.torque_nm - (-97.0 / 1.02)).abs() < 1e-10, "{r:?}");
        assert!(r.loss_nm > 0.0);
    }

    #[test]
    fn falls_back_when_fixed_point_oscillates() {
        // L(τ) = 10 − 1.5·τ: the fixed-point map has slope −1.5 and diverges.
        // τ = b + 10 − 1.5τ → τ = (b + 10)/2.5 = 20 for b = 40.
        let r = invert_loss(40.0, &settings(5, 1e-6), |t| Lookup::exact(10.0 - 1.5 * t));
        assert!(r.fallback && !r.converged);
        assert_eq!(r.iterations, 5);
        assert!((r.torque_nm - 20.0).abs() < 1e-6, "{r:?}");
        // Straight to the fallback with k_max = 0.
        let r = invert_loss(40.0, &settings(0, 1e-6), |t| Lookup::exact(10.0 - 1.5 * t));
        assert!(r.fallback && r.iterations == 0 && (r.torque_nm - 20.0).abs() < 1e-6);
    }

    #[test]
    fn reports_clamp_of_the_used_lookup() {
        let c = Curve::new(vec![0.0, 100.0], vec![2.0, 4.0]).unwrap();
        let r = invert_loss(500.0, &settings(5, 0.1), |t| c.lookup(t));
        assert!(r.clamped);
        assert_eq!(r.torque_nm, 504.0);
        let r = invert_loss(50.0, &settings(5, 0.1), |t| c.lookup(t));
        assert!(!r.clamped);
    }

    fn monotone_table() -> impl Strategy<Value = GridTable> {
        // Torque axis with 2..6 points, losses with slopes in (−0.9, 0.9) per segment and
        // monotone (all slopes of one sign), loss level 0..20 N·m.
        (
            prop::collection::vec(5.0f64..200.0, 1..6),
            -400.0f64..0.0,
            0.0f64..20.0,
            prop::bool::ANY,
            prop::collection::vec(0.0f64..0.9, 6),
        )
            .prop_map(|(steps, start, level, rising, slopes)| {
                let mut x = vec![start];
                for s in &steps {
                    let last = x[x.len() - 1];
                    x.push(last + s);
                }
                let mut y = vec![level];
                for i in 1..x.len() {
                    let s = if rising {
                        slopes[i - 1]
                    } else {
                        -slopes[i - 1]
                    };
                    y.push(y[i - 1] + s * (x[i] - x[i - 1]));
                }
                GridTable::from_points(vec![x], y).unwrap()
            })
    }

    proptest! {
        #[test]
        fn inversion_meets_tolerance(table in monotone_table(), base in -600.0f64..600.0, tol in 1e-9f64..0.5) {
            let r = invert_loss(base, &settings(5, tol), |t| table.lookup(&[t]));
            let residual = r.torque_nm - base - table.lookup(&[r.torque_nm]).value;
            prop_assert!(residual.abs() < tol, "residual {} with {:?}", residual, r);
        }
    }
}
