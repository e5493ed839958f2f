//! Neighbourhood queries over a k-d tree (kiddo): radius outlier removal and the static kNN
//! graph of the DGCNN encoder.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

use crate::error::{ensure_finite3, CoreError, Result};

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
    let tree = build_tree(points)?;
    let want = NonZeroUsize::new(min_neighbors + 1).expect("min_neighbors + 1 > 0");
    let r2 = radius * radius;
    let keep: Vec<bool> = points
        .par_iter()
        .map(|p| {
            tree.query(p)
                .nearest_n::<SquaredEuclidean<f32>>(want)
                .within(r2)
                .execute()
                .len()
                > min_neighbors
        })
        .collect();
    Ok(keep
        .iter()
        .enumerate()
        .filter_map(|(i, &k)| k.then_some(i))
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
        let d2 = |a: &[f32; 3], b: &[f32; 3]| (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f32>();
        for (i, row) in graph.chunks(k).enumerate() {
            assert_eq!(row[0] as usize, i);
            let mut got: Vec<f32> = row.iter().map(|&j| d2(&pts[i], &pts[j as usize])).collect();
            let mut all: Vec<f32> = pts.iter().map(|q| d2(&pts[i], q)).collect();
            got.sort_by(f32::total_cmp);
            all.sort_by(f32::total_cmp);
            assert_eq!(got, all[..k], "row {i}");
        }
    }
}
