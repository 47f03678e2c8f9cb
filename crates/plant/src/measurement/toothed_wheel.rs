//! A toothed-wheel speed sensor with period measurement.
//!
//! # Edges
//!
//! A wheel of `N` teeth has its edges at the shaft angles `i·p`, `p = 2π/N`, `i` an integer
//! (the caller passes the shaft's accumulated angle). Between two updates the angle is taken
//! as linear in time, so an edge at `i·p` between `(t_a, θ_a)` and `(t_b, θ_b)` happens at
//! `t_a + (i·p − θ_a)/(θ_b − θ_a)·(t_b − t_a)`. A capture timer of resolution `r` records it
//! as `r·⌊t/r⌋` (`r = 0`: exactly). An update at the time of the last one moves the angle
//! without edges (no time has passed to place them in).
//!
//! # Speed
//!
//! Period measurement: at each edge the speed becomes `±p/(t_e − t_{e−1})` from the recorded
//! times of the last two edges (the sign is the direction of the last edge: a
//! direction-sensing sensor), so the reading is the mean speed over the last tooth and lags a
//! ramp by about half a tooth period at the edge, plus the hold until the next edge. Between
//! edges the reading is held, but never above what the time since the last edge allows:
//! `|reading| ≤ p/(t − t_e)` (no edge for longer than the last period means the shaft has
//! slowed down), and 0 once no edge has come for the timeout (standstill). A timer
//! resolution coarser than a tooth period reads one tooth per timer tick.
//!
//! The sensor starts with a history: [`ToothedWheel::new`] takes the start speed and places
//! the last two edges as if the shaft had turned at it (speed 0: no edges yet, reading 0).

use super::{check_update_time, time_tolerance_s};
use crate::{PlantError, check};

/// Parameters of a [`ToothedWheel`]. `Default` is the demo car's crank wheel.
#[derive(Debug, Clone, PartialEq)]
pub struct ToothedWheelParams {
    /// Teeth per revolution `N` (60 on the crank, 48 on the turbine and the output).
    pub teeth: u32,
    /// Capture timer resolution `r` \[s\]; 0 = exact edge times.
    pub timer_resolution_s: f64,
    /// Time without an edge after which the reading is 0 \[s\].
    pub timeout_s: f64,
}

impl Default for ToothedWheelParams {
    fn default() -> Self {
        Self {
            teeth: 60,
            timer_resolution_s: 1e-6,
            timeout_s: 0.2,
        }
    }
}

impl ToothedWheelParams {
    pub fn validate(&self) -> Result<(), PlantError> {
        check("toothed wheel teeth", f64::from(self.teeth), ">= 1", |v| {
            v >= 1.0
        })?;
        check(
            "toothed wheel timer resolution",
            self.timer_resolution_s,
            ">= 0 s",
            |v| v >= 0.0,
        )?;
        check("toothed wheel timeout", self.timeout_s, "> 0 s", |v| {
            v > 0.0
        })
    }

    /// The tooth pitch `p` \[rad\].
    pub fn pitch_rad(&self) -> f64 {
        2.0 * std::f64::consts::PI / f64::from(self.teeth)
    }

    /// The capture timer's record of an edge at `t_s`.
    fn captured_s(&self, t_s: f64) -> f64 {
        let r = self.timer_resolution_s;
        if r > 0.0 { (t_s / r).floor() * r } else { t_s }
    }
}

/// Everything of a [`ToothedWheel`] that evolves in time, for saving and restoring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToothedWheelState {
    /// The last update's time \[s\] and shaft angle \[rad\].
    pub time_s: f64,
    pub angle_rad: f64,
    /// Recorded times of the last and the previous edge \[s\].
    pub last_edge_s: Option<f64>,
    pub previous_edge_s: Option<f64>,
    /// The speed of the last period measurement [rad/s].
    pub measured_rad_s: f64,
    /// The reading at the last update [rad/s].
    pub reading_rad_s: f64,
}

/// A toothed-wheel speed sensor; see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct ToothedWheel {
    params: ToothedWheelParams,
    state: ToothedWheelState,
}

impl ToothedWheel {
    /// A sensor at `start_time_s` on a shaft at `angle_rad` that has turned at `speed_rad_s`.
    pub fn new(
        params: ToothedWheelParams,
        start_time_s: f64,
        angle_rad: f64,
        speed_rad_s: f64,
    ) -> Result<Self, PlantError> {
        params.validate()?;
        check("toothed wheel start time", start_time_s, "finite", |_| true)?;
        check("toothed wheel start angle", angle_rad, "finite", |_| true)?;
        check("toothed wheel start speed", speed_rad_s, "finite", |_| true)?;
        let p = params.pitch_rad();
        let mut state = ToothedWheelState {
            time_s: start_time_s,
            angle_rad,
            last_edge_s: None,
            previous_edge_s: None,
            measured_rad_s: 0.0,
            reading_rad_s: 0.0,
        };
        if speed_rad_s != 0.0 {
            // The last edge passed: below the angle turning forwards, above it backwards.
            let edge_angle = if speed_rad_s > 0.0 {
                (angle_rad / p).floor() * p
            } else {
                (angle_rad / p).ceil() * p
            };
            let last = start_time_s - (angle_rad - edge_angle) / speed_rad_s;
            let previous = last - p / speed_rad_s.abs();
            state.last_edge_s = Some(params.captured_s(last));
            state.previous_edge_s = Some(params.captured_s(previous));
        }
        let mut wheel = Self { params, state };
        wheel.state.measured_rad_s = wheel.period_speed_rad_s(speed_rad_s >= 0.0);
        wheel.state.reading_rad_s = wheel.bounded_reading_rad_s(start_time_s);
        Ok(wheel)
    }

    pub fn params(&self) -> &ToothedWheelParams {
        &self.params
    }

    /// The speed reading at the last update [rad/s].
    pub fn value(&self) -> f64 {
        self.state.reading_rad_s
    }

    /// The shaft angle (accumulated, rad) at `t_s`.
    pub fn update(&mut self, t_s: f64, angle_rad: f64) -> Result<(), PlantError> {
        check_update_time("toothed wheel update time", Some(self.state.time_s), t_s)?;
        check("toothed wheel angle", angle_rad, "finite", |_| true)?;
        let p = self.params.pitch_rad();
        let (t_a, theta_a) = (self.state.time_s, self.state.angle_rad);
        let (i_a, i_b) = ((theta_a / p).floor(), (angle_rad / p).floor());
        if i_b != i_a && t_s > t_a {
            let forward = i_b > i_a;
            // The last two edges crossed in this update: forwards (i_a, i_b], backwards
            // (i_b, i_a] crossed downwards.
            let (last_i, step) = if forward {
                (i_b, -1.0)
            } else {
                (i_b + 1.0, 1.0)
            };
            let crossings = (i_b - i_a).abs();
            let at = |i: f64| t_a + (i * p - theta_a) / (angle_rad - theta_a) * (t_s - t_a);
            let last = self.params.captured_s(at(last_i));
            let previous = if crossings >= 2.0 {
                Some(self.params.captured_s(at(last_i + step)))
            } else {
                self.state.last_edge_s
            };
            self.state.previous_edge_s = previous;
            self.state.last_edge_s = Some(last);
            self.state.measured_rad_s = self.period_speed_rad_s(forward);
        }
        self.state.time_s = t_s;
        self.state.angle_rad = angle_rad;
        self.state.reading_rad_s = self.bounded_reading_rad_s(t_s);
        Ok(())
    }

    /// `±p/(t_e − t_{e−1})` from the last two recorded edges; 0 with fewer than two.
    fn period_speed_rad_s(&self, forward: bool) -> f64 {
        let (Some(last), Some(previous)) = (self.state.last_edge_s, self.state.previous_edge_s)
        else {
            return 0.0;
        };
        let period = (last - previous).max(self.params.timer_resolution_s);
        if period <= 0.0 {
            return 0.0;
        }
        let speed = self.params.pitch_rad() / period;
        if forward { speed } else { -speed }
    }

    /// The held measurement limited by the time since the last edge, 0 after the timeout.
    fn bounded_reading_rad_s(&self, t_s: f64) -> f64 {
        let Some(last) = self.state.last_edge_s else {
            return 0.0;
        };
        let elapsed = t_s - last;
        if elapsed >= self.params.timeout_s {
            return 0.0;
        }
        let measured = self.state.measured_rad_s;
        if elapsed <= time_tolerance_s(t_s) {
            return measured;
        }
        let bound = self.params.pitch_rad() / elapsed;
        measured.signum() * measured.abs().min(bound)
    }

    /// Everything that evolves in time.
    pub fn snapshot(&self) -> ToothedWheelState {
        self.state
    }

    /// A sensor with `params` in the state `state`.
    pub fn from_snapshot(
        params: ToothedWheelParams,
        state: &ToothedWheelState,
    ) -> Result<Self, PlantError> {
        params.validate()?;
        Ok(Self {
            params,
            state: *state,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn constant_speed_is_read_within_the_timer_quantization() {
        // 60 teeth at 3000 rpm: a tooth period of 333.3 µs, a 1 µs timer: the period is read
        // to ±1 µs, the speed to ±ω·r/(T − r) = ±0.3 %.
        let params = ToothedWheelParams::default();
        let omega = 3000.0 * PI / 30.0;
        let period = params.pitch_rad() / omega;
        let bound = omega * 1e-6 / (period - 1e-6);
        let mut w = ToothedWheel::new(params, 0.0, 0.1, omega).unwrap();
        let mut worst: f64 = 0.0;
        let mut distinct = Vec::new();
        for k in 1..=20_000 {
            let t = k as f64 * 5e-5;
            w.update(t, 0.1 + omega * t).unwrap();
            worst = worst.max((w.value() - omega).abs());
            let measured = w.snapshot().measured_rad_s;
            if !distinct.contains(&measured) {
                distinct.push(measured);
            }
        }
        assert!(worst <= bound * (1.0 + 1e-9), "{worst} > {bound}");
        // The quantization shows: more than one period reading, each a pitch over whole
        // microseconds.
        assert!(distinct.len() >= 2, "{distinct:?}");
        for v in distinct {
            let ticks = PI / 30.0 / v / 1e-6;
            assert!((ticks - ticks.round()).abs() < 1e-3, "{v}");
        }
    }

    #[test]
    fn a_ramp_lags_by_half_a_tooth_period_at_the_edges() {
        // 48 teeth, exact timer; ω = 100 + 2000·t rad/s from t = 0. At an edge the reading is
        // the mean speed over the last tooth, i.e. ω at the middle of the last period.
        let params = ToothedWheelParams {
            teeth: 48,
            timer_resolution_s: 0.0,
            timeout_s: 0.2,
        };
        let p = params.pitch_rad();
        let mut w = ToothedWheel::new(params, 0.0, 0.0, 100.0).unwrap();
        let theta = |t: f64| 100.0 * t + 1000.0 * t * t;
        let dt = 1e-6;
        let mut last = w.value();
        let mut checked = 0;
        for k in 1..=100_000 {
            let t = k as f64 * dt;
            w.update(t, theta(t)).unwrap();
            let v = w.value();
            if v != last && checked < 200 && t > 0.01 {
                // The measured period is p/v; the reading is ω half of it before the edge.
                let omega = 100.0 + 2000.0 * t;
                let lag = (omega - v) / 2000.0;
                assert!((lag / (0.5 * p / v) - 1.0).abs() < 0.01, "{t}: lag {lag}");
                checked += 1;
            }
            last = v;
        }
        assert!(checked > 100, "{checked}");
    }

    #[test]
    fn standstill_decays_to_zero_after_the_timeout() {
        let params = ToothedWheelParams {
            teeth: 60,
            timer_resolution_s: 0.0,
            timeout_s: 0.2,
        };
        let p = params.pitch_rad();
        // 10 rad/s (a tooth every 10.5 ms), then the shaft stops at t = 0.1 s.
        let mut w = ToothedWheel::new(params, 0.0, 0.0, 10.0).unwrap();
        let mut readings = Vec::new();
        for k in 1..=5000 {
            let t = k as f64 * 1e-4;
            w.update(t, 10.0 * t.min(0.1)).unwrap();
            readings.push((t, w.value()));
        }
        // The shaft stops at 1 rad: the last edge is edge 9 (0.942 rad) at 0.0942 s.
        let last_edge = 9.0 * p / 10.0;
        for &(t, v) in &readings {
            if t > last_edge + p / 10.0 + 1e-3 && t < last_edge + 0.2 - 1e-3 {
                // Limited by the time since the last edge.
                assert!((v - p / (t - last_edge)).abs() < 1e-6, "{t}: {v}");
            }
            if t >= last_edge + 0.2 + 1e-3 {
                assert_eq!(v, 0.0, "{t}");
            }
        }
    }

    #[test]
    fn many_edges_in_one_update_and_reverse_rotation() {
        let params = ToothedWheelParams {
            teeth: 4,
            timer_resolution_s: 0.0,
            timeout_s: 1.0,
        };
        let mut w = ToothedWheel::new(params.clone(), 0.0, 0.0, 0.0).unwrap();
        assert_eq!(w.value(), 0.0);
        // 3.5 teeth in one update at 2π rad/s: the last two edges 0.25 s apart.
        w.update(0.875, 2.0 * PI * 0.875).unwrap();
        assert!((w.value() - 2.0 * PI).abs() < 1e-9, "{}", w.value());
        let mut back = ToothedWheel::new(params, 0.0, 0.1, -PI).unwrap();
        assert!((back.value() + PI).abs() < 1e-9);
        back.update(1.0, 0.1 - PI).unwrap();
        assert!((back.value() + PI).abs() < 1e-9, "{}", back.value());
    }

    #[test]
    fn snapshot_restores_the_future() {
        let mut a = ToothedWheel::new(ToothedWheelParams::default(), 0.0, 0.0, 50.0).unwrap();
        let theta = |t: f64| 50.0 * t + 30.0 * t * t;
        for k in 1..100 {
            a.update(k as f64 * 1e-3, theta(k as f64 * 1e-3)).unwrap();
        }
        let mut b = ToothedWheel::from_snapshot(a.params().clone(), &a.snapshot()).unwrap();
        for k in 100..300 {
            let t = k as f64 * 1e-3;
            a.update(t, theta(t)).unwrap();
            b.update(t, theta(t)).unwrap();
            assert_eq!(a.value().to_bits(), b.value().to_bits());
        }
        assert!(a.update(0.0, 0.0).is_err());
    }
}
