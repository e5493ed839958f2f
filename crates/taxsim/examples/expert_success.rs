//! Runs the expert of each task on seeds 0..N and reports success, keyframe counts and time.
//! `cargo run -p taxsim --release --example expert_success -- [N] [task ...]`

use std::collections::BTreeMap;
use std::time::Instant;

use taxpose_core::KeyframeParams;
use taxsim::{run_expert, tasks, Env, EnvConfig};

fn main() {
    let mut args = std::env::args().skip(1);
    let n: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(20);
    let mut names: Vec<String> = args.collect();
    if names.is_empty() {
        names = tasks::names().iter().map(|s| s.to_string()).collect();
    }
    for name in names {
        let mut env = Env::new(&name, EnvConfig::default()).expect("task");
        let mut ok = 0;
        let mut seeds_by_count: BTreeMap<usize, Vec<u64>> = BTreeMap::new();
        let mut failures = Vec::new();
        let t0 = Instant::now();
        let mut frames = 0;
        for seed in 0..n {
            match run_expert(&mut env, seed) {
                Ok(ep) => {
                    frames += ep.frames.len();
                    let k = ep.keyframes(&KeyframeParams::default()).unwrap().len();
                    seeds_by_count.entry(k).or_default().push(seed);
                    if ep.success {
                        ok += 1;
                    } else {
                        failures.push(format!("seed {seed}: not successful"));
                    }
                }
                Err(e) => failures.push(format!("seed {seed}: {e}")),
            }
        }
        let dt = t0.elapsed().as_secs_f64();
        let counts: BTreeMap<usize, usize> =
            seeds_by_count.iter().map(|(k, s)| (*k, s.len())).collect();
        println!(
            "{name}: {ok}/{n} successful, keyframe counts {counts:?}, {:.3} s per demo, {:.0} frames per demo",
            dt / n as f64,
            frames as f64 / n as f64
        );
        // Seeds whose keyframe count is not the most common one, to look at with dump_episode.
        let modal = counts.iter().max_by_key(|(_, c)| **c).map(|(k, _)| *k);
        for (k, seeds) in seeds_by_count.iter().filter(|(k, _)| Some(**k) != modal) {
            println!("  {k} keyframes: seeds {seeds:?}");
        }
        for f in failures.iter().take(20) {
            println!("  {f}");
        }
    }
}
