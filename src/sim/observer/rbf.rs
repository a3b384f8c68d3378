//! Radial basis function network of eqs. 31–33: Gaussian nodes `ξᵢ(z) = exp(−‖z − μᵢ‖²/η²)`,
//! output `ψ̂ ξ`, adaptation `ψ̂̇ = γ ẽ (L⁻¹ ξ)ᵀ` with the filter `L⁻¹(s) = 1/(s + p)` of eq. 64
//! (p = 2), plus an optional σ-modification `− σ γ ψ̂` that keeps the weights bounded.
//!
//! The network is evaluated once per simulation step and held over it, like the control
//! (a sampled design). Data are laid out node-contiguous so the loops vectorize, and the
//! Gaussians are taken two nodes at a time ([`F2::exp`]).

use serde::{Deserialize, Serialize};

use crate::lanes::F2;
use crate::math;

/// Settings of the RBF residual learner.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RbfConfig {
    /// Include the RBF network in the observer; off, the observer has no RBF term.
    pub enabled: bool,
    /// Number of Gaussian nodes (per axis for the model-based observer). Paper: 18.
    pub nodes: usize,
    /// Width `η` of every node, in the network's normalized input units.
    pub width: f64,
    /// Learning rate `γ` of eq. 33.
    pub learning_rate: f64,
    /// σ-modification (leakage) `σ ≥ 0`, 1/s per unit learning rate; 0 is the printed law.
    pub sigma: f64,
    /// Filter the basis through `L⁻¹(s) = 1/(s + p)` before adapting (eq. 33, eq. 64).
    pub filter: bool,
    /// Pole `p` of the filter, rad/s. Paper: 2.
    pub filter_pole_radps: f64,
}

impl Default for RbfConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            nodes: 18,
            width: 3.0,
            learning_rate: 10.0,
            sigma: 0.01,
            filter: true,
            filter_pole_radps: 2.0,
        }
    }
}

/// A network with `D` inputs and `O` outputs.
#[derive(Clone, Debug)]
pub struct RbfNetwork<const D: usize, const O: usize> {
    /// Centres, `centres[d][i]`: coordinate `d` of node `i`.
    centres: [Vec<f64>; D],
    /// Input scales: the network sees `z_d / scales[d]`.
    scales: [f64; D],
    inv_width_sq: f64,
    /// Weights `ψ̂`, `weights[o][i]`.
    weights: [Vec<f64>; O],
    basis: Vec<f64>,
    filtered: Vec<f64>,
    config: RbfConfig,
    /// The filter's `1 − e^(−p dt)` for the last `dt` adapted over: `(dt, value)`.
    filter_gain: (f64, f64),
}

impl<const D: usize, const O: usize> RbfNetwork<D, O> {
    /// Nodes at the first points of a Halton sequence spread over `[−1, 1]^D` (in scaled
    /// units), so any node count covers the box evenly.
    pub fn new(config: RbfConfig, scales: [f64; D]) -> Self {
        let n = config.nodes;
        let centres = std::array::from_fn(|d| {
            (1..=n)
                .map(|i| 2.0 * radical_inverse(i as u64, PRIMES[d % PRIMES.len()]) - 1.0)
                .collect()
        });
        Self {
            centres,
            scales,
            inv_width_sq: 1.0 / (config.width * config.width),
            weights: std::array::from_fn(|_| vec![0.0; n]),
            basis: vec![0.0; n],
            filtered: vec![0.0; n],
            config,
            filter_gain: (f64::NAN, f64::NAN),
        }
    }

    /// Evaluates the basis at `input` and keeps it for [`Self::output`] and [`Self::adapt`].
    pub fn evaluate(&mut self, input: &[f64; D]) {
        let scaled: [f64; D] = std::array::from_fn(|d| input[d] / self.scales[d]);
        self.basis.fill(0.0);
        for (centre, z) in self.centres.iter().zip(scaled) {
            for (acc, c) in self.basis.iter_mut().zip(centre) {
                let diff = z - c;
                *acc += diff * diff;
            }
        }
        let k = -self.inv_width_sq;
        let mut pairs = self.basis.chunks_exact_mut(2);
        for pair in &mut pairs {
            let exp = (F2::new(pair[0], pair[1]) * k).exp();
            pair.copy_from_slice(&exp.lanes());
        }
        for v in pairs.into_remainder() {
            *v = math::exp(k * *v);
        }
    }

    /// `ψ̂ ξ` for the last evaluated basis.
    pub fn output(&self) -> [f64; O] {
        std::array::from_fn(|o| {
            self.weights[o]
                .iter()
                .zip(&self.basis)
                .map(|(w, b)| w * b)
                .sum()
        })
    }

    /// One step of the adaptation law with output errors `errors` over `dt` seconds.
    pub fn adapt(&mut self, errors: &[f64; O], dt: f64) {
        let regressor = if self.config.filter {
            // dt is the same step after step: its exponential is computed once.
            if self.filter_gain.0 != dt {
                let gain = 1.0 - math::exp(-self.config.filter_pole_radps * dt);
                self.filter_gain = (dt, gain);
            }
            let alpha = self.filter_gain.1;
            for (f, b) in self.filtered.iter_mut().zip(&self.basis) {
                *f += alpha * (b - *f);
            }
            &self.filtered
        } else {
            &self.basis
        };
        let rate = self.config.learning_rate * dt;
        let leak = 1.0 - self.config.sigma * rate;
        for (weights, e) in self.weights.iter_mut().zip(errors) {
            let gain = rate * e;
            for (w, r) in weights.iter_mut().zip(regressor) {
                *w = leak * *w + gain * r;
            }
        }
    }

    /// Largest weight magnitude, for diagnostics.
    pub fn max_weight(&self) -> f64 {
        self.weights
            .iter()
            .flatten()
            .fold(0.0, |m: f64, w| m.max(w.abs()))
    }
}

const PRIMES: [u64; 8] = [2, 3, 5, 7, 11, 13, 17, 19];

/// Van der Corput radical inverse of `i` in `base`, in `[0, 1)`.
fn radical_inverse(mut i: u64, base: u64) -> f64 {
    let (mut inv, mut f) = (0.0, 1.0 / base as f64);
    while i > 0 {
        inv += f * (i % base) as f64;
        i /= base;
        f /= base as f64;
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With a constant target the network learns it through its own output error.
    #[test]
    fn learns_a_constant_offset() {
        let config = RbfConfig {
            learning_rate: 50.0,
            sigma: 0.0,
            filter: false,
            ..RbfConfig::default()
        };
        let mut net = RbfNetwork::<2, 1>::new(config, [1.0, 1.0]);
        let input = [0.1, -0.2];
        for _ in 0..20_000 {
            net.evaluate(&input);
            let err = 0.7 - net.output()[0];
            net.adapt(&[err], 1e-3);
        }
        net.evaluate(&input);
        assert!((net.output()[0] - 0.7).abs() < 1e-3, "{}", net.output()[0]);
    }

    #[test]
    fn centres_spread_over_the_box() {
        let net = RbfNetwork::<2, 1>::new(RbfConfig::default(), [1.0, 1.0]);
        for d in 0..2 {
            let c = &net.centres[d];
            assert!(c.iter().all(|v| (-1.0..1.0).contains(v)));
            assert!(c.iter().any(|&v| v < -0.5) && c.iter().any(|&v| v > 0.5));
        }
    }
}
