//! Batch runs (sweeps, auto-tune, Monte Carlo) are the individual runs they are made of: a
//! sweep cell's metrics equal a single run at the same gains bit for bit, and the outcomes do
//! not depend on the thread count or on how a time-sliced runner cuts the work. The auto-tune
//! from the paper's printed gains on the corrected design finds a strictly lower cost that a
//! re-run reproduces exactly; Monte Carlo draws depend only on (seed, run index); spread 0
//! gives one run repeated. Bad specs are rejected naming the field and its allowed range, no
//! job can grow without bound, and cancelling stops within one check interval per thread.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use sphere_lab_sim::batch::montecarlo::MonteCarloSpec;
use sphere_lab_sim::batch::sweep::{Axis, SweepResult, SweepSpec};
use sphere_lab_sim::batch::tune::{Bound, CostWeights, TuneSpec, Tuner};
use sphere_lab_sim::batch::{
    BatchSpec, CANCEL_CHECK_STEPS, MAX_BATCH_STEPS, Metric, RunOutcome, SPEC_VERSION, SlicedRunner,
    run_all, run_one, set,
};
use sphere_lab_sim::presets::preset;
use sphere_lab_sim::{Scenario, SimError, Simulation};

/// The corrected observer-based SMC with the RBF off and a metrics window inside a 2 s run.
fn base() -> Scenario {
    let mut s = preset("fig4-7-corrected").unwrap();
    s.observer.rbf.enabled = false;
    s.metrics.window_start_secs = 1.0;
    s
}

fn small_sweep() -> SweepSpec {
    SweepSpec {
        version: SPEC_VERSION,
        base: base(),
        x: Axis {
            param: "controller.smc.lambda".into(),
            min: 30.0,
            max: 70.0,
            steps: 3,
        },
        y: Axis {
            param: "controller.smc.gamma[0]".into(),
            min: 20.0,
            max: 40.0,
            steps: 2,
        },
        metric: Metric::RmsError,
        duration_secs: 2.0,
    }
}

fn run(jobs: &[Scenario], threads: usize) -> Vec<Option<RunOutcome>> {
    run_all(jobs, threads, &AtomicBool::new(false), &AtomicUsize::new(0))
}

/// Exact text of outcomes (f64 Debug is the shortest round-trip form; NaN compares equal).
fn exact(outcomes: &[Option<RunOutcome>]) -> String {
    format!("{outcomes:?}")
}

#[test]
fn a_sweep_cell_equals_the_individual_run_bit_for_bit() {
    let spec = small_sweep();
    let progress = AtomicUsize::new(0);
    let result = spec.run(2, &AtomicBool::new(false), &progress).unwrap();
    assert_eq!(progress.load(Ordering::SeqCst) as u64, spec.total_steps());
    assert_eq!(spec.total_steps(), 6 * 2000);
    assert_eq!(result.x_values, vec![30.0, 50.0, 70.0]);
    assert_eq!(result.y_values, vec![20.0, 40.0]);
    for (ix, iy, _) in spec.cells().unwrap() {
        // The same run built by hand, the way a user would set it up.
        let mut s = base();
        s.set_duration(2.0);
        s.controller.smc.lambda = [result.x_values[ix]; 2];
        s.controller.smc.gamma[0] = result.y_values[iy];
        let single = run_one(&s);
        // And the CLI's `run` path.
        let mut sim = Simulation::new(s).unwrap();
        sim.run_to_end().unwrap();
        assert_eq!(single.metrics, sim.metrics());
        let cell = result.outcomes[iy * 3 + ix].as_ref().unwrap();
        assert_eq!(cell, &single, "cell ({ix}, {iy})");
        assert!(single.metrics.completed && single.metrics.rms_error_m.is_finite());
        assert_eq!(
            result.value(ix, iy).to_bits(),
            single.metrics.rms_error_m.to_bits()
        );
    }
    let distinct: std::collections::BTreeSet<u64> =
        result.values.iter().map(|v| v.to_bits()).collect();
    assert_eq!(
        distinct.len(),
        6,
        "the gains change the error: {:?}",
        result.values
    );
    let csv = result.to_csv();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "controller.smc.lambda,controller.smc.gamma[0],rms_error,completed"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    assert!(rows.iter().all(|r| r.len() == 4 && r[3] == "true"));
    assert_eq!(rows[4][..2], ["50", "40"]);
    assert_eq!(rows[4][2].parse::<f64>().unwrap(), result.value(1, 1));
}

#[test]
fn outcomes_do_not_depend_on_threads_or_slices() {
    let jobs = small_sweep().jobs().unwrap();
    let reference = exact(&run(&jobs, 1));
    for threads in [2, 3, 64] {
        assert_eq!(exact(&run(&jobs, threads)), reference, "{threads} threads");
    }
    for slice in [1, 7, 999, 2000, 5001, u64::MAX] {
        let mut runner = SlicedRunner::new(jobs.clone());
        let mut calls = 0u64;
        loop {
            let before = runner.progress().steps_done;
            let p = runner.advance(slice);
            assert!(
                p.steps_done - before <= slice,
                "at most {slice} steps per call"
            );
            calls += 1;
            if p.finished {
                assert_eq!(p.done, jobs.len());
                break;
            }
            assert!(calls < 20_000, "slice {slice} never finishes");
        }
        assert_eq!(exact(&runner.into_results()), reference, "slice {slice}");
    }
}

fn tune_spec() -> TuneSpec {
    let mut base = base();
    base.metrics.window_start_secs = 0.0;
    TuneSpec {
        version: SPEC_VERSION,
        base,
        params: vec![
            Bound {
                param: "controller.smc.lambda".into(),
                min: 5.0,
                max: 100.0,
            },
            Bound {
                param: "controller.smc.k".into(),
                min: 0.0,
                max: 2.0,
            },
        ],
        cost: CostWeights::default(),
        max_iterations: 8,
        duration_secs: 3.0,
    }
}

#[test]
fn auto_tune_from_the_printed_gains_improves_and_reproduces() {
    let spec = tune_spec();
    // The corrected design keeps the paper's printed gains: λ = 50, k = 0.1.
    assert_eq!(spec.base.controller.smc.lambda, [50.0, 50.0]);
    assert_eq!(spec.base.controller.smc.k, [0.1, 0.1]);
    let result = spec.run(&AtomicBool::new(false)).unwrap();
    assert_eq!(result.start_params, vec![50.0, 0.1]);
    assert!(result.start_cost.is_finite());
    assert!(
        result.best_cost < result.start_cost,
        "{} !< {}",
        result.best_cost,
        result.start_cost
    );
    assert!(result.finished);
    assert!(
        (1..=8).contains(&result.iterations),
        "{}",
        result.iterations
    );
    assert!(result.evaluations as usize <= 3 + 8 * 4);
    let iterations = result.iterations as usize;
    assert_eq!(
        result.history.len(),
        iterations + 1,
        "initial simplex and each iteration"
    );
    assert!(result.history.windows(2).all(|w| w[1].1 <= w[0].1));
    assert_eq!(result.history.last().unwrap().1, result.best_cost);
    for (v, b) in result.best_params.iter().zip(&spec.params) {
        assert!((b.min..=b.max).contains(v));
    }

    // A re-run of the best parameters gives the reported cost exactly.
    let mut again = spec.base.clone();
    again.set_duration(spec.duration_secs);
    set(&mut again, "controller.smc.lambda", result.best_params[0]).unwrap();
    set(&mut again, "controller.smc.k", result.best_params[1]).unwrap();
    assert_eq!(Some(&again), result.best_scenario.as_ref());
    let cost = spec.cost.cost(&run_one(&again), spec.duration_secs);
    assert_eq!(cost.to_bits(), result.best_cost.to_bits());

    // Deterministic, and the ask/tell form (driven by a time-sliced runner, as the web UI
    // does) gives the same search.
    assert_eq!(spec.run(&AtomicBool::new(false)).unwrap(), result);
    let mut tuner = Tuner::new(spec.clone()).unwrap();
    while let Some(job) = tuner.next_job() {
        let mut runner = SlicedRunner::new(vec![job]);
        while !runner.advance(777).finished {}
        tuner.tell(runner.results()[0].as_ref().unwrap());
    }
    assert_eq!(tuner.result(), result);
}

fn mc_spec(runs: u32, spread_percent: f64) -> MonteCarloSpec {
    MonteCarloSpec {
        version: SPEC_VERSION,
        base: base(),
        runs,
        spread_percent,
        random_noise_seeds: true,
        seed: 7,
        metric: Metric::RmsError,
        duration_secs: 2.0,
    }
}

#[test]
fn monte_carlo_is_deterministic_and_reloads_its_runs() {
    let spec = mc_spec(6, 20.0);
    let go = |threads| {
        spec.run(threads, &AtomicBool::new(false), &AtomicUsize::new(0))
            .unwrap()
    };
    let one = go(1);
    assert_eq!(format!("{:?}", go(3)), format!("{one:?}"));
    let nominal = spec.base.plant;
    for r in &one.runs {
        assert!(r.completed && r.value.is_finite());
        let ratio = r.plant.shell_mass_kg / nominal.shell_mass_kg;
        assert!((0.8..=1.2).contains(&ratio), "{ratio}");
        assert_ne!(r.plant, nominal);
        // The run reloads exactly, and its nominal model is the base's.
        let s = one.scenario_of_run(r.index).unwrap();
        let n = s.nominal_params();
        assert!((n.pendulum_mass_kg - nominal.pendulum_mass_kg).abs() < 1e-12);
        assert_eq!(run_one(&s).metrics.rms_error_m.to_bits(), r.value.to_bits());
    }
    let seeds: std::collections::BTreeSet<u64> = one.runs.iter().map(|r| r.noise_seed).collect();
    assert_eq!(seeds.len(), 6);
    // A longer study starts with the same runs.
    let longer = mc_spec(9, 20.0);
    assert_eq!(
        longer.scenario_of_run(4).unwrap(),
        spec.scenario_of_run(4).unwrap()
    );

    let hist = one.histogram(3);
    assert_eq!(hist.len(), 3);
    assert_eq!(hist.iter().map(|b| b.count).sum::<u32>(), 6);
    for b in &hist {
        if let Some(i) = b.representative_run {
            let v = one.runs[i as usize].value;
            assert!(v >= b.lo && v <= b.hi, "{v} outside [{}, {}]", b.lo, b.hi);
        }
    }
    assert_eq!(one.share_diverged(), 0.0);
    let csv = one.to_csv();
    assert_eq!(csv.lines().count(), 7);
    assert!(csv.starts_with("run,shell_mass_kg,"));
    let header = csv.lines().next().unwrap().split(',').count();
    assert_eq!(header, 10);
    for line in csv.lines() {
        assert_eq!(line.split(',').count(), header, "{line}");
    }
    let run_4: Vec<&str> = csv.lines().nth(5).unwrap().split(',').collect();
    assert_eq!(run_4[0], "4");
    assert_eq!(run_4[6].parse::<f64>().unwrap(), one.runs[4].value);
}

#[test]
fn monte_carlo_without_spread_repeats_the_base_run() {
    let mut spec = mc_spec(4, 0.0);
    spec.random_noise_seeds = false;
    let result = spec
        .run(2, &AtomicBool::new(false), &AtomicUsize::new(0))
        .unwrap();
    let mut base = spec.base.clone();
    base.set_duration(2.0);
    let single = run_one(&base);
    for r in &result.runs {
        assert_eq!(r.value.to_bits(), single.metrics.rms_error_m.to_bits());
        assert_eq!(spec.scenario_of_run(r.index).unwrap(), base);
    }
    let hist = result.histogram(10);
    assert_eq!(hist.len(), 1, "all values equal: one bin");
    assert_eq!(hist[0].count, 4);
    assert_eq!(hist[0].representative_run, Some(0));
}

#[test]
fn cancel_before_the_start_runs_nothing() {
    let jobs = small_sweep().jobs().unwrap();
    let progress = AtomicUsize::new(0);
    let results = run_all(&jobs, 2, &AtomicBool::new(true), &progress);
    assert!(results.iter().all(Option::is_none));
    assert_eq!(progress.load(Ordering::SeqCst), 0);
}

#[test]
fn cancel_stops_every_thread_within_one_check_interval() {
    let mut spec = small_sweep();
    spec.x.steps = 8;
    // 16 runs of 100 000 steps: far more than the watcher lets run, however the test
    // threads are scheduled.
    spec.duration_secs = 100.0;
    let jobs = spec.jobs().unwrap();
    let threads = 2;
    let (cancel, progress) = (AtomicBool::new(false), AtomicUsize::new(0));
    let (results, at_cancel) = std::thread::scope(|scope| {
        let watcher = scope.spawn(|| {
            while progress.load(Ordering::SeqCst) < 3000 {
                std::hint::spin_loop();
            }
            cancel.store(true, Ordering::SeqCst);
            progress.load(Ordering::SeqCst)
        });
        let results = run_all(&jobs, threads, &cancel, &progress);
        (results, watcher.join().unwrap())
    });
    let total = progress.load(Ordering::SeqCst);
    assert!(
        total <= at_cancel + threads * CANCEL_CHECK_STEPS as usize,
        "{total} steps after cancelling at {at_cancel}"
    );
    assert!(total < 1_600_000, "cancelled before the end");
    assert!(results.iter().any(Option::is_none));
    // What finished is what the individual run gives.
    for (job, r) in jobs.iter().zip(&results) {
        if let Some(r) = r {
            assert_eq!(r, &run_one(job));
        }
    }
}

/// The error of `result`, which must name `field` and, in its message, `words`.
fn rejects<T: std::fmt::Debug>(result: Result<T, SimError>, field: &str, words: &str) {
    let err = result.expect_err(field);
    assert_eq!(err.field(), Some(field), "{err}");
    let text = err.to_string();
    assert!(text.contains(words), "`{text}` lacks `{words}`");
}

#[test]
fn bad_sweeps_are_rejected_by_field() {
    let with = |edit: &dyn Fn(&mut SweepSpec)| {
        let mut s = small_sweep();
        edit(&mut s);
        s.validate()
    };
    for steps in [0, 1, 41, usize::MAX] {
        rejects(with(&|s| s.x.steps = steps), "sweep.x.steps", "[2, 40]");
    }
    rejects(with(&|s| s.y.steps = 1000), "sweep.y.steps", "[2, 40]");
    for bad in [f64::NAN, f64::INFINITY, -5.0, 1e300] {
        rejects(with(&|s| s.x.min = bad), "sweep.x.min", "(0, 1000]");
    }
    rejects(
        with(&|s| s.y.max = f64::NEG_INFINITY),
        "sweep.y.max",
        "[0, 1000]",
    );
    rejects(
        with(&|s| (s.x.min, s.x.max) = (70.0, 30.0)),
        "sweep.x.max",
        "greater than",
    );
    rejects(with(&|s| s.x.max = s.x.min), "sweep.x.max", "greater than");
    rejects(
        with(&|s| s.x.param = "controller.smc.lamda".into()),
        "sweep.x.param",
        "controller.smc.lambda[0]",
    );
    rejects(
        with(&|s| s.x.param = "duration_secs".into()),
        "sweep.x.param",
        "dt_secs",
    );
    rejects(
        with(&|s| s.y.param = "controller.smc.lambda[1]".into()),
        "sweep.y.param",
        "does not set",
    );
    for d in [0.0, -1.0, f64::NAN, 1e9] {
        rejects(
            with(&|s| s.duration_secs = d),
            "sweep.duration_secs",
            "(0, 600]",
        );
    }
    // A windowed metric needs a run that reaches the window.
    rejects(
        with(&|s| s.base.metrics.window_start_secs = 5.0),
        "sweep.duration_secs",
        "window_start_secs",
    );
    rejects(
        with(&|s| s.base.plant.shell_mass_kg = -1.0),
        "sweep.base.plant.shell_mass_kg",
        "(0, 1000]",
    );
    // A corner of the grid that breaks a scenario rule is named with its values.
    rejects(
        with(&|s| {
            s.x = Axis {
                param: "plant.pendulum_length_m".into(),
                min: 0.05,
                max: 0.5,
                steps: 2,
            }
        }),
        "sweep.base.plant.pendulum_length_m",
        "at plant.pendulum_length_m = 0.5",
    );
    // 40 × 40 runs of 600 s: too many steps.
    let huge = with(&|s| {
        s.x.steps = 40;
        s.y.steps = 40;
        s.duration_secs = 600.0;
        s.base.metrics.window_end_secs = 600.0;
    });
    rejects(huge, "sweep", &MAX_BATCH_STEPS.to_string());
    // JSON: unknown fields, wrong types and versions.
    let json = small_sweep().to_json();
    assert_eq!(SweepSpec::from_json(&json).unwrap(), small_sweep());
    let unknown = json.replacen("\"metric\"", "\"metrik\"", 1);
    assert!(
        SweepSpec::from_json(&unknown)
            .unwrap_err()
            .to_string()
            .contains("metrik")
    );
    let negative = json.replacen("\"steps\": 3", "\"steps\": -3", 1);
    assert_eq!(
        SweepSpec::from_json(&negative).unwrap_err().field(),
        Some("x.steps")
    );
    let version = json.replacen("\"version\": 1", "\"version\": 9", 1);
    assert!(matches!(
        SweepSpec::from_json(&version),
        Err(SimError::UnsupportedVersion { found: 9, .. })
    ));
}

#[test]
fn progress_is_best_when_highest_and_the_cost_counts_it() {
    // A governor share sweep: the slowest cell has the least progress, the best is not it.
    let mut spec = small_sweep();
    spec.base.reference.governor.enabled = true;
    spec.metric = Metric::ProgressShare;
    spec.x = Axis {
        param: "reference.governor.accel_share".into(),
        min: 0.01,
        max: 1.0,
        steps: 3,
    };
    let result = spec
        .run(1, &AtomicBool::new(false), &AtomicUsize::new(0))
        .unwrap();
    let (bx, _, best) = result.best().unwrap();
    assert!(
        result.values.iter().all(|&v| v <= best),
        "{:?}",
        result.values
    );
    assert_ne!(bx, 0, "the slowest governor is not the best progress");
    // The worst is the least progress, the other end of the same ranking.
    let (_, _, worst) = result.worst().unwrap();
    assert!(
        result.values.iter().all(|&v| v >= worst) && worst < best,
        "{:?}",
        result.values
    );
    // The cost metric counts progress: the crawling governor does not win it.
    spec.metric = Metric::Cost;
    let cost = SweepResult::new(spec.clone(), result.outcomes.clone());
    assert_ne!(cost.best().unwrap().0, 0, "{:?}", cost.values);
}

#[test]
fn specs_state_their_base_and_parameters_that_change_it() {
    let json: serde_json::Value = serde_json::from_str(&small_sweep().to_json()).unwrap();
    let without = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = json.clone();
        edit(&mut v);
        SweepSpec::from_json(&v.to_string())
            .unwrap_err()
            .to_string()
    };
    let no_base = without(&|v| drop(v.as_object_mut().unwrap().remove("base")));
    assert!(no_base.contains("base"), "{no_base}");
    let no_version = without(&|v| drop(v["base"].as_object_mut().unwrap().remove("version")));
    assert!(no_version.contains("at `base.version`"), "{no_version}");
    let array = without(&|v| v["base"]["plant"] = serde_json::json!([3, 2, 0.2, 0.075, 9.81]));
    assert!(array.contains("base.plant"), "{array}");
    let axis = without(&|v| v["x"] = serde_json::json!(["controller.smc.lambda", 30, 70, 3]));
    assert!(axis.contains("at `x`: expected an object"), "{axis}");
    let version = without(&|v| v["version"] = serde_json::json!(9));
    assert!(version.starts_with("sweep spec version 9"), "{version}");
    // An axis the base does not use: tilt-cascade gains on the SMC, noise with noise off.
    let mut cascade = small_sweep();
    cascade.x.param = "controller.cascade.tilt_lambda".into();
    (cascade.x.min, cascade.x.max) = (1.0, 5.0);
    rejects(cascade.check(), "sweep.x.param", "are identical");
    let mut noise = small_sweep();
    assert!(!noise.base.noise.enabled);
    noise.y = Axis {
        param: "noise.power".into(),
        min: 0.0,
        max: 1e-6,
        steps: 2,
    };
    rejects(noise.check(), "sweep.y.param", "are identical");
    assert!(small_sweep().check().is_ok());
    let mut tune = tune_spec();
    tune.params[1].param = "controller.fl.kp".into();
    rejects(tune.check(), "tune.params[1].param", "are identical");
    assert!(tune_spec().check().is_ok());
}

#[test]
fn bad_tunes_and_monte_carlos_are_rejected_by_field() {
    let tune = |edit: &dyn Fn(&mut TuneSpec)| {
        let mut s = tune_spec();
        edit(&mut s);
        s.validate()
    };
    rejects(tune(&|s| s.params.clear()), "tune.params", "1 to 8");
    rejects(
        tune(&|s| {
            let p = s.params[1].clone();
            s.params = vec![p; 9];
        }),
        "tune.params",
        "1 to 8",
    );
    rejects(
        tune(&|s| s.params[1].param = "controller.smc.lambda[0]".into()),
        "tune.params[1].param",
        "tune.params[0]",
    );
    rejects(
        tune(&|s| s.params[1].min = f64::NAN),
        "tune.params[1].min",
        "[0, 100]",
    );
    rejects(
        tune(&|s| s.params[0].max = 1e6),
        "tune.params[0].max",
        "(0, 1000]",
    );
    rejects(
        tune(&|s| s.params[0].max = 1.0),
        "tune.params[0].max",
        "greater than",
    );
    rejects(
        tune(&|s| s.params[0].param = "nope".into()),
        "tune.params[0].param",
        "controller.smc.k",
    );
    for n in [0, 501, u32::MAX] {
        rejects(
            tune(&|s| s.max_iterations = n),
            "tune.max_iterations",
            "[1, 500]",
        );
    }
    rejects(
        tune(&|s| s.cost.torque_weight = -1.0),
        "tune.cost.torque_weight",
        "[0, 1000000000]",
    );
    rejects(
        tune(&|s| s.cost.divergence_penalty = f64::INFINITY),
        "tune.cost.divergence_penalty",
        "finite",
    );
    rejects(
        tune(&|s| (s.cost.error_weight, s.cost.torque_weight) = (0.0, 0.0)),
        "tune.cost.error_weight",
        "greater than 0",
    );
    rejects(
        tune(&|s| {
            s.params = [
                "observer.rbf.width",
                "observer.rbf.learning_rate",
                "observer.rbf.sigma",
                "observer.rbf.filter_pole_radps",
                "controller.smc.lambda",
                "controller.smc.k",
                "controller.smc.gamma",
                "controller.torque_limit_nm",
            ]
            .map(|p| Bound {
                param: p.into(),
                min: 0.5,
                max: 1.0,
            })
            .to_vec();
            s.max_iterations = 500;
            s.duration_secs = 60.0;
            s.base.metrics.window_end_secs = 60.0;
        }),
        "tune",
        "at most 200000000 steps",
    );

    let mc = |edit: &dyn Fn(&mut MonteCarloSpec)| {
        let mut s = mc_spec(5, 10.0);
        edit(&mut s);
        s.validate()
    };
    for n in [0, 10_001] {
        rejects(mc(&|s| s.runs = n), "montecarlo.runs", "[1, 10000]");
    }
    for p in [-1.0, 50.5, f64::NAN, f64::INFINITY] {
        rejects(
            mc(&|s| s.spread_percent = p),
            "montecarlo.spread_percent",
            "[0, 50]",
        );
    }
    rejects(
        mc(&|s| s.duration_secs = -2.0),
        "montecarlo.duration_secs",
        "(0, 600]",
    );
    rejects(
        mc(&|s| {
            s.runs = 10_000;
            s.duration_secs = 60.0;
            s.base.metrics.window_end_secs = 60.0;
        }),
        "montecarlo",
        "at most 200000000 steps",
    );
    rejects(
        mc_spec(5, 10.0).scenario_of_run(5),
        "montecarlo.run",
        "[0, 5)",
    );
}
