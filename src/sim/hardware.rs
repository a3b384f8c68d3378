//! The drive and the electronics beyond the paper: a motor with a torque–speed line, a current
//! limit and a torque lag, and a digital controller that reads quantised encoders every
//! period, late by whole periods. Both are off by default: the paper's ideal torque source and
//! a controller evaluated at every integration step on exact measurements.
//!
//! **Motor** (for the motor map `[−2τ, τ]`, whose axle turns at the drive rate
//! `ω = α̇ − 2θ̇`, [`InputMap::drive_rate`]). A DC motor's voltage limit gives the torque–speed
//! line and its current limit a torque limit:
//!
//! ```text
//! (H1) τ ∈ [clamp(−τ_s (1 + ω/ω₀), ±τ_lim), clamp(τ_s (1 − ω/ω₀), ±τ_lim)]
//! (H2) T τ̇_m = τ_d − τ_m
//! ```
//!
//! with `τ_s` the stall torque, `ω₀` the no-load speed, `τ_d` the demand (the controller's
//! torque after its saturation) and `τ_m` the torque the current loop has built up. Over each
//! step the demand is held, so H2 is solved exactly; the plant receives H2's mean over the step,
//! limited by H1 at the step's drive rate.
//!
//! **Digital controller.** Every `P = n dt` the encoders are read: each shell angle rounded to
//! a whole count of `2π / counts`. A reading reaches the controller `d` periods later; the
//! observer advances over the period on the readings (eq. 25 or the model-based observer, with
//! the torque the motor delivered over the period), the controller computes a new torque from
//! its estimate, and the torque is held until the next period.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::model::{Axis, State, Torque};
use super::observer::Output;
use super::params::InputMap;
use crate::math;

/// The motor between shell and pendulum.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotorConfig {
    /// Model the motor (only with the motor map): otherwise the paper's ideal torque source.
    pub enabled: bool,
    /// Stall torque `τ_s`, N·m.
    pub stall_torque_nm: f64,
    /// No-load speed `ω₀` of the shell–pendulum joint, rad/s.
    pub no_load_speed_radps: f64,
    /// Current limit as a torque `τ_lim`, N·m.
    pub torque_limit_nm: f64,
    /// Time constant `T` of the torque lag, s (0: none).
    pub time_constant_secs: f64,
}

impl Default for MotorConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            stall_torque_nm: 6.0,
            no_load_speed_radps: 30.0,
            torque_limit_nm: 4.0,
            time_constant_secs: 0.005,
        }
    }
}

/// The digital controller's clock and sensors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SamplingConfig {
    /// Controller period `P`, s: a whole multiple of `dt_secs`; 0 evaluates the controller at
    /// every integration step (the paper).
    pub period_secs: f64,
    /// Measurement delay in whole controller periods.
    pub delay_periods: u32,
    /// Encoder counts per revolution of the shell angles; 0 reads them exactly.
    pub encoder_counts: u32,
}

/// Most periods a measurement may be late.
pub const MAX_DELAY_PERIODS: u32 = 100;
/// Fewest and most encoder counts per revolution (besides 0, exact).
pub const ENCODER_COUNTS: std::ops::RangeInclusive<u32> = 16..=1 << 24;

impl SamplingConfig {
    /// The period in integration steps, when `period_secs` is a whole multiple of `dt_secs`
    /// (1 for a period of 0).
    pub fn period_steps(&self, dt_secs: f64) -> Option<u64> {
        if self.period_secs == 0.0 {
            return Some(1);
        }
        let n = (self.period_secs / dt_secs).round();
        ((n - self.period_secs / dt_secs).abs() < 1e-9 * n.max(1.0) && n >= 1.0).then_some(n as u64)
    }

    /// Whether this is the paper's continuous, exact controller.
    pub fn is_ideal(&self) -> bool {
        self.period_secs == 0.0 && self.delay_periods == 0 && self.encoder_counts == 0
    }
}

/// The motor of one run: the lag's state per axis.
#[derive(Clone, Debug)]
pub struct Motor {
    config: MotorConfig,
    map: InputMap,
    /// `e^{−dt/T}`.
    decay: f64,
    /// H2's mean over a step per unit of `τ_m − τ_d`: `(T/dt)(1 − e^{−dt/T})`.
    mean_share: f64,
    /// `τ_m` at the current instant.
    built_up: Torque,
}

impl Motor {
    /// The motor of `config` for steps of `dt_secs`, or `None` when it is off.
    pub fn new(config: &MotorConfig, map: InputMap, dt_secs: f64) -> Option<Self> {
        if !config.enabled {
            return None;
        }
        let t = config.time_constant_secs;
        let (decay, mean_share) = if t > 0.0 {
            let decay = math::exp(-dt_secs / t);
            (decay, t / dt_secs * (1.0 - decay))
        } else {
            (0.0, 0.0)
        };
        Some(Self {
            config: *config,
            map,
            decay,
            mean_share,
            built_up: Torque::zeros(),
        })
    }

    /// The torque the motor can deliver at drive rate `rate_radps`, N·m: H1's interval, an
    /// interval within `±τ_lim` always. Past the no-load speed the torque–speed line leaves
    /// the current limit's band (the motor is driven as a brake harder than its current
    /// allows): the current loop then holds the limit nearest to the line.
    pub fn window(&self, rate_radps: f64) -> (f64, f64) {
        let c = &self.config;
        let speed = rate_radps / c.no_load_speed_radps;
        let limit = c.torque_limit_nm;
        (
            (-c.stall_torque_nm * (1.0 + speed)).clamp(-limit, limit),
            (c.stall_torque_nm * (1.0 - speed)).clamp(-limit, limit),
        )
    }

    /// The drive rate `ω` of each axis in plant state `x`, rad/s.
    pub fn rates(&self, x: &State) -> [f64; 2] {
        Axis::BOTH.map(|axis| {
            let o = axis.offset();
            self.map.drive_rate(x[o + 1], x[o + 3])
        })
    }

    /// The torque delivered over the step that starts in plant state `x`, for the demand
    /// `demand` held over it; advances the lag to the step's end.
    pub fn deliver(&mut self, demand: Torque, x: &State) -> Torque {
        let rates = self.rates(x);
        let mut out = Torque::zeros();
        for i in 0..2 {
            let gap = self.built_up[i] - demand[i];
            let mean = demand[i] + gap * self.mean_share;
            self.built_up[i] = demand[i] + gap * self.decay;
            let (lo, hi) = self.window(rates[i]);
            out[i] = mean.clamp(lo, hi);
        }
        out
    }
}

/// The digital controller's readings: the delay line and the torque delivered since the last
/// reading.
#[derive(Clone, Debug)]
pub struct Sampler {
    period_steps: u64,
    /// `2π / counts`, rad, or `None` for exact readings.
    quantum_rad: Option<f64>,
    /// The readings of the last `delay + 1` periods, oldest first.
    readings: VecDeque<Output>,
    /// The delayed reading the observer last advanced to.
    last: Output,
    torque_sum: Torque,
}

/// One observer update of the digital controller: the readings at both ends of the period,
/// the mean torque over it, and its length.
pub struct PeriodReadings {
    /// The delayed reading at the period's start.
    pub start: Output,
    /// The delayed reading at its end.
    pub end: Output,
    /// The mean torque delivered over the period, N·m.
    pub torque: Torque,
    /// The period, s.
    pub dt_secs: f64,
}

impl Sampler {
    /// The sampler of `config` (validated), starting from the reading `y0`; `None` for the
    /// paper's ideal controller.
    pub fn new(config: &SamplingConfig, dt_secs: f64, y0: Output) -> Option<Self> {
        if config.is_ideal() {
            return None;
        }
        let quantum_rad = (config.encoder_counts > 0)
            .then(|| std::f64::consts::TAU / f64::from(config.encoder_counts));
        let mut sampler = Self {
            period_steps: config.period_steps(dt_secs).unwrap_or(1),
            quantum_rad,
            readings: VecDeque::new(),
            last: y0,
            torque_sum: Torque::zeros(),
        };
        sampler.last = sampler.read(y0);
        sampler.readings =
            std::iter::repeat_n(sampler.last, config.delay_periods as usize + 1).collect();
        Some(sampler)
    }

    /// Whether the controller computes a new torque at step `step`.
    pub fn is_update(&self, step: u64) -> bool {
        step.is_multiple_of(self.period_steps)
    }

    /// The encoders' reading of the measurement `y`: each shell angle to a whole count.
    fn read(&self, mut y: Output) -> Output {
        if let Some(q) = self.quantum_rad {
            for i in [0, 2] {
                y[i] = (y[i] / q).round() * q;
            }
        }
        y
    }

    /// Takes the step that ended at `step` with measurement `y` and torque `u` applied over
    /// it; at the end of a period, the readings the observer advances on.
    pub fn observe(
        &mut self,
        step: u64,
        y: &Output,
        u: &Torque,
        dt_secs: f64,
    ) -> Option<PeriodReadings> {
        self.torque_sum += u;
        if !self.is_update(step) {
            return None;
        }
        let reading = self.read(*y);
        self.readings.push_back(reading);
        self.readings.pop_front();
        let end = *self.readings.front()?;
        let n = self.period_steps as f64;
        let out = PeriodReadings {
            start: self.last,
            end,
            // One step's torque as it is: a sum of one would turn a −0 into +0.
            torque: if self.period_steps == 1 {
                *u
            } else {
                self.torque_sum / n
            },
            dt_secs: dt_secs * n,
        };
        self.last = end;
        self.torque_sum = Torque::zeros();
        Some(out)
    }
}
