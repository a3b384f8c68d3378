//! The speed governor: the desired point advances along the path by a progress variable
//! `s(t)` instead of the clock, slower where the path would ask for more acceleration than
//! the robot holds, or when the robot falls behind.
//!
//! With the path `P(s)` (the reference at clock time `s`) and the rate `r = ṡ`, the chain rule
//! gives the governed reference and its derivatives:
//!
//! ```text
//! G_d = P(s)
//! Ġ_d = P′ r
//! G̈_d = P″ r² + P′ ṙ
//! G⃛_d = P‴ r³ + 3 P″ r ṙ + P′ r̈
//! ```
//!
//! The rate follows a target `r*` through a critically damped third-order filter
//! (`(ω_g / (p + ω_g))³`), so `r`, `ṙ` and `r̈` are continuous: `G_d` is continuous up to its
//! jerk and the sliding-mode laws' `G̈_d` stays bounded. The target is
//!
//! ```text
//! r* = min(1, √(a_lim / â(s))) / (1 + (‖e‖ / e_lag)²)
//! ```
//!
//! with `â(s)` the largest per-axis path acceleration over the stretch of path the filter
//! needs to slow down for (`6/ω_g` seconds of progress ahead), `a_lim` a share of the
//! nominal robot's capacity at the tilt limit, and `‖e‖` the controller's distance to the
//! desired point.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::{PathShape, RefSample, Reference};
use crate::math;
use crate::model::rk4_step;

/// Samples of the path's acceleration over one period, for the look-ahead table.
const TABLE_SAMPLES: usize = 720;
/// Seconds of progress the governor looks ahead, times the filter's bandwidth.
const LOOKAHEAD_BANDWIDTHS: f64 = 6.0;

/// Settings of the speed governor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GovernorConfig {
    /// Advance the desired point by the governed progress instead of the clock.
    pub enabled: bool,
    /// Share of the nominal robot's capacity at the tilt limit that the path's demanded
    /// acceleration may use, 0–1 (the rest is left to the feedback). Typical: 0.6.
    pub accel_share: f64,
    /// Distance between the robot and the desired point at which the rate halves, m.
    /// Typical: 0.05.
    pub lag_m: f64,
    /// Bandwidth `ω_g` of the rate filter, rad/s. Typical: 2.
    pub bandwidth_radps: f64,
}

impl Default for GovernorConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            accel_share: 0.6,
            lag_m: 0.05,
            bandwidth_radps: 2.0,
        }
    }
}

/// The governor of one run: the progress `s`, its rate and the rate's two derivatives.
#[derive(Clone, Debug)]
pub struct Governor {
    config: GovernorConfig,
    /// `a_lim`, m/s².
    accel_limit_mps2: f64,
    /// `â` at evenly spaced progress over one period (empty for the line).
    ahead: Vec<f64>,
    /// The path's period in progress, s (0 for the line).
    period_secs: f64,
    /// `[s, r, ṙ, r̈]`.
    state: SVector<f64, 4>,
}

impl Governor {
    /// A governor for `reference` that lets the path use `config.accel_share` of
    /// `capacity_mps2` (the nominal robot's capacity at the tilt limit).
    pub fn new(config: GovernorConfig, reference: &Reference, capacity_mps2: f64) -> Self {
        let path = reference.config();
        let (ahead, period_secs) = match path.shape {
            // The scenario's rules keep the governor off a driven run.
            PathShape::Line | PathShape::Driven => (Vec::new(), 0.0),
            _ => {
                let period = std::f64::consts::TAU / path.angular_rate_radps;
                (
                    lookahead_table(reference, period, config.bandwidth_radps),
                    period,
                )
            }
        };
        let mut governor = Self {
            config,
            accel_limit_mps2: config.accel_share * capacity_mps2,
            ahead,
            period_secs,
            state: SVector::zeros(),
        };
        governor.state[1] = governor.feasible_rate(0.0);
        governor
    }

    /// The progress `s`: how far along the path (in the path's own clock) the desired point is, s.
    pub fn progress_secs(&self) -> f64 {
        self.state[0]
    }

    /// The rate `ṡ`, 0–1.
    pub fn rate(&self) -> f64 {
        self.state[1]
    }

    /// The path at the governed progress with its time derivatives, from `raw`, the path
    /// sampled at [`Self::progress_secs`] (derivatives in progress).
    pub fn governed(&self, raw: &RefSample) -> RefSample {
        let [r, r1, r2] = [self.state[1], self.state[2], self.state[3]];
        RefSample {
            pos: raw.pos,
            vel: raw.vel * r,
            acc: raw.acc * (r * r) + raw.vel * r1,
            jerk: raw.jerk * (r * r * r) + raw.acc * (3.0 * r * r1) + raw.vel * r2,
        }
    }

    /// The governed path sample of `reference` (see [`Self::governed`]).
    pub fn path(&self, reference: &Reference) -> RefSample {
        self.governed(&reference.path(self.progress_secs()))
    }

    /// Advances over `dt_secs` with the controller's distance to the desired point, m.
    pub fn advance(&mut self, dt_secs: f64, distance_m: f64) {
        let lag = distance_m / self.config.lag_m;
        let target = self.feasible_rate(self.state[0]) / (1.0 + lag * lag);
        let w = self.config.bandwidth_radps;
        let (w2, w3) = (w * w, w * w * w);
        self.state = rk4_step(&self.state, dt_secs, |x, _| {
            SVector::<f64, 4>::new(
                x[1],
                x[2],
                x[3],
                w3 * (target - x[1]) - 3.0 * w2 * x[2] - 3.0 * w * x[3],
            )
        });
    }

    /// `min(1, √(a_lim / â(s)))`.
    fn feasible_rate(&self, s: f64) -> f64 {
        if self.ahead.is_empty() {
            return 1.0;
        }
        let peak = self.ahead[math::periodic_cell(s, self.period_secs, TABLE_SAMPLES)];
        if peak <= self.accel_limit_mps2 {
            1.0
        } else {
            (self.accel_limit_mps2 / peak).sqrt()
        }
    }
}

/// `â` at `TABLE_SAMPLES` points over one period: the largest per-axis path acceleration from
/// one sample before to the end of the look-ahead.
fn lookahead_table(reference: &Reference, period_secs: f64, bandwidth_radps: f64) -> Vec<f64> {
    let n = TABLE_SAMPLES;
    let step = period_secs / n as f64;
    let accel: Vec<f64> = (0..n)
        .map(|k| reference.path(k as f64 * step).acc.amax())
        .collect();
    let window = ((LOOKAHEAD_BANDWIDTHS / bandwidth_radps / step).ceil() as usize + 2).min(n);
    cyclic_window_max(&accel, window)
}

/// The largest of `values[k − 1 .. k − 1 + window]` (indices modulo the length, `window` at
/// most the length) for every `k`, and at least 0: one pass with the window's candidates in a
/// queue, decreasing, so that each sample enters and leaves it once instead of being compared
/// in every window that holds it.
fn cyclic_window_max(values: &[f64], window: usize) -> Vec<f64> {
    let n = values.len();
    let at = |i: usize| values[(i + n - 1) % n];
    let mut queue = std::collections::VecDeque::with_capacity(window);
    let mut out = Vec::with_capacity(n);
    for i in 0..n + window - 1 {
        while queue.back().is_some_and(|&j| at(j) <= at(i)) {
            queue.pop_back();
        }
        queue.push_back(i);
        if let Some(start) = (i + 1).checked_sub(window) {
            while queue.front().is_some_and(|&j| j < start) {
                queue.pop_front();
            }
            out.push(queue.front().map_or(0.0, |&j| at(j).max(0.0)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::ReferenceConfig;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    /// The queue's window maxima are the windows' own maxima, for every width up to the
    /// whole period.
    #[test]
    fn window_maxima_equal_each_windows_largest_sample() {
        let values: Vec<f64> = (0..37u32)
            .map(|k| f64::from((k * 7919) % 23) * 0.25 + f64::from(k % 3))
            .collect();
        let n = values.len();
        for window in 1..=n {
            let direct: Vec<f64> = (0..n)
                .map(|k| {
                    (0..window)
                        .map(|j| values[(k + n - 1 + j) % n])
                        .fold(0.0, f64::max)
                })
                .collect();
            assert_eq!(
                cyclic_window_max(&values, window),
                direct,
                "window {window}"
            );
        }
    }

    fn eight() -> Reference {
        let config = ReferenceConfig {
            shape: PathShape::FigureEight,
            angular_rate_radps: 1.5,
            ..ReferenceConfig::default()
        };
        Reference::new(config, Vector2::zeros(), Vector2::zeros())
    }

    /// The governed sample's derivatives equal finite differences of the one below, so the
    /// chain rule is right and `G_d` is smooth up to its jerk.
    #[test]
    fn governed_derivatives_match_finite_differences() {
        let reference = eight();
        let mut g = Governor::new(GovernorConfig::default(), &reference, 1.0);
        let dt = 1e-4;
        let mut samples = Vec::new();
        for k in 0..40_000 {
            g.advance(dt, if k > 20_000 { 0.05 } else { 0.0 });
            samples.push(g.path(&reference));
        }
        for k in [5_000, 19_990, 20_010, 35_000] {
            let (a, b, c) = (samples[k - 1], samples[k], samples[k + 1]);
            let fd = |f: fn(&RefSample) -> Vector2<f64>| (f(&c) - f(&a)) / (2.0 * dt);
            assert_relative_eq!(fd(|s| s.pos), b.vel, epsilon = 1e-6);
            assert_relative_eq!(fd(|s| s.vel), b.acc, epsilon = 1e-5);
            assert_relative_eq!(fd(|s| s.acc), b.jerk, epsilon = 1e-3);
        }
    }

    /// On a path that asks for more than the limit, the governed demand stays near it.
    #[test]
    fn governed_demand_stays_near_the_limit() {
        let reference = eight();
        let limit = 0.6 * 1.6;
        let mut g = Governor::new(GovernorConfig::default(), &reference, 1.6);
        let mut peak: f64 = 0.0;
        for _ in 0..30_000 {
            g.advance(1e-3, 0.0);
            peak = peak.max(g.path(&reference).acc.amax());
        }
        assert!(reference.path(0.3).acc.amax() > 2.0 * limit);
        assert!(peak < 1.15 * limit, "peak {peak} vs limit {limit}");
        assert!(g.progress_secs() > 10.0, "{}", g.progress_secs());
    }
}
