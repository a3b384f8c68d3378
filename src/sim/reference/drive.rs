//! Drive mode: the desired point follows a stick (keys, a gamepad, a touch joystick) instead
//! of a path. The stick `u ∈ {‖u‖ ≤ 1}` sets a commanded velocity `v_c = V u`, held from one
//! command to the next, and the desired point's velocity follows it through the critically
//! damped third-order filter of the speed governor:
//!
//! ```text
//! Ġ_d = v,   v⃛ = ω³ (v_c − v) − 3ω² v̈ − 3ω v̇        (D1)
//! ```
//!
//! so `G_d`, `Ġ_d`, `G̈_d` and `G⃛_d` are continuous whatever the stick does (only the fourth
//! derivative jumps). The filter's impulse response is `h(t) = ω³ t² e^{−ωt} / 2`, and
//! `G̈_d = h′ ∗ v_c`; since `‖v_c‖ ≤ S` (the top speed, or the robot's initial speed if that is
//! higher),
//!
//! ```text
//! ‖G̈_d‖ ≤ ‖h′‖₁ S = 4 e^{−2} ω S,    ‖G⃛_d‖ ≤ ‖h″‖₁ S        (D2)
//! ```
//!
//! for every input, with equality for a full reversal held `2/ω`. The bandwidth is chosen so
//! that (D2) is the limit `a_lim`, a share of the nominal robot's capacity at the tilt limit:
//! `ω = a_lim / (4 e^{−2} S)`. No stick a user can move asks the robot for more.

use nalgebra::{SVector, Vector2};
use serde::{Deserialize, Serialize};

use super::RefSample;
use crate::math;
use crate::model::rk4_step;

/// Most stick moves a run may hold (with the longest drawn path, a scenario stays within
/// its size limit).
pub const MAX_COMMANDS: usize = 1024;

/// The stick from an instant on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveCommand {
    /// When the stick moved, s. Applies from the first step at or after it (within half a
    /// step).
    pub time_secs: f64,
    /// The stick along +X and +Y, its length at most 1 (1: the top speed).
    pub stick: [f64; 2],
}

/// Settings of drive mode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DriveConfig {
    /// Speed of the desired point at full stick, m/s.
    pub max_speed_mps: f64,
    /// Share of the nominal robot's capacity at the tilt limit the desired point may ask for,
    /// 0–1 (the rest is left to the feedback).
    pub accel_share: f64,
    /// The stick's moves in time order: live input lands here, so replays and links repeat it.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub commands: Vec<DriveCommand>,
}

impl Default for DriveConfig {
    fn default() -> Self {
        Self {
            max_speed_mps: 0.5,
            accel_share: 0.5,
            commands: Vec::new(),
        }
    }
}

impl DriveConfig {
    /// Whether these are the defaults with no commands (then scenarios leave them out).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Why `commands` cannot be driven, if they cannot: at most [`MAX_COMMANDS`], times finite,
    /// from 0 and in order, each stick finite and no longer than 1.
    pub fn check_commands(&self) -> Result<(), String> {
        let n = self.commands.len();
        if n > MAX_COMMANDS {
            return Err(format!(
                "at most {MAX_COMMANDS} stick moves (there are {n})"
            ));
        }
        let mut previous = 0.0;
        for (i, c) in self.commands.iter().enumerate() {
            if !(c.time_secs.is_finite() && c.time_secs >= previous) {
                return Err(format!(
                    "times from 0 s on, in order (command {i} is at {} s)",
                    c.time_secs
                ));
            }
            previous = c.time_secs;
            let [x, y] = c.stick;
            if !(x.is_finite() && y.is_finite() && (x * x + y * y).sqrt() <= 1.0 + 1e-9) {
                return Err(format!(
                    "sticks no longer than 1 (command {i} is [{x}, {y}])"
                ));
            }
        }
        Ok(())
    }
}

/// `‖h′‖₁ / ω` of (D2): twice the peak of `h`, at `t = 2/ω`.
pub fn accel_gain() -> f64 {
    4.0 * math::exp(-2.0)
}

/// `‖h″‖₁ / ω²` of (D2): twice the swing of `h′` between its extremes at `ωt = 2 ∓ √2`.
pub fn jerk_gain() -> f64 {
    let h1 = |u: f64| u * math::exp(-u) * (1.0 - 0.5 * u);
    let r = std::f64::consts::SQRT_2;
    2.0 * (h1(2.0 - r) - h1(2.0 + r))
}

/// The desired point of a driven run: `[G_d, v, v̇, v̈]` per axis under (D1).
#[derive(Clone, Debug)]
pub struct Drive {
    max_speed_mps: f64,
    bandwidth_radps: f64,
    /// The speed (D2) bounds the command by.
    speed_bound_mps: f64,
    /// Per axis `[G_d, v, v̇, v̈]`.
    state: [SVector<f64, 4>; 2],
    /// The stick in force, and the next command to take.
    stick: [f64; 2],
    next: usize,
}

impl Drive {
    /// A drive that starts at `start_pos` with `start_vel` (at rest in acceleration) and lets
    /// the desired point ask for at most `accel_limit_mps2`.
    pub fn new(
        config: &DriveConfig,
        accel_limit_mps2: f64,
        start_pos: Vector2<f64>,
        start_vel: Vector2<f64>,
    ) -> Self {
        let speed_bound_mps = config.max_speed_mps.max(start_vel.norm());
        Self {
            max_speed_mps: config.max_speed_mps,
            bandwidth_radps: accel_limit_mps2 / (accel_gain() * speed_bound_mps),
            speed_bound_mps,
            state: [0, 1].map(|i| SVector::<f64, 4>::new(start_pos[i], start_vel[i], 0.0, 0.0)),
            stick: [0.0; 2],
            next: 0,
        }
    }

    /// The filter's bandwidth `ω`, rad/s.
    pub fn bandwidth_radps(&self) -> f64 {
        self.bandwidth_radps
    }

    /// The bounds (D2) on `‖G̈_d‖`, m/s², and `‖G⃛_d‖`, m/s³, and the top speed, m/s.
    pub fn bounds(&self) -> (f64, f64, f64) {
        let (w, s) = (self.bandwidth_radps, self.speed_bound_mps);
        (accel_gain() * w * s, jerk_gain() * w * w * s, s)
    }

    /// The desired point now.
    pub fn sample(&self) -> RefSample {
        let [x, y] = &self.state;
        RefSample {
            pos: Vector2::new(x[0], y[0]),
            vel: Vector2::new(x[1], y[1]),
            acc: Vector2::new(x[2], y[2]),
            jerk: Vector2::new(x[3], y[3]),
        }
    }

    /// The stick in force.
    pub fn stick(&self) -> [f64; 2] {
        self.stick
    }

    /// Takes the commands due by `t_secs` (within half of `dt_secs`) and advances (D1) over
    /// `dt_secs` with the stick held.
    pub fn advance(&mut self, t_secs: f64, dt_secs: f64, commands: &[DriveCommand]) {
        while let Some(c) = commands.get(self.next) {
            if c.time_secs > t_secs + 0.5 * dt_secs {
                break;
            }
            self.stick = c.stick;
            self.next += 1;
        }
        let w = self.bandwidth_radps;
        let (w2, w3) = (w * w, w * w * w);
        for (axis, stick) in self.state.iter_mut().zip(self.stick) {
            let target = self.max_speed_mps * stick;
            *axis = rk4_step(axis, dt_secs, |z, _| {
                SVector::<f64, 4>::new(
                    z[1],
                    z[2],
                    z[3],
                    w3 * (target - z[1]) - 3.0 * w2 * z[2] - 3.0 * w * z[3],
                )
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(time_secs: f64, stick: [f64; 2]) -> DriveCommand {
        DriveCommand { time_secs, stick }
    }

    /// The gains of (D2) are the integrals of `|h′|` and `|h″|`, computed here by quadrature.
    #[test]
    fn gains_are_the_l1_norms_of_the_filter_derivatives() {
        let (du, n) = (1e-4, 400_000);
        let (mut l1_first, mut l1_second) = (0.0, 0.0);
        for k in 0..n {
            let u = (k as f64 + 0.5) * du;
            let e = (-u).exp();
            // h′ and h″ of h = u² e^{−u} / 2 at ω = 1.
            l1_first += (u * e * (1.0 - 0.5 * u)).abs() * du;
            l1_second += (e * (1.0 - 2.0 * u + 0.5 * u * u)).abs() * du;
        }
        assert!((l1_first - accel_gain()).abs() < 1e-7, "{l1_first}");
        assert!((l1_second - jerk_gain()).abs() < 1e-7, "{l1_second}");
    }

    /// A full reversal held `2/ω` reaches the bound on the acceleration, and no stick
    /// sequence passes it; the speed settles on the command.
    #[test]
    fn no_stick_passes_the_acceleration_bound_and_a_reversal_meets_it() {
        let config = DriveConfig::default();
        let limit = 0.8;
        let start = Drive::new(&config, limit, Vector2::zeros(), Vector2::zeros());
        let (accel, jerk, _) = start.bounds();
        assert!((accel - limit).abs() < 1e-12);
        let dt = 1e-3;
        let w = start.bandwidth_radps();
        // Forwards until settled, then back: the peak comes 2/ω after the reversal.
        let reversal = 30.0;
        let mut commands = vec![command(0.0, [1.0, 0.0]), command(reversal, [-1.0, 0.0])];
        // Then a jumble of full-stick moves every 0.3 s.
        for k in 0..100 {
            let angle = 2.4 * k as f64;
            commands.push(command(40.0 + 0.3 * k as f64, [angle.cos(), angle.sin()]));
        }
        let mut drive = start;
        let (mut peak_accel, mut peak_jerk, mut at_reversal_peak) = (0.0_f64, 0.0_f64, 0.0_f64);
        for k in 0..70_000 {
            let t = k as f64 * dt;
            drive.advance(t, dt, &commands);
            let s = drive.sample();
            peak_accel = peak_accel.max(s.acc.norm());
            peak_jerk = peak_jerk.max(s.jerk.norm());
            if (t - (reversal + 2.0 / w)).abs() < 0.5 * dt {
                at_reversal_peak = s.acc.norm();
            }
            if (t - (reversal - 1.0)).abs() < 0.5 * dt {
                assert!((s.vel.x - config.max_speed_mps).abs() < 1e-6, "{}", s.vel.x);
            }
        }
        assert!(peak_accel <= accel * (1.0 + 1e-9), "{peak_accel} > {accel}");
        assert!(peak_jerk <= jerk * (1.0 + 1e-9), "{peak_jerk} > {jerk}");
        assert!(
            at_reversal_peak > accel * (1.0 - 1e-3),
            "{at_reversal_peak}"
        );
    }

    /// A command applies from the step it names, however the steps fall.
    #[test]
    fn commands_apply_from_their_step() {
        let config = DriveConfig::default();
        let commands = [command(0.002, [0.0, 1.0])];
        let mut drive = Drive::new(&config, 1.0, Vector2::zeros(), Vector2::zeros());
        drive.advance(0.0, 1e-3, &commands);
        drive.advance(0.001, 1e-3, &commands);
        assert_eq!(drive.stick(), [0.0, 0.0]);
        drive.advance(0.002 - 1e-12, 1e-3, &commands);
        assert_eq!(drive.stick(), [0.0, 1.0]);
    }

    #[test]
    fn bad_commands_are_named() {
        let mut config = DriveConfig {
            commands: vec![command(1.0, [0.5, 0.5]), command(0.5, [0.0, 0.0])],
            ..DriveConfig::default()
        };
        assert!(config.check_commands().unwrap_err().contains("command 1"));
        config.commands = vec![command(0.0, [1.0, 1.0])];
        assert!(
            config
                .check_commands()
                .unwrap_err()
                .contains("no longer than 1")
        );
        config.commands = vec![command(0.0, [f64::NAN, 0.0])];
        assert!(config.check_commands().is_err());
        config.commands = vec![command(0.0, [0.0, 0.0]); MAX_COMMANDS + 1];
        assert!(config.check_commands().unwrap_err().contains("at most"));
    }
}
