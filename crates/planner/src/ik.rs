//! Inverse kinematics to the TCP: Levenberg–Marquardt style damped least squares on
//! the 6×7 geometric Jacobian, joint limits by clamping, seeded random restarts.

use nalgebra::{Isometry3, Matrix6, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::{PlanFailure, PlannerError};
use crate::robot::{JointVector, Panda, DOF};
use crate::state_space::{dist2, JointSpace};

/// IK settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Position tolerance (m).
    pub position_tolerance: f64,
    /// Orientation tolerance (rad, rotation angle of the residual).
    pub orientation_tolerance: f64,
    /// Iterations per attempt.
    pub max_iterations: usize,
    /// Random restarts after the seeded attempt.
    pub max_restarts: usize,
    /// Initial damping λ; adapted per iteration.
    pub damping: f64,
    /// Largest joint change per iteration (rad); keeps steps inside the linear regime.
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            position_tolerance: 1e-4,
            orientation_tolerance: 1e-3,
            max_iterations: 60,
            max_restarts: 60,
            damping: 1e-2,
            max_step: 0.4,
        }
    }
}

/// Residual `[dp; dθ]` in the world frame.
#[inline]
fn residual(current: &Isometry3<f64>, target: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

#[inline]
fn converged(e: &Vector6<f64>, o: &IkOptions) -> bool {
    e.fixed_rows::<3>(0).norm() < o.position_tolerance
        && e.fixed_rows::<3>(3).norm() < o.orientation_tolerance
}

pub(crate) fn validate_pose(p: &Isometry3<f64>) -> Result<(), PlannerError> {
    let q = p.rotation.quaternion();
    let finite = p.translation.vector.iter().all(|x| x.is_finite())
        && q.coords.iter().all(|x| x.is_finite());
    if !finite {
        return Err(PlannerError::InvalidInput(
            "pose contains NaN or infinity".into(),
        ));
    }
    if (q.norm() - 1.0).abs() > 1e-6 {
        return Err(PlannerError::InvalidInput(
            "pose rotation is not a unit quaternion".into(),
        ));
    }
    Ok(())
}

pub(crate) fn validate_q(q: &JointVector) -> Result<(), PlannerError> {
    if q.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PlannerError::InvalidInput(
            "joint vector contains NaN or infinity".into(),
        ))
    }
}

impl Panda {
    /// Upper bound on the distance from the shoulder (joint 2) to the TCP; poses beyond
    /// it are rejected without iterating.
    pub fn reach_bound(&self) -> f64 {
        let m = self.model();
        let mut sum = 0.0;
        for name in [
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7",
        ] {
            if let Some(j) = m.joint(name) {
                sum += j.origin.translation.vector.norm();
            }
        }
        for name in ["panda_joint8", "panda_hand_joint", "panda_hand_tcp_joint"] {
            if let Some(j) = m.joint(name) {
                sum += j.origin.translation.vector.norm();
            }
        }
        sum
    }

    fn shoulder(&self) -> nalgebra::Vector3<f64> {
        let f = self.fk_all(&[0.0; DOF], 0.0);
        f[2].translation.vector
    }

    /// One damped-least-squares descent from `q0`; `None` if it stalls.
    pub fn ik_from(
        &self,
        target: &Isometry3<f64>,
        q0: &JointVector,
        opts: &IkOptions,
    ) -> Option<JointVector> {
        let mut q = *q0;
        self.clamp(&mut q);
        let (t, mut jac) = self.tcp_and_jacobian(&q);
        let mut e = residual(&t, target);
        let mut cost = e.norm_squared();
        let mut lambda = opts.damping;
        for _ in 0..opts.max_iterations {
            if converged(&e, opts) {
                return Some(q);
            }
            let a = jac * jac.transpose() + Matrix6::identity() * (lambda * lambda);
            let y = a.cholesky()?.solve(&e);
            let mut dq = jac.transpose() * y;
            // Joints resting on a limit and pushed further would be clamped back, and
            // the step would be wasted on them: solve again without those columns.
            let (lo, hi) = (self.lower_limits(), self.upper_limits());
            let blocked: [bool; DOF] = std::array::from_fn(|i| {
                (q[i] <= lo[i] && dq[i] < 0.0) || (q[i] >= hi[i] && dq[i] > 0.0)
            });
            if blocked.iter().any(|&b| b) {
                let mut jr = jac;
                for i in (0..DOF).filter(|&i| blocked[i]) {
                    jr.column_mut(i).fill(0.0);
                }
                let a = jr * jr.transpose() + Matrix6::identity() * (lambda * lambda);
                dq = jr.transpose() * a.cholesky()?.solve(&e);
            }
            let m = dq.amax();
            if m > opts.max_step {
                dq *= opts.max_step / m;
            }
            let mut qn = q;
            for i in 0..DOF {
                qn[i] += dq[i];
            }
            self.clamp(&mut qn);
            let (tn, jn) = self.tcp_and_jacobian(&qn);
            let en = residual(&tn, target);
            let cn = en.norm_squared();
            if cn < cost {
                q = qn;
                e = en;
                jac = jn;
                cost = cn;
                lambda = (lambda * 0.5).max(1e-6);
            } else {
                lambda *= 4.0;
                if lambda > 1e2 {
                    break;
                }
            }
        }
        converged(&e, opts).then_some(q)
    }

    fn random_q(&self, rng: &mut ChaCha8Rng) -> JointVector {
        JointSpace::of(self).sample_uniform(rng)
    }

    fn check_ik_input(
        &self,
        target: &Isometry3<f64>,
        seed_q: Option<&JointVector>,
    ) -> Result<(), PlannerError> {
        validate_pose(target)?;
        if let Some(s) = seed_q {
            validate_q(s)?;
        }
        if (target.translation.vector - self.shoulder()).norm() > self.reach_bound() {
            return Err(PlannerError::IkFailed(PlanFailure::Unreachable));
        }
        Ok(())
    }

    /// Solves IK for the TCP pose `target`. The first attempt starts at `seed_q` (or the
    /// home configuration); later attempts start at configurations drawn from a
    /// `ChaCha8Rng` seeded with `seed`, so results are reproducible.
    pub fn ik(
        &self,
        target: &Isometry3<f64>,
        seed_q: Option<&JointVector>,
        seed: u64,
        opts: &IkOptions,
    ) -> Result<JointVector, PlannerError> {
        self.check_ik_input(target, seed_q)?;
        let start = seed_q.copied().unwrap_or_else(|| self.home());
        if let Some(q) = self.ik_from(target, &start, opts) {
            return Ok(q);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..opts.max_restarts {
            let q0 = self.random_q(&mut rng);
            if let Some(q) = self.ik_from(target, &q0, opts) {
                return Ok(q);
            }
        }
        Err(PlannerError::IkFailed(PlanFailure::Unreachable))
    }

    /// Up to `count` distinct IK solutions (at least 0.1 rad apart in some joint),
    /// sorted by distance to `seed_q`. Uses all restarts unless `count` is reached.
    /// Errors with `IkFailed(Unreachable)` only when none is found.
    pub fn ik_many(
        &self,
        target: &Isometry3<f64>,
        seed_q: Option<&JointVector>,
        seed: u64,
        count: usize,
        opts: &IkOptions,
    ) -> Result<Vec<JointVector>, PlannerError> {
        self.check_ik_input(target, seed_q)?;
        let start = seed_q.copied().unwrap_or_else(|| self.home());
        let mut sols: Vec<JointVector> = Vec::new();
        let push = |q: JointVector, sols: &mut Vec<JointVector>| {
            let distinct = sols
                .iter()
                .all(|s| (0..DOF).any(|i| (s[i] - q[i]).abs() > 0.1));
            if distinct {
                sols.push(q);
            }
        };
        if let Some(q) = self.ik_from(target, &start, opts) {
            push(q, &mut sols);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..opts.max_restarts {
            if sols.len() >= count {
                break;
            }
            let q0 = self.random_q(&mut rng);
            if let Some(q) = self.ik_from(target, &q0, opts) {
                push(q, &mut sols);
            }
        }
        if sols.is_empty() {
            return Err(PlannerError::IkFailed(PlanFailure::Unreachable));
        }
        sols.sort_by(|a, b| dist2(a, &start).total_cmp(&dist2(b, &start)));
        sols.truncate(count.max(1));
        Ok(sols)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ik_recovers_home_pose_from_nearby_seed() {
        let p = Panda::new();
        let target = p.fk_tcp(&p.home());
        let mut seed = p.home();
        seed[0] += 0.2;
        seed[3] -= 0.2;
        let q = p
            .ik(&target, Some(&seed), 1, &IkOptions::default())
            .expect("ik");
        let t = p.fk_tcp(&q);
        assert!((t.translation.vector - target.translation.vector).norm() < 1e-4);
        assert!(t.rotation.angle_to(&target.rotation) < 1e-3);
    }

    #[test]
    fn nan_and_far_targets_are_errors() {
        let p = Panda::new();
        let mut t = p.fk_tcp(&p.home());
        t.translation.vector.x = f64::NAN;
        assert!(matches!(
            p.ik(&t, None, 0, &IkOptions::default()),
            Err(PlannerError::InvalidInput(_))
        ));
        let far = Isometry3::translation(3.0, 0.0, 0.5);
        assert_eq!(
            p.ik(&far, None, 0, &IkOptions::default()),
            Err(PlannerError::IkFailed(PlanFailure::Unreachable))
        );
    }
}
