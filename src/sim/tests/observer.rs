//! Observers: pole placement on the linearization, convergence of the model-based observer,
//! the failure of the paper's eq. 25, and behaviour under parameter mismatch.
//!
//! The pendulum tilt is observable from the shell angle and rate only through the model's
//! coupling (gravity torque `Mp g h sin δ` acts on θ̈). Linear observability holds per axis,
//! so any set of poles can be placed; the printed observer, a chain of integrators, has
//! observability rank 4 of 8 and keeps four eigenvalues at 0.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

use nalgebra::{Complex, Matrix4};
use sphere_lab_sim::model::{Model, State, Torque, tilts};
use sphere_lab_sim::observer::paper::{self, paper_error_eigenvalues};
use sphere_lab_sim::observer::poles::{self, AxisGain, AxisPoles, sort_complex};
use sphere_lab_sim::observer::rbf::RbfConfig;
use sphere_lab_sim::observer::{ModelBasedObserver, Observer, ObserverKind, ObserverStep, measure};
use sphere_lab_sim::params::{InputMap, RobotParams};
use sphere_lab_sim::presets::preset;
use sphere_lab_sim::simulation::observer_gains;
use sphere_lab_sim::{Scenario, Simulation};

/// Jacobian of the X subsystem `[θ, θ̇, α, α̇]` of the full nonlinear model at rest, by central
/// differences — built independently of `Model::linearize_at_rest`.
fn plant_jacobian(model: &Model) -> Matrix4<f64> {
    let h = 1e-6;
    let mut a = Matrix4::zeros();
    for col in 0..4 {
        let mut plus = State::zeros();
        plus[col] = h;
        let f_plus = model.derivative(&plus, &Torque::zeros());
        let f_minus = model.derivative(&(-plus), &Torque::zeros());
        for row in 0..4 {
            a[(row, col)] = (f_plus[row] - f_minus[row]) / (2.0 * h);
        }
    }
    a
}

fn poles_of(theta: f64, rate: [[f64; 2]; 3]) -> AxisPoles {
    AxisPoles { theta, rate }
}

#[test]
fn achieved_eigenvalues_equal_requested_poles() {
    let sets = [
        poles_of(-1.0, [[-18.0, 0.0], [-20.0, 0.0], [-22.0, 0.0]]),
        poles_of(-5.0, [[-8.0, 0.0], [-12.0, 0.0], [-30.0, 0.0]]),
        poles_of(-2.0, [[-10.0, 4.0], [-10.0, -4.0], [-25.0, 0.0]]),
        poles_of(-40.0, [[-15.0, 0.0], [-6.0, 9.0], [-6.0, -9.0]]),
    ];
    for map in [InputMap::Paper, InputMap::Motor] {
        let model = Model::new(RobotParams::default(), map);
        let lin = model.linearize_at_rest();
        let a = plant_jacobian(&model);
        for poles in &sets {
            let gain = AxisGain::place(&lin, poles).expect("observable");
            // Error dynamics in plant coordinates: A − L C with C selecting θ and θ̇.
            let l = gain.in_plant_coordinates();
            let mut lc = Matrix4::zeros();
            for row in 0..4 {
                lc[(row, 0)] = l[row][0];
                lc[(row, 1)] = l[row][1];
            }
            let mut achieved: Vec<Complex<f64>> =
                (a - lc).complex_eigenvalues().iter().copied().collect();
            sort_complex(&mut achieved);
            let mut requested = poles.all().to_vec();
            sort_complex(&mut requested);
            for (got, want) in achieved.iter().zip(&requested) {
                assert!(
                    (got - want).norm() < 1e-6,
                    "{map:?} {poles:?}: {achieved:?}"
                );
            }
            // The core's own report agrees.
            let reported = gain.error_eigenvalues(&lin);
            for (got, want) in reported.iter().zip(&requested) {
                assert!((got - want).norm() < 1e-6);
            }
        }
    }
}

#[test]
fn invalid_pole_sets_are_rejected_with_the_field() {
    let cases: [(AxisPoles, &str); 4] = [
        (poles_of(0.5, [[-20.0, 0.0]; 3]), "observer.poles[0].theta"),
        (
            poles_of(-1.0, [[-20.0, 3.0], [-20.0, 0.0], [-20.0, 0.0]]),
            "observer.poles[0].rate",
        ),
        (
            poles_of(-1.0, [[-20.0, 3.0], [-20.0, 3.0], [-5.0, 0.0]]),
            "observer.poles[0].rate",
        ),
        (
            poles_of(-1.0, [[-900.0, 0.0], [-20.0, 0.0], [-20.0, 0.0]]),
            "observer.poles[0].rate[0][0]",
        ),
    ];
    for (poles, field) in cases {
        let mut s = Scenario::default();
        s.observer.poles[0] = poles;
        let err = s.validate().expect_err("invalid poles");
        assert_eq!(err.field(), Some(field), "{err}");
    }
}

#[test]
fn printed_observer_keeps_four_eigenvalues_at_zero() {
    let eig = paper_error_eigenvalues();
    // A repeated zero eigenvalue splits by about √ε numerically.
    let zeros = eig.iter().filter(|e| e.norm() < 1e-6).count();
    assert_eq!(zeros, 4, "{eig:?}");
}

#[test]
fn observability_ranks_are_four_of_eight_printed_and_full_from_the_model() {
    // Every zero eigenvalue of A − K0Cᵀ is a direction the outputs cannot correct.
    let zeros = paper_error_eigenvalues()
        .iter()
        .filter(|e| e.norm() < 1e-6)
        .count();
    assert_eq!(paper::observability_rank(), 8 - zeros);
    assert_eq!(paper::observability_rank(), 4);
    let lin = Model::new(RobotParams::default(), InputMap::Paper).linearize_at_rest();
    assert_eq!(poles::observability_rank(&lin), 4);
    // Without gravity's pull on the shell (a = 0) the tilt is invisible again.
    let blind = sphere_lab_sim::model::AxisLinearization { a: 0.0, ..lin };
    assert_eq!(poles::observability_rank(&blind), 2);
}

/// The observer alone, nominal = plant, fed the measurements and torques of a recorded
/// closed-loop run (full-state SMC joining the circle), starting 0.3 rad wrong about both
/// tilts. Returns `(t, max |δ̂ − δ|)` per step.
fn open_loop_tilt_recovery(theta_pole: f64, rate_pole: f64) -> Vec<(f64, f64)> {
    let mut s = preset("fig10-11-smc-corrected").unwrap();
    s.duration_secs = 5.0;
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end().unwrap();
    let records = sim.records();
    s.observer.poles = [poles_of(theta_pole, [[rate_pole, 0.0]; 3]); 2];
    let model = Model::new(s.plant, s.input_map);
    let gains = observer_gains(&s).unwrap();
    let mut x_hat0 = records[0].x;
    x_hat0[2] += 0.3;
    x_hat0[6] -= 0.3;
    let rbf = RbfConfig {
        enabled: false,
        ..RbfConfig::default()
    };
    let mut observer = ModelBasedObserver::new(model, x_hat0, gains, &rbf);
    let mut out = vec![(0.0, 0.3)];
    for pair in records.windows(2) {
        let (now, next) = (&pair[0], &pair[1]);
        observer.advance(&ObserverStep {
            y_start: &measure(&now.x),
            y_end: &measure(&next.x),
            u: &now.torque,
            dt: s.dt_secs,
            plant_next: &next.x,
        });
        out.push((
            next.t_secs,
            (tilts(observer.estimate()) - tilts(&next.x)).amax(),
        ));
    }
    out
}

fn worst_after(errors: &[(f64, f64)], t_from: f64) -> f64 {
    errors
        .iter()
        .filter(|(t, _)| *t >= t_from)
        .map(|(_, e)| *e)
        .fold(0.0, f64::max)
}

#[test]
fn tilt_estimate_recovers_within_ten_over_p_seconds() {
    for p in [-5.0, -10.0, -20.0, -30.0, -40.0] {
        for theta_pole in [-1.0, p] {
            let errors = open_loop_tilt_recovery(theta_pole, p);
            let deadline = 10.0 / -p;
            let worst = worst_after(&errors, deadline);
            assert!(
                worst < 0.01,
                "poles {theta_pole}/{p}: error {worst} after {deadline} s"
            );
        }
    }
}

/// In the corrected closed loop, with the default poles, the wrong initial estimate is
/// gone within 1 s.
#[test]
fn closed_loop_tilt_estimate_recovers_within_a_second() {
    let mut s = preset("fig4-7-corrected").unwrap();
    s.initial.estimate_tilt_error_rad = [0.3, -0.3];
    s.duration_secs = 5.0;
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end().unwrap();
    let errors: Vec<(f64, f64)> = sim
        .records()
        .iter()
        .map(|r| (r.t_secs, (tilts(&r.x_hat) - tilts(&r.x)).amax()))
        .collect();
    let worst = worst_after(&errors, 1.0);
    assert!(worst < 0.01, "{worst}");
}

#[test]
fn printed_observer_loses_the_pendulum() {
    // Printed observer, but the corrected controller on the true state, so only the
    // observer is on trial: its α estimate still drifts away.
    let mut s = preset("fig4-7-corrected").unwrap();
    s.observer.kind = ObserverKind::PaperLiteral;
    s.duration_secs = 5.0;
    let mut sim = Simulation::new(s).unwrap();
    let _ = sim.run_to_end();
    let worst = sim
        .records()
        .iter()
        .map(|r| (r.x_hat[2] - r.x[2]).abs())
        .fold(0.0, f64::max);
    assert!(worst > 1.0, "α error only {worst} rad");
}

struct MismatchResult {
    rms_m: f64,
    tilt_rms_rad: f64,
}

fn mismatch_run(rbf: bool) -> MismatchResult {
    let mut s = preset(if rbf {
        "observer-showcase"
    } else {
        "observer-showcase-rbf-off"
    })
    .unwrap();
    s.initial.estimate_tilt_error_rad = [0.0, 0.0];
    let mut sim = Simulation::new(s).unwrap();
    sim.run_to_end().unwrap();
    let m = sim.metrics();
    MismatchResult {
        rms_m: m.rms_error_m,
        tilt_rms_rad: m.tilt_estimate_rms_rad,
    }
}

#[test]
fn parameter_mismatch_still_tracks_and_rbf_helps() {
    let (on, off) = (mismatch_run(true), mismatch_run(false));
    for r in [&on, &off] {
        assert!(r.rms_m < 5e-3, "tracking RMS {}", r.rms_m);
        assert!(r.tilt_rms_rad < 0.1, "tilt RMS {}", r.tilt_rms_rad);
    }
    assert!(
        on.rms_m < 0.9 * off.rms_m,
        "RBF on {} vs off {}",
        on.rms_m,
        off.rms_m
    );
    assert!(
        on.tilt_rms_rad <= off.tilt_rms_rad * 1.01,
        "RBF on {} vs off {}",
        on.tilt_rms_rad,
        off.tilt_rms_rad
    );
}
