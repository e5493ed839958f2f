//! Arm motors under the anchors' sinusoid reference (`taxsim::tracking`).
use taxsim::scene::table;
use taxsim::tracking::max_tracking_error;
use taxsim::PhysicsSettings;

/// Joint 1 carries the whole arm, and its motor is coupled to the other six through the mass
/// matrix. Without the inertial feed-forward one Gauss-Seidel sweep leaves it 2.016 mrad behind
/// (the other joints 0.29 mrad at most); with it, the default, every joint is within 0.048 mrad.
/// The sim is deterministic, so these are the values every run gives on one machine (both were
/// measured on the Intel Xeon of this class; without feed-forward the AMD EPYC gave the same
/// 2.0 mrad). The 0.5 mrad bound is 10x the measured error, for other CPUs' rounding; 1.6 mrad
/// leaves joint 1's lag without the feed-forward 20%.
#[test]
fn default_motors_track_every_joint_within_half_a_milliradian() {
    let ours = max_tracking_error(&[table()], PhysicsSettings::default(), 4800, 960).unwrap();
    for (j, e) in ours.iter().enumerate() {
        assert!(*e < 0.5e-3, "default settings, joint {}: {ours:?}", j + 1);
    }
    let no_feedforward = PhysicsSettings {
        inertial_feedforward: false,
        ..PhysicsSettings::default()
    };
    let without = max_tracking_error(&[table()], no_feedforward, 4800, 960).unwrap();
    assert!(
        without[0] > 1.6e-3,
        "without feed-forward, joint 1: {without:?}"
    );
}
