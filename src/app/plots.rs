//! Live plots of the run: XY path, tracking error, torques, true vs estimated tilts, sliding
//! surfaces. Time axes are linked; everything is drawn decimated to the plot's width.

use egui::{Color32, Id};
use egui_plot::{HLine, Legend, Line, LineStyle, Plot, PlotPoints, PlotUi};

use super::decimate;
use crate::sim::Simulation;
use crate::sim::record::StepRecord;

const BLUE: Color32 = Color32::from_rgb(70, 130, 230);
const ORANGE: Color32 = Color32::from_rgb(240, 150, 40);
const GREEN: Color32 = Color32::from_rgb(60, 180, 90);
const RED: Color32 = Color32::from_rgb(220, 70, 70);
const GREY: Color32 = Color32::from_rgb(150, 150, 150);

/// Most points of the XY path.
const XY_POINTS: usize = 4000;

/// One time series: name, colour, style, value per record.
type Series = (&'static str, Color32, LineStyle, fn(&StepRecord) -> f64);

fn time_plot(
    ui: &mut egui::Ui,
    id: &str,
    y_label: &str,
    records: &[StepRecord],
    series: &[Series],
    extra: impl FnOnce(&mut PlotUi<'_>),
) {
    Plot::new(id)
        .legend(Legend::default().position(egui_plot::Corner::RightTop))
        .link_axis(Id::unique("time-axis"), [true, false])
        .link_cursor(Id::unique("time-axis"), [true, false])
        .x_axis_label("t [s]")
        .y_axis_label(y_label)
        .y_axis_min_width(36.0)
        .show(ui, |plot_ui| {
            let n = records.len();
            let dt = if n > 1 {
                records[1].t - records[0].t
            } else {
                1e-3
            };
            let range = if plot_ui.auto_bounds().x {
                0..n
            } else {
                let b = plot_ui.plot_bounds();
                let lo = ((b.min()[0] / dt).floor().max(0.0) as usize).min(n);
                let hi = ((b.max()[0] / dt).ceil().max(0.0) as usize + 2).min(n);
                lo..hi.max(lo)
            };
            let columns = plot_ui.response().rect.width().max(16.0) as usize;
            for &(name, color, style, value) in series {
                let points = decimate::min_max(
                    range.clone(),
                    |i| records[i].t,
                    |i| value(&records[i]),
                    columns,
                );
                plot_ui.line(
                    Line::new(name, PlotPoints::new(points))
                        .color(color)
                        .style(style),
                );
            }
            extra(plot_ui);
        });
}

fn xy_plot(ui: &mut egui::Ui, records: &[StepRecord]) {
    let idx: Vec<usize> = decimate::stride(0..records.len(), XY_POINTS).collect();
    let collect = |f: fn(&StepRecord) -> [f64; 2]| -> Vec<[f64; 2]> {
        idx.iter().map(|&i| f(&records[i])).collect()
    };
    Plot::new("xy")
        .data_aspect(1.0)
        .legend(Legend::default().position(egui_plot::Corner::RightTop))
        .x_axis_label("X [m]")
        .y_axis_label("Y [m]")
        .show(ui, |plot_ui| {
            plot_ui.line(
                Line::new(
                    "path",
                    PlotPoints::new(collect(|r| [r.path_pos.x, r.path_pos.y])),
                )
                .color(GREY)
                .style(LineStyle::dashed_loose()),
            );
            plot_ui.line(
                Line::new(
                    "reference",
                    PlotPoints::new(collect(|r| [r.reference_pos.x, r.reference_pos.y])),
                )
                .color(GREEN),
            );
            plot_ui.line(
                Line::new(
                    "robot",
                    PlotPoints::new(collect(|r| [r.position.x, r.position.y])),
                )
                .color(BLUE)
                .width(2.0),
            );
            plot_ui.line(
                Line::new(
                    "estimate",
                    PlotPoints::new(collect(|r| [r.position_hat.x, r.position_hat.y])),
                )
                .color(ORANGE)
                .style(LineStyle::dashed_dense()),
            );
            if let Some(last) = records.last() {
                plot_ui.points(
                    egui_plot::Points::new("now", vec![[last.position.x, last.position.y]])
                        .radius(4.0)
                        .color(BLUE),
                );
            }
        });
}

/// The plot area: XY path beside the 3D view on top, four time plots below.
pub fn plots_ui(ui: &mut egui::Ui, sim: &Simulation, top_left: impl FnOnce(&mut egui::Ui)) {
    let records = sim.records();
    let limit = sim.scenario().controller.torque_limit_nm;
    let full = ui.available_size();
    let top_height = (full.y * 0.42).max(120.0);
    let row_height = ((full.y - top_height) / 2.0 - 8.0).max(80.0);
    ui.horizontal(|ui| {
        let half = (full.x / 2.0 - 6.0).max(80.0);
        ui.allocate_ui(egui::vec2(half, top_height), top_left);
        ui.allocate_ui(egui::vec2(half, top_height), |ui| xy_plot(ui, records));
    });
    let half = (full.x / 2.0 - 6.0).max(80.0);
    let cell = egui::vec2(half, row_height);
    ui.horizontal(|ui| {
        ui.allocate_ui(cell, |ui| {
            time_plot(
                ui,
                "error",
                "path error [m]",
                records,
                &[
                    ("e_x = X − X_d", BLUE, LineStyle::Solid, |r| {
                        r.position.x - r.path_pos.x
                    }),
                    ("e_y = Y − Y_d", ORANGE, LineStyle::Solid, |r| {
                        r.position.y - r.path_pos.y
                    }),
                ],
                |_| {},
            );
        });
        ui.allocate_ui(cell, |ui| {
            time_plot(
                ui,
                "torque",
                "torque [N·m]",
                records,
                &[
                    ("τ_x", BLUE, LineStyle::Solid, |r| r.torque.x),
                    ("τ_y", ORANGE, LineStyle::Solid, |r| r.torque.y),
                ],
                |plot_ui| {
                    plot_ui.hline(
                        HLine::new("+limit", limit)
                            .color(RED)
                            .style(LineStyle::dashed_loose()),
                    );
                    plot_ui.hline(
                        HLine::new("−limit", -limit)
                            .color(RED)
                            .style(LineStyle::dashed_loose()),
                    );
                },
            );
        });
    });
    ui.horizontal(|ui| {
        ui.allocate_ui(cell, |ui| {
            time_plot(
                ui,
                "tilt",
                "tilt [rad]",
                records,
                &[
                    ("δ_x", BLUE, LineStyle::Solid, |r| r.tilt().x),
                    ("δ_x estimate", BLUE, LineStyle::dashed_dense(), |r| {
                        r.tilt_hat().x
                    }),
                    ("δ_y", ORANGE, LineStyle::Solid, |r| r.tilt().y),
                    ("δ_y estimate", ORANGE, LineStyle::dashed_dense(), |r| {
                        r.tilt_hat().y
                    }),
                ],
                |_| {},
            );
        });
        ui.allocate_ui(cell, |ui| {
            time_plot(
                ui,
                "surface",
                "S [m/s], V₂",
                records,
                &[
                    ("S_x", BLUE, LineStyle::Solid, |r| r.surface.x),
                    ("S_y", ORANGE, LineStyle::Solid, |r| r.surface.y),
                    ("V₂ = ½ SᵀζS", GREEN, LineStyle::dashed_dense(), |r| {
                        r.lyapunov
                    }),
                ],
                |_| {},
            );
        });
    });
}
