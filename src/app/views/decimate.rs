//! Decimation for plots: the whole history is kept, but at most two points per pixel column
//! are drawn (the minimum and the maximum of the samples that fall in it, in time order), so
//! peaks survive and long runs stay fast.

/// Min/max decimation of `y(i)` at times `t0 + i·dt`, `i in range`, into `columns` columns.
pub fn min_max(
    range: std::ops::Range<usize>,
    t_of: impl Fn(usize) -> f64,
    y_of: impl Fn(usize) -> f64,
    columns: usize,
) -> Vec<[f64; 2]> {
    let n = range.len();
    let columns = columns.max(1);
    if n <= 2 * columns {
        return range.map(|i| [t_of(i), y_of(i)]).collect();
    }
    let mut out = Vec::with_capacity(2 * columns + 1);
    for c in 0..columns {
        let start = range.start + c * n / columns;
        let end = range.start + (c + 1) * n / columns;
        let (mut lo, mut hi) = (start, start);
        let (mut y_lo, mut y_hi) = (y_of(start), y_of(start));
        for i in start + 1..end {
            let y = y_of(i);
            if y < y_lo {
                (lo, y_lo) = (i, y);
            }
            if y > y_hi {
                (hi, y_hi) = (i, y);
            }
        }
        let (first, second) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push([t_of(first), y_of(first)]);
        if second != first {
            out.push([t_of(second), y_of(second)]);
        }
    }
    out
}

/// Every `k`-th point of `range` so that at most `max_points` remain (the last one kept).
pub fn stride(range: std::ops::Range<usize>, max_points: usize) -> impl Iterator<Item = usize> {
    let n = range.len();
    let step = n.div_ceil(max_points.max(1)).max(1);
    let last = range.end.checked_sub(1);
    range
        .step_by(step)
        .chain(last.filter(move |l| n > 0 && (l % step) != 0))
}

/// The points `(xs[i], ys[i])` of an XY line, at most about `max_points` of them (a stride),
/// without non-finite points and without points within 10⁻⁷ of the line's extent of the point
/// kept before: such points land on the same `f32` screen position at any sensible zoom, where
/// egui's tessellator gives them NaN normals, and the renderer would be handed NaN vertices.
pub fn xy_points(xs: &[f64], ys: &[f64], max_points: usize) -> Vec<[f64; 2]> {
    let finite: Vec<[f64; 2]> = stride(0..xs.len().min(ys.len()), max_points)
        .map(|i| [xs[i], ys[i]])
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &finite {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let tolerance = 1e-7 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(finite.len());
    for p in finite {
        let apart = |q: &[f64; 2]| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()) > tolerance;
        if out.last().is_none_or(apart) {
            out.push(p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_extremes_and_bounds_the_point_count() {
        let ys: Vec<f64> = (0..20_000).map(|i| ((i as f64) * 0.01).sin()).collect();
        let mut spiky = ys.clone();
        spiky[12_345] = 50.0;
        let out = min_max(0..spiky.len(), |i| i as f64 * 1e-3, |i| spiky[i], 400);
        assert!(out.len() <= 800);
        assert!(out.iter().any(|p| p[1] == 50.0), "the spike survives");
        assert!(out.windows(2).all(|w| w[0][0] <= w[1][0]), "time order");
        let small = min_max(0..10, |i| i as f64, |i| ys[i], 400);
        assert_eq!(small.len(), 10);
    }

    #[test]
    fn stride_bounds_points_and_keeps_the_last() {
        let idx: Vec<usize> = stride(0..10_001, 1000).collect();
        assert!(idx.len() <= 1001);
        assert_eq!(idx.first(), Some(&0));
        assert_eq!(idx.last(), Some(&10_000));
        assert_eq!(stride(0..0, 10).count(), 0);
    }

    #[test]
    fn xy_points_drop_repeats_and_non_finite_points() {
        let xs = [1.0, 1.0, 1.0 + 1e-9, f64::NAN, 2.0, 2.0, 1.0, 1.0 + 1e-6];
        let ys = [0.0, 0.0, 0.0, 5.0, f64::INFINITY, 3.0, 0.0, 0.0];
        assert_eq!(
            xy_points(&xs, &ys, 100),
            vec![[1.0, 0.0], [2.0, 3.0], [1.0, 0.0], [1.0 + 1e-6, 0.0]]
        );
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|i| f64::from(i).cos()).collect();
        let ys: Vec<f64> = (0..n).map(|i| f64::from(i).sin()).collect();
        let points = xy_points(&xs, &ys, 1000);
        assert!(points.len() <= 1001, "{}", points.len());
        assert_eq!(
            points.last(),
            Some(&[xs[n as usize - 1], ys[n as usize - 1]])
        );
    }
}
