//! State and edge validity for the planners, kept apart from them as OMPL keeps its
//! state validity checker and motion validator apart from its planners: a planner only
//! asks "is this configuration free" and "is this straight edge free", so any checker
//! can stand behind it. [`PaddedValidity`] combines an inflated robot (cheap,
//! conservative) with the nominal robot (exact) so that paths stay valid when
//! re-checked at a much finer resolution, while still allowing close approaches such
//! as grasps near a table.

use crate::collision::CollisionQuery;
use crate::robot::JointVector;
use crate::state_space::{coarse_to_fine, lerp, segments};

/// State validity (OMPL's `StateValidityChecker`).
pub trait StateValidity: Sync {
    /// True when `q` is collision-free.
    fn config_free(&self, q: &JointVector) -> bool;
    /// Configuration checks performed so far.
    fn checks(&self) -> u64;
}

/// Edge validity (OMPL's `MotionValidator`).
pub trait MotionValidity: StateValidity {
    /// True when the straight joint-space segment is collision-free (endpoint `a` is
    /// assumed free).
    fn edge_free(&self, a: &JointVector, b: &JointVector, resolution: f64) -> bool;
}

/// Everything the planners and the smoother need from a collision checker: state and
/// edge validity together. Implemented for every type that has both.
pub trait Validity: StateValidity + MotionValidity {}

impl<T: StateValidity + MotionValidity + ?Sized> Validity for T {}

/// Discrete edge validation: `b`, then the interior samples coarse to fine so that no
/// joint moves more than `resolution` between samples (OMPL's `DiscreteMotionValidator`).
pub fn discrete_edge_free<S: StateValidity + ?Sized>(
    states: &S,
    a: &JointVector,
    b: &JointVector,
    resolution: f64,
) -> bool {
    let n = segments(a, b, resolution);
    if !states.config_free(b) {
        return false;
    }
    coarse_to_fine(n).all(|i| states.config_free(&lerp(a, b, i as f64 / n as f64)))
}

impl StateValidity for CollisionQuery<'_> {
    fn config_free(&self, q: &JointVector) -> bool {
        !self.in_collision(q)
    }

    fn checks(&self) -> u64 {
        CollisionQuery::checks(self)
    }
}

impl MotionValidity for CollisionQuery<'_> {
    fn edge_free(&self, a: &JointVector, b: &JointVector, resolution: f64) -> bool {
        discrete_edge_free(self, a, b, resolution)
    }
}

/// Samples farther than the padding from everything are trusted at the coarse
/// resolution; samples inside the padding but nominally free trigger a local re-check
/// at `resolution / REFINE` with the nominal robot.
pub const REFINE: f64 = 20.0;

/// Padded + nominal validity (see the module docs).
pub struct PaddedValidity<'a> {
    /// Query with the inflated robot.
    pub padded: CollisionQuery<'a>,
    /// Query with the nominal robot, same world and allowed contacts.
    pub nominal: CollisionQuery<'a>,
}

#[derive(PartialEq, Eq, Clone, Copy)]
enum State {
    Free,
    Near,
    Hit,
}

impl PaddedValidity<'_> {
    fn state(&self, q: &JointVector) -> State {
        if !self.padded.in_collision(q) {
            State::Free
        } else if self.nominal.in_collision(q) {
            State::Hit
        } else {
            State::Near
        }
    }

    fn fine_free(
        &self,
        a: &JointVector,
        b: &JointVector,
        t0: f64,
        t1: f64,
        resolution: f64,
    ) -> bool {
        let qa = lerp(a, b, t0);
        let qb = lerp(a, b, t1);
        let m = segments(&qa, &qb, resolution / REFINE);
        (0..=m).all(|k| {
            !self
                .nominal
                .in_collision(&lerp(&qa, &qb, k as f64 / m as f64))
        })
    }
}

impl StateValidity for PaddedValidity<'_> {
    fn config_free(&self, q: &JointVector) -> bool {
        self.state(q) != State::Hit
    }

    fn checks(&self) -> u64 {
        self.padded.checks() + self.nominal.checks()
    }
}

impl MotionValidity for PaddedValidity<'_> {
    fn edge_free(&self, a: &JointVector, b: &JointVector, resolution: f64) -> bool {
        let n = segments(a, b, resolution);
        let mut near: Vec<usize> = Vec::new();
        match self.state(b) {
            State::Hit => return false,
            State::Near => near.push(n),
            State::Free => {}
        }
        for i in coarse_to_fine(n) {
            match self.state(&lerp(a, b, i as f64 / n as f64)) {
                State::Hit => return false,
                State::Near => near.push(i),
                State::Free => {}
            }
        }
        if self.padded.in_collision(a) {
            near.push(0);
        }
        let nf = n as f64;
        near.into_iter().all(|i| {
            let t0 = (i.saturating_sub(1)) as f64 / nf;
            let t1 = ((i + 1).min(n)) as f64 / nf;
            self.fine_free(a, b, t0, t1, resolution)
        })
    }
}
