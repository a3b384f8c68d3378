//! Feedback linearization (the paper's comparison [17]):
//! `U = J⁻¹ (−D + G̈_d − K_d ė − K_p e)`, which makes `ë + K_d ė + K_p e = 0` when the model is
//! exact. The paper gives no gains; the defaults place both error poles of each axis at −5.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::safety::{SafetyConfig, invert_output_dynamics};
use super::{ControlInput, ControlOutput, Controller};

/// Gains of feedback linearization, `U = J⁻¹ (−D + G̈_d − K_d ė − K_p e)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FlGains {
    /// Position gain `K_p` per axis, 1/s².
    pub kp: [f64; 2],
    /// Velocity gain `K_d` per axis, 1/s.
    pub kd: [f64; 2],
}

impl Default for FlGains {
    fn default() -> Self {
        Self {
            kp: [25.0, 25.0],
            kd: [10.0, 10.0],
        }
    }
}

/// The feedback-linearizing controller, with the enabled safety measures.
pub struct FeedbackLinearization {
    kp: Vector2<f64>,
    kd: Vector2<f64>,
    safety: SafetyConfig,
    j_at_rest: Vector2<f64>,
}

impl FeedbackLinearization {
    /// The controller with `gains` and `safety`; `j_at_rest` is the nominal `J` at the hanging
    /// rest state, whose signs the J guard keeps.
    pub fn new(gains: FlGains, safety: SafetyConfig, j_at_rest: Vector2<f64>) -> Self {
        Self {
            kp: Vector2::from(gains.kp),
            kd: Vector2::from(gains.kd),
            safety,
            j_at_rest,
        }
    }
}

impl Controller for FeedbackLinearization {
    fn control(&mut self, input: &ControlInput) -> ControlOutput {
        let demand = input.reference.acc
            - self.kd.component_mul(&input.error_rate())
            - self.kp.component_mul(&input.error());
        let (commanded, safety) =
            invert_output_dynamics(&self.safety, self.j_at_rest, &input.dynamics, demand);
        ControlOutput {
            commanded,
            safety,
            ..ControlOutput::default()
        }
    }
}
