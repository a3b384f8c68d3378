//! The runs' views at the view time: the full layout (3D view, XY plot, four time plots),
//! the phase portraits, or chosen views (an embed's, a lesson step's) in a grid.

pub mod decimate;
pub mod describe;
pub mod plots;
pub(super) mod status;
pub mod steering;
pub(super) mod timeline;
pub mod view3d;
pub(super) mod windows;

use crate::app::session::{self, MAX_VARIANTS, Session};
use crate::app::slots;
use crate::app::view_ids::View;
use plots::PlotData;
use view3d::View3d;

/// How the views are laid out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Layout<'a> {
    /// The Live tab: 3D view and XY plot above four time plots.
    Full,
    /// The Live tab while a clip records the 3D view: the 3D view alone, in its place.
    Recording,
    /// The phase portraits.
    Phase,
    /// Chosen views in a grid (an embed's, a lesson step's).
    Grid(&'a [View]),
}

/// The 3D view's first scene drawn ahead of the first frame ([`View3d::warm_up`]).
pub fn warm_up(session: &Session, view3d: &mut View3d, dark: bool) {
    let runs = session.runs();
    let (main, others) = shown(session, &runs);
    view3d.warm_up(main, &others, dark);
}

/// The edited run and the other `runs`, at the view time, for the 3D view.
fn shown<'a>(
    session: &'a Session,
    runs: &[&'a session::Run],
) -> (view3d::Shown<'a>, Vec<view3d::Shown<'a>>) {
    let at = |run: &'a session::Run| view3d::Shown {
        sim: run.simulation(),
        run: run.id(),
        slot: run.slot,
        at: session.shown_index(run),
    };
    let active = session.active();
    let others = runs.iter().filter(|r| r.slot != active.slot);
    (at(active), others.map(|r| at(r)).collect())
}

/// The data table window of the edited run, while open ([`plots::table_window`]), at the
/// view time; drawn over the panels, as the other windows are.
pub fn table_window(ctx: &egui::Context, session: &Session, plot_data: &[PlotData]) {
    let active = session.active();
    let Some(data) = plot_data.get(active.slot) else {
        return;
    };
    let trace = plots::Trace {
        data,
        label: slots::slot_name(active.slot),
        colour: slots::COLOURS[active.slot],
        primary: true,
        at: session.shown_index(active),
        line: slots::LINE_STYLES[active.slot],
    };
    plots::table_window(ctx, &trace, active.simulation().scenario().motor.enabled);
}

/// Every shown run's views at the view time, laid out as `layout` says; what was drawn on
/// the XY plot.
pub fn runs_ui(
    ui: &mut egui::Ui,
    session: &Session,
    plot_data: &mut [PlotData; MAX_VARIANTS],
    view3d: &mut View3d,
    layout: Layout<'_>,
    timing: bool,
) -> Option<plots::Stroke> {
    let runs = session.runs();
    for run in &runs {
        plot_data[run.slot].sync(run.simulation(), run.id());
    }
    let active = session.active().slot;
    let traces: Vec<plots::Trace<'_>> = runs
        .iter()
        .map(|run| plots::Trace {
            data: &plot_data[run.slot],
            label: slots::slot_name(run.slot),
            colour: slots::COLOURS[run.slot],
            primary: run.slot == active,
            at: session.shown_index(run),
            line: slots::LINE_STYLES[run.slot],
        })
        .collect();
    let sim = session.simulation();
    if layout == Layout::Phase {
        plots::phase_ui(ui, sim, &traces);
        return None;
    }
    let marks = plots::Marks {
        cursor_secs: (!session.is_live()).then(|| session.view_time()),
        cursor_colour: ui.visuals().strong_text_color(),
        events: timeline::plot_marks(session.events(), session.latest_time()),
        duration_secs: sim.scenario().duration_secs,
    };
    let (main, others) = shown(session, &runs);
    let Layout::Grid(views) = layout else {
        let paused = layout == Layout::Recording;
        return plots::plots_ui(ui, sim, (&traces, &marks), paused, |ui| {
            view3d.view3d_ui(ui, main, &others, timing);
        });
    };
    // As many columns as keep the cells about as wide as they are high.
    let n = views.len().max(1);
    let full = ui.available_size();
    let columns = ((n as f32 * full.x / full.y.max(1.0)).sqrt().round() as usize).clamp(1, n);
    let rows = n.div_ceil(columns);
    let cell = egui::vec2(
        (full.x / columns as f32 - 4.0).max(40.0),
        (full.y / rows as f32 - 4.0).max(40.0),
    );
    let mut stroke = None;
    for row in views.chunks(columns) {
        ui.horizontal(|ui| {
            for view in row {
                ui.allocate_ui(cell, |ui| match view {
                    View::View3d => view3d.view3d_ui(ui, main, &others, timing),
                    View::Xy => stroke = plots::xy_plot(ui, &traces),
                    View::Time(plot) => {
                        plots::time_plot_ui(ui, *plot, sim, (&traces, &marks));
                    }
                });
            }
        });
    }
    stroke
}
