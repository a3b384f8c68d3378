//! The figures of merit of a run: one table ([`METRICS`]) holds each metric's name, title,
//! short label, unit, meaning, format and value, and everything that lists or prints metrics
//! (sweeps, Monte Carlo, auto-tune, the command line's summary, the app's status bar and
//! menus) reads it from there. A new metric is a variant and a row.

use serde::{Deserialize, Serialize};

use super::tune;
use crate::error::SimError;
use crate::metrics::Metrics;

/// A figure of merit of one run, taken from its [`Metrics`]. Lower is better for all but
/// [`Metric::ProgressShare`] ([`Metric::higher_is_better`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// RMS distance to the desired point over the metrics window, m.
    #[default]
    RmsError,
    /// Largest distance to the desired point over the metrics window, m.
    MaxError,
    /// RMS distance to the path curve over the metrics window, m.
    PathRmsError,
    /// Largest `|δ|` of either axis, rad.
    MaxTilt,
    /// Settling time, s.
    SettlingTime,
    /// Largest applied torque, N·m.
    PeakTorque,
    /// Share of steps with a torque at its limit, 0–1.
    SaturationShare,
    /// `∫ ‖τ‖² dt`, N²·m²·s.
    TorqueEnergy,
    /// `∫ ‖G − G_d‖² dt` over the whole run (against the tracked reference), m²·s.
    ErrorEnergy,
    /// Times a pendulum went over the top.
    OverTopCount,
    /// RMS tilt estimation error over the metrics window, rad.
    TiltEstimateRms,
    /// The share of the path covered against the clock's, 0–1 (higher is better).
    ProgressShare,
    /// The auto-tune's cost with its default weights ([`tune::CostWeights::cost`]):
    /// `∫‖e‖² dt + 0.1 s⁻¹·m² · lag + penalties`, whose lag term keeps a slow run from scoring
    /// well by standing still; infinite for a run that diverged.
    Cost,
}

/// How a metric's value is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Seven significant digits in scientific notation (distances: micrometres to metres).
    Sci,
    /// This many decimals.
    Fixed(usize),
    /// A whole number.
    Count,
    /// A share as a percentage with one decimal.
    Percent,
}

/// How many digits [`Metric::show`] writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Digits {
    /// All the format gives (the command line's summary).
    Full,
    /// Four significant digits at most (the status bar).
    Brief,
}

/// Decimals of a [`Format::Fixed`] value written [`Digits::Brief`].
const BRIEF_DECIMALS: usize = 3;

/// One metric's facts.
#[derive(Debug)]
pub struct MetricFacts {
    /// The metric.
    pub metric: Metric,
    /// The name in JSON, CSV headers and on the command line, e.g. `rms_error`.
    pub name: &'static str,
    /// What it is, for summaries, axes and menus.
    pub title: &'static str,
    /// A few characters for the status bar.
    pub short: &'static str,
    /// The unit (empty for a count, a share or the cost).
    pub unit: &'static str,
    /// One sentence on what it measures, for tooltips.
    pub meaning: &'static str,
    /// How its value is written.
    pub format: Format,
    /// Taken over the metrics window (NaN for a run that ends before it).
    pub windowed: bool,
    /// A higher value is the better one.
    pub higher_is_better: bool,
    /// Its value in a run's metrics.
    value: fn(&Metrics) -> f64,
}

/// Every metric's facts, in the order of [`Metric::ALL`].
pub const METRICS: [MetricFacts; 13] = [
    MetricFacts {
        metric: Metric::RmsError,
        name: "rms_error",
        title: "RMS error",
        short: "RMS",
        unit: "m",
        meaning: "RMS distance to the desired point over the metrics window",
        format: Format::Sci,
        windowed: true,
        higher_is_better: false,
        value: |m| m.rms_error_m,
    },
    MetricFacts {
        metric: Metric::MaxError,
        name: "max_error",
        title: "max error",
        short: "max",
        unit: "m",
        meaning: "Largest distance to the desired point over the metrics window",
        format: Format::Sci,
        windowed: true,
        higher_is_better: false,
        value: |m| m.max_error_m,
    },
    MetricFacts {
        metric: Metric::PathRmsError,
        name: "path_rms_error",
        title: "path error RMS",
        short: "path RMS",
        unit: "m",
        meaning: "RMS distance to the path curve itself (its nearest point, not the desired \
                  point) over the metrics window",
        format: Format::Sci,
        windowed: true,
        higher_is_better: false,
        value: |m| m.path_rms_error_m,
    },
    MetricFacts {
        metric: Metric::MaxTilt,
        name: "max_tilt",
        title: "max |tilt|",
        short: "max |δ|",
        unit: "rad",
        meaning: "Largest pendulum tilt of either axis",
        format: Format::Fixed(4),
        windowed: false,
        higher_is_better: false,
        value: |m| m.max_tilt_rad,
    },
    MetricFacts {
        metric: Metric::SettlingTime,
        name: "settling_time",
        title: "settling time",
        short: "settled",
        unit: "s",
        meaning: "Time after which the error stays below the threshold (infinite: not settled)",
        format: Format::Fixed(3),
        windowed: false,
        higher_is_better: false,
        value: |m| m.settling_time_secs.unwrap_or(f64::INFINITY),
    },
    MetricFacts {
        metric: Metric::PeakTorque,
        name: "peak_torque",
        title: "peak torque",
        short: "peak τ",
        unit: "N·m",
        meaning: "Largest applied torque",
        format: Format::Fixed(4),
        windowed: false,
        higher_is_better: false,
        value: |m| m.peak_torque_nm,
    },
    MetricFacts {
        metric: Metric::SaturationShare,
        name: "saturation_share",
        title: "saturation",
        short: "sat.",
        unit: "",
        meaning: "Share of steps with a torque at its limit",
        format: Format::Percent,
        windowed: false,
        higher_is_better: false,
        value: |m| m.saturation_share,
    },
    MetricFacts {
        metric: Metric::TorqueEnergy,
        name: "torque_energy",
        title: "∫τ² dt",
        short: "∫τ²",
        unit: "N²·m²·s",
        meaning: "∫(τx² + τy²) dt over the run",
        format: Format::Fixed(4),
        windowed: false,
        higher_is_better: false,
        value: |m| m.torque_energy_n2m2s,
    },
    MetricFacts {
        metric: Metric::ErrorEnergy,
        name: "error_energy",
        title: "∫e² dt",
        short: "∫e²",
        unit: "m²·s",
        meaning: "∫‖G − G_d‖² dt over the whole run",
        format: Format::Sci,
        windowed: false,
        higher_is_better: false,
        value: |m| m.error_energy_m2s,
    },
    MetricFacts {
        metric: Metric::OverTopCount,
        name: "over_top_count",
        title: "over the top",
        short: "over top",
        unit: "",
        meaning: "Times a pendulum went over the top",
        format: Format::Count,
        windowed: false,
        higher_is_better: false,
        value: |m| f64::from(m.over_top_count),
    },
    MetricFacts {
        metric: Metric::TiltEstimateRms,
        name: "tilt_estimate_rms",
        title: "tilt estimate RMS",
        short: "δ est. RMS",
        unit: "rad",
        meaning: "RMS tilt estimation error over the metrics window",
        format: Format::Sci,
        windowed: true,
        higher_is_better: false,
        value: |m| m.tilt_estimate_rms_rad,
    },
    MetricFacts {
        metric: Metric::ProgressShare,
        name: "progress_share",
        title: "path progress",
        short: "progress",
        unit: "",
        meaning: "The share of the path covered against the clock's",
        format: Format::Percent,
        windowed: false,
        higher_is_better: true,
        value: |m| m.progress_share,
    },
    MetricFacts {
        metric: Metric::Cost,
        name: "cost",
        title: "tune cost",
        short: "cost",
        unit: "",
        meaning: "Auto-tune's cost with its default weights: ∫‖e‖² dt, the lag behind the \
                  clock and penalties; infinite for a run that diverged",
        format: Format::Sci,
        windowed: false,
        higher_is_better: false,
        value: |m| {
            if m.completed {
                tune::CostWeights::default().cost_of(m, m.simulated_secs)
            } else {
                f64::INFINITY
            }
        },
    },
];

impl Metric {
    /// Every metric, in declaration order (the order the menus list them).
    pub const ALL: [Metric; 13] = {
        let mut all = [Metric::RmsError; 13];
        let mut i = 0;
        while i < METRICS.len() {
            all[i] = METRICS[i].metric;
            i += 1;
        }
        all
    };

    /// Its facts.
    pub fn facts(self) -> &'static MetricFacts {
        &METRICS[self as usize]
    }

    /// The name in JSON, CSV headers and on the command line, e.g. `rms_error`.
    pub fn name(self) -> &'static str {
        self.facts().name
    }

    /// The title with its unit, for axes, legends and menus.
    pub fn label(self) -> String {
        let f = self.facts();
        match (f.unit, f.format) {
            (_, Format::Percent) => format!("{}, %", f.title),
            ("", _) => f.title.to_string(),
            (unit, _) => format!("{}, {unit}", f.title),
        }
    }

    /// Whether a higher value is the better one.
    pub fn higher_is_better(self) -> bool {
        self.facts().higher_is_better
    }

    /// Whether the metric is taken over the metrics window (NaN for a run that ends before it).
    pub fn is_windowed(self) -> bool {
        self.facts().windowed
    }

    /// The metric whose [`name`](Self::name) is `name`.
    pub fn from_name(name: &str) -> Result<Self, SimError> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                SimError::invalid(
                    "metric",
                    name.chars().take(64).collect::<String>(),
                    format!("one of {}", Self::ALL.map(Metric::name).join(", ")),
                )
            })
    }

    /// The metric's value, as computed: NaN for a windowed metric of a run that ended before
    /// the window, `+∞` for the settling time of a run that did not settle. A run that diverged
    /// gives the value of its history up to the divergence; the caller sees
    /// `metrics.completed == false` (and [`super::RunOutcome::error`]).
    pub fn of(self, m: &Metrics) -> f64 {
        (self.facts().value)(m)
    }

    /// The value in `m` written with its unit, to `digits`: a dash for a windowed metric of a
    /// run that ends before its window, "not settled" for an infinite settling time.
    pub fn show(self, m: &Metrics, digits: Digits) -> String {
        self.show_value(self.of(m), digits)
    }

    /// A value of this metric written as [`Metric::show`] writes it.
    pub fn show_value(self, v: f64, digits: Digits) -> String {
        let f = self.facts();
        let full = digits == Digits::Full;
        if f.windowed && v.is_nan() {
            return if full {
                "— (the run ends before the window)".into()
            } else {
                "—".into()
            };
        }
        if self == Metric::SettlingTime && v.is_infinite() {
            return if full {
                "not settled".into()
            } else {
                "—".into()
            };
        }
        let number = match (f.format, full) {
            (Format::Sci, true) => format!("{v:.6e}"),
            (Format::Sci, false) => format!("{v:.3e}"),
            (Format::Fixed(decimals), true) => format!("{v:.decimals$}"),
            (Format::Fixed(decimals), false) => format!("{v:.0$}", decimals.min(BRIEF_DECIMALS)),
            (Format::Count, _) => format!("{v:.0}"),
            (Format::Percent, _) => format!("{:.1} %", 100.0 * v),
        };
        // −0 (an empty sum) and what rounds to zero are written without a sign.
        let number = match number.strip_prefix('-') {
            Some(rest) if !rest.chars().any(|c| matches!(c, '1'..='9')) => rest.to_string(),
            _ => number,
        };
        if f.unit.is_empty() {
            number
        } else {
            format!("{number} {}", f.unit)
        }
    }
}

impl std::str::FromStr for Metric {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_lists_every_metric_once_in_order() {
        for (i, facts) in METRICS.iter().enumerate() {
            assert_eq!(facts.metric as usize, i, "{}", facts.name);
            assert_eq!(Metric::from_name(facts.name).unwrap(), facts.metric);
            assert!(
                !facts.title.is_empty() && !facts.short.is_empty() && !facts.meaning.is_empty()
            );
        }
        let mut names: Vec<_> = METRICS.iter().map(|f| f.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), METRICS.len());
    }

    #[test]
    fn values_are_written_with_their_units() {
        let mut m = Metrics::not_run();
        m.peak_torque_nm = 1.5;
        m.over_top_count = 3;
        m.saturation_share = 0.125;
        assert_eq!(Metric::PeakTorque.show(&m, Digits::Full), "1.5000 N·m");
        assert_eq!(Metric::PeakTorque.show(&m, Digits::Brief), "1.500 N·m");
        assert_eq!(Metric::OverTopCount.show(&m, Digits::Full), "3");
        assert_eq!(Metric::SaturationShare.show(&m, Digits::Brief), "12.5 %");
        assert_eq!(Metric::SettlingTime.show(&m, Digits::Full), "not settled");
        assert_eq!(Metric::SettlingTime.show(&m, Digits::Brief), "—");
        assert!(Metric::RmsError.show(&m, Digits::Full).starts_with("— ("));
        m.torque_energy_n2m2s = -0.0;
        assert_eq!(
            Metric::TorqueEnergy.show(&m, Digits::Brief),
            "0.000 N²·m²·s"
        );
        m.peak_torque_nm = -0.00001;
        assert_eq!(Metric::PeakTorque.show(&m, Digits::Brief), "0.000 N·m");
        m.peak_torque_nm = -0.001;
        assert_eq!(Metric::PeakTorque.show(&m, Digits::Brief), "-0.001 N·m");
    }
}
