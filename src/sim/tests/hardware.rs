//! The motor (eqs. H1–H2) and the digital controller of `hardware.rs`.

mod common;

use common::rejected;
use sphere_lab_sim::hardware::{Motor, MotorConfig, Sampler, SamplingConfig};
use sphere_lab_sim::model::{State, Torque};
use sphere_lab_sim::observer::Output;
use sphere_lab_sim::params::InputMap;
use sphere_lab_sim::presets::preset;
use sphere_lab_sim::{Scenario, Simulation};

fn run(scenario: &Scenario) -> Simulation {
    let mut sim = Simulation::new(scenario.clone()).expect("valid scenario");
    let _ = sim.run_to_end();
    sim
}

fn motor_circle(secs: f64) -> Scenario {
    let mut s = preset("motor-robust-circle").expect("preset");
    s.duration_secs = secs;
    s
}

#[test]
fn the_delivered_torque_stays_on_the_motors_side_of_its_line() {
    let mut s = motor_circle(8.0);
    s.motor = MotorConfig {
        enabled: true,
        stall_torque_nm: 0.8,
        no_load_speed_radps: 6.0,
        torque_limit_nm: 0.6,
        time_constant_secs: 0.01,
    };
    let sim = run(&s);
    let motor = Motor::new(&s.motor, InputMap::Motor, s.dt_secs).expect("motor on");
    let mut bound = 0;
    for r in sim.records() {
        for (i, rate) in motor.rates(&r.x).into_iter().enumerate() {
            let (lo, hi) = motor.window(rate);
            let tau = r.torque[i];
            assert!(
                tau >= lo - 1e-12 && tau <= hi + 1e-12,
                "{tau} outside [{lo}, {hi}]"
            );
            assert!(tau.abs() <= s.motor.torque_limit_nm + 1e-12);
            if (tau - r.torque_cmd[i].clamp(lo, hi)).abs() > 1e-9 {
                bound += 1;
            }
        }
    }
    // The run asks for more than the motor gives (so the check checks something), and the
    // lag and the line are what make the difference.
    let demanded = sim
        .records()
        .iter()
        .map(|r| r.torque_cmd.amax())
        .fold(0.0, f64::max);
    assert!(demanded > s.motor.torque_limit_nm, "{demanded}");
    assert!(bound > 100, "{bound}");
}

#[test]
fn the_lag_answers_a_step_with_its_time_constant() {
    let config = MotorConfig {
        enabled: true,
        stall_torque_nm: 100.0,
        no_load_speed_radps: 1e3,
        torque_limit_nm: 100.0,
        time_constant_secs: 0.02,
    };
    let dt = 1e-3;
    let mut motor = Motor::new(&config, InputMap::Motor, dt).expect("motor on");
    let at_rest = State::zeros();
    let demand = Torque::new(2.0, -1.0);
    let t = config.time_constant_secs;
    for k in 0..200 {
        let got = motor.deliver(demand, &at_rest);
        // H2 from zero: τ_m(t) = τ_d (1 − e^{−t/T}); its mean over step k.
        let (a, b) = (k as f64 * dt, (k + 1) as f64 * dt);
        let mean = 1.0 - t / dt * ((-a / t).exp() - (-b / t).exp());
        let expected = demand * mean;
        assert!(
            (got - expected).amax() < 1e-12,
            "step {k}: {got} vs {expected}"
        );
    }
    // 63 % of the step after one time constant.
    let mut motor = Motor::new(&config, InputMap::Motor, dt).expect("motor on");
    let reached = (0..100)
        .map(|_| motor.deliver(demand, &at_rest).x / demand.x)
        .position(|share| share >= 1.0 - (-1.0f64).exp())
        .expect("reaches 63 %");
    assert!((reached as f64 * dt - t).abs() <= dt, "{reached} steps");
}

#[test]
fn a_motor_off_is_the_ideal_torque_source() {
    let s = motor_circle(2.0);
    let mut on = s.clone();
    // A motor far stronger than any demand, with no lag, changes nothing.
    on.motor = MotorConfig {
        enabled: true,
        stall_torque_nm: 1e3,
        no_load_speed_radps: 1e4,
        torque_limit_nm: 1e3,
        time_constant_secs: 0.0,
    };
    let a: Vec<_> = run(&s).records().iter().map(|r| r.x).collect();
    let b: Vec<_> = run(&on).records().iter().map(|r| r.x).collect();
    assert_eq!(a, b);
}

#[test]
fn a_controller_period_of_dt_changes_no_bit() {
    let mut s = preset("robust-circle").expect("preset");
    s.duration_secs = 3.0;
    let mut digital = s.clone();
    digital.sampling.period_secs = s.dt_secs;
    let a = run(&s);
    let b = run(&digital);
    assert_eq!(a.records(), b.records());
}

#[test]
fn at_a_10_ms_period_the_torque_is_held_for_10_steps() {
    let mut s = preset("robust-circle").expect("preset");
    s.duration_secs = 6.0;
    s.sampling.period_secs = 0.01;
    let sim = run(&s);
    let records = sim.records();
    assert!(sim.failure().is_none());
    for chunk in records.chunks(10) {
        assert!(chunk.iter().all(|r| r.torque == chunk[0].torque));
    }
    // …and changes between periods.
    let changes = records
        .chunks(10)
        .zip(records.chunks(10).skip(1))
        .filter(|(a, b)| a[0].torque != b[0].torque)
        .count();
    assert!(changes > records.len() / 10 - 5, "{changes}");
}

#[test]
fn encoders_read_whole_counts_late_by_the_delay() {
    let config = SamplingConfig {
        period_secs: 0.005,
        delay_periods: 2,
        encoder_counts: 4096,
    };
    let dt = 1e-3;
    let y0 = Output::new(0.1234, 0.5, -0.4321, 0.25);
    let mut sampler = Sampler::new(&config, dt, y0).expect("not ideal");
    let quantum = std::f64::consts::TAU / 4096.0;
    let mut ends = Vec::new();
    let mut inputs = Vec::new();
    for step in 1..=40u64 {
        let y = Output::new(0.01 * step as f64, 1.0, -0.02 * step as f64, 2.0);
        let update = sampler.observe(step, &y, &Torque::new(step as f64, 0.0), dt);
        assert_eq!(update.is_some(), step % 5 == 0);
        if let Some(p) = update {
            for angle in [p.end[0], p.end[2]] {
                let counts = angle / quantum;
                assert!((counts - counts.round()).abs() < 1e-9, "{angle}");
            }
            // The mean torque of the period's five steps, over 5 ms.
            assert!((p.torque.x - (step as f64 - 2.0)).abs() < 1e-12);
            assert!((p.dt_secs - 0.005).abs() < 1e-15);
            ends.push(p.end);
            inputs.push(y);
        }
    }
    // Two periods late: the reading at period k is the measurement of period k − 2.
    for k in 2..ends.len() {
        assert!((ends[k][0] - inputs[k - 2][0]).abs() <= quantum / 2.0 + 1e-12);
    }
}

#[test]
fn the_robust_circle_holds_at_100_hz_with_delay_and_encoders() {
    let mut s = preset("robust-circle").expect("preset");
    s.sampling = SamplingConfig {
        period_secs: 0.01,
        delay_periods: 1,
        encoder_counts: 4096,
    };
    let sim = run(&s);
    let m = sim.metrics();
    assert!(m.completed && m.over_top_count == 0, "{m:?}");
    assert!(m.path_rms_error_m < 0.02, "{}", m.path_rms_error_m);
}

#[test]
fn bad_drives_and_controllers_are_rejected_with_the_field_named() {
    let base = motor_circle(5.0);
    let with = |f: &dyn Fn(&mut Scenario)| {
        let mut s = base.clone();
        f(&mut s);
        rejected(&s)
    };
    assert_eq!(
        with(&|s| s.sampling.period_secs = 0.0025),
        "sampling.period_secs"
    );
    assert_eq!(
        with(&|s| s.sampling.period_secs = f64::NAN),
        "sampling.period_secs"
    );
    assert_eq!(
        with(&|s| s.sampling.encoder_counts = 3),
        "sampling.encoder_counts"
    );
    assert_eq!(
        with(&|s| s.sampling.delay_periods = 1000),
        "sampling.delay_periods"
    );
    assert_eq!(
        with(&|s| {
            s.motor.enabled = true;
            s.input_map = InputMap::Paper;
        }),
        "motor.enabled"
    );
    assert_eq!(
        with(&|s| {
            s.motor.enabled = true;
            s.motor.stall_torque_nm = 0.0;
        }),
        "motor.stall_torque_nm"
    );
    assert_eq!(
        with(&|s| s.motor.time_constant_secs = -0.1),
        "motor.time_constant_secs"
    );
}

#[test]
fn the_delivered_torque_keeps_the_current_limit_when_a_push_overspeeds_the_joint() {
    let motor_presets: Vec<Scenario> = sphere_lab_sim::presets::PRESETS
        .iter()
        .map(|p| preset(p.name).expect("preset"))
        .filter(|s| s.motor.enabled)
        .collect();
    assert!(motor_presets.len() >= 2, "{}", motor_presets.len());
    let mut overspeeds = 0;
    for base in &motor_presets {
        for impulse in [2.0, 10.0, 20.0] {
            let mut s = base.clone();
            s.duration_secs = s.duration_secs.min(6.0);
            s.metrics.window_start_secs = 0.0;
            s.metrics.window_end_secs = s.duration_secs;
            s.world.pushes = vec![sphere_lab_sim::world::PushConfig {
                time_secs: 2.0,
                impulse_ns: impulse,
                ..Default::default()
            }];
            let sim = run(&s);
            let motor = Motor::new(&s.motor, InputMap::Motor, s.dt_secs).expect("motor on");
            for r in sim.records() {
                let rates = motor.rates(&r.x);
                for (&tau, rate) in r.torque.iter().zip(rates) {
                    assert!(
                        tau.abs() <= s.motor.torque_limit_nm,
                        "{} at {impulse} N·s, t = {}: {tau} N·m past ±{}",
                        s.name,
                        r.t_secs,
                        s.motor.torque_limit_nm
                    );
                    if rate.abs() > s.motor.no_load_speed_radps {
                        overspeeds += 1;
                    }
                }
            }
        }
    }
    // The pushes do spin a joint past its no-load speed, where the limit used to give way.
    assert!(overspeeds > 0, "{overspeeds}");
}

#[test]
fn a_no_load_speed_that_empties_the_motor_is_refused() {
    let mut s = motor_circle(1.0);
    for bad in [1e-300, 0.5, 0.0, -3.0, f64::NAN] {
        s.motor.no_load_speed_radps = bad;
        assert_eq!(rejected(&s), "motor.no_load_speed_radps", "{bad}");
    }
}
