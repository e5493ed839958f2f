//! `taxsim`: list tasks, record expert demonstrations, replay and inspect episode logs.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use taxpose_core::log::{read_episode, summarize, WriteOptions};
use taxsim::demos::{generate_demos, DemoRequest};
use taxsim::png_export::export_image;
use taxsim::replay::replay;
use taxsim::{tasks, EnvConfig};

#[derive(Parser)]
#[command(
    name = "taxsim",
    version,
    about = "The taxpolicy Franka Panda task simulator"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the tasks with their phases.
    Tasks,
    /// Record N successful expert demonstrations of a task as MCAP episode logs.
    Demos {
        #[arg(long)]
        task: String,
        #[arg(long, default_value_t = 10)]
        episodes: usize,
        /// First seed; failed seeds are replaced by the next ones.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 128)]
        image_size: u32,
        /// This process's shard of the seeds, as i/n (shard i uses seeds seed + i + k n).
        #[arg(long, default_value = "0/1")]
        shard: String,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Do not store camera images, only the fused point clouds.
        #[arg(long)]
        no_images: bool,
    },
    /// Re-simulate a log from its seed and actions and compare every frame.
    Replay {
        file: PathBuf,
        /// Largest allowed joint (rad) or object position (m) divergence.
        #[arg(long, default_value_t = 1e-9)]
        tolerance: f64,
        /// Write the logged camera frames as PNG files into this directory.
        #[arg(long)]
        export_png: Option<PathBuf>,
    },
    /// Print an episode log's summary.
    Info { file: PathBuf },
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (a, b) = s
        .split_once('/')
        .ok_or_else(|| format!("--shard must look like i/n, got {s:?}"))?;
    let i: usize = a
        .trim()
        .parse()
        .map_err(|_| format!("bad shard index {a:?}"))?;
    let n: usize = b
        .trim()
        .parse()
        .map_err(|_| format!("bad shard count {b:?}"))?;
    if n == 0 || i >= n {
        return Err(format!("shard {i}/{n}: need 0 <= i < n"));
    }
    Ok((i, n))
}

fn run(cli: Cli) -> Result<ExitCode, String> {
    match cli.command {
        Command::Tasks => {
            for t in tasks::all() {
                println!("{:<38} {}", t.name(), t.description());
                for (i, p) in t.phases().iter().enumerate() {
                    let objs = if p.action_objects.is_empty() {
                        "gripper".to_owned()
                    } else {
                        format!("gripper + {}", p.action_objects.join(", "))
                    };
                    println!(
                        "    {i}. {:<10} action: {:<34} gripper {} after, {}",
                        p.name,
                        objs,
                        if p.gripper_open { "open" } else { "closed" },
                        if p.ignore_collisions {
                            "collisions ignored"
                        } else {
                            "collision-checked"
                        }
                    );
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Demos {
            task,
            episodes,
            seed,
            out,
            image_size,
            shard,
            jobs,
            no_images,
        } => {
            let shard = parse_shard(&shard)?;
            let config = EnvConfig {
                image_size,
                ..EnvConfig::default()
            };
            let req = DemoRequest {
                task: task.clone(),
                episodes,
                seed,
                out_dir: out.clone(),
                config,
                write: WriteOptions {
                    images: !no_images,
                    ..WriteOptions::default()
                },
                shard,
                jobs,
            };
            let bar = ProgressBar::new(episodes as u64);
            bar.set_style(
                ProgressStyle::with_template(
                    "{msg} [{bar:30}] {pos}/{len} demos, {elapsed} elapsed, eta {eta}",
                )
                .map_err(|e| e.to_string())?,
            );
            bar.set_message(task.clone());
            let t0 = Instant::now();
            let report =
                generate_demos(&req, &|n| bar.set_position(n as u64)).map_err(|e| e.to_string())?;
            bar.finish();
            let secs = t0.elapsed().as_secs_f64();
            let bytes: u64 = report
                .written
                .iter()
                .filter_map(|p| std::fs::metadata(p).ok())
                .map(|m| m.len())
                .sum();
            println!(
                "wrote {} demos of {task} to {} in {secs:.1} s ({:.1} demos/min, {:.2} MB per episode); {} expert demos failed and were replaced",
                report.written.len(),
                out.display(),
                report.written.len() as f64 / secs * 60.0,
                bytes as f64 / 1e6 / report.written.len().max(1) as f64,
                report.failed.len()
            );
            for (s, why) in &report.failed {
                println!("  seed {s}: {why}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay {
            file,
            tolerance,
            export_png,
        } => {
            let ep = read_episode(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            if let Some(dir) = &export_png {
                let mut n = 0;
                for (i, f) in ep.frames.iter().enumerate() {
                    for img in f.observation.iter().flat_map(|o| &o.images) {
                        export_image(img, dir, &format!("frame{i:04}_{}", img.camera))
                            .map_err(|e| e.to_string())?;
                        n += 1;
                    }
                }
                println!(
                    "wrote {n} camera frames (rgb, depth in mm, labels) to {}",
                    dir.display()
                );
            }
            let report = replay(&ep, EnvConfig::default(), tolerance).map_err(|e| e.to_string())?;
            println!(
                "{}: task {} seed {}: {} frames logged, {} replayed; max joint divergence {:.3e} rad, max object divergence {:.3e} m; success logged {} replayed {}",
                file.display(),
                ep.task,
                ep.seed,
                report.frames_logged,
                report.frames_replayed,
                report.max_joint_divergence,
                report.max_object_divergence,
                report.success_logged,
                report.success_replayed
            );
            if report.matches() {
                println!("replay matches the log");
                Ok(ExitCode::SUCCESS)
            } else {
                println!(
                    "replay MISMATCH (first at frame {:?})",
                    report.first_mismatch
                );
                Ok(ExitCode::from(1))
            }
        }
        Command::Info { file } => {
            let s = summarize(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            println!("{}", file.display());
            println!(
                "  task {} (variation {}), seed {}, taxsim {}",
                s.task, s.variation, s.seed, s.sim_version
            );
            println!(
                "  {} frames over {:.2} s of simulation, success {}",
                s.frames,
                (s.end_time_ns.saturating_sub(s.start_time_ns)) as f64 * 1e-9,
                s.success
            );
            println!("  keyframes {:?}", s.keyframes);
            println!("  {:.2} MB, channels:", s.bytes as f64 / 1e6);
            for (topic, schema, n) in &s.channels {
                println!("    {topic:<36} {schema:<28} {n} messages");
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("taxsim: error: {e}");
            ExitCode::from(2)
        }
    }
}
