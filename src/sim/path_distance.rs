//! The distance from the robot to the path curve: the nearest point of the whole curve, not of
//! the stretch near the desired point, wherever the robot is.
//!
//! A closed path is cut into [`SEGMENTS`] chords over one period. With `|P″| ≤ M₂` the curve
//! stays within `e = M₂ Δu² / 8` of each chord (`Δu` the chord's span in progress), so the
//! distance to a chord less `e` bounds the distance to its stretch of curve from below, and
//! a disc around each group of [`GROUP`] chords bounds that group. A query first takes one
//! Newton step on `(P(u) − G) · P′(u) = 0` from the previous query's nearest point (the
//! robot moves little in a step), or the first time from the sample the caller has (the path
//! at the desired point's progress), evaluates the curve there (an upper bound), and then
//! refines only the chords whose lower bound is below the best distance so far, the most
//! promising first: on the path that is none, far from it or near a self-crossing the few that
//! may hold a nearer point.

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
    /// The progress of the last query's nearest point, where the next one starts.
    last_secs: Option<f64>,
    /// The chords a query refines (lower bound, index, fraction), kept between queries.
    candidates: Vec<(f64, usize, f64)>,
    /// What the last full search proved, for the next queries to skip it.
    proof: Option<Proof>,
}

/// From `point`, whose nearest point lay on chord `chord`, every stretch of curve more than
/// two chords away from it is at least `margin_m` away.
#[derive(Clone, Copy, Debug)]
struct Proof {
    point: Vector2<f64>,
    chord: usize,
    margin_m: f64,
}

#[derive(Clone, Debug)]
enum Search {
    /// A straight line through the origin with this unit direction: the distance is exact.
    Line(Vector2<f64>),
    /// No path (drive mode): the distance to the desired point.
    Point,
    Closed(Chords),
}

#[derive(Clone, Debug)]
struct Chords {
    /// The period in progress, s.
    period_secs: f64,
    /// A bound on the path's jerk `‖P‴‖`, m/s³.
    jerk_bound: f64,
    /// `P` at `k Δu`, `k = 0…SEGMENTS` (the last equals the first).
    points: Vec<Vector2<f64>>,
    /// How far the curve may stray from a chord, m.
    deviation_m: f64,
    /// Centre and radius of each group's bounding disc, m.
    discs: Vec<(Vector2<f64>, f64)>,
    /// Per chord, a lower bound on the distance from its stretch of curve to every stretch
    /// but its own and its neighbours', m: a nearest point found within half of it is the
    /// nearest of the whole curve.
    clearance_m: Vec<f64>,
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
        } else if config.shape == PathShape::Driven {
            Search::Point
        } else {
            let period_secs = std::f64::consts::TAU / config.angular_rate_radps;
            let span = period_secs / SEGMENTS as f64;
            let points: Vec<_> = (0..=SEGMENTS)
                .map(|k| reference.path(k as f64 * span).pos)
                .collect();
            let deviation_m = reference.derivative_bound(2) * span * span / 8.0;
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
            let clearance_m = clearances(&points, deviation_m);
            Search::Closed(Chords {
                period_secs,
                jerk_bound: reference.derivative_bound(3),
                points,
                deviation_m,
                discs,
                clearance_m,
            })
        };
        Self {
            reference: reference.clone(),
            search,
            last_secs: None,
            candidates: Vec::with_capacity(SEGMENTS),
            proof: None,
        }
    }

    /// Distance, m, from `point` to the path curve. `near` is the path sampled at progress
    /// `near_secs` (derivatives in progress), where the first search starts.
    pub fn distance(&mut self, point: Vector2<f64>, near_secs: f64, near: &RefSample) -> f64 {
        let Self {
            reference,
            search,
            last_secs,
            candidates,
            proof,
        } = self;
        let chords = match search {
            Search::Line(dir) => {
                let p = point;
                return (p.x * dir.y - p.y * dir.x).abs();
            }
            Search::Point => return (point - near.pos).norm(),
            Search::Closed(chords) => chords,
        };
        let span = chords.span();
        // Newton from the last nearest point (or the caller's sample), on the curve itself.
        let (mut nearest, mut sample) = match *last_secs {
            Some(u) if (u - near_secs).abs() > 0.5 * span => (u, reference.path(u)),
            _ => (near_secs, *near),
        };
        let mut best = (sample.pos - point).norm();
        let mut local = false;
        let mut u = nearest;
        for _ in 0..REFINE_ITERATIONS {
            let du = newton_step(&sample, point, span);
            if du == 0.0 {
                break;
            }
            u += du;
            // A step short enough that the path's expansion there is exact to a picometre
            // needs no evaluation of the path (a tracking robot, every step).
            let cube = du * du * du;
            if cube.abs() * chords.jerk_bound <= 6e-12 {
                let pos = sample.pos + sample.vel * du + sample.acc * (0.5 * du * du);
                let d = (pos - point).norm();
                if d < best {
                    (best, nearest) = (d, u);
                }
                local = du.abs() <= 1e-3 * span;
                if local {
                    break;
                }
                sample = reference.path(u);
                continue;
            }
            sample = reference.path(u);
            let d = (sample.pos - point).norm();
            if d < best {
                (best, nearest) = (d, u);
            }
            if du.abs() <= 1e-7 * span {
                local = true;
                break;
            }
        }
        let far = (near.pos - point).norm();
        if far < best {
            (best, nearest, local) = (far, near_secs, false);
        }
        // The chord the local step landed in: its neighbours are covered by the step, and
        // the rest of the curve too when the robot is well within the chord's clearance.
        let local_chord = chord_index(nearest, chords.period_secs);
        if local && best < 0.5 * chords.clearance_m[local_chord] {
            *last_secs = Some(nearest);
            return best;
        }
        candidates.clear();
        // Two chords away or more, on neither side.
        let far = |k: usize| {
            let gap = (k + SEGMENTS - local_chord) % SEGMENTS;
            gap > 2 && gap < SEGMENTS - 2
        };
        let mut consider = |k: usize, best: f64| {
            let (t, chord_distance) =
                nearest_on_chord(chords.points[k], chords.points[k + 1], point);
            let bound = chord_distance - chords.deviation_m;
            if bound < best {
                candidates.push((bound, k, t));
            }
            bound
        };
        let proven = proof.filter(|p| {
            local && p.chord == local_chord && best < p.margin_m - (point - p.point).norm()
        });
        if proven.is_some() {
            // Only the chords two away are left to look at.
            consider((local_chord + 2) % SEGMENTS, best);
            consider((local_chord + SEGMENTS - 2) % SEGMENTS, best);
        } else {
            let mut margin_m = f64::INFINITY;
            for (g, &(centre, radius)) in chords.discs.iter().enumerate() {
                let disc_bound = (point - centre).norm() - radius;
                if disc_bound >= best {
                    margin_m = margin_m.min(disc_bound);
                    continue;
                }
                for k in g * GROUP..(g + 1) * GROUP {
                    let gap = (k + SEGMENTS - local_chord) % SEGMENTS;
                    if local && (gap <= 1 || gap == SEGMENTS - 1) {
                        continue;
                    }
                    let bound = consider(k, best);
                    if far(k) {
                        margin_m = margin_m.min(bound);
                    }
                }
            }
            *proof = local.then_some(Proof {
                point,
                chord: local_chord,
                margin_m,
            });
        }
        // The most promising chord first: its distance usually rules out the rest.
        candidates.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        for &(bound, k, t) in candidates.iter() {
            if bound >= best {
                break;
            }
            let (d, u) = refine(reference, chords, point, k, t);
            if d < best {
                (best, nearest) = (d, u);
            }
        }
        *last_secs = Some(nearest);
        best
    }
}

/// The nearest point of the curve over chord `k`, starting at the fraction `t` along it:
/// Newton iterations kept within the chord's stretch, and its two ends. Distance, m, and
/// progress, s.
fn refine(
    reference: &Reference,
    chords: &Chords,
    point: Vector2<f64>,
    k: usize,
    t: f64,
) -> (f64, f64) {
    let span = chords.span();
    let u0 = k as f64 * span;
    let ends = [
        ((chords.points[k] - point).norm(), u0),
        ((chords.points[k + 1] - point).norm(), u0 + span),
    ];
    let mut best = if ends[0].0 <= ends[1].0 {
        ends[0]
    } else {
        ends[1]
    };
    let mut u = u0 + t * span;
    for _ in 0..REFINE_ITERATIONS {
        let sample = reference.path(u);
        let d = (sample.pos - point).norm();
        if d < best.0 {
            best = (d, u);
        }
        let du = newton_step(&sample, point, span);
        let next = (u + du).clamp(u0, u0 + span);
        if (next - u).abs() <= 1e-12 * span {
            break;
        }
        u = next;
    }
    let d = (reference.path(u).pos - point).norm();
    if d < best.0 { (d, u) } else { best }
}

/// One Newton step on `f(u) = ½ ‖P(u) − G‖²` from `sample`, at most `span` long (0 where `f`
/// curves down: no nearby minimum to step to).
fn newton_step(sample: &RefSample, point: Vector2<f64>, span: f64) -> f64 {
    let offset = sample.pos - point;
    let slope = offset.dot(&sample.vel);
    let curvature = sample.vel.norm_squared() + offset.dot(&sample.acc);
    if curvature <= 0.0 || !curvature.is_finite() {
        return 0.0;
    }
    (-slope / curvature).clamp(-span, span)
}

/// [`Chords::clearance_m`] of each chord of the closed polyline `points`, whose stretches of
/// curve stray at most `deviation_m` from their chords.
///
/// Every chord lies within half its length of its midpoint, so two chords are at least their
/// midpoints' distance less both half-lengths apart: a chord that bound puts beyond the
/// clearance found so far cannot lower it and is not measured (the nearest chords come first).
/// The result is the same minimum as measuring every pair, at a fraction of the cost.
fn clearances(points: &[Vector2<f64>], deviation_m: f64) -> Vec<f64> {
    // Far above the rounding of the distances below, far below any clearance that matters.
    const SLACK_M: f64 = 1e-9;
    let n = points.len() - 1;
    let discs: Vec<_> = points
        .windows(2)
        .map(|c| ((c[0] + c[1]) * 0.5, 0.5 * (c[1] - c[0]).norm()))
        .collect();
    (0..n)
        .map(|k| {
            let (a, b) = (points[k], points[k + 1]);
            let mut clearance = f64::INFINITY;
            // Chords more than one chord away from `k`, nearest first.
            for j in (2..n - 1).map(|gap| (k + gap) % n) {
                let reach = clearance + 2.0 * deviation_m + discs[k].1 + discs[j].1 + SLACK_M;
                if (discs[j].0 - discs[k].0).norm_squared() > reach * reach {
                    continue;
                }
                let gap = segment_gap(a, b, points[j], points[j + 1]);
                clearance = clearance.min((gap - 2.0 * deviation_m).max(0.0));
            }
            clearance
        })
        .collect()
}

/// The distance between the segments `a–b` and `c–d`: the nearest of either's ends to the
/// other, or 0 where they cross (whatever their ends say).
fn segment_gap(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>, d: Vector2<f64>) -> f64 {
    if segments_cross(a, b, c, d) {
        return 0.0;
    }
    [
        nearest_on_chord(c, d, a).1,
        nearest_on_chord(c, d, b).1,
        nearest_on_chord(a, b, c).1,
        nearest_on_chord(a, b, d).1,
    ]
    .into_iter()
    .fold(f64::INFINITY, f64::min)
}

/// Whether the segments `a–b` and `c–d` cross.
fn segments_cross(a: Vector2<f64>, b: Vector2<f64>, c: Vector2<f64>, d: Vector2<f64>) -> bool {
    let side = |p: Vector2<f64>, q: Vector2<f64>, r: Vector2<f64>| {
        let (u, v) = (q - p, r - p);
        u.x * v.y - u.y * v.x
    };
    side(a, b, c) * side(a, b, d) < 0.0 && side(c, d, a) * side(c, d, b) < 0.0
}

/// The index of the chord holding progress `u` on a path of period `period`.
fn chord_index(u: f64, period: f64) -> usize {
    math::periodic_cell(u, period, SEGMENTS)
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
            drawn: crate::reference::drawn::HAND_LOOP.to_vec(),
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
        for shape in PathShape::ALL.into_iter().filter(|s| s.is_closed()) {
            let reference = reference(shape);
            let mut search = PathDistance::new(&reference);
            for point in points() {
                let expected = brute_force(&reference, point);
                for near_secs in [0.0, 1.3, 4.0, 250.7] {
                    let got = search.distance(point, near_secs, &reference.path(near_secs));
                    assert_relative_eq!(got, expected, epsilon = 1e-9, max_relative = 1e-9);
                }
            }
        }
    }

    /// The clearances skip the chords their discs put out of reach and still give, bit for
    /// bit, the least gap over every pair of chords, on every closed shape and a path so small
    /// that the curve strays as far as its chords are apart.
    #[test]
    fn clearances_equal_the_least_gap_over_every_pair_of_chords() {
        for (shape, scale) in PathShape::ALL
            .into_iter()
            .filter(|s| s.is_closed())
            .flat_map(|s| [(s, 1.0), (s, 1e-3)])
        {
            let reference = reference(shape);
            let span = std::f64::consts::TAU / 0.8 / SEGMENTS as f64;
            let points: Vec<_> = (0..=SEGMENTS)
                .map(|k| reference.path(k as f64 * span).pos * scale)
                .collect();
            let deviation_m = reference.derivative_bound(2) * span * span / 8.0 * scale;
            let n = SEGMENTS;
            let every_pair: Vec<f64> = (0..n)
                .map(|k| {
                    (2..n - 1)
                        .map(|gap| {
                            let j = (k + gap) % n;
                            let apart =
                                segment_gap(points[k], points[k + 1], points[j], points[j + 1]);
                            (apart - 2.0 * deviation_m).max(0.0)
                        })
                        .fold(f64::INFINITY, f64::min)
                })
                .collect();
            let got = clearances(&points, deviation_m);
            assert_eq!(
                got.iter().map(|c| c.to_bits()).collect::<Vec<_>>(),
                every_pair.iter().map(|c| c.to_bits()).collect::<Vec<_>>(),
                "{shape:?} at scale {scale}"
            );
            if scale == 1.0 && shape != PathShape::FigureEight {
                assert!(got.iter().all(|&c| c > 0.0), "{shape:?}: {got:?}");
            }
        }
    }

    /// A robot that moves a little each query (what the simulation asks), across the
    /// figure-eight's crossing and around the rounded square off its path, against brute
    /// force at every step: the searches skipped on the strength of the last one stay right.
    #[test]
    fn a_moving_robot_matches_brute_force_at_every_step() {
        for shape in [
            PathShape::FigureEight,
            PathShape::RoundedSquare,
            PathShape::Circle,
        ] {
            let reference = reference(shape);
            let mut search = PathDistance::new(&reference);
            for k in 0..300 {
                let t = k as f64 * 0.05;
                let path = reference.path(t);
                // Off the path by up to 0.3 m, and across the middle now and then.
                let wobble = 0.3 * (0.7 * t).sin();
                let normal = Vector2::new(-path.vel.y, path.vel.x).normalize();
                let point = if k % 100 < 20 {
                    Vector2::new(-0.2 + 0.02 * (k % 100) as f64, 0.01)
                } else {
                    path.pos + normal * wobble
                };
                let got = search.distance(point, t, &path);
                let expected = brute_force(&reference, point);
                assert_relative_eq!(got, expected, epsilon = 1e-9, max_relative = 1e-9);
            }
        }
    }

    /// The distance never exceeds the distance to the sample it starts from, nor to any
    /// point of the curve.
    #[test]
    fn is_at_most_the_distance_to_any_point_of_the_path() {
        let reference = reference(PathShape::FigureEight);
        let mut search = PathDistance::new(&reference);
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
        let mut search = PathDistance::new(&reference);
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
        let mut search = PathDistance::new(&reference);
        let point = Vector2::new(0.0, 1.002);
        let d = search.distance(point, 0.01, &reference.path(0.01));
        assert_relative_eq!(d, 0.002, epsilon = 1e-10);
    }
}
