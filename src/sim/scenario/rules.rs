//! The rules a scenario must keep: every field in its range, and the rules that tie fields
//! together (the pendulum inside the shell, observer poles, the step count, the floor the
//! robot can stand on, …). Each error names the field, its value and what is allowed.

use super::{MAX_POLE_STEP, MAX_STEPS, SCENARIO_VERSION, Scenario};
use crate::capacity::check_tilt_limit;
use crate::control::{ControllerKind, ZetaChoice};
use crate::error::{SimError, format_value};
use crate::hardware::{ENCODER_COUNTS, MAX_DELAY_PERIODS};
use crate::model::Model;
use crate::params::InputMap;
use crate::reference::{PathShape, drawn};
use crate::world::MAX_PUSHES;

/// `text` (the field `field`) has at most `max` characters.
fn check_length(field: &str, text: &str, max: usize) -> Result<(), SimError> {
    let n = text.chars().count();
    if n > max {
        return Err(SimError::invalid(
            field,
            format!("{n} characters"),
            format!("at most {max} characters"),
        ));
    }
    Ok(())
}

impl Scenario {
    /// Checks every field and the rules that tie fields together. The error names the
    /// field, its value and what is allowed.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.version != SCENARIO_VERSION {
            return Err(SimError::UnsupportedVersion {
                document: "scenario",
                found: self.version,
                supported: SCENARIO_VERSION,
            });
        }
        check_length("name", &self.name, 80)?;
        check_length("description", &self.description, 2000)?;
        for (field, value) in self.numeric_fields() {
            if !(value.is_finite() && field.range.contains(value)) {
                return Err(SimError::invalid(
                    field.path,
                    format_value(value),
                    field.range.to_string(),
                ));
            }
        }
        // The rules that tie fields together, in the order they are reported.
        type Rule = fn(&Scenario) -> Result<(), SimError>;
        let rules: [Rule; 15] = [
            Self::check_drawn_path,
            Self::check_drive,
            Self::check_pendulum_inside,
            Self::check_nominal_pendulum_inside,
            Self::check_rbf_nodes,
            Self::check_observer_poles,
            Self::check_zeta,
            Self::check_step_count,
            Self::check_noise_sample_time,
            Self::check_held_tilt,
            Self::check_metrics_window,
            Self::check_push_count,
            Self::check_slope_held,
            Self::check_motor_map,
            Self::check_sampling,
        ];
        rules.iter().try_for_each(|rule| rule(self))
    }

    /// A drawn path has a stroke to follow ([`drawn::check`]); a stroke kept for another
    /// shape is checked too, so that nothing unusable is saved with the scenario.
    fn check_drawn_path(&self) -> Result<(), SimError> {
        let points = &self.reference.drawn;
        if self.reference.shape != PathShape::Drawn && points.is_empty() {
            return Ok(());
        }
        drawn::check(points).map_err(|allowed| {
            let value = match points.len() {
                0 => "no points (draw a path on the XY plot or the 3D view's floor)".to_string(),
                n => format!("{n} points"),
            };
            SimError::invalid("reference.drawn", value, allowed)
        })
    }

    /// Drive mode's stick moves are in order and in range ([`crate::reference::drive::DriveConfig::check_commands`]);
    /// a driven run has no path for a soft start to blend into or a governor to pace.
    fn check_drive(&self) -> Result<(), SimError> {
        let r = &self.reference;
        r.drive.check_commands().map_err(|allowed| {
            let n = r.drive.commands.len();
            SimError::invalid(
                "reference.drive.commands",
                format!("{n} stick moves"),
                allowed,
            )
        })?;
        if r.shape != PathShape::Driven {
            return Ok(());
        }
        if r.governor.enabled {
            return Err(SimError::invalid(
                "reference.governor.enabled",
                "on",
                "off in drive mode (the stick sets the speed, and the drive limits the \
                 acceleration to reference.drive.accel_share of the capacity)",
            ));
        }
        if r.soft_start {
            return Err(SimError::invalid(
                "reference.soft_start",
                "on",
                "off in drive mode (the desired point starts at the robot)",
            ));
        }
        Ok(())
    }

    /// The pendulum lies inside the shell: h < ρ.
    fn check_pendulum_inside(&self) -> Result<(), SimError> {
        let p = &self.plant;
        if p.pendulum_length_m >= p.shell_radius_m {
            return Err(SimError::invalid(
                "plant.pendulum_length_m",
                p.pendulum_length_m,
                format!(
                    "less than the shell radius {} m (the pendulum is inside the shell)",
                    p.shell_radius_m
                ),
            ));
        }
        Ok(())
    }

    /// So does the nominal model's.
    fn check_nominal_pendulum_inside(&self) -> Result<(), SimError> {
        let nominal = self.nominal_params();
        if nominal.pendulum_length_m >= nominal.shell_radius_m {
            return Err(SimError::invalid(
                "nominal_mismatch.pendulum_length_pct",
                self.nominal_mismatch.pendulum_length_pct,
                "a mismatch that keeps the nominal pendulum inside the nominal shell",
            ));
        }
        Ok(())
    }

    /// 1–64 RBF nodes per axis.
    fn check_rbf_nodes(&self) -> Result<(), SimError> {
        let nodes = self.observer.rbf.nodes;
        if !(1..=64).contains(&nodes) {
            return Err(SimError::invalid(
                "observer.rbf.nodes",
                nodes,
                "an integer in [1, 64]",
            ));
        }
        Ok(())
    }

    /// Complex observer poles come in conjugate pairs, and none is too fast for dt.
    fn check_observer_poles(&self) -> Result<(), SimError> {
        for (a, poles) in self.observer.poles.iter().enumerate() {
            if let Some(problem) = poles.conjugate_problem() {
                return Err(SimError::invalid(
                    format!("observer.poles[{a}].rate"),
                    format!("{:?}", poles.rate),
                    problem,
                ));
            }
            for (k, pole) in poles.all().iter().enumerate() {
                if pole.norm() * self.dt_secs > MAX_POLE_STEP {
                    let path = match k {
                        0 => format!("observer.poles[{a}].theta"),
                        _ => format!("observer.poles[{a}].rate[{}]", k - 1),
                    };
                    return Err(SimError::invalid(
                        path,
                        format!("{pole}"),
                        format!(
                            "|p| ≤ {} / dt = {} 1/s",
                            MAX_POLE_STEP,
                            MAX_POLE_STEP / self.dt_secs
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// A custom ζ is symmetric positive definite.
    fn check_zeta(&self) -> Result<(), SimError> {
        let zeta = &self.controller.smc.zeta;
        let [a, b, c] = zeta.custom;
        if zeta.choice == ZetaChoice::Custom && !(a > 0.0 && a * c - b * b > 0.0) {
            return Err(SimError::invalid(
                "controller.smc.zeta.custom",
                format!("{:?}", zeta.custom),
                "a positive definite [[a, b], [b, c]]: a > 0 and a·c − b² > 0",
            ));
        }
        Ok(())
    }

    /// At most [`MAX_STEPS`] steps.
    fn check_step_count(&self) -> Result<(), SimError> {
        if self.duration_secs / self.dt_secs > MAX_STEPS {
            return Err(SimError::invalid(
                "duration_secs",
                self.duration_secs,
                format!("at most {MAX_STEPS} steps of dt = {} s", self.dt_secs),
            ));
        }
        Ok(())
    }

    /// A noise sample lasts at least one step.
    fn check_noise_sample_time(&self) -> Result<(), SimError> {
        if self.noise.sample_time_secs < self.dt_secs {
            return Err(SimError::invalid(
                "noise.sample_time_secs",
                self.noise.sample_time_secs,
                format!("at least dt = {} s", self.dt_secs),
            ));
        }
        Ok(())
    }

    /// The tilt cascade and the speed governor both invert the held acceleration up to the
    /// tilt limit: it must grow all the way there.
    fn check_held_tilt(&self) -> Result<(), SimError> {
        if self.controller.kind == ControllerKind::TiltCascade || self.reference.governor.enabled {
            check_tilt_limit(
                &Model::new(self.nominal_params(), self.input_map),
                self.max_tilt_rad,
                "nominal",
            )?;
        }
        Ok(())
    }

    /// At most [`MAX_PUSHES`] pushes.
    fn check_push_count(&self) -> Result<(), SimError> {
        let n = self.world.pushes.len();
        if n > MAX_PUSHES {
            return Err(SimError::invalid(
                "world.pushes",
                format!("{n} pushes"),
                format!("at most {MAX_PUSHES} pushes"),
            ));
        }
        Ok(())
    }

    /// The robot can stand on the slope with its pendulum within the tilt limit.
    fn check_slope_held(&self) -> Result<(), SimError> {
        if self.world.slope_rad == 0.0 {
            return Ok(());
        }
        let model = Model::new(self.plant, self.input_map);
        let steepest = crate::capacity::steepest_held_slope(&model, self.max_tilt_rad);
        if self.world.slope_rad >= steepest {
            return Err(SimError::invalid(
                "world.slope_rad",
                self.world.slope_rad,
                format!(
                    "less than {} rad: the steepest slope this robot stands on with its pendulum \
                     within max_tilt_rad = {} rad",
                    format_value(steepest),
                    format_value(self.max_tilt_rad)
                ),
            ));
        }
        Ok(())
    }

    /// The motor model is the motor map's.
    fn check_motor_map(&self) -> Result<(), SimError> {
        if self.motor.enabled && self.input_map != InputMap::Motor {
            return Err(SimError::invalid(
                "motor.enabled",
                true,
                "only with input_map = \"motor\": the paper's map [τ, τ] has no axle whose \
                 speed limits the torque",
            ));
        }
        Ok(())
    }

    /// The controller period is a whole multiple of the step; delay and encoders in range.
    fn check_sampling(&self) -> Result<(), SimError> {
        let s = &self.sampling;
        if s.period_steps(self.dt_secs).is_none() {
            return Err(SimError::invalid(
                "sampling.period_secs",
                format_value(s.period_secs),
                format!(
                    "0 or a whole multiple of dt_secs = {} s",
                    format_value(self.dt_secs)
                ),
            ));
        }
        if s.delay_periods > MAX_DELAY_PERIODS {
            return Err(SimError::invalid(
                "sampling.delay_periods",
                s.delay_periods,
                format!("a whole number of periods in [0, {MAX_DELAY_PERIODS}]"),
            ));
        }
        if s.encoder_counts != 0 && !ENCODER_COUNTS.contains(&s.encoder_counts) {
            return Err(SimError::invalid(
                "sampling.encoder_counts",
                s.encoder_counts,
                format!(
                    "0 (exact) or a whole number of counts per revolution in [{}, {}]",
                    ENCODER_COUNTS.start(),
                    ENCODER_COUNTS.end()
                ),
            ));
        }
        Ok(())
    }

    /// The metrics window is not empty.
    fn check_metrics_window(&self) -> Result<(), SimError> {
        let me = &self.metrics;
        if me.window_start_secs >= me.window_end_secs {
            return Err(SimError::invalid(
                "metrics.window_start_secs",
                me.window_start_secs,
                format!("less than metrics.window_end_secs = {}", me.window_end_secs),
            ));
        }
        Ok(())
    }
}
