//! The `taxsim` command line: list tasks, record expert demonstrations, replay and inspect
//! episode logs.
//!
//! It lives in the library so that one build serves both the `taxsim` binary and the console
//! script of the Python wheel (`pytax._native.taxsim_main`). [`run`] prints clap's help and
//! errors itself and returns the exit code; it never exits the process.

use std::ffi::OsString;
use std::io::{self, IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use taxpose_core::episode_log::{read_episode, summarize, WriteOptions};
use taxpose_core::CoreError;
use thiserror::Error;

use crate::demos::{generate_demos, DemoRequest};
use crate::png_export::export_image;
use crate::replay::replay;
use crate::{tasks, EnvConfig, SimError};

/// Exit code of a run that failed with an error (bad arguments, unreadable file, ...).
pub const EXIT_ERROR: u8 = 2;
/// Exit code of `replay` when the re-simulation diverges from the log.
pub const EXIT_MISMATCH: u8 = 1;
/// Exit code when stdout is closed under us (`taxsim tasks | head -1`): the shell's code for a
/// writer killed by SIGPIPE, as a C tool would report it.
pub const EXIT_BROKEN_PIPE: u8 = 128 + 13;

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

/// Why a command failed.
#[derive(Debug, Error)]
pub enum CliError {
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("{path}: {source}")]
    File { path: PathBuf, source: CoreError },
    #[error("progress bar: {0}")]
    Progress(#[from] indicatif::style::TemplateError),
    #[error("writing the output: {0}")]
    Output(#[from] io::Error),
}

fn file_err(path: &Path) -> impl FnOnce(CoreError) -> CliError + '_ {
    move |source| CliError::File {
        path: path.to_owned(),
        source,
    }
}

/// Runs the command line `args` (the first item is the program name, as in `std::env::args_os`)
/// and returns the process exit code: 0 on success, 1 for a replay mismatch, 2 for errors
/// (clap's usage errors included), 141 when stdout was closed.
pub fn run<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            // Help and --version are "errors" that go to stdout with code 0.
            let _ = e.print();
            return u8::try_from(e.exit_code()).unwrap_or(EXIT_ERROR);
        }
    };
    let mut stdout = io::stdout();
    let result = execute(cli, &mut stdout).and_then(|code| {
        // The process may not exit through Rust's main (the Python console script), so
        // nothing else would flush a partial line.
        stdout.flush()?;
        Ok(code)
    });
    match result {
        Ok(code) => code,
        Err(CliError::Output(e)) if e.kind() == io::ErrorKind::BrokenPipe => EXIT_BROKEN_PIPE,
        Err(e) => {
            eprintln!("taxsim: error: {e}");
            EXIT_ERROR
        }
    }
}

fn parse_shard(s: &str) -> Result<(usize, usize), CliError> {
    let (a, b) = s
        .split_once('/')
        .ok_or_else(|| CliError::Usage(format!("--shard must look like i/n, got {s:?}")))?;
    let i: usize = a
        .trim()
        .parse()
        .map_err(|_| CliError::Usage(format!("bad shard index {a:?}")))?;
    let n: usize = b
        .trim()
        .parse()
        .map_err(|_| CliError::Usage(format!("bad shard count {b:?}")))?;
    if n == 0 || i >= n {
        return Err(CliError::Usage(format!("shard {i}/{n}: need 0 <= i < n")));
    }
    Ok((i, n))
}

fn execute(cli: Cli, out: &mut impl Write) -> Result<u8, CliError> {
    match cli.command {
        Command::Tasks => list_tasks(out),
        Command::Demos {
            task,
            episodes,
            seed,
            out: out_dir,
            image_size,
            shard,
            jobs,
            no_images,
        } => {
            let req = DemoRequest {
                task,
                episodes,
                seed,
                out_dir,
                config: EnvConfig {
                    image_size,
                    ..EnvConfig::default()
                },
                write: WriteOptions {
                    images: !no_images,
                    ..WriteOptions::default()
                },
                shard: parse_shard(&shard)?,
                jobs,
            };
            demos(&req, out)
        }
        Command::Replay {
            file,
            tolerance,
            export_png,
        } => replay_file(&file, tolerance, export_png.as_deref(), out),
        Command::Info { file } => info(&file, out),
    }
}

fn list_tasks(out: &mut impl Write) -> Result<u8, CliError> {
    for t in tasks::all() {
        writeln!(out, "{:<38} {}", t.name(), t.description())?;
        for (i, p) in t.phases().iter().enumerate() {
            let objs = if p.action_objects.is_empty() {
                "gripper".to_owned()
            } else {
                format!("gripper + {}", p.action_objects.join(", "))
            };
            writeln!(
                out,
                "    {i}. {:<10} action: {:<34} gripper {} after, {}",
                p.name,
                objs,
                if p.gripper_open { "open" } else { "closed" },
                if p.ignore_collisions {
                    "collisions ignored"
                } else {
                    "collision-checked"
                }
            )?;
        }
    }
    Ok(0)
}

/// How often a run whose stderr is not a terminal prints a progress line.
const LOG_INTERVAL: Duration = Duration::from_secs(30);

fn demos(req: &DemoRequest, out: &mut impl Write) -> Result<u8, CliError> {
    let bar = ProgressBar::new(req.episodes as u64);
    bar.set_style(ProgressStyle::with_template(
        "{msg} [{bar:30}] {pos}/{len} demos, {elapsed} elapsed, eta {eta}",
    )?);
    bar.set_message(req.task.clone());
    let t0 = Instant::now();
    // indicatif draws nothing when stderr is not a terminal (a log file, CI), so a captured run
    // gets a plain progress line at most every LOG_INTERVAL instead.
    let captured = !io::stderr().is_terminal();
    let last_line = Mutex::new(Instant::now());
    let report = generate_demos(req, &|n| {
        bar.set_position(n as u64);
        if captured {
            let Ok(mut last) = last_line.lock() else {
                return;
            };
            if last.elapsed() >= LOG_INTERVAL || n == req.episodes {
                *last = Instant::now();
                let secs = t0.elapsed().as_secs_f64();
                let eta = secs / n as f64 * req.episodes.saturating_sub(n) as f64;
                // A closed stderr must not stop the demos (eprintln! would panic).
                let _ = writeln!(
                    io::stderr(),
                    "[demos {}] {n}/{} demos | {:.1} demos/min | elapsed {secs:.0} s | ETA {eta:.0} s",
                    req.task,
                    req.episodes,
                    n as f64 / secs.max(1e-9) * 60.0
                );
            }
        }
    })?;
    bar.finish();
    let secs = t0.elapsed().as_secs_f64();
    let bytes: u64 = report
        .written
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    writeln!(
        out,
        "wrote {} demos of {} to {} in {secs:.1} s ({:.1} demos/min, {:.2} MB per episode); {} expert demos failed and were replaced",
        report.written.len(),
        req.task,
        req.out_dir.display(),
        report.written.len() as f64 / secs * 60.0,
        bytes as f64 / 1e6 / report.written.len().max(1) as f64,
        report.failed.len()
    )?;
    for (s, why) in &report.failed {
        writeln!(out, "  seed {s}: {why}")?;
    }
    Ok(0)
}

fn replay_file(
    file: &Path,
    tolerance: f64,
    export_png: Option<&Path>,
    out: &mut impl Write,
) -> Result<u8, CliError> {
    let ep = read_episode(file).map_err(file_err(file))?;
    if let Some(dir) = export_png {
        let mut n = 0;
        for (i, f) in ep.frames.iter().enumerate() {
            for img in f.observation.iter().flat_map(|o| &o.images) {
                export_image(img, dir, &format!("frame{i:04}_{}", img.camera))?;
                n += 1;
            }
        }
        writeln!(
            out,
            "wrote {n} camera frames (rgb, depth in mm, labels) to {}",
            dir.display()
        )?;
    }
    let report = replay(&ep, EnvConfig::default(), tolerance)?;
    writeln!(
        out,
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
    )?;
    if report.matches() {
        writeln!(out, "replay matches the log")?;
        Ok(0)
    } else {
        writeln!(
            out,
            "replay MISMATCH (first at frame {:?})",
            report.first_mismatch
        )?;
        Ok(EXIT_MISMATCH)
    }
}

fn info(file: &Path, out: &mut impl Write) -> Result<u8, CliError> {
    let s = summarize(file).map_err(file_err(file))?;
    writeln!(out, "{}", file.display())?;
    writeln!(
        out,
        "  task {} (variation {}), seed {}, taxsim {}",
        s.task, s.variation, s.seed, s.sim_version
    )?;
    writeln!(
        out,
        "  {} frames over {:.2} s of simulation, success {}",
        s.frames,
        (s.end_time_ns.saturating_sub(s.start_time_ns)) as f64 * 1e-9,
        s.success
    )?;
    writeln!(out, "  keyframes {:?}", s.keyframes)?;
    writeln!(out, "  {:.2} MB, channels:", s.bytes as f64 / 1e6)?;
    for (topic, schema, n) in &s.channels {
        writeln!(out, "    {topic:<36} {schema:<28} {n} messages")?;
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Cli {
        match Cli::try_parse_from(args) {
            Ok(cli) => cli,
            Err(e) => panic!("{args:?}: {e}"),
        }
    }

    #[test]
    fn tasks_lists_every_task_with_its_phases() {
        let mut out = Vec::new();
        let code = execute(parse(&["taxsim", "tasks"]), &mut out);
        assert!(matches!(code, Ok(0)));
        let text = String::from_utf8_lossy(&out);
        for t in tasks::all() {
            assert!(text.contains(t.name()), "{} missing:\n{text}", t.name());
        }
        assert!(text.contains("0. "), "{text}");
    }

    #[test]
    fn help_names_the_program_taxsim_whatever_argv0_is() {
        let e = match Cli::try_parse_from(["/some/venv/bin/python", "--help"]) {
            Err(e) => e,
            Ok(_) => panic!("--help parsed as a command"),
        };
        assert_eq!(e.exit_code(), 0);
        // argv[0]'s file name becomes the usage's binary name, which is why the Python
        // console script passes "taxsim" as argv[0].
        assert!(e.to_string().contains("Usage: python <COMMAND>"), "{e}");
        let e = match Cli::try_parse_from(["taxsim", "--help"]) {
            Err(e) => e,
            Ok(_) => panic!("--help parsed as a command"),
        };
        assert!(e.to_string().contains("Usage: taxsim <COMMAND>"), "{e}");
    }

    #[test]
    fn bad_shards_are_usage_errors() {
        for bad in ["3/2", "1/0", "a/2", "1", "0/b"] {
            assert!(matches!(parse_shard(bad), Err(CliError::Usage(_))), "{bad}");
        }
        assert!(matches!(parse_shard(" 1 / 3 "), Ok((1, 3))));
    }

    #[test]
    fn unknown_subcommands_and_missing_files_exit_2() {
        assert_eq!(run(["taxsim", "frobnicate"]), EXIT_ERROR);
        assert_eq!(
            run(["taxsim", "info", "/nonexistent/taxsim-cli-test.mcap"]),
            EXIT_ERROR
        );
    }

    /// A closed stdout is reported as such, not as a panic from `println!`.
    #[test]
    fn a_closed_output_is_a_broken_pipe_error() {
        struct Closed;
        impl Write for Closed {
            fn write(&mut self, _: &[u8]) -> io::Result<usize> {
                Err(io::ErrorKind::BrokenPipe.into())
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let r = execute(parse(&["taxsim", "tasks"]), &mut Closed);
        assert!(
            matches!(&r, Err(CliError::Output(e)) if e.kind() == io::ErrorKind::BrokenPipe),
            "{r:?}"
        );
    }
}
