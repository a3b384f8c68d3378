//! What the simulation records at every step, and the events it detects.

use nalgebra::Vector2;
use serde::Serialize;

use super::model::{Axis, State, Torque, tilts};

/// Everything known at one sampling instant `t`. `torque` is the torque applied over the
/// step that starts at `t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// Time, s.
    pub t_secs: f64,
    /// Plant state.
    pub x: State,
    /// Observer estimate.
    pub x_hat: State,
    /// True position `G`, m.
    pub position: Vector2<f64>,
    /// Estimated position `Ĝ` (nominal radius), m.
    pub position_hat: Vector2<f64>,
    /// Reference the controller tracks (soft start included): position, m.
    pub reference_pos: Vector2<f64>,
    /// Its velocity, m/s.
    pub reference_vel: Vector2<f64>,
    /// The path itself (no soft start) at the clock's time, or at the governed progress, m.
    pub path_pos: Vector2<f64>,
    /// Where along the path `path_pos` is: the clock's time, or the governed progress, s.
    pub progress_secs: f64,
    /// Distance from the robot to the nearest point of the path curve, m.
    pub path_distance_m: f64,
    /// Controller's error `e = Ĝ − G_d`, m.
    pub error: Vector2<f64>,
    /// Controller's error rate `ė`, m/s.
    pub error_rate: Vector2<f64>,
    /// Sliding surface `S`, m/s.
    pub surface: Vector2<f64>,
    /// `V2 = ½ Sᵀ ζ S`.
    pub lyapunov: f64,
    /// Commanded torque before saturation, N·m.
    pub torque_cmd: Torque,
    /// Applied torque, N·m.
    pub torque: Torque,
    /// Nominal `D(x̂)` (with the observer's residual), m/s².
    pub d: Vector2<f64>,
    /// Nominal `[J11, J22](x̂)`, m/s² per N·m.
    pub j: Vector2<f64>,
    /// Per-axis conditions at this step: saturation, safety measures, `J` near zero.
    pub flags: StepFlags,
}

impl StepRecord {
    /// True tilts `[δx, δy]`, rad.
    pub fn tilt(&self) -> Vector2<f64> {
        tilts(&self.x)
    }

    /// Estimated tilts `[δ̂x, δ̂y]`, rad.
    pub fn tilt_hat(&self) -> Vector2<f64> {
        tilts(&self.x_hat)
    }

    /// Distance between the robot and the path (not the soft-start reference), m.
    pub fn path_error(&self) -> f64 {
        (self.position - self.path_pos).norm()
    }
}

/// Per-axis conditions at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepFlags {
    /// The commanded torque exceeded `±torque_limit_nm`, so the applied torque was clipped.
    pub saturated: [bool; 2],
    /// The J guard replaced `J_ii(x̂)` in the inversion.
    pub j_guard: [bool; 2],
    /// The demanded acceleration was limited: clipped to `±accel_max_mps2`, or (tilt
    /// cascade) past the identity part of the soft limit on the held acceleration.
    pub accel_clip: [bool; 2],
    /// `|J_ii(x̂)|` below the guard threshold, under a law that divides by `J`.
    pub j_near_zero: [bool; 2],
}

/// Something worth telling the user, with the time it happened.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Event {
    /// Time of the step at which it happened, s.
    pub t_secs: f64,
    /// What happened.
    pub kind: EventKind,
}

/// What an [`Event`] reports; `axis` is `"x"` or `"y"`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    /// The pendulum's tilt passed ±π/2.
    PastHorizontal {
        /// The pendulum's axis, `"x"` or `"y"`.
        axis: &'static str,
    },
    /// The pendulum's tilt passed an odd multiple of π: it went over the top.
    OverTop {
        /// The pendulum's axis, `"x"` or `"y"`.
        axis: &'static str,
    },
    /// `|J_ii(x̂)|` fell below the guard threshold.
    JNearZero {
        /// The axis of `J_ii`, `"x"` or `"y"`.
        axis: &'static str,
        /// `J_ii(x̂)` at that step, m/s² per N·m.
        j: f64,
    },
    /// The J guard replaced `J_ii`.
    JGuard {
        /// The axis of `J_ii`, `"x"` or `"y"`.
        axis: &'static str,
    },
    /// The demanded acceleration was clipped.
    AccelClip {
        /// The axis whose demand was clipped, `"x"` or `"y"`.
        axis: &'static str,
    },
    /// The run stopped.
    Diverged {
        /// Which state (plant or estimate) and which coordinate left its range, in words.
        cause: String,
    },
}

impl Event {
    /// The event as one line for the user, e.g. `t = 1.234 s: pendulum x over the top`.
    pub fn message(&self) -> String {
        let t = self.t_secs;
        match &self.kind {
            EventKind::PastHorizontal { axis } => {
                format!("t = {t:.3} s: pendulum {axis} past horizontal")
            }
            EventKind::OverTop { axis } => format!("t = {t:.3} s: pendulum {axis} over the top"),
            EventKind::JNearZero { axis, j } => {
                format!("t = {t:.3} s: J_{axis} = {j:.3} near zero")
            }
            EventKind::JGuard { axis } => format!("t = {t:.3} s: J guard active on {axis}"),
            EventKind::AccelClip { axis } => {
                format!("t = {t:.3} s: acceleration clip active on {axis}")
            }
            EventKind::Diverged { cause } => format!("t = {t:.3} s: diverged: {cause}"),
        }
    }
}

/// Most events kept per run; later ones are counted but not stored.
pub const MAX_EVENTS: usize = 2_000;

/// Detects rising edges of the conditions worth an event, and counts them.
#[derive(Clone, Debug, Default)]
pub struct EventMonitor {
    previous: Option<(StepFlags, [bool; 2], [i64; 2])>,
    /// The events in the order they happened, at most [`MAX_EVENTS`].
    pub events: Vec<Event>,
    /// Events beyond [`MAX_EVENTS`], not stored.
    pub dropped: usize,
    /// Times each pendulum `[x, y]` went over the top (its tilt crossed an odd multiple of π).
    pub over_top_count: [u32; 2],
    /// Times each pendulum `[x, y]` passed the horizontal (its tilt, wrapped to ±π, passed ±π/2).
    pub past_horizontal_count: [u32; 2],
}

/// Which `2π` sector the tilt is in: changes when the tilt crosses an odd multiple of π.
fn sector(tilt: f64) -> i64 {
    ((tilt + std::f64::consts::PI) / std::f64::consts::TAU).floor() as i64
}

impl EventMonitor {
    /// Compares `record` with the previous step and pushes an event for each condition that
    /// has just begun (counting the tilt crossings); the first record only sets the baseline.
    pub fn observe(&mut self, record: &StepRecord) {
        let tilt = record.tilt();
        let sectors = [0, 1].map(|i| sector(tilt[i]));
        let past = [0, 1].map(|i| {
            let wrapped = tilt[i] - std::f64::consts::TAU * sectors[i] as f64;
            wrapped.abs() > std::f64::consts::FRAC_PI_2
        });
        let flags = record.flags;
        if let Some((prev, prev_past, prev_sectors)) = self.previous {
            for axis in Axis::BOTH {
                let i = axis.index();
                let name = axis.name();
                let rose = |now: [bool; 2], before: [bool; 2]| now[i] && !before[i];
                if rose(past, prev_past) {
                    self.past_horizontal_count[i] += 1;
                    self.push(record.t_secs, EventKind::PastHorizontal { axis: name });
                }
                if sectors[i] != prev_sectors[i] {
                    self.over_top_count[i] += 1;
                    self.push(record.t_secs, EventKind::OverTop { axis: name });
                }
                if rose(flags.j_near_zero, prev.j_near_zero) {
                    self.push(
                        record.t_secs,
                        EventKind::JNearZero {
                            axis: name,
                            j: record.j[i],
                        },
                    );
                }
                if rose(flags.j_guard, prev.j_guard) {
                    self.push(record.t_secs, EventKind::JGuard { axis: name });
                }
                if rose(flags.accel_clip, prev.accel_clip) {
                    self.push(record.t_secs, EventKind::AccelClip { axis: name });
                }
            }
        }
        self.previous = Some((flags, past, sectors));
    }

    /// Stores an event at `t_secs`, s, or counts it in `dropped` once [`MAX_EVENTS`] are stored.
    pub fn push(&mut self, t_secs: f64, kind: EventKind) {
        if self.events.len() < MAX_EVENTS {
            self.events.push(Event { t_secs, kind });
        } else {
            self.dropped += 1;
        }
    }
}
