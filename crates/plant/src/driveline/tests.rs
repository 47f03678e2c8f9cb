use super::*;

fn inputs(torque: f64, gear: i32, lockup: bool, brake: f64) -> DrivelineInputs {
    DrivelineInputs {
        true_crankshaft_torque_nm: torque,
        gear_request: gear,
        lockup_command: lockup,
        brake_torque_nm: brake,
    }
}

/// `W_engine − Σ spent − ΔE_stored`, relative to the engine's work.
fn balance(plant: &Driveline, stored_at_start: f64) -> f64 {
    let e = plant.energy();
    (e.engine_j - e.spent_j() - (plant.stored_energy_j() - stored_at_start)) / e.engine_j.abs()
}

#[test]
fn launch_and_upshifts_keep_the_energy_balance() {
    let params = DrivelineParams {
        initial_vehicle_speed_m_s: 2.0,
        ..DrivelineParams::default()
    };
    let mut plant = Driveline::new(params, 0.0, inputs(150.0, 1, false, 0.0)).unwrap();
    let e0 = plant.stored_energy_j();
    let mut t = 0.0;
    let mut log = Vec::new();
    while t < 12.0 {
        let gear = if t < 2.0 {
            1
        } else if t < 5.0 {
            2
        } else {
            3
        };
        let lockup = t > 7.0;
        let torque = 150.0 - plant.outputs().torque_intervention_nm;
        plant
            .do_step(inputs(torque, gear, lockup, 0.0), 0.01)
            .unwrap();
        t += 0.01;
        let o = plant.outputs();
        log.push((
            t,
            o.gear,
            o.shift_phase,
            o.engine_speed_rad_s,
            o.turbine_speed_rad_s,
            o.gearbox_output_speed_rad_s,
            o.internals.wheel_torque_nm,
            o.lockup_closed,
        ));
    }
    for row in log.iter().step_by(10) {
        eprintln!("{row:?}");
    }
    eprintln!("{:?}", plant.energy());
    let rel = balance(&plant, e0);
    eprintln!("balance {rel:e}");
    assert_eq!(plant.gear(), 3);
    assert!(plant.outputs().lockup_closed);
    assert!(rel.abs() < 1e-6, "{rel}");
}

#[test]
fn a_stall_test_reproduces_the_k_factor() {
    // Car held by the brake, lock-up open, 1st gear: the engine settles where the converter
    // pump absorbs the engine's torque at speed ratio 0.
    let params = DrivelineParams {
        initial_vehicle_speed_m_s: 0.0,
        ..DrivelineParams::default()
    };
    let converter = params.converter;
    for torque in [100.0, 200.0, 300.0] {
        let mut plant =
            Driveline::new(params.clone(), 0.0, inputs(torque, 1, false, 20_000.0)).unwrap();
        for _ in 0..300 {
            plant
                .do_step(inputs(torque, 1, false, 20_000.0), 0.01)
                .unwrap();
        }
        let o = plant.outputs();
        let w_e = o.engine_speed_rad_s;
        // The brake holds the car up to a creep of a few mm/s (its friction is smoothed).
        assert!(
            o.turbine_speed_rad_s.abs() < 5e-3 * w_e,
            "{}",
            o.turbine_speed_rad_s
        );
        let absorbed = o.internals.converter_pump_torque_nm;
        assert!(
            (absorbed + o.internals.pump_drive_torque_nm - torque).abs() < 0.05,
            "{absorbed}"
        );
        let k = w_e / absorbed.sqrt();
        let expected = converter.k_factor(o.turbine_speed_rad_s / w_e);
        assert!((k / expected - 1.0).abs() < 1e-3, "K {k} vs {expected}");
        let ratio = o.internals.converter_turbine_torque_nm / absorbed;
        assert!(
            (ratio / converter.torque_ratio(0.0) - 1.0).abs() < 1e-2,
            "TR {ratio}"
        );
    }
}

#[test]
fn a_coast_down_downshifts_and_keeps_the_energy_balance() {
    let params = DrivelineParams {
        initial_vehicle_speed_m_s: 25.0,
        ..DrivelineParams::default()
    };
    let mut plant = Driveline::new(params, 0.0, inputs(-30.0, 5, true, 0.0)).unwrap();
    let e0 = plant.stored_energy_j();
    let mut t: f64 = 0.0;
    while t < 20.0 {
        let v = plant.outputs().vehicle_speed_m_s;
        let gear = if v > 18.0 {
            5
        } else if v > 13.0 {
            4
        } else if v > 8.0 {
            3
        } else {
            2
        };
        plant
            .do_step(inputs(-30.0, gear, v > 9.0, 300.0), 0.01)
            .unwrap();
        t += 0.01;
    }
    let o = plant.outputs();
    assert_eq!(o.gear, 2, "{o:?}");
    assert!(!o.lockup_closed);
    let rel = balance(&plant, e0);
    // Mostly negative engine work: relative to the energy the car gave up instead.
    let e = plant.energy();
    let scale = (plant.stored_energy_j() - e0).abs().max(e.engine_j.abs());
    let abs = e.engine_j - e.spent_j() - (plant.stored_energy_j() - e0);
    assert!((abs / scale).abs() < 1e-6, "{rel} {abs}");
}

#[test]
fn two_unit_seeds_are_two_cars_and_seed_zero_is_nominal() {
    let run = |unit_seed: u32| {
        let params = DrivelineParams {
            unit: crate::variation::UnitVariation::draw(unit_seed),
            ..DrivelineParams::default()
        };
        let mut plant = Driveline::new(params, 0.0, inputs(200.0, 3, true, 0.0)).unwrap();
        for _ in 0..200 {
            plant.do_step(inputs(200.0, 3, true, 0.0), 0.01).unwrap();
        }
        plant.outputs()
    };
    let nominal = Driveline::new(DrivelineParams::default(), 0.0, inputs(200.0, 3, true, 0.0))
        .map(|mut p| {
            for _ in 0..200 {
                p.do_step(inputs(200.0, 3, true, 0.0), 0.01).unwrap();
            }
            p.outputs()
        })
        .unwrap();
    assert_eq!(run(0), nominal);
    assert_eq!(run(7), run(7));
    let (a, b) = (run(7), run(8));
    assert_ne!(a.internals.spin_loss_nm, b.internals.spin_loss_nm);
    assert_ne!(a.engine_speed_rad_s, b.engine_speed_rad_s);
    assert_ne!(a.wheel_torque_left_nm, b.wheel_torque_left_nm);
}
