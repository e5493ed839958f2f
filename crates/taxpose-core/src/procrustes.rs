//! Weighted Procrustes (Kabsch/Umeyama without scale) and the two-way weighted solve of
//! TAX-Pose, in f64, reflection-safe.
//!
//! The cross-covariance is accumulated in f64 in one pass of moments about the first point pair
//! (accurate for clouds far from the origin, with a checked two-pass fallback) and decomposed
//! with nalgebra's fixed-size 3x3 SVD.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

use crate::error::{CoreError, Result};
use crate::se3::Pose;

/// A rotation is determined when the second singular value of the cross-covariance is at
/// least this fraction of the first (collinear input has s2 = 0 up to rounding).
const RANK_TOLERANCE: f64 = 1e-10;

/// The rigid `T` minimizing `sum_i w_i |T src_i - dst_i|^2`, always a proper rotation.
///
/// `weights = None` means uniform. Errors on length mismatch, NaN/inf, negative weights, fewer
/// than 3 points with positive weight, all-zero weights, or coincident/collinear points (the
/// rotation would not be unique).
pub fn procrustes<T: Copy + Into<f64>>(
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
pub fn procrustes_batch<T: Copy + Into<f64> + Sync>(
    problems: &[(&[[T; 3]], &[[T; 3]], Option<&[T]>)],
) -> Vec<Result<Pose>> {
    problems
        .par_iter()
        .map(|(s, d, w)| procrustes(s, d, *w))
        .collect()
}

/// Batched [`procrustes`] over row-major `(B, N, 3)` buffers and optional `(B, N)` weights: the
/// layout numpy and torch hand over, without building per-problem slices.
pub fn procrustes_batch_flat<T: Copy + Into<f64> + Sync>(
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
fn weighted_covariance<T: Copy + Into<f64>>(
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
    let m = moments(src, dst, weights, s0, d0);
    let (ms, md) = (
        Vector3::new(m.ms[0], m.ms[1], m.ms[2]),
        Vector3::new(m.md[0], m.md[1], m.md[2]),
    );
    // Row r = src axis, column c = dst axis.
    let msd = Matrix3::from_fn(|r, c| m.msd_columns[c][r]);
    let finite = m.wsum.is_finite() && ms.iter().chain(&md).chain(&msd).all(|x| x.is_finite());
    if !finite || m.wmin < 0.0 || m.positive < 3 {
        return two_pass_covariance(src, dst, weights);
    }
    let (cs, cd) = (ms / m.wsum, md / m.wsum);
    let h = msd / m.wsum - cs * cd.transpose();
    Ok((h, Vector3::from(s0) + cs, Vector3::from(d0) + cd))
}

/// The sums of one pass over the point pairs, taken about `(s0, d0)`. The vectors have a fourth
/// lane that repeats the third (so that no lane is special to the compiler); it is not read.
struct RawMoments {
    wsum: f64,
    wmin: f64,
    positive: usize,
    ms: [f64; 4],
    md: [f64; 4],
    /// Column c: `sum w s d_c`.
    msd_columns: [[f64; 4]; 3],
}

/// [`raw_moments`] with the weights given, or 1 for every point.
fn moments<T: Copy + Into<f64>>(
    src: &[[T; 3]],
    dst: &[[T; 3]],
    weights: Option<&[T]>,
    s0: [f64; 3],
    d0: [f64; 3],
) -> RawMoments {
    match weights {
        Some(w) => raw_moments(src, dst, |i| w[i].into(), s0, d0),
        None => raw_moments(src, dst, |_| 1.0, s0, d0),
    }
}

/// The moment loop of [`weighted_covariance`] with the three axes of a point in the lanes of a
/// vector (built for AVX2 too, chosen at run time). Each sum gets the same IEEE operations in the
/// same order as one scalar loop over the points (no FMA), so every version gives the same bits.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn raw_moments<T: Copy + Into<f64>>(
    src: &[[T; 3]],
    dst: &[[T; 3]],
    weight: impl Fn(usize) -> f64,
    s0: [f64; 3],
    d0: [f64; 3],
) -> RawMoments {
    let lanes = |v: [f64; 3]| [v[0], v[1], v[2], v[2]];
    let (s_origin, d_origin) = (lanes(s0), lanes(d0));
    let mut m = RawMoments {
        wsum: 0.0,
        wmin: f64::INFINITY,
        positive: 0,
        ms: [0.0; 4],
        md: [0.0; 4],
        msd_columns: [[0.0; 4]; 3],
    };
    for (i, (a, b)) in src.iter().zip(dst).enumerate() {
        let wi = weight(i);
        m.wsum += wi;
        m.wmin = m.wmin.min(wi);
        m.positive += usize::from(wi > 0.0);
        let a4 = lanes([a[0].into(), a[1].into(), a[2].into()]);
        let b4 = lanes([b[0].into(), b[1].into(), b[2].into()]);
        let s: [f64; 4] = std::array::from_fn(|k| a4[k] - s_origin[k]);
        let d: [f64; 4] = std::array::from_fn(|k| b4[k] - d_origin[k]);
        let ws: [f64; 4] = std::array::from_fn(|k| wi * s[k]);
        for k in 0..4 {
            m.ms[k] += ws[k];
            m.md[k] += wi * d[k];
        }
        for (c, column) in m.msd_columns.iter_mut().enumerate() {
            for k in 0..4 {
                column[k] += ws[k] * d[c];
            }
        }
    }
    m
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The moment loop as one scalar pass, sum by sum in point order: what `raw_moments` must
    /// reproduce bit for bit.
    fn scalar_moments<T: Copy + Into<f64>>(
        src: &[[T; 3]],
        dst: &[[T; 3]],
        weights: Option<&[T]>,
        s0: [f64; 3],
        d0: [f64; 3],
    ) -> (f64, f64, usize, [f64; 3], [f64; 3], [f64; 9]) {
        let (mut wsum, mut wmin, mut positive) = (0.0, f64::INFINITY, 0usize);
        let (mut ms, mut md, mut msd) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 9]);
        for i in 0..src.len() {
            let wi: f64 = weights.map_or(1.0, |w| w[i].into());
            let s: [f64; 3] = std::array::from_fn(|k| src[i][k].into() - s0[k]);
            let d: [f64; 3] = std::array::from_fn(|k| dst[i][k].into() - d0[k]);
            wsum += wi;
            wmin = wmin.min(wi);
            positive += usize::from(wi > 0.0);
            for r in 0..3 {
                let ws = wi * s[r];
                ms[r] += ws;
                md[r] += wi * d[r];
                for c in 0..3 {
                    msd[3 * r + c] += ws * d[c];
                }
            }
        }
        (wsum, wmin, positive, ms, md, msd)
    }

    fn check<T: Copy + Into<f64>>(src: &[[T; 3]], dst: &[[T; 3]], weights: Option<&[T]>) {
        let v = |p: &[T; 3]| [p[0].into(), p[1].into(), p[2].into()];
        let (s0, d0) = (v(&src[0]), v(&dst[0]));
        let m = moments(src, dst, weights, s0, d0);
        let (wsum, wmin, positive, ms, md, msd) = scalar_moments(src, dst, weights, s0, d0);
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&[m.wsum, m.wmin]), bits(&[wsum, wmin]));
        assert_eq!(m.positive, positive);
        assert_eq!(bits(&m.ms[..3]), bits(&ms));
        assert_eq!(bits(&m.md[..3]), bits(&md));
        let columns: Vec<f64> = (0..9).map(|k| m.msd_columns[k % 3][k / 3]).collect();
        assert_eq!(bits(&columns), bits(&msd));
    }

    #[test]
    fn vector_moments_are_the_scalar_loop_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [1usize, 3, 5, 64, 513] {
            for _ in 0..20 {
                let far = rng.random_range(-50.0..50.0);
                let mut point =
                    || -> [f64; 3] { std::array::from_fn(|_| far + rng.random_range(-1.0..1.0)) };
                let src: Vec<[f64; 3]> = (0..n).map(|_| point()).collect();
                let dst: Vec<[f64; 3]> = (0..n).map(|_| point()).collect();
                let w: Vec<f64> = (0..n)
                    .map(|i| if i % 7 == 3 { 0.0 } else { rng.random() })
                    .collect();
                check(&src, &dst, Some(&w));
                check(&src, &dst, None);
                let f = |p: &Vec<[f64; 3]>| -> Vec<[f32; 3]> {
                    p.iter().map(|q| q.map(|c| c as f32)).collect()
                };
                let wf: Vec<f32> = w.iter().map(|&x| x as f32).collect();
                check(&f(&src), &f(&dst), Some(&wf));
            }
        }
    }
}
