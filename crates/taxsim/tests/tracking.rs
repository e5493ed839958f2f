//! Arm motors under the anchors' sinusoid reference (`taxsim::tracking`).
use taxsim::scene::table;
use taxsim::tracking::max_tracking_error;
use taxsim::PhysicsSettings;

/// Joint 1 carries the whole arm, and its motor is coupled to the other six through the mass
/// matrix: one Gauss-Seidel sweep leaves it 2.0 mrad behind, 8 sweeps converge it to 0.41 mrad
/// (the other joints 0.2 mrad at most either way). The sim is deterministic, so these are the
/// values every run gives on one machine; one sweep gave the same 2.0 mrad on the Intel Xeon and
/// the AMD EPYC machines of this class. The bounds leave 20% for other CPUs' rounding.
#[test]
fn converged_motors_track_every_joint_within_half_a_milliradian() {
    let one = max_tracking_error(&[table()], PhysicsSettings::default(), 4800, 960).unwrap();
    let converged = PhysicsSettings {
        pgs_iterations: 8,
        ..PhysicsSettings::default()
    };
    let eight = max_tracking_error(&[table()], converged, 4800, 960).unwrap();
    assert!(one[0] > 1.6e-3, "one sweep, joint 1: {one:?}");
    for (j, e) in eight.iter().enumerate() {
        assert!(*e < 0.5e-3, "8 sweeps, joint {}: {eight:?}", j + 1);
    }
}
