//! The driver in closed loop with a point-mass car written here: m = 1700 kg, r = 0.32 m,
//! wheel force `τ_e·i_g·3.075·0.9/r` minus road load (c_r 0.012, C_dA 0.68 m², ρ 1.2 kg/m³)
//! and brake; the engine a 0.1 s lag to `min(τ_req, τ_FL)` or to the fuel-cut drag; the
//! engine speed the wheels' through the gear, at least 750 rpm; a shift takes 0.3 s.

use super::*;
use crate::vehicle_data::{fuel_cut_drag_nm, full_load_torque_nm};
use crate::{rad_s_to_rpm, rpm_to_rad_s};

const RATIOS: [f64; 8] = [5.250, 3.029, 1.950, 1.457, 1.221, 1.000, 0.809, 0.673];
const STEP_S: f64 = 0.01;

#[derive(Debug, Clone, Copy)]
struct Car {
    speed_m_s: f64,
    engine_torque_nm: f64,
    gear: i32,
    shift_left_s: f64,
    mass_kg: f64,
    /// Engine-side inertia [kg·m²] (0: the point mass of the task).
    inertia_kgm2: f64,
}

impl Car {
    fn new(speed_m_s: f64, gear: i32) -> Self {
        Self {
            speed_m_s,
            engine_torque_nm: 0.0,
            gear,
            shift_left_s: 0.0,
            mass_kg: 1700.0,
            inertia_kgm2: 0.0,
        }
    }

    fn ratio(&self) -> f64 {
        RATIOS[(self.gear - 1) as usize] * 3.075
    }

    fn engine_speed_rad_s(&self) -> f64 {
        (self.speed_m_s / 0.32 * self.ratio()).max(750.0 * std::f64::consts::PI / 30.0)
    }

    fn inputs(&self) -> DriverInputs {
        DriverInputs {
            vehicle_speed_m_s: self.speed_m_s,
            engine_speed_rad_s: self.engine_speed_rad_s(),
            gear: self.gear,
        }
    }

    fn step(&mut self, out: DriverOutputs, dt: f64) {
        let omega = self.engine_speed_rad_s();
        let target = if out.torque_request_nm > 0.0 {
            out.torque_request_nm.min(full_load_torque_nm(omega))
        } else {
            -fuel_cut_drag_nm(omega)
        };
        self.engine_torque_nm += (target - self.engine_torque_nm) * (1.0 - (-dt / 0.1).exp());
        let drive_n = self.engine_torque_nm * self.ratio() * 0.9 / 0.32;
        let v = self.speed_m_s;
        let rolling_n = 0.012 * self.mass_kg * 9.81;
        let aero_n = 0.5 * 1.2 * 0.68 * v * v;
        let brake_n = out.brake_torque_nm / 0.32;
        if v <= 0.0 && drive_n <= rolling_n + brake_n {
            self.speed_m_s = 0.0;
        } else {
            let ratio_per_m = self.ratio() / 0.32;
            let mass_kg = self.mass_kg + self.inertia_kgm2 * ratio_per_m * ratio_per_m;
            let a = (drive_n - rolling_n - aero_n - brake_n) / mass_kg;
            self.speed_m_s = (v + a * dt).max(0.0);
        }
        if out.gear_request != self.gear {
            self.shift_left_s += dt;
            if self.shift_left_s >= 0.3 - 1e-9 {
                self.gear = out.gear_request.clamp(1, 8);
                self.shift_left_s = 0.0;
            }
        } else {
            self.shift_left_s = 0.0;
        }
    }
}

/// One recorded communication point.
#[derive(Debug, Clone, Copy)]
struct Row {
    time_s: f64,
    out: DriverOutputs,
    inputs: DriverInputs,
    stage: usize,
}

/// Runs `driver` with `car` for `duration_s`, Jacobi-coupled at `STEP_S`.
fn run(driver: &mut Driver, car: &mut Car, duration_s: f64) -> Vec<Row> {
    let steps = (duration_s / STEP_S).round() as usize;
    let start_s = driver.state().time_s;
    let mut rows = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        let out = driver.outputs();
        let inputs = car.inputs();
        rows.push(Row {
            time_s: driver.state().time_s,
            out,
            inputs,
            stage: driver.state().stage,
        });
        if k == steps {
            break;
        }
        driver
            .advance_to(start_s + (k + 1) as f64 * STEP_S, inputs)
            .unwrap();
        car.step(out, STEP_S);
    }
    rows
}

fn scenario_run(number: i32, car: Car) -> Vec<Row> {
    let mut car = car;
    let mut driver = Driver::new(number, car.inputs()).unwrap();
    let duration = driver.scenario().duration_s();
    run(&mut driver, &mut car, duration)
}

fn no_overlap(rows: &[Row]) {
    for r in rows {
        assert!(
            r.out.pedal == 0.0 || r.out.brake_torque_nm == 0.0,
            "{}: {:?}",
            r.time_s,
            r.out
        );
        assert!((0.0..=1.0).contains(&r.out.pedal));
        assert!(r.out.brake_torque_nm >= 0.0);
    }
}

#[test]
fn scenario_1_requests_are_todays() {
    let mut driver = Driver::new(1, START_INPUTS).unwrap();
    // (time, request) from the timeline table: 20 N·m cruise, halfway up the first ramp
    // 135, the plateau 250, halfway down the first fuel cut 400/2, halfway up the 60 N·m
    // recovery 30, the 350 N·m plateau, the end 0.
    let expected = [
        (0.0, 20.0),
        (2.25, 135.0),
        (5.0, 250.0),
        (12.75, 200.0),
        (62.25, 30.0),
        (136.0, 350.0),
        (190.3, 0.0),
    ];
    let inputs = DriverInputs {
        vehicle_speed_m_s: 10.0,
        engine_speed_rad_s: rpm_to_rad_s(1200.0),
        gear: 3,
    };
    for (t, torque) in expected {
        driver.advance_to(t, inputs).unwrap();
        let out = driver.outputs();
        assert!(
            (out.torque_request_nm - torque).abs() < 1e-9,
            "{t}: {out:?}"
        );
        assert_eq!((out.gear_request, out.lockup_command), (3, true));
        // pedal = τ_req / τ_FL(1200 rpm) = τ_req / 264, at most 1.
        assert!((out.pedal - (torque / 264.0).min(1.0)).abs() < 1e-12, "{t}");
        assert_eq!(out.brake_torque_nm, 0.0);
    }
    // Bit for bit the timeline's value.
    let s = Scenario::new(1).unwrap();
    for k in 0..1964 {
        let t = k as f64 * 0.1;
        driver = Driver::new(1, START_INPUTS).unwrap();
        driver.advance_to(t, inputs).unwrap();
        assert_eq!(
            driver.outputs().torque_request_nm.to_bits(),
            s.commands(t).torque_request_nm.to_bits()
        );
    }
}

#[test]
fn the_pi_driver_follows_a_ramp_within_half_a_km_h_after_5_s() {
    // 4th gear, lock-up closed: 50 km/h held for 20 s, then +1 m/s² for 10 s.
    let mut car = Car::new(50.0 / 3.6, 4);
    let mut control = speed_control::SpeedControl::default();
    let mut engine = engine_request::EngineRequest::default();
    let reference = |t: f64| {
        if t < 20.0 {
            (50.0 / 3.6, 0.0)
        } else {
            (
                50.0 / 3.6 + (t - 20.0).min(10.0),
                if t < 30.0 { 1.0 } else { 0.0 },
            )
        }
    };
    let mut out = DriverOutputs {
        torque_request_nm: 0.0,
        gear_request: 4,
        lockup_command: true,
        pedal: 0.0,
        brake_torque_nm: 0.0,
    };
    let mut worst_after_5_s = 0.0f64;
    for k in 0..3000 {
        let t = k as f64 * STEP_S;
        let inputs = car.inputs();
        if (25.0..=30.0).contains(&t) {
            let error_km_h = (reference(t).0 - inputs.vehicle_speed_m_s).abs() * 3.6;
            worst_after_5_s = worst_after_5_s.max(error_km_h);
        }
        let (v_ref, a_ref) = reference(t + STEP_S);
        let pb = control.update(
            speed_control::SpeedSituation {
                reference_m_s: v_ref,
                reference_accel_m_s2: a_ref,
                vehicle_speed_m_s: inputs.vehicle_speed_m_s,
                engine_speed_rad_s: inputs.engine_speed_rad_s,
                gear: inputs.gear,
            },
            STEP_S,
        );
        let next = DriverOutputs {
            torque_request_nm: engine.request_nm(pb.pedal, inputs.engine_speed_rad_s, STEP_S),
            pedal: pb.pedal,
            brake_torque_nm: pb.brake_torque_nm,
            ..out
        };
        car.step(out, STEP_S);
        out = next;
    }
    eprintln!("ramp at 1 m/s²: worst error 5-10 s into it {worst_after_5_s:.3} km/h");
    assert!(worst_after_5_s < 0.5, "{worst_after_5_s} km/h");
}

/// The share of `rows` within ±2 km/h of the WLTC trace, and the worst error [km/h].
fn wltc_tracking(rows: &[Row]) -> (f64, f64) {
    let trace = wltc::SpeedTrace::wltc_class3().unwrap();
    let errors: Vec<f64> = rows
        .iter()
        .map(|r| (trace.at(r.time_s).0 - r.inputs.vehicle_speed_m_s).abs() * 3.6)
        .collect();
    let within = errors.iter().filter(|&&e| e <= 2.0).count();
    let worst = errors.iter().copied().fold(0.0f64, f64::max);
    (within as f64 / rows.len() as f64, worst)
}

#[test]
fn the_wltc_driver_copes_with_a_heavier_car_and_rotating_inertia() {
    // 10 % more mass than the driver assumes and 0.3 kg·m² on the engine side (≈ 760 kg
    // more in 1st, 12 kg in 8th).
    let car = Car {
        mass_kg: 1870.0,
        inertia_kgm2: 0.3,
        ..Car::new(0.0, 1)
    };
    let rows = scenario_run(4, car);
    let (share, worst) = wltc_tracking(&rows);
    eprintln!(
        "WLTC, heavier car: {:.2} % within ±2 km/h, worst {worst:.2} km/h",
        100.0 * share
    );
    assert!(share >= 0.98, "{share}");
    no_overlap(&rows);
}

#[test]
fn scenario_4_follows_the_wltc_within_2_km_h() {
    let rows = scenario_run(4, Car::new(0.0, 1));
    let (share, worst) = wltc_tracking(&rows);
    eprintln!(
        "WLTC on the point-mass car: {:.2} % of {} points within ±2 km/h, worst {worst:.2} km/h",
        100.0 * share,
        rows.len()
    );
    assert!(share >= 0.98, "{share}");
    no_overlap(&rows);
    let shifts = distinct(rows.iter().map(|r| r.out.gear_request)).len() - 1;
    let toggles = distinct(rows.iter().map(|r| i32::from(r.out.lockup_command))).len() - 1;
    let fuel_cut_s = rows
        .iter()
        .filter(|r| r.out.torque_request_nm == 0.0)
        .count() as f64
        * STEP_S;
    let brake_s = rows.iter().filter(|r| r.out.brake_torque_nm > 0.0).count() as f64 * STEP_S;
    eprintln!(
        "{shifts} shift requests, {toggles} lock-up changes, {fuel_cut_s:.0} s fuel cut, {brake_s:.0} s braking"
    );
    let changes: Vec<f64> = rows
        .windows(2)
        .filter(|w| w[0].out.lockup_command != w[1].out.lockup_command)
        .map(|w| w[1].time_s)
        .collect();
    let shortest_s = changes
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    eprintln!("shortest time between lock-up changes {shortest_s:.2} s");
    // No hunting: a few hundred shifts in 30 min, the lock-up opened and closed about once
    // per shift, each state held for at least 0.5 s.
    assert!((100..600).contains(&shifts), "{shifts}");
    assert!(toggles <= 2 * shifts, "{toggles}");
    assert!(shortest_s >= 0.5 - 1e-9, "{shortest_s}");
    // The schedule used every gear up to 7th at least and the lock-up both ways.
    let top = rows.iter().map(|r| r.inputs.gear).max().unwrap();
    assert!(top >= 7, "{top}");
    assert!(rows.iter().any(|r| r.out.lockup_command));
    assert!(
        rows.iter()
            .any(|r| !r.out.lockup_command && r.time_s > 100.0)
    );
}

/// The time at which a run entered its last stage.
fn end_time_s(rows: &[Row], stages: usize) -> f64 {
    rows.iter()
        .find(|r| r.stage + 1 == stages)
        .map_or(f64::INFINITY, |r| r.time_s)
}

/// The rows of each stage whose index satisfies `pick`, as (stage, rows).
fn stage_rows(rows: &[Row], pick: impl Fn(usize) -> bool) -> Vec<(usize, Vec<Row>)> {
    let mut out: Vec<(usize, Vec<Row>)> = Vec::new();
    for r in rows.iter().filter(|r| pick(r.stage)) {
        match out.last_mut() {
            Some((stage, list)) if *stage == r.stage => list.push(*r),
            _ => out.push((r.stage, vec![*r])),
        }
    }
    out
}

fn distinct(values: impl Iterator<Item = i32>) -> Vec<i32> {
    let mut out = Vec::new();
    for v in values {
        if out.last() != Some(&v) {
            out.push(v);
        }
    }
    out
}

#[test]
fn scenario_3_switches_its_phases_on_the_engine_speed_in_gears_2_to_6() {
    // 1200 rpm in 2nd.
    let car = Car::new(rpm_to_rad_s(1200.0) * 0.32 / (3.029 * 3.075), 2);
    let rows = scenario_run(3, car);
    let stages = program::stages(3);
    let end_s = end_time_s(&rows, stages.len());
    assert!(end_s < Scenario::new(3).unwrap().duration_s(), "{end_s}");
    assert_eq!(
        distinct(rows.iter().map(|r| r.out.gear_request)),
        [2, 3, 4, 5, 6]
    );
    assert!(
        rows.iter()
            .all(|r| r.out.lockup_command && r.out.brake_torque_nm == 0.0)
    );
    let rpm = |r: &Row| rad_s_to_rpm(r.inputs.engine_speed_rad_s);
    let mut plateaus = 0;
    for (stage, list) in stage_rows(&rows, |k| k + 1 < stages.len()) {
        // The inputs of a stage's last sample end it: the first at its threshold.
        let (before, last) = (&list[list.len() - 2], &list[list.len() - 1]);
        match stages[stage].until {
            program::Until::EngineAboveRpm(limit) => {
                assert!(rpm(before) < limit && rpm(last) >= limit, "stage {stage}");
                if limit == 4000.0 {
                    plateaus += 1;
                    let program::Demand::Torque { torque_nm, .. } = stages[stage].demand else {
                        panic!("{stage}")
                    };
                    // After the 0.5 s ramp the request is the level, the pedal its share
                    // of full load at the engine speed the step started from.
                    let j = list
                        .iter()
                        .position(|r| r.time_s > list[0].time_s + 0.6)
                        .unwrap();
                    assert_eq!(list[j].out.torque_request_nm, torque_nm);
                    let full_load_nm = full_load_torque_nm(list[j - 1].inputs.engine_speed_rad_s);
                    let expected = (torque_nm / full_load_nm).min(1.0);
                    assert!((list[j].out.pedal - expected).abs() < 1e-12);
                }
            }
            program::Until::EngineBelowRpm(limit) => {
                assert!(rpm(before) > limit && rpm(last) <= limit, "stage {stage}");
                assert_eq!(list.last().unwrap().out.torque_request_nm, 0.0);
            }
            _ => {}
        }
    }
    assert_eq!(plateaus, 15);
}

#[test]
fn scenario_5_launches_up_to_4th_by_the_schedule_and_stops() {
    let rows = scenario_run(5, Car::new(0.0, 1));
    let stages = program::stages(5);
    assert!(end_time_s(&rows, stages.len()) < Scenario::new(5).unwrap().duration_s());
    no_overlap(&rows);
    for (k, pedal) in program::LAUNCH_PEDALS.iter().enumerate() {
        let launch = |s: usize| s == 4 * k + 1 || s == 4 * k + 2;
        let list: Vec<Row> = rows.iter().filter(|r| launch(r.stage)).copied().collect();
        assert_eq!(list[0].out.gear_request, 1, "launch {k}");
        assert!(
            list.iter()
                .all(|r| r.out.pedal == *pedal && r.out.brake_torque_nm == 0.0)
        );
        assert_eq!(
            distinct(list.iter().map(|r| r.inputs.gear)),
            [1, 2, 3, 4],
            "launch {k}"
        );
        // The converter is open at the launch.
        assert!(!list[0].out.lockup_command);
        let stop: Vec<Row> = rows
            .iter()
            .filter(|r| r.stage == 4 * k + 3)
            .copied()
            .collect();
        assert!(
            stop.iter()
                .all(|r| r.out.brake_torque_nm == 1800.0 && r.out.pedal == 0.0)
        );
        let after = rows.iter().find(|r| r.stage == 4 * k + 4).unwrap();
        assert!(after.inputs.vehicle_speed_m_s <= 0.05);
    }
}

#[test]
fn scenario_6_steps_the_pedal_with_the_gear_held() {
    let rows = scenario_run(6, Car::new(8.4, 3));
    let at = |t: f64| rows[(t / STEP_S).round() as usize];
    for (t, pedal, gear) in [
        (2.0, 0.1, 3),
        (6.5, 0.6, 3),
        (10.0, 0.1, 3),
        (15.5, 0.0, 3),
        (24.5, 0.6, 3),
        (37.0, 0.1, 4),
        (39.0, 0.1, 5),
        (46.5, 0.6, 5),
        (54.5, 0.0, 5),
        (78.0, 0.1, 5),
    ] {
        let r = at(t);
        assert_eq!((r.out.pedal, r.out.gear_request), (pedal, gear), "{t}");
        assert!(r.out.lockup_command);
    }
    // The tip-out to 0 cuts the fuel (the engine is above 1200 rpm there).
    assert!(rad_s_to_rpm(at(15.5).inputs.engine_speed_rad_s) > 1200.0);
    assert_eq!(at(15.5).out.torque_request_nm, 0.0);
    no_overlap(&rows);
}

#[test]
fn scenario_7_coasts_down_with_downshifts_reentry_and_lockup_opening() {
    let rows = scenario_run(7, Car::new(0.0, 1));
    let stages = program::stages(7);
    assert!(end_time_s(&rows, stages.len()) < Scenario::new(7).unwrap().duration_s());
    no_overlap(&rows);
    for k in 0..program::COAST_COUNT {
        let coast: Vec<Row> = rows
            .iter()
            .filter(|r| r.stage == 4 * k + 2)
            .copied()
            .collect();
        assert!(
            coast[0].inputs.vehicle_speed_m_s * 3.6 > 99.0,
            "{:?}",
            coast[0]
        );
        let gears = distinct(coast.iter().map(|r| r.out.gear_request));
        assert!(gears.windows(2).all(|w| w[1] == w[0] - 1), "{gears:?}");
        assert!(gears.len() >= 4, "{gears:?}");
        assert!(
            coast
                .iter()
                .all(|r| r.out.pedal == 0.0 && r.out.brake_torque_nm == 0.0)
        );
        // Fuel cut, then the fuel back on below 1000 rpm with the pedal still at 0.
        let cut = coast
            .iter()
            .position(|r| r.out.torque_request_nm == 0.0)
            .unwrap();
        let back = cut
            + coast[cut..]
                .iter()
                .position(|r| r.out.torque_request_nm > 0.0)
                .unwrap();
        assert!(rad_s_to_rpm(coast[back - 1].inputs.engine_speed_rad_s) < 1000.0);
        // The lock-up closed during the coast and opened before its end.
        assert!(coast.iter().any(|r| r.out.lockup_command));
        assert!(!coast.last().unwrap().out.lockup_command);
    }
}

#[test]
fn a_restored_state_continues_bit_for_bit() {
    for number in 1..=7 {
        let mut car = Car::new(8.0, 3);
        let mut driver = Driver::new(number, car.inputs()).unwrap();
        run(&mut driver, &mut car, 30.0);
        let values = driver.state().to_values();
        let state = DriverState::from_values(&values).unwrap();
        let mut restored = Driver::from_state(number, state).unwrap();
        let mut car_b = car;
        let a = run(&mut driver, &mut car, 20.0);
        let b = run(&mut restored, &mut car_b, 20.0);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.out, y.out, "scenario {number} at {}", x.time_s);
        }
    }
    // Values no state has are refused.
    let good = Driver::new(4, START_INPUTS).unwrap().state().to_values();
    for (k, bad) in [(1, 0.5), (5, 2.0), (7, 9.0), (12, 0.0), (0, f64::NAN)] {
        let mut v = good;
        v[k] = bad;
        assert!(DriverState::from_values(&v).is_err(), "{k}");
    }
    let mut v = good;
    v[1] = 5.0;
    let state = DriverState::from_values(&v).unwrap();
    assert!(Driver::from_state(4, state).is_err());
}

#[test]
fn time_must_not_go_back_and_inputs_must_be_finite() {
    let mut driver = Driver::new(4, START_INPUTS).unwrap();
    driver.advance_to(1.0, START_INPUTS).unwrap();
    assert!(driver.advance_to(0.5, START_INPUTS).is_err());
    let nan = DriverInputs {
        engine_speed_rad_s: f64::NAN,
        ..START_INPUTS
    };
    assert!(matches!(
        driver.advance_to(2.0, nan),
        Err(crate::PlantError::Parameter {
            name: "engineSpeed",
            ..
        })
    ));
    assert_eq!(driver.state().time_s, 1.0);
}
