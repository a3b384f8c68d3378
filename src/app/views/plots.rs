//! Live plots of the run: XY path, tracking error, torques, true vs estimated tilts, sliding
//! surfaces. Time axes are linked; everything is drawn decimated to the plot's width.
//!
//! The plotted quantities are kept as contiguous columns that grow with the run
//! ([`PlotData`]), so a frame scans a few arrays of numbers instead of the whole history of
//! records.

use egui::{Color32, Id};
use egui_plot::{
    AxisHints, GridInput, GridMark, HLine, Legend, Line, LineStyle, Plot, PlotPoints, PlotUi,
    Points, VLine,
};

use super::decimate;
use crate::app::platform::{lean, marks};
use crate::app::view_ids::TimePlot;
use crate::sim::Simulation;
use crate::sim::control::ControllerKind;
use crate::sim::record::StepRecord;
use crate::sim::reference::drawn;

const BLUE: Color32 = Color32::from_rgb(70, 130, 230);
const ORANGE: Color32 = Color32::from_rgb(240, 150, 40);
const GREEN: Color32 = Color32::from_rgb(60, 180, 90);
const RED: Color32 = Color32::from_rgb(220, 70, 70);
const GREY: Color32 = Color32::from_rgb(150, 150, 150);

/// Least spacing of labelled y ticks, points (a line of the tick font and a little air).
const Y_LABEL_SPACING: f32 = 16.0;
/// Least spacing of labelled time ticks, points (a number's width and a little air).
const T_LABEL_SPACING: f32 = 40.0;

/// Grid marks that stay readable in a small plot: labelled ticks at the finest 1–2–5 step
/// that keeps them `label_spacing` points apart (at most eight over the range), with
/// unlabelled marks at a fifth of it. egui_plot's default (powers of ten) can leave a single
/// "0" on a short axis.
fn readable_grid(input: GridInput, label_spacing: f32) -> Vec<GridMark> {
    let (lo, hi) = input.bounds;
    let span = hi - lo;
    // `base_step_size` is the value of the grid's 8-point minimum spacing.
    let per_point = input.base_step_size / 8.0;
    let least = (span / 8.0).max(per_point * f64::from(label_spacing));
    if !(least.is_finite() && least > 0.0 && span.is_finite()) {
        return Vec::new();
    }
    let magnitude = 10f64.powf(least.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= least)
        .unwrap_or(10.0 * magnitude);
    let minor = step / 5.0;
    let (first, last) = ((lo / minor).ceil() as i64, (hi / minor).floor() as i64);
    (first..=last.min(first + 100))
        .map(|k| GridMark {
            value: k as f64 * minor,
            step_size: if k % 5 == 0 { step } else { minor },
        })
        .collect()
}

/// A tick's label, exact for its step and distinct from its neighbours': as many decimals as
/// the step needs (0.5 → "0.5", not egui_plot's "-0"), in scientific form with as many digits
/// as set the value apart from the next mark for steps under 10⁻⁴.
fn tick_label(mark: GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    let step = mark.step_size.abs();
    let v = if mark.value.abs() < step * 1e-6 {
        0.0
    } else {
        mark.value
    };
    if !(step > 0.0 && step.is_finite()) {
        return format!("{v}");
    }
    // The step's decade (1-2-5 steps are exact in it); the nudge keeps 10⁻³ from reading 10⁻⁴.
    let decade = (step.log10() + 1e-9).floor();
    if step < 1e-4 {
        let digits = if v == 0.0 {
            1.0
        } else {
            (v.abs().log10() + 1e-9).floor() - decade
        };
        let digits = digits.clamp(1.0, 15.0) as usize;
        return format!("{v:.digits$e}");
    }
    let decimals = (-decade).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// Most points of each XY line, and pixels per decimation column of the time plots (a
/// min/max pair per column); fewer when drawn lean, where every segment's two triangles cost.
const XY_POINTS: usize = 1000;
const PIXELS_PER_COLUMN: f32 = 2.0;
const LEAN_XY_POINTS: usize = 400;
const LEAN_PIXELS_PER_COLUMN: f32 = 4.0;

/// Most points of each XY line, drawn lean or not.
fn xy_points(lean: bool) -> usize {
    if lean { LEAN_XY_POINTS } else { XY_POINTS }
}

/// The columns kept per step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(usize)]
enum Col {
    PathX,
    PathY,
    RefX,
    RefY,
    PosX,
    PosY,
    HatX,
    HatY,
    ErrX,
    ErrY,
    TauX,
    TauY,
    TiltX,
    TiltHatX,
    TiltY,
    TiltHatY,
    SurfX,
    SurfY,
    Lyapunov,
    CtrlErrX,
    CtrlErrY,
    CtrlRateX,
    CtrlRateY,
    /// The controller's torque after its saturation: what the motor is asked for.
    DemandX,
    DemandY,
    /// What the controller's model misses ([`Simulation::unmodelled_accel`]) and what the
    /// RBF network learned of it ([`Simulation::learned_accel`]), m/s².
    MissedX,
    MissedY,
    LearnedX,
    LearnedY,
}

const COLUMNS: usize = Col::LearnedY as usize + 1;

/// The plotted values of `r`, a record of `sim`, whose controller saturates at `limit` N·m.
fn columns_of(sim: &Simulation, r: &StepRecord, limit: f64) -> [f64; COLUMNS] {
    let (tilt, tilt_hat) = (r.tilt(), r.tilt_hat());
    let (missed, learned) = (sim.unmodelled_accel(r), sim.learned_accel(r));
    [
        r.path_pos.x,
        r.path_pos.y,
        r.reference_pos.x,
        r.reference_pos.y,
        r.position.x,
        r.position.y,
        r.position_hat.x,
        r.position_hat.y,
        r.position.x - r.path_pos.x,
        r.position.y - r.path_pos.y,
        r.torque.x,
        r.torque.y,
        tilt.x,
        tilt_hat.x,
        tilt.y,
        tilt_hat.y,
        r.surface.x,
        r.surface.y,
        r.lyapunov,
        r.error.x,
        r.error.y,
        r.error_rate.x,
        r.error_rate.y,
        r.torque_cmd.x.clamp(-limit, limit),
        r.torque_cmd.y.clamp(-limit, limit),
        missed.x,
        missed.y,
        learned.x,
        learned.y,
    ]
}

/// The plotted columns of one run, extended incrementally.
#[derive(Default)]
pub struct PlotData {
    run: u64,
    /// The run's path in words ([`crate::sim::reference::ReferenceConfig::in_words`]).
    path: String,
    t: Vec<f64>,
    cols: Vec<Vec<f64>>,
}

impl PlotData {
    /// Brings the columns up to date with the records of `sim`, run number `run`.
    pub fn sync(&mut self, sim: &Simulation, run: u64) {
        let (records, limit) = (sim.records(), sim.scenario().controller.torque_limit_nm);
        if run != self.run || records.len() < self.t.len() || self.cols.len() != COLUMNS {
            self.run = run;
            self.path = sim.scenario().reference.in_words();
            self.t.clear();
            self.cols = (0..COLUMNS)
                .map(|_| Vec::with_capacity(records.len()))
                .collect();
        }
        for r in &records[self.t.len()..] {
            self.t.push(r.t_secs);
            for (col, v) in self.cols.iter_mut().zip(columns_of(sim, r, limit)) {
                col.push(v);
            }
        }
    }

    fn col(&self, c: Col) -> &[f64] {
        &self.cols[c as usize]
    }
}

/// Names a time plot for screen readers, with the numbers of `trace`'s series at the instant
/// shown, in the unit of its axis (`y_label`, e.g. "torque [N·m]") where all share one.
fn describe_plot(
    ui: &egui::Ui,
    response: &egui::Response,
    which: TimePlot,
    y_label: &str,
    trace: &Trace<'_>,
    series: &[Series],
) {
    let (_, unit) = super::describe::split_label(y_label);
    let title = which.label();
    let name = format!("{title} plot");
    super::describe::image(ui, response, &name, || {
        let series: Vec<super::describe::Series<'_>> = series
            .iter()
            .map(|&(name, _, _, c)| super::describe::Series {
                name,
                values: trace.data.col(c),
            })
            .collect();
        super::describe::time_plot(title, unit, &trace.data.t, trace.at, &series)
    });
}

/// One time series: name, colour, style, column.
type Series = (&'static str, Color32, LineStyle, Col);

/// One run's columns as drawn: alone in its series' colours, or, when runs are compared,
/// in the run's colour (x-axis series, blue when alone, in full; the others faded).
pub struct Trace<'a> {
    pub data: &'a PlotData,
    /// Prefix of the legend entries ("A", "B"…); empty when alone.
    pub label: &'static str,
    pub colour: Color32,
    /// The run being edited: the only one whose dashed series (estimates, V₂) are drawn
    /// when runs are compared.
    pub primary: bool,
    /// The index of the step shown (the view time's).
    pub at: usize,
    /// The slot's line when runs are compared ([`crate::app::slots::LINE_STYLES`]).
    pub line: LineStyle,
}

/// What the time plots mark: the view time when it is in the past, and the events.
pub struct Marks {
    /// The view time, s, when the past is shown.
    pub cursor_secs: Option<f64>,
    /// The cursor's colour.
    pub cursor_colour: Color32,
    /// Each event's time and colour.
    pub events: Vec<(f64, Color32)>,
    /// The run's duration, s: the time axis spans [0, it] from the start.
    pub duration_secs: f64,
}

/// Below this size (points, either side) a time plot's legend goes above it, not over it.
const SMALL_PLOT: [f32; 2] = [420.0, 160.0];

/// Height of an event's tick along a time plot's bottom edge, and how near (in points) the
/// pointer must be to a tick for its event's line across the plot.
const EVENT_TICK: f32 = 7.0;
const EVENT_HOVER: f32 = 4.0;

/// The strokes that mark `events` (x position in points, colour) in a plot's `frame`: a tick
/// along the bottom edge each, so that the curves stay readable however many there are, and
/// a line across the plot at the one nearest the pointer's `hover_x` (within
/// [`EVENT_HOVER`]).
fn event_strokes(
    events: impl Iterator<Item = (f32, Color32)>,
    frame: egui::Rect,
    hover_x: Option<f32>,
) -> Vec<([egui::Pos2; 2], Color32)> {
    let mut strokes = Vec::new();
    let mut nearest: Option<(f32, f32, Color32)> = None;
    for (x, colour) in events.filter(|(x, _)| frame.x_range().contains(*x)) {
        let bottom = egui::pos2(x, frame.bottom());
        strokes.push(([bottom, bottom - egui::vec2(0.0, EVENT_TICK)], colour));
        if let Some(h) = hover_x {
            let d = (x - h).abs();
            if d <= EVENT_HOVER && nearest.is_none_or(|(best, ..)| d < best) {
                nearest = Some((d, x, colour));
            }
        }
    }
    if let Some((_, x, colour)) = nearest {
        strokes.push((
            [egui::pos2(x, frame.top()), egui::pos2(x, frame.bottom())],
            colour,
        ));
    }
    strokes
}

impl Marks {
    /// Paints the events over a shown plot ([`event_strokes`]).
    fn paint_events(&self, ui: &egui::Ui, shown: &egui_plot::PlotResponse<()>) {
        let frame = *shown.transform.frame();
        let painter = ui.painter_at(frame);
        let events = self
            .events
            .iter()
            .map(|&(t, colour)| (shown.transform.position_from_point_x(t), colour));
        let hover_x = shown.response.hover_pos().map(|p| p.x);
        for (points, colour) in event_strokes(events, frame, hover_x) {
            painter.line_segment(points, egui::Stroke::new(2.0, colour));
        }
    }

    fn draw(&self, plot_ui: &mut PlotUi<'_>) {
        if let Some(t) = self.cursor_secs {
            plot_ui.vline(
                VLine::new("view time", t)
                    .color(self.cursor_colour)
                    .width(1.5),
            );
        }
    }
}

impl Trace<'_> {
    /// A series' name, colour and line: as given when alone; compared, in the slot's colour
    /// (half of it for the second axis) and, where it is solid, in the slot's line.
    fn style(
        &self,
        compared: bool,
        name: &str,
        colour: Color32,
        style: LineStyle,
    ) -> (String, Color32, LineStyle) {
        if !compared {
            return (name.to_string(), colour, style);
        }
        let colour = if colour == BLUE {
            self.colour
        } else {
            self.colour.gamma_multiply(0.5)
        };
        let style = if style == LineStyle::Solid {
            self.line
        } else {
            style
        };
        (format!("{} {name}", self.label), colour, style)
    }
}

fn time_plot(
    ui: &mut egui::Ui,
    which: TimePlot,
    y_label: &str,
    (traces, marks): (&[Trace<'_>], &Marks),
    series: &[Series],
    extra: impl FnOnce(&mut PlotUi<'_>),
) {
    // Legend (when small) above the plot, whatever the layout around it.
    ui.vertical(|ui| {
        let compared = traces.len() > 1;
        let lean = lean::is_lean(ui.ctx());
        // On a small plot (a phone, an embed) the legend would cover much of the data: it goes
        // above the plot instead, one wrapped line of coloured names.
        let small = ui.available_width() < SMALL_PLOT[0] || ui.available_height() < SMALL_PLOT[1];
        if small {
            ui.horizontal_wrapped(|ui| {
                ui.spacing_mut().item_spacing.x = 10.0;
                let mut listed: Vec<String> = Vec::new();
                for trace in traces {
                    for &(name, colour, style, _) in series {
                        if compared && !trace.primary && style != LineStyle::Solid {
                            continue;
                        }
                        let (name, colour, _) = trace.style(compared, name, colour, style);
                        if !listed.contains(&name) {
                            ui.label(
                                egui::RichText::new(format!("— {name}"))
                                    .small()
                                    .color(colour),
                            );
                            listed.push(name);
                        }
                    }
                }
            });
        }
        let mut plot = Plot::new(which.id())
            .show_background(!lean)
            .link_axis(Id::unique("time-axis"), [true, false])
            .link_cursor(Id::unique("time-axis"), [true, false])
            .custom_x_axes(vec![
                AxisHints::new_x()
                    .label("t [s]")
                    .label_spacing(T_LABEL_SPACING..=T_LABEL_SPACING + 20.0)
                    .formatter(tick_label),
            ])
            .x_grid_spacer(|input| readable_grid(input, T_LABEL_SPACING))
            .custom_y_axes(vec![
                AxisHints::new_y()
                    .label(y_label)
                    .min_thickness(36.0)
                    .label_spacing(Y_LABEL_SPACING..=Y_LABEL_SPACING + 8.0)
                    .formatter(tick_label),
            ])
            .y_grid_spacer(|input| readable_grid(input, Y_LABEL_SPACING));
        if !small {
            plot = plot.legend(Legend::default().position(egui_plot::Corner::RightTop));
        }
        plot = plot.include_x(0.0).include_x(marks.duration_secs);
        if traces.iter().all(|t| t.data.t.len() < 2) {
            // Nothing drawn yet: a small span around zero rather than egui_plot's default.
            plot = plot.include_y(-1.0).include_y(1.0);
        }
        let shown = plot.show(ui, |plot_ui| {
            let per_column = if lean {
                LEAN_PIXELS_PER_COLUMN
            } else {
                PIXELS_PER_COLUMN
            };
            let width = (plot_ui.response().rect.width() / per_column).max(16.0) as usize;
            for trace in traces {
                let t = &trace.data.t;
                let n = t.len();
                let range = if plot_ui.auto_bounds().x || n < 2 {
                    0..n
                } else {
                    // Zoomed in: decimate only what is visible.
                    let dt = t[1] - t[0];
                    let b = plot_ui.plot_bounds();
                    let lo = ((b.min()[0] / dt).floor().max(0.0) as usize).min(n);
                    let hi = ((b.max()[0] / dt).ceil().max(0.0) as usize + 2).min(n);
                    lo..hi.max(lo)
                };
                for &(name, colour, style, c) in series {
                    if compared && !trace.primary && style != LineStyle::Solid {
                        continue;
                    }
                    let ys = trace.data.col(c);
                    let points = decimate::min_max(range.clone(), |i| t[i], |i| ys[i], width);
                    let (name, colour, style) = trace.style(compared, name, colour, style);
                    plot_ui.line(
                        Line::new(name, PlotPoints::new(points))
                            .color(colour)
                            .style(style),
                    );
                }
            }
            marks.draw(plot_ui);
            extra(plot_ui);
        });
        marks.paint_events(ui, &shown);
        if let Some(trace) = traces.iter().find(|t| t.primary).or(traces.first()) {
            describe_plot(ui, &shown.response, which, y_label, trace, series);
        }
    });
}

/// What was drawn on the XY plot this frame: the new drawn path, m. A stroke that ends near
/// its start is a loop; any other is followed there and back ([`drawn::there_and_back`]).
/// Either is thinned to [`drawn::STROKE_POINTS`] points.
#[derive(Clone, Debug, PartialEq)]
pub struct Stroke {
    /// The loop's points.
    pub points: Vec<[f64; 2]>,
    /// Drawn open, and followed there and back.
    pub open: bool,
}

impl Stroke {
    /// The path drawn as `stroke` (m, in the order drawn).
    pub fn new(stroke: &[[f64; 2]]) -> Self {
        let open = !drawn::is_closed(stroke);
        let thin = drawn::thin(stroke, drawn::STROKE_POINTS);
        Self {
            points: if open {
                drawn::there_and_back(&thin)
            } else {
                thin
            },
            open,
        }
    }
}

/// The XY plot's drawing: whether a stroke may be drawn, and the one being drawn.
#[derive(Clone, Debug, Default)]
struct Drawing {
    on: bool,
    stroke: Vec<[f64; 2]>,
}

fn drawing_id() -> egui::Id {
    egui::Id::unique("sphere-lab-xy-drawing")
}

/// The XY plot: path, reference, robot and estimate, the robot at the view time. With "draw
/// a path" on, a drag draws a stroke instead of panning; the stroke is given back when it
/// ends.
pub fn xy_plot(ui: &mut egui::Ui, traces: &[Trace<'_>]) -> Option<Stroke> {
    ui.vertical(|ui| xy_plot_column(ui, traces)).inner
}

/// [`xy_plot`]'s toggle above its plot.
fn xy_plot_column(ui: &mut egui::Ui, traces: &[Trace<'_>]) -> Option<Stroke> {
    let mut drawing: Drawing = ui.data(|d| d.get_temp(drawing_id())).unwrap_or_default();
    ui.horizontal(|ui| {
        ui.toggle_value(&mut drawing.on, "draw a path")
            .on_hover_text(
                "Drag on the plot: the robot follows a loop round, an open stroke there and back",
            );
        table_toggle_ui(ui);
    });
    let mut finished = None;
    let compared = traces.len() > 1;
    let lean = lean::is_lean(ui.ctx());
    let most = xy_points(lean);
    let pairs = |data: &PlotData, x: Col, y: Col| -> Vec<[f64; 2]> {
        decimate::xy_points(data.col(x), data.col(y), most)
    };
    let shown = Plot::new("xy")
        .show_background(!lean)
        .allow_drag(!drawing.on)
        .allow_boxed_zoom(!drawing.on)
        .data_aspect(1.0)
        .legend(Legend::default().position(egui_plot::Corner::RightTop))
        .x_axis_label("X [m]")
        .y_axis_label("Y [m]")
        .show(ui, |plot_ui| {
            let Some(first) = traces.first() else { return };
            plot_ui.line(
                Line::new(
                    "path",
                    PlotPoints::new(pairs(first.data, Col::PathX, Col::PathY)),
                )
                .color(GREY)
                .style(LineStyle::dashed_loose()),
            );
            for trace in traces {
                let data = trace.data;
                if !compared {
                    plot_ui.line(
                        Line::new(
                            "reference",
                            PlotPoints::new(pairs(data, Col::RefX, Col::RefY)),
                        )
                        .color(GREEN),
                    );
                }
                let (name, colour, style) = trace.style(compared, "robot", BLUE, LineStyle::Solid);
                plot_ui.line(
                    Line::new(name, PlotPoints::new(pairs(data, Col::PosX, Col::PosY)))
                        .color(colour)
                        .style(style)
                        .width(2.0),
                );
                if !compared {
                    plot_ui.line(
                        Line::new(
                            "estimate",
                            PlotPoints::new(pairs(data, Col::HatX, Col::HatY)),
                        )
                        .color(ORANGE)
                        .style(LineStyle::dashed_dense()),
                    );
                }
                if trace.at < data.t.len() {
                    let now = [data.col(Col::PosX)[trace.at], data.col(Col::PosY)[trace.at]];
                    let name = if compared {
                        format!("{} now", trace.label)
                    } else {
                        "now".into()
                    };
                    plot_ui.points(Points::new(name, vec![now]).radius(4.0).color(colour));
                }
            }
            if drawing.on {
                finished = draw_ui(plot_ui, &mut drawing);
            }
        });
    marks::mark(ui.ctx(), "xyPlot", shown.response.rect);
    if let Some(trace) = traces.iter().find(|t| t.primary).or(traces.first()) {
        let data = trace.data;
        super::describe::image(ui, &shown.response, "XY path", || {
            let track = [data.col(Col::PosX), data.col(Col::PosY)];
            let desired = [data.col(Col::RefX), data.col(Col::RefY)];
            super::describe::xy_path(&data.path, track, desired, trace.at)
        });
    }
    ui.data_mut(|d| d.insert_temp(drawing_id(), drawing));
    finished
}

/// Follows a drag on the plot as a stroke and draws it; the stroke when the drag ends.
fn draw_ui(plot_ui: &mut egui_plot::PlotUi<'_>, drawing: &mut Drawing) -> Option<Stroke> {
    let response = plot_ui.response().clone();
    if response.drag_started() {
        drawing.stroke.clear();
        // From where the button went down, not from where the drag was first seen.
        if let Some(origin) = plot_ui.ctx().input(|i| i.pointer.press_origin()) {
            let p = plot_ui.plot_from_screen(origin);
            drawing.stroke.push([p.x, p.y]);
        }
    }
    if response.dragged()
        && let Some(p) = plot_ui.pointer_coordinate()
        && drawing.stroke.last() != Some(&[p.x, p.y])
    {
        drawing.stroke.push([p.x, p.y]);
    }
    if drawing.stroke.len() > 1 {
        plot_ui.line(
            Line::new("drawn", PlotPoints::new(drawing.stroke.clone()))
                .color(Color32::from_rgb(200, 60, 200))
                .width(2.0),
        );
    }
    if !response.drag_stopped() || drawing.stroke.len() < 2 {
        return None;
    }
    let stroke = std::mem::take(&mut drawing.stroke);
    drawing.on = false;
    Some(Stroke::new(&stroke))
}

/// Draws one time plot.
pub fn time_plot_ui(
    ui: &mut egui::Ui,
    plot: TimePlot,
    sim: &Simulation,
    (traces, marks): (&[Trace<'_>], &Marks),
) {
    let limit = sim.scenario().controller.torque_limit_nm;
    let (y_label, series) = plot_series(plot, sim.scenario().motor.enabled);
    time_plot(ui, plot, y_label, (traces, marks), &series, |plot_ui| {
        if plot == TimePlot::Torque {
            for (name, y) in [("+limit", limit), ("−limit", -limit)] {
                plot_ui.hline(
                    HLine::new(name, y)
                        .color(RED)
                        .style(LineStyle::dashed_loose()),
                );
            }
        }
    });
}

/// The y axis' label and the series of `plot` (with `motor`, the torques the controller
/// demanded beside those the plant received).
fn plot_series(plot: TimePlot, motor: bool) -> (&'static str, Vec<Series>) {
    let solid = LineStyle::Solid;
    let dashed = LineStyle::dashed_dense();
    match plot {
        TimePlot::Error => (
            "path error [m]",
            vec![
                ("e_x = X − X_d", BLUE, solid, Col::ErrX),
                ("e_y = Y − Y_d", ORANGE, solid, Col::ErrY),
            ],
        ),
        TimePlot::Torque => {
            let mut series = vec![
                ("τ_x", BLUE, solid, Col::TauX),
                ("τ_y", ORANGE, solid, Col::TauY),
            ];
            // With the motor modelled the plant receives less than the controller asks for.
            if motor {
                series.push(("τ_x demanded", BLUE, dashed, Col::DemandX));
                series.push(("τ_y demanded", ORANGE, dashed, Col::DemandY));
            }
            ("torque [N·m]", series)
        }
        TimePlot::Tilt => (
            "tilt [rad]",
            vec![
                ("δ_x", BLUE, solid, Col::TiltX),
                ("δ_x estimate", BLUE, dashed, Col::TiltHatX),
                ("δ_y", ORANGE, solid, Col::TiltY),
                ("δ_y estimate", ORANGE, dashed, Col::TiltHatY),
            ],
        ),
        TimePlot::Surface => (
            "S [m/s], V₂",
            vec![
                ("S_x", BLUE, solid, Col::SurfX),
                ("S_y", ORANGE, solid, Col::SurfY),
                ("V₂ = ½ SᵀζS", GREEN, dashed, Col::Lyapunov),
            ],
        ),
        TimePlot::Unmodelled => (
            "unmodelled accel. [m/s²]",
            vec![
                ("a_x the model misses", BLUE, solid, Col::MissedX),
                ("a_x learned (RBF)", BLUE, dashed, Col::LearnedX),
                ("a_y the model misses", ORANGE, solid, Col::MissedY),
                ("a_y learned (RBF)", ORANGE, dashed, Col::LearnedY),
            ],
        ),
    }
}

/// Samples a data table shows in its "last samples" mode.
pub const TABLE_LAST_SAMPLES: usize = 20;

/// The data table of `plot` up to step `at` (the view time's): a header, then a row per whole
/// second of the run (its sample nearest that second) or, `per_second` off, the last
/// [`TABLE_LAST_SAMPLES`] samples. Values in the plot's unit, four decimals.
pub fn table(
    data: &PlotData,
    plot: TimePlot,
    motor: bool,
    per_second: bool,
    at: usize,
) -> Vec<Vec<String>> {
    let (y_label, series) = plot_series(plot, motor);
    let (_, unit) = super::describe::split_label(y_label);
    let mut header = vec!["t [s]".to_string()];
    header.extend(series.iter().map(|&(name, ..)| {
        if unit.is_empty() {
            name.to_string()
        } else {
            format!("{name} [{unit}]")
        }
    }));
    let t = &data.t[..data.t.len().min(at + 1)];
    let steps: Vec<usize> = if per_second {
        let end = t.last().copied().unwrap_or(0.0);
        (0..=end.floor() as usize)
            .map(|k| {
                t.partition_point(|&ti| ti < k as f64 - 1e-9)
                    .min(t.len() - 1)
            })
            .collect()
    } else {
        (t.len().saturating_sub(TABLE_LAST_SAMPLES)..t.len()).collect()
    };
    let row = |i: usize| {
        let mut cells = vec![format!("{:.3}", t[i])];
        cells.extend(series.iter().map(|&(.., c)| {
            let v = data.col(c)[i];
            if v.is_finite() {
                format!("{v:.4}").replace('-', "−")
            } else {
                "—".into()
            }
        }));
        cells
    };
    std::iter::once(header)
        .chain(steps.into_iter().map(row))
        .collect()
}

/// What the data table window shows (kept in egui's memory).
#[derive(Clone, Copy, Debug, PartialEq)]
struct TableChoice {
    open: bool,
    plot: TimePlot,
    per_second: bool,
}

impl Default for TableChoice {
    fn default() -> Self {
        Self {
            open: false,
            plot: TimePlot::Error,
            per_second: true,
        }
    }
}

fn table_id() -> Id {
    Id::unique("sphere-lab-data-table")
}

/// The toggle that opens the data table window.
fn table_toggle_ui(ui: &mut egui::Ui) {
    let mut choice: TableChoice = ui.data(|d| d.get_temp(table_id())).unwrap_or_default();
    ui.toggle_value(&mut choice.open, "data table")
        .on_hover_text("The plots' numbers as a table: one row a second, or the last samples");
    ui.data_mut(|d| d.insert_temp(table_id(), choice));
}

/// The data table window, while open: a plot's numbers up to the view time, for reading
/// them exactly or with a screen reader.
pub fn table_window(ctx: &egui::Context, trace: &Trace<'_>, motor: bool) {
    let mut choice: TableChoice = ctx.data(|d| d.get_temp(table_id())).unwrap_or_default();
    if !choice.open {
        return;
    }
    egui::Window::new("Data table")
        .open(&mut choice.open)
        .default_size([520.0, 360.0])
        .show(ctx, |ui| {
            ui.horizontal(|ui| {
                egui::ComboBox::from_label("plot")
                    .selected_text(choice.plot.label())
                    .show_ui(ui, |ui| {
                        for plot in TimePlot::ALL {
                            ui.selectable_value(&mut choice.plot, plot, plot.label());
                        }
                    });
                ui.radio_value(&mut choice.per_second, true, "each second");
                let last = format!("last {TABLE_LAST_SAMPLES} samples");
                ui.radio_value(&mut choice.per_second, false, last);
            });
            let rows = table(trace.data, choice.plot, motor, choice.per_second, trace.at);
            egui::ScrollArea::vertical().show(ui, |ui| {
                egui::Grid::new("data-table-grid")
                    .striped(true)
                    .show(ui, |ui| {
                        for (i, row) in rows.iter().enumerate() {
                            for cell in row {
                                if i == 0 {
                                    ui.strong(cell);
                                } else {
                                    ui.monospace(cell);
                                }
                            }
                            ui.end_row();
                        }
                    });
            });
        });
    ctx.data_mut(|d| d.insert_temp(table_id(), choice));
}

/// The plot area: XY path beside the 3D view on top, four time plots below; what was drawn
/// on the XY plot.
pub fn plots_ui(
    ui: &mut egui::Ui,
    sim: &Simulation,
    (traces, marks): (&[Trace<'_>], &Marks),
    paused: bool,
    top_left: impl FnOnce(&mut egui::Ui),
) -> Option<Stroke> {
    let mut stroke = None;
    let full = ui.available_size();
    let top_height = (full.y * 0.46).max(120.0);
    let row_height = ((full.y - top_height) / 2.0 - 8.0).max(80.0);
    let half = (full.x / 2.0 - 6.0).max(80.0);
    // The 3D view gets the larger share of the top row; the XY plot keeps equal axes.
    let wide = (full.x * 0.58 - 6.0).max(80.0);
    let narrow = (full.x - wide - 12.0).max(80.0);
    ui.horizontal(|ui| {
        ui.allocate_ui(egui::vec2(wide, top_height), top_left);
        if !paused {
            stroke = ui
                .allocate_ui(egui::vec2(narrow, top_height), |ui| xy_plot(ui, traces))
                .inner;
        }
    });
    if paused {
        // A clip of the 3D view records sooner without them.
        ui.centered_and_justified(|ui| {
            ui.weak("The plots pause while the clip records the 3D view.")
        });
        return None;
    }
    let cell = egui::vec2(half, row_height);
    ui.horizontal(|ui| {
        for plot in [TimePlot::Error, TimePlot::Torque] {
            ui.allocate_ui(cell, |ui| time_plot_ui(ui, plot, sim, (traces, marks)));
        }
    });
    ui.horizontal(|ui| {
        ui.allocate_ui(cell, |ui| {
            time_plot_ui(ui, TimePlot::Tilt, sim, (traces, marks))
        });
        // The fourth plot is the user's choice (kept in egui's memory): the sliding
        // surfaces, or what the model misses against what the RBF network learned.
        let id = Id::unique("fourth-plot");
        let mut fourth = ui.data(|d| d.get_temp(id)).unwrap_or(TimePlot::Surface);
        ui.allocate_ui(cell, |ui| {
            ui.vertical(|ui| {
                ui.horizontal(|ui| {
                    for choice in [TimePlot::Surface, TimePlot::Unmodelled] {
                        let text = egui::RichText::new(choice.label()).small();
                        ui.selectable_value(&mut fourth, choice, text);
                    }
                });
                time_plot_ui(ui, fourth, sim, (traces, marks));
            });
        });
        ui.data_mut(|d| d.insert_temp(id, fourth));
    });
    stroke
}

/// Phase portraits of the running scenario: `e` against `ė` per axis with the edited run's
/// sliding line `ė = −λe` (eq. 46: `S = ė + λe = 0`, drawn when it runs the SMC), and `S_x`
/// against `S_y`.
pub fn phase_ui(ui: &mut egui::Ui, sim: &Simulation, traces: &[Trace<'_>]) {
    let controller = &sim.scenario().controller;
    let lambda = (controller.kind == ControllerKind::Smc).then_some(controller.smc.lambda);
    let size = ui.available_size();
    let cell = egui::vec2((size.x / 3.0 - 8.0).max(80.0), (size.y - 8.0).max(80.0));
    ui.horizontal(|ui| {
        for (axis, (e, rate)) in [
            (Col::CtrlErrX, Col::CtrlRateX),
            (Col::CtrlErrY, Col::CtrlRateY),
        ]
        .into_iter()
        .enumerate()
        {
            let name = ["x", "y"][axis];
            ui.allocate_ui(cell, |ui| {
                portrait(
                    ui,
                    &format!("phase-{name}"),
                    (&format!("e_{name} [m]"), &format!("ė_{name} [m/s]")),
                    traces,
                    (e, rate),
                    |plot_ui, [e_lo, e_hi, rate_lo, rate_hi]| {
                        // The sliding line, clipped to the box the trajectories span.
                        let Some(l) = lambda.map(|l| l[axis]) else {
                            return;
                        };
                        let (lo, hi) = (e_lo.max(-rate_hi / l), e_hi.min(-rate_lo / l));
                        if !(l > 0.0 && lo < hi) {
                            return;
                        }
                        plot_ui.line(
                            Line::new(
                                format!("S_{name} = 0: ė = −{l} e"),
                                PlotPoints::new(vec![[lo, -l * lo], [hi, -l * hi]]),
                            )
                            .color(RED)
                            .style(LineStyle::dashed_loose()),
                        );
                    },
                );
            });
        }
        ui.allocate_ui(cell, |ui| {
            portrait(
                ui,
                "phase-s",
                ("S_x [m/s]", "S_y [m/s]"),
                traces,
                (Col::SurfX, Col::SurfY),
                |_, _| {},
            );
        });
    });
}

fn portrait(
    ui: &mut egui::Ui,
    id: &str,
    labels: (&str, &str),
    traces: &[Trace<'_>],
    (x, y): (Col, Col),
    extra: impl FnOnce(&mut PlotUi<'_>, [f64; 4]),
) {
    let compared = traces.len() > 1;
    let lean = lean::is_lean(ui.ctx());
    let most = xy_points(lean);
    let shown = Plot::new(id)
        .show_background(!lean)
        .legend(Legend::default().position(egui_plot::Corner::RightTop))
        .x_axis_label(labels.0)
        .y_axis_label(labels.1)
        .show(ui, |plot_ui| {
            // [x min, x max, y min, y max] of everything drawn.
            let mut span = [
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ];
            for trace in traces {
                let (xs, ys) = (trace.data.col(x), trace.data.col(y));
                let now = (trace.at < xs.len()).then(|| [xs[trace.at], ys[trace.at]]);
                let points = decimate::xy_points(xs, ys, most);
                for p in &points {
                    span = [
                        span[0].min(p[0]),
                        span[1].max(p[0]),
                        span[2].min(p[1]),
                        span[3].max(p[1]),
                    ];
                }
                let (name, colour, style) =
                    trace.style(compared, "trajectory", BLUE, LineStyle::Solid);
                if let Some(now) = now.filter(|p| p[0].is_finite() && p[1].is_finite()) {
                    plot_ui.points(
                        Points::new(format!("{name} now"), vec![now])
                            .radius(4.0)
                            .color(colour),
                    );
                }
                plot_ui.line(
                    Line::new(name, PlotPoints::new(points))
                        .color(colour)
                        .style(style),
                );
            }
            extra(plot_ui, span);
        });
    if let Some(trace) = traces.iter().find(|t| t.primary).or(traces.first()) {
        let name = format!("Phase portrait: {} against {}", labels.1, labels.0);
        super::describe::image(ui, &shown.response, &name, || {
            let columns = [trace.data.col(x), trace.data.col(y)];
            super::describe::portrait([labels.0, labels.1], columns, trace.at)
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table holds the plotted numbers: a row per whole second up to the view time, or
    /// the last samples, each cell the plotted value at that step.
    #[test]
    fn a_data_table_holds_the_plotted_numbers() {
        let scenario = crate::sim::presets::preset("fig4-7-corrected").expect("preset");
        let mut sim = Simulation::new(scenario).expect("runs");
        while sim.time() < 2.5 {
            let _ = sim.step();
        }
        let mut data = PlotData::default();
        data.sync(&sim, 1);
        let at = data.t.len() - 1;
        let rows = table(&data, TimePlot::Torque, false, true, at);
        assert_eq!(rows[0], ["t [s]", "τ_x [N·m]", "τ_y [N·m]"]);
        let times: Vec<&str> = rows[1..].iter().map(|r| r[0].as_str()).collect();
        assert_eq!(times, ["0.000", "1.000", "2.000"]);
        let i = data
            .t
            .iter()
            .position(|&t| (t - 1.0).abs() < 1e-9)
            .expect("t = 1 s");
        let tau = format!("{:.4}", sim.records()[i].torque.x).replace('-', "−");
        assert_eq!(rows[2][1], tau);
        // Up to the view time only.
        let early = table(&data, TimePlot::Error, false, true, 1500);
        assert_eq!(early.len(), 3, "0 and 1 s");
        let last = table(&data, TimePlot::Tilt, false, false, at);
        assert_eq!(last.len(), 1 + TABLE_LAST_SAMPLES);
        assert_eq!(last[TABLE_LAST_SAMPLES][0], format!("{:.3}", data.t[at]));
        assert_eq!(last[0].len(), 5, "t and four tilts");
    }

    #[test]
    fn many_events_leave_the_curves_readable() {
        // 300 events across a 400 × 120 plot: ticks along the bottom edge cover under a tenth
        // of it; hovering one adds exactly one line across the plot, at the nearest event.
        let frame = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(400.0, 120.0));
        let events = || (0..300).map(|i| (10.0 + i as f32 * 400.0 / 300.0, ORANGE));
        let inked = |strokes: &[([egui::Pos2; 2], Color32)]| {
            strokes
                .iter()
                .map(|(p, _)| (p[1] - p[0]).length() * 2.0)
                .sum::<f32>()
        };
        let quiet = event_strokes(events(), frame, None);
        assert_eq!(quiet.len(), 300);
        assert!(
            quiet
                .iter()
                .all(|(p, _)| p[0].y >= frame.bottom() - EVENT_TICK - 0.01)
        );
        assert!(
            inked(&quiet) < 0.1 * frame.area(),
            "{}",
            inked(&quiet) / frame.area()
        );
        let hovered = event_strokes(events(), frame, Some(200.3));
        assert_eq!(hovered.len(), 301);
        let line = hovered.last().unwrap().0;
        assert_eq!((line[0].y, line[1].y), (frame.top(), frame.bottom()));
        let nearest = events()
            .map(|(x, _)| x)
            .min_by(|a, b| (a - 200.3).abs().total_cmp(&(b - 200.3).abs()));
        assert_eq!(Some(line[0].x), nearest);
        // Away from every event, or outside the plot, no line.
        assert_eq!(
            event_strokes(events().take(10), frame, Some(300.0)).len(),
            10
        );
        assert!(event_strokes([(5.0, ORANGE)].into_iter(), frame, Some(5.0)).is_empty());
    }

    #[test]
    fn every_labelled_tick_reads_distinct_and_exact_for_its_step() {
        // Time spans from 1 ms to 1000 s, starting at 0 or late in a run, on plots from 120 to
        // 2000 points wide, and y ranges from 10⁻⁶ to 10⁴: every mark egui_plot labels (its
        // spacing at least the axis's least label spacing) reads back as its own value.
        let spans = [
            1e-3, 2.5e-3, 0.01, 0.3, 1.0, 3.0, 7.0, 20.0, 60.0, 250.0, 1000.0,
        ];
        let cases = spans
            .iter()
            .flat_map(|&span| [(0.0, span), (1000.0, 1000.0 + span), (-span, span)])
            .map(|b| (b, T_LABEL_SPACING))
            .chain(
                [(-1e-6, 3e-6), (1.0, 1.00003), (-0.6, 0.6), (-1e4, 1e4)]
                    .map(|b| (b, Y_LABEL_SPACING)),
            );
        for ((lo, hi), spacing) in cases {
            for points in [120.0, 300.0, 800.0, 2000.0] {
                let per_point = (hi - lo) / points;
                let input = GridInput {
                    bounds: (lo, hi),
                    base_step_size: per_point * 8.0,
                };
                let labels: Vec<(f64, String)> = readable_grid(input, spacing)
                    .into_iter()
                    .filter(|m| m.step_size / per_point >= f64::from(spacing))
                    .map(|m| (m.value, tick_label(m, &(lo..=hi))))
                    .collect();
                assert!(
                    labels.len() >= 2,
                    "{lo}..{hi} on {points} points: {labels:?}"
                );
                for pair in labels.windows(2) {
                    assert_ne!(pair[0].1, pair[1].1, "{lo}..{hi} on {points} points");
                }
                for (value, label) in &labels {
                    let read: f64 = label.parse().expect(label);
                    let step = (labels[1].0 - labels[0].0).abs();
                    assert!((read - value).abs() < step * 1e-3, "{value} reads {label}");
                }
            }
        }
    }

    #[test]
    fn y_ticks_are_labelled_at_least_three_times_and_with_their_decimals() {
        // A 100-point-high plot of ±0.6: at least 16 points between labels, 3 or more of them.
        for (lo, hi) in [(-0.6, 0.6), (-1.0e-6, 3.0e-6), (0.0, 10.0), (-11.0, 11.0)] {
            let per_point = (hi - lo) / 100.0;
            let marks = readable_grid(
                GridInput {
                    bounds: (lo, hi),
                    base_step_size: per_point * 8.0,
                },
                Y_LABEL_SPACING,
            );
            let labelled: Vec<_> = marks
                .iter()
                .filter(|m| m.step_size / per_point >= f64::from(Y_LABEL_SPACING))
                .filter(|m| (lo..=hi).contains(&m.value))
                .collect();
            assert!(labelled.len() >= 3, "{lo}..{hi}: {labelled:?}");
        }
        let mark = |value, step_size| GridMark { value, step_size };
        assert_eq!(tick_label(mark(-0.5, 0.5), &(0.0..=1.0)), "-0.5");
        assert_eq!(tick_label(mark(-1e-17, 0.2), &(0.0..=1.0)), "0.0");
        assert_eq!(tick_label(mark(10.0, 5.0), &(0.0..=1.0)), "10");
        assert_eq!(tick_label(mark(2e-6, 1e-6), &(0.0..=1.0)), "2.0e-6");
        assert_eq!(tick_label(mark(1.00002, 1e-5), &(0.0..=1.0)), "1.00002e0");
        let nan = GridInput {
            bounds: (0.0, f64::NAN),
            base_step_size: 1.0,
        };
        assert!(readable_grid(nan, Y_LABEL_SPACING).is_empty());
    }
}
