//! Path post-processing: seeded shortcutting and time parameterization under per-joint
//! velocity and acceleration limits.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::PlannerError;
use crate::robot::{JointVector, DOF};
use crate::state_space::{dist2, lerp};
use crate::validity::MotionValidity;

/// Shortcuts a collision-free path: removal of waypoints whose neighbours see each
/// other, then random partial shortcuts between points on two segments. Seeded and
/// deterministic; every new edge is checked at `resolution`.
pub fn shortcut<V: MotionValidity + ?Sized>(
    cq: &V,
    path: &[JointVector],
    resolution: f64,
    iterations: usize,
    seed: u64,
) -> Vec<JointVector> {
    let mut p = path.to_vec();
    if p.len() < 3 {
        return p;
    }
    // Greedy string pulling first: it validates each final edge once, while failed
    // attempts usually stop at the first coarse sample thanks to coarse-to-fine edge
    // checks. Removing one waypoint at a time instead re-validates ever longer edges.
    p = pull_string(cq, &p, resolution);
    let mut changed = false;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..iterations {
        let n = p.len();
        if n < 3 {
            break;
        }
        let i = rng.random_range(0..n - 1);
        let j = rng.random_range(0..n - 1);
        let (i, j) = (i.min(j), i.max(j));
        if j <= i {
            continue;
        }
        let (s, t) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
        let a = lerp(&p[i], &p[i + 1], s);
        let b = lerp(&p[j], &p[j + 1], t);
        let old: f64 = dist2(&a, &p[i + 1]).sqrt()
            + p[i + 1..=j]
                .windows(2)
                .map(|w| dist2(&w[0], &w[1]).sqrt())
                .sum::<f64>()
            + dist2(&p[j], &b).sqrt();
        if dist2(&a, &b).sqrt() >= old - 1e-9 || !cq.edge_free(&a, &b, resolution) {
            continue;
        }
        let mut np = Vec::with_capacity(n);
        np.extend_from_slice(&p[..=i]);
        np.push(a);
        np.push(b);
        np.extend_from_slice(&p[j + 1..]);
        p = np;
        changed = true;
    }
    if changed {
        remove_redundant(cq, &mut p, resolution);
    }
    p
}

fn pull_string<V: MotionValidity + ?Sized>(
    cq: &V,
    p: &[JointVector],
    resolution: f64,
) -> Vec<JointVector> {
    let n = p.len();
    let mut out = vec![p[0]];
    let mut i = 0;
    while i + 1 < n {
        let mut j = n - 1;
        while j > i + 1 && !cq.edge_free(&p[i], &p[j], resolution) {
            j -= 1;
        }
        out.push(p[j]);
        i = j;
    }
    out
}

fn remove_redundant<V: MotionValidity + ?Sized>(cq: &V, p: &mut Vec<JointVector>, resolution: f64) {
    let mut k = 1;
    while k + 1 < p.len() {
        if dist2(&p[k - 1], &p[k]) < 1e-12 || cq.edge_free(&p[k - 1], &p[k + 1], resolution) {
            p.remove(k);
        } else {
            k += 1;
        }
    }
}

/// A trajectory sampled at a fixed control period.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// Sample times (s), `k * period`.
    pub times: Vec<f64>,
    /// Joint positions per sample.
    pub positions: Vec<JointVector>,
    /// Joint velocities per sample.
    pub velocities: Vec<JointVector>,
}

impl Trajectory {
    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
}

/// Direction changes above this angle (rad) make the robot stop at the waypoint; below
/// it (dense Cartesian lines) the waypoint is passed at speed.
pub const CORNER_ANGLE: f64 = 0.15;

struct Run {
    start: usize,
    end: usize,
    cum: Vec<f64>,
    vcap: f64,
    acap: f64,
    t_start: f64,
    duration: f64,
}

fn trapezoid(length: f64, v: f64, a: f64) -> f64 {
    if v * v / a >= length {
        2.0 * (length / a).sqrt()
    } else {
        length / v + v / a
    }
}

fn profile(t: f64, length: f64, v: f64, a: f64, duration: f64) -> (f64, f64) {
    let t = t.clamp(0.0, duration);
    let vp = if v * v / a >= length {
        (length * a).sqrt()
    } else {
        v
    };
    let ta = vp / a;
    if t < ta {
        (0.5 * a * t * t, a * t)
    } else if t > duration - ta {
        let r = duration - t;
        (length - 0.5 * a * r * r, a * r)
    } else {
        (0.5 * a * ta * ta + vp * (t - ta), vp)
    }
}

/// Time-parameterizes a piecewise-linear path. The path is split at sharp corners; each
/// run gets a trapezoidal speed profile along its arc length, capped so that no joint
/// exceeds `vmax`/`amax` on any of its segments. Starts and ends at rest; sampled at
/// `period`, the last sample being the final configuration.
pub fn time_parameterize(
    path: &[JointVector],
    vmax: &JointVector,
    amax: &JointVector,
    period: f64,
) -> Result<Trajectory, PlannerError> {
    time_parameterize_with_corners(path, vmax, amax, period, CORNER_ANGLE)
}

/// [`time_parameterize`] with the corner angle (rad between consecutive segment directions)
/// above which the robot comes to rest. `PI` or more gives one profile over the whole path, as
/// RLBench's path execution does: no stops, but the direction changes at speed at corners.
pub fn time_parameterize_with_corners(
    path: &[JointVector],
    vmax: &JointVector,
    amax: &JointVector,
    period: f64,
    corner_angle: f64,
) -> Result<Trajectory, PlannerError> {
    if !(period.is_finite() && period > 0.0) {
        return Err(PlannerError::InvalidInput(
            "control period must be > 0".into(),
        ));
    }
    if vmax
        .iter()
        .chain(amax.iter())
        .any(|x| !(x.is_finite() && *x > 0.0))
    {
        return Err(PlannerError::InvalidInput(
            "velocity/acceleration limits must be > 0".into(),
        ));
    }
    let Some(first) = path.first() else {
        return Err(PlannerError::InvalidInput("empty path".into()));
    };
    // Drop repeated points: zero-length segments have no direction.
    let mut pts: Vec<JointVector> = vec![*first];
    for q in &path[1..] {
        if dist2(q, pts.last().unwrap_or(first)) > 1e-18 {
            pts.push(*q);
        }
    }
    if pts.len() == 1 {
        return Ok(Trajectory {
            times: vec![0.0],
            positions: vec![pts[0]],
            velocities: vec![[0.0; DOF]],
        });
    }
    let dir = |k: usize| -> (JointVector, f64) {
        let l = dist2(&pts[k], &pts[k + 1]).sqrt();
        (std::array::from_fn(|i| (pts[k + 1][i] - pts[k][i]) / l), l)
    };
    let mut runs: Vec<Run> = Vec::new();
    let mut t_acc = 0.0;
    let mut k0 = 0;
    let nseg = pts.len() - 1;
    for k in 0..nseg {
        let last = k + 1 == nseg;
        let corner = !last && {
            let (u, _) = dir(k);
            let (w, _) = dir(k + 1);
            let c: f64 = (0..DOF).map(|i| u[i] * w[i]).sum();
            c.clamp(-1.0, 1.0).acos() > corner_angle
        };
        if last || corner {
            let mut cum = vec![0.0];
            let (mut vcap, mut acap) = (f64::INFINITY, f64::INFINITY);
            for s in k0..=k {
                let (u, l) = dir(s);
                cum.push(cum.last().copied().unwrap_or(0.0) + l);
                for i in 0..DOF {
                    if u[i].abs() > 1e-12 {
                        vcap = vcap.min(vmax[i] / u[i].abs());
                        acap = acap.min(amax[i] / u[i].abs());
                    }
                }
            }
            let length = cum.last().copied().unwrap_or(0.0);
            let duration = trapezoid(length, vcap, acap);
            runs.push(Run {
                start: k0,
                end: k + 1,
                cum,
                vcap,
                acap,
                t_start: t_acc,
                duration,
            });
            t_acc += duration;
            k0 = k + 1;
        }
    }
    let total = t_acc;
    let n = (total / period - 1e-9).ceil().max(0.0) as usize;
    let mut traj = Trajectory::default();
    let mut r = 0;
    for s in 0..=n {
        let t = s as f64 * period;
        while r + 1 < runs.len() && t > runs[r].t_start + runs[r].duration {
            r += 1;
        }
        let run = &runs[r];
        let length = run.cum.last().copied().unwrap_or(0.0);
        let (sp, sv) = profile(t - run.t_start, length, run.vcap, run.acap, run.duration);
        let (q, v) = if s == n {
            (pts[pts.len() - 1], [0.0; DOF])
        } else {
            let seg = run
                .cum
                .partition_point(|&c| c <= sp)
                .clamp(1, run.end - run.start)
                - 1;
            let k = run.start + seg;
            let (u, l) = dir(k);
            let f = ((sp - run.cum[seg]) / l).clamp(0.0, 1.0);
            (
                lerp(&pts[k], &pts[k + 1], f),
                std::array::from_fn(|i| u[i] * sv),
            )
        };
        traj.times.push(t);
        traj.positions.push(q);
        traj.velocities.push(v);
    }
    Ok(traj)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::{AllowedContacts, CollisionWorld, RobotCollider};
    use crate::robot::Panda;

    #[test]
    fn shortcut_straightens_a_zigzag_in_free_space_deterministically() {
        let panda = Panda::new();
        let rc = RobotCollider::new(&panda, 0.0).expect("rc");
        let w = CollisionWorld::new();
        let cq = rc.query(&w, &AllowedContacts::none(), 0.04).expect("q");
        let mut path = vec![panda.home()];
        for k in 1..6 {
            let mut q = panda.home();
            q[0] = 0.1 * k as f64;
            q[2] = if k % 2 == 0 { 0.3 } else { -0.3 };
            path.push(q);
        }
        let a = shortcut(&cq, &path, 0.02, 10, 1);
        assert_eq!(a, shortcut(&cq, &path, 0.02, 10, 1));
        assert_eq!(a.len(), 2);
        assert_eq!(a[0], path[0]);
        assert_eq!(a[1], path[5]);
    }

    #[test]
    fn trajectory_respects_limits_and_rests_at_ends() {
        let path = vec![
            [0.0; DOF],
            [1.0, 0.5, 0.0, -0.3, 0.0, 0.2, 0.0],
            [1.2, -0.5, 0.3, 0.0, 0.1, 0.0, 0.0],
        ];
        let v = [1.0; DOF];
        let a = [2.0; DOF];
        let tr = time_parameterize(&path, &v, &a, 0.01).expect("traj");
        assert_eq!(tr.positions[0], path[0]);
        assert_eq!(*tr.positions.last().expect("last"), path[2]);
        assert_eq!(*tr.velocities.last().expect("last"), [0.0; DOF]);
        assert!(tr.velocities[0].iter().all(|x| x.abs() < 1e-12));
        for w in tr.velocities.windows(2) {
            for i in 0..DOF {
                assert!(w[0][i].abs() <= v[i] + 1e-9);
                assert!((w[1][i] - w[0][i]).abs() / 0.01 <= a[i] * 1.0001 + 1e-6);
            }
        }
        for w in tr.positions.windows(2) {
            for i in 0..DOF {
                assert!((w[1][i] - w[0][i]).abs() <= v[i] * 0.01 + 1e-9);
            }
        }
    }
}
