//! FK against an independent modified-DH derivation and hand-computed poses; IK
//! round trips.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use nalgebra::{Isometry3, Matrix4, Vector3};
use planner::ik::IkOptions;
use planner::robot::{Panda, PandaFrame, DOF, FRAME_NAMES};
use planner::urdf::RobotModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Franka's published modified (Craig) DH table: (a_{i-1}, d_i, alpha_{i-1}).
const DH: [(f64, f64, f64); 8] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -FRAC_PI_2),
    (0.0, 0.316, FRAC_PI_2),
    (0.0825, 0.0, FRAC_PI_2),
    (-0.0825, 0.384, -FRAC_PI_2),
    (0.0, 0.0, FRAC_PI_2),
    (0.088, 0.0, FRAC_PI_2),
    (0.0, 0.107, 0.0),
];

fn dh(a: f64, d: f64, alpha: f64, theta: f64) -> Matrix4<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (st, ct) = theta.sin_cos();
    Matrix4::new(
        ct,
        -st,
        0.0,
        a,
        st * ca,
        ct * ca,
        -sa,
        -d * sa,
        st * sa,
        ct * sa,
        ca,
        d * ca,
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// Link frames 1..=8 and the TCP from the DH table.
fn dh_frames(q: &[f64; 7]) -> Vec<Matrix4<f64>> {
    let mut t = Matrix4::identity();
    let mut out = vec![t];
    for (i, &(a, d, al)) in DH.iter().enumerate() {
        let th = if i < 7 { q[i] } else { 0.0 };
        t *= dh(a, d, al, th);
        out.push(t);
    }
    let hand = t * dh(0.0, 0.0, 0.0, -FRAC_PI_4);
    let mut tcp = hand;
    tcp *= Matrix4::new_translation(&Vector3::new(0.0, 0.0, 0.1034));
    out.push(hand);
    out.push(tcp);
    out
}

fn close(a: &Isometry3<f64>, b: &Matrix4<f64>, tol: f64) -> bool {
    (a.to_homogeneous() - b).abs().max() < tol
}

#[test]
fn zero_configuration_matches_hand_computation() {
    let p = Panda::new();
    let f = p.fk_all(&[0.0; DOF], 0.04);
    let pos = |fr: PandaFrame| f[fr as usize].translation.vector;
    // Straight up: joint offsets add along z, the two 0.0825 offsets cancel, the 0.088
    // offset stays, and the flange points down by 0.107.
    assert!((pos(PandaFrame::Link1) - Vector3::new(0.0, 0.0, 0.333)).norm() < 1e-12);
    assert!((pos(PandaFrame::Link3) - Vector3::new(0.0, 0.0, 0.649)).norm() < 1e-12);
    assert!((pos(PandaFrame::Link4) - Vector3::new(0.0825, 0.0, 0.649)).norm() < 1e-12);
    assert!((pos(PandaFrame::Link5) - Vector3::new(0.0, 0.0, 1.033)).norm() < 1e-12);
    assert!((pos(PandaFrame::Link7) - Vector3::new(0.088, 0.0, 1.033)).norm() < 1e-12);
    assert!((pos(PandaFrame::Link8) - Vector3::new(0.088, 0.0, 0.926)).norm() < 1e-12);
    assert!((pos(PandaFrame::Tcp) - Vector3::new(0.088, 0.0, 0.8226)).norm() < 1e-12);
    // Hand z points down; fingers sit 0.0584 below the flange, 0.04 to either side
    // along the hand y axis, which is rotated by -pi/4 from link8's.
    let hz = f[PandaFrame::Hand as usize].rotation * Vector3::z();
    assert!((hz - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    let l = pos(PandaFrame::LeftFinger);
    let r = pos(PandaFrame::RightFinger);
    assert!(((l + r) * 0.5 - Vector3::new(0.088, 0.0, 0.926 - 0.0584)).norm() < 1e-12);
    assert!(((l - r).norm() - 0.08).abs() < 1e-12);
}

#[test]
fn hand_checked_configurations() {
    let p = Panda::new();
    // Joint 1 at +90 degrees turns the arm about world z: TCP x -> y.
    let t = p.fk_tcp(&[FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!((t.translation.vector - Vector3::new(0.0, 0.088, 0.8226)).norm() < 1e-12);
    // Elbow at -90 degrees with the rest straight: the forearm points along +x.
    // Elbow at (0.0825, 0, 0.649); the forearm goes 0.384 along +x and its -0.0825
    // offset lifts the wrist to z = 0.7315; the 0.088 offset points down and the
    // flange + TCP (0.107 + 0.1034) point back along -x.
    let q = [0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0];
    let t = p.fk_tcp(&q);
    let expected = Vector3::new(0.0825 + 0.384 - 0.2104, 0.0, 0.649 + 0.0825 - 0.088);
    assert!(
        (t.translation.vector - expected).norm() < 1e-12,
        "{}",
        t.translation.vector
    );
    let d = dh_frames(&q);
    assert!(close(&t, &d[10], 1e-12));
}

#[test]
fn fk_matches_dh_table_on_random_configurations() {
    let p = Panda::new();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..200 {
        let q: [f64; 7] = std::array::from_fn(|i| {
            let (lo, hi) = p.joint_limits()[i];
            rng.random_range(lo..hi)
        });
        let f = p.fk_all(&q, 0.02);
        let d = dh_frames(&q);
        for k in 0..=8 {
            assert!(close(&f[k], &d[k], 1e-12), "frame {}", FRAME_NAMES[k]);
        }
        assert!(close(&f[PandaFrame::Hand as usize], &d[9], 1e-12));
        assert!(close(&f[PandaFrame::Tcp as usize], &d[10], 1e-12));
        assert!(close(&p.fk_tcp(&q), &d[10], 1e-12));
    }
}

#[test]
fn base_pose_offsets_everything() {
    let mut p = Panda::new();
    let q = p.home();
    let t0 = p.fk_tcp(&q);
    let base = Isometry3::translation(-0.268, 0.0, 0.752);
    p.set_base_pose(base);
    let t1 = p.fk_tcp(&q);
    assert!(
        ((base * t0).to_homogeneous() - t1.to_homogeneous())
            .abs()
            .max()
            < 1e-12
    );
    // RLBench reference: pure Franka FK of home with the 0.1034 TCP and the base at
    // RLBench's (-0.268, -0.0064, 0.750) gives (0.2826, -0.0064, 1.4514).
    p.set_base_pose(Isometry3::translation(-0.268, -0.0064, 0.75));
    let v = p.fk_tcp(&q).translation.vector;
    assert!(
        (v - Vector3::new(0.2826, -0.0064, 1.4514)).norm() < 2e-4,
        "{v}"
    );
}

#[test]
fn fk_of_ik_is_identity_on_200_seeded_reachable_poses() {
    let p = Panda::new();
    let opts = IkOptions::default();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for k in 0..200 {
        let q: [f64; 7] = std::array::from_fn(|i| {
            let (lo, hi) = p.joint_limits()[i];
            rng.random_range(lo..hi)
        });
        let target = p.fk_tcp(&q);
        let sol = p
            .ik(&target, Some(&p.home()), k, &opts)
            .expect("reachable by construction");
        assert!(p.within_limits(&sol, 1e-12));
        let t = p.fk_tcp(&sol);
        assert!((t.translation.vector - target.translation.vector).norm() < 1e-4);
        assert!(t.rotation.angle_to(&target.rotation) < 1e-3);
    }
}

#[test]
fn ik_many_is_sorted_by_distance_to_seed_and_deterministic() {
    let p = Panda::new();
    let target = p.fk_tcp(&[0.4, 0.3, -0.2, -2.0, 0.1, 2.2, 0.5]);
    let seed = p.home();
    let a = p
        .ik_many(&target, Some(&seed), 9, 6, &IkOptions::default())
        .expect("ik");
    let b = p
        .ik_many(&target, Some(&seed), 9, 6, &IkOptions::default())
        .expect("ik");
    assert_eq!(a, b);
    assert!(a.len() >= 2);
    let d = |q: &[f64; 7]| {
        q.iter()
            .zip(seed.iter())
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
    };
    for w in a.windows(2) {
        assert!(d(&w[0]) <= d(&w[1]));
    }
}

#[test]
fn model_exposes_dynamics_and_loads_from_file() {
    // Read at run time: the cargo target dir is shared between clones (scripts/env.sh), and a
    // binary reused from another clone would carry that clone's compile-time path.
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let path = std::path::Path::new(&dir).join("assets/panda.urdf");
    let m = RobotModel::from_urdf_file(&path).expect("file");
    assert_eq!(m, RobotModel::panda());
    for i in 1..=7 {
        let l = m.link(&format!("panda_link{i}")).expect("link");
        assert!(l.inertial.mass > 0.0);
        assert!(!l.collisions.is_empty());
        let j = m.joint(&format!("panda_joint{i}")).expect("joint");
        assert!(j.limits.expect("limits").effort > 0.0);
    }
    assert!(RobotModel::from_urdf_file("/nonexistent.urdf").is_err());
    // Link1's capsule must stay above the base plane (table mount).
    let l1 = m.link("panda_link1").expect("link1");
    let j1 = m.joint("panda_joint1").expect("j1");
    for c in &l1.collisions {
        if let planner::urdf::Geometry::Capsule { radius, length } = c.geometry {
            let bottom = j1.origin.translation.z + c.origin.translation.z - length / 2.0 - radius;
            assert!(bottom > 0.0, "link1 capsule reaches z = {bottom}");
        }
    }
}
