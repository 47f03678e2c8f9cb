//! A wheel-hub torque sensor as a data acquisition records it.
//!
//! # Signal path
//!
//! For the update at `t` with the physical torque `τ`, the wheel angle `θ` and the sensor
//! temperature `T`:
//!
//! 1. ripple (run-out and strain-gauge placement, once and twice per wheel revolution):
//!    `u = τ + Σ_i a_i·sin(k_i·θ + φ_i)`;
//! 2. bandwidth: a first-order low-pass `dy/dt = (u − y)/τ_f`, `τ_f = 1/(2π·f_c)`, discretized
//!    exactly for `u` linear between two updates (first-order hold): with `h` the time since
//!    the last update and `α = e^(−h/τ_f)`,
//!    `y ← α·y + (1 − α)·u_prev + (u − u_prev)·(1 − (τ_f/h)·(1 − α))`; `f_c = 0`: `y = u`;
//! 3. electronics: `z = (1 + g)·y + offset + c_T·(T − T_ref)` (gain error, offset, offset
//!    drift with the temperature around a reference temperature);
//! 4. data acquisition at `f_s`: at the sample instants `t0 + n/f_s` (`t0` the first update)
//!    the value `z` there (linear between updates) plus `σ·n`, one standard-normal draw `n`
//!    per sample from the sensor's own stream, is held until the next sample. `f_s = 0`
//!    samples at every update.
//!
//! The first update starts the filter settled (`y = u`) and takes the first sample.

use super::{check_update_time, interpolate, time_tolerance_s};
use crate::math::{exp_m1, sin};
use crate::noise::GaussianNoise;
use crate::{PlantError, check};

/// One ripple harmonic `amplitude·sin(order·θ_wheel + phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ripple {
    /// Per-revolution order `k` \[1\].
    pub order: f64,
    /// Amplitude `a` [N·m]; 0 = none.
    pub amplitude_nm: f64,
    /// Phase `φ` \[rad\].
    pub phase_rad: f64,
}

/// Parameters of a [`TorqueSensor`]. `Default` is a hub sensor of the demo car.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueSensorParams {
    /// Bandwidth (−3 dB) of the first-order filter \[Hz\]; 0 = none.
    pub bandwidth_hz: f64,
    /// Ripple harmonics; default 1 N·m once and 0.5 N·m twice per revolution.
    pub ripple: [Ripple; 2],
    /// Gain error `g` \[1\].
    pub gain_error: f64,
    /// Offset [N·m].
    pub offset_nm: f64,
    /// Offset drift `c_T` [N·m/K]; 0 = none.
    pub offset_drift_nm_per_k: f64,
    /// Reference temperature `T_ref` \[K\] of the offset drift.
    pub reference_temperature_k: f64,
    /// Standard deviation `σ` of the noise per sample [N·m]; 0 = none.
    pub noise_std_dev_nm: f64,
    /// Sampling rate `f_s` of the data acquisition \[Hz\]; 0 = every update.
    pub sample_rate_hz: f64,
}

impl Default for TorqueSensorParams {
    fn default() -> Self {
        Self {
            bandwidth_hz: 200.0,
            ripple: [
                Ripple {
                    order: 1.0,
                    amplitude_nm: 1.0,
                    phase_rad: 0.0,
                },
                Ripple {
                    order: 2.0,
                    amplitude_nm: 0.5,
                    phase_rad: 0.7,
                },
            ],
            gain_error: 0.0,
            offset_nm: 0.0,
            offset_drift_nm_per_k: 0.05,
            reference_temperature_k: 293.15,
            noise_std_dev_nm: 0.5,
            sample_rate_hz: 1000.0,
        }
    }
}

impl TorqueSensorParams {
    /// A sensor without any effect: `value()` is the torque of the last update.
    pub fn ideal() -> Self {
        let none = Ripple {
            order: 1.0,
            amplitude_nm: 0.0,
            phase_rad: 0.0,
        };
        Self {
            bandwidth_hz: 0.0,
            ripple: [none, none],
            gain_error: 0.0,
            offset_nm: 0.0,
            offset_drift_nm_per_k: 0.0,
            reference_temperature_k: 293.15,
            noise_std_dev_nm: 0.0,
            sample_rate_hz: 0.0,
        }
    }

    pub fn validate(&self) -> Result<(), PlantError> {
        check("sensor bandwidth", self.bandwidth_hz, ">= 0 Hz", |v| {
            v >= 0.0
        })?;
        for r in &self.ripple {
            check("sensor ripple order", r.order, "a finite number", |_| true)?;
            check("sensor ripple amplitude", r.amplitude_nm, "finite", |_| {
                true
            })?;
            check("sensor ripple phase", r.phase_rad, "finite", |_| true)?;
        }
        check("sensor gain error", self.gain_error, "> -1", |v| v > -1.0)?;
        check("sensor offset", self.offset_nm, "finite", |_| true)?;
        check(
            "sensor offset drift",
            self.offset_drift_nm_per_k,
            "finite",
            |_| true,
        )?;
        check(
            "sensor reference temperature",
            self.reference_temperature_k,
            "> 0 K",
            |v| v > 0.0,
        )?;
        check("sensor noise", self.noise_std_dev_nm, ">= 0", |v| v >= 0.0)?;
        check("sensor sample rate", self.sample_rate_hz, ">= 0 Hz", |v| {
            v >= 0.0
        })
    }
}

/// Everything of a [`TorqueSensor`] that evolves in time, for saving and restoring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueSensorState {
    /// `(t0, t)`: the first and the last update's time; `None` before the first update.
    pub times_s: Option<(f64, f64)>,
    /// The filter's input `u` and output `y` at the last update [N·m].
    pub filter_in_nm: f64,
    pub filter_out_nm: f64,
    /// `z` at the last update [N·m].
    pub electronics_nm: f64,
    /// The number of the next sample.
    pub next_sample: u64,
    /// The held sample [N·m].
    pub held_nm: f64,
    /// The noise stream, as [`GaussianNoise::to_parts`] gives it.
    pub noise: (u64, Option<f64>),
}

/// A wheel-hub torque sensor; see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueSensor {
    params: TorqueSensorParams,
    state: TorqueSensorState,
}

impl TorqueSensor {
    /// A sensor with `params` whose noise draws from `GaussianNoise::new(seed)`.
    pub fn new(params: TorqueSensorParams, seed: u64) -> Result<Self, PlantError> {
        params.validate()?;
        Ok(Self {
            params,
            state: TorqueSensorState {
                times_s: None,
                filter_in_nm: 0.0,
                filter_out_nm: 0.0,
                electronics_nm: 0.0,
                next_sample: 0,
                held_nm: f64::NAN,
                noise: GaussianNoise::new(seed).to_parts(),
            },
        })
    }

    pub fn params(&self) -> &TorqueSensorParams {
        &self.params
    }

    /// The sample held at the last update [N·m]; NaN before the first update.
    pub fn value(&self) -> f64 {
        self.state.held_nm
    }

    /// The physical torque, wheel angle and sensor temperature at `t_s`.
    pub fn update(
        &mut self,
        t_s: f64,
        torque_nm: f64,
        wheel_angle_rad: f64,
        temperature_k: f64,
    ) -> Result<(), PlantError> {
        let last = self.state.times_s.map(|(_, t)| t);
        check_update_time("torque sensor update time", last, t_s)?;
        let p = &self.params;
        let u = torque_nm
            + p.ripple
                .iter()
                .map(|r| r.amplitude_nm * sin(r.order * wheel_angle_rad + r.phase_rad))
                .sum::<f64>();
        let (t0, t_prev) = self.state.times_s.unwrap_or((t_s, t_s));
        let y = match self.state.times_s {
            None => u,
            Some(_) => self.filtered_nm(u, t_s - t_prev),
        };
        let z = (1.0 + p.gain_error) * y
            + p.offset_nm
            + p.offset_drift_nm_per_k * (temperature_k - p.reference_temperature_k);
        let z_prev = if self.state.times_s.is_some() {
            self.state.electronics_nm
        } else {
            z
        };
        self.sample((t0, t_prev, z_prev), (t_s, z));
        let s = &mut self.state;
        s.times_s = Some((t0, t_s));
        s.filter_in_nm = u;
        s.filter_out_nm = y;
        s.electronics_nm = z;
        Ok(())
    }

    /// The filter's output after `h` seconds of an input linear from the last one to `u`.
    fn filtered_nm(&self, u: f64, h: f64) -> f64 {
        let (u_prev, y_prev) = (self.state.filter_in_nm, self.state.filter_out_nm);
        if self.params.bandwidth_hz == 0.0 {
            return u;
        }
        if h <= 0.0 {
            return y_prev;
        }
        let tau = 1.0 / (2.0 * std::f64::consts::PI * self.params.bandwidth_hz);
        let one_minus_alpha = -exp_m1(-h / tau);
        let alpha = 1.0 - one_minus_alpha;
        alpha * y_prev + one_minus_alpha * u_prev + (u - u_prev) * (1.0 - tau / h * one_minus_alpha)
    }

    /// Takes the samples whose instants the update `now` has reached (all of them draw noise;
    /// the last one is held).
    fn sample(&mut self, previous: (f64, f64, f64), now: (f64, f64)) {
        let (t0, t_prev, z_prev) = previous;
        let (t_s, z) = now;
        let sigma = self.params.noise_std_dev_nm;
        let mut noise = GaussianNoise::from_parts(self.state.noise.0, self.state.noise.1);
        let draw = |noise: &mut GaussianNoise| {
            if sigma > 0.0 {
                sigma * noise.next_normal()
            } else {
                0.0
            }
        };
        if self.params.sample_rate_hz == 0.0 {
            self.state.held_nm = z + draw(&mut noise);
        } else {
            let period_s = 1.0 / self.params.sample_rate_hz;
            let tol = time_tolerance_s(t_s);
            loop {
                let instant_s = t0 + self.state.next_sample as f64 * period_s;
                if instant_s > t_s + tol {
                    break;
                }
                let value = interpolate(t_prev, z_prev, t_s, z, instant_s.max(t_prev));
                self.state.held_nm = value + draw(&mut noise);
                self.state.next_sample += 1;
            }
        }
        self.state.noise = noise.to_parts();
    }

    /// Everything that evolves in time.
    pub fn snapshot(&self) -> TorqueSensorState {
        self.state
    }

    /// A sensor with `params` in the state `state`.
    pub fn from_snapshot(
        params: TorqueSensorParams,
        state: &TorqueSensorState,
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

    fn filter_only(bandwidth_hz: f64) -> TorqueSensorParams {
        TorqueSensorParams {
            bandwidth_hz,
            ..TorqueSensorParams::ideal()
        }
    }

    #[test]
    fn step_response_is_the_analytic_exponential() {
        // 200 Hz: τ_f = 1/(400π) s. The input steps 0 → 100 N·m during the first 0.1 ms
        // sub-step (a ramp the first-order hold integrates exactly), then stays.
        let mut s = TorqueSensor::new(filter_only(200.0), 1).unwrap();
        let tau = 1.0 / (400.0 * PI);
        let h = 1e-4;
        s.update(0.0, 0.0, 0.0, 293.15).unwrap();
        for k in 1..=100 {
            let t = k as f64 * h;
            s.update(t, 100.0, 0.0, 293.15).unwrap();
            // Ramp over [0, h], then constant: y(t) = 100·(1 − (τ/h)(e^(h/τ) − 1)·e^(−t/τ)).
            let expected = 100.0 * (1.0 - tau / h * ((h / tau).exp() - 1.0) * (-t / tau).exp());
            assert!((s.value() - expected).abs() < 1e-9, "{t}: {}", s.value());
        }
        // At t = τ_f + h/2 the response is ≈ 63.2 % (the ramp's centre is the step time).
        let mut s = TorqueSensor::new(filter_only(200.0), 1).unwrap();
        s.update(0.0, 0.0, 0.0, 293.15).unwrap();
        let steps = 4000;
        let dt = tau / steps as f64;
        for k in 1..=steps {
            s.update(k as f64 * dt, 100.0, 0.0, 293.15).unwrap();
        }
        assert!((s.value() - 100.0 * (1.0 - (-1.0f64).exp())).abs() < 0.01);
    }

    #[test]
    fn the_filter_is_exact_for_a_ramp_whatever_the_step() {
        // u = 1000·t from a settled start at 0: y = 1000·(t − τ(1 − e^(−t/τ))).
        let tau = 1.0 / (2.0 * PI * 50.0);
        for h in [1e-4, 1e-3, 7e-3] {
            let mut s = TorqueSensor::new(filter_only(50.0), 1).unwrap();
            s.update(0.0, 0.0, 0.0, 293.15).unwrap();
            for k in 1..=50 {
                let t = k as f64 * h;
                s.update(t, 1000.0 * t, 0.0, 293.15).unwrap();
                let expected = 1000.0 * (t - tau * (1.0 - (-t / tau).exp()));
                assert!((s.value() - expected).abs() < 1e-9, "{h} {t}");
            }
        }
    }

    /// `|X(f)|·2/N` of `x` sampled every `dt`, by a direct DFT at the frequency `f`.
    fn dft_amplitude(x: &[f64], dt: f64, f: f64) -> f64 {
        let (mut re, mut im) = (0.0, 0.0);
        for (n, v) in x.iter().enumerate() {
            let phase = 2.0 * PI * f * n as f64 * dt;
            re += v * phase.cos();
            im -= v * phase.sin();
        }
        2.0 * (re * re + im * im).sqrt() / x.len() as f64
    }

    #[test]
    fn ripple_has_its_amplitude_at_its_orders() {
        // Wheel at 5 rev/s (≈ 36 km/h): ripple at 5 and 10 Hz, through the 200 Hz filter
        // (|H| = 1/√(1 + (f/f_c)²)); 1 kHz samples over 2 s = whole periods of both.
        let params = TorqueSensorParams {
            noise_std_dev_nm: 0.0,
            offset_drift_nm_per_k: 0.0,
            ..TorqueSensorParams::default()
        };
        let mut s = TorqueSensor::new(params, 1).unwrap();
        let omega = 2.0 * PI * 5.0;
        let dt = 1e-4;
        let mut samples = Vec::new();
        // Settle 0.1 s, then record the held 1 kHz samples.
        for k in 0..=21_000 {
            let t = k as f64 * dt;
            s.update(t, 300.0, omega * t, 293.15).unwrap();
            if k >= 1000 && k % 10 == 0 && samples.len() < 2000 {
                samples.push(s.value() - 300.0);
            }
        }
        let gain = |f: f64| 1.0 / (1.0 + (f / 200.0f64).powi(2)).sqrt();
        let a1 = dft_amplitude(&samples, 1e-3, 5.0);
        let a2 = dft_amplitude(&samples, 1e-3, 10.0);
        assert!((a1 - gain(5.0)).abs() < 1e-3, "{a1}");
        assert!((a2 - 0.5 * gain(10.0)).abs() < 1e-3, "{a2}");
        // Nothing at 7.5 Hz (between the orders).
        assert!(dft_amplitude(&samples, 1e-3, 7.5) < 1e-3);
    }

    #[test]
    fn noise_is_held_between_samples_with_its_deviation() {
        let params = TorqueSensorParams {
            noise_std_dev_nm: 0.5,
            sample_rate_hz: 1000.0,
            ..TorqueSensorParams::ideal()
        };
        let mut s = TorqueSensor::new(params, 5).unwrap();
        let mut values = Vec::new();
        for k in 0..=200_000 {
            let t = k as f64 * 2.5e-4;
            s.update(t, 10.0, 0.0, 293.15).unwrap();
            values.push(s.value());
        }
        // Four updates per sample: the value changes only at the 1 ms instants.
        for (k, pair) in values.windows(2).enumerate() {
            if (k + 1) % 4 != 0 {
                assert_eq!(pair[0], pair[1], "update {}", k + 1);
            }
        }
        let held: Vec<f64> = values.iter().step_by(4).copied().collect();
        let n = held.len() as f64;
        let mean = held.iter().sum::<f64>() / n;
        let sd = (held.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!((mean - 10.0).abs() < 0.01, "{mean}");
        assert!((sd - 0.5).abs() < 0.01, "{sd}");
    }

    #[test]
    fn gain_offset_and_temperature_drift_by_hand() {
        let params = TorqueSensorParams {
            gain_error: 0.01,
            offset_nm: 2.0,
            offset_drift_nm_per_k: 0.05,
            reference_temperature_k: 293.15,
            ..TorqueSensorParams::ideal()
        };
        let mut s = TorqueSensor::new(params, 1).unwrap();
        s.update(0.0, 400.0, 0.0, 333.15).unwrap();
        // 1.01·400 + 2 + 0.05·40 = 408.
        assert!((s.value() - 408.0).abs() < 1e-9, "{}", s.value());
    }

    #[test]
    fn snapshot_restores_the_future() {
        let mut a = TorqueSensor::new(TorqueSensorParams::default(), 9).unwrap();
        for k in 0..333 {
            let t = k as f64 * 3e-4;
            a.update(t, 100.0 + t, 40.0 * t, 300.0).unwrap();
        }
        let mut b = TorqueSensor::from_snapshot(a.params().clone(), &a.snapshot()).unwrap();
        for k in 333..999 {
            let t = k as f64 * 3e-4;
            a.update(t, 50.0, 40.0 * t, 310.0).unwrap();
            b.update(t, 50.0, 40.0 * t, 310.0).unwrap();
            assert_eq!(a.value().to_bits(), b.value().to_bits());
        }
        assert!(a.update(0.0, 1.0, 0.0, 300.0).is_err());
    }
}
