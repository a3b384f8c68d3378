//! What a robot holds at a tilt limit: a pendulum drive accelerates the robot by leaning its
//! pendulum, and held at a constant tilt `δ` one axis accelerates at [`Model::held_accel`]
//! (eq. 17 at constant tilt; on a floor, W2 and W4). A tilt limit `δ_max` therefore bounds the
//! acceleration the robot can keep up, its *capacity*, and the steepest floor it stands on.
//! The scenario's rules and the feasibility of a run both read these; nothing here knows a
//! scenario.

use super::error::SimError;
use super::model::{Axis, Model};
use super::world::{AxisGravity, World};

/// Grid on which the held acceleration must grow with the tilt up to `δ_max`.
const MONOTONE_SAMPLES: usize = 64;

/// The largest acceleration, m/s², that one axis of `model` holds with `|δ| ≤ max_tilt_rad`.
/// The held acceleration grows with the tilt up to the limit (see [`check_tilt_limit`]), so
/// this is its size at the limit.
pub fn capacity(model: &Model, max_tilt_rad: f64) -> f64 {
    model.held_accel(Axis::X, max_tilt_rad).abs()
}

/// The steepest floor, rad, on which one axis of `model` can stand still with `|δ| ≤
/// max_tilt_rad`, the floor falling along that axis (a diagonal slope shares its pull
/// between the axes): the largest `σ` for which some tilt within the limit holds `s̈ = 0`.
pub fn steepest_held_slope(model: &Model, max_tilt_rad: f64) -> f64 {
    let g = model.params.gravity_mps2;
    let holds = |slope: f64| {
        let gravity = AxisGravity {
            normal: g * crate::math::cos(slope),
            along: g * crate::math::sin(slope),
        };
        let a = model.held_shell_accel_on(max_tilt_rad, gravity, 0.0);
        let b = model.held_shell_accel_on(-max_tilt_rad, gravity, 0.0);
        a.min(b) < 0.0 && a.max(b) > 0.0
    };
    let (mut lo, mut hi) = (0.0, 0.999 * std::f64::consts::FRAC_PI_2);
    if holds(hi) {
        return hi;
    }
    for _ in 0..48 {
        let mid = 0.5 * (lo + hi);
        if holds(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The largest acceleration, m/s², that `model` holds with `|δ| ≤ max_tilt_rad` in every
/// direction along both axes on the floor of `world`, against a rolling resistance at
/// `speed_mps`: the smaller of uphill and downhill, of X and Y. Zero or less means the robot
/// cannot climb its floor at that speed.
pub fn capacity_on(model: &Model, world: &World, max_tilt_rad: f64, speed_mps: f64) -> f64 {
    let rho = model.radius();
    // The resistance's size while rolling at `speed_mps` (W3), as a force on the shell.
    let resisting = rho * world.resistance(rho, -speed_mps.max(0.0) / rho).abs();
    Axis::BOTH
        .iter()
        .map(|&axis| {
            let gravity = world.gravity(axis);
            let held = |delta: f64, force: f64| model.held_shell_accel_on(delta, gravity, force);
            let ends = |force: f64| [held(max_tilt_rad, force), held(-max_tilt_rad, force)];
            // Towards +ξ the resistance pulls back, towards −ξ forwards.
            let forwards = ends(-resisting).into_iter().fold(f64::MIN, f64::max);
            let backwards = ends(resisting).into_iter().fold(f64::MAX, f64::min);
            rho * forwards.min(-backwards)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Checks that the held acceleration grows strictly with the tilt on `(0, δ_max]`, so that
/// every acceleration up to the capacity has exactly one tilt (what the tilt cascade and the
/// governor rely on). `what` names the model in the message.
pub fn check_tilt_limit(model: &Model, max_tilt_rad: f64, what: &str) -> Result<(), SimError> {
    let mut previous = 0.0;
    for k in 1..=MONOTONE_SAMPLES {
        let delta = max_tilt_rad * k as f64 / MONOTONE_SAMPLES as f64;
        let held = model.held_accel(Axis::X, delta).abs();
        // NaN (a degenerate model) counts as not growing.
        if held.partial_cmp(&previous) != Some(std::cmp::Ordering::Greater) {
            return Err(SimError::InvalidParameter {
                field: "max_tilt_rad".into(),
                value: format!("{max_tilt_rad}"),
                allowed: format!(
                    "a tilt up to which the {what} model's held acceleration grows with the \
                     tilt (it stops growing at δ ≈ {:.3} rad)",
                    delta
                ),
            });
        }
        previous = held;
    }
    Ok(())
}
