//! The sweep's heatmap: cells coloured by the metric, axis values, a colour bar, and the
//! hovered cell's values (a click loads its gains).

use egui::{Color32, Painter, Rect, Response, Sense, Stroke, Vec2, pos2};

use crate::app::views::describe;
use crate::sim::batch::sweep::SweepResult;

/// Viridis-like colour for `t` in 0–1 (dark blue → green → yellow), its luminance rising
/// with `t` so that the scale reads in greyscale too.
pub fn colour_scale(t: f64) -> Color32 {
    const STOPS: [[f32; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0) as f32
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let c = |k: usize| STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f;
    Color32::from_rgb(c(0) as u8, c(1) as u8, c(2) as u8)
}

/// The values the heatmap colours by: as they are, or their log₁₀ with values ≤ 0 shown as
/// the smallest positive one (zeros are common, e.g. no over-top anywhere); linear when
/// nothing is positive. Infinities and NaN pass through.
fn colour_values(values: &[f64], log_scale: bool) -> Vec<f64> {
    let smallest = values
        .iter()
        .copied()
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    if !log_scale || !smallest.is_finite() {
        return values.to_vec();
    }
    values
        .iter()
        .map(|&v| match v {
            v if v.is_finite() => v.max(smallest).log10(),
            v => v,
        })
        .collect()
}

/// Where the cells lie: `nx × ny` cells of `cell` size in `plot`, y growing upwards.
struct Grid {
    plot: Rect,
    cell: Vec2,
    nx: usize,
    ny: usize,
}

impl Grid {
    fn cell_rect(&self, ix: usize, iy: usize) -> Rect {
        let min = pos2(
            self.plot.min.x + ix as f32 * self.cell.x,
            self.plot.max.y - (iy + 1) as f32 * self.cell.y,
        );
        Rect::from_min_size(min, self.cell)
    }

    /// The cell under `p`, if inside.
    fn cell_at(&self, p: egui::Pos2) -> Option<(usize, usize)> {
        self.plot.contains(p).then(|| {
            let ix = (((p.x - self.plot.min.x) / self.cell.x) as usize).min(self.nx - 1);
            let iy = (((self.plot.max.y - p.y) / self.cell.y) as usize).min(self.ny - 1);
            (ix, iy)
        })
    }
}

/// How the labels are drawn.
struct Style {
    text: Color32,
    font: egui::FontId,
}

/// Draws the sweep as a heatmap with a colour bar; returns the clicked cell's (x, y) and
/// the cells' rect.
pub fn heatmap_ui(
    ui: &mut egui::Ui,
    result: &SweepResult,
    log_scale: bool,
) -> (Option<(f64, f64)>, Rect) {
    let (nx, ny) = (result.x_values.len(), result.y_values.len());
    if nx == 0 || ny == 0 {
        return (None, Rect::NOTHING);
    }
    let shown = colour_values(&result.values, log_scale);
    let (lo, hi) = shown
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let size = ui.available_size() - Vec2::new(0.0, 4.0);
    let (rect, response) = ui.allocate_exact_size(size.max(Vec2::splat(60.0)), Sense::click());
    // Margins: value labels left and below, the colour bar right.
    let plot = Rect::from_min_max(
        rect.min + Vec2::new(70.0, 20.0),
        rect.max - Vec2::new(90.0, 40.0),
    );
    if plot.width() < 10.0 || plot.height() < 10.0 {
        return (None, plot);
    }
    let grid = Grid {
        plot,
        cell: Vec2::new(plot.width() / nx as f32, plot.height() / ny as f32),
        nx,
        ny,
    };
    let painter = ui.painter_at(rect);
    let style = Style {
        text: ui.visuals().text_color(),
        font: egui::FontId::proportional(11.0),
    };
    draw_cells(&painter, &grid, result, &shown, (lo, hi));
    draw_axes(&painter, &grid, rect, result, &style);
    draw_colour_bar(&painter, &grid, rect, result, (lo, hi), log_scale, &style);
    describe::image(ui, &response, "Gain sweep heatmap", || {
        describe::heatmap(result)
    });
    (hover_ui(&painter, &grid, &response, result, &style), plot)
}

/// The cells: coloured by the metric, crossed when it is not finite; the best one framed.
fn draw_cells(
    painter: &Painter,
    grid: &Grid,
    result: &SweepResult,
    shown: &[f64],
    (lo, hi): (f64, f64),
) {
    let span = if hi > lo { hi - lo } else { 1.0 };
    for iy in 0..grid.ny {
        for ix in 0..grid.nx {
            let v = shown[iy * grid.nx + ix];
            // +∞: never settled; NaN: no value (the run stopped before the window).
            let colour = if v.is_finite() {
                colour_scale((v - lo) / span)
            } else if v == f64::INFINITY {
                Color32::from_rgb(150, 40, 40)
            } else {
                Color32::from_gray(110)
            };
            painter.rect_filled(grid.cell_rect(ix, iy).shrink(0.5), 0.0, colour);
            // Told apart without colour too: one stroke for never settled, a cross for none.
            if !v.is_finite() {
                let r = grid.cell_rect(ix, iy).shrink(grid.cell.min_elem() * 0.25);
                let stroke = Stroke::new(1.0, Color32::from_gray(40));
                painter.line_segment([r.left_top(), r.right_bottom()], stroke);
                if v.is_nan() {
                    painter.line_segment([r.left_bottom(), r.right_top()], stroke);
                }
            }
        }
    }
    if let Some((bx, by, _)) = result.best() {
        painter.rect_stroke(
            grid.cell_rect(bx, by),
            0.0,
            Stroke::new(2.0, Color32::WHITE),
            egui::StrokeKind::Inside,
        );
    }
}

/// Axis values (at most ~8 labels per axis) and the parameters' names.
fn draw_axes(painter: &Painter, grid: &Grid, rect: Rect, result: &SweepResult, style: &Style) {
    let label = |pos, align, text: &str| {
        painter.text(pos, align, text, style.font.clone(), style.text);
    };
    let every = |n: usize| n.div_ceil(8).max(1);
    for ix in (0..grid.nx).step_by(every(grid.nx)) {
        let c = grid.cell_rect(ix, 0);
        label(
            pos2(c.center().x, grid.plot.max.y + 4.0),
            egui::Align2::CENTER_TOP,
            &format!("{:.3}", result.x_values[ix]),
        );
    }
    for iy in (0..grid.ny).step_by(every(grid.ny)) {
        let c = grid.cell_rect(0, iy);
        label(
            pos2(grid.plot.min.x - 4.0, c.center().y),
            egui::Align2::RIGHT_CENTER,
            &format!("{:.3}", result.y_values[iy]),
        );
    }
    label(
        pos2(grid.plot.center().x, grid.plot.max.y + 20.0),
        egui::Align2::CENTER_TOP,
        &result.spec.x.param,
    );
    label(
        pos2(rect.min.x + 2.0, grid.plot.min.y - 2.0),
        egui::Align2::LEFT_BOTTOM,
        &result.spec.y.param,
    );
}

/// The colour bar right of the cells, with the metric's range and name.
fn draw_colour_bar(
    painter: &Painter,
    grid: &Grid,
    rect: Rect,
    result: &SweepResult,
    (lo, hi): (f64, f64),
    log_scale: bool,
    style: &Style,
) {
    let bar = Rect::from_min_max(
        pos2(grid.plot.max.x + 14.0, grid.plot.min.y),
        pos2(grid.plot.max.x + 30.0, grid.plot.max.y),
    );
    let steps = 64;
    for k in 0..steps {
        let t0 = k as f32 / steps as f32;
        let r = Rect::from_min_max(
            pos2(
                bar.min.x,
                bar.max.y - (t0 + 1.0 / steps as f32) * bar.height(),
            ),
            pos2(bar.max.x, bar.max.y - t0 * bar.height()),
        );
        painter.rect_filled(r, 0.0, colour_scale(f64::from(t0)));
    }
    let label = |pos, align, text: String| {
        painter.text(pos, align, text, style.font.clone(), style.text);
    };
    let value = |v: f64| {
        let v = if log_scale { 10f64.powf(v) } else { v };
        format!("{v:.3e}")
    };
    if lo.is_finite() {
        let right = Vec2::new(4.0, 0.0);
        label(
            bar.right_bottom() + right,
            egui::Align2::LEFT_BOTTOM,
            value(lo),
        );
        label(bar.right_top() + right, egui::Align2::LEFT_TOP, value(hi));
    }
    label(
        pos2(rect.max.x - 2.0, grid.plot.min.y - 4.0),
        egui::Align2::RIGHT_BOTTOM,
        result.spec.metric.label().to_string(),
    );
}

/// Frames the hovered cell and shows its values; returns its (x, y) when clicked.
fn hover_ui(
    painter: &Painter,
    grid: &Grid,
    response: &Response,
    result: &SweepResult,
    style: &Style,
) -> Option<(f64, f64)> {
    let (ix, iy) = response.hover_pos().and_then(|p| grid.cell_at(p))?;
    let (x, y, v) = (
        result.x_values[ix],
        result.y_values[iy],
        result.value(ix, iy),
    );
    painter.rect_stroke(
        grid.cell_rect(ix, iy),
        0.0,
        Stroke::new(1.5, style.text),
        egui::StrokeKind::Inside,
    );
    let completed = result
        .completed
        .get(iy * grid.nx + ix)
        .copied()
        .unwrap_or(false);
    response.clone().on_hover_text(format!(
        "{} = {x:.4}\n{} = {y:.4}\n{} = {v:.4e}{}\nclick to load these gains",
        result.spec.x.param,
        result.spec.y.param,
        result.spec.metric.name(),
        if completed { "" } else { " (did not complete)" }
    ));
    response.clicked().then_some((x, y))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_cover_the_scale_and_log_values_floor_at_the_smallest_positive() {
        assert!(colour_scale(0.0) != colour_scale(1.0));
        let shown = colour_values(&[0.0, 10.0, 100.0, f64::INFINITY, f64::NAN], true);
        assert_eq!(shown[..3], [1.0, 1.0, 2.0]);
        assert_eq!(shown[3], f64::INFINITY);
        assert!(shown[4].is_nan());
        assert_eq!(colour_values(&[0.0, 0.0], true), [0.0, 0.0]);
        assert_eq!(colour_scale(f64::NAN), colour_scale(0.0));
    }

    /// In greyscale the scale still orders the values: its luminance rises with `t`, by a
    /// step a reader can see between the ends of each fifth.
    #[test]
    fn the_scale_reads_in_greyscale() {
        let grey = |t: f64| crate::app::style::luminance(colour_scale(t));
        for i in 0..100 {
            let (a, b) = (f64::from(i) / 100.0, f64::from(i + 1) / 100.0);
            assert!(grey(b) > grey(a), "{a}: {} → {b}: {}", grey(a), grey(b));
        }
        for i in 0..5 {
            let (a, b) = (f64::from(i) / 5.0, f64::from(i + 1) / 5.0);
            let ratio = (grey(b) + 0.05) / (grey(a) + 0.05);
            assert!(ratio > 1.3, "{a} → {b}: contrast {ratio}");
        }
    }
}
