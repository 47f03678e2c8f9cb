//! The stepping loop: the communication points, the Jacobi and Gauss–Seidel steps, the rows
//! handed to the writer thread, and termination.

use std::io::Write;
use std::time::{Duration, Instant};

use crankcheck_fmi2_import::{CallError, LogRecord, Logger, Status, StatusKind};

use super::Observer;
use super::component::{Comp, Kind};
use super::output::{record_row, row_layout, write_stop_row};
use super::resolve::System;
use super::spec::{Algorithm, EarlyEnd, MasterError, RunOptions, STATUS_CANCELLED, Stop};
use crate::input::{InputTable, Position, isclose, locate, text_at, value_at};
use crate::num::short;
use crate::record::{Batch, Exchange, RowFormatter};

/// The communication points of a run: `t_n = t0 + n·h` for `n = 0 ..= planned_steps`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Plan {
    /// Start time `t0` in s.
    pub(super) t0: f64,
    /// Stop time in s.
    pub(super) stop: f64,
    /// Communication step `h` in s.
    pub(super) h: f64,
    /// Number of steps.
    pub(super) planned_steps: u64,
}

/// Checks start, stop and step and counts the steps `N`: `t0 + N·h` must be the stop time
/// (`math.isclose` tolerance), so a step that does not divide the run is refused rather than
/// leaving a shorter last step out; and the step must be well above the spacing of `f64`
/// numbers at the run's times, so that every `t_{n+1} − t_n` is the step asked for.
pub(super) fn plan_steps(options: &RunOptions) -> Result<Plan, MasterError> {
    let (t0, stop, h) = (options.start_time, options.stop_time, options.step);
    let bad = |message: String| Err(MasterError::Experiment(message));
    if !(t0.is_finite() && stop.is_finite()) || stop < t0 {
        return bad(format!(
            "need a finite start time ≤ the stop time, got start {} s, stop {} s",
            short(t0),
            short(stop)
        ));
    }
    if !(h.is_finite() && h > 0.0) {
        return bad(format!("need a finite step > 0 s, got {} s", short(h)));
    }
    let largest = t0.abs().max(stop.abs());
    let spacing = largest.next_up() - largest;
    if spacing > 1e-6 * h {
        return bad(format!(
            "the step {} s is too small for times around {} s, where f64 numbers are {} s \
             apart: the steps would not be {} s long; use a larger step or shift the start time",
            short(h),
            short(largest),
            short(spacing),
            short(h)
        ));
    }
    let steps = ((stop - t0) / h).round();
    if steps > 1e12 {
        return bad(format!(
            "{} steps of {} s from {} s to {} s are too many",
            short(steps),
            short(h),
            short(t0),
            short(stop)
        ));
    }
    if !isclose(t0 + steps * h, stop) {
        return bad(format!(
            "the step {} s does not divide the run from {} s to {} s ({} steps); choose a step \
             that does, e.g. {} s",
            short(h),
            short(t0),
            short(stop),
            short((stop - t0) / h),
            short((stop - t0) / steps.max(1.0))
        ));
    }
    Ok(Plan {
        t0,
        stop,
        h,
        planned_steps: steps as u64,
    })
}

/// What the stepping loop did.
pub(super) struct Stepped {
    /// Steps completed.
    pub(super) done: u64,
    /// Rows written (without the stop row).
    pub(super) rows: u64,
    /// The early stop on an error, if any.
    pub(super) stop: Option<Stop>,
    /// The early end without an error, if any.
    pub(super) end: Option<EarlyEnd>,
    /// Wall time of the loop, waiting for the writer included.
    pub(super) loop_time: Duration,
}

impl System {
    /// Records the row `t0`, steps from `t0` to the last communication point and writes every
    /// row. A failed step ends the loop with a stop row; a component's request to terminate
    /// with a last row of its outputs; a cancellation with a stop row.
    ///
    /// The rows are formatted and written by a writer thread while the loop steps on
    /// (`record`); the loop's time includes waiting for the writer to finish.
    pub(super) fn step_all(
        &mut self,
        plan: &Plan,
        algorithm: Algorithm,
        located: &mut Located<'_>,
        observer: &dyn Observer,
        first_status: Status,
        out: &mut (impl Write + Send),
    ) -> std::io::Result<Stepped> {
        let (width, cells) = row_layout(&self.comps, &self.columns);
        let (exchange, mut batch) = Exchange::new(width);
        record_row(&mut batch, plan.t0, &self.comps, first_status.code());
        let started = Instant::now();
        let mut stepped = Stepped {
            done: 0,
            rows: 1,
            stop: None,
            end: None,
            loop_time: Duration::ZERO,
        };
        let mut stop_row = None;
        let written = std::thread::scope(|scope| {
            let writer =
                scope.spawn(|| exchange.writer(RowFormatter::new(cells, width), &mut *out));
            stop_row = self.steps(
                plan,
                algorithm,
                located,
                observer,
                &exchange,
                &mut batch,
                &mut stepped,
            );
            exchange.close(batch);
            writer
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        });
        written?;
        if let Some((t, status)) = stop_row {
            write_stop_row(out, t, self.columns.len(), status)?;
        }
        out.flush()?;
        stepped.loop_time = started.elapsed();
        Ok(stepped)
    }

    /// The stepping loop: steps and records into `batch` until the last communication point,
    /// a cancellation, a failed step or a failed writer; returns the stop row (time, status)
    /// to write after the rows, if any.
    #[allow(clippy::too_many_arguments)]
    fn steps(
        &mut self,
        plan: &Plan,
        algorithm: Algorithm,
        located: &mut Located<'_>,
        observer: &dyn Observer,
        exchange: &Exchange,
        batch: &mut Batch,
        stepped: &mut Stepped,
    ) -> Option<(f64, i32)> {
        let tick = (plan.planned_steps / 200).max(1);
        for n in 0..plan.planned_steps {
            if !exchange.row_done(batch) {
                return None;
            }
            let t = plan.t0 + n as f64 * plan.h;
            let t_next = plan.t0 + (n + 1) as f64 * plan.h;
            if observer.cancelled() {
                stepped.end = Some(EarlyEnd::Cancelled { time: t });
                return Some((t_next, STATUS_CANCELLED));
            }
            match self.step_once(algorithm, located, t, t_next - t) {
                Ok(status) => {
                    record_row(batch, t_next, &self.comps, status.code());
                    stepped.rows += 1;
                    stepped.done += 1;
                }
                Err(error) => return self.failed_step(error, t, t_next, batch, stepped),
            }
            if (n + 1) % tick == 0 {
                observer.progressed(n + 1);
            }
        }
        None
    }

    /// A failed step from `t`: the model's request to end the run (a last row of the outputs
    /// then), else a stop; returns the stop row (time, status) to write, if any.
    fn failed_step(
        &mut self,
        error: CallError,
        t: f64,
        t_next: f64,
        batch: &mut Batch,
        stepped: &mut Stepped,
    ) -> Option<(f64, i32)> {
        match self.terminated_by(&error, t) {
            Some((component, time)) => {
                record_row(batch, time, &self.comps, Status::Discard.code());
                stepped.rows += 1;
                stepped.end = Some(EarlyEnd::Terminated { component, time });
                None
            }
            None => {
                let row = (t_next, error.status.code());
                stepped.stop = Some(Stop { time: t, error });
                Some(row)
            }
        }
    }

    /// Whether a failed step is the model's request to end the run: `fmi2DoStep` returned
    /// `fmi2Discard` and `fmi2GetBooleanStatus(fmi2Terminated)` says true. Then every
    /// component's outputs are read again and the component's name and its
    /// `fmi2LastSuccessfulTime` (else `t`, the step's start) are returned.
    fn terminated_by(&mut self, error: &CallError, t: f64) -> Option<(String, f64)> {
        if error.status != Status::Discard || error.function != "fmi2DoStep" {
            return None;
        }
        let k = self.comps.iter().position(|c| c.name == error.instance)?;
        let instance = &mut self.comps[k].instance;
        if !instance.get_boolean_status(StatusKind::Terminated).ok()? {
            return None;
        }
        let time = instance
            .get_real_status(StatusKind::LastSuccessfulTime)
            .ok()
            .filter(|time| time.is_finite())
            .unwrap_or(t);
        for c in self.comps.iter_mut() {
            c.get_outputs().ok()?;
        }
        Some((error.instance.clone(), time))
    }

    /// One communication step from `t` of length `step` with the chosen coupling.
    fn step_once(
        &mut self,
        algorithm: Algorithm,
        located: &mut Located<'_>,
        t: f64,
        step: f64,
    ) -> Result<Status, CallError> {
        match algorithm {
            Algorithm::Jacobi => jacobi_step(&mut self.comps, located, t, step),
            Algorithm::GaussSeidel => {
                gauss_seidel_step(&mut self.comps, located, &self.order, t, step)
            }
        }
    }

    /// `fmi2Terminate` on every component, except one that failed with `fmi2Error` or worse;
    /// a failure here is only logged.
    pub(super) fn terminate(&mut self, stop: Option<&Stop>, logger: &Logger) {
        for c in self.comps.iter_mut() {
            let failed =
                stop.is_some_and(|s| s.error.instance == c.name && s.error.status >= Status::Error);
            if !failed && let Err(e) = c.instance.terminate() {
                logger(&LogRecord {
                    instance: &c.name,
                    status: e.status,
                    category: "master",
                    message: &format!("{} during clean-up", e),
                });
            }
        }
    }
}

/// Topological order of `n` components for Gauss–Seidel: `edges` are (source, destination).
///
/// Kahn's algorithm; among ready components the lowest index (declared first) goes first; when
/// only cycles remain, the lowest-index remaining component is taken next. Self-loops are ignored.
pub fn gauss_seidel_order(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let mut indegree = vec![0usize; n];
    for &(a, b) in edges {
        if a != b {
            indegree[b] += 1;
        }
    }
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let next = (0..n)
            .find(|&i| !done[i] && indegree[i] == 0)
            .or_else(|| (0..n).find(|&i| !done[i]));
        let Some(i) = next else { break };
        done[i] = true;
        order.push(i);
        for &(a, b) in edges {
            if a == i && a != b && !done[b] {
                indegree[b] = indegree[b].saturating_sub(1);
            }
        }
    }
    order
}

/// The input tables and where the current communication point falls in each: located once per
/// point and table, for every column of it.
pub(super) struct Located<'a> {
    tables: &'a [InputTable],
    cursors: Vec<usize>,
    /// `(t.to_bits(), position)` of the last point located in each table.
    last: Vec<Option<(u64, Position)>>,
}

impl<'a> Located<'a> {
    /// No point located yet in any table.
    pub(super) fn new(tables: &'a [InputTable]) -> Self {
        Self {
            tables,
            cursors: vec![0; tables.len()],
            last: vec![None; tables.len()],
        }
    }

    /// Where `t` falls in table `table` (located once per point and table).
    fn position(&mut self, table: usize, t: f64) -> Position {
        match self.last[table] {
            Some((bits, position)) if bits == t.to_bits() => position,
            _ => {
                let position = locate(&self.tables[table].time, t, &mut self.cursors[table]);
                self.last[table] = Some((t.to_bits(), position));
                position
            }
        }
    }
}

/// Puts component `k`'s inputs from its connections' sources and its CSV columns at `t`
/// into its input buffers.
pub(super) fn apply_feeds(comps: &mut [Comp], located: &mut Located<'_>, k: usize, t: f64) {
    for l in 0..comps[k].links.len() {
        let link = comps[k].links[l];
        let v = comps[link.source]
            .outputs
            .get(link.source_kind, link.source_slot);
        let v = if link.kind == Kind::Real {
            link.factor * v + link.offset
        } else {
            v
        };
        comps[k].inputs.put(link.kind, link.slot, v);
    }
    let comp = &mut comps[k];
    for feed in &comp.feeds {
        let position = located.position(feed.table, t);
        let values = &located.tables[feed.table].columns[feed.column].1;
        let v = value_at(values, &position, feed.how);
        let v = if feed.kind == Kind::Real {
            feed.factor * v + feed.offset
        } else {
            v
        };
        comp.inputs.put(feed.kind, feed.slot, v);
    }
    for feed in &comp.text_feeds {
        let position = located.position(feed.table, t);
        let text = text_at(&located.tables[feed.table].texts[feed.column].1, &position);
        let slot = &mut comp.text_inputs.values[feed.slot];
        if slot != text {
            text.clone_into(slot);
        }
    }
}

/// One Jacobi step: every component from the outputs of `t`, then all outputs read.
fn jacobi_step(
    comps: &mut [Comp],
    located: &mut Located<'_>,
    t: f64,
    step: f64,
) -> Result<Status, CallError> {
    let mut worst = Status::Ok;
    for k in 0..comps.len() {
        // Outputs are re-read only after every component has stepped, so every link reads t_n.
        apply_feeds(comps, located, k, t);
        worst = worst.max(comps[k].set_inputs()?);
        worst = worst.max(comps[k].instance.do_step(t, step)?);
    }
    for c in comps.iter_mut() {
        worst = worst.max(c.get_outputs()?);
    }
    Ok(worst)
}

/// One Gauss–Seidel step: component after component in `order`, each from the newest outputs.
fn gauss_seidel_step(
    comps: &mut [Comp],
    located: &mut Located<'_>,
    order: &[usize],
    t: f64,
    step: f64,
) -> Result<Status, CallError> {
    let mut worst = Status::Ok;
    for &k in order {
        apply_feeds(comps, located, k, t);
        worst = worst.max(comps[k].set_inputs()?);
        worst = worst.max(comps[k].instance.do_step(t, step)?);
        worst = worst.max(comps[k].get_outputs()?);
    }
    Ok(worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_seidel_order_is_topological_with_documented_ties() {
        // 0 → 2, 1 → 2, 2 → 3: ready are 0 and 1, the first declared goes first.
        assert_eq!(
            gauss_seidel_order(4, &[(2, 3), (0, 2), (1, 2)]),
            [0, 1, 2, 3]
        );
        // 3 → 0: component 3 must come before 0.
        assert_eq!(gauss_seidel_order(4, &[(3, 0)]), [1, 2, 3, 0]);
        // A cycle 0 ↔ 1 fed by 2: 2 first, then the cycle broken at 0.
        assert_eq!(gauss_seidel_order(3, &[(0, 1), (1, 0), (2, 0)]), [2, 0, 1]);
        // Self-loop ignored.
        assert_eq!(gauss_seidel_order(2, &[(1, 1), (1, 0)]), [1, 0]);
    }
}
