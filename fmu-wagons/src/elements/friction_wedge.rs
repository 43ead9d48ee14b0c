//! A Ride Control (constant-damping) friction wedge: a massless wedge in a pocket of the bolster
//! end, pushed up by its own control spring seated in the pocket, wedged between the pocket's
//! slope face (on the bolster) and the side frame's vertical column face.
//!
//! A: side frame. B: bolster. Point: the centre of the column face, (+-wedge_longitudinal_offset,
//! +-journal_lateral_spacing/2, wedge_contact_height) from the bogie centre at rail level; the
//! wedge ahead of the nest has its column ahead ([`ColumnSide::Ahead`]), the other behind.
//! Reference: the nominal assembly, wedge seated with its control spring at the installed
//! length, both friction faces unstressed.
//!
//! # The wedge's equilibrium
//! In the wedge's plane take xi horizontal towards the column (xi = +x ahead, -x behind) and z
//! up; theta is the slope face's angle from the vertical; the gap between slope and column
//! narrows upwards, so the spring P (up, from the bolster) drives the wedge into it. Forces on
//! the wedge: spring (0, P); column (-N, F_c), N the column normal force and F_c the column
//! friction; slope S n + F_s t with n = (cos theta, -sin theta) the slope normal (bolster into
//! wedge) and t = (sin theta, cos theta) the slope direction deeper into the gap. The wedge is
//! massless, so
//! ```text
//!   along t:  P cos(theta) - N sin(theta) + F_c cos(theta) + F_s = 0
//!   along n:  S = P sin(theta) + N cos(theta) + F_c sin(theta)
//! ```
//! and the bolster receives what the column gives the wedge: (-N, F_c) (the spring and the slope
//! are internal to bolster + wedge). With mu_c, mu_s the column and slope friction and
//! phi_s = atan(mu_s), both faces sliding:
//! - upstroke (bolster rising): the column drags the wedge down, out of the gap: F_c = -mu_c N,
//!   F_s = +mu_s S, so N_up = P cot(theta - phi_s) / (1 + mu_c cot(theta - phi_s)) and the
//!   bolster feels F_up = -mu_c N_up;
//! - downstroke: F_c = +mu_c N, F_s = -mu_s S, so N_down = P cot(theta + phi_s) / (1 - mu_c
//!   cot(theta + phi_s)) and F_down = +mu_c N_down.
//!
//! For the data (P = 16.4 kN, theta = 37.5 deg, mu_c = 0.3, mu_s = 0.15): N_up = 19.2 kN,
//! F_up = -5.75 kN; N_down = 22.2 kN, F_down = +6.67 kN (more damping in compression). Since P
//! does not follow the bolster's vertical travel, these levels are constant: constant damping.
//!
//! # Model
//! The wedge rides in its pocket with one coordinate q along t relative to the bolster (the
//! slope's normal is rigid). Its column face has a lumped normal stiffness k_n, so
//! N = N0 + k_n (g + q sin theta) with g the bolster's displacement towards the column and
//! N0 = P0 cot(theta) the seating force at the reference; the control spring gives
//! P = P0 - k_cs q cos theta. Both faces are elasto-plastic sliders with stick stiffness k: the
//! column slider on the wedge's vertical travel relative to the side frame, u_c = w + q cos theta
//! (w the bolster's vertical displacement), the slope slider on q. For given motion and slider
//! state, q solves the along-t equilibrium: a piecewise-linear, decreasing function of q, solved
//! exactly by trying the stick/slip combinations of the two faces (stick-stick first) and
//! keeping the consistent one. The lumped normal compliance (softer than k) lets the wedge
//! reseat along its slope at a stroke reversal, so that the slope face reaches its friction
//! limit as in the closed forms above; with a rigid column the slope slider would keep whatever
//! force it had and the slope friction would never act in vertical strokes.
//!
//! Laterally the wedge moves with the bolster (the pocket's side walls guide it), so the column
//! friction also resists the bolster's lateral motion relative to the side frame: a third slider
//! on u_y with the same stick stiffness, capped by what the vertical friction leaves of the
//! column's friction cone, sqrt((mu_c N)^2 - F_c^2) (vertical first: while the wedge slides
//! vertically the cone is used up and the lateral friction vanishes, the limit of a slip velocity
//! that is mostly vertical; the exact isotropic cone would couple the lateral motion into the
//! wedge's equilibrium).

use nalgebra::Vector3;

use super::{RelativeMotion, Wrench};
use crate::data::WagonData;

/// Where the wedge's column face is, seen from the bolster.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnSide {
    /// The wedge ahead of the nest (column at larger x).
    Ahead,
    /// The wedge behind the nest.
    Behind,
}

/// The wedge's hidden state: the slip coordinates of its two friction sliders.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WedgeState {
    /// Vertical position of the wedge relative to the column at which the column slider is
    /// unstressed, m.
    pub column_slip: f64,
    /// Position of the wedge along its slope at which the slope slider is unstressed, m.
    pub slope_slip: f64,
    /// Lateral position of the wedge (with the bolster) relative to the column at which the
    /// column's lateral slider is unstressed, m.
    pub lateral_slip: f64,
    /// The stick/slip combination of the two faces found at the last evaluation, tried first
    /// at the next one. A speed hint only: the equilibrium is unique, so any value (0 for a new
    /// wedge) gives the same result.
    pub mode_hint: u8,
}

/// One friction wedge with its control spring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionWedge {
    /// +1 for the column ahead, -1 behind.
    pub column_sign: f64,
    /// Slope angle from the vertical, rad.
    pub slope_angle: f64,
    /// Control spring stiffness, N/m.
    pub control_spring_stiffness: f64,
    /// Control spring preload at the installed length, N.
    pub control_spring_preload: f64,
    /// Wedge - column friction coefficient.
    pub column_friction: f64,
    /// Wedge - slope friction coefficient.
    pub slope_friction: f64,
    /// Stick stiffness of both faces, N/m.
    pub stick_stiffness: f64,
    /// Lumped normal stiffness of the column face, N/m.
    pub column_normal_stiffness: f64,
    /// sin and cos of the slope angle (cached: the step loop evaluates 32 wedges).
    sin_cos: (f64, f64),
}

/// Everything the wedge transmits, for tests and outputs (forces in N, on the wedge unless
/// said otherwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WedgeForces {
    /// The wrench on the bolster.
    pub wrench: Wrench,
    /// Column normal force N (>= 0).
    pub column_normal: f64,
    /// Column friction on the wedge, vertical (up positive) = the vertical force on the bolster.
    pub column_friction: f64,
    /// Column friction on the wedge, lateral (left positive) = the lateral force on the bolster.
    pub lateral_friction: f64,
    /// Slope normal force S.
    pub slope_normal: f64,
    /// Slope friction on the wedge along t (deeper into the gap positive).
    pub slope_friction: f64,
    /// Control spring force P.
    pub control_spring: f64,
    /// The wedge's travel q along its slope from its reference seat, m.
    pub pocket_travel: f64,
    /// Whether each face slides (column, slope).
    pub sliding: [bool; 2],
    /// False when the wedge is loose (its control spring at its free length: the bolster has
    /// moved so far from the column that nothing holds the wedge) and transmits nothing.
    pub seated: bool,
}

/// Stick/slip combinations of the wedge's two faces.
const MODE_COUNT: usize = 9;

/// `a + b q`.
#[derive(Clone, Copy)]
struct Linear(f64, f64);

impl Linear {
    fn at(self, q: f64) -> f64 {
        self.0 + self.1 * q
    }
    fn scale(self, k: f64) -> Linear {
        Linear(k * self.0, k * self.1)
    }
    fn add(self, o: Linear) -> Linear {
        Linear(self.0 + o.0, self.1 + o.1)
    }
}

impl FrictionWedge {
    /// From the wagon data, for the wedge on `side` of its nest.
    pub fn from_data(d: &WagonData, side: ColumnSide) -> FrictionWedge {
        let f = &d.friction_wedge;
        FrictionWedge {
            column_sign: match side {
                ColumnSide::Ahead => 1.0,
                ColumnSide::Behind => -1.0,
            },
            slope_angle: f.slope_angle_deg.to_radians(),
            control_spring_stiffness: f.control_spring_stiffness,
            control_spring_preload: f.control_spring_stiffness
                * (f.control_spring_free_length - f.control_spring_installed_length),
            column_friction: f.column_friction,
            slope_friction: f.slope_friction,
            stick_stiffness: f.stick_stiffness,
            column_normal_stiffness: f.column_normal_stiffness,
            sin_cos: f.slope_angle_deg.to_radians().sin_cos(),
        }
    }

    /// The wedge points in bogie coordinates: side (left, right) x column (ahead, behind).
    pub fn points(d: &WagonData) -> [[Vector3<f64>; 2]; 2] {
        let g = &d.geometry;
        let (x, y, z) = (
            g.wedge_longitudinal_offset,
            g.journal_lateral_spacing / 2.0,
            g.wedge_contact_height,
        );
        [
            [Vector3::new(x, y, z), Vector3::new(-x, y, z)],
            [Vector3::new(x, -y, z), Vector3::new(-x, -y, z)],
        ]
    }

    /// Column normal force and vertical friction force on the bolster while both faces slide,
    /// from the closed form (see the module doc) for a control spring force `p`:
    /// `((N_up, F_up), (N_down, F_down))`.
    pub fn sliding_levels(&self, p: f64) -> ((f64, f64), (f64, f64)) {
        let phi = self.slope_friction.atan();
        let up = 1.0 / (self.slope_angle - phi).tan();
        let down = 1.0 / (self.slope_angle + phi).tan();
        let n_up = p * up / (1.0 + self.column_friction * up);
        let n_down = p * down / (1.0 - self.column_friction * down);
        (
            (n_up, -self.column_friction * n_up),
            (n_down, self.column_friction * n_down),
        )
    }

    /// The slider state in which the wedge, at motion `m`, has all three friction forces zero:
    /// the wedge seated where its spring and column alone balance it,
    /// q = -k_n g sin(theta) / (k_cs cos^2(theta) + k_n sin^2(theta)), and every slip coordinate at
    /// the current displacement. For the initial state after a frictionless static solve: the
    /// sliders then start unstressed at the equilibrium.
    pub fn unstressed_state(&self, m: &RelativeMotion) -> WedgeState {
        let (s, c) = self.sin_cos;
        let kn = self.column_normal_stiffness;
        let g = self.column_sign * m.displacement.x;
        let q = -kn * g * s / (self.control_spring_stiffness * c * c + kn * s * s);
        WedgeState {
            column_slip: m.displacement.z + c * q,
            slope_slip: q,
            lateral_slip: m.displacement.y,
            mode_hint: 0,
        }
    }

    /// The wrench on the bolster (B) in the side frame's axes and the next slider state.
    pub fn evaluate(&self, state: &WedgeState, m: &RelativeMotion) -> (Wrench, WedgeState) {
        let (f, s) = self.evaluate_detailed(state, m);
        (f.wrench, s)
    }

    /// As [`FrictionWedge::evaluate`], with every internal force.
    pub fn evaluate_detailed(
        &self,
        state: &WedgeState,
        m: &RelativeMotion,
    ) -> (WedgeForces, WedgeState) {
        let (s, c) = self.sin_cos;
        let (k, kn, kcs) = (
            self.stick_stiffness,
            self.column_normal_stiffness,
            self.control_spring_stiffness,
        );
        let (mu_c, mu_s) = (self.column_friction, self.slope_friction);
        let p0 = self.control_spring_preload;
        let w = m.displacement.z;
        let g = self.column_sign * m.displacement.x;
        // Every quantity as a + b q
        let normal = Linear(p0 * c / s + kn * g, kn * s);
        let spring = Linear(p0, -kcs * c);
        let column_trial = Linear(-k * (w - state.column_slip), -k * c);
        let slope_trial = Linear(k * state.slope_slip, -k);
        let tol = 1e-9 * p0;

        // (column mode, slope mode): 0 stick, +-1 sliding with the friction force along +-.
        const MODES: [(f64, f64); MODE_COUNT] = [
            (0.0, 0.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 1.0),
            (0.0, -1.0),
            (1.0, 1.0),
            (1.0, -1.0),
            (-1.0, 1.0),
            (-1.0, -1.0),
        ];
        // the last combination first, then all in order
        let hint = usize::from(state.mode_hint).min(MODE_COUNT - 1);
        for attempt in 0..=MODE_COUNT {
            let index = if attempt == 0 { hint } else { attempt - 1 };
            if attempt > 0 && index == hint {
                continue;
            }
            let (mc, ms) = MODES[index];
            let fc = if mc == 0.0 {
                column_trial
            } else {
                normal.scale(mc * mu_c)
            };
            let slope_normal = spring.scale(s).add(normal.scale(c)).add(fc.scale(s));
            let fs = if ms == 0.0 {
                slope_trial
            } else {
                slope_normal.scale(ms * mu_s)
            };
            let residual = spring
                .scale(c)
                .add(normal.scale(-s))
                .add(fc.scale(c))
                .add(fs);
            if residual.1 >= 0.0 {
                continue; // not a decreasing branch: no unique equilibrium on it
            }
            let q = -residual.0 / residual.1;
            let (n, p, sn) = (normal.at(q), spring.at(q), slope_normal.at(q));
            if n <= 0.0 || p <= 0.0 || sn <= 0.0 {
                continue;
            }
            let (ct, st) = (column_trial.at(q), slope_trial.at(q));
            let consistent = |mode: f64, trial: f64, cap: f64| {
                if mode == 0.0 {
                    trial.abs() <= cap + tol
                } else {
                    mode * trial >= cap - tol
                }
            };
            if !consistent(mc, ct, mu_c * n) || !consistent(ms, st, mu_s * sn) {
                continue;
            }
            let (fc, fs) = (fc.at(q), fs.at(q));
            // lateral: what the vertical friction leaves of the column's cone
            let lateral_cap = ((mu_c * n) * (mu_c * n) - fc * fc).max(0.0).sqrt();
            let (fy, lateral_slip) =
                super::slider(k, m.displacement.y, state.lateral_slip, lateral_cap);
            let next = WedgeState {
                column_slip: if mc == 0.0 {
                    state.column_slip
                } else {
                    w + c * q + fc / k
                },
                slope_slip: if ms == 0.0 {
                    state.slope_slip
                } else {
                    q + fs / k
                },
                lateral_slip,
                mode_hint: index as u8,
            };
            return (
                WedgeForces {
                    wrench: Wrench {
                        force: Vector3::new(-self.column_sign * n, fy, fc),
                        moment: Vector3::zeros(),
                    },
                    column_normal: n,
                    column_friction: fc,
                    lateral_friction: fy,
                    slope_normal: sn,
                    slope_friction: fs,
                    control_spring: p,
                    pocket_travel: q,
                    sliding: [mc != 0.0, ms != 0.0],
                    seated: true,
                },
                next,
            );
        }
        // No seated equilibrium: the bolster has moved so far from the column that the control
        // spring reached its free length; the wedge is loose and transmits nothing.
        (
            WedgeForces {
                wrench: Wrench::default(),
                column_normal: 0.0,
                column_friction: 0.0,
                lateral_friction: 0.0,
                slope_normal: 0.0,
                slope_friction: 0.0,
                control_spring: 0.0,
                pocket_travel: f64::NAN,
                sliding: [false, false],
                seated: false,
            },
            *state,
        )
    }
}
