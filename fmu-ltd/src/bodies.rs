//! Longitudinal bodies as blocks of consecutive vehicles, and their forces evaluated on a
//! borrowed state.
//!
//! A body is a block of consecutive vehicles moving as one (a single vehicle is a block of 1):
//! its coordinate is the arc length of its rear-most member's centre (m), its members sit at
//! their neutral spacing ahead of it (the couplers inside at zero extension). Its mass is the
//! sum of its members'; every resistance (running, curving, grade) is each member's at its own
//! position, summed; traction and dynamic brake are those of the locomotives inside. Between two
//! consecutive blocks runs one joint: the real draft gear at that coupler, optionally with some
//! of the blocks' inner gears in series with it (`InnerGears::Series`: N + 1 equal gears carry
//! the same force, so each takes 1 / (N + 1) of the joint's extension and rate; one hidden state
//! stands for all of them). Strategy b is the blocks of 1, strategy c the lumped blocks of the
//! scenario's `[big_masses]` table.
//!
//! [`BodySet::evaluate`] reads positions, speeds and the committed gear states from the
//! caller's slices and writes the net forces, the joint forces and the trial gear states into
//! the caller's [`BodyForces`]; nothing changes until the caller commits the trial states
//! ([`BodyForces::commit`]), once per accepted step. The per-vehicle forces come from
//! [`Train::vehicle_resistances`] and [`Train::locomotive_effort`], the gears from
//! [`DraftGear::evaluate`]: the code the train's own integrator runs. No allocation per call.

use crate::draft_gear::GearState;
use crate::scenario::{BigMassesData, Scenario, ScenarioError};
use crate::train::Train;

/// How the gears inside a lumped block act (WagonGroup `big_masses.inner_gears`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InnerGears {
    /// Rigid: the block's members keep their neutral spacing; only the joint's gear acts.
    Rigid,
    /// The scenario's `series_rear` / `series_front` inner gears act in series with the joint.
    Series,
}

/// One body: vehicles `first..first + count` (0-based from the tail).
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    pub first: usize,
    pub count: usize,
    /// Sum of the members' masses, kg.
    pub mass: f64,
    /// Sum of the members' effective masses (with the rotating-mass allowance), kg.
    pub m_eff: f64,
    /// Inner gears acting in series with the coupler behind / ahead of the block (0 when
    /// rigid). Where that coupler is not a joint of the set (the group's boundary coupler),
    /// its caller puts them in series with it.
    pub series: (usize, usize),
}

/// The joint between body `rear` and body `rear + 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    /// The body behind it.
    pub rear: usize,
    /// The real coupler there (0-based: coupler c joins vehicles c and c + 1).
    pub coupler: usize,
    /// Gears in series (the real one and the inner ones given to it), >= 1.
    pub gears: usize,
    /// Distance between the two bodies' coordinates at zero extension, m.
    pub neutral: f64,
}

/// A generalized force (N, positive forward) the caller applies to a body's open end (where
/// no joint is: the group's boundary couplers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndForce {
    pub body: usize,
    /// The force acts at the body's front end (as a coupler ahead would) or its rear end.
    pub front: bool,
    /// The generalized force the coupler puts on the body, N (positive forward).
    pub force: f64,
}

/// The bodies, their joints and the per-member data an evaluation needs.
#[derive(Debug, Clone, PartialEq)]
pub struct BodySet {
    pub blocks: Vec<Block>,
    /// Between `blocks[rear]` and the next block, where they are consecutive vehicles (no
    /// joint across the group).
    pub joints: Vec<Joint>,
    /// Per body: the index of the joint ahead of it and behind it.
    ahead: Vec<Option<usize>>,
    behind: Vec<Option<usize>>,
    /// Per vehicle (0-based): its centre's offset ahead of its block's coordinate, m.
    pub offset: Vec<f64>,
    /// Per vehicle: its index in [`Train::locomotives`], if a locomotive.
    loco: Vec<Option<usize>>,
}

/// What an evaluation writes (allocated once with [`BodySet::forces`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyForces {
    /// Net generalized force per body, N (positive forward).
    pub net: Vec<f64>,
    /// Force per joint, tension positive, N.
    pub joint: Vec<f64>,
    /// Trial gear state per joint (of each of its equal gears).
    pub trial: Vec<GearState>,
    /// Route look-up hints per vehicle (scratch; any hint gives the same values).
    pub hints: Vec<[u32; 3]>,
}

impl BodyForces {
    /// Accept the trial gear states of the last evaluation.
    pub fn commit(&self, gears: &mut [GearState]) {
        gears.copy_from_slice(&self.trial);
    }
}

impl BodySet {
    /// Bodies from vehicle ranges (0-based `first`, `count`, from the tail to the head, in
    /// order), with `series[k] = (to the rear joint, to the front joint)` inner gears per block.
    pub fn from_ranges(
        train: &Train,
        ranges: &[(usize, usize)],
        series: &[(usize, usize)],
    ) -> Self {
        let n = train.n;
        let mut offset = vec![0.0; n];
        let mut blocks = Vec::with_capacity(ranges.len());
        for (&(first, count), &series) in ranges.iter().zip(series) {
            let (mut mass, mut m_eff) = (train.mass[first], train.m_eff[first]);
            for i in first + 1..first + count {
                offset[i] = offset[i - 1] + train.rest[i - 1];
                mass += train.mass[i];
                m_eff += train.m_eff[i];
            }
            blocks.push(Block {
                first,
                count,
                mass,
                m_eff,
                series,
            });
        }
        let mut joints = Vec::new();
        let mut ahead = vec![None; blocks.len()];
        let mut behind = vec![None; blocks.len()];
        for b in 0..blocks.len().saturating_sub(1) {
            let (r, f) = (&blocks[b], &blocks[b + 1]);
            let last = r.first + r.count - 1;
            if last + 1 != f.first {
                continue;
            }
            ahead[b] = Some(joints.len());
            behind[b + 1] = Some(joints.len());
            joints.push(Joint {
                rear: b,
                coupler: last,
                gears: 1 + series[b].1 + series[b + 1].0,
                neutral: offset[last] + train.rest[last],
            });
        }
        let mut loco = vec![None; n];
        for (k, l) in train.locomotives.iter().enumerate() {
            loco[l.vehicle] = Some(k);
        }
        BodySet {
            blocks,
            joints,
            ahead,
            behind,
            offset,
            loco,
        }
    }

    /// Every vehicle outside `skip` (0-based, inclusive: the group) a body of its own
    /// (strategy b).
    pub fn single_vehicles(train: &Train, skip: (usize, usize)) -> BodySet {
        let ranges: Vec<(usize, usize)> = (0..train.n)
            .filter(|&i| i < skip.0 || i > skip.1)
            .map(|i| (i, 1))
            .collect();
        let series = vec![(0, 0); ranges.len()];
        Self::from_ranges(train, &ranges, &series)
    }

    /// The lumped blocks of the scenario's `[big_masses]` table (strategy c; `file` names the
    /// scenario in the error when the table is missing).
    pub fn lumped(
        train: &Train,
        scenario: &Scenario,
        file: &str,
        inner: InnerGears,
    ) -> Result<BodySet, ScenarioError> {
        let bm: &BigMassesData = scenario.big_masses(file)?;
        let ranges: Vec<(usize, usize)> = bm
            .blocks
            .iter()
            .map(|b| (b.first - 1, b.last - b.first + 1))
            .collect();
        let series: Vec<(usize, usize)> = bm
            .blocks
            .iter()
            .map(|b| match inner {
                InnerGears::Rigid => (0, 0),
                InnerGears::Series => (b.series_rear, b.series_front),
            })
            .collect();
        Ok(Self::from_ranges(train, &ranges, &series))
    }

    /// The output buffers of an evaluation (allocated here, once).
    pub fn forces(&self, train: &Train) -> BodyForces {
        BodyForces {
            net: vec![0.0; self.blocks.len()],
            joint: vec![0.0; self.joints.len()],
            trial: vec![GearState::default(); self.joints.len()],
            hints: vec![[0; 3]; train.n],
        }
    }

    /// Remove the joint at `coupler` (0-based): the caller computes that coupler itself (the
    /// train's pivot-chord boundary couplers) and applies it through [`EndForce`]s.
    pub fn open_at(&mut self, coupler: usize) {
        let Some(j) = self.joints.iter().position(|jt| jt.coupler == coupler) else {
            return;
        };
        self.joints.remove(j);
        for link in self.ahead.iter_mut().chain(self.behind.iter_mut()) {
            *link = match *link {
                Some(k) if k == j => None,
                Some(k) if k > j => Some(k - 1),
                other => other,
            };
        }
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.blocks.len()
    }

    /// Whether there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }

    /// The body that holds vehicle `i` (0-based), if any.
    pub fn body_of(&self, i: usize) -> Option<usize> {
        self.blocks
            .iter()
            .position(|b| i >= b.first && i < b.first + b.count)
    }

    /// The extension (m) and rate (m/s) of each of joint `j`'s equal gears from the bodies'
    /// coordinates `s` and speeds `v`.
    #[inline]
    pub fn joint_extension(&self, j: usize, s: &[f64], v: &[f64]) -> (f64, f64) {
        let jt = &self.joints[j];
        let rear = jt.rear;
        let x = s[rear + 1] - s[rear] - jt.neutral;
        let xd = v[rear + 1] - v[rear];
        if jt.gears == 1 {
            (x, xd)
        } else {
            let n = jt.gears as f64;
            (x / n, xd / n)
        }
    }

    /// Every body's net force at time `t` from the borrowed state: coordinates `s` (m) and
    /// speeds `v` (m/s) per body, committed gear states `gears` per joint; `ends` add the
    /// generalized forces of couplers the caller computes (the group's boundary couplers) at
    /// open ends. Writes `out` (net forces, joint forces, trial gear states); changes nothing
    /// else. `train` supplies the vehicle data (its own state is not read).
    // The borrowed state is the point of this call: its slices stay separate arguments.
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate(
        &self,
        train: &Train,
        t: f64,
        s: &[f64],
        v: &[f64],
        gears: &[GearState],
        ends: &[EndForce],
        out: &mut BodyForces,
    ) {
        let notch = train.notch_at(t);
        for (j, committed) in gears.iter().enumerate().take(self.joints.len()) {
            let (x, xd) = self.joint_extension(j, s, v);
            let (f, trial) = train.gear.evaluate(committed, x, xd);
            out.joint[j] = f;
            out.trial[j] = trial;
        }
        for (b, blk) in self.blocks.iter().enumerate() {
            let mut base = 0.0;
            for i in blk.first..blk.first + blk.count {
                let si = s[b] + self.offset[i];
                let (curving, grade, running) =
                    train.vehicle_resistances(i, si, v[b], notch, &mut out.hints[i]);
                let (traction, brake) = match self.loco[i] {
                    Some(k) => train.locomotive_effort(k, v[b], notch),
                    None => (0.0, 0.0),
                };
                // The train's order of the sum (bit for bit for a block of 1).
                let e = traction + brake + running + curving + grade;
                base = if i == blk.first { e } else { base + e };
            }
            let mut ahead = self.ahead[b].map_or(0.0, |j| out.joint[j]);
            let mut behind = self.behind[b].map_or(0.0, |j| out.joint[j]);
            for e in ends.iter().filter(|e| e.body == b) {
                // An end force replaces the (absent) coupler term on its side; "behind" is
                // subtracted, as the train subtracts the coupler behind a vehicle.
                if e.front {
                    ahead = e.force;
                } else {
                    behind = -e.force;
                }
            }
            out.net[b] = base + ahead - behind;
        }
    }
}
