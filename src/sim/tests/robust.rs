//! Keeping the pendulum down on every path: feasibility, the speed governor and the tilt
//! cascade.
//!
//! A pendulum drive accelerates the robot only by leaning its pendulum, so a tilt limit
//! `δ_max` bounds the acceleration the robot can hold (its capacity, from eq. 17 at constant
//! tilt). Paths that ask for more on the clock — the figure-eight and the rounded square at
//! 1 rad/s — throw eq. 52's pendulum over the top. The governor slows the desired point where
//! the path asks too much; the cascade turns eq. 52's demand into a tilt within the limit and
//! makes the pendulum follow it, which also damps its swing. These tests check the behaviour
//! a user sees: no over-top on any path or perturbed plant, tilts within the limit, the path
//! followed to millimetres, the swing damped, and feasibility figures that a brute-force
//! simulation of a held tilt confirms.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

use std::sync::atomic::{AtomicBool, AtomicUsize};

use sphere_lab_sim::batch::montecarlo::MonteCarloSpec;
use sphere_lab_sim::batch::{Metric, SPEC_VERSION};
use sphere_lab_sim::capacity;
use sphere_lab_sim::control::ControllerKind;
use sphere_lab_sim::feasibility::Feasibility;
use sphere_lab_sim::model::{self, Axis, Model, State, Torque, rk4_step};
use sphere_lab_sim::params::{InputMap, RobotParams};
use sphere_lab_sim::presets::preset;
use sphere_lab_sim::reference::{PathShape, drawn};
use sphere_lab_sim::{Metrics, Scenario, SimError, Simulation};

fn run(s: Scenario) -> Simulation {
    let mut sim = Simulation::new(s).expect("valid scenario");
    sim.run_to_end().expect("no divergence");
    sim
}

/// The robust design (model-based observer, tilt cascade, governor) at the panel's default
/// size and tilt limit, on `shape` at `rate` from `start`.
fn robust(shape: PathShape, rate: f64, start: [f64; 2]) -> Scenario {
    let mut s = preset("fig4-7-corrected").unwrap();
    s.controller.kind = ControllerKind::TiltCascade;
    s.reference.governor.enabled = true;
    s.reference.shape = shape;
    s.reference.drawn = drawn::HAND_LOOP.to_vec();
    s.reference.angular_rate_radps = rate;
    s.initial.position_m = start;
    s
}

fn assert_kept_down(name: &str, m: &Metrics, max_tilt_rad: f64) {
    assert!(m.completed, "{name}: {m:?}");
    assert_eq!(m.over_top_count, 0, "{name}: {m:?}");
    assert!(
        m.max_tilt_rad <= max_tilt_rad + 0.2,
        "{name}: max tilt {}",
        m.max_tilt_rad
    );
    assert!(
        m.path_rms_error_m < 0.01,
        "{name}: path RMS {}",
        m.path_rms_error_m
    );
}

#[test]
fn every_path_shape_keeps_the_pendulum_down() {
    // Drive mode has no path (tests/drive.rs drives it).
    for shape in PathShape::ALL
        .into_iter()
        .filter(|&s| s != PathShape::Driven)
    {
        for rate in [1.0, 1.5] {
            for start in [[0.5, 0.0], [-1.0, -1.0]] {
                let s = robust(shape, rate, start);
                let limit = s.max_tilt_rad;
                let name = format!("{shape:?} at {rate} rad/s from {start:?}");
                assert_kept_down(&name, &run(s).metrics(), limit);
            }
        }
    }
}

/// The same paths that the corrected eq. 52 loses (the regression this design fixes).
#[test]
fn the_corrected_law_loses_the_figure_eight_and_the_robust_one_does_not() {
    let corrected = run_lenient(preset("corrected-figure-eight").unwrap());
    assert!(corrected.over_top_count > 0, "{corrected:?}");
    let robust = run(preset("robust-figure-eight").unwrap()).metrics();
    assert_kept_down("robust-figure-eight", &robust, 0.8);
    assert!(robust.progress_lag_secs > 1.0, "the governor slowed down");
}

fn run_lenient(s: Scenario) -> Metrics {
    let mut sim = Simulation::new(s).unwrap();
    let _ = sim.run_to_end();
    sim.metrics()
}

#[test]
fn every_robust_and_motor_preset_stays_down_and_on_its_path() {
    for name in [
        "robust-circle",
        "robust-drawn",
        "robust-figure-eight",
        "robust-rounded-square",
        "robust-fig10-11",
        "robust-on-reference",
        "motor-map",
        "motor-fig10-11",
        "motor-robust-circle",
        "motor-robust-figure-eight",
        "motor-robust-rounded-square",
    ] {
        let s = preset(name).unwrap();
        let limit = s.max_tilt_rad;
        assert_kept_down(name, &run(s).metrics(), limit);
    }
}

fn monte_carlo_over_tops(name: &str, spread_percent: f64, seed: u64) -> usize {
    let spec = MonteCarloSpec {
        version: SPEC_VERSION,
        base: preset(name).unwrap(),
        runs: 100,
        spread_percent,
        random_noise_seeds: false,
        seed,
        metric: Metric::PathRmsError,
        duration_secs: 20.0,
    };
    let result = spec
        .run(2, &AtomicBool::new(false), &AtomicUsize::new(0))
        .unwrap();
    result.runs.iter().filter(|r| r.over_top_count > 0).count()
}

#[test]
fn monte_carlo_of_the_robust_circle_sends_no_pendulum_over() {
    assert_eq!(monte_carlo_over_tops("robust-circle", 20.0, 1), 0);
    let at_30 = monte_carlo_over_tops("robust-circle", 30.0, 1);
    assert!(at_30 <= 2, "{at_30} of 100 runs over the top at ±30 %");
}

/// On the motor drive: ±20 % sends no pendulum over the top, ±30 % at most two of 100, on two
/// seeds; and the spread the model says every robot holds the plan for is below ±20 %, so the
/// feasibility line does not promise more than the Monte Carlo shows.
#[test]
fn monte_carlo_of_the_motor_robust_circle_keeps_its_pendulums_down() {
    for seed in [1, 5] {
        assert_eq!(monte_carlo_over_tops("motor-robust-circle", 20.0, seed), 0);
        let at_30 = monte_carlo_over_tops("motor-robust-circle", 30.0, seed);
        assert!(
            at_30 <= 2,
            "{at_30} of 100 runs over the top at ±30 % (seed {seed})"
        );
    }
    let held = Feasibility::of(&preset("motor-robust-circle").unwrap()).held_spread_percent;
    assert!(held > 5.0 && held < 20.0, "±{held} %");
}

/// On the 5° floor of `real-slope`, whose controller's model knows no slope: ±20 % sends no
/// pendulum over the top on two seeds.
#[test]
fn monte_carlo_on_the_slope_keeps_its_pendulums_down() {
    for seed in [1, 3] {
        assert_eq!(
            monte_carlo_over_tops("real-slope", 20.0, seed),
            0,
            "seed {seed}"
        );
    }
}

/// The motor-drive robust presets on every path shape, at 1 and 1.5 rad/s on the clock, from
/// (0.5, 0) and (−1, −1): the pendulum stays down and the robot within a centimetre of the path.
#[test]
fn the_motor_robust_design_holds_every_shape_rate_and_start() {
    for name in [
        "motor-robust-circle",
        "motor-robust-figure-eight",
        "motor-robust-rounded-square",
    ] {
        for rate in [1.0, 1.5] {
            for start in [[0.5, 0.0], [-1.0, -1.0]] {
                let mut s = preset(name).unwrap();
                s.reference.angular_rate_radps = rate;
                s.initial.position_m = start;
                let m = run(s).metrics();
                let at = format!("{name} at {rate} rad/s from {start:?}");
                assert_eq!(m.over_top_count, 0, "{at}");
                assert!(m.path_rms_error_m < 0.01, "{at}: {} m", m.path_rms_error_m);
            }
        }
    }
}

/// `|δ|` of the tilt that would hold the plant's current acceleration in steady state: the
/// "quasi-static lean" the swing oscillates about.
fn quasi_static_lean(model: &Model, axis: Axis, x: &State, u: &Torque) -> f64 {
    let accel = model::velocity(&model.derivative(x, u), model.radius())[axis.index()];
    let capacity = model.held_accel(axis, 1.5);
    let target = accel.abs().min(capacity.abs());
    let (mut lo, mut hi) = (0.0, 1.5);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if model.held_accel(axis, mid).abs() < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Started on the circle, already moving, with the pendulum hanging: eq. 52 leaves the swing
/// undamped; the cascade damps it and the pendulum settles on its lean into the turn.
#[test]
fn a_start_already_moving_has_its_swing_damped() {
    let s = preset("robust-on-reference").unwrap();
    let model = Model::new(s.plant, s.input_map);
    let sim = run(s);
    let m = sim.metrics();
    assert!(m.max_tilt_rad <= 0.8, "max tilt {}", m.max_tilt_rad);
    let mut swing: f64 = 0.0;
    for r in sim.records().iter().filter(|r| r.t_secs >= 10.0) {
        for axis in Axis::BOTH {
            let lean = quasi_static_lean(&model, axis, &r.x, &r.torque);
            swing = swing.max((r.tilt()[axis.index()].abs() - lean).abs());
        }
    }
    assert!(
        swing < 0.05,
        "the tilt swings {swing} rad about its lean after 10 s"
    );
}

#[test]
fn the_papers_noise_does_not_throw_the_robust_pendulum_over() {
    for seed in 1..=6 {
        let mut s = preset("robust-noise").unwrap();
        s.noise.seed = seed;
        let m = run(s).metrics();
        assert_eq!(m.over_top_count, 0, "seed {seed}: {m:?}");
        assert!(
            m.path_rms_error_m <= 0.015,
            "seed {seed}: {}",
            m.path_rms_error_m
        );
    }
}

/// Brute force: simulate the plant with a PID on the tilt until it holds `δ0`, and measure
/// the acceleration it then produces from the velocity's change.
fn held_by_simulation(model: &Model, delta0: f64) -> f64 {
    let dt = 1e-3;
    let mut x = State::zeros();
    x[model::ALPHA] = delta0;
    let (mut integral, mut v_at_start) = (0.0, 0.0);
    let settle = 3000;
    let measure = 2000;
    for k in 0..settle + measure {
        let tilt = x[model::ALPHA] - x[model::THETA];
        let rate = x[model::DALPHA] - x[model::DTHETA];
        let error = tilt - delta0;
        integral += error * dt;
        let tau = -(40.0 * error + 6.0 * rate + 200.0 * integral);
        let u = Torque::new(tau, 0.0);
        if k == settle {
            v_at_start = model::velocity(&x, model.radius()).x;
        }
        x = rk4_step(&x, dt, |x, _| model.derivative(x, &u));
    }
    let tilt = x[model::ALPHA] - x[model::THETA];
    assert!(
        (tilt - delta0).abs() < 1e-4,
        "the PID holds the tilt: {tilt}"
    );
    (model::velocity(&x, model.radius()).x - v_at_start) / (measure as f64 * dt)
}

#[test]
fn feasibility_agrees_with_a_held_tilt_on_the_model() {
    for map in InputMap::ALL {
        let model = Model::new(RobotParams::default(), map);
        for delta in [0.3, 0.6, 0.8, 1.0] {
            let simulated = held_by_simulation(&model, delta);
            let formula = model.held_accel(Axis::X, delta);
            assert!(
                (simulated - formula).abs() < 2e-3 * formula.abs().max(0.1),
                "{map:?} at {delta} rad: simulated {simulated}, formula {formula}"
            );
            assert_eq!(capacity::capacity(&model, delta), formula.abs());
        }
    }
    // Through the scenario: the motor holds less than the paper's map at the same limit.
    let mut s = Scenario::default();
    let paper = Feasibility::of(&s);
    s.input_map = InputMap::Motor;
    let motor = Feasibility::of(&s);
    assert!(motor.capacity_mps2 < 0.7 * paper.capacity_mps2);
}

fn rejected_field(s: &Scenario) -> String {
    match s.validate() {
        Err(SimError::InvalidParameter { field, .. }) => field,
        other => panic!("expected a rejected field, got {other:?}"),
    }
}

#[test]
fn bad_tilt_limits_and_governor_settings_are_rejected_by_name() {
    for bad in [
        0.0,
        -0.1,
        std::f64::consts::FRAC_PI_2,
        2.0,
        f64::NAN,
        f64::INFINITY,
    ] {
        let s = Scenario {
            max_tilt_rad: bad,
            ..Scenario::default()
        };
        assert_eq!(rejected_field(&s), "max_tilt_rad", "{bad}");
    }
    for bad in [0.0, 1.01, f64::NAN] {
        let mut s = Scenario::default();
        s.reference.governor.enabled = true;
        s.reference.governor.accel_share = bad;
        assert_eq!(
            rejected_field(&s),
            "reference.governor.accel_share",
            "{bad}"
        );
    }
    let mut s = Scenario::default();
    s.controller.cascade.tilt_lambda = f64::NAN;
    assert_eq!(rejected_field(&s), "controller.cascade.tilt_lambda");
}

/// An open stroke, followed there and back (a half-ellipse out and back, and a straight line),
/// keeps the pendulum down and the robot within a centimetre of the path: the governor slows
/// for the turn at each end.
#[test]
fn an_open_stroke_is_followed_there_and_back() {
    let arc: Vec<[f64; 2]> = (0..64)
        .map(|i| {
            let a = std::f64::consts::PI * f64::from(i) / 63.0;
            [a.cos(), 0.8 * a.sin() - 0.3]
        })
        .collect();
    let line: Vec<[f64; 2]> = (0..64).map(|i| [-1.0 + f64::from(i) / 31.5, 0.2]).collect();
    for (name, stroke) in [("half-ellipse", arc), ("line", line)] {
        let mut s = preset("robust-drawn").unwrap();
        s.reference.drawn = drawn::there_and_back(&stroke);
        let limit = s.max_tilt_rad;
        assert_kept_down(name, &run(s).metrics(), limit);
    }
}
