//! The side panel: presets, the clock, typed gains and their checks, the field table, files opened and dropped, and the warning when the simulation cannot keep up.

use super::*;

#[test]
fn every_preset_loads_from_the_panel() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    for p in PRESETS {
        h.get_by_label("preset").click();
        h.run_steps(2);
        // The list scrolls: bring the entry into view as a user would.
        h.get_by_label(p.title).scroll_to_me();
        h.run_steps(20);
        h.get_by_label(p.title).click();
        h.run_steps(2);
        assert_eq!(h.state().session().preset_name(), Some(p.name));
        assert_eq!(h.state().session().simulation().scenario().name, p.name);
        assert_eq!(time(&h), 0.0);
    }
}

#[test]
fn play_step_and_reset() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Play").click();
    h.run_steps(30);
    assert!(h.state().session().is_playing());
    let t = time(&h);
    assert!(t > 0.2, "30 frames of 1/60 s advance about 0.5 s, got {t}");
    h.get_by_label("Pause").click();
    h.run_steps(2);
    let paused = time(&h);
    h.run_steps(10);
    assert_eq!(time(&h), paused);
    h.get_by_label("+10 ms").click();
    h.run_steps(1);
    assert!((time(&h) - paused - 0.01).abs() < 1e-9);
    h.get_by_label("Reset").click();
    h.run_steps(1);
    assert_eq!(time(&h), 0.0);
    h.key_press(egui::Key::Period);
    h.run_steps(1);
    assert!((time(&h) - 0.001).abs() < 1e-12, "'.' steps 1 ms");
}

#[test]
fn a_gain_typed_in_the_panel_is_used_from_then_on() {
    let mut h = linked("preset=fig4-7-corrected");
    h.run_steps(2);
    h.get_by_label("+100 ms").click();
    h.run_steps(1);
    type_into(&mut h, "λ x", "12");
    let app = h.state();
    assert_eq!(
        app.session().draft().controller.smc.lambda[0],
        12.0,
        "{:?}",
        app.session().field_error()
    );
    assert_eq!(
        app.session().simulation().scenario().controller.smc.lambda[0],
        12.0
    );
    assert!(
        (time(&h) - 0.1).abs() < 1e-9,
        "a gain change does not restart the run"
    );
    // The next steps use λ = 12: S_x = ė_x + 12 e_x.
    h.get_by_label("+10 ms").click();
    h.run_steps(1);
    let r = *h.state().session().simulation().records().last().unwrap();
    let s_expected = r.error_rate.x + 12.0 * (r.position_hat.x - r.reference_pos.x);
    assert!((r.surface.x - s_expected).abs() < 1e-12);
}

#[test]
fn an_invalid_value_is_rejected_with_the_cores_message() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Robot").click();
    h.run_steps(2);
    let before = h.state().session().draft().clone();
    type_into(&mut h, "Ms", "-5");
    let app = h.state();
    let (field, message) = app.session().field_error().cloned().expect("rejected");
    assert_eq!(field, "plant.shell_mass_kg");
    assert!(message.contains("allowed"), "{message}");
    assert_eq!(app.session().draft(), &before, "never applied");
    assert!(
        h.query_by_label_contains("rejected: plant.shell_mass_kg")
            .is_some(),
        "message shown beside the field"
    );
    // Still running.
    h.get_by_label("Play").click();
    h.run_steps(10);
    assert!(time(&h) > 0.0);
}

#[test]
fn a_diverging_run_is_reported_and_the_app_stays_usable() {
    let mut h = linked("preset=fig4-7-printed&play=1");
    // 10 N·m spins the pendulum up until the run stops (about 2 s of simulated time).
    for _ in 0..400 {
        h.run_steps(10);
        if h.state().session().simulation().failure().is_some() {
            break;
        }
        let _ = h.state_mut();
    }
    let app = h.state();
    assert!(
        app.session().simulation().failure().is_some(),
        "still running at {}",
        time(&h)
    );
    assert!(!app.session().is_playing());
    assert!(app.notices().iter().any(|n| n.text.contains("diverged")));
    h.get_by_label("Reset").click();
    h.run_steps(1);
    assert_eq!(time(&h), 0.0);
    assert!(h.state().session().simulation().failure().is_none());
}

#[test]
fn bad_links_load_defaults_with_a_notice() {
    let mut h = linked("scenario=%%%");
    h.run_steps(2);
    let app = h.state();
    assert!(
        app.notices()
            .iter()
            .any(|n| n.text.contains("Link not loaded"))
    );
    assert_eq!(
        app.session().preset_name(),
        Some(sphere_lab::app::DEFAULT_PRESET)
    );
}

/// A user who picks the figure-eight is told before the run that it asks too much, fixes the
/// speed with one click, and can switch to the tilt cascade, whose gains and tilt limit are
/// edited like any other field.
#[test]
fn feasibility_and_the_tilt_cascade_work_from_the_panel() {
    use sphere_lab::sim::control::ControllerKind;
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Reference").click();
    h.run_steps(2);
    // (The path combo shares its label with the XY plot's legend.)
    h.state_mut()
        .session_mut()
        .try_edit("reference.shape", |d| {
            d.reference.shape = sphere_lab::sim::reference::PathShape::FigureEight;
        });
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("not feasible at this speed")
            .is_some(),
        "said before the run"
    );
    h.get_by_label_contains("use ω = ").click();
    h.run_steps(2);
    let f = *h.state().session().simulation().feasibility();
    assert!(f.feasible(), "{}", f.summary());
    assert!(h.state().session().draft().reference.angular_rate_radps < 1.0);
    h.get_by_label("control law").click();
    h.run_steps(2);
    h.get_by_label("tilt cascade (SMC, tilt-limited)").click();
    h.run_steps(2);
    assert_eq!(
        h.state().session().draft().controller.kind,
        ControllerKind::TiltCascade
    );
    assert!(h.query_by_label_contains("no field").is_none());
    h.get_by_label("λ_δ").scroll_to_me();
    h.run_steps(20);
    type_into(&mut h, "λ_δ", "20");
    assert_eq!(
        h.state().session().draft().controller.cascade.tilt_lambda,
        20.0
    );
    h.get_by_label("tilt limit δ_max").scroll_to_me();
    h.run_steps(20);
    type_into(&mut h, "tilt limit δ_max", "2");
    let (field, _) = h
        .state()
        .session()
        .field_error()
        .cloned()
        .expect("rejected");
    assert_eq!(field, "max_tilt_rad");
}

/// One source for every field: each number and switch the panel shows is named by a path of
/// the core's tables, and every numeric field of the core is reachable from the panel (the
/// union over the configurations that show different fields), with the cascade's gains and
/// the tilt limit among them.
#[test]
fn every_panel_field_is_in_the_cores_table_and_back() {
    use sphere_lab::sim::control::{ControllerKind, Switching, ZetaChoice};
    use sphere_lab::sim::observer::ObserverKind;
    use sphere_lab::sim::reference::PathShape;
    use std::collections::BTreeSet;
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    for section in [
        "Reference",
        "Initial conditions",
        "Robot",
        "Observer",
        "Noise",
        "Export and share",
    ] {
        h.get_by_label(section).scroll_to_me();
        h.run_steps(20);
        h.get_by_label(section).click();
        h.run_steps(2);
    }
    let mut shown = BTreeSet::new();
    let configurations: [fn(&mut sphere_lab::sim::Scenario); 6] = [
        |d| {
            d.controller.kind = ControllerKind::Smc;
            d.controller.smc.zeta.choice = ZetaChoice::Custom;
            d.controller.smc.switching = Switching::Tanh;
            d.observer.kind = ObserverKind::ModelBased;
            d.reference.governor.enabled = true;
            d.reference.soft_start = true;
        },
        |d| {
            d.controller.kind = ControllerKind::TiltCascade;
            d.reference.shape = PathShape::Line;
        },
        |d| d.controller.kind = ControllerKind::FeedbackLinearization,
        |d| {
            d.reference.shape = PathShape::Driven;
            d.reference.governor.enabled = false;
            d.reference.soft_start = false;
        },
        |d| d.noise.enabled = true,
        |d| {
            d.input_map = sphere_lab::sim::params::InputMap::Motor;
            d.motor.enabled = true;
            d.max_tilt_rad = 0.8;
        },
    ];
    for configure in configurations {
        h.state_mut()
            .session_mut()
            .try_edit("controller.kind", configure);
        assert!(h.state().session().field_error().is_none());
        h.run_steps(3);
        assert!(h.query_by_label_contains("no field").is_none());
        assert!(h.query_by_label_contains("no switch").is_none());
        shown.extend(h.state().panel_fields().iter().cloned());
    }
    let mut draft = h.state().session().draft().clone();
    let numbers: BTreeSet<String> = draft
        .numeric_fields()
        .into_iter()
        .map(|(f, _)| f.path)
        .collect();
    let switches: BTreeSet<String> = draft
        .switches_mut()
        .into_iter()
        .map(|(p, _, _)| p.to_string())
        .collect();
    for path in &shown {
        assert!(
            numbers.contains(path) || switches.contains(path),
            "the panel shows {path}, which the core does not know"
        );
    }
    let unreachable: Vec<_> = numbers
        .union(&switches)
        .filter(|p| !shown.contains(*p))
        .collect();
    assert!(unreachable.is_empty(), "not in the panel: {unreachable:?}");
}

/// A platform whose open dialog always answers with `answer`.
struct Picks {
    answer: Result<sphere_lab::app::platform::OpenedFile, String>,
    opened: std::cell::RefCell<Option<Result<sphere_lab::app::platform::OpenedFile, String>>>,
}

impl sphere_lab::app::platform::Platform for Picks {
    fn save_file(&self, _: &str, _: &str, _: &[u8]) -> anyhow::Result<Option<String>> {
        Ok(None)
    }
    fn open_file(&self, _: &egui::Context) {
        *self.opened.borrow_mut() = Some(self.answer.clone());
    }
    fn open_dropped(&self, _: &egui::DroppedFileHandle, _: &egui::Context) {}
    fn take_opened(&self) -> Option<anyhow::Result<sphere_lab::app::platform::OpenedFile>> {
        self.opened
            .borrow_mut()
            .take()
            .map(|r| r.map_err(anyhow::Error::msg))
    }
    fn link_base(&self) -> String {
        String::new()
    }
}

/// "Open…" and the O key load the file the dialog answers with; a bad file is named in the
/// notice and changes nothing.
#[test]
fn a_scenario_file_opens_from_the_dialog() {
    use sphere_lab::app::platform::OpenedFile;
    use sphere_lab::sim::presets::preset;
    let mut wanted = preset("fig10-11-smc-corrected").unwrap();
    wanted.name = "from a file".into();
    let file = OpenedFile {
        name: "mine.json".into(),
        text: wanted.to_json(),
    };
    let options = || AppOptions {
        fresh: true,
        ..AppOptions::default()
    };
    let mut h = Harness::builder()
        .with_size([1280.0, 800.0])
        .build_eframe(move |cc| {
            let platform = Picks {
                answer: Ok(file),
                opened: Default::default(),
            };
            SphereLabApp::new(cc, Box::new(platform), options())
        });
    h.run_steps(2);
    h.get_by_label("Export and share").scroll_to_me();
    h.run_steps(20);
    h.get_by_label("Export and share").click();
    h.run_steps(2);
    h.get_by_label("Open…").scroll_to_me();
    h.run_steps(20);
    h.get_by_label("Open…").click();
    h.run_steps(2);
    assert_eq!(h.state().session().draft(), &wanted);
    assert_eq!(h.state().session().preset_name(), None);
    assert!(notice_texts(&h).iter().any(|t| t == "Loaded mine.json."));

    let mut h = Harness::builder()
        .with_size([1280.0, 800.0])
        .build_eframe(move |cc| {
            let platform = Picks {
                answer: Ok(OpenedFile {
                    name: "broken.json".into(),
                    text: "{\"version\": 1, \"dt_secs\": -1}".into(),
                }),
                opened: Default::default(),
            };
            SphereLabApp::new(cc, Box::new(platform), options())
        });
    h.run_steps(2);
    let before = h.state().session().draft().clone();
    h.key_press(egui::Key::O);
    h.run_steps(2);
    assert_eq!(h.state().session().draft(), &before);
    let texts = notice_texts(&h);
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("broken.json not loaded:") && t.contains("dt_secs")),
        "{texts:?}"
    );
}

/// A file dropped on the window, as the desktop integration hands it over.
#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

/// A scenario JSON dropped on the window loads; one too large, not UTF-8, not a scenario or
/// not a plain file is refused with a message naming it.
#[test]
fn a_dropped_scenario_file_loads() {
    use sphere_lab::sim::presets::preset;
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    let mut drop = |name: &str, bytes: Option<Vec<u8>>| {
        let path = dir.path().join(name);
        match bytes {
            Some(bytes) => std::fs::write(&path, bytes).unwrap(),
            None => std::fs::create_dir(&path).unwrap(),
        }
        h.input_mut()
            .dropped_files
            .push(std::sync::Arc::new(Dropped(path)));
        h.run_steps(2);
        (h.state().session().draft().clone(), notice_texts(&h))
    };
    let mut wanted = preset("robust-circle").unwrap();
    wanted.name = "dropped".into();
    let (loaded, _) = drop("drop.json", Some(wanted.to_json().into_bytes()));
    assert_eq!(loaded, wanted);
    for (name, bytes, says) in [
        (
            "huge.json",
            Some(vec![b' '; 300 * 1024]),
            "is more than the 262144 bytes",
        ),
        (
            "latin1.json",
            Some(vec![b'{', 0xe9, b'}']),
            "is not UTF-8 text",
        ),
        ("list.json", Some(b"[]".to_vec()), "expected a JSON object"),
        ("folder.json", None, "it is a directory"),
    ] {
        let (draft, texts) = drop(name, bytes);
        assert_eq!(draft, wanted, "{name} changed the scenario");
        assert!(
            texts.iter().any(|t| t.contains(name) && t.contains(says)),
            "{name}: {texts:?}"
        );
    }
}

/// At 1× the shown time keeps real time (frames of 0.1 s here); when one frame may not take
/// the steps the speed asks for (10× at dt = 10 µs needs 100 000 steps per frame, the cap is
/// 10 000), the panel says how fast it really plays.
#[test]
fn the_panel_says_when_the_simulation_cannot_keep_up() {
    let mut h = linked("preset=fig4-7-corrected&play=1");
    h.run_steps(15);
    let pace = h
        .state()
        .session()
        .pace()
        .expect("a second and more played");
    assert!((pace - 1.0).abs() < 0.01, "{pace}");
    assert!(h.query_by_label_contains("instead of").is_none());
    let session = h.state_mut().session_mut();
    session.try_edit("dt_secs", |s| {
        s.dt_secs = 1e-5;
        s.duration_secs = 5.0;
    });
    assert_eq!(session.field_error(), None);
    session.set_speed(10.0);
    session.set_playing(true);
    h.run_steps(15);
    let pace = h.state().session().pace().unwrap();
    assert!(
        (pace - 1.0).abs() < 0.01,
        "10 000 steps of 10 µs per 0.1 s frame: {pace}"
    );
    assert!(
        h.query_by_label_contains("Playing at 1.00× instead of 10×")
            .is_some()
    );
}
