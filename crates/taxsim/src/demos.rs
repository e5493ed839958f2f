//! Expert demonstrations in bulk: N successful demos of a task written as MCAP episode logs,
//! in parallel, sharded by seed.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use taxpose_core::episode_log::{write_episode, WriteOptions};

use crate::env::{run_expert, Env, EnvConfig};
use crate::error::{SimError, SimResult};

/// What to generate.
#[derive(Debug, Clone)]
pub struct DemoRequest {
    pub task: String,
    /// Successful demos to write (this shard's share when sharded).
    pub episodes: usize,
    pub seed: u64,
    pub out_dir: PathBuf,
    pub config: EnvConfig,
    pub write: WriteOptions,
    /// (index, count): shard `i` of `n` uses the seeds `seed + i + k n`.
    pub shard: (usize, usize),
    /// Worker threads (0 = rayon's default).
    pub jobs: usize,
}

/// What was written and what failed.
#[derive(Debug, Clone, Default)]
pub struct DemoReport {
    pub written: Vec<PathBuf>,
    /// Seeds whose expert demo failed, with the reason; each was replaced by the next seed.
    pub failed: Vec<(u64, String)>,
}

/// The file name of a demo.
pub fn demo_path(out_dir: &Path, task: &str, seed: u64) -> PathBuf {
    out_dir.join(format!("{task}_seed{seed:06}.mcap"))
}

/// Writes `req.episodes` successful expert demos. Seeds are tried in order; a failed seed is
/// reported and the next one is tried, so the written seeds depend only on the request, not on
/// scheduling. `progress` is called once per written demo.
pub fn generate_demos(
    req: &DemoRequest,
    progress: &(dyn Fn(usize) + Sync),
) -> SimResult<DemoReport> {
    let (shard, shards) = req.shard;
    if shards == 0 || shard >= shards {
        return Err(SimError::InvalidAction(format!(
            "shard {shard}/{shards} is out of range"
        )));
    }
    crate::tasks::by_name(&req.task)?;
    std::fs::create_dir_all(&req.out_dir)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(req.jobs)
        .build()
        .map_err(|e| SimError::Episode(format!("thread pool: {e}")))?;
    let seed_of = |k: u64| req.seed + shard as u64 + k * shards as u64;
    let done = AtomicUsize::new(0);
    let mut report = DemoReport::default();
    let mut next = 0u64;
    // Try a batch of candidate seeds at a time; keep successes in seed order.
    while report.written.len() < req.episodes {
        let missing = req.episodes - report.written.len();
        let batch: Vec<u64> = (next..next + missing as u64).map(seed_of).collect();
        next += missing as u64;
        let results: Vec<(u64, SimResult<PathBuf>)> = pool.install(|| {
            batch
                .par_iter()
                .map_init(
                    || Env::new(&req.task, req.config.clone()),
                    |env, &seed| {
                        let out = env
                            .as_mut()
                            .map_err(|e| SimError::Episode(e.to_string()))
                            .and_then(|env| {
                                let ep = run_expert(env, seed)?;
                                if !ep.success {
                                    return Err(SimError::Episode(
                                        "the expert did not solve the task".into(),
                                    ));
                                }
                                let path = demo_path(&req.out_dir, &req.task, seed);
                                write_episode(&ep, &path, &req.write)?;
                                progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                                Ok(path)
                            });
                        (seed, out)
                    },
                )
                .collect()
        });
        for (seed, r) in results {
            match r {
                Ok(p) => report.written.push(p),
                Err(e) => report.failed.push((seed, e.to_string())),
            }
        }
        if report.failed.len() > 10 * req.episodes.max(10) {
            return Err(SimError::Episode(format!(
                "gave up after {} failed expert demos; first failure: {}",
                report.failed.len(),
                report.failed[0].1
            )));
        }
    }
    report.written.sort();
    Ok(report)
}
