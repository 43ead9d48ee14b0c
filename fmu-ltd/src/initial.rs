//! The quasi-static initial state: the train runs at the initial speed in uniform acceleration
//! a = sum E / sum m_eff (E the resistances, grade, traction and brake of each vehicle at its own
//! position), so each coupler carries F_c = sum over the vehicles behind it of (m_eff a - E); each
//! gear sits on its loading envelope at that force, as if loaded monotonically from zero. The
//! positions depend on the gear extensions (through the resistances at each position), so the
//! state is found by fixed-point iteration (converged to 1e-13 m in a few passes).

use crate::energy::EnergyAccumulators;
use crate::train::{GroupMotion, Train};

impl Train {
    /// Solve the quasi-static initial state of uniform acceleration at time t0: every vehicle at
    /// the initial speed, every gear on its loading envelope carrying the quasi-static force.
    /// Standalone: the initial vehicle sits at the initial position. External mode: the group's
    /// rear and front vehicles sit where `motion` puts them (their speeds from `motion` too), the
    /// rest of the train is placed from them, and the group's inner couplers are left out.
    pub fn initialize(&mut self, t0: f64, motion: GroupMotion) {
        let n = self.n;
        let st = &mut self.state;
        st.t = t0;
        st.group_time = t0;
        st.group_motion = motion;
        st.energy = EnergyAccumulators::default();
        for i in 0..n {
            st.v[i] = self.initial_speed;
        }
        if self.external {
            st.v[self.group_rear] = motion.rear_v;
            st.v[self.group_front] = motion.front_v;
        }
        let mut x = vec![0.0; n - 1];
        let mut f = vec![0.0; n - 1];
        // The boundary couplers' gears act on the pivot-to-pivot chord: they are placed with
        // the arc extension x - (chord - arc), the difference from the previous pass.
        let mut xa = vec![0.0; n - 1];
        let mut delta = [0.0; 2];
        for _ in 0..100 {
            xa.copy_from_slice(&x);
            for (k, &c) in self.chord_couplers.iter().enumerate() {
                xa[c] -= delta[k];
            }
            self.place(&xa);
            let mut change: f64 = 0.0;
            let mut chord_change: f64 = 0.0;
            for (k, d) in delta.iter_mut().enumerate() {
                self.chord_geometry(k);
                let dn = self.state.chord[k].chord_minus_arc;
                chord_change = chord_change.max((dn - *d).abs());
                *d = dn;
            }
            self.state.notch = self.notch_at(t0);
            for i in 0..n {
                self.vehicle_forces(i, self.state.notch);
            }
            self.locomotive_forces(self.state.notch);
            let st = &self.state;
            let ext: f64 = (0..n).map(|i| self.external_force(i)).sum();
            let a = ext / self.m_eff.iter().sum::<f64>();
            let scale: f64 = (0..n).map(|i| self.external_force(i).abs()).sum::<f64>() + 1.0;
            let mut acc = 0.0;
            for c in 0..n - 1 {
                acc += self.m_eff[c] * a
                    - (st.f_traction[c]
                        + st.f_brake[c]
                        + st.f_running[c]
                        + st.f_curving[c]
                        + st.f_grade[c]);
                f[c] = acc;
                // A force at the rounding level of the sums is zero (identical vehicles in
                // the slack): the gear then sits in the middle of its free play.
                let xn = if acc.abs() <= 1e-12 * scale {
                    0.0
                } else {
                    self.gear.loaded_extension(acc)
                };
                change = change.max((xn - x[c]).abs());
                x[c] = xn;
            }
            // The chord difference is a difference of positions of ~3e4 m: rounding 1e-11 m.
            if change < 1e-13 && chord_change < 1e-10 {
                break;
            }
        }
        xa.copy_from_slice(&x);
        for (k, &c) in self.chord_couplers.iter().enumerate() {
            xa[c] -= delta[k];
        }
        self.place(&xa);
        for (g, &xc) in self.state.gears.iter_mut().zip(&x) {
            *g = self.gear.loaded_state(xc);
        }
        self.compute_forces(t0);
        self.state.energy.gear_stored_initial = self.gear_stored_energy();
    }

    /// Place the vehicles from the coupler extensions x, arc measure (and the anchors).
    #[allow(clippy::needless_range_loop)] // s[c + 1] from s[c]: a recurrence, not an iteration
    pub(crate) fn place(&mut self, x: &[f64]) {
        let st = &mut self.state;
        let (rear, front) = if self.external {
            st.s[self.group_rear] = st.group_motion.rear_s;
            st.s[self.group_front] = st.group_motion.front_s;
            (self.group_rear, self.group_front)
        } else {
            st.s[self.initial_vehicle] = self.initial_position;
            (self.initial_vehicle, self.initial_vehicle)
        };
        for c in front..self.n - 1 {
            st.s[c + 1] = st.s[c] + self.rest[c] + x[c];
        }
        for c in (0..rear).rev() {
            st.s[c] = st.s[c + 1] - self.rest[c] - x[c];
        }
        if self.external {
            // Inner group vehicles: evenly between the ends (plots only).
            let (r, f) = (self.group_rear, self.group_front);
            let (sr, sf) = (st.s[r], st.s[f]);
            let (vr, vf) = (st.v[r], st.v[f]);
            for i in r + 1..f {
                let w = (i - r) as f64 / (f - r) as f64;
                st.s[i] = sr + w * (sf - sr);
                st.v[i] = vr + w * (vf - vr);
            }
        }
    }
}
