//! Bad input never panics and always names the field: every numeric scenario field set to
//! NaN, ±∞ or an absurdly large value, and a field of every section just outside the range
//! this test writes down for it, is rejected with that field's path and range;
//! malformed JSON, unknown fields and oversized text are rejected with a clear message;
//! random valid scenarios run without panicking (a divergence is a reported error).

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

use proptest::prelude::*;
use sphere_lab_sim::capacity::{check_tilt_limit, steepest_held_slope};
use sphere_lab_sim::model::Model;
use sphere_lab_sim::presets::{PRESETS, preset};
use sphere_lab_sim::scenario::MAX_SCENARIO_BYTES;
use sphere_lab_sim::world::PushConfig;
use sphere_lab_sim::{Scenario, SimError, Simulation};

/// A field as this test knows it, written out by hand from the documented ranges (not read
/// from the field table): its path, the range the message must state, and how to set it
/// directly in the scenario.
type Known = (&'static str, &'static str, fn(&mut Scenario, f64));

/// A representative field of every section of the scenario, both ends of its range, open and
/// closed ends alike.
const KNOWN: &[Known] = &[
    ("plant.shell_mass_kg", "(0, 1000]", |s, v| {
        s.plant.shell_mass_kg = v
    }),
    ("plant.pendulum_length_m", "(0, 10]", |s, v| {
        s.plant.pendulum_length_m = v
    }),
    ("plant.gravity_mps2", "(0, 100]", |s, v| {
        s.plant.gravity_mps2 = v
    }),
    (
        "nominal_mismatch.pendulum_length_pct",
        "[-90, 200]",
        |s, v| s.nominal_mismatch.pendulum_length_pct = v,
    ),
    ("world.slope_rad", "[0, 0.5]", |s, v| s.world.slope_rad = v),
    (
        "world.downhill_heading_rad",
        "[-6.283185307179586, 6.283185307179586]",
        |s, v| s.world.downhill_heading_rad = v,
    ),
    ("world.rolling_viscous_nspm", "[0, 100]", |s, v| {
        s.world.rolling_viscous_nspm = v
    }),
    ("world.pushes[0].impulse_ns", "[0, 100]", |s, v| {
        s.world.pushes[0].impulse_ns = v
    }),
    ("world.pushes[0].duration_secs", "[0.001, 5]", |s, v| {
        s.world.pushes[0].duration_secs = v
    }),
    ("motor.no_load_speed_radps", "[1, 10000]", |s, v| {
        s.motor.no_load_speed_radps = v
    }),
    ("motor.time_constant_secs", "[0, 1]", |s, v| {
        s.motor.time_constant_secs = v
    }),
    ("sampling.period_secs", "[0, 0.1]", |s, v| {
        s.sampling.period_secs = v
    }),
    ("reference.soft_start_secs", "[0.1, 60]", |s, v| {
        s.reference.soft_start_secs = v
    }),
    ("reference.governor.accel_share", "(0, 1]", |s, v| {
        s.reference.governor.accel_share = v
    }),
    ("reference.drive.max_speed_mps", "(0, 5]", |s, v| {
        s.reference.drive.max_speed_mps = v
    }),
    ("initial.velocity_mps[0]", "[-10, 10]", |s, v| {
        s.initial.velocity_mps[0] = v
    }),
    (
        "initial.tilt_rad[1]",
        "(-3.141592653589793, 3.141592653589793)",
        |s, v| s.initial.tilt_rad[1] = v,
    ),
    ("observer.poles[1].theta", "[-500, 0)", |s, v| {
        s.observer.poles[1].theta = v
    }),
    ("observer.poles[0].rate[2][1]", "[-500, 500]", |s, v| {
        s.observer.poles[0].rate[2][1] = v
    }),
    ("observer.rbf.learning_rate", "[0, 10000]", |s, v| {
        s.observer.rbf.learning_rate = v
    }),
    ("controller.smc.lambda[1]", "(0, 1000]", |s, v| {
        s.controller.smc.lambda[1] = v
    }),
    ("controller.smc.zeta.custom[2]", "[-100, 100]", |s, v| {
        s.controller.smc.zeta.custom[2] = v
    }),
    ("controller.cascade.tilt_k", "[0, 1000]", |s, v| {
        s.controller.cascade.tilt_k = v
    }),
    ("controller.fl.kd[0]", "[0, 1000]", |s, v| {
        s.controller.fl.kd[0] = v
    }),
    ("controller.torque_limit_nm", "(0, 1000]", |s, v| {
        s.controller.torque_limit_nm = v
    }),
    ("controller.safety.j_min", "(0, 100]", |s, v| {
        s.controller.safety.j_min = v
    }),
    ("noise.sample_time_secs", "(0, 10]", |s, v| {
        s.noise.sample_time_secs = v
    }),
    ("dt_secs", "[0.00001, 0.01]", |s, v| s.dt_secs = v),
    ("duration_secs", "(0, 600]", |s, v| s.duration_secs = v),
    ("max_tilt_rad", "(0, 1.5707963267948966)", |s, v| {
        s.max_tilt_rad = v
    }),
    ("metrics.window_end_secs", "(0, 600]", |s, v| {
        s.metrics.window_end_secs = v
    }),
    ("metrics.settle_threshold_m", "(0, 10]", |s, v| {
        s.metrics.settle_threshold_m = v
    }),
];

/// The ends of a range written as `[lo, hi]`, `(lo, hi]`, … : `(lo, lo_open, hi, hi_open)`.
fn ends(range: &str) -> (f64, bool, f64, bool) {
    let lo_open = range.starts_with('(');
    let hi_open = range.ends_with(')');
    assert!(lo_open || range.starts_with('['), "{range}");
    assert!(hi_open || range.ends_with(']'), "{range}");
    let (lo, hi) = range[1..range.len() - 1].split_once(", ").unwrap();
    (lo.parse().unwrap(), lo_open, hi.parse().unwrap(), hi_open)
}

/// Every preset, with a push so that the push's fields exist.
fn presets_with_a_push() -> Vec<(&'static str, Scenario)> {
    PRESETS
        .iter()
        .map(|p| {
            let mut s = p.scenario();
            if s.world.pushes.is_empty() {
                s.world.pushes.push(PushConfig::default());
            }
            s.validate()
                .unwrap_or_else(|e| panic!("preset {} invalid: {e}", p.name));
            (p.name, s)
        })
        .collect()
}

/// `s` is rejected as having `path` outside `range`, in a message that says so.
fn rejected_by_range(s: &Scenario, path: &str, range: &str) -> bool {
    s.validate().is_err_and(|err| {
        err.field() == Some(path)
            && err.to_string().starts_with(&format!("{path} = "))
            && err
                .to_string()
                .ends_with(&format!("is not allowed: a finite number in {range}"))
    })
}

/// The values just outside each known field's range (the next float beyond a closed end, an
/// open end itself) are rejected by the field's path with its range, and a closed end itself
/// is not rejected by the range: the field table's ranges, their ends and the message are
/// checked against this test's own list, so a range widened, narrowed or opened in the table
/// (or validation reading another field's value) fails here.
#[test]
fn fields_just_outside_their_documented_range_are_rejected_by_name() {
    // Every section of the field table has a field in the list above.
    let table = Scenario::default().numeric_fields();
    for (field, _) in &table {
        let section = field.path.split('.').next().unwrap();
        assert!(
            KNOWN
                .iter()
                .any(|(path, _, _)| path.split('.').next() == Some(section)),
            "no field of {section} (e.g. {}) in the test's list",
            field.path
        );
    }
    for (name, base) in presets_with_a_push() {
        for &(path, range, set) in KNOWN {
            let (lo, lo_open, hi, hi_open) = ends(range);
            let outside = [
                if lo_open { lo } else { lo.next_down() },
                if hi_open { hi } else { hi.next_up() },
            ];
            for bad in outside {
                let mut s = base.clone();
                set(&mut s, bad);
                assert!(
                    rejected_by_range(&s, path, range),
                    "{name}: {path} = {bad} gives {:?}",
                    s.validate()
                );
                assert!(Simulation::new(s).is_err());
            }
            for (end, open) in [(lo, lo_open), (hi, hi_open)] {
                if !open {
                    let mut s = base.clone();
                    set(&mut s, end);
                    assert!(
                        !rejected_by_range(&s, path, range),
                        "{name}: {path} = {end} is inside {range}"
                    );
                }
            }
        }
    }
}

/// NaN, ±∞ and ±1e300 lie outside every field's range: each is rejected in every field of
/// every preset with that field's path and range (the values do not come from the table).
#[test]
fn every_numeric_field_rejects_bad_values_by_name() {
    for (name, base) in presets_with_a_push() {
        let n = base.numeric_fields().len();
        assert!(n > 60, "only {n} fields");
        for i in 0..n {
            let field = base.numeric_fields()[i].0.clone();
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300] {
                let mut s = base.clone();
                *s.numeric_fields_mut()[i].1 = bad;
                let err = s
                    .validate()
                    .expect_err(&format!("{name}: {} = {bad} accepted", field.path));
                assert_eq!(err.field(), Some(field.path.as_str()), "{name}: {err}");
                let message = err.to_string();
                assert!(message.starts_with(&field.path), "{message}");
                assert!(
                    message.contains(&format!("allowed: {}", field.range)),
                    "{message}"
                );
                assert!(Simulation::new(s).is_err());
            }
        }
    }
}

#[test]
fn cross_field_rules_name_the_field() {
    type Modify = fn(&mut Scenario);
    let cases: [(&str, Modify); 8] = [
        ("plant.pendulum_length_m", |s| {
            s.plant.pendulum_length_m = 0.3
        }),
        ("observer.rbf.nodes", |s| s.observer.rbf.nodes = 0),
        ("observer.rbf.nodes", |s| s.observer.rbf.nodes = 1_000_000),
        ("duration_secs", |s| {
            s.dt_secs = 1e-5;
            s.duration_secs = 100.0;
        }),
        ("noise.sample_time_secs", |s| {
            s.noise.sample_time_secs = 1e-4
        }),
        ("metrics.window_start_secs", |s| {
            s.metrics.window_start_secs = 30.0
        }),
        ("controller.smc.zeta.custom", |s| {
            s.controller.smc.zeta.choice = sphere_lab_sim::control::ZetaChoice::Custom;
            s.controller.smc.zeta.custom = [1.0, 2.0, 1.0];
        }),
        ("name", |s| s.name = "x".repeat(500)),
    ];
    for (field, modify) in cases {
        let mut s = Scenario::default();
        modify(&mut s);
        let err = s.validate().expect_err(field);
        assert_eq!(err.field(), Some(field), "{err}");
    }
    let s = Scenario {
        version: 99,
        ..Scenario::default()
    };
    assert!(matches!(
        s.validate(),
        Err(SimError::UnsupportedVersion { found: 99, .. })
    ));
}

#[test]
fn malformed_json_is_a_clear_error() {
    let cases = [
        ("", ""),
        ("{", ""),
        ("[1, 2]", ""),
        (
            r#"{"version": 1, "plant": {"shell_mass_kg": "heavy"}}"#,
            "plant.shell_mass_kg",
        ),
        (
            r#"{"version": 1, "plant": {"shell_mass_kg": null}}"#,
            "plant.shell_mass_kg",
        ),
        (
            r#"{"version": 1, "controller": {"smc": {"lambda": [1]}}}"#,
            "controller.smc.lambda",
        ),
        (
            r#"{"version": 1, "observer": {"kind": "telepathy"}}"#,
            "observer.kind",
        ),
        (
            r#"{"version": 1, "plant": {"shell_mass_kg": 1e999}}"#,
            "plant.shell_mass_kg",
        ),
        (
            r#"{"version": 1, "observer": {"rbf": {"nodes": -3}}}"#,
            "observer.rbf.nodes",
        ),
    ];
    for (text, path) in cases {
        match Scenario::from_json(text) {
            Err(SimError::Json {
                path: got, message, ..
            }) => {
                assert!(got.contains(path), "{text}: path {got}");
                assert!(!message.is_empty());
            }
            other => panic!("{text}: {other:?}"),
        }
    }
}

#[test]
fn unknown_fields_are_rejected_with_their_place() {
    let err =
        Scenario::from_json(r#"{"version": 1, "plant": {"shell_mass_kg": 3, "colour": "red"}}"#)
            .unwrap_err();
    let message = err.to_string();
    assert!(
        message.contains("colour") && message.contains("plant"),
        "{message}"
    );
}

#[test]
fn oversized_text_is_rejected_before_parsing() {
    let text = format!("{{\"name\": \"{}\"}}", "a".repeat(MAX_SCENARIO_BYTES));
    assert!(matches!(
        Scenario::from_json(&text),
        Err(SimError::InputTooLarge { .. })
    ));
}

#[test]
fn presets_round_trip_through_json() {
    for p in PRESETS {
        let s = p.scenario();
        assert_eq!(Scenario::from_json(&s.to_json()).unwrap(), s, "{}", p.name);
    }
    assert!(matches!(
        preset("no-such-preset"),
        Err(SimError::UnknownPreset { .. })
    ));
}

/// A random scenario inside every field's range, with the cross-field rules repaired.
fn random_scenario(preset_index: usize, unit: &[f64]) -> Scenario {
    let mut s = PRESETS[preset_index % PRESETS.len()].scenario();
    for ((field, value), u) in s.numeric_fields_mut().into_iter().zip(unit.iter().cycle()) {
        let r = field.range;
        *value = r.lo + (r.hi - r.lo) * (0.001 + 0.998 * u);
    }
    for poles in &mut s.observer.poles {
        let limit = 0.45 / s.dt_secs;
        poles.theta = poles.theta.max(-limit);
        for p in &mut poles.rate {
            p[0] = p[0].max(-limit);
            p[1] = 0.0;
        }
    }
    s.plant.pendulum_length_m = s.plant.shell_radius_m * (0.05 + 0.8 * unit[0]);
    s.nominal_mismatch.pendulum_length_pct = s.nominal_mismatch.pendulum_length_pct.min(5.0);
    s.nominal_mismatch.shell_radius_pct = s.nominal_mismatch.shell_radius_pct.max(0.0);
    s.controller.smc.zeta.custom = [1.0, 0.2, 1.0];
    s.noise.sample_time_secs = s.noise.sample_time_secs.max(s.dt_secs);
    s.duration_secs = 2.0;
    s.dt_secs = s.dt_secs.max(1e-4);
    s.metrics.window_start_secs = 0.0;
    // The tilt limit must stay below the tilt where the nominal robot's held acceleration stops
    // growing (odd robots reach it before the horizontal).
    let nominal = Model::new(s.nominal_params(), s.input_map);
    while check_tilt_limit(&nominal, s.max_tilt_rad, "nominal").is_err() {
        s.max_tilt_rad *= 0.8;
    }
    // A floor the robot stands on, and a controller period of whole steps.
    let plant = Model::new(s.plant, s.input_map);
    s.world.slope_rad = s
        .world
        .slope_rad
        .min(0.9 * steepest_held_slope(&plant, s.max_tilt_rad));
    s.sampling.period_secs = (s.sampling.period_secs / s.dt_secs).floor() * s.dt_secs;
    s
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn random_valid_scenarios_never_panic(index in 0usize..64, unit in prop::collection::vec(0.0f64..1.0, 97)) {
        let s = random_scenario(index, &unit);
        prop_assert!(s.validate().is_ok(), "{:?}", s.validate());
        let mut sim = Simulation::new(s).map_err(|e| TestCaseError::fail(e.to_string()))?;
        match sim.run_to_end() {
            Ok(()) => prop_assert!(sim.records().iter().all(|r| r.x.iter().all(|v| v.is_finite()))),
            Err(SimError::Diverged { t_secs, .. }) => prop_assert!(t_secs > 0.0),
            Err(other) => prop_assert!(false, "unexpected {other}"),
        }
        let m = sim.metrics();
        prop_assert!(m.peak_torque_nm.is_finite());
    }
}

/// A drawn path needs a stroke of 3–1024 finite points within 50 m of the origin, a loop of
/// at least 10 cm: one point, a million, a NaN, a kilometre's stroke and none at all are each
/// refused by name.
#[test]
fn bad_drawn_paths_are_refused_by_name() {
    let base = preset("robust-drawn").unwrap();
    base.validate().unwrap();
    let stroke = |points: Vec<[f64; 2]>| {
        let mut s = base.clone();
        s.reference.drawn = points;
        s
    };
    let mut nan = base.reference.drawn.clone();
    nan[5][1] = f64::NAN;
    let kilometre: Vec<[f64; 2]> = (0..10).map(|i| [100.0 * f64::from(i), 0.0]).collect();
    for (what, s) in [
        ("one point", stroke(vec![[0.0, 0.0]])),
        ("a million points", stroke(vec![[0.1, 0.2]; 1_000_000])),
        ("a NaN", stroke(nan)),
        ("a kilometre", stroke(kilometre)),
        ("no points", stroke(Vec::new())),
    ] {
        let err = s.validate().expect_err(what);
        assert!(err.to_string().contains("reference.drawn"), "{what}: {err}");
        assert!(Simulation::new(s).is_err(), "{what}");
    }
    // Through JSON too: a document with a NaN in the stroke does not load.
    let json = base.to_json().replacen("-0.003", "1e999", 1);
    assert!(Scenario::from_json(&json).is_err());
}
