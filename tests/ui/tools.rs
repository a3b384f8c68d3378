//! The tools tabs: sweep, auto-tune and Monte Carlo, threaded and sliced.

use super::*;

/// A small sweep runs from its tab; a cell equals a single run at its gains; clicking a cell
/// loads its gains into the live simulation.
#[test]
fn sweep_runs_and_a_cell_loads_its_gains() {
    use sphere_lab::sim::batch::{run_one, set};
    let mut h = linked("preset=fig10-11-smc-corrected");
    h.run_steps(2);
    h.get_by_label("Gain sweep").click();
    h.run_steps(2);
    {
        let s = &mut h.state_mut().tools_mut().sweep.spec;
        (s.x.steps, s.y.steps, s.duration_secs) = (3, 2, 2.0);
        s.metric = sphere_lab::sim::batch::Metric::PeakTorque;
    }
    h.run_steps(1); // lay the changed form out before clicking
    h.get_by_label("Run sweep").click();
    h.run_steps(1);
    finish_job(&mut h, 2000);
    let result = h
        .state()
        .tools()
        .sweep
        .result
        .clone()
        .expect("a sweep result");
    assert_eq!(result.values.len(), 6);
    // Cell (2, 1) against a run of its own.
    let mut single = h.state().session().draft().clone();
    single.duration_secs = 2.0;
    set(&mut single, &result.spec.x.param, result.x_values[2]).unwrap();
    set(&mut single, &result.spec.y.param, result.y_values[1]).unwrap();
    let alone = run_one(&single).metrics.peak_torque_nm;
    assert_eq!(result.value(2, 1).to_bits(), alone.to_bits());
    // Click the top-right cell.
    h.run_steps(2);
    // For a screen reader: a named image that says the best and worst cells.
    let said = image_description(&h, "Gain sweep heatmap");
    assert!(
        said.starts_with("Heatmap of ") && said.contains(" Best "),
        "{said:?}"
    );
    let rect = marked(&h.ctx, "heatmap");
    let cell = egui::pos2(
        rect.max.x - rect.width() / 6.0,
        rect.min.y + rect.height() / 4.0,
    );
    h.hover_at(cell);
    h.run_steps(1);
    h.drag_at(cell);
    h.run_steps(1);
    h.drop_at(cell);
    h.run_steps(2);
    let gains = h.state().session().simulation().scenario().controller.smc;
    assert_eq!(gains.lambda, [result.x_values[2]; 2]);
    assert_eq!(gains.gamma, [result.y_values[1]; 2]);
}

#[test]
fn bad_sweep_input_is_named_and_nothing_runs() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Gain sweep").click();
    h.run_steps(2);
    type Spoil = fn(&mut sphere_lab::sim::batch::sweep::SweepSpec);
    let cases: [(&str, Spoil); 4] = [
        ("sweep.x.steps", |s| s.x.steps = 0),
        ("sweep.y.steps", |s| s.y.steps = 10_000),
        ("sweep.x.max", |s| (s.x.min, s.x.max) = (50.0, 10.0)),
        ("sweep.duration_secs", |s| s.duration_secs = -1.0),
    ];
    for (field, spoil) in cases {
        let good = h.state().tools().sweep.spec.clone();
        spoil(&mut h.state_mut().tools_mut().sweep.spec);
        h.get_by_label("Run sweep").click();
        h.run_steps(2);
        assert!(
            h.state().tools().job.is_none(),
            "{field}: a bad sweep must not start"
        );
        assert!(
            h.query_by_label_contains(field).is_some(),
            "{field}: the message names the field"
        );
        h.state_mut().tools_mut().sweep.spec = good;
    }
}

/// Cancel stops a long sweep at once and the app keeps drawing.
#[test]
fn a_sweep_is_cancelled_promptly() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Gain sweep").click();
    h.run_steps(2);
    {
        let s = &mut h.state_mut().tools_mut().sweep.spec;
        (s.x.steps, s.y.steps) = (40, 40);
    }
    h.get_by_label("Run sweep").click();
    h.run_steps(3);
    assert!(h.state().tools().job.is_some());
    let started = std::time::Instant::now();
    h.get_by_label("Cancel").click();
    h.run_steps(1);
    assert!(h.state().tools().job.is_none());
    assert!(
        started.elapsed().as_secs_f64() < 1.0,
        "cancel took {:?}",
        started.elapsed()
    );
    assert!(h.state().tools().sweep.result.is_none());
}

/// Auto-tune from the printed gains on the corrected design lowers the cost; "Apply best"
/// puts the best gains into the simulation.
#[test]
fn auto_tune_lowers_the_cost_and_applies_the_best() {
    let mut h = linked("preset=fig10-11-smc-corrected");
    h.run_steps(2);
    h.get_by_label("Auto-tune").click();
    h.run_steps(2);
    {
        let t = &mut h.state_mut().tools_mut().tune.spec;
        t.params.truncate(1);
        t.max_iterations = 4;
        t.duration_secs = 3.0;
    }
    h.run_steps(1); // lay the changed form out before clicking
    h.get_by_label("Run auto-tune").click();
    h.run_steps(1);
    finish_job(&mut h, 4000);
    let result = h
        .state()
        .tools()
        .tune
        .result
        .clone()
        .expect("a tune result");
    assert!(result.best_cost <= result.start_cost, "{result:?}");
    h.get_by_label("Apply best").click();
    h.run_steps(2);
    assert_eq!(
        h.state()
            .session()
            .simulation()
            .scenario()
            .controller
            .smc
            .lambda,
        [result.best_params[0]; 2]
    );
}

#[test]
fn monte_carlo_runs_from_its_tab() {
    let mut h = linked("preset=fig10-11-smc-corrected");
    h.run_steps(2);
    h.get_by_label("Monte Carlo").click();
    h.run_steps(2);
    {
        let m = &mut h.state_mut().tools_mut().montecarlo.spec;
        (m.runs, m.duration_secs, m.spread_percent) = (6, 2.0, 20.0);
        m.metric = sphere_lab::sim::batch::Metric::PeakTorque;
    }
    h.run_steps(1); // lay the changed form out before clicking
    h.get_by_label("Run Monte Carlo").click();
    h.run_steps(1);
    finish_job(&mut h, 2000);
    let error = format!("{:?}", h.state().tools().error);
    let result = h.state().tools().montecarlo.result.clone().expect(&error);
    assert_eq!(result.runs.len(), 6);
    assert!(h.query_by_label_contains("over the top").is_some());
    // Clicking a bar loads that bin's representative run, plant and all.
    h.run_steps(2);
    let said = image_description(&h, "Monte Carlo histogram");
    assert!(
        said.starts_with("Histogram of ") && said.contains("over 6 runs"),
        "{said:?}"
    );
    let middle = marked(&h.ctx, "histogramBar0").center();
    // The tab's 20 bins: the first holds the smallest value, so it is not empty.
    let run = result.histogram(20)[0].representative_run.unwrap();
    h.hover_at(middle);
    h.run_steps(1);
    h.drag_at(middle);
    h.run_steps(1);
    h.drop_at(middle);
    h.run_steps(2);
    let expected = result.scenario_of_run(run).unwrap();
    assert_eq!(
        h.state().session().simulation().scenario().plant,
        expected.plant
    );
    assert_eq!(h.state().session().simulation().time(), 0.0);
    h.state_mut().tools_mut().montecarlo.spec.runs = 0;
    h.run_steps(1);
    h.get_by_label("Run Monte Carlo").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains("montecarlo.runs").is_some());
}

/// Without worker threads (the web build) a job runs in slices of each frame; its result is
/// the threaded one's, and it reports its throughput while simulating.
#[test]
fn sliced_jobs_match_threaded_ones() {
    use sphere_lab::app::platform::{OpenedFile, Platform};
    struct NoThreads;
    impl Platform for NoThreads {
        fn save_file(&self, _: &str, _: &str, _: &[u8]) -> anyhow::Result<Option<String>> {
            anyhow::bail!("not here")
        }
        fn open_file(&self, _: &egui::Context) {}
        fn open_dropped(&self, _: &egui::DroppedFileHandle, _: &egui::Context) {}
        fn take_opened(&self) -> Option<anyhow::Result<OpenedFile>> {
            None
        }
        fn link_base(&self) -> String {
            String::new()
        }
    }
    let run = |platform: Box<dyn Platform>| {
        let options = AppOptions {
            fresh: true,
            link: Some("preset=fig10-11-smc-corrected".into()),
            ..AppOptions::default()
        };
        let mut h = Harness::builder()
            .with_size([1280.0, 800.0])
            .build_eframe(move |cc| SphereLabApp::new(cc, platform, options));
        h.run_steps(2);
        {
            let s = &mut h.state_mut().tools_mut().sweep.spec;
            (s.x.steps, s.y.steps, s.duration_secs) = (2, 2, 2.0);
            s.metric = sphere_lab::sim::batch::Metric::PeakTorque;
        }
        h.state_mut().run_sweep();
        finish_job(&mut h, 5000);
        let report = h.state().tools().last_run.unwrap();
        (h.state().tools().sweep.result.clone().unwrap(), report)
    };
    let (sliced, report) = run(Box::new(NoThreads));
    let (threaded, threaded_report) = run(Box::<Desktop>::default());
    assert_eq!(sliced.values, threaded.values);
    assert!(report.steps_per_busy_sec().is_some_and(|r| r > 0.0));
    assert_eq!(threaded_report.steps_per_busy_sec(), None);
    assert_eq!(report.steps, 4 * 2000);
}
