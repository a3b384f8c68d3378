//! A bounded Nelder–Mead simplex search in ask/tell form: the caller asks for the next point,
//! evaluates it however it likes (at once, or over several UI frames) and tells the cost.
//!
//! Standard coefficients (reflection 1, expansion 2, contraction ½, shrink ½; Lagarias et
//! al. 1998). Bounds: every trial point is clamped into the box `[lo, hi]` per coordinate
//! (projection), so no point outside the bounds is ever evaluated. The initial simplex is the
//! start and, per coordinate, the start moved by a quarter of the box width (inwards when
//! that would leave the box). Deterministic: ties are broken by a stable sort.

/// A point of the simplex and its cost.
#[derive(Clone, Debug)]
struct Vertex {
    x: Vec<f64>,
    cost: f64,
}

/// What the pending evaluation is for.
#[derive(Clone, Debug)]
enum Phase {
    /// Evaluating the initial vertex `next`.
    Init {
        next: usize,
    },
    Reflect,
    Expand {
        reflected: Vertex,
    },
    Contract {
        reflected: Vertex,
        outside: bool,
    },
    /// Re-evaluating vertex `next` after a shrink.
    Shrink {
        next: usize,
    },
}

/// The optimizer's state.
#[derive(Clone, Debug)]
pub struct NelderMead {
    lo: Vec<f64>,
    hi: Vec<f64>,
    simplex: Vec<Vertex>,
    phase: Phase,
    pending: Vec<f64>,
    iterations: u32,
    max_iterations: u32,
    finished: bool,
}

/// Relative simplex size (per coordinate, in box widths) below which the search stops.
const X_TOLERANCE: f64 = 1e-9;

impl NelderMead {
    /// A search from `start` within `[lo, hi]` (all the same length, `lo < hi`).
    pub fn new(start: &[f64], lo: &[f64], hi: &[f64], max_iterations: u32) -> Self {
        let clamp = |i: usize, v: f64| v.clamp(lo[i], hi[i]);
        let x0: Vec<f64> = start
            .iter()
            .enumerate()
            .map(|(i, &v)| clamp(i, v))
            .collect();
        let mut simplex = vec![Vertex {
            x: x0.clone(),
            cost: f64::NAN,
        }];
        for i in 0..x0.len() {
            let step = 0.25 * (hi[i] - lo[i]);
            let mut x = x0.clone();
            x[i] = if x0[i] + step <= hi[i] {
                x0[i] + step
            } else {
                clamp(i, x0[i] - step)
            };
            simplex.push(Vertex { x, cost: f64::NAN });
        }
        Self {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
            simplex,
            phase: Phase::Init { next: 0 },
            pending: x0,
            iterations: 0,
            max_iterations,
            finished: false,
        }
    }

    /// The point to evaluate next, `None` once the search is over.
    pub fn ask(&self) -> Option<&[f64]> {
        (!self.finished).then_some(self.pending.as_slice())
    }

    /// Completed iterations (the initial simplex is iteration 0).
    pub fn iterations(&self) -> u32 {
        self.iterations
    }

    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// The cost of the point [`ask`](Self::ask) gave. Returns `true` when this evaluation
    /// completed an iteration (or the initial simplex). Ignored once finished.
    pub fn tell(&mut self, cost: f64) -> bool {
        if self.finished {
            return false;
        }
        // NaN would break the ordering; it is as bad as it gets.
        let cost = if cost.is_nan() { f64::INFINITY } else { cost };
        let n = self.simplex.len() - 1;
        let phase = std::mem::replace(&mut self.phase, Phase::Reflect);
        let point = std::mem::take(&mut self.pending);
        match phase {
            Phase::Init { next } => {
                self.simplex[next].cost = cost;
                if next < n {
                    self.phase = Phase::Init { next: next + 1 };
                    self.pending = self.simplex[next + 1].x.clone();
                    return false;
                }
                self.end_iteration(false);
            }
            Phase::Reflect => {
                let reflected = Vertex { x: point, cost };
                let (best, second_worst, worst) = (
                    self.simplex[0].cost,
                    self.simplex[n - 1].cost,
                    self.simplex[n].cost,
                );
                let centroid = self.centroid();
                if cost < best {
                    self.pending = self.towards(&centroid, &reflected.x, 2.0);
                    self.phase = Phase::Expand { reflected };
                    return false;
                }
                if cost < second_worst {
                    self.simplex[n] = reflected;
                    self.end_iteration(true);
                } else {
                    let outside = cost < worst;
                    self.pending = if outside {
                        self.towards(&centroid, &reflected.x, 0.5)
                    } else {
                        self.towards(&centroid, &self.simplex[n].x, 0.5)
                    };
                    self.phase = Phase::Contract { reflected, outside };
                    return false;
                }
            }
            Phase::Expand { reflected } => {
                self.simplex[n] = if cost < reflected.cost {
                    Vertex { x: point, cost }
                } else {
                    reflected
                };
                self.end_iteration(true);
            }
            Phase::Contract { reflected, outside } => {
                let accept = if outside {
                    cost <= reflected.cost
                } else {
                    cost < self.simplex[n].cost
                };
                if accept {
                    self.simplex[n] = Vertex { x: point, cost };
                    self.end_iteration(true);
                } else {
                    self.shrink();
                    return false;
                }
            }
            Phase::Shrink { next } => {
                self.simplex[next].cost = cost;
                if next < n {
                    self.phase = Phase::Shrink { next: next + 1 };
                    self.pending = self.simplex[next + 1].x.clone();
                    return false;
                }
                self.end_iteration(true);
            }
        }
        true
    }

    /// Centroid of all vertices but the worst.
    fn centroid(&self) -> Vec<f64> {
        let n = self.simplex.len() - 1;
        let mut c = vec![0.0; n];
        for v in &self.simplex[..n] {
            for (ci, xi) in c.iter_mut().zip(&v.x) {
                *ci += xi;
            }
        }
        c.iter_mut().for_each(|ci| *ci /= n as f64);
        c
    }

    /// `from + t (to − from)`, clamped into the box.
    fn towards(&self, from: &[f64], to: &[f64], t: f64) -> Vec<f64> {
        from.iter()
            .zip(to)
            .enumerate()
            .map(|(i, (f, x))| (f + t * (x - f)).clamp(self.lo[i], self.hi[i]))
            .collect()
    }

    fn shrink(&mut self) {
        let best = self.simplex[0].x.clone();
        for i in 1..self.simplex.len() {
            self.simplex[i].x = self.towards(&best, &self.simplex[i].x, 0.5);
            self.simplex[i].cost = f64::NAN;
        }
        self.pending = self.simplex[1].x.clone();
        self.phase = Phase::Shrink { next: 1 };
    }

    /// Orders the simplex, counts the iteration, stops or prepares the next reflection.
    fn end_iteration(&mut self, count: bool) {
        self.simplex.sort_by(|a, b| a.cost.total_cmp(&b.cost));
        if count {
            self.iterations += 1;
        }
        let best = &self.simplex[0].x;
        let small = self.simplex.iter().all(|v| {
            v.x.iter()
                .zip(best)
                .enumerate()
                .all(|(i, (a, b))| (a - b).abs() <= X_TOLERANCE * (self.hi[i] - self.lo[i]))
        });
        if self.iterations >= self.max_iterations || small {
            self.finished = true;
            return;
        }
        let n = self.simplex.len() - 1;
        let centroid = self.centroid();
        self.pending = self.towards(&centroid, &self.simplex[n].x, -1.0);
        self.phase = Phase::Reflect;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn minimize(f: impl Fn(&[f64]) -> f64, nm: &mut NelderMead) -> usize {
        let mut evals = 0;
        while let Some(x) = nm.ask() {
            let c = f(x);
            nm.tell(c);
            evals += 1;
        }
        evals
    }

    #[test]
    fn finds_the_minimum_of_a_rosenbrock_valley() {
        let f = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let mut nm = NelderMead::new(&[-1.0, 2.0], &[-2.0, -2.0], &[2.0, 3.0], 500);
        minimize(f, &mut nm);
        let best = &nm.simplex[0];
        assert!(best.cost < 1e-8, "{best:?}");
    }

    #[test]
    fn stays_within_the_bounds_and_finds_a_minimum_on_them() {
        let f = |x: &[f64]| {
            assert!((0.0..=1.0).contains(&x[0]) && (0.0..=1.0).contains(&x[1]));
            (x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2)
        };
        let mut nm = NelderMead::new(&[0.5, 0.5], &[0.0, 0.0], &[1.0, 1.0], 200);
        let evals = minimize(f, &mut nm);
        assert!(evals <= 1 + 2 + 200 * 4);
        let best = &nm.simplex[0].x;
        assert!(
            (best[0] - 1.0).abs() < 1e-6 && best[1].abs() < 1e-6,
            "{best:?}"
        );
    }

    #[test]
    fn stops_after_max_iterations() {
        let mut nm = NelderMead::new(&[0.3], &[0.0], &[1.0], 3);
        minimize(|x| (x[0] - 0.71).powi(2), &mut nm);
        assert_eq!(nm.iterations(), 3);
    }
}
