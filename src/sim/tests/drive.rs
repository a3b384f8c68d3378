//! Drive mode: a stick steers the desired point through the filter of `reference::drive`.
//! Whatever the stick does, the desired point never asks for more than the drive's limit and
//! the robust design keeps the pendulum down; a live drive, replayed from its scenario, is the
//! same run bit for bit.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

use sphere_lab_sim::presets::preset;
use sphere_lab_sim::reference::PathShape;
use sphere_lab_sim::reference::drive::{DriveCommand, MAX_COMMANDS};
use sphere_lab_sim::{Scenario, SimError, Simulation};

/// The robust drive preset with nothing recorded, `secs` long.
fn undriven(secs: f64) -> Scenario {
    let mut s = preset("robust-drive").unwrap();
    s.reference.drive.commands.clear();
    s.set_duration(secs);
    s
}

/// Full stick in one of eight directions, a new one every `every` steps, from a fixed
/// sequence that reverses often (the hardest moves for the filter).
fn full_stick(k: usize, every: usize) -> [f64; 2] {
    const TURNS: [usize; 12] = [0, 4, 1, 5, 2, 6, 3, 7, 7, 3, 0, 4];
    let angle = TURNS[(k / every) % TURNS.len()] as f64 * std::f64::consts::FRAC_PI_4;
    [angle.cos(), angle.sin()]
}

fn bits(sim: &Simulation) -> Vec<Vec<u64>> {
    sim.records()
        .iter()
        .map(|r| {
            r.x.iter()
                .chain(r.torque.iter())
                .chain(r.reference_pos.iter())
                .map(|v| v.to_bits())
                .collect()
        })
        .collect()
}

/// Full stick in every direction, changed every 0.5 s for 30 s: no over-top, the tilt within
/// reach of its limit, the desired point's acceleration never past the drive's limit (which
/// the feasibility reports and which is what the tilt limit holds less the feedback's share),
/// and the robot close behind it.
#[test]
fn no_stick_throws_the_robust_design_over() {
    let mut sim = Simulation::new(undriven(30.0)).unwrap();
    let dt = sim.scenario().dt_secs;
    let steps_per_move = (0.5 / dt).round() as usize;
    let mut k = 0;
    loop {
        sim.steer(full_stick(k, steps_per_move)).unwrap();
        k += 1;
        if !sim.step().unwrap() {
            break;
        }
    }
    let limit = sim.scenario().drive_accel_limit_mps2();
    let feasibility = sim.feasibility();
    assert!((feasibility.planned_accel_mps2 - limit).abs() < 1e-12);
    assert!(feasibility.feasible(), "{}", feasibility.summary());
    assert!(limit < feasibility.capacity_mps2);
    let records = sim.records();
    let peak = records
        .windows(2)
        .map(|w| ((w[1].reference_vel - w[0].reference_vel) / dt).norm())
        .fold(0.0, f64::max);
    assert!(peak <= limit * (1.0 + 1e-9), "asked {peak} m/s² of {limit}");
    assert!(
        peak > 0.5 * limit,
        "the reversals use the limit: {peak} of {limit}"
    );
    let m = sim.metrics();
    assert!(m.completed, "{m:?}");
    assert_eq!(m.over_top_count, 0, "{m:?}");
    assert!(m.max_tilt_rad < sim.scenario().max_tilt_rad + 0.1, "{m:?}");
    let worst = records
        .iter()
        .skip(1000)
        .map(|r| r.path_distance_m)
        .fold(0.0, f64::max);
    assert!(
        worst < 0.1,
        "the robot fell {worst} m behind the desired point"
    );
    // The desired point went somewhere, though the moves mostly undo each other.
    let travelled: f64 = records
        .windows(2)
        .map(|w| (w[1].reference_pos - w[0].reference_pos).norm())
        .sum();
    assert!(travelled > 1.0, "{travelled} m");
}

/// A live drive lands in the scenario: a fresh run of the scenario it ended with (what a
/// share link or the history replays) is the same run bit for bit, and differs from the run
/// without the drive.
#[test]
fn a_live_drive_replays_bit_for_bit() {
    let mut live = Simulation::new(undriven(6.0)).unwrap();
    let mut k = 0;
    while live.step().unwrap() {
        k += 1;
        // Moves at uneven instants, some within one step, some repeating the stick.
        if k % 377 == 0 || k % 1000 == 1 {
            live.steer(full_stick(k, 500)).unwrap();
            live.steer([0.3 * (k as f64).sin(), 0.2]).unwrap();
        }
        if k % 1500 == 0 {
            live.steer([0.3 * (k as f64).sin(), 0.2]).unwrap();
        }
    }
    let moves = live.scenario().reference.drive.commands.len();
    assert!(moves > 10, "{moves}");
    let text = live.scenario().to_json();
    let mut replayed = Simulation::new(Scenario::from_json(&text).unwrap()).unwrap();
    replayed.run_to_end().unwrap();
    assert_eq!(bits(&live), bits(&replayed));
    let mut still = Simulation::new(undriven(6.0)).unwrap();
    still.run_to_end().unwrap();
    assert_ne!(bits(&live), bits(&still));
}

/// Taking the stick during a recorded drive drops the moves recorded after now, and the run
/// goes on as the stick says.
#[test]
fn the_stick_takes_over_from_a_recorded_drive() {
    let recorded = preset("robust-drive").unwrap();
    let later = recorded
        .reference
        .drive
        .commands
        .iter()
        .filter(|c| c.time_secs > 3.0)
        .count();
    assert!(later > 0);
    let mut sim = Simulation::new(recorded.clone()).unwrap();
    while sim.time() < 3.0 {
        sim.step().unwrap();
    }
    sim.steer([-1.0, 0.0]).unwrap();
    let commands = &sim.scenario().reference.drive.commands;
    assert_eq!(
        commands.len(),
        recorded.reference.drive.commands.len() - later + 1
    );
    let last = commands.last().unwrap();
    assert_eq!(last.stick, [-1.0, 0.0]);
    assert!((last.time_secs - 3.0).abs() < 1e-9);
    for _ in 0..3000 {
        sim.step().unwrap();
    }
    assert!(sim.records().last().unwrap().reference_vel.x < -0.45);
}

#[test]
fn bad_sticks_and_drives_are_refused_by_name() {
    let mut sim = Simulation::new(undriven(2.0)).unwrap();
    for bad in [[1.0, 1.0], [f64::NAN, 0.0], [f64::INFINITY, 0.0]] {
        let err = sim.steer(bad).unwrap_err();
        assert_eq!(err.field(), Some("reference.drive.commands"), "{err}");
    }
    assert!(sim.scenario().reference.drive.commands.is_empty());
    // A stick on a run with a path.
    let mut circle = Simulation::new(preset("robust-circle").unwrap()).unwrap();
    let err = circle.steer([1.0, 0.0]).unwrap_err();
    assert_eq!(err.field(), Some("reference.shape"), "{err}");

    let field = |s: &Scenario| s.validate().unwrap_err().field().map(str::to_string);
    let mut s = undriven(2.0);
    s.reference.governor.enabled = true;
    assert_eq!(field(&s).as_deref(), Some("reference.governor.enabled"));
    let mut s = undriven(2.0);
    s.reference.soft_start = true;
    assert_eq!(field(&s).as_deref(), Some("reference.soft_start"));
    let mut s = undriven(2.0);
    s.reference.drive.commands = vec![
        DriveCommand {
            time_secs: 1.0,
            stick: [0.0, 1.0],
        },
        DriveCommand {
            time_secs: 0.5,
            stick: [0.0, 1.0],
        },
    ];
    assert_eq!(field(&s).as_deref(), Some("reference.drive.commands"));
    s.reference.drive.commands = vec![
        DriveCommand {
            time_secs: 0.0,
            stick: [0.0, 0.5],
        };
        MAX_COMMANDS + 1
    ];
    assert_eq!(field(&s).as_deref(), Some("reference.drive.commands"));
    // The stick's moves as arrays instead of objects are named, not read as fields in order.
    let mut value = serde_json::to_value(undriven(2.0)).unwrap();
    value["reference"]["drive"] = serde_json::json!({ "commands": [[0.0, [0.0, 1.0]]] });
    let err = Scenario::from_json(&value.to_string()).unwrap_err();
    assert!(
        matches!(&err, SimError::Json { path, .. } if path == "reference.drive.commands[0]"),
        "{err}"
    );
    // Moves kept on another shape are checked too.
    let mut s = preset("robust-circle").unwrap();
    s.reference.drive.commands = vec![DriveCommand {
        time_secs: f64::NAN,
        stick: [0.0, 0.0],
    }];
    assert_eq!(field(&s).as_deref(), Some("reference.drive.commands"));
    assert_eq!(
        undriven(2.0).reference.shape,
        PathShape::Driven,
        "the preset drives"
    );
}

/// The recorded drive of the preset moves the robot where its moves point.
#[test]
fn the_drive_preset_goes_where_its_stick_points() {
    let mut sim = Simulation::new(preset("robust-drive").unwrap()).unwrap();
    while sim.time() < 4.0 {
        sim.step().unwrap();
    }
    let at_4 = sim.records().last().unwrap().position;
    // 0.5 m/s along +Y from 0.5 s, less the filter's lag of 3/ω.
    assert!(at_4.y > 1.0 && at_4.x.abs() < 0.05, "{at_4}");
    sim.run_to_end().unwrap();
    let m = sim.metrics();
    assert_eq!(m.over_top_count, 0, "{m:?}");
    assert!(m.path_rms_error_m < 0.02, "{m:?}");
}

/// The largest scenario a user can make (the longest drawn path, the most stick moves and
/// pushes, every number at its longest) is within the size a scenario file and a share link
/// may have, and reads back as it was.
#[test]
fn the_largest_drive_fits_a_scenario_file() {
    use sphere_lab_sim::reference::drawn;
    use sphere_lab_sim::scenario::MAX_SCENARIO_BYTES;
    use sphere_lab_sim::world::{MAX_PUSHES, PushConfig};
    // Numbers whose shortest round-trip form has 17 significant digits.
    let long = |v: f64| v + v * f64::EPSILON * 3.0;
    let mut s = undriven(60.0);
    s.reference.drawn = (0..drawn::MAX_POINTS)
        .map(|i| {
            [
                long(-0.123_456_789 * (i % 7) as f64 - 1.0),
                long(0.1 * i as f64 / 77.0),
            ]
        })
        .collect();
    s.reference.drive.commands = (0..MAX_COMMANDS)
        .map(|i| DriveCommand {
            time_secs: long(0.01 + 0.05 * i as f64),
            stick: [long(-0.35), long(0.35)],
        })
        .collect();
    s.world.pushes = (0..MAX_PUSHES)
        .map(|i| PushConfig {
            time_secs: long(1.0 + i as f64),
            heading_rad: long(-1.1),
            ..PushConfig::default()
        })
        .collect();
    s.validate().unwrap();
    let text = s.to_json();
    assert!(
        text.len() <= MAX_SCENARIO_BYTES,
        "{} bytes of at most {MAX_SCENARIO_BYTES}",
        text.len()
    );
    assert_eq!(Scenario::from_json(&text).unwrap(), s);
}
