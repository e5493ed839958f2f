//! MCAP episode log: round trip, determinism, summaries and errors on bad files.

use taxpose_core::episode_log::{
    read_episode, read_episode_bytes, summarize, summarize_bytes, synthetic_episode, write_episode,
    write_episode_bytes, ObservationFrames, WriteOptions,
};
use taxpose_core::{keyframe_samples, ActionPlacement, CoreError, KeyframeParams};

fn bytes_of(seed: u64) -> Vec<u8> {
    write_episode_bytes(&synthetic_episode(seed), &WriteOptions::default()).unwrap()
}

#[test]
fn round_trip_is_exact() {
    let ep = synthetic_episode(7);
    assert!(ep.frames.iter().filter(|f| f.observation.is_some()).count() >= 3);
    let bytes = write_episode_bytes(&ep, &WriteOptions::default()).unwrap();
    let back = read_episode_bytes(&bytes).unwrap();
    assert_eq!(back, ep);
    // bit-exact, not just ==
    for (a, b) in ep.frames.iter().zip(&back.frames) {
        for (x, y) in a.joint_velocities.iter().zip(&b.joint_velocities) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
        let (qa, qb) = (
            a.gripper_pose.rotation.coords,
            b.gripper_pose.rotation.coords,
        );
        for k in 0..4 {
            assert_eq!(qa[k].to_bits(), qb[k].to_bits());
        }
    }
}

#[test]
fn non_finite_and_odd_values_survive() {
    let mut ep = synthetic_episode(1);
    ep.frames[2].joint_velocities[3] = f64::NAN;
    ep.frames[2].joint_positions[0] = -0.0;
    ep.frames[3].time = f64::INFINITY;
    ep.task = "täsk \"quoted\"\n".into();
    ep.seed = u64::MAX;
    let back =
        read_episode_bytes(&write_episode_bytes(&ep, &WriteOptions::default()).unwrap()).unwrap();
    assert!(back.frames[2].joint_velocities[3].is_nan());
    assert_eq!(
        back.frames[2].joint_positions[0].to_bits(),
        (-0.0f64).to_bits()
    );
    assert_eq!(back.frames[3].time, f64::INFINITY);
    assert_eq!(back.task, ep.task);
    assert_eq!(back.seed, u64::MAX);
}

#[test]
fn writing_is_deterministic() {
    assert_eq!(bytes_of(3), bytes_of(3));
    assert_ne!(bytes_of(3), bytes_of(4));
}

#[test]
fn file_round_trip_and_training_samples() {
    let dir = std::env::temp_dir().join(format!("taxpose-log-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ep.mcap");
    let ep = synthetic_episode(11);
    write_episode(&ep, &path, &WriteOptions::default()).unwrap();
    let back = read_episode(&path).unwrap();
    assert_eq!(back, ep);
    let kf = back.keyframes(&KeyframeParams::default()).unwrap();
    assert_eq!(Some(kf.clone()), back.recorded_keyframes());
    let a = keyframe_samples(&ep, &kf, ActionPlacement::Observed).unwrap();
    let b = keyframe_samples(&back, &kf, ActionPlacement::Observed).unwrap();
    assert_eq!(a, b);
    assert_eq!(b.len(), 2);

    let s = summarize(&path).unwrap();
    assert_eq!(s.task, "synthetic_pick");
    assert_eq!(s.seed, 11);
    assert_eq!(s.frames, ep.frames.len());
    assert_eq!(s.keyframes, kf);
    assert!(s.success);
    assert_eq!(s.bytes, std::fs::metadata(&path).unwrap().len());
    let find = |t: &str| s.channels.iter().find(|c| c.0 == t).cloned().unwrap();
    assert_eq!(find("/points").1, "foxglove.PointCloud");
    assert_eq!(find("/tf").1, "foxglove.FrameTransforms");
    assert_eq!(find("/scene").1, "foxglove.SceneUpdate");
    assert_eq!(find("/camera/front/rgb").1, "foxglove.RawImage");
    assert_eq!(
        find("/camera/front/calibration").1,
        "foxglove.CameraCalibration"
    );
    assert_eq!(find("/taxsim/frame").2, ep.frames.len() as u64);
    assert_eq!(find("/points").2, (kf.len() + 1) as u64);
    eprintln!(
        "synthetic episode: {} bytes; channels {:?}",
        s.bytes, s.channels
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn observation_filters() {
    let mut ep = synthetic_episode(5);
    // an observation at a non-keyframe frame is dropped by the Keyframes filter
    ep.frames[1].observation = ep.frames[0].observation.clone();
    let opts = WriteOptions {
        observations: ObservationFrames::Keyframes,
        images: false,
        compression_level: None,
        ..Default::default()
    };
    let back = read_episode_bytes(&write_episode_bytes(&ep, &opts).unwrap()).unwrap();
    assert!(back.frames[1].observation.is_none());
    let obs0 = back.frames[0].observation.as_ref().unwrap();
    assert!(obs0.images.is_empty());
    assert_eq!(obs0.cloud, ep.frames[0].observation.as_ref().unwrap().cloud);
    let none = WriteOptions {
        observations: ObservationFrames::None,
        ..Default::default()
    };
    let back = read_episode_bytes(&write_episode_bytes(&ep, &none).unwrap()).unwrap();
    assert!(back.frames.iter().all(|f| f.observation.is_none()));
    assert_eq!(back.actions, ep.actions);
}

fn log_message(r: Result<impl std::fmt::Debug, CoreError>) -> String {
    match r {
        Err(CoreError::Log(m)) => m,
        other => panic!("expected a log error, got {other:?}"),
    }
}

#[test]
fn truncated_files_are_errors() {
    let bytes = bytes_of(2);
    for cut in [
        0,
        1,
        8,
        30,
        bytes.len() / 3,
        bytes.len() / 2,
        bytes.len() - 9,
        bytes.len() - 1,
    ] {
        let m = log_message(read_episode_bytes(&bytes[..cut]));
        assert!(!m.is_empty());
        assert!(
            summarize_bytes(&bytes[..cut]).is_err(),
            "summary of {cut} bytes"
        );
    }
    let m = log_message(read_episode_bytes(&bytes[..bytes.len() / 2]));
    assert!(m.contains("MCAP"), "{m}");
}

#[test]
fn random_and_corrupted_bytes_are_errors() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    for n in [0usize, 10, 100, 10_000] {
        let junk: Vec<u8> = (0..n).map(|_| rng.random()).collect();
        assert!(!log_message(read_episode_bytes(&junk)).is_empty());
        assert!(summarize_bytes(&junk).is_err());
    }
    let good = bytes_of(9);
    for _ in 0..300 {
        let mut b = good.clone();
        for _ in 0..rng.random_range(1..8) {
            let i = rng.random_range(0..b.len());
            b[i] = rng.random();
        }
        // must not panic; corruption inside compressed chunks is caught by the CRCs
        let _ = read_episode_bytes(&b);
        let _ = summarize_bytes(&b);
    }
}

#[test]
fn foreign_mcap_is_an_error() {
    let mut w = mcap::Writer::new(std::io::Cursor::new(Vec::new())).unwrap();
    let ch = w
        .add_channel(0, "/chatter", "json", &Default::default())
        .unwrap();
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 0,
            log_time: 0,
            publish_time: 0,
        },
        b"{}",
    )
    .unwrap();
    w.finish().unwrap();
    let bytes = w.into_inner().into_inner();
    let m = log_message(read_episode_bytes(&bytes));
    assert!(m.contains("not a taxsim episode"), "{m}");
    assert!(log_message(summarize_bytes(&bytes)).contains("not a taxsim episode"));
}

#[test]
fn missing_file_is_not_found() {
    assert!(matches!(
        read_episode("/nonexistent/ep.mcap"),
        Err(CoreError::NotFound(_))
    ));
    assert!(matches!(
        summarize("/nonexistent/ep.mcap"),
        Err(CoreError::NotFound(_))
    ));
}

#[test]
fn bad_images_are_refused_at_write() {
    let mut ep = synthetic_episode(0);
    ep.frames[0].observation.as_mut().unwrap().images[0]
        .depth
        .pop();
    let e = write_episode_bytes(&ep, &WriteOptions::default()).unwrap_err();
    assert!(e.to_string().contains("depth"), "{e}");
}

/// `TAXPOSE_LOG_DUMP=DIR cargo test --test log dump_seed_files` writes small episode files, e.g.
/// as the seed corpus of the fuzz target.
#[test]
fn dump_seed_files() {
    let Some(dir) = std::env::var_os("TAXPOSE_LOG_DUMP") else {
        return;
    };
    std::fs::create_dir_all(&dir).unwrap();
    let dir = std::path::PathBuf::from(dir);
    let mut small = synthetic_episode(0);
    small.frames.truncate(3);
    let plain = |o: ObservationFrames, images: bool| WriteOptions {
        compression_level: None,
        observations: o,
        images,
        ..Default::default()
    };
    for (name, ep, opts) in [
        ("zstd.mcap", synthetic_episode(1), WriteOptions::default()),
        (
            "plain_none.mcap",
            small.clone(),
            plain(ObservationFrames::None, false),
        ),
        (
            "plain_small.mcap",
            small,
            plain(ObservationFrames::All, true),
        ),
    ] {
        std::fs::write(dir.join(name), write_episode_bytes(&ep, &opts).unwrap()).unwrap();
    }
}
