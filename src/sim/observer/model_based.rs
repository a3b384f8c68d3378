//! The model-based observer (NOTES §5): `x̂̇ = f_nom(x̂, u) + r̂ + L (y − C x̂)`, with `L` from
//! pole placement per axis ([`super::poles`]) and `r̂` an RBF estimate of the shell
//! acceleration the nominal model misses, learned from the shell-rate error.
//!
//! The residual acts on `θ̈` and `α̈` alike, so it leaves the pendulum's relative dynamics
//! to the model: the measurements fix the tilt's scale only through the model (NOTES §5).

use nalgebra::Vector2;

use super::poles::AxisGain;
use super::rbf::{RbfConfig, RbfNetwork};
use super::{Observer, ObserverStep};
use crate::model::{Axis, Model, State, rk4_step};

/// Scales of the RBF inputs `(δ̂, δ̇̂)`: the network's `[−1, 1]` box covers
/// ±0.3 rad of tilt and ±1 rad/s of tilt rate.
const RBF_SCALES: [f64; 2] = [0.3, 1.0];

/// The model-based observer of the module documentation, on the nominal model, with an
/// optional RBF residual per axis.
pub struct ModelBasedObserver {
    model: Model,
    x_hat: State,
    gains: [[[f64; 2]; 4]; 2],
    rbf: Option<[RbfNetwork<2, 1>; 2]>,
    residual: Vector2<f64>,
}

impl ModelBasedObserver {
    /// `gains` per axis from [`AxisGain::place`] on `model`'s linearization.
    pub fn new(model: Model, x_hat0: State, gains: [AxisGain; 2], rbf: &RbfConfig) -> Self {
        let mut observer = Self {
            model,
            x_hat: x_hat0,
            gains: gains.map(|g| g.in_plant_coordinates()),
            rbf: rbf
                .enabled
                .then(|| std::array::from_fn(|_| RbfNetwork::new(*rbf, RBF_SCALES))),
            residual: Vector2::zeros(),
        };
        observer.evaluate_rbf();
        observer
    }

    fn evaluate_rbf(&mut self) {
        let Some(nets) = self.rbf.as_mut() else {
            return;
        };
        for (axis, net) in Axis::BOTH.into_iter().zip(nets.iter_mut()) {
            let o = axis.offset();
            let x = &self.x_hat;
            net.evaluate(&[x[o + 2] - x[o], x[o + 3] - x[o + 1]]);
            self.residual[axis.index()] = net.output()[0];
        }
    }
}

impl Observer for ModelBasedObserver {
    fn estimate(&self) -> &State {
        &self.x_hat
    }

    fn shell_residual(&self) -> Vector2<f64> {
        self.residual
    }

    fn advance(&mut self, step: &ObserverStep<'_>) {
        let (u, r) = (*step.u, self.residual);
        // Shell-rate errors at the sampling instant drive the adaptation.
        let rate_errors = Axis::BOTH
            .map(|axis| step.y_start[2 * axis.index() + 1] - self.x_hat[axis.offset() + 1]);
        let (model, gains) = (&self.model, &self.gains);
        self.x_hat = rk4_step(&self.x_hat, step.dt, |x, s| {
            let y = step.y_at(s);
            let mut dx = model.derivative(x, &u);
            for axis in Axis::BOTH {
                let (o, i) = (axis.offset(), axis.index());
                let err = [y[2 * i] - x[o], y[2 * i + 1] - x[o + 1]];
                let l = &gains[i];
                for row in 0..4 {
                    dx[o + row] += l[row][0] * err[0] + l[row][1] * err[1];
                }
                dx[o + 1] += r[i];
                dx[o + 3] += r[i];
            }
            dx
        });
        if let Some(nets) = self.rbf.as_mut() {
            for (net, err) in nets.iter_mut().zip(rate_errors) {
                net.adapt(&[err], step.dt);
            }
        }
        self.evaluate_rbf();
    }
}
