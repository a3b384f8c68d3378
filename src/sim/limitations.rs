//! Combinations of controller, observer, input map and reference that cannot work, said before
//! the run with the reason, so that no option fails in silence.
//!
//! Each rule states a fact derived elsewhere in the core or in `docs/errata.md`:
//!
//! - eq. 25's observer is a chain of integrators: its pair `(A, C)` has observability rank 4 of
//!   8 (`docs/errata.md` §5), so it cannot estimate the pendulum's tilts, and every controller
//!   here acts on the estimated tilt (eq. 52 and the feedback linearization through `D(x̂)` and
//!   `J(x̂)`, the tilt cascade directly);
//! - on the motor drive `J` vanishes at a tilt of ±π/3 (`docs/errata.md` §2): a law that
//!   divides by `J` and does not keep the tilt below it (eq. 52, the feedback linearization)
//!   loses its grip as soon as the path or the start asks for a lean near it;
//! - eq. 52 and the feedback linearization ask for the clock's acceleration whatever the tilt:
//!   on a reference that asks for more than the robot holds at the tilt limit
//!   ([`Feasibility`]) and without the speed governor, the pendulum passes the limit;
//! - a push is an impulse on the shell that the design must catch: whether it does is found by
//!   running the scenario itself past the push ([`pushes_lost`]), so a push that throws the
//!   pendulum over the top is said before the run is played, not discovered in it.

use serde::Serialize;

use super::feasibility::Feasibility;
use super::observer::ObserverKind;
use super::params::InputMap;
use super::record::EventKind;
use super::scenario::Scenario;
use super::simulation::Simulation;

/// How long after a push ends a pendulum that goes over the top counts as thrown by it, s.
pub const CATCH_SECS: f64 = 3.0;

/// Why a scenario cannot work, and the setting to change.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Limitation {
    /// The scenario field whose choice makes it so, e.g. `observer.kind`.
    pub field: &'static str,
    /// What goes wrong, in a sentence.
    pub reason: String,
}

/// The limitations of `scenario`, given its feasibility (none: it can work).
pub fn of(scenario: &Scenario, feasibility: &Feasibility) -> Vec<Limitation> {
    let mut out = Vec::new();
    let law = scenario.controller.kind;
    if scenario.observer.kind == ObserverKind::PaperLiteral {
        out.push(Limitation {
            field: "observer.kind",
            reason: format!(
                "eq. 25's observer cannot see the pendulum (observability rank 4 of 8: its tilt \
                 estimates drift), and the {} acts on the estimated tilt: the pendulum is lost. \
                 Use the model-based observer.",
                law.label()
            ),
        });
    }
    let divides_by_j = law.divides_by_j();
    if divides_by_j && scenario.input_map == InputMap::Motor {
        out.push(Limitation {
            field: "controller.kind",
            reason: format!(
                "the {} divides by J, which vanishes at a tilt of ±π/3 on the motor drive, and \
                 nothing in it keeps the tilt below that: the pendulum goes over, or a motor too \
                 weak to throw it loses the path. Use the tilt cascade.",
                law.label()
            ),
        });
    } else if divides_by_j && !scenario.reference.governor.enabled && !feasibility.feasible() {
        out.push(Limitation {
            field: "controller.kind",
            reason: format!(
                "the path asks for {:.2} m/s² and the robot holds {:.2} m/s² at the tilt limit; \
                 the {} asks for the clock's acceleration whatever the tilt, so the pendulum \
                 passes the limit. Use the tilt cascade with the speed governor, or a slower path.",
                feasibility.peak_accel_mps2,
                feasibility.capacity_mps2,
                law.label()
            ),
        });
    }
    out.extend(pushes_lost(scenario));
    out
}

/// The first push the design does not catch: the scenario is run (as it would run) to
/// [`CATCH_SECS`] past its last push; a pendulum first over the top during a push or within
/// [`CATCH_SECS`] after it is the push's doing. Nothing when the run goes over before any push
/// (that is not the push's doing) or a scenario has no pushes.
pub fn pushes_lost(scenario: &Scenario) -> Vec<Limitation> {
    let pushes = &scenario.world.pushes;
    let Some(last_end) = pushes
        .iter()
        .map(|p| p.time_secs + p.duration_secs)
        .reduce(f64::max)
    else {
        return Vec::new();
    };
    let Ok(mut sim) = Simulation::new(scenario.clone()) else {
        return Vec::new();
    };
    let until = (last_end + CATCH_SECS).min(scenario.duration_secs);
    let over = |sim: &Simulation| {
        sim.monitor()
            .events
            .iter()
            .find(|e| matches!(e.kind, EventKind::OverTop { .. }))
            .map(|e| e.t_secs)
    };
    while sim.time() < until && over(&sim).is_none() && matches!(sim.step(), Ok(true)) {}
    let Some(t_over) = over(&sim) else {
        return Vec::new();
    };
    pushes
        .iter()
        .find(|p| (p.time_secs..=p.time_secs + p.duration_secs + CATCH_SECS).contains(&t_over))
        .map(|p| Limitation {
            field: "world.pushes",
            reason: format!(
                "the push at {} s ({} N·s) throws the pendulum over the top at {t_over:.2} s: \
                 this design does not catch it. Push less hard, or raise the torque limit or \
                 the tilt gains.",
                p.time_secs, p.impulse_ns
            ),
        })
        .into_iter()
        .collect()
}
