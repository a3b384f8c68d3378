//! Safety options of the corrected designs; each is switchable and reports when it acts.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::model::{OutputDynamics, Torque};

/// Which safety measures the SMC and feedback linearization apply when they invert `J`, and
/// their limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetyConfig {
    /// Keep `|J_ii| ≥ j_min` with `J_ii`'s sign at rest (`J11 ≤ 0`, `J22 ≥ 0` for every tilt
    /// under the paper's map). Without it `J⁻¹` is applied as printed.
    pub j_guard: bool,
    /// Threshold of the J guard and of the "J near zero" event, m/s² per N·m.
    pub j_min: f64,
    /// Clip the demanded acceleration `G̈` of each axis to `±accel_max_mps2`.
    pub accel_clip: bool,
    /// Largest demanded acceleration per axis, m/s². The pendulum holds about 2 m/s²
    /// with its tilt below the horizontal.
    pub accel_max_mps2: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            j_guard: true,
            j_min: 0.5,
            accel_clip: true,
            accel_max_mps2: 2.0,
        }
    }
}

impl SafetyConfig {
    /// Everything off: the law as printed.
    pub fn off() -> Self {
        Self {
            j_guard: false,
            accel_clip: false,
            ..Self::default()
        }
    }
}

/// Which safety measure acted on which axis at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SafetyActivity {
    /// The J guard replaced `J_ii`, per axis `[x, y]`.
    pub j_guard: [bool; 2],
    /// The demanded acceleration was limited, per axis `[x, y]`.
    pub accel_clip: [bool; 2],
}

/// `U = J⁻¹ (v − D)` for the demanded output acceleration `v`, with the enabled safety
/// measures. A singular `J` without the guard gives the saturation's sign (or zero torque
/// when `v − D` is zero too) rather than NaN.
pub fn invert_output_dynamics(
    config: &SafetyConfig,
    j_at_rest: Vector2<f64>,
    dynamics: &OutputDynamics,
    demand: Vector2<f64>,
) -> (Torque, SafetyActivity) {
    let mut activity = SafetyActivity::default();
    let mut u = Torque::zeros();
    for i in 0..2 {
        let mut v = demand[i];
        if config.accel_clip && v.abs() > config.accel_max_mps2 {
            v = v.clamp(-config.accel_max_mps2, config.accel_max_mps2);
            activity.accel_clip[i] = true;
        }
        let mut j = dynamics.j[i];
        if config.j_guard && !(j * j_at_rest[i] > 0.0 && j.abs() >= config.j_min) {
            j = config.j_min.copysign(j_at_rest[i]);
            activity.j_guard[i] = true;
        }
        let torque = (v - dynamics.d[i]) / j;
        u[i] = if torque.is_nan() { 0.0 } else { torque };
    }
    (u, activity)
}
