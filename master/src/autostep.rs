//! The error-controlled communication step (`--step auto`): a child module of
//! [`crate::engine`], so that it drives the same components, bus, observer and CSV sink as the
//! fixed-step loop without widening the engine's interface.
//!
//! The engine's fixed grid (`Setup::step`) is here the *output grid*: the master lands exactly
//! on every grid point and chooses the communication steps between them.
//!
//! One communication step from t: every FMU's state is saved (`fmi2GetFMUstate`, the
//! allocation reused after the first), the components step to t + h as the fixed loop steps
//! them (Gauss-Seidel or Jacobi, on the loop's thread), with `noSetFMUStatePriorToCurrentPoint
//! = false` (the master may restore the state it saved at t), and the coupling error is
//! estimated from the exchanged values:
//!
//! err = max over connected Real inputs i of |a_i| |y_i(t + h) - y_i(t)| / scale_i
//!
//! where y_i is the source output feeding input i, a_i the connection's unit-conversion factor
//! (1 without one), and scale_i the input's `nominal` (else the source output's, else 1, FMI's
//! default nominal). Each FMU held its input constant over the step, at its partner's value at t
//! (Jacobi, and the components stepped before the source under Gauss-Seidel) or at t + h (those
//! stepped after it); against the partner's output taken as linear over the step, the held
//! value is off by up to |y_i(t + h) - y_i(t)| either way: the estimate is that deviation in
//! units of the variable's typical magnitude, the largest over the inputs. A zero-order hold's
//! deviation is first order in h (p = 0), so the controller is
//!
//! r = SAFETY (tol / err)^(1/(p+1)), h_retry = h clamp(r, MIN_FACTOR, MAX_FACTOR)
//!
//! with SAFETY 0.9, factors 0.2..2, bounded by `--min-step` and `--max-step` (and the next
//! output point). err > tol: the states are restored (`fmi2SetFMUstate`), the exchanged values
//! put back, and the step retried with h_retry (a rejection); at the minimum step the step is
//! accepted anyway (counted as forced, warnings at the first and after every
//! [`FORCED_RUN_WARNING`] in a row). err <= tol: the next step is [`proposal`] (growth from the
//! controller's proposal, not from a sliver cut to land on an output point; none right after a
//! rejection). A non-finite output is an error naming it. Discrete (Integer, Boolean)
//! connections are exchanged but not in the norm.
//!
//! With input derivatives (`--input-derivatives`, `Setup::input_derivatives`) an input of a
//! `canInterpolateInputs` FMU is not held but follows a line over the step: interpolated
//! (Gauss-Seidel, source stepped first) from y_i(t) with slope (y_i(t + h) - y_i(t)) / h, or
//! extrapolated (before its source, Jacobi) with the last step's slope y'_i = (y_i(t) -
//! y_i(t - h_prev)) / h_prev. The estimate becomes the first-order predictor's deviation
//!
//! err = max over i of |a_i| |y_i(t + h) - y_i(t) - y'_i h| / scale_i
//!
//! with the extrapolating slope y'_i for every input given a derivative, interpolated ones
//! too: an interpolated input meets y_i(t + h) by construction, so its own slope would
//! measure nothing (err = 0 at any step: measured on strategy d, every step at the 10 ms
//! maximum and 15 times the error of a fixed 1 ms step), while the extrapolation's deviation,
//! ~ |y''| h (h + h_prev) / 2, bounds the interpolation's, |y''| h^2 / 8. Held inputs keep
//! y'_i = 0; at the first step there is no slope (0: the hold's estimate). Second order in h:
//! p = 1 ([`INTERPOLATION_ORDER`]) in the controller when every input has a derivative (one held
//! input keeps p = 0, the hold's). The slopes are those of the accepted
//! steps: a rejected attempt leaves the point before t and its step length as they were.
//!
//! Under Gauss-Seidel the terms fed by an FMU are final once it has stepped: after each FMU
//! but the last, the estimate over the terms whose sources have stepped is taken, and above
//! the tolerance the step is rejected there, before the later FMUs step (the remaining terms
//! could only raise a maximum; only the FMUs that stepped are restored). On strategy d every
//! rejection is TrainLTD's boundary forces' (the FMU stepped first), so a rejection costs a
//! TrainLTD step instead of the wagon group's 248-DOF integration (`rejected_early` in the
//! summary). Not at the smallest step, which is taken whole whatever the estimate.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use anyhow::{bail, Context as _, Result};
use model_description::VariableType;

use super::{progress, Bus, Comp, Engine, Order, Setup};
use crate::fmi::CallError;
use crate::output::{num, AutoStepSummary, Summary};

/// Safety factor of the step-size controller.
pub const SAFETY: f64 = 0.9;
/// The step never shrinks below this factor per retry ...
pub const MIN_FACTOR: f64 = 0.2;
/// ... nor grows beyond this one per accepted step.
pub const MAX_FACTOR: f64 = 2.0;
/// Order of the held inputs' deviation in h, minus one (zero-order hold: err ~ h).
pub const HOLD_ORDER: i32 = 0;
/// The same with input derivatives (`--input-derivatives`): the first-order predictor's
/// deviation is second order in h (err ~ h^2).
pub const INTERPOLATION_ORDER: i32 = 1;

/// The default tolerance of `--step auto`: on the reference system (strategy d) the cheapest
/// of those measured (1e-5 .. 3e-4) whose step refines where the boundary forces move (1e-3
/// keeps every step at 10 ms); none reached issue 16's accuracy target (docs/master.md).
pub const DEFAULT_TOLERANCE: f64 = 1e-4;
/// The default tolerance with input derivatives (`--input-derivatives`), with
/// [`DEFAULT_MAX_STEP_WITH_DERIVATIVES`]: on the reference system (strategy d) the loosest
/// measured at a 2 ms bound (1e-4, 2e-4, 3e-4) whose difference over 0-12 s from fixed 0.025 ms
/// (with input derivatives: the converged reference, docs/master.md) is no larger than fixed
/// 0.1 ms's in every Coupling item (issue 16's accuracy target); over 260 s it costs what fixed
/// 1 ms does (the wall-time target). Below about 2e-4 the estimate in the curves' flange contact
/// does not fall with the step (the boundary forces carry the wheelsets' oscillation), and the
/// steps pile up at `--min-step` (1e-4: 48965 forced over 260 s, 2e-4: 48). Chosen on that
/// scenario: another system may want another.
pub const DEFAULT_TOLERANCE_WITH_DERIVATIVES: f64 = 3e-4;
/// The default largest step with input derivatives, s (without: the output interval): at 3 ms
/// and more the first-order predictor's estimate misses part of the error (over 0-12 s on
/// strategy d, tolerance 1e-4: 0.0019 % of the peak force at 2 ms, 0.0030 % at 3 ms, 0.0086 %
/// at 10 ms) and, in the curves, rejects far more steps (tolerance 2e-4 over 260 s: 36 k at
/// 2 ms, 125 k at 3 ms).
pub const DEFAULT_MAX_STEP_WITH_DERIVATIVES: f64 = 2e-3;
/// The default smallest communication step, s.
pub const DEFAULT_MIN_STEP: f64 = 1e-6;
/// `--min-step` is at least this many rounding units (ulps) of the stop time.
pub const MIN_STEP_ULPS: f64 = 1e4;
/// After this many consecutive steps forced at `--min-step`, and every as many more, a warning.
pub const FORCED_RUN_WARNING: u64 = 1000;

/// What `--step auto` asks for.
#[derive(Debug, Clone)]
pub struct AutoStep {
    /// Largest accepted coupling-error estimate (the norm of the module doc, dimensionless).
    pub tolerance: f64,
    /// Smallest communication step, s.
    pub min_step: f64,
    /// Largest communication step, s (`None`: the output grid's step).
    pub max_step: Option<f64>,
    /// Without `max_step`: a default bound below the output grid's step, s (no warning where
    /// the grid is shorter; at least one quantum; ignored when below `min_step`), e.g.
    /// [`DEFAULT_MAX_STEP_WITH_DERIVATIVES`].
    pub default_max_step: Option<f64>,
    /// Every step a whole multiple of this, s (`--step-quantum`; `None`: any length). The
    /// output interval must be a multiple of it; `min_step` is rounded up and `max_step` down
    /// to multiples.
    pub quantum: Option<f64>,
    /// The first step tried, s (`None`: the largest).
    pub first_step: Option<f64>,
    /// Replay these step end times (s, increasing, the output grid's points among them)
    /// without error control, saving or restoring (`noSetFMUStatePriorToCurrentPoint = true`):
    /// the accepted steps of an earlier run, to check that its rollbacks left no trace.
    pub replay: Option<Vec<f64>>,
    /// Where to write the step history (`time,step,error,rejected` per accepted step);
    /// `None`: not written.
    pub history: Option<PathBuf>,
}

impl AutoStep {
    /// The defaults with this tolerance.
    pub fn new(tolerance: f64) -> AutoStep {
        AutoStep {
            tolerance,
            min_step: DEFAULT_MIN_STEP,
            max_step: None,
            default_max_step: None,
            quantum: None,
            first_step: None,
            replay: None,
            history: None,
        }
    }

    /// Checks the numbers against the output grid's step `grid` (s) and the stop time `stop`
    /// (s); returns the step bounds: `--max-step` reduced to the output interval, and with a
    /// quantum both bounds rounded to its multiples.
    fn check(&self, grid: f64, stop: f64) -> Result<Bounds> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            bail!(
                "--tolerance {}: must be a positive number",
                num(self.tolerance)
            );
        }
        if !(self.min_step.is_finite() && self.min_step > 0.0) {
            bail!(
                "--min-step {}: must be a positive number of seconds",
                num(self.min_step)
            );
        }
        // t + min_step must be a new time with a step length near min_step: a step below some
        // thousands of ulps of the time would round to another length or to no step at all.
        let ulps = self.min_step / (f64::EPSILON * stop.abs().max(1.0));
        if ulps < MIN_STEP_ULPS {
            bail!(
                "--min-step {} s: too small for times up to the stop time {} s (at least {} s: {MIN_STEP_ULPS:e} times the rounding unit of that time)",
                num(self.min_step),
                num(stop),
                num(MIN_STEP_ULPS * f64::EPSILON * stop.abs().max(1.0))
            );
        }
        if let Some(max) = self.max_step {
            if !(max.is_finite() && max > 0.0) {
                bail!(
                    "--max-step {}: must be a positive number of seconds",
                    num(max)
                );
            }
            if max > grid {
                log::warn!(
                    "--max-step {} s is above the output interval {} s: the step lands on every output point, so it is at most {} s",
                    num(max),
                    num(grid),
                    num(grid)
                );
            }
        }
        let cap = match (self.max_step, self.default_max_step) {
            (Some(m), _) => m.min(grid),
            // At least one quantum; ignored (the output interval) below --min-step, which would
            // otherwise pin every step to the smallest.
            (None, Some(d)) if d.is_finite() && d >= self.min_step => {
                d.max(self.quantum.unwrap_or(0.0)).min(grid)
            }
            (None, _) => grid,
        };
        if cap < self.min_step {
            match self.max_step {
                Some(m) if m < grid => bail!(
                    "--max-step {} s is below --min-step {} s",
                    num(m),
                    num(self.min_step)
                ),
                _ => bail!(
                    "--min-step {} s is above the output interval {} s, which bounds the step (it lands on every output point)",
                    num(self.min_step),
                    num(grid)
                ),
            }
        }
        if let Some(q) = self.quantum {
            return self.check_quantum(q, grid, cap, stop);
        }
        Ok(Bounds {
            min_step: self.min_step,
            max_step: cap,
            quanta: None,
        })
    }

    /// [`AutoStep::check`] with `--step-quantum q` (s): `cap` is the largest step before
    /// rounding, s.
    fn check_quantum(&self, q: f64, grid: f64, cap: f64, stop: f64) -> Result<Bounds> {
        if !(q.is_finite() && q > 0.0) {
            bail!(
                "--step-quantum {}: must be a positive number of seconds",
                num(q)
            );
        }
        if q / (f64::EPSILON * stop.abs().max(1.0)) < MIN_STEP_ULPS {
            bail!(
                "--step-quantum {} s: too small for times up to the stop time {} s (at least {} s: {MIN_STEP_ULPS:e} times the rounding unit of that time)",
                num(q),
                num(stop),
                num(MIN_STEP_ULPS * f64::EPSILON * stop.abs().max(1.0))
            );
        }
        // Every output point must be a whole number of quanta from the start, or the steps
        // could not land on it.
        let per = grid / q;
        let per_output = per.round();
        if per_output < 1.0 || (per - per_output).abs() > QUANTUM_REL_TOL * per_output {
            bail!(
                "--step-quantum {} s: the output interval {} s is not a whole multiple of it, so the steps could not land on every output point; choose a quantum that divides the output interval",
                num(q),
                num(grid)
            );
        }
        // The slack keeps a bound that is a multiple up to rounding (0.001 / 2.5e-5) whole.
        let n_max = (cap / q * (1.0 + QUANTUM_REL_TOL)).floor();
        if n_max < 1.0 {
            bail!(
                "--max-step {} s is below --step-quantum {} s",
                num(cap),
                num(q)
            );
        }
        let n_min = (self.min_step / q * (1.0 - QUANTUM_REL_TOL))
            .ceil()
            .max(1.0);
        if n_min > n_max {
            bail!(
                "--min-step {} s rounded up to a multiple of --step-quantum {} s is above the largest step {} s",
                num(self.min_step),
                num(q),
                num(n_max * q)
            );
        }
        Ok(Bounds {
            min_step: n_min * q,
            max_step: n_max * q,
            quanta: Some(Quanta {
                q,
                per_output: per_output as u64,
                n_min: n_min as u64,
                n_max: n_max as u64,
            }),
        })
    }
}

/// Relative slack for "a whole multiple of the quantum" (the output interval, the bounds):
/// decimal steps such as 0.01 / 2.5e-5 are whole only up to rounding.
pub const QUANTUM_REL_TOL: f64 = 1e-9;

/// The step bounds of a run, after [`AutoStep::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bounds {
    /// Smallest and largest communication step, s (multiples of the quantum when there is one).
    min_step: f64,
    max_step: f64,
    quanta: Option<Quanta>,
}

/// Steps in whole quanta: `q` s each, `per_output` of them from one output point to the next,
/// every step `n_min` to `n_max` of them (but the last before an output point, which takes
/// what is left).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Quanta {
    q: f64,
    per_output: u64,
    n_min: u64,
    n_max: u64,
}

impl Quanta {
    /// The whole quanta of a proposed step `h` (s), within the bounds: rounded down (never
    /// longer than proposed), the slack keeping a step that is a multiple up to rounding.
    #[inline]
    fn of(&self, h: f64) -> u64 {
        ((h / self.q * (1.0 + QUANTUM_REL_TOL)).floor() as u64).clamp(self.n_min, self.n_max)
    }
}

/// The step (in quanta) from a point `remaining` quanta before the next output point, for a
/// controller step of `n` quanta: all that is left if it fits, half of it (rounded up) if less
/// than two steps are left (no sliver), else `n`.
#[inline]
fn quanta_to_take(n: u64, remaining: u64) -> u64 {
    if remaining <= n {
        remaining
    } else if remaining < 2 * n {
        remaining.div_ceil(2)
    } else {
        n
    }
}

/// Refuses `--step auto` for a system with an FMU that cannot restore its state or take
/// variable steps, naming it (call before instantiating: cheap).
pub fn check_capable(setup: &Setup) -> Result<()> {
    for c in &setup.components {
        let cs = c.fmu.description.co_simulation.as_ref();
        let missing: Vec<&str> = [
            (
                "canGetAndSetFMUstate",
                cs.is_some_and(|cs| cs.can_get_and_set_fmu_state),
            ),
            (
                "canHandleVariableCommunicationStepSize",
                cs.is_some_and(|cs| cs.can_handle_variable_communication_step_size),
            ),
        ]
        .into_iter()
        .filter(|(_, has)| !has)
        .map(|(n, _)| n)
        .collect();
        if !missing.is_empty() {
            bail!(
                "--step auto: FMU \"{}\" ({}) does not declare {} in its modelDescription, so the master cannot roll its steps back; use a fixed --step",
                c.name,
                c.fmu.file_name,
                missing.join(" and ")
            );
        }
    }
    Ok(())
}

/// One Real input in the error norm: its bus slot, the weight |a| / scale, and the source
/// output's name for errors (`FMU "B" (Oscillator.fmu) output "x"`).
struct Term {
    slot: usize,
    weight: f64,
    source: String,
    /// The component whose output feeds it (its index in the stepping order).
    source_comp: usize,
    /// With input derivatives: `Some(interpolated)` (see `InputDerivs`); `None`: held.
    deriv: Option<bool>,
}

/// The controller's p: second order (p = 1) only when every term's input is given a
/// derivative; one held term (an FMU that cannot interpolate, in a mixed system) keeps its
/// first-order deviation, for which p = 1's square-root factor would retry steps still too long.
fn controller_order(derivs: bool, terms: &[Term]) -> i32 {
    if derivs && terms.iter().all(|t| t.deriv.is_some()) {
        INTERPOLATION_ORDER
    } else {
        HOLD_ORDER
    }
}

fn real_nominal(v: &model_description::ScalarVariable) -> Option<f64> {
    match &v.kind {
        VariableType::Real { nominal, .. } => *nominal,
        _ => None,
    }
}

/// The error norm's terms, from every component's connected Real inputs.
fn terms(comps: &[Comp]) -> Vec<Term> {
    let mut out = Vec::new();
    for c in comps {
        let md = &c.fmu.description;
        for (i, (&vr, &slot)) in c.in_real.batch.vrs.iter().zip(&c.in_real.src).enumerate() {
            let a = c.in_real.factor(i);
            let input = md
                .model_variables
                .iter()
                .find(|v| v.value_reference == vr && real_nominal(v).is_some());
            let scale = input.and_then(real_nominal).or_else(|| {
                // The source output's nominal, converted into the input's unit.
                source_nominal(comps, slot).map(|n| n * a.abs())
            });
            out.push(Term {
                slot,
                weight: a.abs() / scale.unwrap_or(1.0),
                source: source_name(comps, slot),
                source_comp: source_comp(comps, slot),
                deriv: c
                    .in_derivs
                    .at
                    .iter()
                    .find(|(j, ..)| *j == i)
                    .map(|&(.., interpolated)| interpolated),
            });
        }
    }
    out
}

/// The index of the component whose Real output is bus slot `slot` (`usize::MAX`: none, a
/// slot no component writes).
fn source_comp(comps: &[Comp], slot: usize) -> usize {
    comps
        .iter()
        .position(|c| (c.out_real_off..c.out_real_off + c.out_real.len()).contains(&slot))
        .unwrap_or(usize::MAX)
}

fn source_nominal(comps: &[Comp], slot: usize) -> Option<f64> {
    comps.iter().find_map(|c| {
        let i = slot.checked_sub(c.out_real_off)?;
        let vr = *c.out_real.get(i)?;
        c.fmu
            .description
            .model_variables
            .iter()
            .filter(|v| v.value_reference == vr)
            .find_map(real_nominal)
    })
}

/// Names the output in bus slot `slot` for errors.
fn source_name(comps: &[Comp], slot: usize) -> String {
    comps
        .iter()
        .find_map(|c| {
            let i = slot.checked_sub(c.out_real_off)?;
            let vr = *c.out_real.get(i)?;
            let name = c
                .fmu
                .description
                .model_variables
                .iter()
                .find(|v| v.value_reference == vr && matches!(v.kind, VariableType::Real { .. }))
                .map_or_else(|| format!("value reference {vr}"), |v| v.name.clone());
            Some(format!(
                "FMU \"{}\" ({}) output \"{name}\"",
                c.inst.instance_name(),
                c.fmu.file_name
            ))
        })
        .unwrap_or_else(|| format!("bus slot {slot}"))
}

/// The error norm of the module doc against the first-order predictor, and the term that
/// gives it (the first if none deviates): term i's deviation is |y(t + h) - y(t) -
/// `predicted(i)`|, the change its input was given over the step (0 held), over the terms that
/// `counted` selects; `Err(i)`: term i's value after the step is not finite (NaN or infinite),
/// which no step size mends.
#[inline]
fn estimate_predicted(
    terms: &[Term],
    before: &[f64],
    after: &[f64],
    predicted: impl Fn(usize) -> f64,
    counted: impl Fn(&Term) -> bool,
) -> Result<(f64, usize), usize> {
    let mut m = 0.0f64;
    let mut at = 0;
    for (i, t) in terms.iter().enumerate() {
        if !counted(t) {
            continue;
        }
        if !after[t.slot].is_finite() {
            return Err(i);
        }
        // Finite values whose difference overflows give +inf: rejected, never NaN.
        let e = t.weight * (after[t.slot] - before[t.slot] - predicted(i)).abs();
        if e > m {
            m = e;
            at = i;
        }
    }
    Ok((m, at))
}

/// The controller's factor for an estimate `err` against `tol`, bounded for a retry (the
/// zero-order hold's p).
#[inline]
pub fn factor(err: f64, tol: f64) -> f64 {
    factor_p(err, tol, HOLD_ORDER)
}

/// [`factor`] for an estimate of order `p` + 1 in h.
#[inline]
pub fn factor_p(err: f64, tol: f64, p: i32) -> f64 {
    ratio(err, tol, p).clamp(MIN_FACTOR, MAX_FACTOR)
}

/// The controller's unbounded ratio SAFETY (tol / err)^(1/(p+1)) (infinite at err = 0).
#[inline]
fn ratio(err: f64, tol: f64, p: i32) -> f64 {
    if err == 0.0 {
        return f64::INFINITY;
    }
    SAFETY * (tol / err).powf(1.0 / f64::from(p + 1))
}

/// The step proposed after an accepted step of `used` s with estimate `err`, s (before the
/// `--min-step`/`--max-step` bounds): `used` times the controller's ratio, at least
/// `used * MIN_FACTOR` and at most `max(used, proposed) * MAX_FACTOR`, where `proposed` is the
/// step the controller had proposed for it (s; longer than `used` when that was shortened to
/// land on an output point), so that a sliver does not cap the growth. After a rejection
/// (`rejected`), no growth: at most `used`, the usual guard against cycling between accepting
/// and rejecting.
#[inline]
pub fn proposal(used: f64, proposed: f64, err: f64, tol: f64, rejected: bool) -> f64 {
    proposal_p(used, proposed, err, tol, rejected, HOLD_ORDER)
}

/// [`proposal`] for an estimate of order `p` + 1 in h.
#[inline]
pub fn proposal_p(used: f64, proposed: f64, err: f64, tol: f64, rejected: bool, p: i32) -> f64 {
    let upper = if rejected {
        used
    } else {
        used.max(proposed) * MAX_FACTOR
    };
    (used * ratio(err, tol, p))
        .min(upper)
        .max(used * MIN_FACTOR)
}

/// One communication step of every component from `t` to `t + h` (s), as the fixed loop's
/// `Sequential` steps them, with `noSetFMUStatePriorToCurrentPoint = no_set_prior`; under
/// Gauss-Seidel, after each component but the last, `stop(k, bus)` (k the index of the
/// component just stepped, its outputs on the bus) may end the step there: `Ok(Some(k))`, the
/// later components not stepped; `Ok(None)`: every component stepped. Jacobi steps every
/// component whatever `stop` says.
#[inline]
fn step_all(
    comps: &mut [Comp],
    order: Order,
    bus: &mut Bus,
    t: f64,
    h: f64,
    no_set_prior: bool,
    stop: impl Fn(usize, &Bus) -> bool,
) -> Result<Option<usize>, CallError> {
    match order {
        Order::GaussSeidel => {
            let last = comps.len().saturating_sub(1);
            for (k, c) in comps.iter_mut().enumerate() {
                c.set_inputs(bus)?;
                c.set_table_inputs(t)?;
                c.inst.do_step_with(t, h, no_set_prior)?;
                c.get_outputs(bus)?;
                if k < last && stop(k, bus) {
                    return Ok(Some(k));
                }
            }
        }
        Order::Jacobi => {
            for c in comps.iter_mut() {
                c.set_inputs(bus)?;
                c.set_table_inputs(t)?;
                c.inst.do_step_with(t, h, no_set_prior)?;
            }
            for c in comps.iter_mut() {
                c.get_outputs(bus)?;
            }
        }
    }
    Ok(None)
}

/// The estimate of the step begun on `bus` over the terms whose source is component `upto` or
/// one stepped before it (`usize::MAX`: every term): with input derivatives the first-order
/// predictor's deviation (the module doc: the extrapolation from the last step's slope, also
/// for an interpolated input), else the held value's.
#[inline]
fn estimate_on(
    terms: &[Term],
    before: &[f64],
    bus: &Bus,
    derivs: bool,
    upto: usize,
) -> Result<(f64, usize), usize> {
    let counted = |t: &Term| upto == usize::MAX || t.source_comp <= upto;
    if derivs {
        estimate_predicted(
            terms,
            before,
            &bus.real,
            |i| {
                let term = &terms[i];
                term.deriv
                    .map_or(0.0, |_| bus.slope(term.slot, false) * bus.h)
            },
            counted,
        )
    } else {
        estimate_predicted(terms, before, &bus.real, |_| 0.0, counted)
    }
}

/// One accepted step of the history.
struct Accepted {
    t_end: f64,
    h: f64,
    err: f64,
    rejected: u32,
}

/// Counts of a run.
#[derive(Default)]
struct Stats {
    accepted: u64,
    rejected: u64,
    /// Of them, rejected under Gauss-Seidel before every component had stepped.
    rejected_early: u64,
    forced: u64,
    h_min: f64,
    h_max: f64,
    err_peak: f64,
    history: Vec<Accepted>,
}

impl Engine {
    /// Runs with the error-controlled step (module doc); writes the CSV, terminates the FMUs,
    /// returns the summary (with its `autostep` part). The output rows are those of the fixed
    /// grid of the setup's step.
    pub fn run_auto(mut self, a: &AutoStep) -> Result<Summary> {
        self.warn_stop_off_grid("output interval");
        let bounds = a.check(self.step, self.start + self.steps as f64 * self.step)?;
        let result = self.auto_steps(a, bounds);
        let sink = self.sink.take().expect("open sink");
        let written = sink.finish();
        let (wall, cpu, end, stats) = result?;
        written?;
        for c in &mut self.comps {
            c.inst.terminate()?;
        }
        let simulated = match end {
            Some(t_end) => t_end - self.start,
            None => self.steps as f64 * self.step,
        };
        if let Some(path) = &a.history {
            write_history(path, &stats.history)?;
        }
        let mut summary = Summary {
            strategy: self.strategy.clone(),
            // The mean accepted step.
            step: if stats.accepted > 0 {
                simulated / stats.accepted as f64
            } else {
                self.step
            },
            simulated_s: simulated,
            init_s: self.init_s,
            wall_s: wall,
            cpu_s: cpu,
            rt_factor: (simulated > 0.0).then(|| wall / simulated),
            steps: stats.accepted,
            bodies: self.bodies,
            dofs: self.dofs,
            force_direction: None,
            order: None,
            peak_yq: None,
            autostep: Some(AutoStepSummary {
                tolerance: a.tolerance,
                min_step: bounds.min_step,
                max_step: bounds.max_step,
                quantum: a.quantum,
                accepted: stats.accepted,
                rejected: stats.rejected,
                rejected_early: stats.rejected_early,
                forced: stats.forced,
                smallest_step: (stats.accepted > 0).then_some(stats.h_min),
                largest_step: (stats.accepted > 0).then_some(stats.h_max),
                error_peak: stats.err_peak,
                replayed: a.replay.is_some(),
            }),
        };
        if let Some(o) = self.observer.as_mut() {
            o.finish(&mut summary);
        }
        Ok(summary)
    }

    /// Wall and CPU time of the steps, `Some(end time)` if an FMU ended the simulation early,
    /// and the counts.
    #[allow(clippy::type_complexity)]
    fn auto_steps(
        &mut self,
        a: &AutoStep,
        bounds: Bounds,
    ) -> Result<(f64, f64, Option<f64>, Stats)> {
        let show = self.progress && std::io::IsTerminal::is_terminal(&std::io::stderr());
        let done = AtomicU64::new(0);
        let (stop_tx, stop_rx) = std::sync::mpsc::channel::<()>();
        let total = self.steps;
        let mut comps = std::mem::take(&mut self.comps);
        let r = std::thread::scope(|scope| {
            if show {
                let done = &done;
                scope.spawn(move || progress(total, done, stop_rx));
            }
            let cpu0 = crate::cputime::process_cpu_seconds();
            let wall0 = Instant::now();
            let mut stats = Stats {
                h_min: f64::INFINITY,
                ..Stats::default()
            };
            let result = match &a.replay {
                Some(ends) => self.replay_loop(&mut comps, ends, &done, &mut stats),
                None => self.auto_loop(&mut comps, a, bounds, &done, &mut stats),
            };
            let wall = wall0.elapsed().as_secs_f64();
            let cpu = ((crate::cputime::process_cpu_seconds() - cpu0) * 1e9).round() / 1e9;
            drop(stop_tx);
            result.map(|end| (wall, cpu, end, stats))
        });
        self.comps = comps;
        r
    }

    /// After an accepted step to `t_next` (s): observe, record at output points.
    #[inline]
    fn after_step(
        &mut self,
        comps: &mut Vec<Comp>,
        t_next: f64,
        output_point: bool,
        since_output: &mut u64,
    ) -> Result<()> {
        self.observe_with(comps, t_next)?;
        if output_point {
            *since_output += 1;
            if *since_output == self.output_every {
                *since_output = 0;
                self.record_with(comps, t_next)?;
            }
        }
        Ok(())
    }

    /// An FMU ended the simulation at `t_end` (s): the row there, as the fixed loop does.
    fn ended(&mut self, comps: &mut Vec<Comp>, e: &CallError, t_end: f64) -> Result<Option<f64>> {
        log::warn!(
            "FMU \"{}\" ({}) ended the simulation at t = {} s (fmi2DoStep returned fmi2Discard with fmi2Terminated; see its log above); the run ends there",
            e.instance,
            e.fmu,
            num(t_end)
        );
        self.observe_with(comps, t_end)?;
        self.record_with(comps, t_end)?;
        Ok(Some(t_end))
    }

    fn auto_loop(
        &mut self,
        comps: &mut Vec<Comp>,
        a: &AutoStep,
        bounds: Bounds,
        done: &AtomicU64,
        stats: &mut Stats,
    ) -> Result<Option<f64>> {
        let terms = terms(comps);
        let order = self.order;
        let tol = a.tolerance;
        let Bounds {
            min_step,
            max_step,
            quanta,
        } = bounds;
        let mut before = Bus {
            real: self.bus.real.clone(),
            int: self.bus.int.clone(),
            boolean: self.bus.boolean.clone(),
            ..Bus::default()
        };
        // With input derivatives the estimate is the first-order predictor's (module doc).
        let derivs = !self.bus.at_t.is_empty();
        let p = controller_order(derivs, &terms);
        let mut h_ctrl = a.first_step.unwrap_or(max_step).clamp(min_step, max_step);
        let mut since_output = 0u64;
        // Consecutive steps forced at --min-step.
        let mut forced_run = 0u64;
        let start = self.start;
        let mut t = start;
        // With a quantum: quanta from the start to t (times are start + m q, exact multiples,
        // as a fixed grid of the quantum computes them, but the output points, which are the
        // output grid's own), and the step in quanta (`n`, h = n q).
        let mut m = 0u64;
        let mut n = 0u64;
        for k in 0..self.steps {
            let t_grid = self.start + (k + 1) as f64 * self.step;
            let m_grid = quanta.map_or(0, |qs| (k + 1) * qs.per_output);
            let mut at_grid = false;
            while !at_grid {
                let remaining = t_grid - t;
                // Land on the grid point; split the last two steps evenly rather than leave
                // a sliver.
                let mut h = if let Some(qs) = quanta {
                    n = quanta_to_take(qs.of(h_ctrl), m_grid - m);
                    n as f64 * qs.q
                } else if remaining <= h_ctrl * (1.0 + 1e-9) {
                    remaining
                } else if remaining < 2.0 * h_ctrl {
                    0.5 * remaining
                } else {
                    h_ctrl
                };
                // Whether a step of h (n quanta) lands on the grid point, and where it ends.
                let lands = |h: f64, n: u64| match quanta {
                    Some(_) => m + n >= m_grid,
                    None => h >= remaining,
                };
                let end = |h: f64, n: u64| match quanta {
                    _ if lands(h, n) => t_grid,
                    Some(qs) => start + (m + n) as f64 * qs.q,
                    None => t + h,
                };
                for c in comps.iter_mut() {
                    c.inst.save_state()?;
                }
                before.real.copy_from_slice(&self.bus.real);
                before.int.copy_from_slice(&self.bus.int);
                before.boolean.copy_from_slice(&self.bus.boolean);
                let mut rejected = 0u32;
                let err = loop {
                    let t_next = end(h, n);
                    if t_next <= t {
                        bail!(
                            "--step auto: the step of {} s from t = {} s does not advance the time (master bug: --min-step is checked against the stop time)",
                            num(h),
                            num(t)
                        );
                    }
                    let smallest = match quanta {
                        Some(qs) => n <= qs.n_min,
                        None => h <= min_step * (1.0 + 1e-9),
                    };
                    self.bus.begin_step(t_next - t);
                    // Under Gauss-Seidel a step whose estimate over the terms fed by the
                    // components stepped so far exceeds the tolerance already is rejected
                    // before the others step (the rest of the terms can only raise a maximum):
                    // a rejection then costs the first components' step only. Not at the
                    // smallest step, which is taken whatever the estimate.
                    let early = !smallest;
                    let stepped = step_all(
                        comps,
                        order,
                        &mut self.bus,
                        t,
                        t_next - t,
                        false,
                        |k, bus| {
                            early
                                && matches!(
                                    estimate_on(&terms, &before.real, bus, derivs, k),
                                    Ok((e, _)) if e > tol
                                )
                        },
                    );
                    let stopped_after = match stepped {
                        Ok(k) => k,
                        Err(e) => {
                            return match e.ended_at {
                                Some(t_end) => self.ended(comps, &e, t_end),
                                None => Err(e.into()),
                            };
                        }
                    };
                    let upto = stopped_after.unwrap_or(usize::MAX);
                    let estimated = estimate_on(&terms, &before.real, &self.bus, derivs, upto);
                    let (err, worst) = match estimated {
                        Ok(e) => e,
                        Err(i) => {
                            let term = &terms[i];
                            bail!(
                                "--step auto: {} is {} after the step from t = {} s to {} s (it was {}); a non-finite value cannot be controlled by the step size",
                                term.source,
                                self.bus.real[term.slot],
                                num(t),
                                num(t_next),
                                before.real[term.slot]
                            );
                        }
                    };
                    if err <= tol {
                        forced_run = 0;
                        break err;
                    }
                    if smallest {
                        if stats.forced == 0 {
                            log::warn!(
                                "--step auto: at t = {} s the coupling-error estimate {err:.3e} exceeds the tolerance {tol:e} at the smallest step {} s; accepted anyway (counted in the summary as forced)",
                                num(t),
                                num(min_step)
                            );
                        }
                        stats.forced += 1;
                        forced_run += 1;
                        if forced_run.is_multiple_of(FORCED_RUN_WARNING) {
                            log::warn!(
                                "--step auto: {forced_run} consecutive steps forced at --min-step {} s up to t = {} s (estimate {err:.3e}, tolerance {tol:e}): the coupling error does not fall with the step here; a larger --tolerance or a fixed --step may serve better",
                                num(min_step),
                                num(t_next)
                            );
                        }
                        break err;
                    }
                    let h_new = match quanta {
                        Some(qs) => {
                            // factor < 1 here (err > tol), so the step shrinks by a quantum at least.
                            n = qs.of(h * factor_p(err, tol, p));
                            n as f64 * qs.q
                        }
                        None => (h * factor_p(err, tol, p)).max(min_step),
                    };
                    log::debug!(
                        "--step auto: rejected the step from t = {} s of {} s: estimate {err:.3e} > tolerance {tol:e} (the deviation of {}{}); retrying with {} s",
                        num(t),
                        num(t_next - t),
                        terms[worst].source,
                        match stopped_after {
                            Some(k) => format!(
                                ", before FMU \"{}\" stepped",
                                comps[k + 1].inst.instance_name()
                            ),
                            None => String::new(),
                        },
                        num(h_new)
                    );
                    // Only the components that stepped changed state.
                    let restored = stopped_after.map_or(comps.len(), |k| k + 1);
                    for c in comps[..restored].iter_mut() {
                        c.inst.restore_state()?;
                    }
                    if stopped_after.is_some() {
                        stats.rejected_early += 1;
                    }
                    self.bus.real.copy_from_slice(&before.real);
                    self.bus.int.copy_from_slice(&before.int);
                    self.bus.boolean.copy_from_slice(&before.boolean);
                    stats.rejected += 1;
                    rejected += 1;
                    h = h_new;
                };
                self.bus.accept_step();
                at_grid = lands(h, n);
                let t_next = end(h, n);
                let used = t_next - t;
                h_ctrl =
                    proposal_p(used, h_ctrl, err, tol, rejected > 0, p).clamp(min_step, max_step);
                stats.accepted += 1;
                stats.h_min = stats.h_min.min(used);
                stats.h_max = stats.h_max.max(used);
                stats.err_peak = stats.err_peak.max(err);
                if a.history.is_some() {
                    stats.history.push(Accepted {
                        t_end: t_next,
                        h: used,
                        err,
                        rejected,
                    });
                }
                self.after_step(comps, t_next, at_grid, &mut since_output)?;
                t = t_next;
                m += n;
            }
            done.store(k + 1, Ordering::Relaxed);
        }
        Ok(None)
    }

    fn replay_loop(
        &mut self,
        comps: &mut Vec<Comp>,
        ends: &[f64],
        done: &AtomicU64,
        stats: &mut Stats,
    ) -> Result<Option<f64>> {
        let mut since_output = 0u64;
        let mut t = self.start;
        let mut next = ends.iter().copied().peekable();
        for k in 0..self.steps {
            let t_grid = self.start + (k + 1) as f64 * self.step;
            loop {
                let t_next = match next.next() {
                    Some(x) if x > t && x <= t_grid => x,
                    Some(x) => bail!(
                        "replay: step end {} s is not between {} s and the next output point {} s",
                        num(x),
                        num(t),
                        num(t_grid)
                    ),
                    None => bail!("replay: no step end after {} s", num(t)),
                };
                self.bus.begin_step(t_next - t);
                if let Err(e) = step_all(
                    comps,
                    self.order,
                    &mut self.bus,
                    t,
                    t_next - t,
                    true,
                    |_, _| false,
                ) {
                    return match e.ended_at {
                        Some(t_end) => self.ended(comps, &e, t_end),
                        None => Err(e.into()),
                    };
                }
                self.bus.accept_step();
                let h = t_next - t;
                stats.accepted += 1;
                stats.h_min = stats.h_min.min(h);
                stats.h_max = stats.h_max.max(h);
                let at_grid = t_next == t_grid;
                self.after_step(comps, t_next, at_grid, &mut since_output)?;
                t = t_next;
                if at_grid {
                    break;
                }
            }
            done.store(k + 1, Ordering::Relaxed);
        }
        Ok(None)
    }
}

fn write_history(path: &std::path::Path, history: &[Accepted]) -> Result<()> {
    let mut text = String::with_capacity(40 * history.len() + 32);
    text.push_str("time,step,error,rejected\n");
    for s in history {
        let _ = writeln!(
            text,
            "{},{},{},{}",
            num(s.t_end),
            num(s.h),
            num(s.err),
            s.rejected
        );
    }
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// Reads the step end times of a step history written by a run (its `time` column).
pub fn read_history(path: &std::path::Path) -> Result<Vec<f64>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    text.lines()
        .enumerate()
        .skip(1)
        .map(|(i, line)| {
            let cell = line.split(',').next().unwrap_or("");
            cell.parse::<f64>()
                .with_context(|| format!("{}: line {}: time {cell:?}", path.display(), i + 1))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_held_input_keeps_the_holds_order() {
        let term = |deriv| Term {
            slot: 0,
            weight: 1.0,
            source: String::new(),
            source_comp: 0,
            deriv,
        };
        let all = [term(Some(true)), term(Some(false))];
        let mixed = [term(Some(true)), term(None)];
        assert_eq!(controller_order(true, &all), INTERPOLATION_ORDER);
        assert_eq!(controller_order(true, &mixed), HOLD_ORDER);
        assert_eq!(controller_order(false, &all), HOLD_ORDER);
    }

    #[test]
    fn factor_is_bounded_and_first_order() {
        // err ~ h: halving the estimate's excess halves the step, within the bounds.
        assert_eq!(factor(0.0, 1e-3), MAX_FACTOR);
        assert!((factor(1e-3, 1e-3) - SAFETY).abs() < 1e-15);
        assert!((factor(2e-3, 1e-3) - 0.45).abs() < 1e-15);
        assert_eq!(factor(1.0, 1e-3), MIN_FACTOR);
        assert_eq!(factor(1e-9, 1e-3), MAX_FACTOR);
    }

    #[test]
    fn a_sliver_landing_on_an_output_point_does_not_cap_the_growth() {
        // The controller proposed 2 ms; the step was cut to 10 us to land on an output point
        // with an estimate of a thousandth of the tolerance: the next proposal grows from the
        // 2 ms (to 4 ms), not from the sliver (which would give 20 us).
        assert_eq!(proposal(1e-5, 2e-3, 1e-6, 1e-3, false), 4e-3);
        assert_eq!(proposal(1e-5, 2e-3, 0.0, 1e-3, false), 4e-3);
        // An estimate at the tolerance after a sliver: 0.9 times the sliver, not more.
        assert!((proposal(1e-5, 2e-3, 1e-3, 1e-3, false) - 0.9e-5).abs() < 1e-18);
        // A full step: growth from itself, at most twice.
        assert_eq!(proposal(2e-3, 2e-3, 1e-6, 1e-3, false), 4e-3);
        assert!((proposal(2e-3, 2e-3, 0.9e-3, 1e-3, false) - 2e-3).abs() < 1e-15);
        // Shrinking at most to a fifth.
        assert!((proposal(2e-3, 2e-3, 1.0, 1e-3, false) - 4e-4).abs() < 1e-15);
    }

    #[test]
    fn no_growth_right_after_a_rejection() {
        // The step was accepted after a retry: the next is no longer, however small the
        // estimate, but it may still shrink.
        assert_eq!(proposal(1e-3, 1e-3, 1e-6, 1e-3, true), 1e-3);
        assert_eq!(proposal(1e-3, 1e-3, 0.0, 1e-3, true), 1e-3);
        assert!((proposal(1e-3, 1e-3, 0.9e-3, 1e-3, true) - 1e-3).abs() < 1e-15);
        assert!((proposal(1e-3, 1e-3, 1.8e-3, 1e-3, true) - 0.5e-3).abs() < 1e-15);
    }

    #[test]
    fn decimal_quanta_divide_decimal_bounds() {
        // 0.01 / 2.5e-5 and 0.001 / 2.5e-5 are whole only up to rounding: 400 and 40 quanta,
        // and the default --min-step (1e-6) rounds up to one quantum.
        let a = AutoStep {
            quantum: Some(2.5e-5),
            max_step: Some(1e-3),
            ..AutoStep::new(1e-4)
        };
        let b = a.check(0.01, 260.0).unwrap();
        let qs = b.quanta.unwrap();
        assert_eq!((qs.per_output, qs.n_min, qs.n_max), (400, 1, 40));
        assert_eq!((b.min_step, b.max_step), (2.5e-5, 40.0 * 2.5e-5));
        // A proposal is rounded down to whole quanta, within the bounds.
        assert_eq!(qs.of(1e-3), 40);
        assert_eq!(qs.of(0.9e-3), 36);
        assert_eq!(qs.of(7.4e-5), 2);
        assert_eq!(qs.of(3.0 * 2.5e-5), 3);
        assert_eq!(qs.of(1e-7), 1);
        assert_eq!(qs.of(1.0), 40);
        // --min-step between quanta rounds up.
        let a = AutoStep {
            quantum: Some(2.5e-5),
            min_step: 6e-5,
            ..AutoStep::new(1e-4)
        };
        assert_eq!(a.check(0.01, 260.0).unwrap().quanta.unwrap().n_min, 3);
        // Without a quantum the bounds are as given.
        let b = AutoStep::new(1e-4).check(0.01, 260.0).unwrap();
        assert_eq!((b.min_step, b.max_step, b.quanta), (1e-6, 0.01, None));
    }

    #[test]
    fn a_default_max_step_bounds_the_step_below_the_output_interval_only() {
        let with = |max_step, default, min_step, grid| {
            let a = AutoStep {
                max_step,
                default_max_step: default,
                min_step,
                ..AutoStep::new(1e-4)
            };
            a.check(grid, 260.0).unwrap().max_step
        };
        // Input derivatives' 2 ms below a 10 ms grid; a grid shorter than it wins; a given
        // --max-step wins over it; below --min-step it is ignored (the grid bounds).
        assert_eq!(with(None, Some(2e-3), 1e-6, 0.01), 2e-3);
        assert_eq!(with(None, Some(2e-3), 1e-6, 1e-3), 1e-3);
        assert_eq!(with(Some(5e-3), Some(2e-3), 1e-6, 0.01), 5e-3);
        assert_eq!(with(None, Some(2e-3), 4e-3, 0.01), 0.01);
        assert_eq!(with(None, None, 1e-6, 0.01), 0.01);
        // A quantum above it: one quantum, not a refusal naming a --max-step nobody gave.
        let a = AutoStep {
            default_max_step: Some(2e-3),
            quantum: Some(5e-3),
            ..AutoStep::new(1e-4)
        };
        let b = a.check(0.01, 260.0).unwrap();
        assert_eq!((b.max_step, b.quanta.unwrap().n_max), (5e-3, 1));
    }

    #[test]
    fn the_last_quanta_before_an_output_point_are_shared_not_left_as_a_sliver() {
        assert_eq!(quanta_to_take(4, 400), 4);
        assert_eq!(quanta_to_take(4, 8), 4);
        // Steps of 4: with 7 left, 4 then 3; with 5 left, 3 then 2 (not 4 then 1).
        assert_eq!(quanta_to_take(4, 7), 4);
        assert_eq!(quanta_to_take(4, 5), 3);
        assert_eq!(quanta_to_take(4, 4), 4);
        assert_eq!(quanta_to_take(4, 1), 1);
        assert_eq!(quanta_to_take(1, 1), 1);
    }

    fn terms_from(comps: &[usize]) -> Vec<Term> {
        comps
            .iter()
            .enumerate()
            .map(|(slot, &c)| Term {
                slot,
                weight: (slot + 1) as f64,
                source: format!("t{slot}"),
                source_comp: c,
                deriv: None,
            })
            .collect()
    }

    #[test]
    fn a_non_finite_value_is_no_estimate() {
        let t = terms_from(&[0, 1]);
        let estimate = |before: [f64; 2], after: [f64; 2]| {
            let bus = Bus {
                real: after.to_vec(),
                ..Bus::default()
            };
            estimate_on(&t, &before, &bus, false, usize::MAX)
        };
        assert_eq!(estimate([1.0, 0.0], [0.5, 0.5]), Ok((1.0, 1)));
        assert_eq!(estimate([0.0, 0.0], [0.0, f64::NAN]), Err(1));
        assert_eq!(estimate([0.0, 0.0], [f64::INFINITY, 0.0]), Err(0));
        // An overflowing difference of finite values is a large estimate, not an error.
        assert_eq!(
            estimate([-f64::MAX, 0.0], [f64::MAX, 0.0]),
            Ok((f64::INFINITY, 0))
        );
    }

    #[test]
    fn the_estimate_over_the_first_sources_never_exceeds_the_whole() {
        // Terms fed by components 0, 1, 0, 2; the estimate up to component k is the largest
        // deviation of the terms whose source is k or earlier, so an early rejection (partial
        // estimate above the tolerance) is one the whole estimate would make too.
        let t = terms_from(&[0, 1, 0, 2]);
        let before = [0.0; 4];
        let bus = |after: [f64; 4]| Bus {
            real: after.to_vec(),
            ..Bus::default()
        };
        let b = bus([0.1, 0.5, 0.2, 0.05]);
        // Weights 1, 2, 3, 4: deviations 0.1, 1.0, 0.6, 0.2.
        let upto = |k| estimate_on(&t, &before, &b, false, k).unwrap();
        let (e0, at0) = upto(0);
        assert!((e0 - 0.6).abs() < 1e-15 && at0 == 2, "{e0} {at0}");
        assert_eq!(upto(1), (1.0, 1));
        assert_eq!(upto(2), upto(usize::MAX));
        for k in 0..3 {
            assert!(upto(k).0 <= upto(usize::MAX).0);
        }
    }
}
