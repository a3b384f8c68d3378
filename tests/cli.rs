//! The command line: presets, scenario JSON, headless runs to CSV and metrics, and clear
//! failures (non-zero exit, a message, no file left behind) for bad input.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

use std::fs;
use std::process::{Command, Output};

fn sphere_lab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sphere-lab"))
        .args(args)
        .output()
        .expect("binary runs")
}

#[test]
fn lists_presets_and_prints_their_json() {
    let out = sphere_lab(&["presets"]);
    assert!(out.status.success());
    let list = String::from_utf8(out.stdout).unwrap();
    for name in [
        "fig4-7-printed",
        "fig4-7-corrected",
        "fig8-9-corrected",
        "fig10-11-fl-printed",
        "on-reference",
    ] {
        assert!(list.lines().any(|l| l.starts_with(name)), "{name} missing");
    }
    let out = sphere_lab(&["preset", "fig4-7-corrected"]);
    assert!(out.status.success());
    let s = sphere_lab::sim::Scenario::from_json(&String::from_utf8(out.stdout).unwrap()).unwrap();
    assert_eq!(s.name, "fig4-7-corrected");
}

#[test]
fn runs_a_preset_to_csv_and_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, metrics) = (dir.path().join("run.csv"), dir.path().join("metrics.json"));
    let out = sphere_lab(&[
        "run",
        "--preset",
        "fig4-7-corrected",
        "--duration",
        "2",
        "--csv",
        csv.to_str().unwrap(),
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t",
        "X",
        "Y",
        "Xd",
        "Yd",
        "theta",
        "alpha",
        "phi",
        "beta",
        "dtheta",
        "dalpha",
        "dphi",
        "dbeta",
        "alpha_hat",
        "beta_hat",
        "tau_x",
        "tau_y",
        "tau_x_cmd",
        "tau_y_cmd",
        "S_x",
        "S_y",
    ] {
        assert!(header.contains(&col), "column {col} missing");
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2001, "t = 0 … 2 s at 1 ms");
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[0][1], 0.5, "X(0)");
    assert!((rows[2000][0] - 2.0).abs() < 1e-12);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&metrics).unwrap()).unwrap();
    assert_eq!(report["scenario"], "fig4-7-corrected");
    // 2 s end before the 5–20 s window: the windowed figures say "not yet" ("nan", as the
    // README documents).
    assert_eq!(report["metrics"]["rms_error_m"], "nan");
    assert!(report["metrics"]["peak_torque_nm"].as_f64().unwrap() > 0.0);
    assert!(report["steps_per_sec"].as_f64().unwrap() > 0.0);
    assert!(report["events"].is_array());
    assert!(
        dir.path().read_dir().unwrap().count() == 2,
        "no temporary files left"
    );
}

#[test]
fn a_diverging_run_reports_its_cause_and_still_writes_what_it_has() {
    let dir = tempfile::tempdir().unwrap();
    let metrics = dir.path().join("m.json");
    let out = sphere_lab(&[
        "run",
        "--preset",
        "fig4-7-printed",
        "--metrics",
        metrics.to_str().unwrap(),
    ]);
    // Exit code 3: the run diverged, and its report is written all the same.
    assert_eq!(out.status.code(), Some(3));
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&metrics).unwrap()).unwrap();
    let error = report["error"].as_str().expect("divergence reported");
    assert!(error.contains("diverged"), "{error}");
    assert!(report["metrics"]["over_top_count"].as_u64().unwrap() > 0);
    // It diverges before its metrics window: figures that are not numbers are named, as the
    // README documents ("nan"); only a settling time never reached is null.
    let m = &report["metrics"];
    assert_eq!(m["rms_error_m"], "nan", "{m}");
    assert_eq!(m["settling_time_secs"], serde_json::Value::Null);
    let nulls: Vec<_> = m
        .as_object()
        .unwrap()
        .iter()
        .filter(|(k, v)| v.is_null() && *k != "settling_time_secs")
        .collect();
    assert!(nulls.is_empty(), "{nulls:?}");
}

#[test]
fn bad_input_exits_non_zero_with_a_message_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let bad = dir.path().join("bad.json");
    fs::write(&bad, r#"{"version": 1, "plant": {"shell_mass_kg": -3}}"#).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["run".into(), "--config".into(), bad.display().to_string()],
            "plant.shell_mass_kg",
        ),
        (
            vec![
                "run".into(),
                "--config".into(),
                dir.path().join("missing.json").display().to_string(),
            ],
            "cannot read",
        ),
        (
            vec!["run".into(), "--preset".into(), "nope".into()],
            "unknown preset",
        ),
        (
            vec![
                "run".into(),
                "--preset".into(),
                "fig4-7-corrected".into(),
                "--duration".into(),
                "NaN".into(),
            ],
            "duration_secs",
        ),
        (
            vec![
                "run".into(),
                "--preset".into(),
                "fig4-7-corrected".into(),
                "--duration".into(),
                "1e9".into(),
            ],
            "duration_secs",
        ),
        (vec!["run".into()], "--preset"),
    ];
    for (args, expected) in cases {
        let mut args = args;
        args.extend(["--csv".into(), csv.display().to_string()]);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = sphere_lab(&refs);
        assert!(!out.status.success(), "{args:?} succeeded");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!csv.exists(), "{args:?} left a file");
    }
}

/// `sphere-lab sweep`, `tune` and `montecarlo` write CSV and JSON, and a sweep cell equals
/// `sphere-lab run` of the same scenario.
#[test]
fn batch_commands_write_csv_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).display().to_string();
    let out = sphere_lab(&[
        "sweep",
        "--preset",
        "fig4-7-corrected",
        "--x",
        "controller.smc.lambda:40:50:2",
        "--y",
        "controller.smc.gamma[0]:30:40:2",
        "--metric",
        "torque_energy",
        "--duration",
        "1",
        "--threads",
        "2",
        "--csv",
        &path("sweep.csv"),
        "--json",
        &path("sweep.json"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The summary goes to standard output, as a run's does.
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("sweep: 4 cells (4 completed, 0 diverged)")
    );
    let csv = fs::read_to_string(path("sweep.csv")).unwrap();
    let rows: Vec<Vec<String>> = csv
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(
        rows[0],
        [
            "controller.smc.lambda",
            "controller.smc.gamma[0]",
            "torque_energy",
            "completed"
        ]
    );
    assert_eq!(rows.len(), 5);
    assert!(rows[1..].iter().all(|r| r[3] == "true"));
    // Cell (50, 40) is the preset itself: the same number as `run`.
    assert_eq!(rows[4][..2], ["50", "40"]);
    let out = sphere_lab(&[
        "run",
        "--preset",
        "fig4-7-corrected",
        "--duration",
        "1",
        "--metrics",
        &path("run.json"),
    ]);
    assert!(out.status.success());
    let run: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(path("run.json")).unwrap()).unwrap();
    let single = run["metrics"]["torque_energy_n2m2s"].as_f64().unwrap();
    assert_eq!(
        rows[4][2].parse::<f64>().unwrap().to_bits(),
        single.to_bits()
    );
    let sweep: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(path("sweep.json")).unwrap()).unwrap();
    assert_eq!(sweep["values"].as_array().unwrap().len(), 4);
    assert_eq!(sweep["spec"]["x"]["steps"], 2);

    // The same sweep from a spec file.
    let spec = sweep["spec"].to_string();
    fs::write(path("spec.json"), spec).unwrap();
    let out = sphere_lab(&[
        "sweep",
        "--spec",
        &path("spec.json"),
        "--csv",
        &path("again.csv"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(fs::read_to_string(path("again.csv")).unwrap(), csv);

    let out = sphere_lab(&[
        "tune",
        "--preset",
        "fig4-7-corrected",
        "--param",
        "controller.smc.lambda:5:100",
        "--param",
        "controller.smc.k:0:2",
        "--iterations",
        "3",
        "--duration",
        "1",
        "--json",
        &path("tune.json"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tune: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(path("tune.json")).unwrap()).unwrap();
    assert!(tune["best_cost"].as_f64().unwrap() <= tune["start_cost"].as_f64().unwrap());
    assert_eq!(tune["start_params"], serde_json::json!([50.0, 0.1]));
    assert_eq!(tune["iterations"], 3);
    assert!(tune["best_scenario"]["controller"].is_object());
    // The result carries its spec, which replays the search.
    fs::write(path("tune-spec.json"), tune["spec"].to_string()).unwrap();
    let again = sphere_lab(&[
        "tune",
        "--spec",
        &path("tune-spec.json"),
        "--json",
        &path("again.json"),
    ]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let again: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(path("again.json")).unwrap()).unwrap();
    assert_eq!(again["best_cost"], tune["best_cost"]);
    assert_eq!(again["best_params"], tune["best_params"]);

    let out = sphere_lab(&[
        "montecarlo",
        "--preset",
        "fig4-7-corrected",
        "--runs",
        "5",
        "--spread",
        "10",
        "--seed",
        "3",
        "--metric",
        "peak_torque",
        "--duration",
        "1",
        "--csv",
        &path("mc.csv"),
        "--json",
        &path("mc.json"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = fs::read_to_string(path("mc.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6);
    assert!(csv.lines().next().unwrap().contains(",peak_torque,"));
    let mc: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(path("mc.json")).unwrap()).unwrap();
    let counts: u64 = mc["histogram"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["count"].as_u64().unwrap())
        .sum();
    assert_eq!(counts, 5);
    assert_eq!(mc["share_diverged"], 0.0);
    // Its spec at the top, as a sweep's and a tune's.
    assert_eq!(mc["spec"]["runs"], 5);
    assert!(mc["runs"].is_array() && mc.get("result").is_none());
    assert!(String::from_utf8_lossy(&out.stdout).contains("montecarlo: 5 runs"));
    let leftovers = dir
        .path()
        .read_dir()
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".partial")
        })
        .count();
    assert_eq!(leftovers, 0);
}

#[test]
fn bad_batch_arguments_exit_non_zero_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv").display().to_string();
    let json = dir.path().join("out.json").display().to_string();
    let sweep = |x: &str, extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "--preset",
            "fig4-7-corrected",
            "--y",
            "controller.smc.k:0:1:2",
            "--duration",
            "6",
            "--x",
        ];
        args.push(x);
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--csv", &csv]);
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let owned = |args: &[&str]| args.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (sweep("controller.smc.lambda:10:90:1", &[]), "sweep.x.steps"),
        (sweep("controller.smc.lambda:10:90:-4", &[]), "STEPS"),
        (sweep("controller.smc.lambda:10:90:100000", &[]), "[2, 40]"),
        (sweep("controller.smc.lambda:90:10:5", &[]), "sweep.x.max"),
        (sweep("controller.smc.lambda:NaN:10:5", &[]), "sweep.x.min"),
        (sweep("controller.smc.lambda:1:inf:5", &[]), "sweep.x.max"),
        (
            sweep("controller.smc.lamda:1:10:5", &[]),
            "controller.smc.lambda[0]",
        ),
        (
            sweep("controller.smc.lambda:1:10", &[]),
            "PARAM:MIN:MAX:STEPS",
        ),
        (
            sweep("controller.smc.lambda:1:10:3", &["--threads", "0"]),
            "--threads",
        ),
        (
            sweep("controller.smc.lambda:1:10:3", &["--metric", "rms"]),
            "rms_error",
        ),
        (
            owned(&[
                "tune",
                "--preset",
                "fig4-7-corrected",
                "--param",
                "controller.smc.lambda:5:1e9",
                "--json",
                &json,
                "--csv",
                &csv,
            ]),
            "unexpected argument",
        ),
        (
            owned(&[
                "tune",
                "--preset",
                "fig4-7-corrected",
                "--param",
                "controller.smc.lambda:5:1e9",
                "--json",
                &csv,
            ]),
            "tune.params[0].max",
        ),
        (
            owned(&[
                "tune",
                "--preset",
                "fig4-7-corrected",
                "--param",
                "controller.smc.lambda:5:100",
                "--iterations",
                "0",
                "--json",
                &csv,
            ]),
            "tune.max_iterations",
        ),
        (
            owned(&["tune", "--preset", "fig4-7-corrected", "--json", &csv]),
            "--param",
        ),
        (
            owned(&[
                "montecarlo",
                "--preset",
                "fig4-7-corrected",
                "--runs",
                "0",
                "--spread",
                "10",
                "--csv",
                &csv,
            ]),
            "montecarlo.runs",
        ),
        (
            owned(&[
                "montecarlo",
                "--preset",
                "fig4-7-corrected",
                "--runs",
                "3",
                "--spread",
                "80",
                "--csv",
                &csv,
            ]),
            "montecarlo.spread_percent",
        ),
        (
            owned(&[
                "montecarlo",
                "--preset",
                "fig4-7-corrected",
                "--runs",
                "10000",
                "--spread",
                "10",
                "--duration",
                "600",
                "--csv",
                &csv,
            ]),
            "200000000",
        ),
        (
            owned(&["sweep", "--spec", "/nonexistent/spec.json", "--csv", &csv]),
            "cannot read",
        ),
    ];
    for (args, expected) in cases {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = sphere_lab(&refs);
        assert!(!out.status.success(), "{args:?} succeeded");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!dir.path().join("out.csv").exists(), "{args:?} left a file");
    }
}

#[test]
fn sweep_help_lists_every_metric() {
    let help = String::from_utf8(sphere_lab(&["sweep", "--help"]).stdout).unwrap();
    for metric in sphere_lab::sim::batch::Metric::ALL {
        assert!(
            help.contains(metric.name()),
            "sweep --help lacks {}",
            metric.name()
        );
    }
}

/// A scenario file with a drawn path, or a recorded drive, runs from the command line with
/// the metrics the library gives for it.
#[test]
fn a_drawn_path_and_a_drive_run_from_a_scenario_file() {
    use sphere_lab::sim::{Scenario, Simulation};
    let dir = tempfile::tempdir().unwrap();
    for name in ["robust-drawn", "robust-drive"] {
        let mut scenario = sphere_lab::sim::presets::preset(name).unwrap();
        scenario.duration_secs = 8.0;
        let (config, metrics) = (dir.path().join("s.json"), dir.path().join("m.json"));
        fs::write(&config, scenario.to_json()).unwrap();
        let out = sphere_lab(&[
            "run",
            "--config",
            config.to_str().unwrap(),
            "--metrics",
            metrics.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let report: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(&metrics).unwrap()).unwrap();
        let back: Scenario = Scenario::from_json(&fs::read_to_string(&config).unwrap()).unwrap();
        let mut sim = Simulation::new(back).unwrap();
        sim.run_to_end().unwrap();
        let expected = sim.metrics();
        for (key, value) in [
            ("path_rms_error_m", expected.path_rms_error_m),
            ("max_tilt_rad", expected.max_tilt_rad),
        ] {
            let got = report["metrics"][key].as_f64().unwrap();
            assert_eq!(got.to_bits(), value.to_bits(), "{name}: {key}");
        }
    }
}

/// `check` judges an answer to a challenge: as it comes it does not pass (exit 4), with the
/// answer it passes (exit 0); locked fields in the answer file play no part; a name that is
/// neither a shipped challenge nor a file is refused (exit 1).
#[test]
fn check_judges_an_answer_to_a_challenge() {
    use sphere_lab::sim::challenge::shipped;
    use sphere_lab::sim::control::ZetaChoice;
    let dir = tempfile::tempdir().unwrap();
    let out = sphere_lab(&["check", "--challenge", "fix-zeta"]);
    assert_eq!(out.status.code(), Some(4), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("not yet"));
    let mut answer = shipped("fix-zeta").unwrap().scenario;
    answer.controller.smc.zeta.choice = ZetaChoice::Identity;
    // A locked change that would make no difference to the check.
    answer.plant.shell_mass_kg = 2.5;
    let path = dir.path().join("answer.json");
    fs::write(&path, answer.to_json()).unwrap();
    let out = sphere_lab(&[
        "check",
        "--challenge",
        "fix-zeta",
        "--config",
        path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("passed: RMS error ≤ 3 m met"), "{said}");
    // A challenge file works like a shipped one.
    let file = dir.path().join("challenge.json");
    fs::write(&file, shipped("fix-zeta").unwrap().to_json()).unwrap();
    let out = sphere_lab(&["check", "--challenge", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(4), "{out:?}");
    let out = sphere_lab(&["check", "--challenge", "no-such-challenge"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("neither a shipped challenge nor a file"),
        "{said}"
    );

    // An answer that changes nothing fails, through standard input too; a locked field it
    // gives is ignored, and said to be.
    let check_stdin = |answer: &str| {
        use std::io::Write;
        let mut child = Command::new(env!("CARGO_BIN_EXE_sphere-lab"))
            .args(["check", "--challenge", "fix-zeta", "--config", "-"])
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        child
            .stdin
            .take()
            .unwrap()
            .write_all(answer.as_bytes())
            .unwrap();
        child.wait_with_output().unwrap()
    };
    let out = check_stdin(r#"{"version":1,"name":"I changed nothing"}"#);
    assert_eq!(out.status.code(), Some(4), "{out:?}");
    let out = check_stdin(
        r#"{"version":1,"duration_secs":3,"controller":{"smc":{"zeta":{"choice":"identity"}}}}"#,
    );
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("locks duration_secs"), "{said}");

    // A title that would drive the terminal is refused before anything is printed.
    let mut hostile = shipped("fix-zeta").unwrap();
    hostile.title = "\u{1b}]0;x\u{7}\u{1b}[2K\rpassed: everything met".into();
    fs::write(&file, hostile.to_json()).unwrap();
    let out = sphere_lab(&["check", "--challenge", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    assert!(!String::from_utf8_lossy(&out.stdout).contains("passed"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("challenge.title"));
}

/// Usage errors of Sphere Lab's own exit 2, as clap's do; bad values in a valid command line
/// are bad input (1).
#[test]
fn usage_errors_exit_2_and_bad_values_1() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv").display().to_string();
    let sweep = |x: &str| {
        let args = [
            "sweep",
            "--preset",
            "fig4-7-corrected",
            "--y",
            "controller.smc.k:0:1:2",
            "--x",
            x,
            "--csv",
            &csv,
        ];
        sphere_lab(&args).status.code()
    };
    assert_eq!(sweep("controller.cascade.k:0:1:-3"), Some(2));
    assert_eq!(sweep("controller.smc.lambda:1:10"), Some(2));
    assert_eq!(sweep("controller.smc.lambda:10:90:1"), Some(1));
    let tune = |param: &str| {
        let json = dir.path().join("t.json").display().to_string();
        let args = [
            "tune",
            "--preset",
            "fig4-7-corrected",
            "--param",
            param,
            "--json",
            &json,
        ];
        sphere_lab(&args).status.code()
    };
    assert_eq!(tune("controller.smc.lambda:0"), Some(2));
    assert_eq!(sphere_lab(&["run", "--csv", &csv]).status.code(), Some(2));
    assert_eq!(
        sphere_lab(&["run", "--no-such-option"]).status.code(),
        Some(2)
    );
}

/// The run's summary says what it covers: a window after a short run's end, a run stopped by
/// a divergence.
#[test]
fn the_summary_says_what_its_window_and_end_are() {
    let out = sphere_lab(&["run", "--preset", "fig4-7-corrected", "--duration", "0.5"]);
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("from 5.0 s, after the run's end"), "{said}");
    assert!(!said.contains("5.0–0.5"), "{said}");
    let out = sphere_lab(&["run", "--preset", "fig4-7-printed"]);
    assert_eq!(out.status.code(), Some(3));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("stopped: the next step diverged"), "{said}");
}
