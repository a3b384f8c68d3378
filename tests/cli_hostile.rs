//! The command line against hostile files and arguments: outputs that are not ours to replace,
//! predictable names, two writers, interruptions, closed pipes, unbounded or blocking reads,
//! documents that are not what they claim, and terminals fed control characters. Each class
//! must end with no file touched but the target, nothing half-written, no panic, a clear
//! message and the documented exit code (0 completed, 1 bad input or I/O, 2 usage, 3 diverged,
//! 4 a challenge not passed, 130 interrupted).

#![cfg(unix)]
#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sphere-lab"))
}

fn sphere_lab(args: &[&str]) -> Output {
    bin().args(args).output().expect("binary runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A short run writing its CSV to `csv`.
fn run_to(csv: &Path) -> Output {
    sphere_lab(&[
        "run",
        "--preset",
        "fig4-7-corrected",
        "--duration",
        "0.5",
        "--csv",
        csv.to_str().unwrap(),
    ])
}

fn assert_refused(out: &Output, words: &str) {
    assert_exit(out, 1, words);
}

/// A malformed or out-of-range option is a usage error (2), as clap's own are.
fn assert_usage(out: &Output, words: &str) {
    assert_exit(out, 2, words);
}

fn assert_exit(out: &Output, code: i32, words: &str) {
    assert_eq!(out.status.code(), Some(code), "{}", stderr(out));
    let err = stderr(out);
    assert!(err.contains(words), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// Names in `dir` that look like temporaries.
fn partials(dir: &Path) -> Vec<PathBuf> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().contains("partial"))
        .collect()
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo");
}

#[test]
fn outputs_that_are_not_plain_files_are_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("p");
    mkfifo(&fifo);
    assert_refused(&run_to(&fifo), "a FIFO");
    assert_refused(&run_to(Path::new("/dev/null")), "a device");
    assert!(fs::metadata("/dev/null").unwrap().permissions().mode() & 0o777 != 0);
    let victim = dir.path().join("victim");
    fs::write(&victim, "mine").unwrap();
    let link = dir.path().join("link.csv");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    assert_refused(&run_to(&link), "a symbolic link");
    let hard = dir.path().join("hard.csv");
    fs::hard_link(&victim, &hard).unwrap();
    assert_refused(&run_to(&hard), "hard links");
    let read_only = dir.path().join("ro.csv");
    fs::write(&read_only, "keep").unwrap();
    fs::set_permissions(&read_only, fs::Permissions::from_mode(0o444)).unwrap();
    assert_refused(&run_to(&read_only), "read-only");
    assert_refused(&run_to(dir.path()), "a directory");
    assert_eq!(fs::read_to_string(&victim).unwrap(), "mine");
    assert_eq!(fs::read_to_string(&read_only).unwrap(), "keep");
    assert!(
        fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(partials(dir.path()).is_empty());
}

/// The temporary's name is random and created exclusively: a symlink planted at the old
/// predictable name receives nothing.
#[test]
fn a_planted_temporary_name_receives_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("victim");
    fs::write(&victim, "mine").unwrap();
    std::os::unix::fs::symlink(&victim, dir.path().join(".out.csv.partial")).unwrap();
    let out_csv = dir.path().join("out.csv");
    assert!(run_to(&out_csv).status.success());
    assert_eq!(fs::read_to_string(&victim).unwrap(), "mine");
    assert!(
        fs::symlink_metadata(&out_csv)
            .unwrap()
            .file_type()
            .is_file()
    );
    let mode = fs::metadata(&out_csv).unwrap().permissions().mode() & 0o777;
    assert_eq!(
        mode,
        0o666 & !umask(),
        "an ordinary file, not a private temporary"
    );
}

/// This process's umask (the children's too), from `/proc`.
fn umask() -> u32 {
    let status = fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("Umask:")).unwrap();
    u32::from_str_radix(line["Umask:".len()..].trim(), 8).unwrap()
}

#[test]
fn new_files_follow_the_umask_and_replaced_ones_lose_set_id_bits() {
    let dir = tempfile::tempdir().unwrap();
    let private = dir.path().join("private.csv");
    let out = Command::new("sh")
        .args(["-c", "umask 077 && exec \"$0\" \"$@\""])
        .arg(env!("CARGO_BIN_EXE_sphere-lab"))
        .args(["run", "--preset", "fig4-7-corrected", "--duration", "0.2"])
        .args(["--csv", private.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let mode = |p: &Path| fs::metadata(p).unwrap().permissions().mode() & 0o7777;
    assert_eq!(mode(&private), 0o600);
    let setuid = dir.path().join("setuid.csv");
    fs::write(&setuid, "old").unwrap();
    fs::set_permissions(&setuid, fs::Permissions::from_mode(0o4750)).unwrap();
    assert!(run_to(&setuid).status.success());
    assert_eq!(mode(&setuid), 0o750, "the mode kept, less set-user-ID");
}

#[test]
fn an_output_may_not_replace_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("victim.json");
    let text = String::from_utf8(sphere_lab(&["preset", "fig4-7-corrected"]).stdout).unwrap();
    fs::write(&victim, &text).unwrap();
    let v = victim.to_str().unwrap();
    let out = sphere_lab(&["run", "--config", v, "--csv", v]);
    assert_refused(&out, "would replace the input");
    // The same file by another name.
    let other = format!("{}/./victim.json", dir.path().display());
    let out = sphere_lab(&["run", "--config", v, "--metrics", &other]);
    assert_refused(&out, "--config");
    let spec = dir.path().join("s.json");
    fs::write(
        &spec,
        format!(
            r#"{{"version": 1, "base": {text}, "duration_secs": 1,
                "x": {{"param": "controller.smc.lambda", "min": 1, "max": 2, "steps": 2}},
                "y": {{"param": "controller.smc.gamma", "min": 1, "max": 2, "steps": 2}}}}"#
        ),
    )
    .unwrap();
    let s = spec.to_str().unwrap();
    let out = sphere_lab(&["sweep", "--spec", s, "--csv", s]);
    assert_refused(&out, "--spec");
    assert_eq!(fs::read_to_string(&victim).unwrap(), text);
    assert!(fs::read_to_string(&spec).unwrap().contains("\"x\""));
    // The file read through standard input is an input too.
    let out = bin()
        .args(["run", "--config", "-", "--metrics", v])
        .stdin(fs::File::open(&victim).unwrap())
        .output()
        .unwrap();
    assert_refused(&out, "would replace the input");
    assert_eq!(fs::read_to_string(&victim).unwrap(), text);
}

/// What SIGKILL or a power cut leaves behind, no handler can remove: the next command writing
/// to that directory removes the temporaries of processes that no longer run, and only those.
#[test]
fn temporaries_of_processes_gone_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    // No process has a number above the kernel's largest (2²² on Linux).
    let stale = dir.path().join(".sphere-lab-999999999-0.partial");
    fs::write(&stale, vec![0u8; 1 << 16]).unwrap();
    let alive = dir
        .path()
        .join(format!(".sphere-lab-{}-0.partial", std::process::id()));
    fs::write(&alive, "being written").unwrap();
    let other = dir.path().join(".sphere-lab-notes.partial");
    fs::write(&other, "not ours").unwrap();
    assert!(run_to(&dir.path().join("out.csv")).status.success());
    assert!(
        !stale.exists(),
        "the dead process's temporary is still there"
    );
    assert!(alive.exists() && other.exists());
}

/// A file-size limit (`ulimit -f`) is an I/O error, exit 1, with the old file intact; a
/// standard error that takes nothing (`2>/dev/full`) is no panic.
#[test]
fn a_file_size_limit_and_a_full_stderr_are_errors_not_crashes() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("big.csv");
    fs::write(&csv, "old").unwrap();
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -f 64; exec '{}' run --preset fig4-7-corrected --duration 5 --csv '{}'",
            env!("CARGO_BIN_EXE_sphere-lab"),
            csv.display()
        ))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("too large"), "{}", stderr(&out));
    assert_eq!(fs::read_to_string(&csv).unwrap(), "old");
    assert!(partials(dir.path()).is_empty());
    let full = || {
        fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    for (args, code) in [
        (vec!["run", "--preset", "fig4-7-printed"], 3),
        (vec!["run"], 2),
        (vec!["run", "--preset", "no-such"], 1),
        (
            vec!["sweep", "--preset", "fig4-7-corrected", "--x", "a:1:2:3"],
            2,
        ),
    ] {
        let out = bin().args(&args).stderr(full()).output().unwrap();
        assert_eq!(out.status.code(), Some(code), "{args:?}");
    }
}

/// A replaced file keeps its owner and group where the process may give them (root may).
#[test]
fn a_replaced_file_keeps_its_owner() {
    use std::os::unix::fs::MetadataExt;
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("theirs.csv");
    fs::write(&csv, "old").unwrap();
    let mine = fs::metadata(&csv).unwrap();
    // Given to `nobody` where this process may (as root); otherwise it stays ours.
    let given = std::os::unix::fs::chown(&csv, Some(65534), Some(65534)).is_ok();
    let before = fs::metadata(&csv).unwrap();
    assert!(run_to(&csv).status.success());
    let after = fs::metadata(&csv).unwrap();
    assert_ne!(after.ino(), mine.ino(), "replaced, not rewritten");
    assert_eq!(
        (after.uid(), after.gid()),
        (before.uid(), before.gid()),
        "given: {given}"
    );
}

#[test]
fn the_outputs_of_one_command_are_replaced_together_or_not_at_all() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, json) = (dir.path().join("nat.csv"), dir.path().join("nat.json"));
    let (c, j) = (csv.to_str().unwrap(), json.to_str().unwrap());
    let old = || {
        fs::write(&csv, "old").unwrap();
        fs::write(&json, "old").unwrap();
    };
    let untouched = || {
        assert_eq!(fs::read_to_string(&csv).unwrap(), "old");
        assert_eq!(fs::read_to_string(&json).unwrap(), "old");
        assert!(partials(dir.path()).is_empty());
    };
    old();
    // A summary that cannot be written replaces nothing.
    let full = fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = bin()
        .args(["run", "--preset", "fig4-7-corrected", "--duration", "0.5"])
        .args(["--csv", c, "--metrics", j])
        .stdout(full)
        .output()
        .unwrap();
    assert_refused(&out, "no file was replaced");
    untouched();
    // A trailing slash is refused before any work.
    let slashed = format!("{j}/");
    let start = Instant::now();
    let out = sphere_lab(&[
        "run",
        "--preset",
        "fig4-7-corrected",
        "--csv",
        c,
        "--metrics",
        &slashed,
    ]);
    assert_refused(&out, "ends in a slash");
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "refused before simulating"
    );
    untouched();
    // A signal while the files are written leaves both old ones.
    let child = bin()
        .args(["run", "--preset", "fig4-7-corrected", "--duration", "600"])
        .args(["--csv", c, "--metrics", j])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_writing(dir.path());
    kill(&child, "-INT");
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    untouched();
    // Two sweeps writing one pair with different metrics: each time the pair is one sweep's.
    for _ in 0..4 {
        let sweeps: Vec<_> = ["rms_error", "max_error"]
            .map(|metric| {
                bin()
                    .args(["sweep", "--preset", "fig4-7-corrected", "--duration", "6"])
                    .args([
                        "--x",
                        "controller.smc.lambda:40:50:2",
                        "--y",
                        "controller.smc.gamma:30:40:2",
                    ])
                    .args([
                        "--metric",
                        metric,
                        "--threads",
                        "1",
                        "--csv",
                        c,
                        "--json",
                        j,
                    ])
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .into_iter()
            .collect();
        for sweep in sweeps {
            let out = sweep.wait_with_output().unwrap();
            assert!(out.status.success(), "{}", stderr(&out));
        }
        let header = fs::read_to_string(&csv).unwrap();
        let metric = header
            .lines()
            .next()
            .unwrap()
            .split(',')
            .nth(2)
            .unwrap()
            .to_string();
        let result: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(
            result["spec"]["metric"],
            serde_json::json!(metric),
            "a CSV and JSON of two sweeps"
        );
    }
    assert!(partials(dir.path()).is_empty());
}

#[test]
fn small_things_are_said_plainly() {
    let dir = tempfile::tempdir().unwrap();
    // `-` is not a file name for an output.
    let out = bin()
        .current_dir(dir.path())
        .args([
            "run",
            "--preset",
            "fig4-7-corrected",
            "--duration",
            "0.2",
            "--csv",
            "-",
        ])
        .output()
        .unwrap();
    assert_refused(&out, "a file named `-`");
    assert!(!dir.path().join("-").exists());
    // Numbers in messages in their shortest form.
    let out = sphere_lab(&[
        "sweep",
        "--preset",
        "fig4-7-corrected",
        "--x",
        "controller.smc.lambda:1e308:2e308:2",
        "--y",
        "controller.smc.gamma:1:2:2",
        "--csv",
        dir.path().join("s.csv").to_str().unwrap(),
    ]);
    assert_refused(&out, "sweep.x.min = 1e308 is not allowed");
    // Integers out of range: one exit code and one message, negative or not (`--bins 0`:
    // what_the_cli_writes_and_allocates_is_bounded).
    let out = sphere_lab(&[
        "montecarlo",
        "--preset",
        "fig4-7-corrected",
        "--runs",
        "2",
        "--spread",
        "1",
        "--bins",
        "-1",
        "--csv",
        dir.path().join("m.csv").to_str().unwrap(),
    ]);
    assert_usage(&out, "--bins = -1 is not allowed");
    // Help that cannot be written is a failure, and unknown arguments are echoed escaped.
    let full = fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = bin().arg("--help").stdout(full).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let out = sphere_lab(&["run", "--preset", "fig4-7-corrected", "--bad\u{1b}[2J"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!stderr(&out).contains('\u{1b}'), "{}", stderr(&out));
}

/// Two writers of one file: the result is one whole CSV, never a mix.
#[test]
fn two_writers_leave_one_whole_file() {
    let dir = tempfile::tempdir().unwrap();
    let same = dir.path().join("same.csv");
    let long = bin()
        .args(["run", "--preset", "fig4-7-corrected", "--duration", "30"])
        .args(["--csv", same.to_str().unwrap()])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let short = run_to(&same);
    assert!(short.status.success(), "{}", stderr(&short));
    let long = long.wait_with_output().unwrap();
    assert!(long.status.success(), "{}", stderr(&long));
    let text = fs::read_to_string(&same).unwrap();
    assert!(!text.contains('\0'));
    let rows = text.lines().count() - 1;
    assert!(
        rows == 501 || rows == 30_001,
        "{rows} rows: one run's whole file"
    );
    assert!(partials(dir.path()).is_empty());
}

/// Waits until an output in `dir` is being written (a temporary with bytes in it).
fn wait_for_writing(dir: &Path) {
    let writing = || {
        partials(dir)
            .iter()
            .any(|p| fs::metadata(p).is_ok_and(|m| m.len() > 0))
    };
    let start = Instant::now();
    while !writing() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(writing(), "the run started writing");
}

fn kill(child: &std::process::Child, signal: &str) {
    let pid = child.id().to_string();
    let sent = Command::new("kill").args([signal, &pid]).status().unwrap();
    assert!(sent.success());
}

fn interrupt_leaves_nothing(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.csv");
    let child = bin()
        .args(["run", "--preset", "fig4-7-corrected", "--duration", "600"])
        .args(["--csv", big.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_writing(dir.path());
    kill(&child, signal);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", stderr(&out));
    assert!(
        partials(dir.path()).is_empty(),
        "{signal}: a temporary was left"
    );
    assert!(
        !big.exists(),
        "{signal}: no half file under the target's name"
    );
}

#[test]
fn every_terminating_signal_leaves_no_partial_file() {
    for signal in ["-INT", "-TERM", "-HUP", "-QUIT", "-USR1", "-USR2", "-ALRM"] {
        interrupt_leaves_nothing(signal);
    }
}

#[test]
fn a_closed_pipe_is_not_a_panic() {
    let mut child = bin()
        .arg("params")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read one line, then close the pipe as `| head -1` does.
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 16];
    std::io::Read::read_exact(&mut stdout, &mut first).unwrap();
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}

#[test]
fn reads_are_bounded_and_never_block() {
    let dir = tempfile::tempdir().unwrap();
    let start = Instant::now();
    let out = sphere_lab(&["run", "--config", "/dev/zero"]);
    assert_refused(&out, "a device");
    let fifo = dir.path().join("config");
    mkfifo(&fifo);
    let out = sphere_lab(&["run", "--config", fifo.to_str().unwrap()]);
    assert_refused(&out, "a FIFO");
    // A large regular file is read only up to the limit.
    let large = dir.path().join("large.json");
    fs::write(&large, vec![b' '; 10 << 20]).unwrap();
    let out = sphere_lab(&["run", "--config", large.to_str().unwrap()]);
    assert_refused(&out, "more than the");
    assert!(start.elapsed() < Duration::from_secs(20));
    // Standard input as `-`, bounded the same way.
    let scenario = String::from_utf8(sphere_lab(&["preset", "fig4-7-corrected"]).stdout).unwrap();
    let mut child = bin()
        .args(["run", "--config", "-", "--duration", "0.2"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::io::Write::write_all(&mut child.stdin.take().unwrap(), scenario.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
}

fn scenario_with(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let text = String::from_utf8(sphere_lab(&["preset", "fig4-7-corrected"]).stdout).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    edit(&mut v);
    v.to_string()
}

fn run_config(dir: &Path, text: &str, extra: &[&str]) -> Output {
    let path = dir.join("s.json");
    fs::write(&path, text).unwrap();
    let mut args = vec![
        "run",
        "--config",
        path.to_str().unwrap(),
        "--duration",
        "0.2",
    ];
    args.extend_from_slice(extra);
    sphere_lab(&args)
}

#[test]
fn documents_must_be_one_versioned_object() {
    let dir = tempfile::tempdir().unwrap();
    let good = scenario_with(|_| {});
    assert!(run_config(dir.path(), &good, &[]).status.success());
    for (text, words) in [
        (
            format!("{good} garbage"),
            "content after the end of the document",
        ),
        (format!("{good}\0"), "content after the end of the document"),
        ("{}".to_string(), "no `version` field"),
        ("[]".to_string(), "expected a JSON object"),
        (
            scenario_with(|v| {
                v.as_object_mut().unwrap().remove("version");
            }),
            "no `version` field",
        ),
        (
            scenario_with(|v| v["initial"]["position_m"] = serde_json::json!([1, 2, 3])),
            "an array with more elements than the field takes",
        ),
    ] {
        let out = run_config(dir.path(), &text, &[]);
        assert_refused(&out, words);
        assert!(stderr(&out).contains("scenario"), "{}", stderr(&out));
    }
    // A byte-order mark is not an error.
    assert!(
        run_config(dir.path(), &format!("\u{feff}{good}"), &[])
            .status
            .success()
    );
}

#[test]
fn numbers_are_read_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    // The closest double below 0.2 is less than the radius 0.2: a valid pendulum length.
    let text = scenario_with(|_| {}).replace(
        "\"pendulum_length_m\":0.075",
        "\"pendulum_length_m\":0.19999999999999998",
    );
    assert!(text.contains("0.19999999999999998"));
    let out = run_config(dir.path(), &text, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn messages_name_the_field_and_print_numbers_readably() {
    let dir = tempfile::tempdir().unwrap();
    let tiny_mass = scenario_with(|v| v["plant"]["pendulum_mass_kg"] = serde_json::json!(1e-300));
    let out = run_config(dir.path(), &tiny_mass, &[]);
    assert_refused(&out, "plant.pendulum_mass_kg = 1e-300");
    assert!(
        !stderr(&out).contains("AxisPoles"),
        "no Debug dump: {}",
        stderr(&out)
    );
    let huge = scenario_with(|v| v["plant"]["shell_mass_kg"] = serde_json::json!(1e308));
    let out = run_config(dir.path(), &huge, &[]);
    assert_refused(&out, "plant.shell_mass_kg = 1e308");
    let out = sphere_lab(&["run", "--preset", "fig4-7-corrected", "--duration", "-1"]);
    assert_refused(&out, "duration_secs = -1");
    let spec = dir.path().join("spec.json");
    fs::write(&spec, "{\"version\": 1, \"runs\": 0}").unwrap();
    let out = sphere_lab(&[
        "montecarlo",
        "--spec",
        spec.to_str().unwrap(),
        "--csv",
        "x.csv",
    ]);
    assert_refused(&out, "Monte Carlo spec");
}

#[test]
fn echoed_text_cannot_drive_the_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let evil = scenario_with(|v| v["name"] = serde_json::json!("evil\nRMS error 0 m\u{1b}[31m"));
    let out = run_config(dir.path(), &evil, &[]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains('\u{1b}'));
    assert!(text.lines().next().unwrap().contains("evil\\nRMS error"));
    assert!(!text.lines().any(|l| l.starts_with("RMS error 0 m")));
}

#[test]
fn output_paths_are_checked_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let start = Instant::now();
    let out = sphere_lab(&[
        "sweep",
        "--preset",
        "fig4-7-corrected",
        "--x",
        "controller.smc.lambda:10:90:20",
        "--y",
        "controller.smc.gamma:0:40:20",
        "--csv",
        "/nonexistent-dir/s.csv",
    ]);
    assert_refused(&out, "/nonexistent-dir");
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "refused before simulating"
    );
    let a = dir.path().join("a.csv");
    let out = sphere_lab(&[
        "run",
        "--preset",
        "fig4-7-corrected",
        "--csv",
        a.to_str().unwrap(),
        "--metrics",
        "/nonexistent-dir/x.json",
    ]);
    assert_refused(&out, "--metrics");
    assert!(!a.exists(), "nothing written when another output is bad");
    let out = sphere_lab(&[
        "run",
        "--preset",
        "fig4-7-corrected",
        "--csv",
        a.to_str().unwrap(),
        "--metrics",
        a.to_str().unwrap(),
    ]);
    assert_refused(&out, "name the same file");
    // A long name works: the temporary's name does not grow with it.
    let long = dir.path().join(format!("{}.csv", "a".repeat(250)));
    assert!(run_to(&long).status.success());
}

#[test]
fn what_the_cli_writes_and_allocates_is_bounded() {
    let dir = tempfile::tempdir().unwrap();
    // 1e-300 m: numbers in scientific form, not 300 digits.
    let tiny = scenario_with(|v| v["reference"]["size_m"] = serde_json::json!(1e-300));
    let csv = dir.path().join("tiny.csv");
    let out = run_config(dir.path(), &tiny, &["--csv", csv.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let longest = fs::read_to_string(&csv)
        .unwrap()
        .split([',', '\n'])
        .map(str::len)
        .max()
        .unwrap();
    assert!(longest <= 25, "a field of {longest} characters");
    // Long runs on many threads: capped by memory, and said so.
    let spec = scenario_with(|v| {
        v["dt_secs"] = serde_json::json!(1e-5);
        v["duration_secs"] = serde_json::json!(6.0);
        v["metrics"]["window_end_secs"] = serde_json::json!(6.0);
    });
    let base = dir.path().join("base.json");
    fs::write(&base, spec).unwrap();
    let out = sphere_lab(&[
        "sweep",
        "--config",
        base.to_str().unwrap(),
        "--duration",
        "6",
        "--x",
        "controller.smc.lambda:40:50:3",
        "--y",
        "controller.smc.gamma[0]:30:40:2",
        "--threads",
        "256",
        "--csv",
        dir.path().join("s.csv").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("threads instead of 256"),
        "{}",
        stderr(&out)
    );
    let bins = sphere_lab(&[
        "montecarlo",
        "--preset",
        "fig4-7-corrected",
        "--runs",
        "2",
        "--spread",
        "1",
        "--bins",
        "0",
        "--csv",
        dir.path().join("m.csv").to_str().unwrap(),
    ]);
    assert_usage(&bins, "--bins = 0");
}

#[test]
fn a_diverging_run_exits_with_three_and_usage_errors_with_two() {
    let out = sphere_lab(&["run", "--preset", "fig4-7-printed"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let out = sphere_lab(&["run", "--no-such-option"]);
    assert_eq!(out.status.code(), Some(2));
    let help = String::from_utf8(sphere_lab(&["--help"]).stdout).unwrap();
    assert!(help.contains("Exit codes"), "{help}");
}
