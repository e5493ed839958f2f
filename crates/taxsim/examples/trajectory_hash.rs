//! Prints a hash of each expert demo's control and state trajectory (joint positions, finger
//! positions, frame times, object poses, actions), to check that a change leaves them
//! bit-identical. `cargo run -p taxsim --release --example trajectory_hash -- [N] [task ...]`

use std::hash::{DefaultHasher, Hash, Hasher};

use taxsim::{run_expert, tasks, Env, EnvConfig};

fn main() {
    let mut args = std::env::args().skip(1);
    let n: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(20);
    let mut names: Vec<String> = args.collect();
    if names.is_empty() {
        names = tasks::names().iter().map(|s| s.to_string()).collect();
    }
    // Rendering does not feed back into physics; the smallest useful images keep this fast.
    let config = EnvConfig {
        image_size: 16,
        cameras: vec!["front".into()],
        ..EnvConfig::default()
    };
    for name in names {
        let mut env = Env::new(&name, config.clone()).expect("task");
        for seed in 0..n {
            let mut h = DefaultHasher::new();
            let line = match run_expert(&mut env, seed) {
                Ok(ep) => {
                    for f in &ep.frames {
                        f.time.to_bits().hash(&mut h);
                        f.joint_positions.map(f64::to_bits).hash(&mut h);
                        f.finger_positions.map(f64::to_bits).hash(&mut h);
                        f.gripper_open.hash(&mut h);
                        for o in &f.object_poses {
                            o.name.hash(&mut h);
                            o.pose.translation.vector.map(f64::to_bits).hash(&mut h);
                            o.pose.rotation.coords.map(f64::to_bits).hash(&mut h);
                        }
                    }
                    for a in &ep.actions {
                        a.frame.hash(&mut h);
                        a.pose.translation.vector.map(f64::to_bits).hash(&mut h);
                        a.pose.rotation.coords.map(f64::to_bits).hash(&mut h);
                        a.gripper_open.hash(&mut h);
                        a.ignore_collisions.hash(&mut h);
                    }
                    format!(
                        "{} frames {} success {} hash {:016x}",
                        ep.frames.len(),
                        ep.actions.len(),
                        ep.success,
                        h.finish()
                    )
                }
                Err(e) => format!("error {e}"),
            };
            println!("{name} {seed} {line}");
        }
    }
}
