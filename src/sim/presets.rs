//! Named scenarios: the paper's figures as printed and corrected, and showcases.
//!
//! "Printed" presets run the law exactly as the paper prints it; they fail, and say so.
//! "Corrected" presets change what NOTES.md identifies as broken — `ζ = I`, the
//! model-based observer, a soft-start reference, the J guard and an acceleration clip —
//! and keep the paper's gains otherwise.

use super::control::{
    ControllerConfig, ControllerKind, SmcGains, Zeta, ZetaChoice, safety::SafetyConfig,
};
use super::error::SimError;
use super::observer::{ObserverConfig, ObserverKind};
use super::params::{InputMap, ParamMismatch};
use super::scenario::Scenario;

/// A named scenario with a description a teacher can read aloud.
pub struct Preset {
    pub name: &'static str,
    pub title: &'static str,
    build: fn() -> Scenario,
}

impl Preset {
    pub fn scenario(&self) -> Scenario {
        let mut s = (self.build)();
        s.name = self.name.to_string();
        s
    }
}

/// All presets, in the order the panel lists them.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "fig4-7-printed",
        title: "Figs. 4–7 as printed",
        build: fig4_7_printed,
    },
    Preset {
        name: "fig4-7-corrected",
        title: "Figs. 4–7 corrected",
        build: fig4_7_corrected,
    },
    Preset {
        name: "fig8-9-printed",
        title: "Figs. 8–9 (noise) as printed",
        build: fig8_9_printed,
    },
    Preset {
        name: "fig8-9-corrected",
        title: "Figs. 8–9 (noise) corrected",
        build: fig8_9_corrected,
    },
    Preset {
        name: "fig10-11-obs-printed",
        title: "Figs. 10–11: observer-based SMC as printed",
        build: fig10_11_obs_printed,
    },
    Preset {
        name: "fig10-11-obs-corrected",
        title: "Figs. 10–11: observer-based SMC corrected",
        build: fig10_11_obs_corrected,
    },
    Preset {
        name: "fig10-11-smc-printed",
        title: "Figs. 10–11: full-state SMC as printed",
        build: fig10_11_smc_printed,
    },
    Preset {
        name: "fig10-11-smc-corrected",
        title: "Figs. 10–11: full-state SMC corrected",
        build: fig10_11_smc_corrected,
    },
    Preset {
        name: "fig10-11-fl-printed",
        title: "Figs. 10–11: feedback linearization, no safeguards",
        build: fig10_11_fl_printed,
    },
    Preset {
        name: "fig10-11-fl-corrected",
        title: "Figs. 10–11: feedback linearization corrected",
        build: fig10_11_fl_corrected,
    },
    Preset {
        name: "on-reference",
        title: "Start on the reference",
        build: on_reference,
    },
    Preset {
        name: "observer-showcase",
        title: "Observer: wrong start, wrong model, RBF on",
        build: observer_showcase,
    },
    Preset {
        name: "observer-showcase-rbf-off",
        title: "Observer: wrong start, wrong model, RBF off",
        build: observer_showcase_rbf_off,
    },
    Preset {
        name: "motor-map",
        title: "Motor between shell and pendulum",
        build: motor_map,
    },
];

/// The preset called `name`.
pub fn preset(name: &str) -> Result<Scenario, SimError> {
    PRESETS
        .iter()
        .find(|p| p.name == name)
        .map(Preset::scenario)
        .ok_or_else(|| SimError::UnknownPreset {
            name: name.chars().take(64).collect(),
            known: PRESETS
                .iter()
                .map(|p| p.name)
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// The paper's SMC exactly as printed: eq. 52 with ζ = [[1, ½], [−1, ½]], λ = 50, γ = (40, 4),
/// k = 0.1, tanh(S) switching, ±10 N·m, no safeguards.
fn printed_controller() -> ControllerConfig {
    ControllerConfig {
        kind: ControllerKind::Smc,
        smc: SmcGains {
            zeta: Zeta {
                choice: ZetaChoice::Printed,
                ..Zeta::default()
            },
            ..SmcGains::default()
        },
        safety: SafetyConfig::off(),
        ..ControllerConfig::default()
    }
}

fn printed_observer() -> ObserverConfig {
    ObserverConfig {
        kind: ObserverKind::PaperLiteral,
        ..ObserverConfig::default()
    }
}

fn fig4_7_printed() -> Scenario {
    Scenario {
        description: "The paper's observer-based SMC exactly as printed (eq. 52, ζ = [[1, ½], [−1, ½]], \
            eq. 25 observer), from G(0) = (0.5, 0) on the circle X = sin t, Y = cos t. It fails: the \
            large initial error saturates both torques, 10 N·m swings the light pendulum over the top \
            within a fraction of a second, J passes through zero on every revolution, and the robot \
            never reaches the circle. The observer cannot see the pendulum either."
            .into(),
        observer: printed_observer(),
        controller: printed_controller(),
        ..Scenario::default()
    }
}

/// The corrected design: ζ = I, model-based observer with RBF, 5 s soft start, J guard and a
/// 2 m/s² acceleration clip; the paper's λ, γ, k otherwise.
fn fig4_7_corrected() -> Scenario {
    let mut s = Scenario {
        description: "The same task with the corrections: ζ = I (no cross-coupling of the axes), a \
            model-based observer that does see the pendulum through gravity's pull on the shell, a \
            reference that starts at the robot and blends into the circle over 5 s, a guard on J and a \
            limit on the demanded acceleration. The paper's gains are kept. The robot joins the circle \
            smoothly with under 1 N·m and the pendulum stays near the vertical."
            .into(),
        ..Scenario::default()
    };
    s.reference.soft_start = true;
    s
}

fn with_noise(mut s: Scenario, description: &str) -> Scenario {
    s.noise.enabled = true;
    s.description = description.into();
    s
}

fn fig8_9_printed() -> Scenario {
    with_noise(
        fig4_7_printed(),
        "Figs. 8–9: the printed design with the paper's measurement noise (power 0.01, held 0.1 s, \
         filtered by 1/(2s + 1)) on the measured shell angles. It fails as without noise.",
    )
}

fn fig8_9_corrected() -> Scenario {
    with_noise(
        fig4_7_corrected(),
        "Figs. 8–9: the corrected design with the paper's measurement noise on the shell angles. \
         The observer follows the measured angle slowly (pole at −1) and leans on the noise-free \
         rate, so the noise does not pump the pendulum; the robot stays within a few centimetres \
         of the circle.",
    )
}

const FIG10_START: [f64; 2] = [-1.0, -1.0];

fn fig10_11_obs_printed() -> Scenario {
    let mut s = fig4_7_printed();
    s.initial.position_m = FIG10_START;
    s.description = "Figs. 10–11, observer-based SMC as printed, from G(0) = (−1, −1). Fails like \
        figs. 4–7: the pendulum goes over the top at once."
        .into();
    s
}

fn fig10_11_obs_corrected() -> Scenario {
    let mut s = fig4_7_corrected();
    s.initial.position_m = FIG10_START;
    s.description = "Figs. 10–11, corrected observer-based SMC from G(0) = (−1, −1): soft start, \
        ζ = I, model-based observer, J guard, acceleration clip."
        .into();
    s
}

fn fig10_11_smc_printed() -> Scenario {
    let mut s = fig10_11_obs_printed();
    s.observer.kind = ObserverKind::TrueState;
    s.description = "Figs. 10–11, the printed SMC with the true state (the paper's \"SMC [29]\"), \
        from G(0) = (−1, −1). Even with perfect knowledge of the pendulum the printed ζ and the \
        saturated torques throw the pendulum over the top."
        .into();
    s
}

fn fig10_11_smc_corrected() -> Scenario {
    let mut s = fig10_11_obs_corrected();
    s.observer.kind = ObserverKind::TrueState;
    s.description = "Figs. 10–11, corrected SMC with the true state, from G(0) = (−1, −1).".into();
    s
}

fn fig10_11_fl_printed() -> Scenario {
    let mut s = fig10_11_smc_printed();
    s.controller.kind = ControllerKind::FeedbackLinearization;
    s.description = "Figs. 10–11, feedback linearization with the true state, from G(0) = (−1, −1). \
        The paper gives no gains: Sphere Lab uses K_p = 25, K_d = 10 (both error poles at −5) and no \
        safeguards. The demanded acceleration far exceeds what the pendulum can give."
        .into();
    s
}

fn fig10_11_fl_corrected() -> Scenario {
    let mut s = fig10_11_smc_corrected();
    s.controller.kind = ControllerKind::FeedbackLinearization;
    s.description = "Figs. 10–11, feedback linearization with the true state, soft start, J guard \
        and acceleration clip, from G(0) = (−1, −1)."
        .into();
    s
}

fn on_reference() -> Scenario {
    let mut s = Scenario::default();
    s.initial.position_m = [0.0, 1.0];
    s.initial.velocity_mps = [1.0, 0.0];
    s.description = "The corrected observer-based SMC starting on the circle, already moving at \
        1 m/s. Following the circle needs only about 1 N·m: the paper's trouble comes entirely from \
        its large initial error."
        .into();
    s
}

fn showcase_mismatch() -> ParamMismatch {
    ParamMismatch {
        pendulum_mass_pct: 20.0,
        pendulum_length_pct: -15.0,
        shell_mass_pct: 10.0,
        ..ParamMismatch::default()
    }
}

fn observer_showcase() -> Scenario {
    let mut s = fig4_7_corrected();
    s.initial.estimate_tilt_error_rad = [0.3, -0.3];
    s.nominal_mismatch = showcase_mismatch();
    s.description = "The observer starts 0.3 rad wrong about both pendulum tilts and believes a \
        wrong robot (pendulum mass +20 %, length −15 %, shell mass +10 %). The tilt estimate \
        converges within a second up to a small scale error the measurements cannot remove; the \
        RBF network learns the model error in the measured shell rate and halves the tracking error."
        .into();
    s
}

fn observer_showcase_rbf_off() -> Scenario {
    let mut s = observer_showcase();
    s.observer.rbf.enabled = false;
    s.description = "As the observer showcase, with the RBF network switched off: compare the \
        tracking error."
        .into();
    s
}

fn motor_map() -> Scenario {
    let mut s = fig4_7_corrected();
    s.input_map = InputMap::Motor;
    s.reference.angular_rate_radps = 0.6;
    s.controller.safety.accel_max_mps2 = 0.8;
    s.description = "The corrected design with a motor between shell and pendulum (torque [0, τ] \
        instead of the paper's [τ, τ]). Now only the pendulum's weight pushes the shell, so the \
        robot can hold at most about 1 m/s² — exactly what the paper's 1 m/s circle needs, with \
        the pendulum horizontal. This preset drives the circle at ω = 0.6 rad/s (0.36 m/s²). \
        Everything — D, J, the observer's model and gains — is derived from the active map."
        .into();
    s
}
