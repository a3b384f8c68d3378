//! Closed-loop figures of merit of a run.

use serde::{Deserialize, Serialize};

use super::record::{EventMonitor, StepRecord};
use super::scenario::MetricsConfig;

/// Closed-loop figures of merit of one run, from its recorded history. In JSON a figure that
/// is not a number is the string `"nan"`, `"inf"` or `"-inf"` ([`figure`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Simulated time covered, s.
    #[serde(with = "figure")]
    pub simulated_secs: f64,
    /// The window actually used for the windowed figures, s (its end clipped to the run).
    /// The windowed figures are NaN (`"nan"` in JSON) until the run reaches the window.
    #[serde(with = "figure::pair")]
    pub window_secs: [f64; 2],
    /// RMS distance to the path over the window, m.
    #[serde(with = "figure")]
    pub rms_error_m: f64,
    /// Largest distance to the path over the window, m.
    #[serde(with = "figure")]
    pub max_error_m: f64,
    /// RMS distance from the robot to the path curve (its nearest point, not the clock's or
    /// the governor's point) over the window, m.
    #[serde(with = "figure")]
    pub path_rms_error_m: f64,
    /// Largest distance to the path curve over the window, m.
    #[serde(with = "figure")]
    pub path_max_error_m: f64,
    /// How far the desired point is behind the clock at the end, `t − s`, s (0 without the
    /// speed governor).
    #[serde(with = "figure")]
    pub progress_lag_secs: f64,
    /// The share of the path covered against the clock's, `s / t` at the end, 0–1 (1 without
    /// the speed governor): a governed run that merely slows down scores low here however
    /// small its errors.
    #[serde(with = "figure")]
    pub progress_share: f64,
    /// First time after which the distance to the path stays below the threshold, s; `None`
    /// if it is above the threshold at the end.
    pub settling_time_secs: Option<f64>,
    /// Whether the error settled: `false` (with `settling_time_secs` null in JSON) means it was
    /// above the threshold at the end — the settling time is infinite.
    pub settled: bool,
    /// Largest applied torque on either axis, N·m.
    #[serde(with = "figure")]
    pub peak_torque_nm: f64,
    /// Share of steps with either torque saturated, 0–1.
    #[serde(with = "figure")]
    pub saturation_share: f64,
    /// `∫ (τx² + τy²) dt`, N²·m²·s.
    #[serde(with = "figure")]
    pub torque_energy_n2m2s: f64,
    /// `∫ ‖G − G_d‖² dt` over the whole run, m²·s: the true position against the reference
    /// the controller tracks (soft start included), summed over the steps like
    /// `torque_energy_n2m2s`. Unlike the windowed errors it does not count the soft start's own
    /// distance to the path, so it measures the control, not the reference.
    #[serde(with = "figure")]
    pub error_energy_m2s: f64,
    /// RMS of the tilt estimation error `‖δ̂ − δ‖` over the window, rad.
    #[serde(with = "figure")]
    pub tilt_estimate_rms_rad: f64,
    /// Largest `|δ|` of either axis over the whole run, rad.
    #[serde(with = "figure")]
    pub max_tilt_rad: f64,
    /// Times either pendulum went over the top.
    pub over_top_count: u32,
    /// Times either pendulum passed the horizontal.
    pub past_horizontal_count: u32,
    /// Whether the run reached its duration without diverging.
    pub completed: bool,
}

impl Metrics {
    /// The figures of a run that never started (its scenario was rejected): nothing simulated,
    /// every figure NaN or zero, `completed = false`.
    pub fn not_run() -> Self {
        Self {
            simulated_secs: 0.0,
            window_secs: [f64::NAN; 2],
            rms_error_m: f64::NAN,
            max_error_m: f64::NAN,
            path_rms_error_m: f64::NAN,
            path_max_error_m: f64::NAN,
            progress_lag_secs: f64::NAN,
            progress_share: f64::NAN,
            settling_time_secs: None,
            settled: false,
            peak_torque_nm: f64::NAN,
            saturation_share: f64::NAN,
            torque_energy_n2m2s: f64::NAN,
            error_energy_m2s: f64::NAN,
            tilt_estimate_rms_rad: f64::NAN,
            max_tilt_rad: f64::NAN,
            over_top_count: 0,
            past_horizontal_count: 0,
            completed: false,
        }
    }

    /// The figures of a run's history `records` at step `dt_secs`, with the tilt crossings its
    /// `monitor` counted, over `config`'s window; `completed` when it ran to its end.
    pub fn compute(
        records: &[StepRecord],
        monitor: &EventMonitor,
        config: &MetricsConfig,
        dt_secs: f64,
        completed: bool,
    ) -> Self {
        let dt = dt_secs;
        let end = records.last().map_or(0.0, |r| r.t_secs);
        let window = [config.window_start_secs, config.window_end_secs.min(end)];
        let threshold = config.settle_threshold_m;
        // One pass over the history (it is larger than the caches): each sum still adds its
        // terms in time order.
        let (mut sum_sq, mut max_err, mut tilt_sq, mut n) = (0.0, 0.0_f64, 0.0, 0usize);
        let (mut path_sq, mut path_max) = (0.0, 0.0_f64);
        // The sums start at −0 as `Iterator::sum` does (an empty one stays −0).
        let (mut peak_torque, mut saturated, mut torque_energy, mut error_energy) =
            (0.0_f64, 0usize, -0.0, -0.0);
        let (mut max_tilt, mut last_unsettled) = (0.0_f64, None);
        let applied = records.len().saturating_sub(1);
        for (i, r) in records.iter().enumerate() {
            let e = r.path_error();
            if e >= threshold {
                last_unsettled = Some(i);
            }
            max_tilt = max_tilt.max(r.tilt().amax());
            if r.t_secs >= window[0] - 1e-9 && r.t_secs <= window[1] + 1e-9 {
                sum_sq += e * e;
                max_err = max_err.max(e);
                path_sq += r.path_distance_m * r.path_distance_m;
                path_max = path_max.max(r.path_distance_m);
                tilt_sq += (r.tilt_hat() - r.tilt()).norm_squared();
                n += 1;
            }
            // The torque of the last record was never applied.
            if i < applied {
                peak_torque = peak_torque.max(r.torque.amax());
                saturated += usize::from(r.flags.saturated.iter().any(|&s| s));
                torque_energy += r.torque.norm_squared() * dt;
                error_energy += (r.position - r.reference_pos).norm_squared() * dt;
            }
        }
        let rms = |s: f64| {
            if n > 0 {
                (s / n as f64).sqrt()
            } else {
                f64::NAN
            }
        };
        let settling_time_secs = match last_unsettled {
            None => Some(0.0),
            Some(last) if last + 1 < records.len() => Some(records[last + 1].t_secs),
            Some(_) => None,
        };
        let steps = applied.max(1);
        Self {
            simulated_secs: end,
            window_secs: window,
            rms_error_m: rms(sum_sq),
            max_error_m: if n > 0 { max_err } else { f64::NAN },
            path_rms_error_m: rms(path_sq),
            path_max_error_m: if n > 0 { path_max } else { f64::NAN },
            progress_lag_secs: records.last().map_or(0.0, |r| r.t_secs - r.progress_secs),
            progress_share: records
                .last()
                .filter(|r| r.t_secs > 0.0)
                .map_or(1.0, |r| r.progress_secs / r.t_secs),
            settling_time_secs,
            settled: settling_time_secs.is_some(),
            peak_torque_nm: peak_torque,
            saturation_share: saturated as f64 / steps as f64,
            torque_energy_n2m2s: torque_energy,
            error_energy_m2s: error_energy,
            tilt_estimate_rms_rad: rms(tilt_sq),
            max_tilt_rad: max_tilt,
            over_top_count: monitor.over_top_count.iter().sum(),
            past_horizontal_count: monitor.past_horizontal_count.iter().sum(),
            completed,
        }
    }
}

/// A figure in JSON and other text formats: a number, or `"nan"`, `"inf"`, `"-inf"` where it is
/// not one (JSON has no such numbers, and `null` would hide which); read back from those, from
/// numbers and from `null` (NaN). Binary formats (the Web Workers' wire) keep the `f64` as is.
pub mod figure {
    use serde::{Deserializer, Serializer, de};

    /// Writes `v` ([`figure`](self)).
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        match *v {
            v if v.is_finite() || !s.is_human_readable() => s.serialize_f64(v),
            v if v.is_nan() => s.serialize_str("nan"),
            v if v > 0.0 => s.serialize_str("inf"),
            _ => s.serialize_str("-inf"),
        }
    }

    /// Reads a figure ([`figure`](self)).
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        struct Figure;
        impl de::Visitor<'_> for Figure {
            type Value = f64;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number, \"nan\", \"inf\" or \"-inf\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
                Ok(v)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
                Ok(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
                Ok(v as f64)
            }
            fn visit_unit<E: de::Error>(self) -> Result<f64, E> {
                Ok(f64::NAN)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
                match v {
                    "nan" => Ok(f64::NAN),
                    "inf" => Ok(f64::INFINITY),
                    "-inf" => Ok(f64::NEG_INFINITY),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
        }
        if d.is_human_readable() {
            d.deserialize_any(Figure)
        } else {
            d.deserialize_f64(Figure)
        }
    }

    /// [`figure`](self) for a pair.
    pub mod pair {
        use serde::{Deserialize, Deserializer, Serialize, Serializer};

        #[derive(Serialize, Deserialize)]
        struct Figure(#[serde(with = "super")] f64);

        /// Writes both ([`figure`](super)).
        pub fn serialize<S: Serializer>(v: &[f64; 2], s: S) -> Result<S::Ok, S::Error> {
            [Figure(v[0]), Figure(v[1])].serialize(s)
        }

        /// Reads both ([`figure`](super)).
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
            let [a, b] = <[Figure; 2]>::deserialize(d)?;
            Ok([a.0, b.0])
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector2;

    use super::*;
    use crate::model::{ALPHA, State};
    use crate::record::StepFlags;

    /// A record at `t` with the robot `error` m from the path in X, the X tilt `tilt` (shell at
    /// rest, estimate exact) and torque `torque` on X.
    fn record(t: f64, error: f64, tilt: f64, torque: f64) -> StepRecord {
        let mut x = State::zeros();
        x[ALPHA] = tilt;
        StepRecord {
            t_secs: t,
            x,
            x_hat: x,
            position: Vector2::new(error, 0.0),
            position_hat: Vector2::new(error, 0.0),
            reference_pos: Vector2::zeros(),
            reference_vel: Vector2::zeros(),
            path_pos: Vector2::zeros(),
            progress_secs: t,
            path_distance_m: error,
            error: Vector2::new(error, 0.0),
            error_rate: Vector2::zeros(),
            surface: Vector2::zeros(),
            lyapunov: 0.0,
            torque_cmd: Vector2::new(torque, 0.0),
            torque: Vector2::new(torque, 0.0),
            d: Vector2::zeros(),
            j: Vector2::zeros(),
            flags: StepFlags::default(),
        }
    }

    #[test]
    fn figures_of_a_synthetic_history() {
        // 0.1 s steps: the error is 0.3 m until 1.0 s, then 0.004 m; the torque 2 N·m, then 1.
        let records: Vec<StepRecord> = (0..=30)
            .map(|k| {
                let t = 0.1 * f64::from(k);
                let late = t > 1.0 + 1e-9;
                let error = if late { 0.004 } else { 0.3 };
                let torque = if late { 1.0 } else { 2.0 };
                record(t, error, 0.01 * f64::from(k), torque)
            })
            .collect();
        let config = MetricsConfig {
            window_start_secs: 2.0,
            window_end_secs: 20.0,
            settle_threshold_m: 0.01,
        };
        let m = Metrics::compute(&records, &EventMonitor::default(), &config, 0.1, true);
        assert_eq!(m.simulated_secs, 3.0);
        assert_eq!(m.window_secs, [2.0, 3.0]);
        assert!((m.rms_error_m - 0.004).abs() < 1e-15);
        assert!((m.max_error_m - 0.004).abs() < 1e-15);
        assert!((m.path_rms_error_m - 0.004).abs() < 1e-15);
        assert_eq!(m.settling_time_secs, Some(records[11].t_secs));
        assert_eq!(m.peak_torque_nm, 2.0);
        // ∫τ² dt over the 30 steps applied: 11 at 4 N²m², 19 at 1 N²m², 0.1 s each.
        assert!((m.torque_energy_n2m2s - (11.0 * 4.0 + 19.0) * 0.1).abs() < 1e-12);
        assert!((m.max_tilt_rad - 0.3).abs() < 1e-15);
        assert_eq!(m.tilt_estimate_rms_rad, 0.0);
        assert_eq!(m.progress_share, 1.0);
        assert!(m.completed);
        // A window that begins after the run gives no windowed figures.
        let late = MetricsConfig {
            window_start_secs: 5.0,
            ..config
        };
        let m = Metrics::compute(&records, &EventMonitor::default(), &late, 0.1, false);
        assert!(m.rms_error_m.is_nan() && m.max_error_m.is_nan());
        assert!(!m.completed);
    }
}
