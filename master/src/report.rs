//! The study's `report.md` ([`markdown`]) and the few columns of each run it and the plots use
//! ([`Series`], read from the run's `results.csv` row by row).
//!
//! The report puts the runs beside the seed study's own figures (Tables 1 and 2, quoted from
//! `master/data/seed_study.toml`, built in), gives the peak Y/Q per wagon, curve and run against
//! the limit 0.8 and Nadal's limit, and each run's differences from strategy b (or, without b,
//! from the d run at the finest step): the speed of wagon 120, the boundary forces, the peaks.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{anyhow, Context as _, Result};

use crate::output::{num, Summary};
use crate::strategy::{ForceDirection, Strategy};
use crate::study::StudyRun;

/// The seed study's figures (Tables 1 and 2, the limits), with their source.
pub const SEED_STUDY_TOML: &str = include_str!("../data/seed_study.toml");
const SEED_STUDY_FILE: &str = "master/data/seed_study.toml";

/// The seed study's figures as printed.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedStudy {
    pub citation: String,
    /// The simulated trip of Table 2, s.
    pub simulated_s: f64,
    pub machine: String,
    pub note: String,
    pub table1: Vec<SeedModel>,
    pub table2: Vec<SeedCost>,
    pub limits: Limits,
}

/// A row of the seed's Table 1.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedModel {
    pub strategy: String,
    pub name: String,
    pub bodies: i64,
    pub dofs: i64,
}

/// A row of the seed's Table 2.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedCost {
    pub strategy: String,
    /// Communication step, s (d only).
    pub step: Option<f64>,
    /// CPU and wall-clock time, s, and the real-time factor, each as printed.
    pub cpu_s: Printed,
    pub wall_s: Printed,
    pub rt_factor: Printed,
}

/// A figure as the seed printed it (a TOML string, so that `14517.0` stays `14517.0`), with
/// its value.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(try_from = "String")]
pub struct Printed {
    pub text: String,
    pub value: f64,
}

impl TryFrom<String> for Printed {
    type Error = String;
    fn try_from(text: String) -> std::result::Result<Printed, String> {
        match text.trim().parse::<f64>() {
            Ok(value) if value.is_finite() => Ok(Printed { text, value }),
            _ => Err(format!("{text:?} is not a number as printed")),
        }
    }
}

/// The derailment limits the report states.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// The Y/Q limit of the seed.
    pub yq_limit: f64,
    /// Maximum flange angle of the wheel profile, degrees (Nadal).
    pub nadal_flange_angle_deg: f64,
    /// Wheel-rail friction coefficient (Nadal).
    pub nadal_mu: f64,
}

impl SeedStudy {
    /// The built-in figures; an error names the file and the key.
    pub fn load() -> Result<SeedStudy> {
        toml::from_str(SEED_STUDY_TOML).map_err(|e| anyhow!("{SEED_STUDY_FILE}: {e}"))
    }

    /// Nadal's limit (tan d - mu) / (1 + mu tan d) at the flange angle d.
    pub fn nadal(&self) -> f64 {
        let t = self.limits.nadal_flange_angle_deg.to_radians().tan();
        let mu = self.limits.nadal_mu;
        (t - mu) / (1.0 + mu * t)
    }

    /// The Table 2 row of a strategy (for d, at this step within a relative 1e-9).
    pub fn cost(&self, strategy: &str, step: f64) -> Option<&SeedCost> {
        self.table2.iter().find(|c| {
            c.strategy == strategy
                && match c.step {
                    Some(h) => crate::input::isclose(h, step),
                    None => strategy != "d",
                }
        })
    }

    pub fn model(&self, strategy: &str) -> Option<&SeedModel> {
        self.table1.iter().find(|m| m.strategy == strategy)
    }
}

/// The wagons the Y/Q plots show, as the seed's Figures 5 and 6: 120 (leading the group) and
/// 118 (inside it).
pub const PLOTTED_WAGONS: [u32; 2] = [120, 118];

/// The group's wagons, from the front.
pub const GROUP_WAGONS: [u32; 4] = [120, 119, 118, 117];

/// One wagon's columns: its carbody position and its leading wheelset's curvature and wheels.
#[derive(Debug, Clone, Default)]
pub struct WagonSeries {
    pub number: u32,
    /// `wagon[k].s`, m.
    pub s: Vec<f64>,
    /// `wagon[k].axle[1].curvature`, 1/m (positive: left-hand curve).
    pub curvature: Vec<f64>,
    /// `wagon[k].axle[1].left.YQ2m`, `.right.YQ2m`.
    pub left: Vec<f64>,
    pub right: Vec<f64>,
}

/// The columns of a run the report and the plots use, at the run's output rows.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// s.
    pub time: Vec<f64>,
    /// `front.s` (m) and `front.v` (m/s): wagon 120's carbody centre.
    pub front_s: Vec<f64>,
    pub front_v: Vec<f64>,
    /// `boundary.front.force`, `boundary.rear.force` (couplers 120 and 116), N, tension positive.
    pub front_force: Vec<f64>,
    pub rear_force: Vec<f64>,
    /// [`PLOTTED_WAGONS`], in that order.
    pub wagons: Vec<WagonSeries>,
    /// Each of [`GROUP_WAGONS`] with its leading wheelset's curvature at the last row, 1/m:
    /// nonzero when the run stopped inside a curve.
    pub end_curvature: Vec<(u32, f64)>,
}

impl Series {
    /// Reads the columns from a strategy's `results.csv`, one row at a time.
    pub fn read(path: &Path) -> Result<Series> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let header = rdr
            .headers()
            .with_context(|| format!("{}: no header", path.display()))?
            .clone();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| anyhow!("{}: no column {name}", path.display()))
        };
        let mut names = vec![
            "time".to_string(),
            "front.s".into(),
            "front.v".into(),
            "boundary.front.force".into(),
            "boundary.rear.force".into(),
        ];
        for k in PLOTTED_WAGONS {
            names.push(format!("wagon[{k}].s"));
            names.push(format!("wagon[{k}].axle[1].curvature"));
            names.push(format!("wagon[{k}].axle[1].left.YQ2m"));
            names.push(format!("wagon[{k}].axle[1].right.YQ2m"));
        }
        for k in GROUP_WAGONS {
            names.push(format!("wagon[{k}].axle[1].curvature"));
        }
        let cols: Vec<usize> = names.iter().map(|n| col(n)).collect::<Result<_>>()?;
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.with_context(|| format!("{}: row {}", path.display(), i + 2))?;
            for ((&c, v), name) in cols.iter().zip(values.iter_mut()).zip(&names) {
                let cell = rec.get(c).unwrap_or("");
                v.push(cell.parse::<f64>().map_err(|_| {
                    anyhow!(
                        "{}: line {}, column {name}: {cell:?} is not a number",
                        path.display(),
                        i + 2
                    )
                })?);
            }
        }
        let mut it = values.into_iter();
        let mut next = || it.next().expect("one vector per column");
        let (time, front_s, front_v, front_force, rear_force) =
            (next(), next(), next(), next(), next());
        let wagons = PLOTTED_WAGONS
            .iter()
            .map(|&number| WagonSeries {
                number,
                s: next(),
                curvature: next(),
                left: next(),
                right: next(),
            })
            .collect();
        let end_curvature = GROUP_WAGONS
            .iter()
            .map(|&k| (k, next().last().copied().unwrap_or(0.0)))
            .collect();
        Ok(Series {
            time,
            front_s,
            front_v,
            front_force,
            rear_force,
            wagons,
            end_curvature,
        })
    }

    pub fn wagon(&self, number: u32) -> Option<&WagonSeries> {
        self.wagons.iter().find(|w| w.number == number)
    }

    /// Whether wagon `number`'s leading wheelset was still in a curve at the last row.
    pub fn ends_in_curve(&self, number: u32) -> bool {
        self.end_curvature
            .iter()
            .any(|&(k, c)| k == number && c != 0.0)
    }
}

/// A curve as a wheelset sees it: the rows `first..=last` where its curvature is nonzero with
/// one sign (the railway summary's windows, at the output rows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Curve {
    pub first: usize,
    pub last: usize,
    /// +1: left-hand (the right wheel is outer), -1: right-hand.
    pub sign: i8,
    /// 1 / the largest |curvature| in the window, m.
    pub radius: f64,
}

/// The curves in a curvature series, in the order entered.
pub fn curves(curvature: &[f64]) -> Vec<Curve> {
    let mut out: Vec<Curve> = Vec::new();
    let mut sign_before = 0i8;
    for (i, &k) in curvature.iter().enumerate() {
        let sign = if k > 0.0 {
            1
        } else if k < 0.0 {
            -1
        } else {
            0
        };
        if sign != 0 {
            if sign != sign_before {
                out.push(Curve {
                    first: i,
                    last: i,
                    sign,
                    radius: f64::INFINITY,
                });
            }
            let c = out.last_mut().expect("pushed at entry");
            c.last = i;
            c.radius = c.radius.min(1.0 / k.abs());
        }
        sign_before = sign;
    }
    out
}

/// `ys` at `t`, linear between the rows of `ts` (ascending); `None` outside them.
fn at(ts: &[f64], ys: &[f64], t: f64) -> Option<f64> {
    let (&t0, &t1) = (ts.first()?, ts.last()?);
    if t < t0 - 1e-9 * t0.abs().max(1.0) || t > t1 + 1e-9 * t1.abs().max(1.0) {
        return None;
    }
    let j = ts.partition_point(|&x| x < t);
    if j < ts.len() && crate::input::isclose(ts[j], t) {
        return Some(ys[j]);
    }
    if j == 0 {
        return Some(ys[0]);
    }
    if j == ts.len() {
        return Some(ys[j - 1]);
    }
    let w = (t - ts[j - 1]) / (ts[j] - ts[j - 1]);
    Some(ys[j - 1] + w * (ys[j] - ys[j - 1]))
}

/// A run against the reference over their common time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Differences {
    /// Largest |front.v - reference|, m/s.
    pub speed: f64,
    /// Largest |boundary force - reference|, N (front: coupler 120, rear: coupler 116).
    pub front_force: f64,
    pub rear_force: f64,
    /// The reference's largest |boundary force| over the same rows, N.
    pub front_peak: f64,
    pub rear_peak: f64,
    /// The rows compared.
    pub rows: usize,
}

/// `run` against `reference` at the run's rows inside the reference's time span (the
/// reference interpolated linearly where the rows differ); `None` without a common row.
pub fn differences(run: &Series, reference: &Series) -> Option<Differences> {
    let mut d = Differences {
        speed: 0.0,
        front_force: 0.0,
        rear_force: 0.0,
        front_peak: 0.0,
        rear_peak: 0.0,
        rows: 0,
    };
    for (i, &t) in run.time.iter().enumerate() {
        let r = &reference.time;
        let (Some(v), Some(ff), Some(fr)) = (
            at(r, &reference.front_v, t),
            at(r, &reference.front_force, t),
            at(r, &reference.rear_force, t),
        ) else {
            continue;
        };
        d.speed = d.speed.max((run.front_v[i] - v).abs());
        d.front_force = d.front_force.max((run.front_force[i] - ff).abs());
        d.rear_force = d.rear_force.max((run.rear_force[i] - fr).abs());
        d.front_peak = d.front_peak.max(ff.abs());
        d.rear_peak = d.rear_peak.max(fr.abs());
        d.rows += 1;
    }
    (d.rows > 0).then_some(d)
}

/// The run the others are compared with: strategy b, else the d run at the finest step.
pub fn reference(runs: &[StudyRun]) -> Option<usize> {
    let ok = |r: &&StudyRun| r.outcome.is_ok();
    let indexed = || runs.iter().enumerate().filter(|(_, r)| ok(r));
    indexed()
        .find(|(_, r)| r.plan.strategy == Strategy::B)
        .or_else(|| {
            indexed()
                .filter(|(_, r)| r.plan.strategy == Strategy::D)
                .min_by(|a, b| a.1.plan.step.total_cmp(&b.1.plan.step))
        })
        .map(|(i, _)| i)
}

/// `x` with `d` decimals; a value that rounds to zero is `0.000`, never `-0.000`.
fn fix(x: f64, d: usize) -> String {
    let s = format!("{x:.d$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
        _ => s,
    }
}

/// `x` with `d` decimals and its sign (`+0.012`, `-0.004`, zero as `0.000`).
fn signed(x: f64, d: usize) -> String {
    let s = fix(x, d);
    if s.starts_with('-') || s.bytes().all(|b| b == b'0' || b == b'.') {
        s
    } else {
        format!("+{s}")
    }
}

/// The wagon number in a `peak_yq` key (`wagon120` -> 120; any prefix before `wagon`).
fn wagon_number(key: &str) -> u32 {
    key.rsplit("wagon")
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}

fn curve_number(key: &str) -> u32 {
    key.strip_prefix("curve")
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}

/// The (wagon, curve) keys of every completed run's `peak_yq`: wagons from the front (120
/// first), curves in the order entered.
fn peak_keys(done: &[(&StudyRun, &Summary, &Series)]) -> Vec<(String, String)> {
    let mut keys: BTreeSet<(std::cmp::Reverse<u32>, u32, String, String)> = BTreeSet::new();
    for (_, s, _) in done {
        for (w, curves) in s.peak_yq.iter().flatten() {
            for c in curves.keys() {
                keys.insert((
                    std::cmp::Reverse(wagon_number(w)),
                    curve_number(c),
                    w.clone(),
                    c.clone(),
                ));
            }
        }
    }
    keys.into_iter().map(|(_, _, w, c)| (w, c)).collect()
}

fn peak(s: &Summary, wagon: &str, curve: &str) -> Option<f64> {
    s.peak_yq.as_ref()?.get(wagon)?.get(curve).copied()
}

/// Whether a run stopped with `wagon`'s leading wheelset still in `curve` (the last curve it
/// entered): its peak is the peak so far, not the curve's.
fn cut_off(s: &Summary, series: &Series, wagon: &str, curve: &str) -> bool {
    let last = s
        .peak_yq
        .as_ref()
        .and_then(|p| p.get(wagon))
        .and_then(|cs| cs.keys().map(|c| curve_number(c)).max());
    series.ends_in_curve(wagon_number(wagon)) && last == Some(curve_number(curve))
}

/// `report.md` of a study: `stop` the runs' stop time (s), `plots` the (title, file name) of
/// each plot written beside it.
pub fn markdown(runs: &[StudyRun], stop: f64, plots: &[(String, String)]) -> Result<String> {
    let seed = SeedStudy::load()?;
    let done: Vec<(&StudyRun, &Summary, &Series)> = runs
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok().map(|(s, series)| (r, s, series)))
        .collect();
    let mut m = String::new();
    let w = &mut m;
    writeln!(
        w,
        "# The seed study's comparison: strategies a-d on the reference scenario\n"
    )?;
    writeln!(
        w,
        "Written by `railcosim study` from the runs in this folder ({} s of the reference \
         scenario each; one folder per run with its `results.csv`, all summaries in \
         `summary.json`). The seed study: {} (its Tables 1 and 2 are quoted below as printed).\n",
        num(stop),
        seed.citation
    )?;

    // The runs.
    writeln!(w, "## Runs\n")?;
    writeln!(
        w,
        "| run | strategy | force direction | step s | simulated s | folder |\n| --- | --- | --- | --- | --- | --- |"
    )?;
    for r in runs {
        let simulated = match &r.outcome {
            Ok((s, _)) => num(s.simulated_s),
            Err(_) => "failed".into(),
        };
        writeln!(
            w,
            "| {} | {} | {} | {} | {} | `{}/` |",
            r.plan.label,
            r.plan.strategy.as_str(),
            match r.plan.strategy {
                Strategy::B | Strategy::C => "point-to-point couplers".to_string(),
                _ => r.plan.force_direction.as_str().to_string(),
            },
            num(r.plan.step),
            simulated,
            r.plan.label
        )?;
    }
    writeln!(w)?;
    for (r, s, _) in &done {
        if s.simulated_s < stop * (1.0 - 1e-9) {
            writeln!(
                w,
                "Run {} ended early, at {} s (an FMU ended the simulation; see its log).\n",
                r.plan.label,
                num(s.simulated_s)
            )?;
        }
    }
    let failed: Vec<&StudyRun> = runs.iter().filter(|r| r.outcome.is_err()).collect();
    if !failed.is_empty() {
        writeln!(w, "Runs that failed (not in the tables below):\n")?;
        for r in failed {
            let e = r.outcome.as_ref().err().map(String::as_str).unwrap_or("");
            writeln!(w, "- {}: {}", r.plan.label, e.replace('\n', " "))?;
        }
        writeln!(w)?;
    }

    // Table 1: every row of the seed's, each with this study's runs of that strategy beside it.
    writeln!(w, "## Table 1: bodies and DOF in the multibody model\n")?;
    writeln!(
        w,
        "The seed's table in full; beside each row, this study's runs of that strategy with \
         `bodies` and `dofs` as their WagonGroup reported them.\n"
    )?;
    writeln!(
        w,
        "| strategy | seed: model | seed: bodies | seed: DOF | run | bodies | DOF |\n| --- | --- | --- | --- | --- | --- | --- |"
    )?;
    let opt = |x: Option<i64>| x.map(|v| v.to_string()).unwrap_or_else(|| "-".into());
    for m in &seed.table1 {
        let mine: Vec<&StudyRun> = runs
            .iter()
            .filter(|r| r.plan.strategy.as_str() == m.strategy)
            .collect();
        let seed_cells = format!(
            "| {} | {} | {} | {} |",
            m.strategy, m.name, m.bodies, m.dofs
        );
        if mine.is_empty() {
            writeln!(w, "{seed_cells} not run | | |")?;
        }
        for r in mine {
            let (bodies, dofs) = match &r.outcome {
                Ok((s, _)) => (opt(s.bodies), opt(s.dofs)),
                Err(_) => ("failed".into(), "failed".into()),
            };
            writeln!(w, "{seed_cells} {} | {bodies} | {dofs} |", r.plan.label)?;
        }
    }
    writeln!(w)?;

    // Table 2: every row of the seed's, the runs at its strategy and step beside it; the runs
    // the seed has no row for after them.
    writeln!(w, "## Table 2: cost\n")?;
    let threads = std::thread::available_parallelism()
        .map(|n| n.get().to_string())
        .unwrap_or_else(|_| "?".into());
    writeln!(
        w,
        "CPU and wall-clock time from the first `fmi2DoStep` to the last (loading and \
         initialization apart, in `init s`), real-time factor = wall s / simulated s (the \
         seed's definition); a is the sum of its two runs (TrainLTD, then WagonGroup). This \
         machine: {threads} hardware threads, each run on one thread (Gauss-Seidel). The \
         seed's figures (all its rows, as printed) are for its {} s trip on a {}, with the LTD \
         forces applied tangentially; where its printed real-time factor differs from its \
         wall-clock time over {} s, both are given (printed / computed). {}\n",
        num(seed.simulated_s),
        seed.machine,
        num(seed.simulated_s),
        seed.note
    )?;
    writeln!(
        w,
        "| seed: strategy | seed: step s | seed: CPU s | seed: wall s | seed: RT factor | run | simulated s | init s | CPU s | wall s | RT factor |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    )?;
    let run_cells = |r: &StudyRun| match &r.outcome {
        Ok((s, _)) => format!(
            "{} | {} | {} | {} | {} | {} |",
            r.plan.label,
            num(s.simulated_s),
            fix(s.init_s, 1),
            fix(s.cpu_s, 1),
            fix(s.wall_s, 1),
            s.rt_factor.map(|x| fix(x, 3)).unwrap_or_else(|| "-".into()),
        ),
        Err(_) => format!("{} | failed | | | | |", r.plan.label),
    };
    // The seed ran a and d tangentially only: a coupler_line run has no seed figure.
    let seed_row_of = |r: &StudyRun| -> Option<usize> {
        let tangential_only = matches!(r.plan.strategy, Strategy::A | Strategy::D);
        if tangential_only && r.plan.force_direction != ForceDirection::Tangential {
            return None;
        }
        let c = seed.cost(r.plan.strategy.as_str(), r.plan.step)?;
        seed.table2.iter().position(|x| std::ptr::eq(x, c))
    };
    for (k, c) in seed.table2.iter().enumerate() {
        let computed = c.wall_s.value / seed.simulated_s;
        let rt = if (computed - c.rt_factor.value).abs() >= 0.005 {
            format!("{} / {}", c.rt_factor.text, fix(computed, 2))
        } else {
            c.rt_factor.text.clone()
        };
        let strategy = if matches!(c.strategy.as_str(), "a" | "d") {
            format!("{} (tangential)", c.strategy)
        } else {
            c.strategy.clone()
        };
        let seed_cells = format!(
            "| {strategy} | {} | {} | {} | {rt} |",
            c.step.map(num).unwrap_or_else(|| "-".into()),
            c.cpu_s.text,
            c.wall_s.text,
        );
        let mine: Vec<&StudyRun> = runs.iter().filter(|r| seed_row_of(r) == Some(k)).collect();
        if mine.is_empty() {
            writeln!(w, "{seed_cells} not run | | | | | |")?;
        }
        for r in mine {
            writeln!(w, "{seed_cells} {}", run_cells(r))?;
        }
    }
    for r in runs.iter().filter(|r| seed_row_of(r).is_none()) {
        writeln!(w, "| - | - | - | - | - | {}", run_cells(r))?;
    }
    writeln!(w)?;
    if runs
        .iter()
        .any(|r| seed_row_of(r).is_none() && r.plan.force_direction == ForceDirection::CouplerLine)
    {
        writeln!(
            w,
            "The coupler_line runs have no seed figures beside them: the seed applied the LTD \
             forces tangentially only.\n"
        )?;
    }

    // Peak Y/Q.
    let keys = peak_keys(&done);
    let radius: BTreeMap<u32, f64> = done
        .iter()
        .find_map(|(_, _, series)| {
            let wagon = series.wagon(PLOTTED_WAGONS[0])?;
            let cs = curves(&wagon.curvature);
            (!cs.is_empty()).then(|| {
                cs.iter()
                    .enumerate()
                    .map(|(i, c)| (i as u32 + 1, c.radius))
                    .collect()
            })
        })
        .unwrap_or_default();
    let nadal = seed.nadal();
    writeln!(w, "## Peak Y/Q\n")?;
    writeln!(
        w,
        "The largest `YQ2m` (20 Hz low-pass, 2 m window) of the outer wheel of each wagon's \
         leading wheelset while that wheelset is in the curve, transitions included (the \
         summaries' `peak_yq`); curves in the order entered, their radius from the \
         wheelset's curvature output. Limit {} (the seed's criterion); Nadal's flange-climb \
         limit for a {} deg flange at mu = {}: {}.\n",
        num(seed.limits.yq_limit),
        num(seed.limits.nadal_flange_angle_deg),
        num(seed.limits.nadal_mu),
        fix(nadal, 2)
    )?;
    if keys.is_empty() {
        writeln!(w, "No wagon entered a curve within {} s.\n", num(stop))?;
    } else {
        let mut any_cut = false;
        peak_table(w, &done, &keys, &radius, |s, series, wg, c| {
            let p = peak(s, wg, c)?;
            Some(if cut_off(s, series, wg, c) {
                any_cut = true;
                format!("{}*", fix(p, 3))
            } else {
                fix(p, 3)
            })
        })?;
        if any_cut {
            writeln!(
                w,
                "\\* The run stopped with the wheelset still in the curve: the peak so far, not \
                 the curve's.\n"
            )?;
        }
        let mut largest: Option<(f64, &str, &str, &str)> = None;
        for (r, s, _) in &done {
            for (wg, c) in &keys {
                if let Some(p) = peak(s, wg, c) {
                    if largest.is_none_or(|l| p > l.0) {
                        largest = Some((p, &r.plan.label, wg, c));
                    }
                }
            }
        }
        if let Some((p, run, wg, c)) = largest {
            let verdict = if p < seed.limits.yq_limit {
                format!(
                    "every peak is below the limit {}",
                    num(seed.limits.yq_limit)
                )
            } else {
                format!("the limit {} is exceeded", num(seed.limits.yq_limit))
            };
            writeln!(
                w,
                "Largest peak: {} (run {run}, wagon {}, curve {}): {verdict}; {} % of the limit, {} % of Nadal's {}.\n",
                fix(p, 3),
                wagon_number(wg),
                curve_number(c),
                fix(100.0 * p / seed.limits.yq_limit, 0),
                fix(100.0 * p / nadal, 0),
                fix(nadal, 2)
            )?;
        }
    }

    // Differences from the reference.
    writeln!(w, "## Differences from the reference run\n")?;
    match reference(runs) {
        None => writeln!(
            w,
            "No reference: neither strategy b nor strategy d completed.\n"
        )?,
        Some(ri) => {
            let (ref_run, ref_summary, ref_series) = {
                let r = &runs[ri];
                let (s, series) = r.outcome.as_ref().map_err(|e| anyhow!("{e}"))?;
                (r, s, series)
            };
            if ref_run.plan.strategy == Strategy::B {
                writeln!(w, "Against strategy b (run {}).\n", ref_run.plan.label)?;
            } else {
                writeln!(
                    w,
                    "Strategy b was not run (or failed): against the d run at the finest step, \
                     {}.\n",
                    ref_run.plan.label
                )?;
            }
            writeln!(
                w,
                "The largest differences over the common time at the output rows: the speed \
                 of wagon 120 (`front.v`), the boundary forces (couplers 120 and 116, also in \
                 % of the reference's largest magnitude), and the largest |difference| of the \
                 peak Y/Q over every wagon and curve.\n"
            )?;
            writeln!(
                w,
                "| run | speed of wagon 120, m/s | front force, kN | % of peak | rear force, kN | % of peak | peak Y/Q |\n| --- | --- | --- | --- | --- | --- | --- |"
            )?;
            for (i, r) in runs.iter().enumerate() {
                if i == ri {
                    continue;
                }
                let Ok((s, series)) = &r.outcome else {
                    continue;
                };
                let peak_diff = keys
                    .iter()
                    .filter_map(|(wg, c)| Some((peak(s, wg, c)? - peak(ref_summary, wg, c)?).abs()))
                    .fold(None, |a: Option<f64>, d| Some(a.map_or(d, |a| a.max(d))));
                let pd = peak_diff.map(|d| fix(d, 3)).unwrap_or_else(|| "-".into());
                match differences(series, ref_series) {
                    Some(d) => {
                        let pct = |x: f64, p: f64| {
                            if p > 0.0 {
                                fix(100.0 * x / p, 2)
                            } else {
                                "-".into()
                            }
                        };
                        writeln!(
                            w,
                            "| {} | {} | {} | {} | {} | {} | {pd} |",
                            r.plan.label,
                            fix(d.speed, 4),
                            fix(d.front_force / 1e3, 1),
                            pct(d.front_force, d.front_peak),
                            fix(d.rear_force / 1e3, 1),
                            pct(d.rear_force, d.rear_peak),
                        )?;
                    }
                    None => writeln!(w, "| {} | no common time | | | | | {pd} |", r.plan.label)?,
                }
            }
            writeln!(w)?;
            if !keys.is_empty() {
                writeln!(
                    w,
                    "Peak Y/Q minus the reference's ({}):\n",
                    ref_run.plan.label
                )?;
                let others: Vec<_> = done
                    .iter()
                    .filter(|(r, _, _)| r.plan.label != ref_run.plan.label)
                    .copied()
                    .collect();
                peak_table(w, &others, &keys, &radius, |s, _, wg, c| {
                    Some(signed(peak(s, wg, c)? - peak(ref_summary, wg, c)?, 3))
                })?;
            }
        }
    }

    if !plots.is_empty() {
        writeln!(w, "## Plots\n")?;
        for (title, file) in plots {
            writeln!(w, "{title}:\n\n![{title}]({file})\n")?;
        }
    }
    Ok(m)
}

/// A table with a row per (wagon, curve) and a column per completed run.
fn peak_table(
    w: &mut String,
    done: &[(&StudyRun, &Summary, &Series)],
    keys: &[(String, String)],
    radius: &BTreeMap<u32, f64>,
    mut cell: impl FnMut(&Summary, &Series, &str, &str) -> Option<String>,
) -> Result<()> {
    write!(w, "| wagon | curve |")?;
    for (r, _, _) in done {
        write!(w, " {} |", r.plan.label)?;
    }
    write!(w, "\n| --- | --- |")?;
    for _ in done {
        write!(w, " --- |")?;
    }
    writeln!(w)?;
    for (wg, c) in keys {
        let n = curve_number(c);
        let r = radius
            .get(&n)
            .map(|r| format!(" (R {} m)", fix(*r, 0)))
            .unwrap_or_default();
        write!(w, "| {} | {c}{r} |", wagon_number(wg))?;
        for (_, s, series) in done {
            write!(
                w,
                " {} |",
                cell(s, series, wg, c).unwrap_or_else(|| "-".into())
            )?;
        }
        writeln!(w)?;
    }
    writeln!(w)?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn the_seed_figures_load_and_give_nadal_and_both_rt_factors() {
        let seed = SeedStudy::load().unwrap();
        // Nadal at 70 deg and mu 0.3: (2.7475 - 0.3) / (1 + 0.8243) = 1.3416.
        assert!((seed.nadal() - 1.3416).abs() < 1e-4, "{}", seed.nadal());
        let a = seed.cost("a", 0.001).unwrap();
        assert_eq!(a.rt_factor.value, 0.45);
        // The printed 0.45 against the wall clock over 260 s, 0.47: the report quotes both.
        assert!((a.wall_s.value / seed.simulated_s - 0.4716).abs() < 1e-4);
        let d = seed.cost("d", 1e-4).unwrap();
        assert_eq!(d.wall_s.value, 13364.3);
        // As printed, not reformatted.
        assert_eq!(d.wall_s.text, "13364.3");
        assert_eq!(seed.cost("d", 1e-3).unwrap().wall_s.text, "14517.0");
        assert_eq!(seed.cost("b", 1e-3).unwrap().wall_s.text, "869.80");
        assert!(seed.cost("d", 5e-4).is_none());
        assert_eq!(seed.model("b").unwrap().dofs, 487);
    }

    #[test]
    fn nadals_friction_is_the_one_the_wagon_group_packs() {
        // WagonGroup.fmu packs fmu-wagons/data/contact_material.toml (tools/src/package.rs).
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../fmu-wagons/data/contact_material.toml"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let table: toml::Table = toml::from_str(&text).unwrap();
        let friction = table["friction"].as_float().unwrap();
        assert_eq!(SeedStudy::load().unwrap().limits.nadal_mu, friction);
    }

    #[test]
    fn no_negative_zero() {
        assert_eq!(fix(-0.0001, 3), "0.000");
        assert_eq!(fix(-0.0, 1), "0.0");
        assert_eq!(fix(-0.0016, 3), "-0.002");
        assert_eq!(signed(-0.0004, 3), "0.000");
        assert_eq!(signed(0.012, 3), "+0.012");
        assert_eq!(signed(-0.012, 3), "-0.012");
    }

    #[test]
    fn curves_are_signed_runs_of_nonzero_curvature() {
        let k = [
            0.0, 0.001, 0.005, 0.005, 0.0, 0.0, -0.002, -0.00333, 0.001, 0.0,
        ];
        let c = curves(&k);
        assert_eq!(c.len(), 3);
        assert_eq!((c[0].first, c[0].last, c[0].sign), (1, 3, 1));
        assert!((c[0].radius - 200.0).abs() < 1e-9);
        assert_eq!((c[1].first, c[1].last, c[1].sign), (6, 7, -1));
        assert!((c[1].radius - 300.3).abs() < 0.1);
        assert_eq!((c[2].first, c[2].last), (8, 8));
        assert!(curves(&[0.0; 4]).is_empty());
    }

    fn series(time: Vec<f64>, v: impl Fn(f64) -> f64, f: impl Fn(f64) -> f64) -> Series {
        Series {
            front_s: time.clone(),
            front_v: time.iter().map(|&t| v(t)).collect(),
            front_force: time.iter().map(|&t| f(t)).collect(),
            rear_force: time.iter().map(|&t| -f(t)).collect(),
            time,
            wagons: vec![],
            end_curvature: vec![],
        }
    }

    /// A made-up run: 0..=10 s at 1 s, wagons 120 and 118 through a curve ramping to 1/200 m
    /// (rows 2..=8), `peak_yq` per wagon for curve 1.
    pub(crate) fn made_up(
        label: &str,
        strategy: Strategy,
        step: f64,
        dv: f64,
        df: f64,
        peaks: [f64; 2],
    ) -> StudyRun {
        let time: Vec<f64> = (0..=10).map(f64::from).collect();
        let mut series = series(time.clone(), |t| 18.0 + 0.1 * t + dv, |t| 2e5 * t + df);
        let k = [
            0.0, 0.0, 0.001, 0.003, 0.005, 0.005, 0.005, 0.003, 0.001, 0.0, 0.0,
        ];
        series.wagons = PLOTTED_WAGONS
            .iter()
            .map(|&number| WagonSeries {
                number,
                s: time.iter().map(|t| 20.0 * t).collect(),
                curvature: k.to_vec(),
                left: vec![0.1; 11],
                right: vec![0.3; 11],
            })
            .collect();
        series.end_curvature = GROUP_WAGONS.iter().map(|&w| (w, 0.0)).collect();
        let mut peak_yq = BTreeMap::new();
        for (w, p) in PLOTTED_WAGONS.iter().zip(peaks) {
            peak_yq.insert(format!("wagon{w}"), BTreeMap::from([("curve1".into(), p)]));
        }
        let summary = Summary {
            strategy: strategy.as_str().into(),
            force_direction: Some("tangential".into()),
            order: None,
            step,
            simulated_s: 10.0,
            init_s: 1.0,
            wall_s: 5.0,
            cpu_s: 5.0,
            rt_factor: Some(0.5),
            steps: (10.0 / step) as u64,
            bodies: Some(44),
            dofs: Some(248),
            peak_yq: Some(peak_yq),
            autostep: None,
        };
        StudyRun {
            plan: crate::study::PlannedRun {
                label: label.into(),
                strategy,
                step,
                force_direction: ForceDirection::Tangential,
            },
            dir: label.into(),
            outcome: Ok((summary, series)),
        }
    }

    #[test]
    fn the_report_gives_the_seed_tables_the_peaks_and_the_differences_from_b() {
        let mut runs = vec![
            made_up("a", Strategy::A, 1e-3, 0.002, 4000.0, [0.512, 0.401]),
            made_up("b", Strategy::B, 1e-3, 0.0, 0.0, [0.5, 0.45]),
            made_up("d-0.001", Strategy::D, 1e-3, -0.01, -2000.0, [0.49, 0.47]),
        ];
        let m = markdown(&runs, 10.0, &[]).unwrap();
        // Peaks: wagon 120 first, the curve's radius from the curvature, a column per run.
        assert!(
            m.contains("| 120 | curve1 (R 200 m) | 0.512 | 0.500 | 0.490 |"),
            "{m}"
        );
        assert!(m.contains("| 118 | curve1 (R 200 m) | 0.401 | 0.450 | 0.470 |"));
        assert!(
            m.contains("Largest peak: 0.512 (run a, wagon 120, curve 1)"),
            "{m}"
        );
        assert!(!m.contains('*'), "no curve cut off: {m}");
        // The seed's printed factors against its wall clock over 260 s, b's alone.
        assert!(m.contains("| 0.45 / 0.47 |") && m.contains("| 0.58 / 0.76 |"));
        assert!(m.contains("| 869.80 | 3.35 |"), "{m}");
        assert!(!m.contains("3.35 /"));
        // Differences from b: speed 0.002 m/s, forces 4 kN of a 2000 kN peak (0.2 %), peaks
        // 0.049 (wagon 118) at most.
        assert!(m.contains("Against strategy b (run b)"));
        assert!(
            m.contains("| a | 0.0020 | 4.0 | 0.20 | 4.0 | 0.20 | 0.049 |"),
            "{m}"
        );
        assert!(m.contains("| d-0.001 | 0.0100 | 2.0 | 0.10 | 2.0 | 0.10 | 0.020 |"));
        // Every row of the seed's tables, run or not (c and d at 0.1 ms and 0.025 ms not run).
        assert!(m.contains("| c | big masses"), "{m}");
        assert!(m.contains("| 761.98 | 198.59 | 0.58 / 0.76 | not run |"));
        assert!(m.contains("| 0.0001 | 36171.3 | 13364.3 | 51.40 | not run |"));
        assert!(m.contains("| 14517.0 | 55.83 | d-0.001 | 10 |"), "{m}");

        // d stopped with wagon 120 still in the curve: its peak is marked.
        if let Ok((_, series)) = &mut runs[2].outcome {
            series.end_curvature[0].1 = 0.004;
        }
        let m = markdown(&runs, 10.0, &[]).unwrap();
        assert!(m.contains("| 0.512 | 0.500 | 0.490* |"), "{m}");
        assert!(
            m.contains("| 0.401 | 0.450 | 0.470 |"),
            "118 left the curve: {m}"
        );
        assert!(m.contains("still in the curve"));
    }

    #[test]
    fn differences_compare_at_the_runs_times_and_interpolate_the_reference() {
        // Reference at 0.01 s, run at 0.005 s over a longer span; linear signals, so the
        // interpolated reference is exact and the differences are known.
        let rt: Vec<f64> = (0..=100).map(|i| i as f64 * 0.01).collect();
        let tt: Vec<f64> = (0..=300).map(|i| i as f64 * 0.005).collect();
        let reference = series(rt, |t| 18.5 + 0.1 * t, |t| 1e5 * (1.0 + t));
        let run = series(
            tt,
            |t| 18.5 + 0.1 * t + 0.002 * t,
            |t| 1e5 * (1.0 + t) + 500.0,
        );
        let d = differences(&run, &reference).unwrap();
        assert_eq!(
            d.rows, 201,
            "the run's rows up to the reference's end at 1 s"
        );
        assert!((d.speed - 0.002).abs() < 1e-12, "{}", d.speed);
        assert!((d.front_force - 500.0).abs() < 1e-6);
        assert!((d.rear_force - 500.0).abs() < 1e-6);
        assert!((d.front_peak - 2e5).abs() < 1e-6);
        let later = series(vec![2.0, 3.0], |_| 0.0, |_| 0.0);
        assert_eq!(differences(&later, &reference), None);
    }

    #[test]
    fn series_reads_its_columns_and_names_a_missing_one() {
        let dir = tempfile::tempdir().unwrap();
        let mut names = vec![
            "time".to_string(),
            "front.s".into(),
            "front.v".into(),
            "rear.s".into(),
            "boundary.front.force".into(),
            "boundary.rear.force".into(),
        ];
        for k in PLOTTED_WAGONS {
            for f in [
                "s",
                "axle[1].curvature",
                "axle[1].left.YQ2m",
                "axle[1].right.YQ2m",
            ] {
                names.push(format!("wagon[{k}].{f}"));
            }
        }
        for k in [119, 117] {
            names.push(format!("wagon[{k}].axle[1].curvature"));
        }
        let header: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
        let row = |t: f64| {
            (0..names.len())
                .map(|i| if i == 0 { t } else { 10.0 * t + i as f64 }.to_string())
                .collect::<Vec<_>>()
                .join(",")
        };
        let text = format!("{}\n{}\n{}\n", header.join(","), row(0.0), row(0.01));
        let path = dir.path().join("results.csv");
        std::fs::write(&path, &text).unwrap();
        let s = Series::read(&path).unwrap();
        assert_eq!(s.time, [0.0, 0.01]);
        assert_eq!(s.front_v, [2.0, 2.1]);
        assert_eq!(s.front_force, [4.0, 4.1], "rear.s is skipped");
        let w118 = s.wagon(118).unwrap();
        assert_eq!(w118.right, [13.0, 13.1]);
        assert_eq!(s.wagon(120).unwrap().curvature, [7.0, 7.1]);

        let without = text.replacen("\"wagon[118].axle[1].left.YQ2m\"", "\"x\"", 1);
        std::fs::write(&path, without).unwrap();
        let e = format!("{:#}", Series::read(&path).unwrap_err());
        assert!(
            e.contains("results.csv") && e.contains("wagon[118].axle[1].left.YQ2m"),
            "{e}"
        );
    }
}
