//! The distance from the robot to the path curve: the nearest point of the whole curve, not of
//! the stretch near the desired point, wherever the robot is.
//!
//! A closed path is cut into [`SEGMENTS`] chords over one period. With `|P″| ≤ M₂` the curve
//! stays within `e = M₂ Δu² / 8` of each chord (`Δu` the chord's span in progress), so the
//! distance to a chord less `e` bounds the distance to its stretch of curve from below, and
//! a disc around each group of [`GROUP`] chords bounds that group. A query first takes one
//! Newton step on `(P(u) − G) · P′(u) = 0` from the sample the caller already has (the path
//! at the desired point's progress, where a tracking robot is), evaluates the curve there
//! (an upper bound), and then refines only the chords whose lower bound is below the best
//! distance so far: on the path that is none, far from it or near a self-crossing the few
//! that may hold a nearer point.

use nalgebra::Vector2;

use super::reference::{PathShape, RefSample, Reference};
use crate::math;

/// Chords per period of a closed path.
const SEGMENTS: usize = 128;
/// Chords per bounding disc.
const GROUP: usize = 16;
/// Newton iterations when refining a chord.
const REFINE_ITERATIONS: usize = 4;

/// The nearest-point search over one reference path, built once per run.
#[derive(Clone, Debug)]
pub struct PathDistance {
    reference: Reference,
    search: Search,
}

#[derive(Clone, Debug)]
enum Search {
    /// A straight line through the origin with this unit direction: the distance is exact.
    Line(Vector2<f64>),
    Closed(Chords),
}

#[derive(Clone, Debug)]
struct Chords {
    /// The period in progress, s.
    period_secs: f64,
    /// `P` at `k Δu`, `k = 0…SEGMENTS` (the last equals the first).
    points: Vec<Vector2<f64>>,
    /// How far the curve may stray from a chord, m.
    deviation_m: f64,
    /// Centre and radius of each group's bounding disc, m.
    discs: Vec<(Vector2<f64>, f64)>,
}

impl Chords {
    fn span(&self) -> f64 {
        self.period_secs / SEGMENTS as f64
    }
}

impl PathDistance {
    /// The search for `reference`'s path (its soft start plays no part: the path is the curve).
    pub fn new(reference: &Reference) -> Self {
        let config = reference.config();
        let search = if config.shape == PathShape::Line {
            let (sin, cos) = math::sin_cos(config.line_heading_rad);
            Search::Line(Vector2::new(cos, sin))
        } else {
            let period_secs = std::f64::consts::TAU / config.angular_rate_radps;
            let span = period_secs / SEGMENTS as f64;
            let points: Vec<_> = (0..=SEGMENTS)
                .map(|k| reference.path(k as f64 * span).pos)
                .collect();
            let deviation_m = reference.acceleration_bound() * span * span / 8.0;
            let discs = points
                .windows(GROUP + 1)
                .step_by(GROUP)
                .map(|group| {
                    let centre = group.iter().sum::<Vector2<f64>>() / group.len() as f64;
                    let radius = group
                        .iter()
                        .map(|p| (p - centre).norm())
                        .fold(0.0, f64::max);
                    (centre, radius + deviation_m)
                })
                .collect();
            Search::Closed(Chords {
                period_secs,
                points,
                deviation_m,
                discs,
            })
        };
        Self {
            reference: reference.clone(),
            search,
        }
    }

    /// Distance, m, from `point` to the path curve. `near` is the path sampled at progress
    /// `near_secs` (derivatives in progress), where the search starts.
    pub fn distance(&self, point: Vector2<f64>, near_secs: f64, near: &RefSample) -> f64 {
        let chords = match &self.search {
            Search::Line(dir) => {
                let p = point;
                return (p.x * dir.y - p.y * dir.x).abs();
            }
            Search::Closed(chords) => chords,
        };
        let span = chords.span();
        // One Newton step from the caller's sample, then the curve itself there.
        let mut best = (near.pos - point).norm();
        let (du, local) = newton_step(near, point, span);
        let u_local = near_secs + du;
        best = best.min((self.reference.path(u_local).pos - point).norm());
        // The chord the local step landed in, and whether its neighbours are covered by it.
        let local_chord = chord_index(u_local, chords.period_secs);
        for (g, &(centre, radius)) in chords.discs.iter().enumerate() {
            if (point - centre).norm() - radius >= best {
                continue;
            }
            for k in g * GROUP..(g + 1) * GROUP {
                let gap = (k + SEGMENTS - local_chord) % SEGMENTS;
                if local && (gap <= 1 || gap == SEGMENTS - 1) {
                    continue;
                }
                let (a, b) = (chords.points[k], chords.points[k + 1]);
                let (t, chord_distance) = nearest_on_chord(a, b, point);
                if chord_distance - chords.deviation_m >= best {
                    continue;
                }
                best = best.min(self.refine(point, k as f64 * span, span, t));
            }
        }
        best
    }

    /// The nearest point of the curve over `[u0, u0 + span]`, starting at the fraction `t`:
    /// Newton iterations kept within the stretch, and its two ends.
    fn refine(&self, point: Vector2<f64>, u0: f64, span: f64, t: f64) -> f64 {
        let mut best = (self.reference.path(u0).pos - point)
            .norm()
            .min((self.reference.path(u0 + span).pos - point).norm());
        let mut u = u0 + t * span;
        for _ in 0..REFINE_ITERATIONS {
            let sample = self.reference.path(u);
            best = best.min((sample.pos - point).norm());
            let (du, _) = newton_step(&sample, point, span);
            u = (u + du).clamp(u0, u0 + span);
        }
        best.min((self.reference.path(u).pos - point).norm())
    }
}

/// One Newton step on `f(u) = ½ ‖P(u) − G‖²` from `sample`, at most `span` long, and whether
/// it is a step to a nearby minimum (a positive curvature of `f` and a step within a quarter
/// of `span`).
fn newton_step(sample: &RefSample, point: Vector2<f64>, span: f64) -> (f64, bool) {
    let offset = sample.pos - point;
    let slope = offset.dot(&sample.vel);
    let curvature = sample.vel.norm_squared() + offset.dot(&sample.acc);
    if curvature <= 0.0 || !curvature.is_finite() {
        return (0.0, false);
    }
    let du = -slope / curvature;
    if du.abs() > span {
        (du.signum() * span, false)
    } else {
        (du, du.abs() <= 0.25 * span)
    }
}

/// The index of the chord holding progress `u` on a path of period `period`.
fn chord_index(u: f64, period: f64) -> usize {
    let phase = (u / period).rem_euclid(1.0);
    ((phase * SEGMENTS as f64) as usize).min(SEGMENTS - 1)
}

/// The fraction along `a → b` of the point nearest `p`, and its distance.
fn nearest_on_chord(a: Vector2<f64>, b: Vector2<f64>, p: Vector2<f64>) -> (f64, f64) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, (a + ab * t - p).norm())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::ReferenceConfig;
    use approx::assert_relative_eq;

    fn reference(shape: PathShape) -> Reference {
        let config = ReferenceConfig {
            shape,
            size_m: 1.2,
            angular_rate_radps: 0.8,
            line_heading_rad: 0.3,
            ..ReferenceConfig::default()
        };
        Reference::new(config, Vector2::zeros(), Vector2::zeros())
    }

    /// Dense sampling of one period, each sample's neighbourhood refined by golden-section
    /// search: independent of the chords and the Newton steps above.
    fn brute_force(reference: &Reference, point: Vector2<f64>) -> f64 {
        let period = std::f64::consts::TAU / reference.config().angular_rate_radps;
        let n = 20_000;
        let step = period / n as f64;
        let d = |u: f64| (reference.path(u).pos - point).norm();
        let k_best = (0..n)
            .min_by(|&a, &b| d(a as f64 * step).total_cmp(&d(b as f64 * step)))
            .unwrap_or(0);
        let (mut lo, mut hi) = ((k_best as f64 - 1.0) * step, (k_best as f64 + 1.0) * step);
        let ratio = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..80 {
            let (m1, m2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
            if d(m1) < d(m2) { hi = m2 } else { lo = m1 }
        }
        d(0.5 * (lo + hi))
    }

    fn points() -> Vec<Vector2<f64>> {
        let mut points = vec![
            Vector2::zeros(),
            Vector2::new(0.001, 0.0005),
            Vector2::new(30.0, -12.0),
            Vector2::new(-1e4, 3e3),
            Vector2::new(0.0, 0.7),
            Vector2::new(1.25, 0.02),
        ];
        for k in 0..40 {
            let a = k as f64 * 0.61;
            let r = 0.05 + 0.06 * k as f64;
            points.push(Vector2::new(r * a.cos(), r * a.sin()));
        }
        points
    }

    /// Against brute force on every closed shape, from the path's centre and its
    /// self-crossing (the figure-eight's is the origin) to kilometres away, whichever sample
    /// of progress the search starts from.
    #[test]
    fn matches_brute_force_on_every_closed_shape() {
        for shape in PathShape::ALL.into_iter().filter(|&s| s != PathShape::Line) {
            let reference = reference(shape);
            let search = PathDistance::new(&reference);
            for point in points() {
                let expected = brute_force(&reference, point);
                for near_secs in [0.0, 1.3, 4.0, 250.7] {
                    let got = search.distance(point, near_secs, &reference.path(near_secs));
                    assert_relative_eq!(got, expected, epsilon = 1e-9, max_relative = 1e-9);
                }
            }
        }
    }

    /// The distance never exceeds the distance to the sample it starts from, nor to any
    /// point of the curve.
    #[test]
    fn is_at_most_the_distance_to_any_point_of_the_path() {
        let reference = reference(PathShape::FigureEight);
        let search = PathDistance::new(&reference);
        for point in points() {
            for k in 0..50 {
                let u = k as f64 * 0.37;
                let sample = reference.path(u);
                let d = search.distance(point, u, &sample);
                assert!(d <= (sample.pos - point).norm() + 1e-12);
            }
        }
    }

    #[test]
    fn line_distance_is_the_perpendicular() {
        let reference = reference(PathShape::Line);
        let search = PathDistance::new(&reference);
        let (sin, cos) = 0.3f64.sin_cos();
        let normal = Vector2::new(-sin, cos);
        let point = Vector2::new(cos, sin) * 7.0 + normal * 0.25;
        let d = search.distance(point, 0.0, &reference.path(0.0));
        assert_relative_eq!(d, 0.25, epsilon = 1e-12);
    }

    /// On the path a millimetre off, the local step alone gives the distance to well below a
    /// micrometre (what the per-step figure costs there).
    #[test]
    fn a_millimetre_off_the_circle() {
        let reference = Reference::new(
            ReferenceConfig::default(),
            Vector2::zeros(),
            Vector2::zeros(),
        );
        let search = PathDistance::new(&reference);
        let point = Vector2::new(0.0, 1.002);
        let d = search.distance(point, 0.01, &reference.path(0.01));
        assert_relative_eq!(d, 0.002, epsilon = 1e-10);
    }
}
