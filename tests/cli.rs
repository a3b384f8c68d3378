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
    // 2 s end before the 5–20 s window: the windowed figures say "not yet" (null).
    assert!(report["metrics"]["rms_error_m"].is_null());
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
    assert!(out.status.success());
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&metrics).unwrap()).unwrap();
    let error = report["error"].as_str().expect("divergence reported");
    assert!(error.contains("diverged"), "{error}");
    assert!(report["metrics"]["over_top_count"].as_u64().unwrap() > 0);
}

#[test]
fn bad_input_exits_non_zero_with_a_message_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out.csv");
    let bad = dir.path().join("bad.json");
    fs::write(&bad, r#"{"plant": {"shell_mass_kg": -3}}"#).unwrap();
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
