//! Joint tracking error of the sinusoid reference of the PyBullet/MuJoCo anchors, per joint.
//! `cargo run -p taxsim --release --example tracking -- [PGS_ITERATIONS]` (default: the
//! default physics settings').
use taxsim::scene::table;
use taxsim::tracking::max_tracking_error;
use taxsim::PhysicsSettings;

fn main() {
    let mut settings = PhysicsSettings::default();
    if let Some(arg) = std::env::args().nth(1) {
        match arg.parse() {
            Ok(n) => settings.pgs_iterations = n,
            Err(_) => {
                eprintln!("usage: tracking [PGS_ITERATIONS], got {arg:?}");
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
    println!("Gauss-Seidel sweeps: {}", settings.pgs_iterations);
    println!(
        "max error per joint (mrad): {:?}",
        max.map(|e| (e * 1e4).round() / 10.0)
    );
}
