use std::collections::BTreeSet;

use nalgebra::{Isometry3, Vector3};
use taxpose_core::se3::{rotation_error, translation_error};
use taxpose_core::{
    keyframe_samples, keyframe_samples_with, ActionPlacement, BodyPose, CoreError, Episode, Frame,
    KeyframeParams, LabelInfo, LabelKind, Observation, PhaseSpec, PointCloud, SampleOptions,
    SplitLabels,
};

const TABLE: i32 = 0;
const LINK3: i32 = 1;
const FINGER: i32 = 2;
const CUBE: i32 = 3;
const DISTRACTOR: i32 = 4;

fn label(id: i32, name: &str, kind: LabelKind) -> LabelInfo {
    LabelInfo {
        id,
        name: name.into(),
        kind,
        graspable: id == CUBE,
    }
}

fn gripper_pose(i: usize) -> Isometry3<f64> {
    Isometry3::new(
        Vector3::new(
            0.3 + 0.01 * i as f64,
            -0.02 * i as f64,
            1.0 - 0.03 * i as f64,
        ),
        Vector3::z() * (0.05 * i as f64),
    )
}

/// One point per label, the gripper's point at the TCP so the teleport variant is checkable.
fn cloud_at(i: usize) -> PointCloud {
    let g = gripper_pose(i).translation.vector;
    PointCloud::new(
        vec![
            [0.0, 0.0, 0.75],
            [0.0, 0.1, 1.0],
            [g.x as f32, g.y as f32, g.z as f32],
            [0.4, 0.0, 0.78],
            [0.2, 0.2, 0.78],
        ],
        vec![
            [10, 10, 10],
            [20, 20, 20],
            [30, 30, 30],
            [255, 0, 0],
            [0, 0, 255],
        ],
        vec![TABLE, LINK3, FINGER, CUBE, DISTRACTOR],
    )
    .unwrap()
}

/// Ten frames; the arm moves except at frames 3, 6 and 9, and the gripper closes at frame 6.
fn episode() -> Episode {
    let frames = (0..10)
        .map(|i| Frame {
            time: i as f64 * 0.05,
            joint_positions: [0.0; 7],
            joint_velocities: if [3, 6, 9].contains(&i) {
                [0.0; 7]
            } else {
                [1.0; 7]
            },
            finger_positions: [0.04; 2],
            gripper_open: i < 6,
            gripper_pose: gripper_pose(i),
            object_poses: vec![BodyPose {
                name: "cube".into(),
                pose: Isometry3::identity(),
            }],
            link_poses: vec![],
            observation: [0, 3, 6].contains(&i).then(|| Observation {
                cloud: cloud_at(i),
                images: vec![],
            }),
        })
        .collect();
    Episode {
        task: "toy".into(),
        seed: 1,
        variation: 0,
        success: true,
        labels: vec![
            label(TABLE, "table", LabelKind::Background),
            label(LINK3, "panda_link3", LabelKind::RobotArm),
            label(FINGER, "panda_leftfinger", LabelKind::Gripper),
            label(CUBE, "cube", LabelKind::Object),
            label(DISTRACTOR, "distractor", LabelKind::Object),
        ],
        phases: vec![
            PhaseSpec::new("pregrasp", &[], true, false),
            PhaseSpec::new("grasp", &[], false, false),
            PhaseSpec::new("lift", &["cube"], false, true),
        ],
        frames,
        actions: vec![],
        ..Default::default()
    }
}

fn labels(c: &PointCloud) -> BTreeSet<i32> {
    c.labels.iter().copied().collect()
}

#[test]
fn extraction_yields_labels_and_cross_poses() {
    let ep = episode();
    let kf = [3, 6, 9];
    let s = keyframe_samples(&ep, &kf, ActionPlacement::Observed).unwrap();
    assert_eq!(s.len(), 3);
    assert_eq!(
        s.iter().map(|x| x.phase.as_str()).collect::<Vec<_>>(),
        ["pregrasp", "grasp", "lift"]
    );
    assert_eq!((s[0].start_frame, s[0].key_frame), (0, 3));
    assert_eq!((s[2].start_frame, s[2].key_frame), (6, 9));

    // Phase 0: the gripper is the action and is not in the anchor.
    assert_eq!(labels(&s[0].action), BTreeSet::from([FINGER]));
    assert_eq!(labels(&s[0].anchor), BTreeSet::from([CUBE, DISTRACTOR]));
    // Later phases keep the gripper in the anchor; background and arm links are always gone.
    assert_eq!(
        labels(&s[1].anchor),
        BTreeSet::from([FINGER, CUBE, DISTRACTOR])
    );
    // The lift phase moves the cube with the gripper.
    assert_eq!(labels(&s[2].action), BTreeSet::from([FINGER, CUBE]));

    for (k, x) in s.iter().enumerate() {
        let (h, h1) = (x.start_frame, x.key_frame);
        assert_eq!(x.phase_index, k);
        assert_eq!(x.t_action, gripper_pose(h));
        assert_eq!(x.t_next, gripper_pose(h1));
        let moved = x.t_star * gripper_pose(h);
        assert!(translation_error(&moved, &gripper_pose(h1)) < 1e-12);
        assert!(rotation_error(&moved, &gripper_pose(h1)) < 1e-9);
    }
}

#[test]
fn teleport_moves_the_action_to_the_keyframe_pose() {
    let ep = episode();
    let s = keyframe_samples(&ep, &[3, 6, 9], ActionPlacement::Teleport).unwrap();
    // The finger point sat at the TCP of the start frame, so it lands on the keyframe TCP.
    for x in &s {
        let i = x.action.labels.iter().position(|&l| l == FINGER).unwrap();
        let p = x.action.xyz[i];
        let want = gripper_pose(x.key_frame).translation.vector;
        assert!((p[0] as f64 - want.x).abs() < 1e-6 && (p[2] as f64 - want.z).abs() < 1e-6);
    }
}

#[test]
fn keyframes_of_the_toy_episode_match_its_stops() {
    let ep = episode();
    // Stops at 3 (open) and 6 is the gripper change; 9 is the last frame.
    assert_eq!(
        ep.keyframes(&KeyframeParams::default()).unwrap(),
        vec![3, 6, 9]
    );
}

#[test]
fn extraction_errors_are_clear() {
    let ep = episode();
    let err = keyframe_samples(&ep, &[3, 6], ActionPlacement::Observed).unwrap_err();
    assert!(err.to_string().contains("3 phases"), "{err}");
    let err = keyframe_samples(&ep, &[3, 6, 12], ActionPlacement::Observed).unwrap_err();
    assert!(matches!(err, CoreError::InvalidEpisode(_)));
    // Frame 4 has no observation.
    let err = keyframe_samples(&ep, &[4, 6, 9], ActionPlacement::Observed).unwrap_err();
    assert!(err.to_string().contains("frame 4"), "{err}");
    let mut bad = ep.clone();
    bad.phases[2].action_objects = vec!["mug".into()];
    let err = keyframe_samples(&bad, &[3, 6, 9], ActionPlacement::Observed).unwrap_err();
    assert!(err.to_string().contains("mug"), "{err}");
}

#[test]
fn gripper_only_and_the_label_map_split() {
    let ep = episode();
    let options = SampleOptions {
        gripper_only: true,
        ..SampleOptions::default()
    };
    let s = keyframe_samples_with(&ep, &[3, 6, 9], &options).unwrap();
    let full = keyframe_samples(&ep, &[3, 6, 9], ActionPlacement::Observed).unwrap();
    // The lift phase loses its cube; anchors and targets are untouched.
    assert_eq!(labels(&s[2].action), BTreeSet::from([FINGER]));
    for (a, b) in s.iter().zip(&full) {
        assert_eq!(a.anchor, b.anchor);
        assert_eq!(a.t_star, b.t_star);
    }

    // The split from the label map alone gives the same rows as the episode's samples.
    let split = SplitLabels::of_phase(&ep.labels, 2, &["cube".into()], false).unwrap();
    let cloud = cloud_at(6);
    let (action, anchor) = split.indices(&cloud.labels, "lift").unwrap();
    assert_eq!(cloud.take(&action).unwrap(), full[2].action);
    assert_eq!(cloud.take(&anchor).unwrap(), full[2].anchor);
    let err = split.indices(&[TABLE, LINK3], "lift").unwrap_err();
    assert!(err.to_string().contains("action cloud is empty"), "{err}");
    let no_gripper: Vec<LabelInfo> = ep
        .labels
        .iter()
        .filter(|l| l.kind != LabelKind::Gripper)
        .cloned()
        .collect();
    assert!(SplitLabels::of_phase(&no_gripper, 0, &[], false).is_err());
}
