//! Prints per-frame joint speed, gripper state and keyframes of one expert demo.
//! `cargo run -p taxsim --release --example dump_episode -- TASK SEED`
use taxpose_core::KeyframeParams;
use taxsim::{run_expert, Env, EnvConfig};

fn main() {
    let mut a = std::env::args().skip(1);
    let task = a.next().unwrap_or_else(|| "push_button".into());
    let seed: u64 = a.next().and_then(|s| s.parse().ok()).unwrap_or(0);
    let mut env = Env::new(&task, EnvConfig::default()).expect("task");
    let ep = run_expert(&mut env, seed).expect("expert");
    let kf = ep.keyframes(&KeyframeParams::default()).unwrap();
    for (i, f) in ep.frames.iter().enumerate() {
        let vmax = f
            .joint_velocities
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let p = f.gripper_pose.translation.vector;
        println!(
            "{i:4} vmax {vmax:7.4} open {} fingers {:.4} tcp ({:.3} {:.3} {:.3}){}",
            f.gripper_open as u8,
            f.finger_positions[0],
            p.x,
            p.y,
            p.z,
            if kf.contains(&i) { "  <- keyframe" } else { "" }
        );
    }
    for a in &ep.actions {
        println!(
            "action at frame {}: {:?}",
            a.frame, a.pose.translation.vector
        );
    }
    println!("success {} keyframes {kf:?}", ep.success);
}
