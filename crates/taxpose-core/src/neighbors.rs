//! Neighbourhood queries over a k-d tree (kiddo), queried in parallel: radius outlier removal
//! and the static kNN graph of the DGCNN encoder.
//!
//! The outlier removal scans clouds of at most [`SCAN_MAX_POINTS`] points pair by pair on the
//! calling thread instead, each point's scan stopping at its first neighbours. The down-sampling
//! runs it on 2 x a label's share of a prediction's points, where building and walking a tree
//! costs more than the scan: the `downsample_5800_to_128` bench took 628-668 us on one thread
//! with the tree and 357-477 us with the scan. Both keep the same points, tested below.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

use crate::error::{ensure_finite3, CoreError, Result};

/// The largest cloud whose outliers are found by a scan instead of a k-d tree (see the module
/// doc): a 256-point cloud's down-sampling scans at most 512 points. The scan's worst case is a
/// cloud of isolated points, where every scan runs to the end: 512 points on a 10 cm grid with
/// a 1 cm radius take 345 us against the tree's 119 (one thread). An object's surface points,
/// which the down-sampling sees, nearly all have a neighbour within its 10 cm.
pub const SCAN_MAX_POINTS: usize = 512;

fn build_tree(points: &[[f32; 3]]) -> Result<ImmutableKdTree<f32, 3>> {
    ImmutableKdTree::new_from_slice(points).map_err(|e| CoreError::Index(format!("{e:?}")))
}

/// Indices of the points that have at least `min_neighbors` other points within `radius`
/// (Euclidean, inclusive). The authors drop points with no neighbour within 0.1 m
/// (`min_neighbors = 1`). Order is preserved.
pub fn remove_outliers(
    points: &[[f32; 3]],
    radius: f32,
    min_neighbors: usize,
) -> Result<Vec<usize>> {
    if !(radius.is_finite() && radius >= 0.0) {
        return Err(CoreError::InvalidParameter {
            name: "radius",
            reason: format!("must be a non-negative finite number, got {radius}"),
        });
    }
    ensure_finite3(points, "remove_outliers points")?;
    if min_neighbors == 0 || points.is_empty() {
        return Ok((0..points.len()).collect());
    }
    let keep = if points.len() <= SCAN_MAX_POINTS {
        outliers_scan(points, radius * radius, min_neighbors)
    } else {
        outliers_tree(points, radius * radius, min_neighbors)?
    };
    Ok(keep
        .iter()
        .enumerate()
        .filter_map(|(i, &k)| k.then_some(i))
        .collect())
}

/// Squared distance, summed in the order of kiddo's scalar `SquaredEuclidean`.
#[inline]
fn dist2(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    let (dx, dy, dz) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    dx * dx + dy * dy + dz * dz
}

fn outliers_scan(points: &[[f32; 3]], r2: f32, min_neighbors: usize) -> Vec<bool> {
    points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut found = 0;
            for (j, q) in points.iter().enumerate() {
                if j != i && dist2(p, q) <= r2 {
                    found += 1;
                    if found == min_neighbors {
                        return true;
                    }
                }
            }
            false
        })
        .collect()
}

fn outliers_tree(points: &[[f32; 3]], r2: f32, min_neighbors: usize) -> Result<Vec<bool>> {
    let tree = build_tree(points)?;
    let want = NonZeroUsize::new(min_neighbors + 1).expect("min_neighbors + 1 > 0");
    Ok(points
        .par_iter()
        .map(|p| {
            tree.query(p)
                .nearest_n::<SquaredEuclidean<f32>>(want)
                .within(r2)
                .execute()
                .len()
                > min_neighbors
        })
        .collect())
}

/// The `k` nearest neighbours of every point, the point itself included (at distance 0, as the
/// DGCNN graph of the authors counts it), sorted by distance: a row-major `(N, k)` array.
pub fn knn(points: &[[f32; 3]], k: usize) -> Result<Vec<u32>> {
    if k == 0 {
        return Err(CoreError::InvalidParameter {
            name: "k",
            reason: "must be at least 1".into(),
        });
    }
    if k > points.len() {
        return Err(CoreError::NotEnoughPoints {
            requested: k,
            available: points.len(),
        });
    }
    ensure_finite3(points, "knn points")?;
    let tree = build_tree(points)?;
    let kk = NonZeroUsize::new(k).expect("k > 0 checked above");
    let rows: Vec<Vec<u32>> = points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let found = tree
                .query(p)
                .nearest_n::<SquaredEuclidean<f32>>(kk)
                .execute();
            // Put the point itself first even when duplicates tie with it at distance 0.
            let mut row = Vec::with_capacity(k);
            row.push(i as u32);
            row.extend(
                found
                    .iter()
                    .map(|r| r.item)
                    .filter(|&j| j != i as u32)
                    .take(k - 1),
            );
            row
        })
        .collect();
    Ok(rows.concat())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outliers_are_dropped() {
        let mut pts: Vec<[f32; 3]> = (0..50).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
        pts.push([5.0, 5.0, 5.0]);
        pts.push([5.05, 5.0, 5.0]);
        let kept = remove_outliers(&pts, 0.1, 1).unwrap();
        assert_eq!(kept.len(), 52);
        let kept = remove_outliers(&pts, 0.0105, 2).unwrap();
        // Interior line points have two neighbours within 1.05 cm; the ends and the far pair do not.
        assert_eq!(kept, (1..49).collect::<Vec<_>>());
        assert_eq!(remove_outliers(&pts, 0.1, 0).unwrap().len(), 52);
        assert!(remove_outliers(&pts, -1.0, 1).is_err());
    }

    #[test]
    fn knn_includes_self_first_and_nearest() {
        let pts: Vec<[f32; 3]> = (0..10).map(|i| [i as f32, 0.0, 0.0]).collect();
        let nn = knn(&pts, 3).unwrap();
        assert_eq!(nn.len(), 30);
        assert_eq!(&nn[0..3], &[0, 1, 2]);
        assert_eq!(nn[15], 5);
        let mut mid = nn[15..18].to_vec();
        mid.sort_unstable();
        assert_eq!(mid, vec![4, 5, 6]);
        assert!(knn(&pts, 11).is_err());
        assert!(knn(&pts, 0).is_err());
    }

    /// A clustered cloud (points within a few cm, as a label's share is) with every seventh
    /// point doubled, so that distances tie at zero.
    fn clustered(n: usize, seed: u64) -> Vec<[f32; 3]> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut pts: Vec<[f32; 3]> = (0..n)
            .map(|_| {
                let c = (rng.random_range(0..3) as f32) * 0.3;
                [
                    c + rng.random_range(-0.05..0.05),
                    rng.random_range(-0.05..0.05),
                    rng.random_range(0.0..0.02),
                ]
            })
            .collect();
        for i in (0..n).step_by(7) {
            pts[(i + 3) % n] = pts[i];
        }
        pts
    }

    #[test]
    fn the_scan_keeps_what_the_tree_keeps() {
        for (n, seed) in [(2, 0), (13, 1), (256, 2), (SCAN_MAX_POINTS, 3)] {
            let pts = clustered(n, seed);
            for (r, min) in [(0.0, 1), (0.01, 1), (0.02, 3), (0.1, 1), (0.5, 40)] {
                assert_eq!(
                    outliers_scan(&pts, r * r, min),
                    outliers_tree(&pts, r * r, min).unwrap(),
                    "n {n}, radius {r}, min {min}"
                );
            }
        }
    }

    #[test]
    fn knn_rows_are_the_nearest_with_ties() {
        // A scrambled grid with every tenth point doubled: ties at distance 0 and at the k-th.
        let mut pts: Vec<[f32; 3]> = (0..300)
            .map(|i| {
                let j = (i * 37) % 300;
                [
                    (j % 7) as f32 * 0.01,
                    (j / 7 % 6) as f32 * 0.01,
                    (j / 42) as f32 * 0.01,
                ]
            })
            .collect();
        for i in (0..300).step_by(10) {
            pts.push(pts[i]);
        }
        let k = 12;
        let graph = knn(&pts, k).unwrap();
        for (i, row) in graph.chunks(k).enumerate() {
            assert_eq!(row[0] as usize, i);
            let mut got: Vec<f32> = row
                .iter()
                .map(|&j| dist2(&pts[i], &pts[j as usize]))
                .collect();
            let mut all: Vec<f32> = pts.iter().map(|q| dist2(&pts[i], q)).collect();
            got.sort_by(f32::total_cmp);
            all.sort_by(f32::total_cmp);
            assert_eq!(got, all[..k], "row {i}");
        }
    }
}
