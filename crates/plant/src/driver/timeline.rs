//! Open-loop torque timelines (scenarios 1 and 2): the torque request is piecewise linear
//! between breakpoints and held after the last one.

/// One phase of a scenario timeline: from `start_s`, the request goes linearly to
/// `torque_nm` over `ramp_s` and is then held until the next phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    pub start_s: f64,
    pub ramp_s: f64,
    pub torque_nm: f64,
    /// What the phase is for (documentation and plots).
    pub label: &'static str,
}

const fn phase(start_s: f64, ramp_s: f64, torque_nm: f64, label: &'static str) -> Phase {
    Phase {
        start_s,
        ramp_s,
        torque_nm,
        label,
    }
}

/// Scenario 1 timeline (nominal demo vehicle).
pub const SCENARIO_1_TIMELINE: [Phase; 13] = [
    phase(0.0, 0.0, 20.0, "cruise at 1200 rpm"),
    phase(2.0, 0.5, 250.0, "250 N.m plateau, 1200 -> 4000 rpm"),
    phase(9.6, 0.5, 400.0, "full load, 4000 -> 5500 rpm"),
    phase(12.6, 0.3, 0.0, "fuel-cut coast-down, 5500 -> 800 rpm"),
    phase(62.0, 0.5, 60.0, "back to 1200 rpm"),
    phase(68.1, 0.5, 300.0, "300 N.m plateau, 1200 -> 4000 rpm"),
    phase(74.3, 0.5, 400.0, "full load, 4000 -> 5500 rpm"),
    phase(77.2, 0.3, 0.0, "fuel-cut coast-down, 5500 -> 800 rpm"),
    phase(126.5, 0.5, 60.0, "back to 1200 rpm"),
    phase(132.6, 0.5, 350.0, "350 N.m plateau, 1200 -> 4000 rpm"),
    phase(138.0, 0.5, 400.0, "full load, 4000 -> 5500 rpm"),
    phase(140.8, 0.3, 0.0, "fuel-cut coast-down, 5500 -> 800 rpm"),
    phase(190.3, 0.0, 0.0, "end"),
];

/// Scenario 2 timeline.
pub const SCENARIO_2_TIMELINE: [Phase; 1] = [phase(0.0, 0.0, 0.0, "fuel-cut coast-down in 3rd")];

/// The torque request [N·m] of `timeline` at `t_s`, the phase search starting at
/// `phase_hint` (the previous call's phase: communication points move forward one phase at
/// a time) and leaving the phase found there. The result does not depend on the hint.
///
/// The request at `t` comes from the last phase that has started by `t` (the first phase
/// whose start lies after `t` ends the timeline for `t`; a NaN `t` passes every phase) and
/// the torque of the phase before it, which a ramp starts from.
pub fn torque_at(timeline: &[Phase], t_s: f64, phase_hint: &mut usize) -> f64 {
    let count = timeline.len();
    // `started` = the index of the first phase that has not started by t (or `count`).
    // The starts do not decrease, so checking the neighbours of the hint is enough.
    let waits = |k: usize| t_s < timeline[k].start_s;
    let mut started = (*phase_hint).min(count);
    if !((started == 0 || !waits(started - 1)) && (started == count || waits(started))) {
        started = timeline
            .iter()
            .position(|p| t_s < p.start_s)
            .unwrap_or(count);
    }
    *phase_hint = started;
    let first = timeline.first().map_or(0.0, |p| p.torque_nm);
    match started.checked_sub(1).and_then(|k| timeline.get(k)) {
        None => first,
        Some(p) => {
            let held = started
                .checked_sub(2)
                .and_then(|k| timeline.get(k))
                .map_or(first, |q| q.torque_nm);
            if p.ramp_s > 0.0 && t_s < p.start_s + p.ramp_s {
                held + (p.torque_nm - held) * (t_s - p.start_s) / p.ramp_s
            } else {
                p.torque_nm
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The schedule as a scan of the whole timeline: each phase that has started replaces
    /// the torque, a ramp starting from the torque of the phase before.
    fn scanned(timeline: &[Phase], t_s: f64) -> f64 {
        let mut torque = timeline.first().map_or(0.0, |p| p.torque_nm);
        let mut held = torque;
        for p in timeline {
            if t_s < p.start_s {
                break;
            }
            torque = if p.ramp_s > 0.0 && t_s < p.start_s + p.ramp_s {
                held + (p.torque_nm - held) * (t_s - p.start_s) / p.ramp_s
            } else {
                p.torque_nm
            };
            held = p.torque_nm;
        }
        torque
    }

    #[test]
    fn the_phase_hint_changes_no_request() {
        for timeline in [&SCENARIO_1_TIMELINE[..], &SCENARIO_2_TIMELINE[..]] {
            let mut times: Vec<f64> = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0];
            for p in timeline {
                for dt in [-1e-9, 0.0, 1e-9, 0.1] {
                    times.push(p.start_s + dt);
                    times.push(p.start_s + p.ramp_s + dt);
                }
            }
            // Forward in 10 ms steps, then the same times in a shuffled order.
            times.extend((0..20_000).map(|k| k as f64 * 0.01));
            let shuffled: Vec<f64> = (0..times.len())
                .map(|k| times[(k * 7919) % times.len()])
                .collect();
            let mut hint = 0;
            for t in times.iter().chain(&shuffled).copied() {
                let expected = scanned(timeline, t);
                for start in [hint, 0, 5, 13, 99] {
                    let mut h = start;
                    let torque = torque_at(timeline, t, &mut h);
                    assert_eq!(torque.to_bits(), expected.to_bits(), "{t} {start}");
                }
                torque_at(timeline, t, &mut hint);
            }
        }
    }

    #[test]
    fn timelines_are_ordered() {
        for timeline in [&SCENARIO_1_TIMELINE[..], &SCENARIO_2_TIMELINE[..]] {
            for pair in timeline.windows(2) {
                assert!(pair[0].start_s + pair[0].ramp_s <= pair[1].start_s);
            }
        }
    }
}
