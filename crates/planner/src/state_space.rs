//! The arm's joint space: distance, interpolation, bounds and the discretization of
//! straight edges. Planners, smoothing and validity checks all share these, so that an
//! edge is walked through the same samples wherever it is checked.

use rand::Rng;

use crate::robot::{JointVector, Panda, DOF};

/// The box of joint limits that sampling planners draw from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSpace {
    /// Lower joint limits (rad).
    pub lower: JointVector,
    /// Upper joint limits (rad).
    pub upper: JointVector,
}

impl JointSpace {
    /// The robot's joint limits.
    pub fn of(panda: &Panda) -> Self {
        Self {
            lower: *panda.lower_limits(),
            upper: *panda.upper_limits(),
        }
    }

    /// A uniform sample inside the limits, one draw per joint in joint order.
    pub fn sample_uniform<R: Rng + ?Sized>(&self, rng: &mut R) -> JointVector {
        std::array::from_fn(|i| rng.random_range(self.lower[i]..=self.upper[i]))
    }
}

/// Squared Euclidean joint-space distance (planners rank by it without the root).
#[inline]
pub fn dist2(a: &JointVector, b: &JointVector) -> f64 {
    (0..DOF).map(|i| (a[i] - b[i]) * (a[i] - b[i])).sum()
}

/// Linear interpolation in joint space.
#[inline]
pub fn lerp(a: &JointVector, b: &JointVector, t: f64) -> JointVector {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}

/// Joint-space path length (sum of Euclidean segment lengths).
pub fn path_length(path: &[JointVector]) -> f64 {
    path.windows(2).map(|w| dist2(&w[0], &w[1]).sqrt()).sum()
}

/// Number of segments so that no joint moves more than `resolution` per segment.
pub(crate) fn segments(a: &JointVector, b: &JointVector, resolution: f64) -> usize {
    let m = (0..DOF).map(|i| (b[i] - a[i]).abs()).fold(0.0, f64::max);
    ((m / resolution.max(1e-6)).ceil() as usize).max(1)
}

/// The interior sample indices `1..n` of an edge, coarse to fine (odd multiples of each
/// power-of-two stride, largest stride first), each once: colliding edges are rejected early.
pub(crate) fn coarse_to_fine(n: usize) -> impl Iterator<Item = usize> {
    let mut top = 1usize;
    while top * 2 < n {
        top *= 2;
    }
    std::iter::successors(Some(top), |&s| (s > 1).then_some(s / 2))
        .flat_map(move |stride| (stride..n).step_by(2 * stride))
}

#[cfg(test)]
mod tests {
    #[test]
    fn coarse_to_fine_visits_every_interior_index_once() {
        for n in 1..40 {
            let mut v: Vec<usize> = super::coarse_to_fine(n).collect();
            v.sort_unstable();
            assert_eq!(v, (1..n).collect::<Vec<_>>(), "n = {n}");
        }
        assert_eq!(
            super::coarse_to_fine(8).collect::<Vec<_>>(),
            [4, 2, 6, 1, 3, 5, 7]
        );
    }
}
