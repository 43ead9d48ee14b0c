//! The draft gear of one connection (slack + both gears), symmetric in tension and compression.
//!
//! With x the extension (m, positive in tension) and |x| beyond the free slack, the gear force
//! (N, tension positive) is
//!
//! `F = sign(x) clamp(F_locked + c |x|', F_unloading(|x|), F_loading(|x|))`
//!
//! where `F_locked` is the hidden state: it follows the displacement with the locked stiffness
//! k (`F_locked += k d|x|`) and is itself kept between the envelopes. Inside the slack F = 0.
//! Beyond the gear travel a solid stop (an elastic spring, no hysteresis) acts in addition and the
//! gear itself stays at its travel. Because both envelopes start at the slack with zero force and
//! the damping acts only through the clamp, the force is continuous in x and x' everywhere: it
//! never jumps when the direction of motion reverses. Loading along the loading envelope and
//! unloading along the locked branch and the unloading envelope closes a loop of positive area.

use crate::scenario::DraftGearData;

/// A piecewise-linear envelope |F|(|x|) (m -> N), extended with its last slope.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    x: Vec<f64>,
    f: Vec<f64>,
    /// Slope of segment i, N/m.
    k: Vec<f64>,
    /// Integral of the envelope from x[0] to x[i], J.
    area: Vec<f64>,
}

impl Envelope {
    fn new(points: &[[f64; 2]]) -> Envelope {
        let x: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let f: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let mut area = vec![0.0; x.len()];
        for i in 1..x.len() {
            area[i] = area[i - 1] + 0.5 * (f[i] + f[i - 1]) * (x[i] - x[i - 1]);
        }
        let k = (0..x.len() - 1)
            .map(|i| (f[i + 1] - f[i]) / (x[i + 1] - x[i]))
            .collect();
        Envelope { x, f, k, area }
    }

    /// Index of the segment [x[i], x[i+1]] that holds `a` (the last one beyond the end).
    #[inline]
    fn segment(&self, a: f64) -> usize {
        let n = self.x.len();
        let mut i = 0;
        while i + 2 < n && a > self.x[i + 1] {
            i += 1;
        }
        i
    }

    /// Force at |x| = a (a >= x[0]), N.
    #[inline]
    pub fn force(&self, a: f64) -> f64 {
        let i = self.segment(a);
        self.f[i] + self.k[i] * (a - self.x[i])
    }

    /// Slope at |x| = a, N/m.
    pub fn slope(&self, a: f64) -> f64 {
        self.k[self.segment(a)]
    }

    /// Integral of the envelope from the slack to a, J.
    pub fn integral(&self, a: f64) -> f64 {
        let i = self.segment(a);
        let fa = self.force(a);
        self.area[i] + 0.5 * (self.f[i] + fa) * (a - self.x[i])
    }

    /// The displacement at which the envelope reaches force `f` (>= 0); envelopes are
    /// non-decreasing, so this is the smallest such displacement.
    pub fn inverse(&self, f: f64) -> f64 {
        let n = self.x.len();
        for i in 0..n - 1 {
            let last = i + 2 == n;
            if f <= self.f[i + 1] || last {
                let df = self.f[i + 1] - self.f[i];
                if df <= 0.0 {
                    if f <= self.f[i] {
                        return self.x[i];
                    }
                    continue;
                }
                return self.x[i] + (f - self.f[i]) / df * (self.x[i + 1] - self.x[i]);
            }
        }
        *self.x.last().unwrap()
    }
}

/// The characteristic, shared by every connection.
#[derive(Debug, Clone, PartialEq)]
pub struct DraftGear {
    /// Free slack (half the free play), m.
    pub slack: f64,
    /// Gear travel: the solid stop begins beyond, m.
    pub travel: f64,
    pub loading: Envelope,
    pub unloading: Envelope,
    /// Locked-branch stiffness, N/m.
    pub k_locked: f64,
    /// Damping inside the envelopes, N s/m.
    pub c_locked: f64,
    /// Solid stop stiffness, N/m.
    pub k_stop: f64,
}

/// The hidden state of one gear.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GearState {
    /// Locked (friction) force, tension positive, N.
    pub f_locked: f64,
    /// Gear displacement (extension clipped to +- travel) at the last update, m.
    pub x_gear: f64,
}

impl DraftGear {
    pub fn from_data(d: &DraftGearData) -> DraftGear {
        DraftGear {
            slack: d.loading[0][0],
            travel: d.travel,
            loading: Envelope::new(&d.loading),
            unloading: Envelope::new(&d.unloading),
            k_locked: d.locked_stiffness,
            c_locked: d.locked_damping,
            k_stop: d.stop_stiffness,
        }
    }

    /// Loading envelope |F| at |x| = a within [slack, travel], N.
    pub fn loading_force(&self, a: f64) -> f64 {
        if a <= self.slack {
            0.0
        } else {
            self.loading.force(a.min(self.travel))
        }
    }

    /// Unloading envelope |F| at |x| = a within [slack, travel], N.
    pub fn unloading_force(&self, a: f64) -> f64 {
        if a <= self.slack {
            0.0
        } else {
            self.unloading.force(a.min(self.travel))
        }
    }

    /// The gear at extension `x` (m) with rate `x_dot` (m/s), from the committed state `st`:
    /// returns the force (N, tension positive) and the trial state the gear would have there,
    /// without changing anything. Use it wherever a force is needed at a point that may not be
    /// the step's end (the stages of a multi-stage integrator, the iterations of a Newton or
    /// fixed-point solve, a Jacobian's perturbations) and commit the trial state (`*st =
    /// trial`) once, when the step is accepted: the hysteresis must only see the accepted
    /// path, or trial points would move the locked force.
    #[inline]
    pub fn evaluate(&self, st: &GearState, x: f64, x_dot: f64) -> (f64, GearState) {
        let a = x.abs();
        if a <= self.slack {
            return (
                0.0,
                GearState {
                    f_locked: 0.0,
                    x_gear: x,
                },
            );
        }
        let sgn = if x > 0.0 { 1.0 } else { -1.0 };
        let ag = a.min(self.travel);
        let x_gear = sgn * ag;
        // The locked force in the magnitude sense of the current side; a change of side passed
        // through the slack, where the locked force is zero.
        let prev = if st.f_locked * sgn < 0.0 {
            0.0
        } else {
            st.f_locked * sgn
        };
        let prev_ag = if st.x_gear * sgn > self.slack {
            st.x_gear * sgn
        } else {
            self.slack
        };
        let hi = self.loading.force(ag);
        let lo = self.unloading.force(ag);
        let locked = (prev + self.k_locked * (ag - prev_ag)).clamp(lo, hi);
        let damped = if a < self.travel {
            (locked + self.c_locked * sgn * x_dot).clamp(lo, hi)
        } else {
            locked
        };
        let stop = if a > self.travel {
            self.k_stop * (a - self.travel)
        } else {
            0.0
        };
        (
            sgn * (damped + stop),
            GearState {
                f_locked: sgn * locked,
                x_gear,
            },
        )
    }

    /// [`DraftGear::evaluate`] and commit: advance the gear to extension `x` (m) with rate
    /// `x_dot` (m/s), store the new hidden state in `st` and return the force (N, tension
    /// positive). For an integrator that evaluates every force once per accepted step (the
    /// train's explicit sub-steps); anything that evaluates trial points uses `evaluate`.
    #[inline]
    pub fn update(&self, st: &mut GearState, x: f64, x_dot: f64) -> f64 {
        let (f, trial) = self.evaluate(st, x, x_dot);
        *st = trial;
        f
    }

    /// The state of a gear loaded monotonically from zero to extension `x`.
    pub fn loaded_state(&self, x: f64) -> GearState {
        let a = x.abs();
        if a <= self.slack {
            return GearState {
                f_locked: 0.0,
                x_gear: x,
            };
        }
        let sgn = x.signum();
        let ag = a.min(self.travel);
        GearState {
            f_locked: sgn * self.loading.force(ag),
            x_gear: sgn * ag,
        }
    }

    /// The extension at which a gear loaded monotonically from zero carries force `f` (N):
    /// the inverse of the loading envelope plus the solid stop; 0 for f = 0.
    pub fn loaded_extension(&self, f: f64) -> f64 {
        let m = f.abs();
        if m == 0.0 {
            return 0.0;
        }
        let f_travel = self.loading.force(self.travel);
        let a = if m <= f_travel {
            self.loading.inverse(m).max(self.slack)
        } else {
            self.travel + (m - f_travel) / self.k_stop
        };
        f.signum() * a
    }

    /// Energy stored in a gear (J): what it returns when it unloads from its state along the
    /// locked branch to the unloading envelope and down that to the slack, plus the solid stop's
    /// elastic energy. `x` is the current extension (m), `st` the state committed at that x.
    pub fn stored_energy(&self, st: &GearState, x: f64) -> f64 {
        let a = x.abs();
        if a <= self.slack {
            return 0.0;
        }
        let ag = a.min(self.travel);
        let f = st.f_locked.abs();
        let stop = if a > self.travel {
            0.5 * self.k_stop * (a - self.travel).powi(2)
        } else {
            0.0
        };
        // Where the locked line F = f - k (ag - xi) meets the unloading envelope: g(xi) =
        // f - k (ag - xi) - U(xi) increases with xi (k exceeds every envelope slope).
        let g = |xi: f64| f - self.k_locked * (ag - xi) - self.unloading.force(xi);
        let xu = if g(ag) <= 0.0 {
            ag
        } else {
            // Walk the unloading breakpoints down from ag to find the bracketing segment.
            let mut hi = ag;
            let mut lo = self.slack;
            for &xb in self.unloading.x.iter().rev() {
                if xb < ag && xb > self.slack {
                    if g(xb) <= 0.0 {
                        lo = xb;
                        break;
                    }
                    hi = xb;
                }
            }
            // g is linear on [lo, hi]: solve exactly.
            let (glo, ghi) = (g(lo), g(hi));
            if ghi - glo > 0.0 {
                lo + (hi - lo) * (-glo) / (ghi - glo)
            } else {
                lo
            }
        };
        let fu = self.unloading.force(xu.max(self.slack));
        self.unloading.integral(xu.max(self.slack)) + 0.5 * (f + fu) * (ag - xu) + stop
    }
}
