//! Reference paths with analytic derivatives, and the soft start that blends from the robot's
//! initial motion into the path.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

pub mod drawn;
pub mod drive;
pub mod governor;

use crate::math;
use governor::GovernorConfig;

/// Shape of the reference path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathShape {
    /// The paper's eq. 61: `X_d = A sin ωt`, `Y_d = A cos ωt`.
    #[default]
    Circle,
    /// Lemniscate of Gerono: `X_d = A sin ωt`, `Y_d = (A/2) sin 2ωt`.
    FigureEight,
    /// Straight line through the origin at constant speed: `G_d = v t [cos ψ, sin ψ]`.
    Line,
    /// A square of half-side `A` with rounded corners, traversed clockwise like the circle:
    /// `X_d = A (9 sin ωt + sin 3ωt)/8`, `Y_d = A (9 cos ωt − cos 3ωt)/8`.
    RoundedSquare,
    /// A loop drawn by hand ([`ReferenceConfig::drawn`]), one lap every `2π/ω` ([`drawn`]).
    Drawn,
    /// No path: the desired point follows a stick ([`ReferenceConfig::drive`], [`drive`]).
    Driven,
}

impl PathShape {
    /// Every shape, in declaration order (the order the menus list them).
    pub const ALL: [PathShape; 6] = [
        PathShape::Circle,
        PathShape::FigureEight,
        PathShape::Line,
        PathShape::RoundedSquare,
        PathShape::Drawn,
        PathShape::Driven,
    ];

    /// Short name for the user interface.
    pub fn label(self) -> &'static str {
        match self {
            PathShape::Circle => "circle (eq. 61)",
            PathShape::FigureEight => "figure-eight",
            PathShape::Line => "straight line",
            PathShape::RoundedSquare => "rounded square",
            PathShape::Drawn => "drawn (on the XY plot)",
            PathShape::Driven => "driven (keys, gamepad, touch)",
        }
    }

    /// Whether the shape is a closed loop, one lap every `2π/ω`.
    pub fn is_closed(self) -> bool {
        !matches!(self, PathShape::Line | PathShape::Driven)
    }
}

/// The reference the controller tracks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceConfig {
    /// Shape of the path. Paper: the circle of eq. 61.
    pub shape: PathShape,
    /// Size `A` of closed paths (radius, half-width), m. Paper: 1.
    pub size_m: f64,
    /// Angular rate `ω` of closed paths, rad/s. Paper: 1.
    pub angular_rate_radps: f64,
    /// Speed of the straight line, m/s.
    pub line_speed_mps: f64,
    /// Heading `ψ` of the straight line, measured from +X towards +Y, rad.
    pub line_heading_rad: f64,
    /// Begin at the robot's initial position and velocity and blend into the path.
    pub soft_start: bool,
    /// Duration of the soft-start blend, s.
    pub soft_start_secs: f64,
    /// Advance along the path by a governed progress instead of the clock.
    pub governor: GovernorConfig,
    /// The stroke of a drawn path, m: 3–1024 points, closed by the chord back to the first
    /// ([`drawn`]). Kept when another shape is chosen, so that the drawing comes back.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub drawn: Vec<[f64; 2]>,
    /// Drive mode's top speed, acceleration share and stick moves ([`drive`]).
    #[serde(skip_serializing_if = "drive::DriveConfig::is_default")]
    pub drive: drive::DriveConfig,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self {
            shape: PathShape::Circle,
            size_m: 1.0,
            angular_rate_radps: 1.0,
            line_speed_mps: 0.5,
            line_heading_rad: 0.0,
            soft_start: false,
            soft_start_secs: 5.0,
            governor: GovernorConfig::default(),
            drawn: Vec::new(),
            drive: drive::DriveConfig::default(),
        }
    }
}

impl ReferenceConfig {
    /// The path in words, for a screen reader and a description: "a circle of radius 1 m, one
    /// lap every 6.28 s", "a drawn loop of 40 points", "driven by hand: 12 moves over 9.5 s".
    pub fn in_words(&self) -> String {
        let a = crate::error::format_value(self.size_m);
        let lap = || {
            let w = self.angular_rate_radps;
            if w > 0.0 {
                format!(", one lap every {:.2} s", std::f64::consts::TAU / w)
            } else {
                String::new()
            }
        };
        let path = match self.shape {
            PathShape::Circle => format!("a circle of radius {a} m{}", lap()),
            PathShape::FigureEight => format!("a figure-eight of size {a} m{}", lap()),
            PathShape::RoundedSquare => format!("a rounded square of half-side {a} m{}", lap()),
            PathShape::Drawn => format!("a drawn loop of {} points{}", self.drawn.len(), lap()),
            PathShape::Line => format!(
                "a straight line at {} m/s, heading {:.0}° from +X",
                crate::error::format_value(self.line_speed_mps),
                self.line_heading_rad.to_degrees()
            ),
            PathShape::Driven => {
                let moves = &self.drive.commands;
                match moves.last() {
                    None => "driven by hand, no move recorded".to_string(),
                    Some(last) => format!(
                        "driven by hand: {} moves over {:.1} s",
                        moves.len(),
                        last.time_secs
                    ),
                }
            }
        };
        if self.governor.enabled {
            format!("{path}, its speed governed")
        } else {
            path
        }
    }
}

/// Position and its first three time derivatives of a planar reference at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefSample {
    /// `G_d`, m.
    pub pos: Vector2<f64>,
    /// `Ġ_d`, m/s.
    pub vel: Vector2<f64>,
    /// `G̈_d`, m/s².
    pub acc: Vector2<f64>,
    /// Third derivative, m/s³.
    pub jerk: Vector2<f64>,
}

/// A term `amp · sin(k ω t + phase)` and its derivatives, `k ≥ 1` a whole multiple.
#[derive(Clone, Copy, Debug)]
struct Harmonic {
    amp: f64,
    multiple: usize,
    /// `(sin, cos)` of the phase.
    phase: (f64, f64),
}

impl Harmonic {
    fn new(amp: f64, multiple: usize, phase: f64) -> Self {
        Self {
            amp,
            multiple,
            phase: math::sin_cos(phase),
        }
    }

    /// `[f, f', f'', f''']` at `t`, given `(sin, cos)` of `k ω t` and `k ω`.
    fn derivatives(&self, (sin_kwt, cos_kwt): (f64, f64), w: f64) -> [f64; 4] {
        let (sin_p, cos_p) = self.phase;
        let s = sin_kwt * cos_p + cos_kwt * sin_p;
        let c = cos_kwt * cos_p - sin_kwt * sin_p;
        let a = self.amp;
        [a * s, a * w * c, -a * w * w * s, -a * w * w * w * c]
    }
}

/// Most harmonics of any path (a drawn one's).
const MAX_MULTIPLE: usize = 16;

/// `(sin, cos)` of `k ω t` for `k = 1…count` from one evaluation: the first three by the
/// double- and triple-angle forms, the rest by the angle sum.
fn multiples(wt: f64, count: usize) -> [(f64, f64); MAX_MULTIPLE] {
    let mut out = [(0.0, 0.0); MAX_MULTIPLE];
    let (s1, c1) = math::sin_cos(wt);
    let (s2, c2) = (2.0 * s1 * c1, c1 * c1 - s1 * s1);
    let (s3, c3) = (s2 * c1 + c2 * s1, c2 * c1 - s2 * s1);
    out[..3].copy_from_slice(&[(s1, c1), (s2, c2), (s3, c3)]);
    for k in 3..count.min(MAX_MULTIPLE) {
        let (s, c) = out[k - 1];
        out[k] = (s * c1 + c * s1, c * c1 - s * s1);
    }
    out
}

const QUARTER: f64 = std::f64::consts::FRAC_PI_2;

/// A reference path: analytic, evaluated at any time.
#[derive(Clone, Debug)]
pub struct Reference {
    config: ReferenceConfig,
    /// The closed path's centre, m (a drawn path's; the others' is the origin).
    centre: [f64; 2],
    /// Harmonics of each coordinate (closed paths; empty for the line).
    harmonics: [Vec<Harmonic>; 2],
    /// The largest multiple among them.
    max_multiple: usize,
    start_pos: Vector2<f64>,
    start_vel: Vector2<f64>,
}

impl Reference {
    /// The reference for a robot that starts at `start_pos` (m) with `start_vel` (m/s); these
    /// matter only for the soft start.
    pub fn new(config: ReferenceConfig, start_pos: Vector2<f64>, start_vel: Vector2<f64>) -> Self {
        let a = config.size_m;
        let h = Harmonic::new;
        let (centre, harmonics) = match config.shape {
            PathShape::Circle => ([0.0; 2], [vec![h(a, 1, 0.0)], vec![h(a, 1, QUARTER)]]),
            PathShape::FigureEight => ([0.0; 2], [vec![h(a, 1, 0.0)], vec![h(a / 2.0, 2, 0.0)]]),
            PathShape::RoundedSquare => (
                [0.0; 2],
                [
                    vec![h(9.0 * a / 8.0, 1, 0.0), h(a / 8.0, 3, 0.0)],
                    vec![h(9.0 * a / 8.0, 1, QUARTER), h(-a / 8.0, 3, QUARTER)],
                ],
            ),
            PathShape::Drawn if drawn::check(&config.drawn).is_ok() => drawn::fit(&config.drawn),
            // The scenario's validation refuses a drawn path without a stroke; should one get
            // this far it is a point. A driven run's desired point is its [`drive::Drive`]'s.
            PathShape::Drawn | PathShape::Line | PathShape::Driven => {
                ([0.0; 2], [Vec::new(), Vec::new()])
            }
        };
        let max_multiple = harmonics
            .iter()
            .flatten()
            .map(|h| h.multiple)
            .max()
            .unwrap_or(0);
        Self {
            config,
            centre,
            harmonics,
            max_multiple,
            start_pos,
            start_vel,
        }
    }

    /// The settings the reference was built from.
    pub fn config(&self) -> &ReferenceConfig {
        &self.config
    }

    /// A bound on the size of the path's `n`-th derivative `‖P⁽ⁿ⁾‖` over all time (`n ≥ 1`;
    /// 0 past the line's velocity): each harmonic's amplitude times `(k ω)ⁿ`, summed per
    /// coordinate.
    pub fn derivative_bound(&self, n: u32) -> f64 {
        let w = self.config.angular_rate_radps;
        let per_axis = self.harmonics.each_ref().map(|terms| {
            terms
                .iter()
                .map(|h| {
                    let kw = h.multiple as f64 * w;
                    (0..n).fold(h.amp.abs(), |v, _| v * kw)
                })
                .sum::<f64>()
        });
        (per_axis[0] * per_axis[0] + per_axis[1] * per_axis[1]).sqrt()
    }

    /// The path itself at time `t` (no soft start).
    pub fn path(&self, t: f64) -> RefSample {
        let mut d = [[0.0; 4]; 2];
        if self.config.shape == PathShape::Line {
            let (sin, cos) = math::sin_cos(self.config.line_heading_rad);
            let v = self.config.line_speed_mps;
            d[0] = [v * t * cos, v * cos, 0.0, 0.0];
            d[1] = [v * t * sin, v * sin, 0.0, 0.0];
        } else {
            let w = self.config.angular_rate_radps;
            let trig = multiples(w * t, self.max_multiple);
            d[0][0] = self.centre[0];
            d[1][0] = self.centre[1];
            for (coord, terms) in d.iter_mut().zip(&self.harmonics) {
                for term in terms {
                    let k = term.multiple;
                    for (acc, v) in coord
                        .iter_mut()
                        .zip(term.derivatives(trig[k - 1], k as f64 * w))
                    {
                        *acc += v;
                    }
                }
            }
        }
        RefSample {
            pos: Vector2::new(d[0][0], d[1][0]),
            vel: Vector2::new(d[0][1], d[1][1]),
            acc: Vector2::new(d[0][2], d[1][2]),
            jerk: Vector2::new(d[0][3], d[1][3]),
        }
    }

    /// The reference the controller tracks at time `t`: the path, or during the soft start
    /// `G = p₀ + s(t/T) (P − p₀)` with `p₀(t) = G(0) + Ġ(0) t` and the degree-7 blend `s`,
    /// whose first three derivatives vanish at both ends, so position, velocity,
    /// acceleration and jerk are continuous.
    pub fn sample(&self, t: f64) -> RefSample {
        self.blend(t, self.path(t))
    }

    /// The tracked reference at `t` given the path sample at `t` (see [`Self::sample`]).
    pub fn blend(&self, t: f64, path: RefSample) -> RefSample {
        let duration = self.config.soft_start_secs;
        if !self.config.soft_start || t >= duration {
            return path;
        }
        let [s0, s1, s2, s3] = smoothstep7(t / duration);
        let (s1, s2, s3) = (s1 / duration, s2 / duration.powi(2), s3 / duration.powi(3));
        let p0 = self.start_pos + self.start_vel * t;
        let delta = path.pos - p0;
        let delta_vel = path.vel - self.start_vel;
        RefSample {
            pos: p0 + delta * s0,
            vel: self.start_vel + delta * s1 + delta_vel * s0,
            acc: delta * s2 + delta_vel * (2.0 * s1) + path.acc * s0,
            jerk: delta * s3 + delta_vel * (3.0 * s2) + path.acc * (3.0 * s1) + path.jerk * s0,
        }
    }
}

/// `s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷` and its first three derivatives in τ.
fn smoothstep7(tau: f64) -> [f64; 4] {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let t3 = t2 * t;
    [
        t3 * t * (35.0 + t * (-84.0 + t * (70.0 - 20.0 * t))),
        t3 * (140.0 + t * (-420.0 + t * (420.0 - 140.0 * t))),
        t2 * (420.0 + t * (-1680.0 + t * (2100.0 - 840.0 * t))),
        t * (840.0 + t * (-5040.0 + t * (8400.0 - 4200.0 * t))),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_path_is_told_in_words() {
        let mut r = ReferenceConfig::default();
        assert_eq!(r.in_words(), "a circle of radius 1 m, one lap every 6.28 s");
        r.shape = PathShape::Line;
        r.line_heading_rad = std::f64::consts::FRAC_PI_2;
        assert_eq!(
            r.in_words(),
            "a straight line at 0.5 m/s, heading 90° from +X"
        );
        r.shape = PathShape::Drawn;
        r.drawn = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
        r.governor.enabled = true;
        assert_eq!(
            r.in_words(),
            "a drawn loop of 3 points, one lap every 6.28 s, its speed governed"
        );
        r.shape = PathShape::Driven;
        r.governor.enabled = false;
        assert_eq!(r.in_words(), "driven by hand, no move recorded");
        r.drive.commands = vec![
            drive::DriveCommand {
                time_secs: 0.5,
                stick: [0.0, 1.0],
            },
            drive::DriveCommand {
                time_secs: 9.5,
                stick: [0.0, 0.0],
            },
        ];
        assert_eq!(r.in_words(), "driven by hand: 2 moves over 9.5 s");
    }
    use approx::assert_relative_eq;

    fn all_configs() -> Vec<ReferenceConfig> {
        PathShape::ALL
            .iter()
            .flat_map(|&shape| {
                [false, true].map(|soft_start| ReferenceConfig {
                    shape,
                    soft_start,
                    size_m: 1.3,
                    angular_rate_radps: 0.7,
                    line_heading_rad: 0.4,
                    soft_start_secs: 3.0,
                    drawn: drawn::HAND_LOOP.to_vec(),
                    ..ReferenceConfig::default()
                })
            })
            .collect()
    }

    /// Each derivative equals the central difference of the one below it.
    #[test]
    fn derivatives_match_finite_differences() {
        let h = 1e-5;
        for config in all_configs() {
            let r = Reference::new(config, Vector2::new(0.5, -0.2), Vector2::new(0.1, 0.3));
            for t in [0.3, 1.1, 2.9, 4.0, 7.5] {
                let (a, b, c) = (r.sample(t - h), r.sample(t), r.sample(t + h));
                let fd = |f: fn(&RefSample) -> Vector2<f64>| (f(&c) - f(&a)) / (2.0 * h);
                assert_relative_eq!(fd(|s| s.pos), b.vel, epsilon = 1e-7);
                assert_relative_eq!(fd(|s| s.vel), b.acc, epsilon = 1e-7);
                assert_relative_eq!(fd(|s| s.acc), b.jerk, epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn paper_circle_is_eq_61() {
        let r = Reference::new(
            ReferenceConfig::default(),
            Vector2::zeros(),
            Vector2::zeros(),
        );
        for t in [0.0, 0.5, 2.0] {
            let s = r.sample(t);
            assert_relative_eq!(
                s.pos,
                Vector2::new(f64::sin(t), f64::cos(t)),
                epsilon = 1e-15
            );
        }
    }

    /// The soft start begins at the robot (position, velocity, zero acceleration and jerk)
    /// and meets the path with all four quantities equal.
    #[test]
    fn soft_start_matches_both_ends() {
        for config in all_configs().into_iter().filter(|c| c.soft_start) {
            let (p0, v0) = (Vector2::new(0.5, -0.2), Vector2::new(0.1, 0.3));
            let r = Reference::new(config.clone(), p0, v0);
            let start = r.sample(0.0);
            assert_relative_eq!(start.pos, p0, epsilon = 1e-15);
            assert_relative_eq!(start.vel, v0, epsilon = 1e-15);
            assert_relative_eq!(start.acc, Vector2::zeros(), epsilon = 1e-15);
            assert_relative_eq!(start.jerk, Vector2::zeros(), epsilon = 1e-15);
            let t_end = config.soft_start_secs;
            let (before, path) = (r.sample(t_end - 1e-9), r.path(t_end));
            assert_relative_eq!(before.pos, path.pos, epsilon = 1e-8);
            assert_relative_eq!(before.vel, path.vel, epsilon = 1e-8);
            assert_relative_eq!(before.acc, path.acc, epsilon = 1e-7);
            assert_relative_eq!(before.jerk, path.jerk, epsilon = 1e-6);
        }
    }

    #[test]
    fn rounded_square_has_half_side_a_on_the_axes() {
        let config = ReferenceConfig {
            shape: PathShape::RoundedSquare,
            size_m: 2.0,
            ..ReferenceConfig::default()
        };
        let r = Reference::new(config, Vector2::zeros(), Vector2::zeros());
        assert_relative_eq!(r.path(0.0).pos, Vector2::new(0.0, 2.0), epsilon = 1e-12);
        let quarter = r.path(std::f64::consts::FRAC_PI_2).pos;
        assert_relative_eq!(quarter, Vector2::new(2.0, 0.0), epsilon = 1e-12);
    }
}
