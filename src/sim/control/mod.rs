//! Path-tracking controllers behind one trait: the sliding mode controller of eqs. 46–52,
//! feedback linearization, with the safety options of the corrected designs, and the tilt
//! cascade that keeps the pendulum within a tilt limit.

mod cascade;
mod feedback_linearization;
pub mod safety;
mod smc;

pub use cascade::{CascadeGains, TiltCascade};
pub use feedback_linearization::{FeedbackLinearization, FlGains};
pub use smc::{SlidingMode, SmcGains, Switching, Zeta, ZetaChoice};

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::model::{Model, OutputDynamics, PairAccel, State, Torque};
use super::reference::RefSample;
use safety::{SafetyActivity, SafetyConfig};

/// Which control law computes the torques.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Sliding mode control, eq. 52.
    #[default]
    Smc,
    /// `U = J⁻¹(−D + G̈_d − K_d ė − K_p e)`.
    FeedbackLinearization,
    /// Eq. 52's demand turned into a tilt within the tilt limit, and a sliding-mode loop on
    /// the tilt ([`TiltCascade`]).
    TiltCascade,
}

impl ControllerKind {
    /// Every kind, in declaration order (the order the menus list them).
    pub const ALL: [ControllerKind; 3] = [
        ControllerKind::Smc,
        ControllerKind::FeedbackLinearization,
        ControllerKind::TiltCascade,
    ];

    /// Whether the law divides by `J` (eq. 52 and the feedback linearization do; the tilt
    /// cascade turns its demand into a tilt and never does), so that `J` near zero matters.
    pub fn divides_by_j(self) -> bool {
        self != ControllerKind::TiltCascade
    }

    /// Short name for the user interface.
    pub fn label(self) -> &'static str {
        match self {
            ControllerKind::Smc => "sliding mode (eq. 52)",
            ControllerKind::FeedbackLinearization => "feedback linearization",
            ControllerKind::TiltCascade => "tilt cascade (SMC, tilt-limited)",
        }
    }
}

/// Controller settings. All controllers are saturated at `±torque_limit_nm`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Which control law computes the torques.
    pub kind: ControllerKind,
    /// Gains of the sliding mode controller (eqs. 46–52).
    pub smc: SmcGains,
    /// Gains of feedback linearization.
    pub fl: FlGains,
    /// Gains of the tilt cascade.
    pub cascade: CascadeGains,
    /// Saturation of each motor torque, N·m. Paper: 10.
    pub torque_limit_nm: f64,
    /// Safety measures of the SMC and feedback linearization (the tilt cascade has its own
    /// tilt limit).
    pub safety: SafetyConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            kind: ControllerKind::Smc,
            smc: SmcGains::default(),
            fl: FlGains::default(),
            cascade: CascadeGains::default(),
            torque_limit_nm: 10.0,
            safety: SafetyConfig::default(),
        }
    }
}

/// What a controller sees at one sampling instant (all from the observer's estimate).
#[derive(Clone, Copy, Debug)]
pub struct ControlInput {
    /// The reference the controller tracks (soft start included).
    pub reference: RefSample,
    /// Estimated position `Ĝ`, m.
    pub position: Vector2<f64>,
    /// Estimated velocity `Ġ̂`, m/s.
    pub velocity: Vector2<f64>,
    /// `D(x̂)`, `J(x̂)` of the nominal model, with the observer's residual added to `D`.
    pub dynamics: OutputDynamics,
    /// The observer's residual in `D` (already included in `dynamics.d`), m/s².
    pub residual: Vector2<f64>,
    /// Estimated tilts `[δ̂x, δ̂y]`, rad.
    pub tilt: Vector2<f64>,
    /// Estimated tilt rates, rad/s.
    pub tilt_rate: Vector2<f64>,
    /// The nominal model at the estimate (eq. 19 without the residual), with the tilts'
    /// sines and cosines: what `dynamics` was derived from.
    pub nominal: PairAccel,
}

impl ControlInput {
    /// Tracking error `e = Ĝ − G_d`, m.
    pub fn error(&self) -> Vector2<f64> {
        self.position - self.reference.pos
    }

    /// `ė = Ġ̂ − Ġ_d`, m/s.
    pub fn error_rate(&self) -> Vector2<f64> {
        self.velocity - self.reference.vel
    }
}

/// A controller's answer at one sampling instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlOutput {
    /// Torque before saturation, N·m.
    pub commanded: Torque,
    /// Sliding surface `S = ė + λ e` (eq. 46), m/s; zero for controllers without one.
    pub surface: Vector2<f64>,
    /// `V2 = ½ Sᵀ ζ S` (eq. 51); zero for controllers without a surface.
    pub lyapunov: f64,
    /// Which safety measures acted on which axis.
    pub safety: SafetyActivity,
}

/// A control law sampled once per step.
pub trait Controller {
    /// The torques (before saturation) and diagnostics for one sampling instant.
    fn control(&mut self, input: &ControlInput) -> ControlOutput;
}

/// Builds the configured controller on the `nominal` model; `max_tilt_rad` is the tilt
/// limit `δ_max` of the tilt cascade.
pub fn build(config: &ControllerConfig, nominal: &Model, max_tilt_rad: f64) -> Box<dyn Controller> {
    // The J guard keeps the signs of the nominal J at the hanging rest state.
    let j_at_rest = nominal.output_dynamics(&State::zeros()).j;
    match config.kind {
        ControllerKind::Smc => Box::new(SlidingMode::new(config.smc, config.safety, j_at_rest)),
        ControllerKind::FeedbackLinearization => Box::new(FeedbackLinearization::new(
            config.fl,
            config.safety,
            j_at_rest,
        )),
        ControllerKind::TiltCascade => {
            Box::new(TiltCascade::new(config.cascade, *nominal, max_tilt_rad))
        }
    }
}
