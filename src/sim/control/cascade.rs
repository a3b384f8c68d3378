//! The tilt cascade: the paper's sliding-mode law (eqs. 46–52 with `ζ = I`) computes the
//! acceleration each axis should have, but instead of inverting `J` (eq. 52) it asks the
//! pendulum for the tilt that holds that acceleration, never more than the tilt limit, and
//! a second sliding-mode loop makes the pendulum follow that tilt. The pendulum's swing is
//! then a controlled state, damped by the inner loop, instead of the undamped zero dynamics
//! of the output law.
//!
//! Per axis, from the observer's estimates (the pendulum is not measured):
//!
//! ```text
//! outer:  S = ė + λ e                                                 (46)
//!         v = G̈_d − λ ė − γ S − k tanh(S/ε) − r̂                      (52, ζ = I, less the RBF residual r̂)
//!         v̇ = G⃛_d − λ ë − γ Ṡ − (k/ε) sech²(S/ε) Ṡ,  ë = a(δ̂) + r̂ − G̈_d
//! tilt:   δ_d = a⁻¹(sat(v)),  δ̇_d = sat′(v) v̇ / a′(δ_d)
//! inner:  σ = (δ̇ − δ̇_d) + λ_δ (δ − δ_d)
//!         τ = [−f_δ − λ_δ (δ̇ − δ̇_d) − γ_δ σ − k_δ tanh(σ/ε_δ)] / b_δ     (52 on the tilt)
//! ```
//!
//! `a(δ)` is the held acceleration of [`Model::held_accel`] (eq. 17 at constant tilt),
//! `δ̈ = f_δ + b_δ τ` the nominal tilt dynamics of eq. 19, and `sat` a smooth limit that is the identity up to 80 % of the capacity
//! `a(δ_max)` and never reaches it, so `|δ_d| < δ_max` always. The price is exactness: the
//! output follows `a(δ)` only as fast as the tilt loop settles, so the tracking error is
//! millimetres where eq. 52 gets micrometres — and the pendulum never goes over the top.

use std::cell::RefCell;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::safety::SafetyActivity;
use super::{ControlInput, ControlOutput, Controller};
use crate::lanes::F2;
use crate::math;
use crate::model::{Axis, Model};

/// Entries of the inverse tilt table, over `[0, a(δ_max)]`.
const TABLE_SAMPLES: usize = 256;
/// Share of the capacity up to which `sat` is the identity.
const LINEAR_SHARE: f64 = 0.8;

/// Gains of the tilt cascade: the outer sliding-mode loop on the position and the inner one
/// on the tilt.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CascadeGains {
    /// Outer `λ` per axis of `S = ė + λ e` (eq. 46), 1/s. Default 2.
    pub lambda: [f64; 2],
    /// Outer reaching gain `γ` per axis (eq. 48 with `ζ = I`), 1/s. Default 2.
    pub gamma: [f64; 2],
    /// Outer switching gain `k` per axis (eq. 50), m/s². Default 0.05.
    pub k: [f64; 2],
    /// Outer boundary layer `ε` of `tanh(S/ε)`, m/s. Default 0.05.
    pub boundary_layer: f64,
    /// Inner `λ_δ` of `σ = δ̇ − δ̇_d + λ_δ (δ − δ_d)`, 1/s. Default 15.
    pub tilt_lambda: f64,
    /// Inner reaching gain `γ_δ`, 1/s. Default 15.
    pub tilt_gamma: f64,
    /// Inner switching gain `k_δ`, rad/s². Default 1.
    pub tilt_k: f64,
    /// Inner boundary layer `ε_δ`, rad/s. Default 0.5.
    pub tilt_boundary_layer: f64,
}

impl Default for CascadeGains {
    fn default() -> Self {
        Self {
            lambda: [2.0, 2.0],
            gamma: [2.0, 2.0],
            k: [0.05, 0.05],
            boundary_layer: 0.05,
            tilt_lambda: 15.0,
            tilt_gamma: 15.0,
            tilt_k: 1.0,
            tilt_boundary_layer: 0.5,
        }
    }
}

/// The inverse of the held acceleration `a(δ)` on `[0, δ_max]`, tabulated evenly in `a`.
#[derive(Clone, Debug)]
struct TiltMap {
    /// `δ` at `a = k · step`, rad.
    tilt: Vec<f64>,
    /// Table spacing, m/s².
    step: f64,
    /// The capacity `a(δ_max)`, m/s².
    capacity: f64,
    /// Sign of `a(δ)` for `δ > 0` per axis (the bob trails or leads the acceleration).
    orientation: [f64; 2],
}

impl TiltMap {
    /// The map of `model` up to `max_tilt_rad`: the last one built on this thread when it was
    /// built from the same model and limit (a sweep's or a Monte Carlo's runs share their
    /// nominal model, and the bisections cost a third of a millisecond), else a new one.
    fn shared(model: &Model, max_tilt_rad: f64) -> Arc<Self> {
        thread_local! {
            static LAST: RefCell<Option<(Model, f64, Arc<TiltMap>)>> = const { RefCell::new(None) };
        }
        LAST.with_borrow_mut(|last| match last {
            Some((m, limit, map)) if m == model && *limit == max_tilt_rad => Arc::clone(map),
            _ => {
                let map = Arc::new(Self::new(model, max_tilt_rad));
                *last = Some((*model, max_tilt_rad, Arc::clone(&map)));
                map
            }
        })
    }

    /// `model`'s held acceleration must grow with the tilt on `(0, δ_max]`
    /// ([`crate::capacity::check_tilt_limit`]).
    fn new(model: &Model, max_tilt_rad: f64) -> Self {
        let held = |delta: f64| model.held_accel(Axis::X, delta).abs();
        let capacity = held(max_tilt_rad);
        let step = capacity / TABLE_SAMPLES as f64;
        let tilt = (0..=TABLE_SAMPLES)
            .map(|k| {
                let target = k as f64 * step;
                let (mut lo, mut hi) = (0.0, max_tilt_rad);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if held(mid) < target {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                0.5 * (lo + hi)
            })
            .collect();
        Self {
            tilt,
            step,
            capacity,
            orientation: Axis::BOTH.map(|axis| model.held_accel(axis, max_tilt_rad).signum()),
        }
    }

    /// The tilt `δ` that holds acceleration `accel` (`|accel| < capacity`) on axis `i`, and
    /// `dδ/da`.
    fn tilt_for(&self, i: usize, accel: f64) -> (f64, f64) {
        let x = (accel.abs() / self.step).min(TABLE_SAMPLES as f64 - 1e-9);
        let k = x as usize;
        let frac = x - k as f64;
        let (lo, hi) = (self.tilt[k], self.tilt[k + 1]);
        let sign = self.orientation[i] * accel.signum();
        (
            sign * (lo + frac * (hi - lo)),
            self.orientation[i] * (hi - lo) / self.step,
        )
    }
}

/// `sat(v)` and `sat′(v)`: the identity up to `LINEAR_SHARE · limit`, then a tanh that
/// approaches `limit` without reaching it.
fn soft_limit(v: f64, limit: f64) -> (f64, f64) {
    let knee = LINEAR_SHARE * limit;
    if v.abs() <= knee {
        return (v, 1.0);
    }
    let room = limit - knee;
    let t = math::tanh((v.abs() - knee) / room);
    ((knee + room * t).copysign(v), 1.0 - t * t)
}

/// The tilt cascade controller (see the module documentation) on a nominal model: the same
/// model whose accelerations and tilt sines the input carries ([`ControlInput::nominal`]).
pub struct TiltCascade {
    gains: CascadeGains,
    model: Model,
    map: Arc<TiltMap>,
}

impl TiltCascade {
    /// The cascade on the nominal `model` with tilt limit `max_tilt_rad`.
    pub fn new(gains: CascadeGains, model: Model, max_tilt_rad: f64) -> Self {
        Self {
            gains,
            map: TiltMap::shared(&model, max_tilt_rad),
            model,
        }
    }
}

impl Controller for TiltCascade {
    fn control(&mut self, input: &ControlInput) -> ControlOutput {
        let g = &self.gains;
        let (e, e_dot) = (input.error(), input.error_rate());
        let mut out = ControlOutput {
            safety: SafetyActivity::default(),
            ..ControlOutput::default()
        };
        // Outer loop: eq. 52's demand with ζ = I, and its rate from eq. 43; both axes' switching
        // terms at once.
        let surface: [f64; 2] = std::array::from_fn(|i| e_dot[i] + g.lambda[i] * e[i]);
        let sw = (F2::new(surface[0], surface[1]) / g.boundary_layer)
            .tanh()
            .lanes();
        let mut inner = [(0.0, 0.0); 2];
        for axis in Axis::BOTH {
            let i = axis.index();
            let (lambda, gamma, k) = (g.lambda[i], g.gamma[i], g.k[i]);
            let demand = input.reference.acc[i]
                - lambda * e_dot[i]
                - gamma * surface[i]
                - k * sw[i]
                - input.residual[i];
            // The acceleration the current tilt holds: the outer loop's own model of the
            // output. (`D + J U` would feed the torque straight back into its own demand.)
            let (sin, cos) = (input.nominal.sin.lane(i), input.nominal.cos.lane(i));
            let accel_hat = self.model.held_accel_at(axis, sin, cos) + input.residual[i];
            let e_ddot = accel_hat - input.reference.acc[i];
            let surface_dot = e_ddot + lambda * e_dot[i];
            let demand_dot = input.reference.jerk[i]
                - lambda * e_ddot
                - (gamma + k / g.boundary_layer * (1.0 - sw[i] * sw[i])) * surface_dot;
            // The tilt that holds it, within the limit.
            let (held, slope) = soft_limit(demand, self.map.capacity);
            out.safety.accel_clip[i] = slope < 1.0;
            let (tilt_d, dtilt_da) = self.map.tilt_for(i, held);
            let tilt_rate_d = dtilt_da * slope * demand_dot;
            let rate_error = input.tilt_rate[i] - tilt_rate_d;
            let sigma = rate_error + g.tilt_lambda * (input.tilt[i] - tilt_d);
            inner[i] = (rate_error, sigma);
            out.surface[i] = surface[i];
        }
        // Inner loop: eq. 52's structure on the tilt, both axes' switching terms at once.
        let sigma = F2::new(inner[0].1, inner[1].1);
        let sw = (sigma / g.tilt_boundary_layer).tanh().lanes();
        for axis in Axis::BOTH {
            let i = axis.index();
            let (rate_error, sigma) = inner[i];
            let (f, b) = input.nominal.accel.axis(axis).tilt();
            let tilt_accel = -g.tilt_lambda * rate_error - g.tilt_gamma * sigma - g.tilt_k * sw[i];
            let torque = (tilt_accel - f) / b;
            out.commanded[i] = if torque.is_finite() { torque } else { 0.0 };
        }
        out.lyapunov = 0.5 * out.surface.norm_squared();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{InputMap, RobotParams};
    use approx::assert_relative_eq;

    /// A cascade on the model and limit of the last one shares its map; any other model or
    /// limit gets its own, built afresh.
    #[test]
    fn tilt_maps_are_shared_only_by_the_same_model_and_limit() {
        let paper = Model::new(RobotParams::default(), InputMap::Paper);
        let heavier = Model::new(
            RobotParams {
                pendulum_mass_kg: 1.5 * RobotParams::default().pendulum_mass_kg,
                ..RobotParams::default()
            },
            InputMap::Paper,
        );
        let first = TiltMap::shared(&paper, 0.8);
        assert!(Arc::ptr_eq(&first, &TiltMap::shared(&paper, 0.8)));
        for (model, limit) in [(heavier, 0.8), (paper, 0.7)] {
            let other = TiltMap::shared(&model, limit);
            assert!(!Arc::ptr_eq(&first, &other));
            let fresh = TiltMap::new(&model, limit);
            assert_eq!(
                (other.tilt.as_slice(), other.capacity),
                (fresh.tilt.as_slice(), fresh.capacity)
            );
        }
        assert_eq!(TiltMap::shared(&paper, 0.8).tilt, first.tilt);
    }

    #[test]
    fn tilt_map_inverts_the_held_acceleration() {
        for map in InputMap::ALL {
            let model = Model::new(RobotParams::default(), map);
            let tilts = TiltMap::new(&model, 1.0);
            for axis in Axis::BOTH {
                for delta in [-0.9, -0.3, 0.0, 0.2, 0.7, 0.95] {
                    let a = model.held_accel(axis, delta);
                    let (back, slope) = tilts.tilt_for(axis.index(), a);
                    assert_relative_eq!(back, delta, epsilon = 1e-4);
                    let h = 1e-6;
                    let fd = 2.0 * h
                        / (model.held_accel(axis, delta + h) - model.held_accel(axis, delta - h));
                    assert_relative_eq!(slope, fd, max_relative = 2e-2);
                }
            }
        }
    }

    #[test]
    fn soft_limit_is_smooth_and_bounded() {
        let (limit, h) = (2.0, 1e-7);
        for v in [-50.0, -1.7, -0.5, 0.0, 1.5, 1.61, 3.0, 1e6] {
            let (y, slope) = soft_limit(v, limit);
            assert!(y.abs() <= limit);
            if v.abs() < 100.0 {
                let fd = (soft_limit(v + h, limit).0 - soft_limit(v - h, limit).0) / (2.0 * h);
                assert_relative_eq!(slope, fd, epsilon = 1e-5);
            }
        }
        assert_eq!(soft_limit(1.0, limit), (1.0, 1.0));
    }
}
