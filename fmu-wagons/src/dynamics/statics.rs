//! Newton's method for the static (quasi-static) equilibrium of the whole group, with a dense
//! LU from `faer` on a finite-difference Jacobian.
//!
//! A 248 x 248 LU costs about 10 Mflop (milliseconds): right for initialization, too slow for
//! the step loop, which never calls this.

use faer::linalg::solvers::Solve;
use faer::Mat;

/// Settings of the Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Converged when the max-norm of the scaled residual is below this.
    pub tolerance: f64,
    /// Give up after this many iterations.
    pub max_iterations: usize,
    /// Finite-difference increment of unknown i, relative to its scale: `fd_relative * scale[i]`.
    pub fd_relative: f64,
    /// Added to every diagonal entry of the Jacobian, relative to its largest entry: a
    /// proximal term that keeps directions without stiffness (a body free within a clearance)
    /// where they are instead of making the Jacobian singular; 0 for plain Newton.
    pub regularization: f64,
    /// Largest change of any unknown in one iteration, in units of its scale (the step is
    /// shortened to it): keeps a nonlinear contact from being linearised far outside its
    /// range; `f64::INFINITY` for plain Newton.
    pub max_change: f64,
}

/// Outcome of a converged solve.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonReport {
    /// Iterations taken.
    pub iterations: usize,
    /// Final max-norm of the residual.
    pub residual: f64,
}

/// Why the solve failed.
#[derive(Debug, thiserror::Error)]
pub enum NewtonError<E> {
    /// The residual function failed.
    #[error("{0}")]
    Model(E),
    /// No convergence.
    #[error("static equilibrium: Newton did not converge in {iterations} iterations (residual {residual:e}, worst unknown {worst})")]
    NoConvergence {
        /// Iterations taken.
        iterations: usize,
        /// Last residual norm.
        residual: f64,
        /// Index of the largest residual component.
        worst: usize,
    },
    /// The Jacobian is singular or the step is not finite.
    #[error("static equilibrium: singular Jacobian at iteration {iteration}")]
    Singular {
        /// Iteration.
        iteration: usize,
    },
}

/// Solve `residual(x) = 0` from `x` (updated in place). `scale[i]` is a typical size of unknown
/// i (for the finite-difference increments, `fd_relative * scale[i]`). The residual must be
/// scaled by the caller so that `tolerance` is meaningful for every component. A backtracking
/// line search halves the step while the residual norm does not decrease.
pub fn newton<E>(
    mut residual: impl FnMut(&[f64], &mut [f64]) -> Result<(), E>,
    x: &mut [f64],
    scale: &[f64],
    settings: &NewtonSettings,
) -> Result<NewtonReport, NewtonError<E>> {
    let n = x.len();
    let mut r = vec![0.0; n];
    let mut rp = vec![0.0; n];
    let mut xt = vec![0.0; n];
    let norm = |v: &[f64]| v.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
    residual(x, &mut r).map_err(NewtonError::Model)?;
    let mut res = norm(&r);
    for it in 0..settings.max_iterations {
        if res < settings.tolerance {
            return Ok(NewtonReport {
                iterations: it,
                residual: res,
            });
        }
        let mut jac = Mat::<f64>::zeros(n, n);
        xt.copy_from_slice(x);
        for j in 0..n {
            let d = settings.fd_relative * scale[j];
            xt[j] = x[j] + d;
            residual(&xt, &mut rp).map_err(NewtonError::Model)?;
            xt[j] = x[j];
            for i in 0..n {
                jac[(i, j)] = (rp[i] - r[i]) / d;
            }
        }
        if settings.regularization > 0.0 {
            let mut big = 0.0_f64;
            for j in 0..n {
                for i in 0..n {
                    big = big.max(jac[(i, j)].abs());
                }
            }
            for i in 0..n {
                jac[(i, i)] += settings.regularization * big;
            }
        }
        let rhs = Mat::<f64>::from_fn(n, 1, |i, _| -r[i]);
        let dx = jac.partial_piv_lu().solve(&rhs);
        if (0..n).any(|i| !dx[(i, 0)].is_finite()) {
            return Err(NewtonError::Singular { iteration: it });
        }
        let biggest = (0..n).fold(0.0_f64, |m, i| m.max((dx[(i, 0)] / scale[i]).abs()));
        let mut lambda = if biggest > settings.max_change {
            settings.max_change / biggest
        } else {
            1.0
        };
        loop {
            for i in 0..n {
                xt[i] = x[i] + lambda * dx[(i, 0)];
            }
            residual(&xt, &mut rp).map_err(NewtonError::Model)?;
            let rn = norm(&rp);
            if rn < res || lambda < 1e-4 {
                x.copy_from_slice(&xt);
                r.copy_from_slice(&rp);
                res = rn;
                break;
            }
            lambda *= 0.5;
        }
    }
    if res < settings.tolerance {
        return Ok(NewtonReport {
            iterations: settings.max_iterations,
            residual: res,
        });
    }
    let worst = (0..n)
        .max_by(|&a, &b| r[a].abs().total_cmp(&r[b].abs()))
        .unwrap_or(0);
    Err(NewtonError::NoConvergence {
        iterations: settings.max_iterations,
        residual: res,
        worst,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of three masses hanging on nonlinear (cubic-hardening) springs: the solution is
    /// known in closed form from the spring law, top to bottom.
    #[test]
    fn hanging_chain_on_hardening_springs() {
        let (k, c, w) = (1000.0, 1e6, 50.0);
        let spring = |d: f64| k * d + c * d * d * d;
        let res = |x: &[f64], r: &mut [f64]| -> Result<(), ()> {
            // x = downward displacements; spring i between mass i-1 (or ceiling) and i.
            let ext = [x[0], x[1] - x[0], x[2] - x[1]];
            for i in 0..3 {
                let above = spring(ext[i]);
                let below = if i < 2 { spring(ext[i + 1]) } else { 0.0 };
                r[i] = (w - above + below) / w;
            }
            Ok(())
        };
        let mut x = vec![0.0; 3];
        let rep = newton(
            res,
            &mut x,
            &[0.01; 3],
            &NewtonSettings {
                tolerance: 1e-12,
                max_iterations: 50,
                fd_relative: 1e-6,
                regularization: 0.0,
                max_change: f64::INFINITY,
            },
        )
        .unwrap();
        // Spring i carries (3 - i) w: invert the cubic by bisection, independently.
        let invert = |f: f64| {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if spring(m) > f {
                    hi = m
                } else {
                    lo = m
                }
            }
            0.5 * (lo + hi)
        };
        let d = [invert(3.0 * w), invert(2.0 * w), invert(w)];
        let expect = [d[0], d[0] + d[1], d[0] + d[1] + d[2]];
        for i in 0..3 {
            assert!((x[i] - expect[i]).abs() < 1e-9, "{x:?} vs {expect:?}");
        }
        assert!(rep.iterations < 30);
    }

    #[test]
    fn no_root_is_reported() {
        let res = |x: &[f64], r: &mut [f64]| -> Result<(), ()> {
            r[0] = x[0] * x[0] + 1.0;
            Ok(())
        };
        let mut x = vec![0.5];
        let err = newton(
            res,
            &mut x,
            &[1.0],
            &NewtonSettings {
                tolerance: 1e-10,
                max_iterations: 20,
                fd_relative: 1e-7,
                regularization: 0.0,
                max_change: f64::INFINITY,
            },
        )
        .unwrap_err();
        assert!(matches!(
            err,
            NewtonError::NoConvergence { .. } | NewtonError::Singular { .. }
        ));
    }
}
