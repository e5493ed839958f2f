//! Down-sampling: voxel grids and the two-stage pipeline built on them and on farthest point
//! sampling ([`crate::fps`]). All return indices so that the caller keeps rgb and labels aligned
//! with the chosen positions.

use std::collections::HashMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{ensure_finite3, CoreError, Result};
use crate::fps::farthest_point_sample;
use crate::neighbors::remove_outliers;

/// Voxel-grid down-sampling: one index per occupied voxel of edge `voxel_size`, the point
/// nearest to the mean of that voxel's points. Voxels are returned in the order their first
/// point appears, so the output is deterministic.
pub fn voxel_downsample(points: &[[f32; 3]], voxel_size: f32) -> Result<Vec<usize>> {
    if !(voxel_size.is_finite() && voxel_size > 0.0) {
        return Err(CoreError::InvalidParameter {
            name: "voxel_size",
            reason: format!("must be a positive finite number, got {voxel_size}"),
        });
    }
    ensure_finite3(points, "voxel_downsample points")?;
    let inv = 1.0 / voxel_size as f64;
    let key = |p: &[f32; 3]| {
        (
            (p[0] as f64 * inv).floor() as i64,
            (p[1] as f64 * inv).floor() as i64,
            (p[2] as f64 * inv).floor() as i64,
        )
    };
    let mut voxel_of: HashMap<(i64, i64, i64), usize> = HashMap::with_capacity(points.len() / 4);
    let mut sums: Vec<([f64; 3], u32)> = Vec::new();
    let mut assignment = Vec::with_capacity(points.len());
    for p in points {
        let next = sums.len();
        let v = *voxel_of.entry(key(p)).or_insert(next);
        if v == next {
            sums.push(([0.0; 3], 0));
        }
        let s = &mut sums[v];
        for (acc, &c) in s.0.iter_mut().zip(p) {
            *acc += c as f64;
        }
        s.1 += 1;
        assignment.push(v);
    }
    let means: Vec<[f64; 3]> = sums
        .iter()
        .map(|(s, c)| {
            let c = *c as f64;
            [s[0] / c, s[1] / c, s[2] / c]
        })
        .collect();
    let mut best: Vec<(f64, usize)> = vec![(f64::INFINITY, usize::MAX); sums.len()];
    for (i, (p, &v)) in points.iter().zip(&assignment).enumerate() {
        let m = means[v];
        let d = (0..3).map(|k| (p[k] as f64 - m[k]).powi(2)).sum::<f64>();
        if d < best[v].0 {
            best[v] = (d, i);
        }
    }
    Ok(best.into_iter().map(|(_, i)| i).collect())
}

/// Settings of [`downsample`]. A struct rather than arguments so that a per-label point budget
/// can join it without changing the callers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DownsampleParams {
    /// Points wanted.
    pub n: usize,
    /// Seeds both FPS stages and the padding.
    pub seed: u64,
    /// Radius outlier removal between the FPS stages (m; 0 skips it). The authors use 0.1.
    pub radius: f32,
    /// Neighbours a point needs within `radius` to stay (the authors: 1).
    pub min_neighbors: usize,
}

impl DownsampleParams {
    /// The authors' settings for `n` points: radius 0.1 m, one neighbour.
    pub fn new(n: usize, seed: u64) -> Self {
        Self {
            n,
            seed,
            radius: 0.1,
            min_neighbors: 1,
        }
    }
}

/// The authors' two-stage down-sampling to exactly `n` indices (reference/taxpose-facts.md 3.2):
/// FPS to `2n` (only when the cloud has more), radius outlier removal (skipped when it would
/// remove every point), FPS to `n`. A cloud with fewer than `n` points left is padded with
/// indices drawn uniformly, with replacement, from the survivors (seeded by `seed`).
///
/// Errors on an empty cloud, a non-finite coordinate or a negative or non-finite radius.
pub fn downsample(points: &[[f32; 3]], params: &DownsampleParams) -> Result<Vec<usize>> {
    let &DownsampleParams {
        n,
        seed,
        radius,
        min_neighbors,
    } = params;
    if points.is_empty() {
        return Err(CoreError::Empty("downsample points"));
    }
    if !(radius.is_finite() && radius >= 0.0) {
        return Err(CoreError::InvalidParameter {
            name: "radius",
            reason: format!("must be a non-negative finite number, got {radius}"),
        });
    }
    ensure_finite3(points, "downsample points")?;
    let mut idx: Vec<usize> = if points.len() > 2 * n {
        farthest_point_sample(points, 2 * n, seed)?
    } else {
        (0..points.len()).collect()
    };
    if radius > 0.0 && idx.len() > 1 {
        let keep = remove_outliers(&gather(points, &idx), radius, min_neighbors)?;
        if !keep.is_empty() {
            idx = keep.into_iter().map(|k| idx[k]).collect();
        }
    }
    if idx.len() > n {
        let pick = farthest_point_sample(&gather(points, &idx), n, seed)?;
        idx = pick.into_iter().map(|k| idx[k]).collect();
    } else if idx.len() < n {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let kept = idx.len();
        let extra: Vec<usize> = (kept..n).map(|_| idx[rng.random_range(0..kept)]).collect();
        idx.extend(extra);
    }
    Ok(idx)
}

fn gather(points: &[[f32; 3]], idx: &[usize]) -> Vec<[f32; 3]> {
    idx.iter().map(|&i| points[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> Vec<[f32; 3]> {
        let mut v = Vec::new();
        for i in 0..n {
            for j in 0..n {
                v.push([
                    i as f32 * 0.01,
                    j as f32 * 0.01,
                    ((i * 7 + j * 3) % 5) as f32 * 0.001,
                ]);
            }
        }
        v
    }

    #[test]
    fn fps_is_distinct_deterministic_and_seeded() {
        let pts = grid(40);
        let a = farthest_point_sample(&pts, 64, 3).unwrap();
        let b = farthest_point_sample(&pts, 64, 3).unwrap();
        let c = farthest_point_sample(&pts, 64, 4).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let mut s = a.clone();
        s.sort_unstable();
        s.dedup();
        assert_eq!(s.len(), 64);
    }

    #[test]
    fn fps_handles_duplicates_and_errors() {
        let pts = vec![[1.0f32, 1.0, 1.0]; 5];
        let idx = farthest_point_sample(&pts, 5, 0).unwrap();
        let mut s = idx.clone();
        s.sort_unstable();
        assert_eq!(s, vec![0, 1, 2, 3, 4]);
        assert!(matches!(
            farthest_point_sample(&pts, 6, 0),
            Err(CoreError::NotEnoughPoints { .. })
        ));
        assert!(farthest_point_sample(&[[f32::NAN, 0.0, 0.0]], 1, 0).is_err());
        assert!(farthest_point_sample(&pts, 0, 0).unwrap().is_empty());
    }

    #[test]
    fn voxel_keeps_one_point_per_voxel() {
        let pts = vec![
            [0.01f32, 0.01, 0.01],
            [0.02, 0.02, 0.02],
            [0.03, 0.03, 0.03],
            [0.51, 0.0, 0.0],
        ];
        let idx = voxel_downsample(&pts, 0.1).unwrap();
        // The middle point is nearest the mean of the first voxel.
        assert_eq!(idx, vec![1, 3]);
        assert!(voxel_downsample(&pts, 0.0).is_err());
        assert!(voxel_downsample(&pts, f32::NAN).is_err());
        assert!(voxel_downsample(&[], 0.1).unwrap().is_empty());
    }
    #[test]
    fn downsample_two_stages_drop_outliers_and_pad() {
        let mut pts = grid(40);
        pts.push([5.0, 5.0, 5.0]); // no neighbour within 0.1 m
        let far = pts.len() - 1;
        let p = DownsampleParams::new(64, 7);
        let a = downsample(&pts, &p).unwrap();
        assert_eq!(a, downsample(&pts, &p).unwrap());
        assert_eq!(a.len(), 64);
        assert!(!a.contains(&far));
        let mut s = a.clone();
        s.sort_unstable();
        s.dedup();
        assert_eq!(s.len(), 64);
        // Without outlier removal FPS picks the far point (it is the farthest from any start).
        let no_radius = DownsampleParams { radius: 0.0, ..p };
        assert!(downsample(&pts, &no_radius).unwrap().contains(&far));

        // 10 points, 3 of them isolated: 7 survive, padded to 16 with survivors only.
        let mut small = grid(3)[..7].to_vec();
        small.extend([[9.0, 0.0, 0.0], [0.0, 9.0, 0.0], [0.0, 0.0, 9.0]]);
        let pad = downsample(&small, &DownsampleParams::new(16, 1)).unwrap();
        assert_eq!(pad.len(), 16);
        assert_eq!(&pad[..7], &[0, 1, 2, 3, 4, 5, 6]);
        assert!(pad.iter().all(|&i| i < 7));
        assert_ne!(
            pad,
            downsample(&small, &DownsampleParams::new(16, 2)).unwrap()
        );

        // Only isolated points: removal would leave nothing, so it is skipped.
        let lone = vec![[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let got = downsample(&lone, &DownsampleParams::new(2, 0)).unwrap();
        assert_eq!(got, vec![0, 1]);
        assert!(downsample(&[], &p).is_err());
        let bad = DownsampleParams { radius: -1.0, ..p };
        assert!(downsample(&pts, &bad).is_err());
    }
}
