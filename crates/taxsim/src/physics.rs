//! Physics settings, from the measured probe in `reference/taxsim-spike-notes.md` (and our own
//! benchmarks): 240 Hz physics, one solver iteration, stiff acceleration-based motors with
//! velocity and inertial feed-forward, ideal gravity compensation of the arm, stiff contacts,
//! fingers welded to the hand while they rest and objects that sleep at rest.

/// Physics and actuation parameters of a simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicsSettings {
    /// Physics time step (s).
    pub dt: f64,
    /// Physics steps per recorded control frame (12 x 1/240 s = 20 Hz control, as RLBench).
    pub substeps: usize,
    pub solver_iterations: usize,
    /// Gauss-Seidel sweeps per solver iteration. The seven arm motors are coupled through the
    /// arm's mass matrix; without `inertial_feedforward` one sweep leaves joint 1, which carries
    /// the whole arm, lagging the reference by 2 mrad (8 sweeps: 0.4 mrad, 11-13% slower).
    pub pgs_iterations: usize,
    /// Feed the reference acceleration forward through the arm's mass matrix, with the
    /// velocity-dependent forces of the last step (`world::feedforward`): the motors correct only
    /// what it missed, and every joint tracks the anchors' sinusoid within 0.05 mrad at one sweep.
    pub inertial_feedforward: bool,
    /// Weld each finger to the hand while it rests at its command (`world::fingers`): the arm's
    /// multibody then has eight links and seven DOFs instead of ten and nine, and the physics
    /// benchmark's step takes 13.6-13.9 us instead of 19.1-19.3.
    pub weld_resting_fingers: bool,
    /// Let objects at rest sleep (rapier's islands): a sleeping object costs no contact or
    /// solver work until something touches it. Sprung bodies (push_button's plate) stay awake.
    /// The benchmark's three resting cubes: 13.6-13.9 us per step asleep, 15.2-15.4 awake.
    pub objects_sleep: bool,
    /// Acceleration-based joint motor gains (1/s^2, 1/s).
    pub motor_stiffness: f64,
    pub motor_damping: f64,
    /// Finger motor force limit (N), RLBench's value.
    pub finger_force: f64,
    /// Finger travel speed (m/s). Faster than RLBench's 0.2 m/s so that a full stroke spans at
    /// most two recorded frames; longer actuations would add spurious "stopped" keyframes.
    pub finger_speed: f64,
    /// Contact spring natural frequency (Hz); rapier's default (30 Hz) lets fingers sink ~4 mm.
    pub contact_frequency: f64,
    /// Speculative contact distance (m). rapier's default (2 cm) with warm-started impulses
    /// left phantom contacts that stopped closing fingers a centimetre short of a block.
    pub prediction_distance: f64,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        Self {
            dt: 1.0 / 240.0,
            substeps: 12,
            solver_iterations: 1,
            pgs_iterations: 1,
            inertial_feedforward: true,
            weld_resting_fingers: true,
            objects_sleep: true,
            motor_stiffness: 1e6,
            motor_damping: 2000.0,
            finger_force: 20.0,
            finger_speed: 0.4,
            contact_frequency: 300.0,
            prediction_distance: 0.002,
        }
    }
}

impl PhysicsSettings {
    /// Force-based finger motor gains (N/m, N s/m): saturates at `finger_force` beyond 1 cm of
    /// error, critically damped for a 15 g finger.
    pub fn finger_gains(&self) -> (f64, f64) {
        let k = self.finger_force / 0.01;
        (k, 2.0 * (k * 0.015f64).sqrt())
    }

    /// Control period (s) = one recorded frame.
    pub fn control_period(&self) -> f64 {
        self.dt * self.substeps as f64
    }
}
