//! A CAN bus signal: sampled in frames, quantized, held, and visible after a transport delay.
//!
//! # Frames
//!
//! With the cycle `c`, the delay `d` and the first update at `t0`, frame `n = 0, 1, 2, …`
//! becomes visible at `a_n = t0 + n·c + j_n` and carries the physical value at its sampling
//! instant `s_n = a_n − d`, quantized: `q·round(x(s_n)/q)` (`round` half away from zero;
//! `q = 0`: no quantization). `x(s)` is the line between the two updates around `s` (an
//! update within `1e-9·max(1, |s|)` s of `s` gives its value exactly), and the first update's
//! value for `s` before it. `value()` is the newest frame visible at the last update's time
//! (a frame with `a_n` within the same tolerance counts as visible), and the first update's
//! value until the first frame arrives.
//!
//! The frame jitter `j_n` is uniform in `(−J, J]`, one draw per frame from the channel's own
//! [`GaussianNoise`] stream (`J < c/2`, so frames stay in order); `J = 0` draws nothing.
//!
//! So with `J = 0`, `q = 0` and updates every `c` seconds, `value()` after the update at
//! `t_k = t0 + k·c` is `x(t_k − d)`: a delay of `d`, and with `d = m·c` exactly the value of
//! the update `m` cycles earlier.
//!
//! # Cycle 0
//!
//! `c = 0` makes every update a frame sampled at the update's time (jitter must be 0): the
//! signal is the input delayed by `d` and held between updates.
//!
//! # Integer and Boolean signals
//!
//! [`CanDiscreteSignal`] carries gears and switches: the same frames, no quantization (the
//! resolution is ignored), and `x(s)` is the value of the update at or after `s` when `s` is
//! within the tolerance of it, else the value of the update before `s` (a discrete value
//! changes at some instant inside the sub-step; the earlier value is held until its end).

use super::{check_update_time, interpolate, time_tolerance_s};
use crate::noise::GaussianNoise;
use crate::{PlantError, check};
use std::collections::VecDeque;

/// Parameters of a CAN signal. `Default` is a torque signal of the demo car.
#[derive(Debug, Clone, PartialEq)]
pub struct CanParams {
    /// Frame cycle \[s\]; 0 = every update is a frame.
    pub cycle_s: f64,
    /// Half-width of the uniform frame jitter \[s\]; 0 = none.
    pub jitter_s: f64,
    /// Quantization step in the signal's unit; 0 = none.
    pub resolution: f64,
    /// Transport delay from sampling to visibility \[s\].
    pub delay_s: f64,
}

impl Default for CanParams {
    fn default() -> Self {
        Self::torque()
    }
}

impl CanParams {
    /// A torque signal: 10 ms cycle, ±1 ms jitter, 0.5 N·m resolution, 20 ms delay.
    pub fn torque() -> Self {
        Self {
            cycle_s: 0.01,
            jitter_s: 0.001,
            resolution: 0.5,
            delay_s: 0.02,
        }
    }

    /// A speed signal: as [`CanParams::torque`] with 0.25 rpm = π/120 rad/s resolution.
    pub fn speed() -> Self {
        Self {
            resolution: std::f64::consts::PI / 120.0,
            ..Self::torque()
        }
    }

    /// An oil temperature signal: 100 ms cycle, 1 K resolution, 20 ms delay.
    pub fn temperature() -> Self {
        Self {
            cycle_s: 0.1,
            resolution: 1.0,
            ..Self::torque()
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), PlantError> {
        check("CAN cycle", self.cycle_s, ">= 0 s", |v| v >= 0.0)?;
        check("CAN delay", self.delay_s, "0 <= d <= 10 s", |v| {
            (0.0..=10.0).contains(&v)
        })?;
        check("CAN resolution", self.resolution, ">= 0", |v| v >= 0.0)?;
        let cycle = self.cycle_s;
        check(
            "CAN jitter",
            self.jitter_s,
            ">= 0 and below half the cycle (0 with a 0 cycle)",
            |v| v == 0.0 || (v > 0.0 && 2.0 * v < cycle),
        )
    }

    /// The most frames in flight (sampled, not yet visible) at the end of an update.
    fn frames_in_flight(&self) -> usize {
        if self.cycle_s > 0.0 {
            ((self.delay_s + 2.0 * self.jitter_s) / self.cycle_s).ceil() as usize + 2
        } else {
            8
        }
    }
}

/// A value a CAN frame can carry: how it is sampled between two updates and quantized.
pub trait CanValue: Copy + PartialEq + std::fmt::Debug {
    /// The value at `time_s` between the updates `(t0, x0)` and `(t1, x1)`.
    fn sample(t0: f64, x0: Self, t1: f64, x1: Self, time_s: f64) -> Self;
    /// The value on the grid of `resolution` (0: unchanged).
    fn quantize(self, resolution: f64) -> Self;
}

impl CanValue for f64 {
    fn sample(t0: f64, x0: f64, t1: f64, x1: f64, time_s: f64) -> f64 {
        interpolate(t0, x0, t1, x1, time_s)
    }

    fn quantize(self, resolution: f64) -> f64 {
        if resolution > 0.0 {
            (self / resolution).round() * resolution
        } else {
            self
        }
    }
}

/// The discrete sampling rule: the later value only at the later update's instant.
fn sample_discrete<T: Copy>(x0: T, t1: f64, x1: T, time_s: f64) -> T {
    if (time_s - t1).abs() <= time_tolerance_s(time_s) {
        x1
    } else {
        x0
    }
}

impl CanValue for i32 {
    fn sample(_t0: f64, x0: i32, t1: f64, x1: i32, time_s: f64) -> i32 {
        sample_discrete(x0, t1, x1, time_s)
    }

    fn quantize(self, _resolution: f64) -> i32 {
        self
    }
}

impl CanValue for bool {
    fn sample(_t0: f64, x0: bool, t1: f64, x1: bool, time_s: f64) -> bool {
        sample_discrete(x0, t1, x1, time_s)
    }

    fn quantize(self, _resolution: f64) -> bool {
        self
    }
}

/// Everything of a CAN signal that evolves in time, for saving and restoring.
#[derive(Debug, Clone, PartialEq)]
pub struct CanState<T> {
    /// `(t0, t, x)`: the first update's time, the last update's time and value; `None` before
    /// the first update.
    pub last_update: Option<(f64, f64, T)>,
    /// The value shown.
    pub held: Option<T>,
    /// The number of the next frame to sample.
    pub next_frame: u64,
    /// Its jitter \[s\].
    pub next_jitter_s: f64,
    /// The jitter stream, as [`GaussianNoise::to_parts`] gives it.
    pub noise: (u64, Option<f64>),
    /// Frames sampled and not yet visible `(a_n, value)`, oldest first.
    pub in_flight: Vec<(f64, T)>,
}

/// A CAN signal carrying values of type `T`; see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct CanChannel<T: CanValue> {
    params: CanParams,
    /// `(t0, t, x)` of [`CanState::last_update`].
    last_update: Option<(f64, f64, T)>,
    held: Option<T>,
    next_frame: u64,
    next_jitter_s: f64,
    noise: GaussianNoise,
    in_flight: VecDeque<(f64, T)>,
}

/// A Real CAN signal (quantized).
pub type CanSignal = CanChannel<f64>;
/// An Integer or Boolean CAN signal (not quantized).
pub type CanDiscreteSignal<T> = CanChannel<T>;

impl<T: CanValue> CanChannel<T> {
    /// A signal with `params` whose jitter draws from `GaussianNoise::new(seed)`.
    pub fn new(params: CanParams, seed: u64) -> Result<Self, PlantError> {
        params.validate()?;
        let capacity = params.frames_in_flight();
        let mut signal = Self {
            params,
            last_update: None,
            held: None,
            next_frame: 0,
            next_jitter_s: 0.0,
            noise: GaussianNoise::new(seed),
            in_flight: VecDeque::with_capacity(capacity),
        };
        signal.next_jitter_s = signal.draw_jitter_s();
        Ok(signal)
    }

    pub fn params(&self) -> &CanParams {
        &self.params
    }

    /// The value shown at the last update (`None` before the first update).
    pub fn try_value(&self) -> Option<T> {
        self.held
    }

    /// The jitter of a new frame: uniform in `(−J, J]`, nothing drawn for `J = 0`.
    fn draw_jitter_s(&mut self) -> f64 {
        let half_width = self.params.jitter_s;
        if half_width > 0.0 {
            half_width * (2.0 * self.noise.next_uniform() - 1.0)
        } else {
            0.0
        }
    }

    /// The physical value `x` at `time_s` (the signal's last update).
    pub fn update(&mut self, time_s: f64, x: T) -> Result<(), PlantError> {
        let last_time = self.last_update.map(|(_, t, _)| t);
        check_update_time("CAN signal update time", last_time, time_s)?;
        let (t0, t_prev, x_prev) = self.last_update.unwrap_or((time_s, time_s, x));
        if self.held.is_none() {
            // Held before the first frame arrives: on the bus, so on its grid too.
            self.held = Some(x.quantize(self.params.resolution));
        }
        let tol = time_tolerance_s(time_s);
        // Frames sampled earlier and visible by now.
        while let Some(&(arrival_s, value)) = self.in_flight.front() {
            if arrival_s > time_s + tol {
                break;
            }
            self.held = Some(value);
            self.in_flight.pop_front();
        }
        if self.params.cycle_s > 0.0 {
            self.sample_frames(t0, (t_prev, x_prev), (time_s, x));
        } else {
            self.send(
                time_s + self.params.delay_s,
                x.quantize(self.params.resolution),
                time_s,
            );
        }
        self.last_update = Some((t0, time_s, x));
        Ok(())
    }

    /// Samples every frame whose instant `s_n` has been reached by the update `now`.
    fn sample_frames(&mut self, t0: f64, previous: (f64, T), now: (f64, T)) {
        let (t_prev, x_prev) = previous;
        let (time_s, x) = now;
        let tol = time_tolerance_s(time_s);
        loop {
            let arrival_s = t0 + self.next_frame as f64 * self.params.cycle_s + self.next_jitter_s;
            let sample_s = arrival_s - self.params.delay_s;
            if sample_s > time_s + tol {
                break;
            }
            let value = T::sample(t_prev, x_prev, time_s, x, sample_s.max(t_prev));
            self.send(arrival_s, value.quantize(self.params.resolution), time_s);
            self.next_frame += 1;
            self.next_jitter_s = self.draw_jitter_s();
        }
    }

    /// A frame visible from `arrival_s`: shown at once if that is not after `time_s`.
    fn send(&mut self, arrival_s: f64, value: T, time_s: f64) {
        if arrival_s <= time_s + time_tolerance_s(time_s) {
            self.in_flight.clear();
            self.held = Some(value);
        } else {
            self.in_flight.push_back((arrival_s, value));
        }
    }

    /// Everything that evolves in time.
    pub fn snapshot(&self) -> CanState<T> {
        CanState {
            last_update: self.last_update,
            held: self.held,
            next_frame: self.next_frame,
            next_jitter_s: self.next_jitter_s,
            noise: self.noise.to_parts(),
            in_flight: self.in_flight.iter().copied().collect(),
        }
    }

    /// A signal with `params` in the state `state`.
    pub fn from_snapshot(params: CanParams, state: &CanState<T>) -> Result<Self, PlantError> {
        params.validate()?;
        let capacity = params.frames_in_flight().max(state.in_flight.len());
        let mut in_flight = VecDeque::with_capacity(capacity);
        in_flight.extend(state.in_flight.iter().copied());
        Ok(Self {
            params,
            last_update: state.last_update,
            held: state.held,
            next_frame: state.next_frame,
            next_jitter_s: state.next_jitter_s,
            noise: GaussianNoise::from_parts(state.noise.0, state.noise.1),
            in_flight,
        })
    }
}

impl CanChannel<f64> {
    /// The value shown at the last update; NaN before the first update.
    pub fn value(&self) -> f64 {
        self.held.unwrap_or(f64::NAN)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ideal(cycle_s: f64, delay_s: f64) -> CanParams {
        CanParams {
            cycle_s,
            jitter_s: 0.0,
            resolution: 0.0,
            delay_s,
        }
    }

    /// Runs `signal` with updates every `dt` over `n` steps of `x(t)`; returns `(t, value)`.
    fn run(signal: &mut CanSignal, dt: f64, n: usize, x: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
        (0..=n)
            .map(|k| {
                let t = k as f64 * dt;
                signal.update(t, x(t)).unwrap();
                (t, signal.value())
            })
            .collect()
    }

    #[test]
    fn held_values_change_only_at_frame_times() {
        // Updates every 1 ms, frames every 10 ms, no delay: the value changes only at
        // t = 10 ms, 20 ms, … and then equals the input there.
        let mut s = CanSignal::new(ideal(0.01, 0.0), 1).unwrap();
        let out = run(&mut s, 0.001, 200, |t| 3.0 * t + 1.0);
        for pair in out.windows(2) {
            let (t, v) = pair[1];
            if v != pair[0].1 {
                let k = (t / 0.01).round();
                assert!((t - k * 0.01).abs() < 1e-12, "changed at {t}");
                assert!((v - (3.0 * t + 1.0)).abs() < 1e-12);
            }
        }
        let changes = out.windows(2).filter(|p| p[1].1 != p[0].1).count();
        assert_eq!(changes, 20);
    }

    #[test]
    fn quantization_error_is_at_most_half_the_resolution() {
        let params = CanParams {
            resolution: 0.5,
            ..ideal(0.001, 0.0)
        };
        let mut s = CanSignal::new(params, 1).unwrap();
        let x = |t: f64| 37.0 * (7.0 * t).sin() + 0.123;
        let mut max_error: f64 = 0.0;
        for (t, v) in run(&mut s, 0.001, 5000, x) {
            assert_eq!((v / 0.5).round() * 0.5, v, "on the grid");
            max_error = max_error.max((v - x(t)).abs());
        }
        assert!(max_error <= 0.25 + 1e-12, "{max_error}");
        assert!(max_error > 0.2, "the error fills the bound: {max_error}");
    }

    #[test]
    fn a_step_is_seen_after_the_delay() {
        // A step at 0.1005 s, frames every 10 ms, 25 ms delay, updates every 0.5 ms: the first
        // frame sampled after the step is the one sampled at 0.105 s, visible at 0.130 s.
        let mut s = CanSignal::new(ideal(0.01, 0.025), 1).unwrap();
        let out = run(&mut s, 0.0005, 600, |t| if t < 0.1005 { 0.0 } else { 1.0 });
        let first = out.iter().find(|(_, v)| *v != 0.0).unwrap();
        assert!((first.0 - 0.13).abs() < 1e-9, "{first:?}");
        assert_eq!(first.1, 1.0);
        // A ramp through the same signal: measured delay = the time shift of the values.
        let mut s = CanSignal::new(ideal(0.01, 0.025), 1).unwrap();
        for (t, v) in run(&mut s, 0.01, 100, |t| 2.0 * t) {
            if t >= 0.025 {
                assert!((v - 2.0 * (t - 0.025)).abs() < 1e-12, "{t}: {v}");
            }
        }
    }

    #[test]
    fn updates_at_the_cycle_give_the_delayed_interpolant() {
        // Updates every 10 ms, 15 ms delay: value(t_k) = x(t_k − 15 ms), halfway between the
        // updates k−2 and k−1 (x is piecewise linear between them).
        let xs = [1.0, 4.0, 2.0, 8.0, 5.0, 7.0];
        let mut s = CanSignal::new(ideal(0.01, 0.015), 1).unwrap();
        for (k, x) in xs.iter().enumerate() {
            let t = k as f64 * 0.01;
            s.update(t, *x).unwrap();
            let expected = if k < 2 {
                xs[0]
            } else {
                0.5 * (xs[k - 2] + xs[k - 1])
            };
            assert!((s.value() - expected).abs() < 1e-12, "{k}");
        }
    }

    #[test]
    fn jitter_moves_frames_within_its_bound_reproducibly() {
        let params = CanParams {
            jitter_s: 0.001,
            ..ideal(0.01, 0.0)
        };
        let changes = |seed| {
            let mut s = CanSignal::new(params.clone(), seed).unwrap();
            let out = run(&mut s, 1e-5, 100_000, |t| t);
            out.windows(2)
                .filter(|p| p[1].1 != p[0].1)
                .map(|p| p[1].0)
                .collect::<Vec<f64>>()
        };
        let a = changes(7);
        assert_eq!(a, changes(7));
        assert_ne!(a, changes(8));
        let mut max_jitter: f64 = 0.0;
        for t in &a {
            let j = t - (t / 0.01).round() * 0.01;
            assert!(j.abs() <= 0.001 + 1e-5, "{t}");
            max_jitter = max_jitter.max(j.abs());
        }
        assert!(max_jitter > 0.0008, "{max_jitter}");
        assert!((a.len() as i64 - 100).abs() <= 1, "{}", a.len());
    }

    #[test]
    fn discrete_signals_are_not_quantized_and_take_the_held_value() {
        let mut gear = CanDiscreteSignal::<i32>::new(
            CanParams {
                resolution: 0.5,
                ..ideal(0.01, 0.02)
            },
            1,
        )
        .unwrap();
        // Gear 3 until 0.0505 s, then 4; updates every 1 ms.
        let mut first_four = None;
        for k in 0..=200 {
            let t = k as f64 * 0.001;
            gear.update(t, if t < 0.0505 { 3 } else { 4 }).unwrap();
            if first_four.is_none() && gear.try_value() == Some(4) {
                first_four = Some(t);
            }
        }
        // Sampled at 0.06 s, visible at 0.08 s.
        assert!((first_four.unwrap() - 0.08).abs() < 1e-9);
        let mut lockup = CanDiscreteSignal::<bool>::new(ideal(0.0, 0.0), 1).unwrap();
        lockup.update(0.0, false).unwrap();
        lockup.update(0.001, true).unwrap();
        assert_eq!(lockup.try_value(), Some(true));
    }

    #[test]
    fn a_zero_cycle_delays_every_update() {
        let mut s = CanSignal::new(ideal(0.0, 0.003), 1).unwrap();
        let out = run(&mut s, 0.001, 20, |t| (t * 1000.0).round());
        for (k, (_, v)) in out.iter().enumerate() {
            assert_eq!(*v, k.saturating_sub(3) as f64, "{k}");
        }
    }

    #[test]
    fn snapshot_restores_the_future_and_bad_input_is_named() {
        let params = CanParams::torque();
        let mut a = CanSignal::new(params.clone(), 3).unwrap();
        run(&mut a, 0.001, 57, |t| 100.0 * t);
        let mut b = CanSignal::from_snapshot(params, &a.snapshot()).unwrap();
        for k in 58..300 {
            let t = k as f64 * 0.001;
            a.update(t, (50.0 * t).sin() * 30.0).unwrap();
            b.update(t, (50.0 * t).sin() * 30.0).unwrap();
            assert_eq!(a.value().to_bits(), b.value().to_bits());
        }
        assert_eq!(a, b);
        let before = a.clone();
        assert!(a.update(0.1, 1.0).is_err());
        assert_eq!(a, before);
        let bad = CanParams {
            jitter_s: 0.006,
            ..CanParams::torque()
        };
        match CanSignal::new(bad, 1) {
            Err(PlantError::Parameter { name, .. }) => assert_eq!(name, "CAN jitter"),
            other => panic!("{other:?}"),
        }
    }
}
