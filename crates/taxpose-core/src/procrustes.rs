//! Weighted Procrustes (Kabsch/Umeyama without scale) and the two-way weighted solve of
//! TAX-Pose, in f64, reflection-safe.
//!
//! The cross-covariance is accumulated in f64 in one pass of moments about the first point pair
//! (accurate for clouds far from the origin, with a checked two-pass fallback; the loop is
//! `moments`) and decomposed with nalgebra's fixed-size 3x3 SVD.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::se3::Pose;

mod moments;

use self::moments::raw_moments;
pub use self::moments::Coordinate;

/// A rotation is determined when the second singular value of the cross-covariance is at
/// least this fraction of the first (collinear input has s2 = 0 up to rounding).
const RANK_TOLERANCE: f64 = 1e-10;

/// The rigid `T` minimizing `sum_i w_i |T src_i - dst_i|^2`, always a proper rotation.
///
/// `weights = None` means uniform. Errors on length mismatch, NaN/inf, negative weights, fewer
/// than 3 points with positive weight, all-zero weights, or coincident/collinear points (the
/// rotation would not be unique).
pub fn procrustes<T: Coordinate>(
    src: &[[T; 3]],
    dst: &[[T; 3]],
    weights: Option<&[T]>,
) -> Result<Pose> {
    let (h, cs, cd) = weighted_covariance(src, dst, weights)?;
    let r = rotation_from_covariance(&h)?;
    Ok(pose_from(r, &(cd - r * cs)))
}

/// [`procrustes`] over a batch of problems of possibly different sizes, in parallel. Each
/// problem succeeds or fails on its own.
pub fn procrustes_batch<T: Coordinate>(
    problems: &[(&[[T; 3]], &[[T; 3]], Option<&[T]>)],
) -> Vec<Result<Pose>> {
    problems
        .par_iter()
        .map(|(s, d, w)| procrustes(s, d, *w))
        .collect()
}

/// Batched [`procrustes`] over row-major `(B, N, 3)` buffers and optional `(B, N)` weights: the
/// layout numpy and torch hand over, without building per-problem slices.
pub fn procrustes_batch_flat<T: Coordinate>(
    src: &[[T; 3]],
    dst: &[[T; 3]],
    weights: Option<&[T]>,
    n: usize,
) -> Result<Vec<Result<Pose>>> {
    if n == 0 || !src.len().is_multiple_of(n) {
        return Err(CoreError::InvalidParameter {
            name: "n",
            reason: format!(
                "{} rows are not a whole number of problems of {n} points",
                src.len()
            ),
        });
    }
    if dst.len() != src.len() {
        return Err(CoreError::LengthMismatch {
            what: "dst vs src",
            left: dst.len(),
            right: src.len(),
        });
    }
    if let Some(w) = weights {
        if w.len() != src.len() {
            return Err(CoreError::LengthMismatch {
                what: "weights vs points",
                left: w.len(),
                right: src.len(),
            });
        }
    }
    Ok(src
        .par_chunks(n)
        .zip(dst.par_chunks(n))
        .enumerate()
        .map(|(b, (s, d))| procrustes(s, d, weights.map(|w| &w[b * n..(b + 1) * n])))
        .collect())
}

/// The two-way weighted solve of TAX-Pose (`dualflow2pose`).
///
/// Action points `x` with predicted flow `f` (x + f is where each action point should go) and
/// weights `w_a`; anchor points `y` with flow `g` and weights `w_b`, where y + g is the anchor
/// point's correspondence in the action as observed, so the transform maps y + g onto y. Each weight block is normalized to sum to one. Both
/// directions share one rotation from
/// `H = sum_a w (x - x̄)((x - x̄) + (f - f̄))^T + sum_b w ((y - ȳ) + (g - ḡ))(y - ȳ)^T`,
/// and the translation is the point-count-weighted mean of the two one-way translations
/// `t_a = x̄ + f̄ - R x̄` and `t_b = ȳ - R (ȳ + ḡ)`. The result maps the action cloud onto its
/// predicted goal relative to the anchor.
pub fn two_way_procrustes<T: Copy + Into<f64>>(
    x: &[[T; 3]],
    f: &[[T; 3]],
    w_a: &[T],
    y: &[[T; 3]],
    g: &[[T; 3]],
    w_b: &[T],
) -> Result<Pose> {
    check_len("action flow vs action points", f.len(), x.len())?;
    check_len("action weights vs action points", w_a.len(), x.len())?;
    check_len("anchor flow vs anchor points", g.len(), y.len())?;
    check_len("anchor weights vs anchor points", w_b.len(), y.len())?;
    let wa = normalized_weights(w_a, "action weights")?;
    let wb = normalized_weights(w_b, "anchor weights")?;
    let xv = to_f64(x, "action points")?;
    let fv = to_f64(f, "action flow")?;
    let yv = to_f64(y, "anchor points")?;
    let gv = to_f64(g, "anchor flow")?;

    let xm = weighted_mean(&xv, &wa);
    let fm = weighted_mean(&fv, &wa);
    let ym = weighted_mean(&yv, &wb);
    let gm = weighted_mean(&gv, &wb);

    let mut h = Matrix3::zeros();
    for i in 0..xv.len() {
        let p1 = xv[i] - xm;
        let p2 = p1 + (fv[i] - fm);
        h += wa[i] * p1 * p2.transpose();
    }
    for i in 0..yv.len() {
        let p2 = yv[i] - ym;
        let p1 = p2 + (gv[i] - gm);
        h += wb[i] * p1 * p2.transpose();
    }
    let r = rotation_from_covariance(&h)?;
    let t_a = xm + fm - r * xm;
    let t_b = ym - r * (ym + gm);
    let (na, nb) = (xv.len() as f64, yv.len() as f64);
    Ok(pose_from(r, &((na * t_a + nb * t_b) / (na + nb))))
}

fn check_len(what: &'static str, left: usize, right: usize) -> Result<()> {
    if left != right {
        return Err(CoreError::LengthMismatch { what, left, right });
    }
    Ok(())
}

fn to_f64<T: Copy + Into<f64>>(p: &[[T; 3]], what: &'static str) -> Result<Vec<Vector3<f64>>> {
    let v: Vec<Vector3<f64>> = p
        .iter()
        .map(|q| Vector3::new(q[0].into(), q[1].into(), q[2].into()))
        .collect();
    if v.iter().any(|q| !q.iter().all(|c| c.is_finite())) {
        return Err(CoreError::NonFinite(what));
    }
    Ok(v)
}

fn normalized_weights<T: Copy + Into<f64>>(w: &[T], what: &'static str) -> Result<Vec<f64>> {
    if w.is_empty() {
        return Err(CoreError::Empty(what));
    }
    let w: Vec<f64> = w.iter().map(|&v| v.into()).collect();
    if w.iter().any(|v| !v.is_finite()) {
        return Err(CoreError::NonFinite(what));
    }
    if w.iter().any(|&v| v < 0.0) {
        return Err(CoreError::InvalidParameter {
            name: what,
            reason: "weights must be non-negative".into(),
        });
    }
    let s: f64 = w.iter().sum();
    if s <= 0.0 {
        return Err(CoreError::Degenerate(format!("{what} are all zero")));
    }
    Ok(w.into_iter().map(|v| v / s).collect())
}

fn weighted_mean(p: &[Vector3<f64>], w: &[f64]) -> Vector3<f64> {
    p.iter()
        .zip(w)
        .fold(Vector3::zeros(), |acc, (q, &wi)| acc + wi * q)
}

/// Weighted cross-covariance `sum w (s - s̄)(d - d̄)^T / sum w` with both centroids.
///
/// One pass of raw moments taken about the first pair of points, which keeps the cancellation
/// small for clouds far from the origin; any non-finite moment (bad input or overflow) falls back
/// to the checked two-pass form, which also names the error.
fn weighted_covariance<T: Coordinate>(
    src: &[[T; 3]],
    dst: &[[T; 3]],
    weights: Option<&[T]>,
) -> Result<(Matrix3<f64>, Vector3<f64>, Vector3<f64>)> {
    check_len("dst vs src", dst.len(), src.len())?;
    if let Some(w) = weights {
        check_len("weights vs points", w.len(), src.len())?;
    }
    let v = |p: &[T; 3]| [p[0].into(), p[1].into(), p[2].into()];
    let (Some(s0), Some(d0)) = (src.first().map(v), dst.first().map(v)) else {
        return two_pass_covariance(src, dst, weights);
    };
    let m = raw_moments(src, dst, weights, s0, d0);
    let (ms, md) = (Vector3::from(m.ms), Vector3::from(m.md));
    // Row r = src axis, column c = dst axis.
    let msd = Matrix3::from_fn(|r, c| m.msd[r][c]);
    let finite = m.wsum.is_finite() && ms.iter().chain(&md).chain(&msd).all(|x| x.is_finite());
    if !finite || m.wmin < 0.0 || m.positive < 3 {
        return two_pass_covariance(src, dst, weights);
    }
    let (cs, cd) = (ms / m.wsum, md / m.wsum);
    let h = msd / m.wsum - cs * cd.transpose();
    Ok((h, Vector3::from(s0) + cs, Vector3::from(d0) + cd))
}

/// The reference form of [`weighted_covariance`]: validates every input, then accumulates about
/// the weighted centroids.
fn two_pass_covariance<T: Copy + Into<f64>>(
    src: &[[T; 3]],
    dst: &[[T; 3]],
    weights: Option<&[T]>,
) -> Result<(Matrix3<f64>, Vector3<f64>, Vector3<f64>)> {
    let w_at = |i: usize| weights.map_or(1.0, |w| w[i].into());
    let v = |p: &[T; 3]| Vector3::new(p[0].into(), p[1].into(), p[2].into());

    let mut wsum = 0.0;
    let mut positive = 0usize;
    let mut cs = Vector3::zeros();
    let mut cd = Vector3::zeros();
    for i in 0..src.len() {
        let wi = w_at(i);
        let (s, d) = (v(&src[i]), v(&dst[i]));
        if !(wi.is_finite() && s.iter().all(|c| c.is_finite()) && d.iter().all(|c| c.is_finite())) {
            return Err(CoreError::NonFinite("procrustes input"));
        }
        if wi < 0.0 {
            return Err(CoreError::InvalidParameter {
                name: "weights",
                reason: "weights must be non-negative".into(),
            });
        }
        if wi > 0.0 {
            positive += 1;
        }
        wsum += wi;
        cs += wi * s;
        cd += wi * d;
    }
    if positive < 3 {
        return Err(CoreError::Degenerate(format!(
            "need at least 3 points with positive weight, got {positive}"
        )));
    }
    if !(wsum.is_finite() && cs.iter().chain(cd.iter()).all(|c| c.is_finite())) {
        return Err(CoreError::NonFinite("procrustes moments (input too large)"));
    }
    cs /= wsum;
    cd /= wsum;
    let mut h = Matrix3::zeros();
    for i in 0..src.len() {
        let wi = w_at(i);
        if wi > 0.0 {
            h += wi * (v(&src[i]) - cs) * (v(&dst[i]) - cd).transpose();
        }
    }
    Ok((h / wsum, cs, cd))
}

/// R = V diag(1, 1, sign det(V U^T)) U^T for H = U S V^T, so that R maps the first set onto the
/// second and det R = +1 even when the best orthogonal fit is a reflection.
fn rotation_from_covariance(h: &Matrix3<f64>) -> Result<Matrix3<f64>> {
    let svd = h.svd(true, true);
    let (u, v_t) = match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => (u, v_t),
        _ => return Err(CoreError::Degenerate("SVD did not converge".into())),
    };
    let s = svd.singular_values;
    let (s1, s2) = (s.max(), median3(s[0], s[1], s[2]));
    if s1.is_nan() || s1 <= 0.0 {
        return Err(CoreError::Degenerate("points are coincident".into()));
    }
    if s2 <= RANK_TOLERANCE * s1 {
        return Err(CoreError::Degenerate("points are collinear".into()));
    }
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    // The flip goes on the direction of the smallest singular value.
    let smallest = (0..3).min_by(|&a, &b| s[a].total_cmp(&s[b])).unwrap_or(2);
    let mut diag = Vector3::new(1.0, 1.0, 1.0);
    diag[smallest] = d;
    Ok(v * Matrix3::from_diagonal(&diag) * u.transpose())
}

fn median3(a: f64, b: f64, c: f64) -> f64 {
    a.max(b).min(a.min(b).max(c))
}

fn pose_from(r: Matrix3<f64>, t: &Vector3<f64>) -> Pose {
    let rot = Rotation3::from_matrix_unchecked(r);
    Isometry3::from_parts(
        Translation3::from(*t),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}
