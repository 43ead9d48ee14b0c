//! Time integration: semi-implicit (symplectic) Euler in equal sub-steps that land exactly on
//! the end of the communication step.
//!
//! Why this scheme: every force element of the group is a function of positions and velocities
//! with at most first-order hidden state (friction sliders, gear hysteresis), and the stiffest
//! mode (a wheelset bouncing on its Hertz contacts, about 220 Hz; `docs/wagon-group.md` lists
//! them) is far below the stability limit `h < 2 / omega_max` at the default step, so one force
//! evaluation per sub-step is the cheapest scheme that is stable; its accuracy is shown by the
//! convergence study of the step limit. Hidden states are evaluated as trial values and committed
//! once per accepted sub-step, so a trial evaluation (Newton, a Jacobian column) never changes
//! them.

/// What the integrator needs from a model.
pub trait Dynamics {
    /// The error type of a force evaluation.
    type Error;
    /// Second derivatives `a` of the coordinates at time `t` (s), coordinates `q` and their rates
    /// `u`, from the committed hidden states; the trial hidden states are kept for [`commit`].
    ///
    /// [`commit`]: Dynamics::commit
    fn accelerations(
        &mut self,
        t: f64,
        q: &[f64],
        u: &[f64],
        a: &mut [f64],
    ) -> Result<(), Self::Error>;
    /// Accept the trial hidden states of the last evaluation.
    fn commit(&mut self);
    /// After each sub-step's update of `(q, u)`: lets the model adjust the rates where its
    /// coordinates' definition changes (a body's frame crossing a kink of the track), so that
    /// absolute velocities stay continuous. Default: nothing.
    fn after_substep(&mut self, _q: &mut [f64], _u: &mut [f64]) {}
}

/// Semi-implicit Euler: `u += h a(t, q, u)`, then `q += h u`.
#[derive(Debug, Clone)]
pub struct SemiImplicitEuler {
    a: Vec<f64>,
}

impl SemiImplicitEuler {
    /// For `dofs` coordinates (allocates once).
    pub fn new(dofs: usize) -> Self {
        SemiImplicitEuler { a: vec![0.0; dofs] }
    }

    /// Number of sub-steps for a step `h` under the limit `max_step` (both s).
    pub fn substeps(h: f64, max_step: f64) -> usize {
        // A step within a relative 1e-9 of a multiple of max_step does not take an extra one.
        ((h / max_step) * (1.0 - 1e-9)).ceil().max(1.0) as usize
    }

    /// Advance `(q, u)` from `t` by `h` in equal sub-steps of at most `max_step`; returns the
    /// number of sub-steps. The last sub-step ends exactly at `t + h`. No allocation.
    pub fn advance<D: Dynamics>(
        &mut self,
        model: &mut D,
        t: f64,
        h: f64,
        max_step: f64,
        q: &mut [f64],
        u: &mut [f64],
    ) -> Result<usize, D::Error> {
        let n = Self::substeps(h, max_step);
        let dt = h / n as f64;
        for k in 0..n {
            let tk = t + dt * k as f64;
            model.accelerations(tk, q, u, &mut self.a)?;
            Self::substep_from(model, dt, &self.a, q, u);
        }
        Ok(n)
    }

    /// One sub-step of length `dt` (s) from accelerations `a` that the model has already
    /// evaluated at `(q, u)` (its trial hidden states are those of that evaluation): commit,
    /// `u += dt a`, `q += dt u`, then the model's `after_substep`. [`Self::advance`] does the
    /// same after each evaluation.
    #[inline]
    pub fn substep_from<D: Dynamics>(
        model: &mut D,
        dt: f64,
        a: &[f64],
        q: &mut [f64],
        u: &mut [f64],
    ) {
        model.commit();
        for ((qi, ui), ai) in q.iter_mut().zip(u.iter_mut()).zip(a) {
            *ui += dt * ai;
            *qi += dt * *ui;
        }
        model.after_substep(q, u);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x'' = -w^2 x - 2 zeta w x'.
    struct Oscillator {
        w: f64,
        zeta: f64,
        evaluations: usize,
    }

    impl Dynamics for Oscillator {
        type Error = ();
        fn accelerations(
            &mut self,
            _t: f64,
            q: &[f64],
            u: &[f64],
            a: &mut [f64],
        ) -> Result<(), ()> {
            self.evaluations += 1;
            a[0] = -self.w * self.w * q[0] - 2.0 * self.zeta * self.w * u[0];
            Ok(())
        }
        fn commit(&mut self) {}
    }

    /// Semi-implicit Euler preserves a modified energy: the amplitude of an undamped
    /// oscillator neither grows nor decays over many periods (within O(h w)), and the phase
    /// error after one period is O((h w)^2): both checked against the closed form cos(w t).
    #[test]
    fn undamped_oscillator_keeps_its_amplitude_and_converges_in_phase() {
        let w = 2.0 * std::f64::consts::PI * 10.0;
        let mut errs = Vec::new();
        for &dt in &[1e-3, 5e-4, 2.5e-4] {
            let mut m = Oscillator {
                w,
                zeta: 0.0,
                evaluations: 0,
            };
            let mut integ = SemiImplicitEuler::new(1);
            let (mut q, mut u) = ([1.0], [0.0]);
            // 100 periods in communication steps of 1 ms.
            let mut amp: f64 = 0.0;
            for k in 0..10_000 {
                integ
                    .advance(&mut m, k as f64 * 1e-3, 1e-3, dt, &mut q, &mut u)
                    .unwrap();
                if k >= 9_000 {
                    amp = amp.max(q[0].abs());
                }
            }
            // Modified energy: the amplitude stays within h w / 2 of 1 (here at most 3 %).
            assert!(
                (amp - 1.0).abs() < 0.5 * dt * w + 1e-3,
                "dt {dt}: amplitude {amp}"
            );
            let exact = (w * 10.0).cos();
            errs.push((q[0] - exact).abs());
            assert_eq!(m.evaluations, (1e-3 / dt).round() as usize * 10_000);
        }
        // First order in the phase (O(h w)^2 per period, times 100 periods): halving the step
        // must shrink the error (ratio near 4 for the phase term).
        assert!(errs[1] < errs[0] && errs[2] < errs[1], "{errs:?}");
    }

    #[test]
    fn substeps_land_on_the_step_end() {
        assert_eq!(SemiImplicitEuler::substeps(1e-3, 1e-4), 10);
        assert_eq!(SemiImplicitEuler::substeps(1e-5, 1e-4), 1);
        assert_eq!(SemiImplicitEuler::substeps(2.5e-4, 1e-4), 3);
        // The decay of a damped oscillator over 1 s at 0.1 ms sub-steps matches exp(-zeta w t).
        let (w, zeta) = (2.0 * std::f64::consts::PI * 5.0, 0.05);
        let mut m = Oscillator {
            w,
            zeta,
            evaluations: 0,
        };
        let mut integ = SemiImplicitEuler::new(1);
        let (mut q, mut u) = ([1.0], [0.0]);
        let mut peak: f64 = 0.0;
        for k in 0..1000 {
            integ
                .advance(&mut m, k as f64 * 1e-3, 1e-3, 1e-4, &mut q, &mut u)
                .unwrap();
            if k >= 900 {
                peak = peak.max(q[0].abs());
            }
        }
        let envelope = (-zeta * w * 0.95).exp();
        // Peak over the last 0.1 s against the envelope in the middle of that window (the
        // envelope changes by 15 % across it): within 10 %.
        assert!((peak / envelope - 1.0).abs() < 0.1, "{peak} vs {envelope}");
    }
}
