//! The status bar: notices, the run's events, why the printed design fails, live metrics.

use egui::RichText;

use crate::app::notices::{Level, Notices};
use crate::app::session::Session;
use crate::sim::batch::{Digits, Metric};
use crate::sim::control::ZetaChoice;
use crate::sim::observer::ObserverKind;
use crate::sim::record::EventKind;

const WHY_PRINTED_FAILS: &str = "Why the printed design fails: the robot starts 0.5–2 m from the \
    reference, so eq. 52 asks for far more than 10 N·m and both torques saturate. The pendulum is \
    light (0.015 kg·m² about the shell centre), so 10 N·m throws it over the top within 0.1 s. With \
    the pendulum upright J = 0 and eq. 52 divides by it; and ζ = [[1, ½], [−1, ½]] is not symmetric, \
    so γζ⁻¹ drives one axis with the other's error — under saturation the wrong way. The Lyapunov \
    argument (eqs. 51–57) needs sym(ζ)γζ⁻¹ positive definite; for the printed gains it is not. \
    The printed observer (eq. 25) integrates the measured rates into the pendulum angles and \
    cannot see them at all. Corrected presets use ζ = I, a model-based observer, a soft start, a \
    J guard and an acceleration clip.";

/// The status bar: notices, events, why the printed design fails, live metrics. `narrow` (a
/// phone): the latest notice and event only, and the metrics folded into one line.
pub fn status_ui(ui: &mut egui::Ui, session: &mut Session, notices: &mut Notices, narrow: bool) {
    egui::Panel::top("status").show(ui, |ui| {
        let mut dismiss = None;
        let list = notices.list();
        let first = if narrow {
            list.len().saturating_sub(1)
        } else {
            0
        };
        for (i, n) in list.iter().enumerate().skip(first) {
            ui.horizontal(|ui| {
                let color = match n.level {
                    Level::Info => ui.visuals().text_color(),
                    Level::Warning => ui.visuals().warn_fg_color,
                    Level::Error => ui.visuals().error_fg_color,
                };
                if ui.small_button("×").clicked() {
                    dismiss = Some(i);
                }
                ui.colored_label(color, &n.text);
                if i > 0 && i == first {
                    ui.weak(format!("(+{i} earlier)"));
                }
            });
        }
        if let Some(i) = dismiss {
            notices.remove(i);
        }
        if let Some(t) = events_ui(ui, session, narrow) {
            session.set_playing(false);
            session.seek(t);
        }
        if narrow {
            // One line, opened for the rest (and why the run cannot work, if it cannot).
            let m = session.active().metrics();
            let mut brief: Vec<String> =
                [Metric::RmsError, Metric::PeakTorque, Metric::OverTopCount]
                    .iter()
                    .map(|metric| {
                        format!("{} {}", metric.facts().short, metric.show(m, Digits::Brief))
                    })
                    .collect();
            brief.extend(warning(session.simulation()).map(str::to_string));
            egui::CollapsingHeader::new(brief.join(" · "))
                .id_salt("metrics")
                .show(ui, |ui| {
                    metrics_ui(ui, session);
                    warnings_ui(ui, session, true);
                });
        } else {
            metrics_ui(ui, session);
            warnings_ui(ui, session, false);
        }
    });
}

/// The latest serious events (a click jumps to one: its time is returned), or the latest
/// safety measure; why the printed design fails.
fn events_ui(ui: &mut egui::Ui, session: &Session, narrow: bool) -> Option<f64> {
    let monitor = session.simulation().monitor();
    let serious = monitor.events.iter().filter(|e| {
        matches!(
            e.kind,
            EventKind::OverTop { .. }
                | EventKind::PastHorizontal { .. }
                | EventKind::JNearZero { .. }
                | EventKind::Diverged { .. }
        )
    });
    let latest: Vec<_> = serious
        .clone()
        .rev()
        .take(if narrow { 1 } else { 3 })
        .collect();
    let draft = session.draft();
    let printed = draft.controller.smc.zeta.choice == ZetaChoice::Printed
        || draft.observer.kind == ObserverKind::PaperLiteral;
    if latest.is_empty() && !printed {
        let safety = monitor.events.iter().rev().find(|e| {
            matches!(
                e.kind,
                EventKind::AccelClip { .. } | EventKind::JGuard { .. }
            )
        });
        let e = safety?;
        let clicked = ui
            .link(RichText::new(format!("safety: {}", e.message())).weak())
            .on_hover_text("Show this instant (paused)")
            .clicked();
        return clicked.then_some(e.t_secs);
    }
    let mut jump = None;
    let row = |ui: &mut egui::Ui| {
        if narrow {
            // One line on a phone: the latest event cut to the width (read whole by screen
            // readers, and at its instant when clicked).
            ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Truncate);
        }
        let total = monitor.events.len() + monitor.dropped;
        ui.colored_label(ui.visuals().warn_fg_color, format!("{total} events:"));
        for e in latest {
            let text = RichText::new(e.message()).color(ui.visuals().warn_fg_color);
            if ui
                .link(text)
                .on_hover_text("Show this instant (paused)")
                .clicked()
            {
                jump = Some(e.t_secs);
            }
        }
    };
    if narrow {
        ui.horizontal(row);
    } else {
        ui.horizontal_wrapped(row);
    }
    if printed {
        let title = if narrow {
            "The printed design: why it fails"
        } else {
            "This is the paper's design as printed — why it fails"
        };
        egui::CollapsingHeader::new(RichText::new(title).color(ui.visuals().warn_fg_color))
            .id_salt("why")
            .show(ui, |ui| ui.label(WHY_PRINTED_FAILS));
    }
    jump
}

/// The metrics the status bar shows, in its order (the path RMS only with a governor, where
/// it differs from the RMS error).
const STATUS_METRICS: [Metric; 10] = [
    Metric::RmsError,
    Metric::MaxError,
    Metric::PathRmsError,
    Metric::SettlingTime,
    Metric::PeakTorque,
    Metric::SaturationShare,
    Metric::TorqueEnergy,
    Metric::TiltEstimateRms,
    Metric::OverTopCount,
    Metric::MaxTilt,
];

fn metrics_ui(ui: &mut egui::Ui, session: &Session) {
    let m = session.active().metrics();
    let sim = session.simulation();
    ui.horizontal_wrapped(|ui| {
        let item = |ui: &mut egui::Ui, name: &str, value: String, tip: &str| {
            // Name and value in one label that does not break: a narrow bar wraps between
            // items, never inside one.
            let style = ui.style();
            let format = |text_style: egui::TextStyle, color| egui::TextFormat {
                font_id: text_style.resolve(style),
                color,
                valign: egui::Align::Center,
                ..egui::TextFormat::default()
            };
            let mut job = egui::text::LayoutJob::default();
            let visuals = ui.visuals();
            job.append(
                name,
                0.0,
                format(egui::TextStyle::Body, visuals.weak_text_color()),
            );
            job.append(
                &value,
                style.spacing.item_spacing.x,
                format(egui::TextStyle::Monospace, visuals.text_color()),
            );
            ui.add(egui::Label::new(job).extend()).on_hover_text(tip);
            ui.separator();
        };
        let governed = sim.governor().is_some();
        for metric in STATUS_METRICS {
            if metric == Metric::PathRmsError && !governed {
                continue;
            }
            let facts = metric.facts();
            let tip = if facts.windowed {
                format!(
                    "{} ({:.1}–{:.1} s)",
                    facts.meaning, m.window_secs[0], m.window_secs[1]
                )
            } else {
                facts.meaning.to_string()
            };
            item(ui, facts.short, metric.show(m, Digits::Brief), &tip);
        }
        if let Some(g) = sim.governor() {
            item(
                ui,
                "governor",
                format!(
                    "{:.0} % speed, {:.0} % of the path, {:.2} s behind",
                    100.0 * g.rate(),
                    100.0 * m.progress_share,
                    m.progress_lag_secs
                ),
                "The speed governor's rate, the share of the clock's path covered so far, and \
                 how far the desired point is behind the clock",
            );
        }
    });
}

/// What keeps the run from working as asked, in a word: a limitation of the design, or a
/// clock that asks more than the robot can give.
fn warning(sim: &crate::sim::Simulation) -> Option<&'static str> {
    if !sim.limitations().is_empty() {
        Some("cannot work")
    } else if sim.feasibility().feasible() {
        None
    } else if sim.governor().is_some() {
        Some("governed: the clock asks too much")
    } else {
        Some("not feasible on the clock")
    }
}

/// [`warning`] with its reasons: on hover, or (`spelled`, a phone with no hover) written out.
fn warnings_ui(ui: &mut egui::Ui, session: &Session, spelled: bool) {
    let sim = session.simulation();
    if warning(sim).is_none() {
        return;
    }
    let say = |ui: &mut egui::Ui, colour: egui::Color32, text: &str, why: String| {
        if spelled {
            ui.colored_label(colour, format!("{text}: {why}"));
        } else {
            ui.colored_label(colour, text).on_hover_text(why);
        }
    };
    ui.horizontal_wrapped(|ui| {
        let (error, warn) = (ui.visuals().error_fg_color, ui.visuals().warn_fg_color);
        for l in sim.limitations() {
            say(
                ui,
                error,
                "cannot work",
                format!("{} ({})", l.reason, l.field),
            );
        }
        let f = sim.feasibility();
        if f.feasible() {
            // Nothing to say.
        } else if sim.governor().is_some() {
            let weak = ui.visuals().weak_text_color();
            say(ui, weak, "governed: the clock asks too much", f.summary());
        } else {
            say(ui, warn, "not feasible on the clock", f.summary());
        }
    });
}
