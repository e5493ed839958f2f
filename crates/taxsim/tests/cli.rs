//! The `taxsim` binary: demos, info and replay round trip, and clear failures on bad files.

use std::process::Command;

fn taxsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_taxsim"))
}

#[test]
fn demos_info_and_replay_match() {
    let dir = std::env::temp_dir().join(format!("taxsim-cli-{}", std::process::id()));
    let out = taxsim()
        .args([
            "demos",
            "--task",
            "push_button",
            "--episodes",
            "2",
            "--seed",
            "3",
            "--image-size",
            "32",
            "--jobs",
            "1",
        ])
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("wrote 2 demos"), "{stdout}");
    // stderr is a pipe here, not a terminal: the plain progress line replaces the bar.
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("[demos push_button] 2/2 demos"), "{stderr}");
    let file = dir.join("push_button_seed000003.mcap");
    let info = taxsim().arg("info").arg(&file).output().unwrap();
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        info.status.success()
            && text.contains("task push_button")
            && text.contains("foxglove.PointCloud"),
        "{text}"
    );
    let replay = taxsim()
        .arg("replay")
        .arg(&file)
        .arg("--export-png")
        .arg(dir.join("png"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&replay.stdout);
    assert!(replay.status.success(), "{text}");
    assert!(text.contains("max joint divergence 0.000e0"), "{text}");
    assert!(dir.join("png/frame0000_front_rgb.png").exists());

    // A truncated copy and random bytes are clear errors with a non-zero exit code.
    let bytes = std::fs::read(&file).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let junk = dir.join("junk.mcap");
    std::fs::write(
        &junk,
        (0..4096u32)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
            .collect::<Vec<_>>(),
    )
    .unwrap();
    for bad in [&cut, &junk] {
        for cmd in ["info", "replay"] {
            let out = taxsim().arg(cmd).arg(bad).output().unwrap();
            assert_eq!(out.status.code(), Some(2), "{cmd} {}", bad.display());
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(err.contains("error") && err.len() > 20, "{err}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_arguments_fail_cleanly() {
    let out = taxsim()
        .args([
            "demos",
            "--task",
            "nope",
            "--out",
            "/tmp/x",
            "--episodes",
            "1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown task"));
    let out = taxsim()
        .args([
            "demos",
            "--task",
            "reach_target",
            "--out",
            "/tmp/x",
            "--shard",
            "3/2",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = taxsim().arg("--help").output().unwrap();
    assert!(out.status.success() && String::from_utf8_lossy(&out.stdout).contains("replay"));
}
