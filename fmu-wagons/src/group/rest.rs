//! The rest of the train inside the group's integrator (strategies b and c,
//! `rest_of_train = single_dof | big_masses`): the other vehicles as 1-DOF bodies (single
//! vehicles or lumped blocks, [`fmu_ltd::bodies::BodySet`]) appended to the group's coordinate
//! vector (arc length of each body's rear-most member's centre; its rate the speed), their
//! forces from the train model's own vehicle, gear, resistance and traction code on the
//! borrowed state, and the two boundary couplers (116 and 120) point to point between the
//! group's carbody pivots (3-D) and the neighbour's pivot (the neighbour taken as the chord
//! between its bogie centres on the track, as the train model measures its boundary couplers).
//! On the group's carbody the gear force acts along the pivot-to-pivot line, so its lateral
//! component reaches the wheels; on the 1-DOF neighbour it acts as the generalized force
//! F e . dP/ds. The neighbour's pivot is raised to the group's pivot height above its track
//! plane (the train model's chord lies on the centreline), so the line runs parallel to the
//! track plane on tangent track.

use fmu_ltd::bodies::{BodyForces, BodySet, EndForce};
use fmu_ltd::draft_gear::GearState;
use fmu_ltd::route::RouteHint;
use fmu_ltd::Train;

/// One boundary coupler: the group's carbody pivot to the neighbour's pivot.
#[derive(Debug, Clone)]
pub(crate) struct BoundaryCoupler {
    /// The neighbour's body (index into the rest's bodies) and vehicle (0-based).
    pub body: usize,
    pub vehicle: usize,
    /// The neighbour's pivot along its chord from its centre, m (the pivot facing the group).
    pub along: f64,
    /// Neutral pivot-to-pivot length (the train model's), m.
    pub neutral: f64,
    /// Equal gears in series: the real coupler and the neighbour block's inner gears facing
    /// the group (strategy c with series inner gears; 1 otherwise). Each carries the force at
    /// 1/gears of the extension and its rate.
    pub gears: usize,
    pub hints: [RouteHint; 2],
    /// Look-up hint of the track normal at the neighbour's pivot.
    pub normal_hint: RouteHint,
}

/// The rest of the train and its state besides the coordinates.
#[derive(Debug, Clone)]
pub struct RestOfTrain {
    /// The train model: vehicle data, and at assembly its quasi-static initial state.
    pub train: Train,
    pub set: BodySet,
    /// First index of the rest's bodies in the coordinate vector.
    pub offset: usize,
    /// Committed gear state per joint, then the two boundary couplers (front 120, rear 116).
    pub gears: Vec<GearState>,
    pub(crate) boundary: [BoundaryCoupler; 2],
    pub(crate) boundary_trial: [GearState; 2],
    /// Force (N, tension positive) and extension (m, of all its gears in series) of the
    /// boundary couplers, last evaluation.
    pub boundary_force: [f64; 2],
    pub boundary_extension: [f64; 2],
    /// The part of it along the 3-D line between the pivots, m: all of it with one gear, one
    /// gear's with series gears (the inner ones lie along the track inside the block).
    pub boundary_line_extension: [f64; 2],
    /// Scratch of one evaluation: the bodies' coordinates and speeds, the end forces.
    pub(crate) s: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) ends: [EndForce; 2],
    pub forces: BodyForces,
}

impl RestOfTrain {
    /// The rest of the train as `set`'s bodies around the group `group_rear..=group_front`
    /// (0-based vehicles), coordinates from index `offset` on.
    pub fn new(train: Train, set: BodySet, offset: usize) -> RestOfTrain {
        let (gr, gf) = (train.group_rear, train.group_front);
        let front_body = set.body_of(gf + 1).expect("a vehicle ahead of the group");
        let rear_body = set.body_of(gr - 1).expect("a vehicle behind the group");
        let boundary = [
            BoundaryCoupler {
                body: front_body,
                vehicle: gf + 1,
                along: -train.pivot_offset[gf + 1],
                neutral: train.chord_neutral[1],
                gears: 1 + set.blocks[front_body].series.0,
                hints: [RouteHint::default(); 2],
                normal_hint: RouteHint::default(),
            },
            BoundaryCoupler {
                body: rear_body,
                vehicle: gr - 1,
                along: train.pivot_offset[gr - 1],
                neutral: train.chord_neutral[0],
                gears: 1 + set.blocks[rear_body].series.1,
                hints: [RouteHint::default(); 2],
                normal_hint: RouteHint::default(),
            },
        ];
        let n = set.len();
        let forces = set.forces(&train);
        let ends = [
            EndForce {
                body: front_body,
                front: false,
                force: 0.0,
            },
            EndForce {
                body: rear_body,
                front: true,
                force: 0.0,
            },
        ];
        RestOfTrain {
            gears: vec![GearState::default(); set.joints.len() + 2],
            boundary,
            boundary_trial: [GearState::default(); 2],
            boundary_force: [0.0; 2],
            boundary_extension: [0.0; 2],
            boundary_line_extension: [0.0; 2],
            s: vec![0.0; n],
            v: vec![0.0; n],
            ends,
            forces,
            offset,
            set,
            train,
        }
    }

    /// Number of bodies (one coordinate each).
    pub fn len(&self) -> usize {
        self.set.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.set.is_empty()
    }

    /// Gears in series in the boundary coupler `which` (0 front: 120, 1 rear: 116).
    pub fn boundary_gears(&self, which: usize) -> usize {
        self.boundary[which].gears
    }

    /// Accept the trial gear states of the last evaluation.
    pub(crate) fn commit(&mut self) {
        let nj = self.set.joints.len();
        self.forces.commit(&mut self.gears[..nj]);
        self.gears[nj..].copy_from_slice(&self.boundary_trial);
    }

    /// The quasi-static initial state of the rest from the train's own (uniform acceleration,
    /// gears on their loading envelopes): each body placed outward from the group's
    /// neighbours (at the train's positions) by its joints' loaded extensions (all `gears` of
    /// a series joint at the joint coupler's quasi-static force), every body at the train's
    /// speed. Writes the coordinates and rates into `q`, `u` (from `offset`) and the committed
    /// gear states; the boundary couplers' states are set by the caller once the group is placed.
    pub fn initial_state(&mut self, q: &mut [f64], u: &mut [f64]) {
        let st = &self.train.state;
        let gear = &self.train.gear;
        let o = self.offset;
        let set = &self.set;
        let place = |i: usize| st.s[i] - set.offset[i];
        let [front, rear] = [&self.boundary[0], &self.boundary[1]];
        q[o + front.body] = place(front.vehicle);
        q[o + rear.body] = place(rear.vehicle);
        for (j, jt) in set.joints.iter().enumerate() {
            let f = st.f_coupler[jt.coupler];
            let x1 = gear.loaded_extension(f);
            self.gears[j] = gear.loaded_state(x1);
        }
        // Ahead of the group: forward from its front neighbour; behind: backward from its rear.
        for j in 0..set.joints.len() {
            let jt = set.joints[j];
            if jt.rear >= front.body {
                let x = jt.gears as f64 * gear.loaded_extension(st.f_coupler[jt.coupler]);
                q[o + jt.rear + 1] = q[o + jt.rear] + jt.neutral + x;
            }
        }
        for j in (0..set.joints.len()).rev() {
            let jt = set.joints[j];
            if jt.rear < rear.body {
                let x = jt.gears as f64 * gear.loaded_extension(st.f_coupler[jt.coupler]);
                q[o + jt.rear] = q[o + jt.rear + 1] - jt.neutral - x;
            }
        }
        for (b, blk) in set.blocks.iter().enumerate() {
            u[o + b] = st.v[blk.first];
        }
    }

    /// Shift the bodies ahead of the group (`front`) or behind it by `ds` (m).
    pub(crate) fn shift(&self, q: &mut [f64], front: bool, ds: f64) {
        let o = self.offset;
        for b in 0..self.len() {
            let ahead = b >= self.boundary[0].body;
            if ahead == front {
                q[o + b] += ds;
            }
        }
    }
}
