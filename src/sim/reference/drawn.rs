//! A path drawn by hand: the stroke's points, closed by the chord from its last point back to
//! its first, resampled evenly by arc length and smoothed into a truncated Fourier series
//!
//! ```text
//! P(φ) = c + Σₖ₌₁ᴷ σₖ (aₖ cos kφ + bₖ sin kφ),   φ = ω t,   σₖ = exp(−(k/K₀)²)
//! ```
//!
//! with `aₖ`, `bₖ` the discrete Fourier coefficients of the resampled loop (per coordinate)
//! and `σₖ` a taper that removes the hand's jitter. The curve is smooth to every order (the
//! sliding-mode laws need `G⃛_d`), passes one lap every `2π/ω` seconds in the direction it was
//! drawn, and starts near the stroke's first point.

use super::Harmonic;
use crate::math;

/// Fewest points a drawn path may have.
pub const MIN_POINTS: usize = 3;
/// Most points a drawn path may have (the panel keeps [`STROKE_POINTS`]).
pub const MAX_POINTS: usize = 1024;
/// How far from the origin a drawn point may lie, m.
pub const MAX_EXTENT_M: f64 = 50.0;
/// Shortest loop (the stroke and its closing chord), m.
pub const MIN_PERIMETER_M: f64 = 0.1;
/// Points the panel keeps of a stroke, evenly spaced along it.
pub const STROKE_POINTS: usize = 64;
/// Harmonics of the series `K` (at most the [`Reference`](super::Reference)'s multiples).
const HARMONICS: usize = 16;
const _: () = assert!(HARMONICS <= super::MAX_MULTIPLE);
/// Harmonic at which the taper has fallen to `1/e`, `K₀`.
const TAPER_HARMONIC: f64 = 10.0;
/// Points of the evenly resampled loop the coefficients come from.
const SAMPLES: usize = 256;

/// A loop drawn by hand about the origin, clockwise from +Y like the circle, a metre or so
/// across, 80 points to the millimetre: the `robust-drawn` preset's, and the tests'.
#[rustfmt::skip]
pub const HAND_LOOP: [[f64; 2]; 80] = [
    [-0.003, 1.144], [0.093, 1.16], [0.184, 1.167], [0.267, 1.156], [0.355, 1.126],
    [0.437, 1.076], [0.515, 1.03], [0.572, 0.95], [0.629, 0.882], [0.664, 0.785],
    [0.693, 0.688], [0.7, 0.6], [0.686, 0.506], [0.676, 0.431], [0.655, 0.347], [0.639, 0.27],
    [0.612, 0.2], [0.581, 0.145], [0.572, 0.097], [0.553, 0.053], [0.549, 0.005],
    [0.557, -0.031], [0.559, -0.078], [0.58, -0.122], [0.606, -0.186], [0.634, -0.251],
    [0.65, -0.311], [0.667, -0.393], [0.68, -0.474], [0.699, -0.565], [0.696, -0.661],
    [0.676, -0.749], [0.644, -0.841], [0.605, -0.916], [0.542, -0.995], [0.467, -1.058],
    [0.398, -1.103], [0.316, -1.149], [0.219, -1.163], [0.121, -1.17], [0.031, -1.164],
    [-0.06, -1.13], [-0.143, -1.101], [-0.217, -1.045], [-0.293, -0.998], [-0.349, -0.932],
    [-0.402, -0.869], [-0.46, -0.811], [-0.502, -0.739], [-0.53, -0.686], [-0.576, -0.622],
    [-0.605, -0.556], [-0.626, -0.5], [-0.66, -0.439], [-0.676, -0.379], [-0.686, -0.32],
    [-0.711, -0.264], [-0.723, -0.216], [-0.731, -0.147], [-0.739, -0.089], [-0.751, -0.037],
    [-0.756, 0.025], [-0.753, 0.074], [-0.744, 0.134], [-0.731, 0.19], [-0.722, 0.248],
    [-0.704, 0.309], [-0.686, 0.374], [-0.655, 0.42], [-0.637, 0.481], [-0.609, 0.537],
    [-0.572, 0.612], [-0.545, 0.667], [-0.515, 0.725], [-0.468, 0.792], [-0.412, 0.856],
    [-0.37, 0.932], [-0.3, 0.979], [-0.23, 1.033], [-0.154, 1.096],
];

/// Why `points` cannot be a drawn path, if they cannot.
pub fn check(points: &[[f64; 2]]) -> Result<(), String> {
    if !(MIN_POINTS..=MAX_POINTS).contains(&points.len()) {
        return Err(format!(
            "a stroke of {MIN_POINTS} to {MAX_POINTS} points (it has {})",
            points.len()
        ));
    }
    if let Some(i) = points
        .iter()
        .position(|p| !p.iter().all(|v| v.is_finite() && v.abs() <= MAX_EXTENT_M))
    {
        return Err(format!(
            "points within ±{MAX_EXTENT_M} m of the origin (point {i} is not)"
        ));
    }
    let perimeter = perimeter(points);
    if perimeter < MIN_PERIMETER_M {
        return Err(format!(
            "a loop at least {MIN_PERIMETER_M} m long (this one is {perimeter:.3} m)"
        ));
    }
    Ok(())
}

/// The loop's length: the stroke and its closing chord, m.
pub fn perimeter(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| distance(points[i], points[(i + 1) % n]))
        .sum()
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The loop through `points` ([`check`]ed) at `SAMPLES` points evenly spaced by arc length,
/// from the first point.
fn resample(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let n = points.len();
    let step = perimeter(points) / SAMPLES as f64;
    let mut out = Vec::with_capacity(SAMPLES);
    let (mut segment, mut along) = (0, 0.0);
    for j in 0..SAMPLES {
        let target = j as f64 * step;
        loop {
            let (a, b) = (points[segment % n], points[(segment + 1) % n]);
            let length = distance(a, b);
            if along + length >= target || segment + 1 >= n {
                let s = if length > 0.0 {
                    ((target - along) / length).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                out.push([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]);
                break;
            }
            along += length;
            segment += 1;
        }
    }
    out
}

/// The series of the module documentation for `points` ([`check`]ed): the centre `c` and the
/// harmonics of each coordinate.
pub(super) fn fit(points: &[[f64; 2]]) -> ([f64; 2], [Vec<Harmonic>; 2]) {
    let loop_points = resample(points);
    let m = loop_points.len() as f64;
    let mut centre = [0.0; 2];
    for p in &loop_points {
        centre[0] += p[0] / m;
        centre[1] += p[1] / m;
    }
    let harmonics = [0, 1].map(|coord| {
        (1..=HARMONICS)
            .map(|k| {
                let (mut a, mut b) = (0.0, 0.0);
                for (j, p) in loop_points.iter().enumerate() {
                    let phi = std::f64::consts::TAU * (k * j) as f64 / m;
                    let (sin, cos) = math::sin_cos(phi);
                    a += 2.0 / m * p[coord] * cos;
                    b += 2.0 / m * p[coord] * sin;
                }
                let taper = math::exp(-(k as f64 / TAPER_HARMONIC).powi(2));
                // a cos kφ + b sin kφ = R sin(kφ + ψ).
                Harmonic::new(taper * a.hypot(b), k, math::atan2(a, b))
            })
            .collect()
    });
    (centre, harmonics)
}

/// `count` points evenly spaced along the polyline `stroke` (its own length, not closed),
/// rounded to the millimetre: what the panel keeps of a stroke drawn with the pointer.
pub fn thin(stroke: &[[f64; 2]], count: usize) -> Vec<[f64; 2]> {
    let lengths: Vec<f64> = stroke.windows(2).map(|w| distance(w[0], w[1])).collect();
    let total: f64 = lengths.iter().sum();
    if stroke.len() < 2 || total <= 0.0 || count < 2 {
        return stroke.to_vec();
    }
    let mm = |v: f64| (v * 1000.0).round() / 1000.0;
    let mut out = Vec::with_capacity(count);
    let (mut segment, mut along) = (0, 0.0);
    for j in 0..count {
        let target = total * j as f64 / (count - 1) as f64;
        while segment + 1 < lengths.len() && along + lengths[segment] < target {
            along += lengths[segment];
            segment += 1;
        }
        let (a, b) = (stroke[segment], stroke[segment + 1]);
        let s = if lengths[segment] > 0.0 {
            ((target - along) / lengths[segment]).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push([mm(a[0] + s * (b[0] - a[0])), mm(a[1] + s * (b[1] - a[1]))]);
    }
    out
}

/// The loop that follows the open stroke `points` to its end and back along it: the points,
/// then the inner ones in reverse (the chord from the second point closes it).
pub fn there_and_back(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let inner = points
        .get(1..points.len().saturating_sub(1))
        .unwrap_or_default();
    points.iter().chain(inner.iter().rev()).copied().collect()
}

/// Whether `stroke` ends near where it began: within a fifth of its extent.
pub fn is_closed(stroke: &[[f64; 2]]) -> bool {
    let (Some(&first), Some(&last)) = (stroke.first(), stroke.last()) else {
        return false;
    };
    let extent = stroke
        .iter()
        .map(|&p| distance(p, first))
        .fold(0.0, f64::max);
    extent > 0.0 && distance(first, last) <= 0.2 * extent
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A circle drawn with sixty points comes back as the circle: centre, radius and sense.
    #[test]
    fn a_drawn_circle_is_a_circle() {
        let points: Vec<[f64; 2]> = (0..60)
            .map(|i| {
                let a = std::f64::consts::TAU * f64::from(i) / 60.0;
                [0.3 + 0.8 * a.sin(), -0.1 + 0.8 * a.cos()]
            })
            .collect();
        check(&points).unwrap();
        let (centre, harmonics) = fit(&points);
        assert!((centre[0] - 0.3).abs() < 1e-3 && (centre[1] + 0.1).abs() < 1e-3);
        // Nearly all of each coordinate is the first harmonic, of radius 0.8 (the polygon's
        // inscribed chords shorten it a little, the taper by e^(−1/100)).
        for coord in &harmonics {
            assert!(
                (coord[0].amp - 0.8 * (-0.01f64).exp()).abs() < 2e-3,
                "{}",
                coord[0].amp
            );
            assert!(coord[1..].iter().all(|h| h.amp < 5e-3));
        }
    }

    #[test]
    fn bad_strokes_are_refused() {
        assert!(check(&[[0.0, 0.0]]).unwrap_err().contains("it has 1"));
        assert!(check(&vec![[0.0, 0.0]; MAX_POINTS + 1]).is_err());
        assert!(
            check(&[[0.0, 0.0], [f64::NAN, 1.0], [1.0, 0.0]])
                .unwrap_err()
                .contains("point 1")
        );
        assert!(check(&[[0.0, 0.0], [1000.0, 0.0], [0.0, 1.0]]).is_err());
        assert!(
            check(&[[0.0, 0.0], [0.01, 0.0], [0.0, 0.01]])
                .unwrap_err()
                .contains("long")
        );
    }

    #[test]
    fn a_stroke_is_thinned_evenly_and_its_ends_kept() {
        let stroke: Vec<[f64; 2]> = (0..=100).map(|i| [f64::from(i) * 0.01, 0.0]).collect();
        let thin = thin(&stroke, 5);
        assert_eq!(
            thin,
            vec![[0.0, 0.0], [0.25, 0.0], [0.5, 0.0], [0.75, 0.0], [1.0, 0.0]]
        );
        assert!(!is_closed(&stroke));
        let back = there_and_back(&thin);
        assert_eq!(back.len(), 8);
        assert_eq!(back[5], [0.75, 0.0]);
        assert_eq!(back[7], [0.25, 0.0]);
        assert!(check(&back).is_ok());
        let mut ring = stroke.clone();
        ring.extend([[1.0, 1.0], [0.0, 1.0], [0.0, 0.1]]);
        assert!(is_closed(&ring));
    }
}
