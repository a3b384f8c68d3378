//! Named scenarios: the paper's figures as printed and corrected, and showcases.
//!
//! "Printed" presets run the law exactly as the paper prints it; they fail, and say so.
//! "Corrected" presets change what `docs/errata.md` identifies as broken — `ζ = I`, the
//! model-based observer, a soft-start reference, the J guard and an acceleration clip —
//! and keep the paper's gains otherwise.

use std::f64::consts::FRAC_1_SQRT_2;

use super::control::{
    ControllerConfig, ControllerKind, SmcGains, Zeta, ZetaChoice, safety::SafetyConfig,
};
use super::error::SimError;
use super::feasibility::Feasibility;
use super::hardware::{MotorConfig, SamplingConfig};
use super::observer::{ObserverConfig, ObserverKind};
use super::params::{InputMap, ParamMismatch};
use super::reference::drive::DriveCommand;
use super::reference::{PathShape, drawn};
use super::scenario::Scenario;
use super::world::{PushConfig, WorldConfig};

/// A named scenario with a description a teacher can read aloud.
pub struct Preset {
    /// Identifier that [`preset`] looks up, e.g. `fig4-7-printed`; also the scenario's name.
    pub name: &'static str,
    /// Short title for people, e.g. "Figs. 4–7 as printed".
    pub title: &'static str,
    build: fn() -> Scenario,
}

impl Preset {
    /// Builds the preset's scenario, named after the preset.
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
        name: "corrected-figure-eight",
        title: "Corrected on the figure-eight (fails)",
        build: corrected_figure_eight,
    },
    Preset {
        name: "robust-circle",
        title: "Robust: circle",
        build: robust_circle,
    },
    Preset {
        name: "robust-noise",
        title: "Robust: circle with noise",
        build: robust_noise,
    },
    Preset {
        name: "robust-figure-eight",
        title: "Robust: figure-eight",
        build: robust_figure_eight,
    },
    Preset {
        name: "robust-rounded-square",
        title: "Robust: rounded square",
        build: robust_rounded_square,
    },
    Preset {
        name: "robust-drawn",
        title: "Robust: a path drawn by hand",
        build: robust_drawn,
    },
    Preset {
        name: "robust-drive",
        title: "Robust: drive it yourself",
        build: robust_drive,
    },
    Preset {
        name: "robust-fig10-11",
        title: "Robust: figs. 10–11 start",
        build: robust_fig10_11,
    },
    Preset {
        name: "robust-on-reference",
        title: "Robust: start on the reference",
        build: robust_on_reference,
    },
    Preset {
        name: "motor-map",
        title: "Motor: fastest circle it holds",
        build: motor_map,
    },
    Preset {
        name: "motor-fig10-11",
        title: "Motor: figs. 10–11 start",
        build: motor_fig10_11,
    },
    Preset {
        name: "motor-robust-circle",
        title: "Motor: robust circle",
        build: motor_robust_circle,
    },
    Preset {
        name: "motor-robust-figure-eight",
        title: "Motor: robust figure-eight",
        build: motor_robust_figure_eight,
    },
    Preset {
        name: "motor-robust-rounded-square",
        title: "Motor: robust rounded square",
        build: motor_robust_rounded_square,
    },
    Preset {
        name: "real-slope",
        title: "Real: robust circle on a 5° slope",
        build: real_slope,
    },
    Preset {
        name: "real-slope-rbf-off",
        title: "Real: 5° slope, RBF network off",
        build: real_slope_rbf_off,
    },
    Preset {
        name: "real-carpet",
        title: "Real: robust circle on carpet",
        build: real_carpet,
    },
    Preset {
        name: "real-motor",
        title: "Real: a motor whose speed binds",
        build: real_motor,
    },
    Preset {
        name: "real-digital",
        title: "Real: 100 Hz controller, late readings, encoders",
        build: real_digital,
    },
    Preset {
        name: "real-push",
        title: "Real: a push at 8 s",
        build: real_push,
    },
    Preset {
        name: "real-robot",
        title: "Real: everything at once",
        build: real_robot,
    },
];

/// The title of the preset called `name`, for people.
pub fn title(name: &str) -> Option<&'static str> {
    PRESETS.iter().find(|p| p.name == name).map(|p| p.title)
}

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

/// The corrected law of figs. 4–7 on the figure-eight: the path asks for more than the
/// pendulum can give, and eq. 52 does not know it.
fn corrected_figure_eight() -> Scenario {
    let mut s = fig4_7_corrected();
    s.reference.shape = PathShape::FigureEight;
    s.description = "The corrected design of figs. 4–7 (eq. 52 with ζ = I, soft start, J guard, \
        acceleration clip) on a figure-eight of size 1 m at 1 rad/s. Each axis asks for up to 2 m/s² \
        and the paper's pendulum holds at most 2.1 m/s² lying horizontal: the law keeps demanding \
        the clock's acceleration, the pendulum passes the horizontal, J changes sign and the run is \
        lost. Compare the robust design on the same path."
        .into();
    s
}

/// The robust design: the tilt cascade on the model-based observer's estimates, the speed
/// governor, a 0.8 rad tilt limit (margin for a plant up to 30 % off), soft start.
fn robust(shape: PathShape, description: &str) -> Scenario {
    let mut s = fig4_7_corrected();
    s.controller.kind = ControllerKind::TiltCascade;
    s.reference.shape = shape;
    s.reference.governor.enabled = true;
    s.max_tilt_rad = ROBUST_MAX_TILT_RAD;
    s.description = description.into();
    s
}

/// The robust presets' tilt limit, rad. The observer's tilt estimate carries a scale error
/// when the plant is off (`docs/errata.md` §5): 0.8 rad keeps the true tilt below the
/// horizontal for a plant 30 % off.
const ROBUST_MAX_TILT_RAD: f64 = 0.8;

fn robust_circle() -> Scenario {
    robust(
        PathShape::Circle,
        "The robust design on the circle of figs. 4–7. Eq. 52's demand is turned into a pendulum \
         tilt, never more than 0.8 rad, and a second sliding-mode loop makes the pendulum follow \
         it, so the swing is damped. A speed governor lets the desired point slow down where the \
         path would ask for more than 60 % of what the robot holds at that tilt. The robot stays \
         within millimetres of the circle, a little behind the clock; Monte Carlo with the plant \
         ±20 % or ±30 % off sends no pendulum over the top \
         (sphere-lab montecarlo --preset robust-circle --runs 100 --spread 30).",
    )
}

fn robust_noise() -> Scenario {
    let mut s = robust_circle();
    s.noise.enabled = true;
    s.description =
        "The robust circle with the paper's measurement noise (figs. 8–9) on the shell \
        angles. The observer follows the noisy angle slowly and the tilt loop damps what the noise \
        excites: about a centimetre from the circle, the pendulum well below the horizontal."
            .into();
    s
}

fn robust_figure_eight() -> Scenario {
    robust(
        PathShape::FigureEight,
        "The robust design on the figure-eight that the corrected eq. 52 cannot follow at 1 rad/s. \
         The speed governor slows the desired point on the tight loops, where the path asks for \
         about 2 m/s² on an axis, more than the 1.3 m/s² the pendulum holds at its limit, and lets it run on the straighter parts; the pendulum never passes \
         its 0.8 rad limit and the robot stays within millimetres of the path.",
    )
}

fn robust_rounded_square() -> Scenario {
    robust(
        PathShape::RoundedSquare,
        "The robust design on the rounded square: the governor slows down before each corner \
         (the clock at 1 rad/s asks for about 2 m/s² on an axis, more than the 1.3 m/s² the \
         pendulum holds at its limit) and speeds up on the sides.",
    )
}

fn robust_drawn() -> Scenario {
    let mut s = robust(
        PathShape::Drawn,
        "The robust design on a loop drawn by hand: the stroke is smoothed into a curve whose \
         jerk is continuous, one lap every 2π/ω seconds in the direction it was drawn. Draw \
         your own with “draw a path” on the XY plot.",
    );
    s.reference.drawn = drawn::HAND_LOOP.to_vec();
    s
}

/// The robust design in drive mode, with a short drive recorded so that it moves when played.
fn robust_drive() -> Scenario {
    let mut s = robust(
        PathShape::Driven,
        "The robust design steered by hand: arrow keys or WASD, a gamepad's stick, or the \
         joystick on a touch screen set the desired point's velocity (up to 0.5 m/s). The \
         command passes through a third-order filter whose bandwidth keeps the desired point's \
         acceleration within half of what the robot holds at the 0.8 rad tilt limit, whatever \
         the stick does, so no input throws the pendulum over the top. A short drive is \
         recorded; take the stick to drive on from where you are.",
    );
    s.reference.governor.enabled = false;
    s.reference.soft_start = false;
    s.initial.position_m = [0.0; 2];
    s.set_duration(60.0);
    let moves = [
        (0.5, [0.0, 1.0]),
        (4.0, [1.0, 0.0]),
        (7.0, [0.0, -1.0]),
        (10.0, [-FRAC_1_SQRT_2, FRAC_1_SQRT_2]),
        (13.0, [0.0, 0.0]),
    ];
    s.reference.drive.commands = moves
        .map(|(time_secs, stick)| DriveCommand { time_secs, stick })
        .to_vec();
    s
}

fn robust_fig10_11() -> Scenario {
    let mut s = robust_circle();
    s.initial.position_m = FIG10_START;
    s.description = "The robust design from the start of figs. 10–11, G(0) = (−1, −1): the soft \
        start and the governor bring the robot onto the circle with the pendulum within its \
        0.8 rad limit."
        .into();
    s
}

fn robust_on_reference() -> Scenario {
    let mut s = robust_circle();
    s.initial = on_reference().initial;
    s.reference.soft_start = false;
    s.description = "The robust design starting on the circle, already moving at 1 m/s, with the \
        pendulum hanging straight down. Eq. 52 lets the pendulum swing at about 7 rad/s for as long \
        as the run lasts; here the tilt loop damps the swing within a few seconds and the pendulum \
        settles on its steady lean into the turn."
        .into();
    s
}

/// The tilt limit of the motor presets, rad: J vanishes at ±π/3 with the motor
/// (`docs/errata.md` §2).
const MOTOR_MAX_TILT_RAD: f64 = 0.8;

fn motor(mut s: Scenario) -> Scenario {
    s.input_map = InputMap::Motor;
    s.max_tilt_rad = MOTOR_MAX_TILT_RAD;
    s
}

fn motor_map() -> Scenario {
    let mut s = motor(robust_circle());
    s.reference.governor.enabled = false;
    // The fastest circle the drive holds, with a 10 % margin in rate for the feedback.
    let max_rate = Feasibility::of(&s).max_rate_radps.unwrap_or(0.5);
    let rate = (0.9 * max_rate * 100.0).floor() / 100.0;
    s.reference.angular_rate_radps = rate;
    let capacity = Feasibility::of(&s).capacity_mps2;
    s.description = format!(
        "A real pendulum drive: a motor between shell and pendulum, [−2τ, τ] (eq. 17's shell turns \
         by +θ, so the relative angle is α − 2θ). The drive pushes the robot only through the \
         pendulum's weight: the bob leans towards the acceleration and holds at most {capacity:.2} \
         m/s² at a tilt of {MOTOR_MAX_TILT_RAD} rad (J vanishes at ±π/3), less than the paper's \
         1 m/s² circle needs. So this preset drives the circle at the fastest rate the drive holds \
         with a margin, ω = {rate:.2} rad/s (computed from the model), with the tilt cascade."
    );
    s
}

fn motor_fig10_11() -> Scenario {
    let mut s = motor(robust_fig10_11());
    s.description =
        "The motor drive from the start of figs. 10–11, G(0) = (−1, −1), with the robust \
        design: the governor slows the circle to what the drive holds at 0.8 rad."
            .into();
    s
}

/// The inner tilt loop on the motor drive: `λ_δ` and `γ_δ`, 1/s, and `k_δ`, rad/s². The loop
/// acts through the nominal `b_δ`, which a plant off by 20 % misses by as much, so its linear
/// gains are gentler than the paper map's (`src/sim/tests/robust.rs` checks the Monte Carlo);
/// the larger switching gain keeps the recovery from a push as quick.
const MOTOR_TILT_GAIN: f64 = 10.0;
const MOTOR_TILT_K: f64 = 5.0;
/// The motor-drive robust design's tilt limit, rad: further from where the drive's `J`
/// vanishes (±π/3) than the paper map's 0.8, for the robot that is lighter or smaller than the
/// model, for a slower run (the governor holds the desired point to what the drive holds at
/// 0.6 rad).
const MOTOR_ROBUST_MAX_TILT_RAD: f64 = 0.6;
/// The motor-drive robust design's rate-observer poles, 1/s (three, per axis). The tilt is seen
/// only through the pendulum's pull on the shell, and a pendulum shorter than the model's pulls
/// less: with the default −20 the tilt estimate of such a robot drifts off before the RBF
/// residual settles. Slightly slower poles leave the residual time to learn; the Monte Carlo
/// over-tops at ±30 % fall on every seed `src/sim/tests/robust.rs` draws.
const MOTOR_OBSERVER_POLE: f64 = -19.0;

/// The robust design of `base` on the motor drive.
fn motor_robust(base: Scenario, description: &str) -> Scenario {
    let mut s = motor(base);
    s.controller.cascade.tilt_lambda = MOTOR_TILT_GAIN;
    s.controller.cascade.tilt_gamma = MOTOR_TILT_GAIN;
    s.controller.cascade.tilt_k = MOTOR_TILT_K;
    s.max_tilt_rad = MOTOR_ROBUST_MAX_TILT_RAD;
    for poles in &mut s.observer.poles {
        poles.rate = [[MOTOR_OBSERVER_POLE, 0.0]; 3];
    }
    s.description = description.into();
    s
}

fn motor_robust_circle() -> Scenario {
    motor_robust(
        robust_circle(),
        "The robust circle with a real drive instead of the paper's torque map. Watch the bob: \
         with the paper's map [τ, τ] it trails behind the acceleration (the torque pushes shell and \
         pendulum alike); with the motor [−2τ, τ] it leans forward into the acceleration, as in a \
         real pendulum-driven ball, where gravity's pull on the leaning bob is what rolls the \
         shell. The motor holds less, so the governor runs the circle slower; the tilt loop is \
         gentler than on the paper's map, so that a plant 20 % off keeps its pendulum down.",
    )
}

fn motor_robust_figure_eight() -> Scenario {
    motor_robust(
        robust_figure_eight(),
        "The robust figure-eight on the motor drive: the governor slows the desired point on the \
         tight loops to what the drive holds at its 0.6 rad tilt limit.",
    )
}

fn motor_robust_rounded_square() -> Scenario {
    motor_robust(
        robust_rounded_square(),
        "The robust rounded square on the motor drive: slower into each corner than on the \
         paper's map, the pendulum leaning into the turn.",
    )
}

/// The real robot's floor: 2° downhill towards 0.5 rad.
fn real_floor() -> WorldConfig {
    WorldConfig {
        slope_rad: 2f64.to_radians(),
        downhill_heading_rad: 0.5,
        ..WorldConfig::default()
    }
}

/// A geared motor slow enough that its no-load speed binds on the circle.
fn real_motor_config() -> MotorConfig {
    MotorConfig {
        enabled: true,
        stall_torque_nm: 1.5,
        no_load_speed_radps: 3.5,
        torque_limit_nm: 1.2,
        time_constant_secs: 0.005,
    }
}

/// A 100 Hz controller that reads 4096-count encoders one period late.
fn real_sampling() -> SamplingConfig {
    SamplingConfig {
        period_secs: 0.01,
        delay_periods: 1,
        encoder_counts: 4096,
    }
}

/// A 2 N·s push on the shell at 8 s, over 0.1 s.
fn real_pushes() -> Vec<PushConfig> {
    vec![PushConfig {
        time_secs: 8.0,
        heading_rad: 0.5,
        impulse_ns: 2.0,
        duration_secs: 0.1,
    }]
}

/// The `real-…` family's outer loop `λ = γ`, 1/s, inner `k_δ`, rad/s², and governor lag, m:
/// a quicker outer loop brings the robot back from the push within 3 s, and a governor that
/// halves its rate only at 10 cm of lag keeps the run going on the slope, the carpet and the
/// slow motor together.
const REAL_OUTER_GAIN: f64 = 3.0;
const REAL_TILT_K: f64 = 3.0;
const REAL_GOVERNOR_LAG_M: f64 = 0.1;

/// A `real-…` preset: the robust circle on the motor drive with `edit` applied. It keeps the
/// paper map's inner tilt gains, not [`motor_robust`]'s: those hold a plant 20 % off but let
/// the 2 N·s push of `real-push` throw the robot too far off the circle, so the real family is
/// not yet robust to a wrong robot as `motor-robust-circle` is.
fn real(description: &str, edit: impl FnOnce(&mut Scenario)) -> Scenario {
    let mut s = motor(robust_circle());
    s.controller.cascade.lambda = [REAL_OUTER_GAIN; 2];
    s.controller.cascade.gamma = [REAL_OUTER_GAIN; 2];
    s.controller.cascade.tilt_k = REAL_TILT_K;
    s.reference.governor.lag_m = REAL_GOVERNOR_LAG_M;
    edit(&mut s);
    s.description = description.into();
    s
}

/// The slope of `real-slope`, rad.
const HILL_SLOPE_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// The pendulum of `real-slope`'s robot, twice the paper's 0.075 m, m.
const HILL_PENDULUM_M: f64 = 0.15;
/// The circle's rate on the slope, rad/s.
const HILL_RATE_RADPS: f64 = 0.7;
/// `real-slope`'s rate-observer poles, 1/s (three, per axis). With the default −20, robots
/// whose pendulum is shorter than the model's go over the top (a third of a ±20 % Monte
/// Carlo); at −10 none of 6 × 60 did (seeds 1–6), and the nominal run tracks closer.
const HILL_OBSERVER_POLE: f64 = -10.0;

fn real_slope() -> Scenario {
    real(
        "The robust circle on the motor drive on a floor falling 5° towards 0.5 rad (eqs. W1–W2: \
         gravity pulls the whole robot along the floor, and the pendulum hangs from the true \
         vertical), at 0.7 rad/s. The paper's robot cannot: it needs 0.53 of its 0.8 rad tilt \
         just to stand on 5°, and what is left does not hold the circle (load this preset with \
         a 0.075 m pendulum and feasibility says so before the run), so this robot's pendulum \
         is twice as long, 0.15 m. The controller's \
         model knows nothing of the slope: the model-based observer's RBF network learns the \
         missing shell acceleration, and the robot stays within millimetres of the circle. \
         Compare the same floor with the RBF network off.",
        |s| {
            s.world = WorldConfig {
                slope_rad: HILL_SLOPE_RAD,
                ..real_floor()
            };
            s.plant.pendulum_length_m = HILL_PENDULUM_M;
            s.reference.angular_rate_radps = HILL_RATE_RADPS;
            for poles in &mut s.observer.poles {
                poles.rate = [[HILL_OBSERVER_POLE, 0.0]; 3];
            }
        },
    )
}

fn real_slope_rbf_off() -> Scenario {
    let mut s = real_slope();
    s.observer.rbf.enabled = false;
    s.description = "The 5° floor with the RBF network switched off: the observer's model \
        believes the floor is flat and nothing learns the slope's pull, so the robot cannot hold \
        the circle: it slides down the slope, metres from the path, its pendulum down."
        .into();
    s
}

fn real_carpet() -> Scenario {
    real(
        "The robust circle on the motor drive on carpet: rolling resistance of 1 % of the weight \
         (smoothed Coulomb) and 0.5 N·s/m viscous (eq. W3). The pendulum leans further to keep \
         the robot rolling, and the RBF network learns the drag the model misses.",
        |s| {
            s.world.rolling_coulomb = 0.01;
            s.world.rolling_viscous_nspm = 0.5;
        },
    )
}

fn real_motor() -> Scenario {
    real(
        "The robust circle with a small geared motor: 1.5 N·m stall torque, 3.5 rad/s no-load \
         speed of the shell–pendulum joint, a 1.2 N·m current limit and a 5 ms torque lag (eqs. \
         H1–H2). The torque it delivers falls as the joint turns faster; the plots show it beside \
         the controller's demand.",
        |s| s.motor = real_motor_config(),
    )
}

fn real_digital() -> Scenario {
    real(
        "The robust circle run by a 100 Hz microcontroller: the torque is held for 10 ms, the \
         shell encoders count 4096 per revolution, and each reading reaches the controller one \
         period (10 ms) late. The observer runs at the controller's rate on those readings.",
        |s| s.sampling = real_sampling(),
    )
}

fn real_push() -> Scenario {
    real(
        "The robust circle on the motor drive, pushed at 8 s: 2 N·s on the shell towards 0.5 rad \
         over 0.1 s, which changes the robot's speed by about 0.4 m/s. The pendulum swings, the \
         tilt loop damps it and the robot returns to the circle.",
        |s| s.world.pushes = real_pushes(),
    )
}

fn real_robot() -> Scenario {
    real(
        "Everything at once: the 2° floor, carpet, the small motor, the 100 Hz controller with \
         late encoder readings, and the push at 8 s. The robust design keeps the pendulum down; \
         the tracking is centimetres, not millimetres.",
        |s| {
            s.world = WorldConfig {
                rolling_coulomb: 0.01,
                rolling_viscous_nspm: 0.5,
                pushes: real_pushes(),
                ..real_floor()
            };
            s.motor = real_motor_config();
            s.sampling = real_sampling();
        },
    )
}
