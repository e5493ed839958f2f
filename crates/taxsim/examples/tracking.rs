//! Joint tracking error of the sinusoid reference of the PyBullet/MuJoCo anchors, per joint.
//! `cargo run -p taxsim --release --example tracking -- [PGS_ITERATIONS] [--no-feedforward]`
//! (default: the default physics settings').
use taxsim::scene::table;
use taxsim::tracking::max_tracking_error;
use taxsim::PhysicsSettings;

fn main() {
    let mut settings = PhysicsSettings::default();
    for arg in std::env::args().skip(1) {
        if arg == "--no-feedforward" {
            settings.inertial_feedforward = false;
            continue;
        }
        match arg.parse() {
            Ok(n) => settings.pgs_iterations = n,
            Err(_) => {
                eprintln!("usage: tracking [PGS_ITERATIONS] [--no-feedforward], got {arg:?}");
                std::process::exit(2);
            }
        }
    }
    // 20 s of the reference; the first 4 s are a warm-up.
    let max = match max_tracking_error(&[table()], settings, 4800, 960) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("tracking: {e}");
            std::process::exit(1);
        }
    };
    println!(
        "Gauss-Seidel sweeps: {}, inertial feed-forward: {}",
        settings.pgs_iterations, settings.inertial_feedforward
    );
    println!(
        "max error per joint (mrad): {:?}",
        max.map(|e| (e * 1e6).round() / 1e3)
    );
}
