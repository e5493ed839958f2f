use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use planner::ik::IkOptions;
use planner::robot::HOME;
use taxsim::scene::{cuboid, table, BodyKind, ObjectSpec, Part, TABLE_TOP_Z};
use taxsim::{PhysicsSettings, Sim};

fn block(name: &str, x: f64, y: f64, z: f64) -> ObjectSpec {
    ObjectSpec::new(
        name,
        BodyKind::Dynamic { mass: 0.125 },
        vec![Part::at_origin(cuboid(0.05, 0.05, 0.05))],
        Isometry3::translation(x, y, z),
        [1.0, 0.0, 0.0],
    )
    .graspable()
}

fn top_down(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    // TCP z axis pointing down (approach), fingers along world y.
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

#[test]
fn motors_hold_the_home_pose_and_fk_matches_physics() {
    let mut sim = Sim::new(&[table()], &HOME, PhysicsSettings::default()).unwrap();
    for _ in 0..240 {
        sim.step();
    }
    let q = sim.joint_positions();
    for i in 0..7 {
        assert!(
            (q[i] - HOME[i]).abs() < 1e-3,
            "joint {i}: {} vs {}",
            q[i],
            HOME[i]
        );
    }
    // The physics hand body and the f64 FK of the measured joints agree.
    let fk_hand = sim.panda.fk_hand(&q);
    let phys_hand = sim.hand_pose();
    assert!((fk_hand.translation.vector - phys_hand.translation.vector).norm() < 1e-4);
    assert!(fk_hand.rotation.angle_to(&phys_hand.rotation) < 1e-3);
}

#[test]
fn a_dropped_block_comes_to_rest_on_the_table() {
    let mut sim = Sim::new(
        &[table(), block("cube", 0.3, 0.2, TABLE_TOP_Z + 0.2)],
        &HOME,
        PhysicsSettings::default(),
    )
    .unwrap();
    for _ in 0..480 {
        sim.step();
    }
    let p = sim.object_pose("cube").unwrap();
    assert!(
        (p.translation.z - (TABLE_TOP_Z + 0.025)).abs() < 2e-3,
        "z = {}",
        p.translation.z
    );
    let v = sim.physics.bodies[sim.object("cube").unwrap().body].linvel();
    assert!(v.length() < 1e-2);
}

/// Tracks a straight joint-space move to `q` over `steps` physics steps.
fn move_to(sim: &mut Sim, q: &[f64; 7], steps: usize) {
    let q0 = sim.joint_positions();
    let dt = sim.settings.dt;
    for s in 0..steps {
        // smoothstep timing so the move starts and ends at rest
        let t = s as f64 / steps as f64;
        let a = t * t * (3.0 - 2.0 * t);
        let da = 6.0 * t * (1.0 - t) / (steps as f64 * dt);
        let qr: [f64; 7] = std::array::from_fn(|i| q0[i] + a * (q[i] - q0[i]));
        let qd: [f64; 7] = std::array::from_fn(|i| da * (q[i] - q0[i]));
        sim.set_arm_targets(&qr, &qd);
        sim.step();
    }
    sim.set_arm_targets(q, &[0.0; 7]);
    for _ in 0..60 {
        sim.step();
    }
}

#[test]
fn a_grasped_block_follows_the_hand_and_falls_when_released() {
    let (bx, by) = (0.35, 0.0);
    let bz = TABLE_TOP_Z + 0.025;
    let mut sim = Sim::new(
        &[table(), block("cube", bx, by, bz)],
        &HOME,
        PhysicsSettings::default(),
    )
    .unwrap();
    for _ in 0..60 {
        sim.step();
    }
    let opts = IkOptions::default();
    let above = sim
        .panda
        .ik(&top_down(bx, by, bz + 0.1), Some(&HOME), 0, &opts)
        .unwrap();
    let at = sim
        .panda
        .ik(&top_down(bx, by, bz), Some(&above), 0, &opts)
        .unwrap();
    move_to(&mut sim, &above, 480);
    move_to(&mut sim, &at, 240);
    assert!(
        sim.objects_between_fingers().len() == 1,
        "block must be between the fingers"
    );
    sim.command_fingers(0.0);
    for _ in 0..120 {
        sim.step();
    }
    // The fingers stall on the 5 cm block.
    let f = sim.finger_positions();
    assert!(
        (f[0] - 0.025).abs() < 2e-3 && (f[1] - 0.025).abs() < 2e-3,
        "fingers {f:?}"
    );
    assert_eq!(sim.grasp().as_deref(), Some("cube"));
    let rel0 = sim.hand_pose().inverse() * sim.object_pose("cube").unwrap();
    let lifted = sim
        .panda
        .ik(&top_down(bx, by, bz + 0.2), Some(&at), 0, &opts)
        .unwrap();
    move_to(&mut sim, &lifted, 360);
    let p = sim.object_pose("cube").unwrap();
    assert!(
        p.translation.z > bz + 0.18,
        "block lifted to {}",
        p.translation.z
    );
    let rel1 = sim.hand_pose().inverse() * p;
    assert!((rel1.translation.vector - rel0.translation.vector).norm() < 1e-4);
    assert_eq!(sim.release().as_deref(), Some("cube"));
    sim.command_fingers(0.04);
    for _ in 0..480 {
        sim.step();
    }
    let p = sim.object_pose("cube").unwrap();
    assert!(
        (p.translation.z - bz).abs() < 3e-3,
        "block fell back to the table: z = {}",
        p.translation.z
    );
}

/// The fingers' bodies in the hand's frame.
fn fingers_in_hand(sim: &Sim) -> [Vector3<f64>; 2] {
    let hand = sim.hand_pose();
    let poses = sim.link_poses();
    ["panda_leftfinger", "panda_rightfinger"].map(|name| {
        let p = poses.iter().find(|b| b.name == name).unwrap().pose;
        (hand.inverse() * p).translation.vector
    })
}

fn robot_dofs(sim: &Sim) -> usize {
    sim.physics
        .multibody_joints
        .get(sim.robot.arm[0])
        .unwrap()
        .0
        .ndofs()
}

#[test]
fn resting_fingers_are_welded_and_travel_as_before_when_commanded() {
    let welding = PhysicsSettings::default();
    let plain = PhysicsSettings {
        weld_resting_fingers: false,
        ..welding
    };
    let mut sims = [welding, plain].map(|s| Sim::new(&[table()], &HOME, s).unwrap());
    for sim in &mut sims {
        sim.step();
    }
    assert!(sims[0].fingers_welded() && !sims[1].fingers_welded());
    assert_eq!((robot_dofs(&sims[0]), robot_dofs(&sims[1])), (7, 9));
    let f = sims[0].finger_positions();
    assert!(
        f.iter().all(|f| (f - 0.04).abs() < 1e-6),
        "open fingers at {f:?}"
    );

    // Closing frees the fingers at once; both worlds move them alike, and once closed the
    // welding one welds them again where they stopped.
    for sim in &mut sims {
        sim.command_fingers(0.0);
        sim.step();
    }
    assert!(!sims[0].fingers_welded());
    assert_eq!(robot_dofs(&sims[0]), 9);
    for step in 0..240 {
        let [a, b] = [fingers_in_hand(&sims[0]), fingers_in_hand(&sims[1])];
        for i in 0..2 {
            assert!(
                (a[i] - b[i]).norm() < 1e-4,
                "step {step}, finger {i}: {:?} welding, {:?} not",
                a[i],
                b[i]
            );
        }
        let before = sims[0].snapshot();
        let was_welded = sims[0].fingers_welded();
        for sim in &mut sims {
            sim.step();
        }
        if !was_welded && sims[0].fingers_welded() {
            // The weld moves the fingers' colliders onto the hand where they were.
            let after = sims[0].snapshot();
            for (a, b) in before.items.iter().zip(&after.items) {
                assert!((a.pose.translation - b.pose.translation).length() < 1e-5);
            }
        }
    }
    assert!(sims[0].fingers_welded());
    let f = sims[0].finger_positions();
    assert!(f.iter().all(|f| f.abs() < 1e-3), "closed fingers at {f:?}");
    // Welded, the fingers stay where they were welded while the arm holds its pose.
    let welded = fingers_in_hand(&sims[0]);
    for _ in 0..60 {
        sims[0].step();
    }
    let later = fingers_in_hand(&sims[0]);
    assert!((0..2).all(|i| (later[i] - welded[i]).norm() < 1e-5));
    assert_eq!(sims[0].finger_velocities(), [0.0, 0.0]);
    // The episode's scene geometry still gives the fingers' shapes in their own frames.
    let frames = |sim: &Sim| -> Vec<(String, [f64; 3])> {
        taxsim::env::scene_shapes(sim)
            .into_iter()
            .filter(|s| s.frame.contains("finger"))
            .map(|s| (s.frame, s.pose.translation.vector.into()))
            .collect()
    };
    let (a, b) = (frames(&sims[0]), frames(&sims[1]));
    assert!(!a.is_empty() && a.len() == b.len());
    for ((fa, pa), (fb, pb)) in a.iter().zip(&b) {
        assert_eq!(fa, fb);
        assert!(
            (0..3).all(|k| (pa[k] - pb[k]).abs() < 1e-6),
            "{fa}: {pa:?} vs {pb:?}"
        );
    }
}
