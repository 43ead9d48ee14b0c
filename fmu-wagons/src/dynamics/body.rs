//! One rigid body described relative to the track frame at its own arc length.
//!
//! Coordinates `q = [s, y, z, roll, pitch, yaw]`: the arc length of the body's frame, the
//! lateral and vertical offsets of its centre of mass in that frame (m; z from the body's nominal
//! height), and its rotation relative to the frame, `R_b = Rz(yaw) Ry(pitch) Rx(roll)` (rad).
//! Global rotation `R = R_f(s) R_b`. A wheelset has no pitch coordinate: its spin is not a state
//! but follows from the axle-torque balance (see [`crate::contact`]); its rotational equations
//! are those of an axisymmetric rotor in the non-spinning axle frame.
//!
//! The equations of motion follow from the kinematics of the moving frame, not from added
//! correction forces. With `p = (0, y, z)` and `w` the absolute velocity in track axes,
//! ```text
//! w = e_x s' + s' Omega x p + p'
//! a = (e_x + Omega x p) s'' + p'' + s'^2 (Omega' x p + Omega x e_x + Omega x (Omega x p))
//!     + 2 s' Omega x p'
//! omega_b = R_b^T Omega s' + E(roll, pitch) [roll', pitch', yaw']
//! ```
//! (centripetal `s'^2 Omega x e_x`, Euler `Omega' x p`, Coriolis `2 s' Omega x p'`). Both are
//! affine in the second derivatives, `a = A_t q'' + b_t`, `omega_b' = A_r q'' + b_r`, and the
//! projection on the coordinates (Kane) gives the body's own mass matrix
//! `M = m A_t^T A_t + A_r^T I A_r` and right-hand side
//! `A_t^T (F - m b_t) + A_r^T (M_b - I b_r - omega x I omega_abs)`: one 6 x 6 (5 x 5) system per
//! body, since every body has its own coordinates. `A = [A_t; A_r]` is square (a wheelset:
//! without the axle row and the pitch column) and invertible, so the system is solved as
//! `A q'' = W^-1 r` (W = diag(m, m, m, I)), which is triangular up to the 3 x 3 matrix E of the
//! Euler-angle rates: no mass matrix is formed.

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::angle::sin_cos;
use crate::track::Frame;

/// How a body is jointed to its track frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Joint {
    /// Six coordinates: s, y, z, roll, pitch, yaw.
    Free,
    /// Five coordinates: s, y, z, roll, yaw; the spin about the axle (body y) is not a state.
    Wheelset,
}

impl Joint {
    /// Number of generalized coordinates.
    pub fn dofs(self) -> usize {
        match self {
            Joint::Free => 6,
            Joint::Wheelset => 5,
        }
    }
}

/// Mass properties of a body: mass (kg) and principal moments of inertia about its centre of
/// mass along its body axes (kg m^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// kg.
    pub mass: f64,
    /// (Ixx, Iyy, Izz), kg m^2.
    pub moments: Vector3<f64>,
}

/// Index of a coordinate in the full 6-slot layout `[s, y, z, roll, pitch, yaw]`.
pub mod slot {
    /// Arc length of the body frame.
    pub const S: usize = 0;
    /// Lateral offset.
    pub const Y: usize = 1;
    /// Vertical offset.
    pub const Z: usize = 2;
    /// Roll about x.
    pub const ROLL: usize = 3;
    /// Pitch about y.
    pub const PITCH: usize = 4;
    /// Yaw about z.
    pub const YAW: usize = 5;
}

/// A body's kinematics at one state, everything the force elements and the equations of motion
/// need (computed once per evaluation).
#[derive(Debug, Clone, Copy)]
pub struct BodyKinematics {
    /// The body's track frame.
    pub frame: Frame,
    /// Centre of mass in global axes, m.
    pub position: Vector3<f64>,
    /// Rotation global <- body.
    pub rotation: Matrix3<f64>,
    /// Velocity of the centre of mass, global axes, m/s.
    pub velocity: Vector3<f64>,
    /// Angular velocity of the body axes (a wheelset: of its non-spinning axle frame), global
    /// axes, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// The rate of the body's arc length, ds/dt, m/s.
    pub s_rate: f64,
    /// Velocity of the centre of mass in the body's track axes, m/s.
    velocity_track: Vector3<f64>,
    /// The same in body axes.
    omega_body: Vector3<f64>,
    /// The translational Jacobian (track axes) `A_t = [e_x + Omega x p, e_y, e_z, 0, 0, 0]`,
    /// kept as its one varying column's `Omega x p`, and the bias `b_t`.
    lever: Vector3<f64>,
    b_t: Vector3<f64>,
    /// The rotational Jacobian (body axes) `A_r = [R_b^T Omega, 0, 0, E]`, kept as its first
    /// column and the trigonometry of E (sin, cos of roll and pitch), and the bias `b_r`.
    omega_frame_body: Vector3<f64>,
    roll_sin_cos: (f64, f64),
    pitch_sin_cos: (f64, f64),
    b_r: Vector3<f64>,
}

impl BodyKinematics {
    /// Kinematics at coordinates `q` and rates `u` (6-slot layout; a wheelset's pitch slots
    /// must be zero) in the frame at `q[S]`.
    pub fn new(frame: &Frame, q: &[f64; 6], u: &[f64; 6]) -> BodyKinematics {
        let (sd, yd, zd) = (u[slot::S], u[slot::Y], u[slot::Z]);
        let (rd, pd, wd) = (u[slot::ROLL], u[slot::PITCH], u[slot::YAW]);
        let p = Vector3::new(0.0, q[slot::Y], q[slot::Z]);
        let pdot = Vector3::new(0.0, yd, zd);
        let om = frame.omega;
        let ex = Vector3::x();

        // The trigonometry of the relative rotation once, shared by R_b and E.
        let (sr, cr) = sin_cos(q[slot::ROLL]);
        let (sp, cp) = sin_cos(q[slot::PITCH]);
        let rb = rotation_from_sin_cos((sr, cr), (sp, cp), sin_cos(q[slot::YAW]));
        let rotation = frame.rotation * rb;
        let position = frame.to_global(&p);
        let lever = om.cross(&p);
        let w = ex * sd + lever * sd + pdot;
        let velocity = frame.rotation * w;

        // Columns of E (body axes): roll about body x, pitch about the once-rolled y, yaw about
        // the frame's z seen in body axes.
        let c1 = Vector3::x();
        let c2 = Vector3::new(0.0, cr, -sr);
        let c3 = Vector3::new(-sp, sr * cp, cr * cp);
        let omega_rel = c1 * rd + c2 * pd + c3 * wd;
        let om_b = rb.transpose() * om;
        let omega_body = om_b * sd + omega_rel;

        let b_t = (frame.omega_rate.cross(&p) + om.cross(&ex) + om.cross(&lever)) * sd * sd
            + om.cross(&pdot) * (2.0 * sd);

        let c2_dot = Vector3::new(0.0, -sr, -cr) * rd;
        let c3_dot =
            Vector3::new(0.0, cr * cp, -sr * cp) * rd + Vector3::new(-cp, -sr * sp, -cr * sp) * pd;
        let b_r = rb.transpose() * frame.omega_rate * (sd * sd) - omega_rel.cross(&(om_b * sd))
            + c2_dot * pd
            + c3_dot * wd;

        BodyKinematics {
            frame: *frame,
            position,
            rotation,
            velocity,
            angular_velocity: rotation * omega_body,
            s_rate: sd,
            velocity_track: w,
            omega_body,
            lever,
            b_t,
            omega_frame_body: om_b,
            roll_sin_cos: (sr, cr),
            pitch_sin_cos: (sp, cp),
            b_r,
        }
    }

    /// The Jacobians `(A_t, A_r)` of the absolute acceleration (track axes) and angular
    /// acceleration (body axes) in the coordinates' second derivatives (6-slot layout).
    pub fn jacobians(&self) -> (SMatrix<f64, 3, 6>, SMatrix<f64, 3, 6>) {
        let (sr, cr) = self.roll_sin_cos;
        let (sp, cp) = self.pitch_sin_cos;
        let mut a_t = SMatrix::<f64, 3, 6>::zeros();
        a_t.set_column(slot::S, &(Vector3::x() + self.lever));
        a_t[(1, slot::Y)] = 1.0;
        a_t[(2, slot::Z)] = 1.0;
        let mut a_r = SMatrix::<f64, 3, 6>::zeros();
        a_r.set_column(slot::S, &self.omega_frame_body);
        a_r.set_column(slot::ROLL, &Vector3::x());
        a_r.set_column(slot::PITCH, &Vector3::new(0.0, cr, -sr));
        a_r.set_column(slot::YAW, &Vector3::new(-sp, sr * cp, cr * cp));
        (a_t, a_r)
    }

    /// The biases `(b_t, b_r)`: `a = A_t q'' + b_t`, `omega_b' = A_r q'' + b_r`.
    pub fn biases(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.b_t, self.b_r)
    }

    /// Global position of a body-fixed point `r` (body axes, from the centre of mass), m.
    #[inline]
    pub fn point(&self, r: &Vector3<f64>) -> Vector3<f64> {
        self.position + self.rotation * r
    }

    /// Global velocity of a body-fixed point `r` (body axes), m/s.
    #[inline]
    pub fn point_velocity(&self, r: &Vector3<f64>) -> Vector3<f64> {
        self.velocity + self.angular_velocity.cross(&(self.rotation * r))
    }

    /// Absolute velocity of the centre of mass in the body's track axes, m/s.
    #[inline]
    pub fn track_velocity(&self) -> Vector3<f64> {
        self.velocity_track
    }

    /// Absolute angular velocity in the body's track axes, rad/s.
    #[inline]
    pub fn track_angular_velocity(&self) -> Vector3<f64> {
        self.frame.rotation.transpose() * self.angular_velocity
    }

    /// Second derivatives of the coordinates (6-slot layout) under the resultant force `force`
    /// (global axes, N, at the centre of mass) and moment `moment` (global axes, N m, about the
    /// centre of mass). `spin` is a wheelset's spin speed about its axle (rad/s, 0 for other
    /// bodies), which enters the gyroscopic moment. A wheelset's pitch slot returns 0; its
    /// rotational equation about the axle is not projected (the spin balance satisfies it).
    pub fn accelerations(
        &self,
        joint: Joint,
        inertia: &Inertia,
        force: &Vector3<f64>,
        moment: &Vector3<f64>,
        spin: f64,
    ) -> [f64; 6] {
        let m = inertia.mass;
        let i = inertia.moments;
        let f_t = self.frame.rotation.transpose() * force;
        let m_b = self.rotation.transpose() * moment;
        let mut omega_abs = self.omega_body;
        omega_abs.y += spin;
        let h = i.component_mul(&omega_abs);
        let res_r = m_b - i.component_mul(&self.b_r) - self.omega_body.cross(&h);
        // Kane's equations A^T (W A q'' - r) = 0 with A = [A_t; A_r] (a wheelset: without the
        // axle row and the pitch column) square and invertible: they are A q'' = W^-1 r, the
        // Newton-Euler equations of the body, and A is triangular up to E (3 x 3, closed-form
        // inverse), so no mass matrix is formed or factorised.
        // Translation: (1 + lever_x) s'' = a_x, y'' + lever_y s'' = a_y, z'' + lever_z s'' = a_z.
        let acc = f_t / m - self.b_t;
        let sdd = acc.x / (1.0 + self.lever.x);
        let ydd = acc.y - self.lever.y * sdd;
        let zdd = acc.z - self.lever.z * sdd;
        // Rotation: E [roll'', pitch'', yaw''] = I^-1 res_r - (R_b^T Omega) s'' = d, with E's
        // columns (1, 0, 0), (0, cr, -sr), (-sp, sr cp, cr cp).
        let d = res_r.component_div(&i) - self.omega_frame_body * sdd;
        let (sr, cr) = self.roll_sin_cos;
        let (sp, cp) = self.pitch_sin_cos;
        let (roll, pitch, yaw) = match joint {
            Joint::Free => {
                let yaw = (sr * d.y + cr * d.z) / cp;
                (d.x + sp * yaw, cr * d.y - sr * d.z, yaw)
            }
            Joint::Wheelset => {
                // The axle row is the spin equation, satisfied by the spin balance; pitch is
                // not a coordinate (sp = 0, cp = 1).
                let yaw = d.z / (cr * cp);
                (d.x + sp * yaw, 0.0, yaw)
            }
        };
        [sdd, ydd, zdd, roll, pitch, yaw]
    }
}

/// `Rz(yaw) Ry(pitch) Rx(roll)`: body -> track.
pub fn relative_rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    rotation_from_sin_cos(roll.sin_cos(), pitch.sin_cos(), yaw.sin_cos())
}

/// [`relative_rotation`] from the (sin, cos) of roll, pitch and yaw.
#[inline]
fn rotation_from_sin_cos(
    (sr, cr): (f64, f64),
    (sp, cp): (f64, f64),
    (sy, cy): (f64, f64),
) -> Matrix3<f64> {
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, Vector6};

    fn inertia() -> Inertia {
        Inertia {
            mass: 1000.0,
            moments: Vector3::new(300.0, 200.0, 400.0),
        }
    }

    #[test]
    fn relative_rotation_matches_axis_angle_product() {
        let (r, p, y) = (0.1, -0.2, 0.3);
        let expect = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), y)
            * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), p)
            * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), r);
        assert!((relative_rotation(r, p, y) - expect.into_inner()).norm() < 1e-15);
    }

    /// The kinematics' velocities are the time derivatives of its positions and rotations
    /// (central differences along a trajectory in a canted circle), and the accelerations
    /// implied by A q'' + b are the derivatives of the velocities.
    #[test]
    fn kinematics_are_consistent_with_finite_differences() {
        let kappa = 1.0 / 200.0;
        let cant = 0.107;
        let traj = |t: f64| -> ([f64; 6], [f64; 6], [f64; 6]) {
            let q = [
                10.0 + 18.0 * t + 0.3 * t * t,
                0.004 * (3.0 * t).sin(),
                -0.002 * (2.0 * t).cos(),
                0.01 * (5.0 * t).sin(),
                0.02 * (4.0 * t).cos(),
                0.015 * (3.5 * t).sin(),
            ];
            let u = [
                18.0 + 0.6 * t,
                0.012 * (3.0 * t).cos(),
                0.004 * (2.0 * t).sin(),
                0.05 * (5.0 * t).cos(),
                -0.08 * (4.0 * t).sin(),
                0.0525 * (3.5 * t).cos(),
            ];
            let a = [
                0.6,
                -0.036 * (3.0 * t).sin(),
                0.008 * (2.0 * t).cos(),
                -0.25 * (5.0 * t).sin(),
                -0.32 * (4.0 * t).cos(),
                -0.18375 * (3.5 * t).sin(),
            ];
            (q, u, a)
        };
        let kin = |t: f64| {
            let (q, u, _) = traj(t);
            BodyKinematics::new(&Frame::circle(q[0], kappa, cant), &q, &u)
        };
        let t = 0.37;
        let dt = 1e-5;
        let (k0, kp, km) = (kin(t), kin(t + dt), kin(t - dt));
        // Velocity: truncation ~ dt^2 * 3rd derivative ~ 1e-10 * 20: 1e-8 m/s is ample.
        let v_fd = (kp.position - km.position) / (2.0 * dt);
        assert!(
            (v_fd - k0.velocity).norm() < 1e-6,
            "{v_fd} vs {}",
            k0.velocity
        );
        // Angular velocity from dR/dt R^T.
        let rdot = (kp.rotation - km.rotation) / (2.0 * dt);
        let w = rdot * k0.rotation.transpose();
        let w_fd = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        assert!((w_fd - k0.angular_velocity).norm() < 1e-7);
        // Acceleration in track axes: R_f^T d(velocity)/dt.
        let (_, _, a) = traj(t);
        let a_model = k0.jacobians().0 * Vector6::from_column_slice(&a) + k0.b_t;
        let acc_fd = k0.frame.rotation.transpose() * (kp.velocity - km.velocity) / (2.0 * dt);
        assert!((a_model - acc_fd).norm() < 1e-5, "{a_model} vs {acc_fd}");
        // Angular acceleration in body axes: R^T d(omega_global)/dt (the same as the body-axes
        // derivative of omega_body, since omega x omega = 0).
        let alpha_model = k0.jacobians().1 * Vector6::from_column_slice(&a) + k0.b_r;
        let alpha_fd =
            k0.rotation.transpose() * (kp.angular_velocity - km.angular_velocity) / (2.0 * dt);
        assert!(
            (alpha_model - alpha_fd).norm() < 1e-5,
            "{alpha_model} vs {alpha_fd}"
        );
    }

    /// A point mass at constant speed on the centreline of a circle of radius R needs exactly
    /// m v^2 / R toward the centre (and nothing else) to keep its track coordinates constant.
    #[test]
    fn circle_needs_the_centripetal_force_exactly() {
        let (r, v) = (200.0, 18.5);
        let f = Frame::circle(50.0, 1.0 / r, 0.0);
        let q = [50.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let u = [v, 0.0, 0.0, 0.0, 0.0, 0.0];
        let kin = BodyKinematics::new(&f, &q, &u);
        let need = inertia().mass * v * v / r;
        let force = f.rotation * Vector3::new(0.0, need, 0.0);
        // The frame turns at v / R: the rotor's gyroscopic moment Iz-Ix.. is zero about the
        // principal axis of rotation (z), so no moment is needed.
        let acc = kin.accelerations(Joint::Free, &inertia(), &force, &Vector3::zeros(), 0.0);
        for a in acc {
            assert!(a.abs() < 1e-12, "{acc:?}");
        }
        // 1 % less force: the body drifts outward (y'' < 0) by exactly that share.
        let acc = kin.accelerations(
            Joint::Free,
            &inertia(),
            &(force * 0.99),
            &Vector3::zeros(),
            0.0,
        );
        assert!((acc[slot::Y] + 0.01 * v * v / r).abs() < 1e-12);
    }

    /// Cant alone: at rest in a canted frame, gravity's component m g sin(phi) down the slope
    /// (toward the low rail) is what a lateral support must hold.
    #[test]
    fn cant_alone_needs_m_g_sin_phi() {
        let g = 9.81;
        let phi = (0.16_f64 / 1.5).asin();
        let f = Frame::circle(0.0, 0.0, phi);
        let q = [0.0; 6];
        let kin = BodyKinematics::new(&f, &q, &[0.0; 6]);
        let m = inertia().mass;
        let grav = Vector3::new(0.0, 0.0, -m * g);
        let acc = kin.accelerations(Joint::Free, &inertia(), &grav, &Vector3::zeros(), 0.0);
        // Right rail raised (cant > 0): the track plane tilts down to the left, so gravity
        // pulls toward +y (left) with g sin(phi), and presses with g cos(phi).
        assert!((acc[slot::Y] - g * phi.sin()).abs() < 1e-12, "{acc:?}");
        assert!((acc[slot::Z] + g * phi.cos()).abs() < 1e-12);
    }

    /// The wheelset's gyroscopic moment: a wheelset spinning at Omega about its axle while its
    /// yaw rate is psi' needs a roll moment I_y Omega psi' (the sign of H x omega).
    #[test]
    fn wheelset_gyroscopic_roll_moment() {
        let iw = Inertia {
            mass: 1777.55,
            moments: Vector3::new(1179.6, 138.0, 1179.6),
        };
        let f = Frame::tangent(0.0);
        let (spin, yaw_rate) = (38.3, 0.2);
        let q = [0.0; 6];
        let u = [0.0, 0.0, 0.0, 0.0, 0.0, yaw_rate];
        let kin = BodyKinematics::new(&f, &q, &u);
        // d(H)/dt = omega x H with H = I_y Omega e_y: omega = psi' e_z gives -psi' I_y Omega e_x.
        let gyro = Vector3::new(-yaw_rate * iw.moments.y * spin, 0.0, 0.0);
        let acc = kin.accelerations(Joint::Wheelset, &iw, &Vector3::zeros(), &gyro, spin);
        for a in acc {
            assert!(a.abs() < 1e-12, "{acc:?}");
        }
        let acc = kin.accelerations(
            Joint::Wheelset,
            &iw,
            &Vector3::zeros(),
            &Vector3::zeros(),
            spin,
        );
        assert!((acc[slot::ROLL] - yaw_rate * iw.moments.y * spin / iw.moments.x).abs() < 1e-12);
    }

    /// The direct solve A q'' = W^-1 r is Kane's system M q'' = A^T r with M = A^T W A formed
    /// and factorised (as the model did before), at a general state of a free body and of a
    /// wheelset in a canted transition: equal to round-off (1e-9 relative: the mass matrix
    /// squares A's condition, about 1e2 here).
    #[test]
    fn direct_solve_equals_kanes_mass_matrix_solve() {
        let mut f = Frame::circle(30.0, 1.0 / 250.0, 0.09);
        f.omega_rate = Vector3::new(2e-5, -1e-6, 3e-5);
        let q = [30.0, 0.012, -0.004, 0.03, -0.02, 0.015];
        let u = [17.0, 0.05, -0.02, 0.1, 0.07, -0.04];
        let force = Vector3::new(1.2e4, -3.4e4, 2.1e4);
        let moment = Vector3::new(-5.0e3, 2.2e3, 7.1e3);
        for joint in [Joint::Free, Joint::Wheelset] {
            let (mut q, mut u) = (q, u);
            let spin = if joint == Joint::Wheelset {
                q[slot::PITCH] = 0.0;
                u[slot::PITCH] = 0.0;
                35.0
            } else {
                0.0
            };
            let kin = BodyKinematics::new(&f, &q, &u);
            let i = inertia();
            let direct = kin.accelerations(joint, &i, &force, &moment, spin);
            // Kane's system, formed
            let (a_t, mut a_r) = kin.jacobians();
            let (b_t, b_r) = kin.biases();
            let f_t = f.rotation.transpose() * force;
            let m_b = kin.rotation.transpose() * moment;
            let mut omega_abs = kin.omega_body;
            omega_abs.y += spin;
            let mut res_r = m_b
                - i.moments.component_mul(&b_r)
                - kin.omega_body.cross(&i.moments.component_mul(&omega_abs));
            if joint == Joint::Wheelset {
                res_r.y = 0.0;
                a_r.row_mut(1).fill(0.0);
            }
            let mut mass: Matrix6<f64> = a_t.transpose() * a_t * i.mass
                + a_r.transpose()
                    * SMatrix::<f64, 3, 6>::from_fn(|r, c| i.moments[r] * a_r[(r, c)]);
            let mut rhs: Vector6<f64> =
                a_t.transpose() * (f_t - b_t * i.mass) + a_r.transpose() * res_r;
            if joint == Joint::Wheelset {
                mass.row_mut(slot::PITCH).fill(0.0);
                mass.column_mut(slot::PITCH).fill(0.0);
                mass[(slot::PITCH, slot::PITCH)] = 1.0;
                rhs[slot::PITCH] = 0.0;
            }
            let kane = mass.cholesky().expect("positive definite").solve(&rhs);
            let scale = kane.amax();
            assert!(scale > 1.0, "a meaningful case: {kane}");
            for k in 0..6 {
                assert!(
                    (direct[k] - kane[k]).abs() <= 1e-9 * scale,
                    "{joint:?} slot {k}: {} vs {}",
                    direct[k],
                    kane[k]
                );
            }
        }
    }
}
