use nalgebra::{Isometry3, Point3, Vector3};
use proptest::prelude::*;
use taxpose_core::se3::{rotation_error, translation_error};
use taxpose_core::{
    procrustes, procrustes_batch, procrustes_batch_flat, two_way_procrustes, CoreError,
};

fn apply(t: &Isometry3<f64>, p: &[[f64; 3]]) -> Vec<[f64; 3]> {
    p.iter()
        .map(|q| {
            let r = t * Point3::new(q[0], q[1], q[2]);
            [r.x, r.y, r.z]
        })
        .collect()
}

fn pose_strategy() -> impl Strategy<Value = Isometry3<f64>> {
    (
        prop::array::uniform3(-2.0f64..2.0),
        prop::array::uniform3(-1.0f64..1.0),
        0.0f64..std::f64::consts::PI,
    )
        .prop_filter_map("axis must be non-zero", |(t, axis, angle)| {
            let a = Vector3::from(axis);
            (a.norm() > 1e-3).then(|| Isometry3::new(Vector3::from(t), a.normalize() * angle))
        })
}

fn cloud_strategy() -> impl Strategy<Value = Vec<[f64; 3]>> {
    prop::collection::vec(prop::array::uniform3(-0.5f64..0.5), 4..64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn recovers_rigid_transforms(truth in pose_strategy(), src in cloud_strategy()) {
        let dst = apply(&truth, &src);
        // Random clouds of >= 4 points are almost surely not collinear; skip the rare ones.
        if let Ok(est) = procrustes(&src, &dst, None) {
            prop_assert!(translation_error(&est, &truth) < 1e-9);
            prop_assert!(rotation_error(&est, &truth) < 1e-9);
            prop_assert!((est.rotation.to_rotation_matrix().matrix().determinant() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn never_returns_a_reflection(src in cloud_strategy(), dst in cloud_strategy()) {
        let n = src.len().min(dst.len());
        if let Ok(est) = procrustes(&src[..n], &dst[..n], None) {
            let det = est.rotation.to_rotation_matrix().matrix().determinant();
            prop_assert!((det - 1.0).abs() < 1e-9);
        }
    }
}

#[test]
fn mirrored_input_still_gives_a_rotation() {
    let src: Vec<[f64; 3]> = (0..20)
        .map(|i| {
            let t = i as f64;
            [t.sin(), (2.0 * t).cos(), 0.3 * t.cos()]
        })
        .collect();
    let mirrored: Vec<[f64; 3]> = src.iter().map(|p| [p[0], p[1], -p[2]]).collect();
    let est = procrustes(&src, &mirrored, None).unwrap();
    assert!((est.rotation.to_rotation_matrix().matrix().determinant() - 1.0).abs() < 1e-12);
}

#[test]
fn zero_weight_outliers_are_ignored() {
    let truth = Isometry3::new(Vector3::new(0.3, 0.0, -0.1), Vector3::new(0.1, 0.5, 0.2));
    let src: Vec<[f64; 3]> = (0..30)
        .map(|i| [(i as f64).sin(), (i as f64 * 0.7).cos(), i as f64 * 0.01])
        .collect();
    let mut dst = apply(&truth, &src);
    let mut w = vec![1.0; 30];
    for i in 0..5 {
        dst[i] = [100.0, -50.0, 7.0];
        w[i] = 0.0;
    }
    let est = procrustes(&src, &dst, Some(&w)).unwrap();
    assert!(translation_error(&est, &truth) < 1e-9);
    assert!(rotation_error(&est, &truth) < 1e-9);
    // With uniform weights the outliers spoil the fit: the test above is not vacuous.
    let bad = procrustes(&src, &dst, None).unwrap();
    assert!(translation_error(&bad, &truth) > 1e-2);
}

#[test]
fn rejects_bad_input() {
    let src = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let mut nan = src.clone();
    nan[2][1] = f64::NAN;
    assert!(matches!(
        procrustes(&nan, &src, None),
        Err(CoreError::NonFinite(_))
    ));
    assert!(matches!(
        procrustes(&src[..3], &src, None),
        Err(CoreError::LengthMismatch { .. })
    ));
    assert!(matches!(
        procrustes(&src, &src, Some(&[0.0; 4])),
        Err(CoreError::Degenerate(_))
    ));
    assert!(matches!(
        procrustes(&src, &src, Some(&[1.0, 1.0, 0.0, 0.0])),
        Err(CoreError::Degenerate(_))
    ));
    assert!(matches!(
        procrustes(&src, &src, Some(&[1.0, -1.0, 1.0, 1.0])),
        Err(CoreError::InvalidParameter { .. })
    ));
    let collinear: Vec<[f64; 3]> = (0..10)
        .map(|i| [i as f64, 2.0 * i as f64, -(i as f64)])
        .collect();
    assert!(matches!(
        procrustes(&collinear, &collinear, None),
        Err(CoreError::Degenerate(_))
    ));
    let coincident = vec![[1.0, 2.0, 3.0]; 10];
    assert!(matches!(
        procrustes(&coincident, &coincident, None),
        Err(CoreError::Degenerate(_))
    ));
    let empty: Vec<[f64; 3]> = vec![];
    assert!(procrustes(&empty, &empty, None).is_err());
}

#[test]
fn planar_input_is_not_degenerate() {
    let truth = Isometry3::new(Vector3::new(0.0, 0.2, 0.0), Vector3::new(0.0, 0.0, 0.7));
    let src: Vec<[f64; 3]> = (0..16)
        .map(|i| [(i % 4) as f64, (i / 4) as f64, 0.0])
        .collect();
    let est = procrustes(&src, &apply(&truth, &src), None).unwrap();
    assert!(rotation_error(&est, &truth) < 1e-9);
}

#[test]
fn float32_input_works() {
    let truth = Isometry3::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.3, -0.2, 0.1));
    let src: Vec<[f64; 3]> = (0..40)
        .map(|i| {
            [
                (i as f64).sin(),
                (i as f64 * 1.3).cos(),
                (i as f64 * 0.1).sin(),
            ]
        })
        .collect();
    let dst = apply(&truth, &src);
    let s32: Vec<[f32; 3]> = src.iter().map(|p| p.map(|v| v as f32)).collect();
    let d32: Vec<[f32; 3]> = dst.iter().map(|p| p.map(|v| v as f32)).collect();
    let est = procrustes(&s32, &d32, None).unwrap();
    assert!(translation_error(&est, &truth) < 1e-6);
    assert!(rotation_error(&est, &truth) < 1e-6);
}

#[test]
fn clouds_far_from_the_origin_keep_full_accuracy() {
    // A 10 cm cloud 2 km from the origin: moments about the origin would cancel ~13 digits.
    let truth = Isometry3::new(
        Vector3::new(0.01, -0.02, 0.03),
        Vector3::new(0.2, -0.1, 0.3),
    );
    let src: Vec<[f64; 3]> = (0..64)
        .map(|i| {
            let f = i as f64;
            [
                1500.0 + 0.1 * (f * 0.9).sin(),
                -1200.0 + 0.1 * (f * 0.4).cos(),
                700.0 + 0.1 * (f * 1.3).sin(),
            ]
        })
        .collect();
    let dst = apply(&truth, &src);
    let est = procrustes(&src, &dst, None).unwrap();
    // Measured 7.4e-14 rad and 1.4e-10 m (that rotation error times 2 km); bounds ~100x above.
    assert!(rotation_error(&est, &truth) < 1e-11);
    assert!(translation_error(&est, &truth) < 1e-8);
}

#[test]
fn batch_equals_single() {
    let truths: Vec<Isometry3<f64>> = (0..16)
        .map(|i| {
            Isometry3::new(
                Vector3::new(i as f64 * 0.1, 0.0, 1.0),
                Vector3::new(0.1 * i as f64, 0.2, -0.1),
            )
        })
        .collect();
    let src: Vec<[f64; 3]> = (0..32)
        .map(|i| {
            [
                (i as f64).sin(),
                (i as f64 * 0.3).cos(),
                (i as f64 * 0.7).sin(),
            ]
        })
        .collect();
    let dsts: Vec<Vec<[f64; 3]>> = truths.iter().map(|t| apply(t, &src)).collect();
    let problems: Vec<(&[[f64; 3]], &[[f64; 3]], Option<&[f64]>)> = dsts
        .iter()
        .map(|d| (src.as_slice(), d.as_slice(), None))
        .collect();
    let out = procrustes_batch(&problems);
    let flat_src: Vec<[f64; 3]> = std::iter::repeat_n(src.clone(), 16).flatten().collect();
    let flat_dst: Vec<[f64; 3]> = dsts.concat();
    let flat = procrustes_batch_flat(&flat_src, &flat_dst, None, 32).unwrap();
    for ((b, f), d) in out.iter().zip(&flat).zip(&dsts) {
        let single = procrustes(&src, d, None).unwrap();
        assert_eq!(b.as_ref().unwrap(), &single);
        assert_eq!(f.as_ref().unwrap(), &single);
    }
    assert!(procrustes_batch_flat(&flat_src, &flat_dst, None, 33).is_err());
}

#[test]
fn two_way_recovers_transform_from_exact_flows() {
    let truth = Isometry3::new(Vector3::new(0.2, -0.1, 0.05), Vector3::new(0.3, 0.1, -0.6));
    let x: Vec<[f64; 3]> = (0..40)
        .map(|i| {
            [
                (i as f64).sin() * 0.1,
                (i as f64 * 0.5).cos() * 0.1,
                i as f64 * 0.002,
            ]
        })
        .collect();
    let y: Vec<[f64; 3]> = (0..60)
        .map(|i| {
            [
                (i as f64 * 0.2).cos(),
                (i as f64 * 0.9).sin(),
                0.05 * (i % 3) as f64,
            ]
        })
        .collect();
    let xt = apply(&truth, &x);
    let f: Vec<[f64; 3]> = x
        .iter()
        .zip(&xt)
        .map(|(a, b)| [b[0] - a[0], b[1] - a[1], b[2] - a[2]])
        .collect();
    let yt = apply(&truth.inverse(), &y);
    let g: Vec<[f64; 3]> = y
        .iter()
        .zip(&yt)
        .map(|(a, b)| [b[0] - a[0], b[1] - a[1], b[2] - a[2]])
        .collect();
    let wa: Vec<f64> = (0..40).map(|i| 1.0 + (i % 5) as f64).collect();
    let wb: Vec<f64> = (0..60).map(|i| 0.5 + (i % 7) as f64).collect();
    let est = two_way_procrustes(&x, &f, &wa, &y, &g, &wb).unwrap();
    assert!(translation_error(&est, &truth) < 1e-9);
    assert!(rotation_error(&est, &truth) < 1e-9);
    // Zero flows everywhere mean "stay": identity.
    let zx = vec![[0.0; 3]; 40];
    let zy = vec![[0.0; 3]; 60];
    let id = two_way_procrustes(&x, &zx, &wa, &y, &zy, &wb).unwrap();
    assert!(translation_error(&id, &Isometry3::identity()) < 1e-12);
    assert!(two_way_procrustes(&x, &f[..3], &wa, &y, &g, &wb).is_err());
    assert!(two_way_procrustes(&x, &f, &vec![0.0; 40], &y, &g, &wb).is_err());
}
