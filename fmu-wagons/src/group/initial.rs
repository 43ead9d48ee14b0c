//! The quasi-static initial state (`wagon.md`, "Initial state"): every body at the common speed
//! and acceleration under gravity, the boundary forces and the resistances, solved by Newton on
//! every coordinate and the common acceleration at once.
//!
//! Friction is relaxed in the solve (the sliders carry no tangential force at the solution, as
//! after a slow settling); the sliders' states are then set to be unstressed there, and the draft
//! gears inside the group sit on their loading envelopes (loaded monotonically from zero).

use serde::Deserialize;

use super::layout::BodyKind;
use super::{GroupError, WagonGroup, WAGONS};
use crate::dynamics::body::slot;
use crate::dynamics::statics::{newton, NewtonError, NewtonSettings};

/// The `[solver]` section of the wagon data file.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    /// Internal integration step limit, s.
    pub max_step: f64,
    /// Static equilibrium: residual accelerations below this (in units of g).
    pub static_tolerance: f64,
    /// Static equilibrium: at most this many Newton iterations.
    pub static_max_iterations: usize,
}

impl SolverSettings {
    /// From the raw `[solver]` table of the wagon data file `file`.
    pub fn from_table(table: &toml::Table, file: &str) -> Result<Self, GroupError> {
        let s: SolverSettings = toml::Value::Table(table.clone())
            .try_into()
            .map_err(|e| GroupError::Data(format!("{file}: [solver]: {e}")))?;
        if !(s.max_step.is_finite() && s.max_step > 0.0) {
            return Err(GroupError::Data(format!(
                "{file}: [solver] max_step = {}: must be a positive time in s",
                s.max_step
            )));
        }
        if !(s.static_tolerance.is_finite() && s.static_tolerance > 0.0) {
            return Err(GroupError::Data(format!(
                "{file}: [solver] static_tolerance = {}: must be positive",
                s.static_tolerance
            )));
        }
        Ok(s)
    }
}

/// A solved quasi-static state.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiStatic {
    /// Coordinates.
    pub q: Vec<f64>,
    /// Rates (every body at the common speed along its frame).
    pub u: Vec<f64>,
    /// The common acceleration, m/s^2.
    pub acceleration: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Final residual (units of g).
    pub residual: f64,
}

impl WagonGroup {
    /// The longitudinal quasi-static state of the group as a chain of rigid wagons (the LTD's
    /// view): the common acceleration (m/s^2) and the three inner coupler forces (N, front to
    /// rear) at speed `v` with the wagon centres at `centres`, under the boundary inputs,
    /// resistances and grade. Masses include the wheelsets' rotating mass.
    pub fn longitudinal_balance(
        &self,
        centres: &[f64; WAGONS],
        v: f64,
    ) -> (f64, [f64; WAGONS - 1]) {
        let g = self.gravity();
        let (iy, r0) = self.wheelset_spin();
        let mut mass = [0.0; WAGONS];
        for b in &self.bodies {
            mass[b.wagon] += b.inertia.mass;
        }
        let m_eff: Vec<f64> = mass.iter().map(|m| m + 4.0 * iy / (r0 * r0)).collect();
        // Resistance plus the grade's share of the weight, per wagon, N.
        let load: Vec<f64> = (0..WAGONS)
            .map(|w| {
                self.wagon_resistance(w, centres[w], v)
                    + mass[w] * g * self.route().grade(centres[w])
            })
            .collect();
        let inputs = self.inputs;
        let a = (inputs.front_force - inputs.rear_force - load.iter().sum::<f64>())
            / m_eff.iter().sum::<f64>();
        let mut forces = [0.0; WAGONS - 1];
        let mut behind = inputs.rear_force;
        for c in (0..WAGONS - 1).rev() {
            behind += m_eff[c + 1] * a + load[c + 1];
            forces[c] = behind;
        }
        (a, forces)
    }

    /// Solve the quasi-static state with the front wagon's centre at arc length `s_front` (m)
    /// and common speed `v` (m/s), under the current boundary inputs. Leaves the group's hidden
    /// states (sliders, gears, spins) at the solution and friction on.
    ///
    /// Two stages. Longitudinally the group is a chain of wagons on draft gears with free
    /// slack, which has no stiffness there: the common acceleration and the inner coupler forces
    /// come from the balance of the rigid chain ([`WagonGroup::longitudinal_balance`]), the
    /// wagon spacing from the gears' loading envelopes at those forces. Then Newton solves every
    /// other coordinate (the carbodies' arc lengths held) for the accelerations of the quasi-static
    /// state: zero relative to the frames except the common longitudinal one.
    pub fn quasi_static(
        &mut self,
        s_front: f64,
        v: f64,
        solver: &SolverSettings,
    ) -> Result<QuasiStatic, GroupError> {
        let (front_pivot, rear_pivot) = self.pivots();
        let pitch0 = front_pivot.x - rear_pivot.x + self.neutral_pivot_length();
        let mut centres = [0.0; WAGONS];
        for (w, c) in centres.iter_mut().enumerate() {
            *c = s_front - pitch0 * w as f64;
        }
        // Two passes: the resistances depend (a little) on the positions.
        let mut balance = self.longitudinal_balance(&centres, v);
        for _ in 0..2 {
            for w in 1..WAGONS {
                let x = self.draft_gear().loaded_extension(balance.1[w - 1]);
                centres[w] = centres[w - 1] - pitch0 - x;
            }
            balance = self.longitudinal_balance(&centres, v);
        }
        let (a_c, _) = balance;
        let (q0, u0) = self.initial_guess(&centres, v);
        let n = self.dofs;
        let g = self.gravity();
        let mut held = vec![false; n];
        let mut s_slot = vec![false; n];
        for b in &self.bodies {
            s_slot[b.offset + slot::S] = true;
            if b.kind == BodyKind::Carbody {
                held[b.offset + slot::S] = true;
            }
        }
        let free: Vec<usize> = (0..n).filter(|&i| !held[i]).collect();
        let mut x: Vec<f64> = free.iter().map(|&i| q0[i]).collect();
        let scale = vec![1.0; x.len()];
        let mut q = q0.clone();
        let mut acc = vec![0.0; n];
        self.friction = false;
        self.set_wheelset_acceleration(a_c);
        let result = newton(
            |x: &[f64], r: &mut [f64]| -> Result<(), GroupError> {
                for (k, &i) in free.iter().enumerate() {
                    q[i] = x[k];
                }
                self.evaluate(0.0, &q, &u0, &mut acc)?;
                for (k, &i) in free.iter().enumerate() {
                    let target = if s_slot[i] { a_c } else { 0.0 };
                    r[k] = (acc[i] - target) / g;
                }
                Ok(())
            },
            &mut x,
            &scale,
            &NewtonSettings {
                tolerance: solver.static_tolerance,
                max_iterations: solver.static_max_iterations,
                fd_relative: 1e-8,
                regularization: 0.0,
                // 1 mm (or 1 mrad) per iteration at most: the wheel-rail contact's lateral
                // stiffness changes by orders of magnitude between tread and flange.
                max_change: 1e-3,
            },
        );
        let report = match result {
            Ok(r) => r,
            Err(e) => {
                self.friction = true;
                return Err(match e {
                    NewtonError::Model(e) => e,
                    other => GroupError::Fault {
                        body: "wagon group".into(),
                        t: 0.0,
                        message: format!("initial state: {other}"),
                    },
                });
            }
        };
        let mut q = q0;
        for (k, &i) in free.iter().enumerate() {
            q[i] = x[k];
        }
        self.evaluate(0.0, &q, &u0, &mut acc)?;
        // Frictionless trial states are the relaxed ones; the gears were evaluated from the
        // unloaded state, i.e. on their loading envelopes.
        self.relax_friction();
        self.commit_with(false);
        self.locate_kinks(&q);
        self.friction = true;
        Ok(QuasiStatic {
            q,
            u: u0,
            acceleration: a_c,
            iterations: report.iterations,
            residual: report.residual,
        })
    }

    /// The starting guess of the static solve at the wagon centres `centres` and speed `v`:
    /// the nominal assembly lowered by the estimated sag and bent onto the curve's chords.
    pub fn initial_guess(&self, centres: &[f64; WAGONS], v: f64) -> (Vec<f64>, Vec<f64>) {
        let (mut q, u) = self.nominal_state(centres, v);
        self.initial_sag(&mut q);
        self.initial_chords(&mut q);
        (q, u)
    }

    /// In a curve a straight body whose supports sit on the centreline lies inside it by the
    /// versine: place the carbodies (supported at the bogie centres) and the side frames
    /// (on their axles) so, as a starting guess.
    fn initial_chords(&self, q: &mut [f64]) {
        let (bogie, half_wheelbase) = self.support_spans();
        for b in &self.bodies {
            let span = match b.kind {
                BodyKind::Carbody => bogie,
                BodyKind::SideFrame { .. } => half_wheelbase,
                _ => continue,
            };
            let s = q[b.offset + slot::S];
            let kappa = self.route().curvature(s);
            // The versine lies in the horizontal plane; the canted frame sees it partly as
            // height (its y axis is rolled by the cant angle).
            let d = 0.5 * kappa * span * span;
            let phi = self.route().cant_angle(s);
            q[b.offset + slot::Y] += d * phi.cos();
            q[b.offset + slot::Z] += d * phi.sin();
        }
    }

    /// Lower every body by an estimate of its static sag (series springs under the weight
    /// above them), so that Newton starts with every contact and support closed. Only a
    /// starting guess: the solve finds the equilibrium.
    fn initial_sag(&self, q: &mut [f64]) {
        let rigid_z = self
            .contact_model()
            .table()
            .lookup(0.0, 0.0)
            .map(|c| c.z)
            .unwrap_or(0.0);
        let g = self.gravity();
        let mass_of = |kind: fn(&BodyKind) -> bool| -> f64 {
            self.bodies
                .iter()
                .filter(|b| b.wagon == 0 && kind(&b.kind))
                .map(|b| b.inertia.mass)
                .sum()
        };
        let total = mass_of(|_| true);
        let wheelsets = mass_of(|k| matches!(k, BodyKind::Wheelset { .. }));
        let carbody = mass_of(|k| matches!(k, BodyKind::Carbody));
        let bolsters = mass_of(|k| matches!(k, BodyKind::Bolster { .. }));
        let (k_pad, k_nest, k_plate) = self.support_stiffness();
        // Hertz approach of a wheel under an eighth of the wagon, from the contact model's
        // law at the centred pose is not needed exactly: 0.15 mm is the order for 32.5 t axles.
        let hertz = 1.5e-4;
        let pad = (total - wheelsets) * g / 8.0 / k_pad;
        let nest = (carbody + bolsters) * g / 4.0 / k_nest;
        let plate = carbody * g / 2.0 / k_plate;
        for b in &self.bodies {
            let dz = match b.kind {
                BodyKind::Wheelset { .. } => {
                    q[b.offset + slot::Z] = rigid_z;
                    -hertz
                }
                BodyKind::SideFrame { .. } => -hertz - pad,
                BodyKind::Bolster { .. } => -hertz - pad - nest,
                BodyKind::Carbody => -hertz - pad - nest - plate,
            };
            q[b.offset + slot::Z] += dz;
        }
    }
}
