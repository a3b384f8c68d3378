//! What the pictures show, in words for screen readers: the 3D view and each plot are named
//! images whose description carries the numbers a sighted user reads off them, made afresh
//! at most every [`REFRESH_SECS`] of wall time so that a reader is not flooded while playing.

use crate::sim::Simulation;
use crate::sim::record::StepRecord;

/// Least wall time between two descriptions of the same picture, s.
pub const REFRESH_SECS: f64 = 0.5;

/// Names `response` an image called `name`, described by `describe()` (called only when
/// the description is due and the accessibility tree is on).
pub fn image(
    ui: &egui::Ui,
    response: &egui::Response,
    name: &str,
    describe: impl FnOnce() -> String,
) {
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Image, true, name));
    let ctx = ui.ctx();
    let id = response.id.with("description");
    let now = ctx.input(|i| i.time);
    let cached: Option<(f64, String)> = ctx.data(|d| d.get_temp(id));
    let text = match cached {
        Some((at, text)) if now - at < REFRESH_SECS && now >= at => text,
        _ => {
            // Nothing to describe for when no screen reader reads the tree.
            if ctx.accesskit_node_builder(response.id, |_| ()).is_none() {
                return;
            }
            let text = describe();
            ctx.data_mut(|d| d.insert_temp(id, (now, text.clone())));
            text
        }
    };
    ctx.accesskit_node_builder(response.id, |node| node.set_description(text));
}

/// Millimetres with a sign, e.g. `−12.3 mm`.
fn mm(metres: f64) -> String {
    signed(metres * 1e3, 1, "mm")
}

/// `value` with `decimals` and `unit`, its minus a true minus sign.
fn signed(value: f64, decimals: usize, unit: &str) -> String {
    format!("{value:.decimals$} {unit}").replace('-', "−")
}

/// The 3D view at `record`: time, where the robot is against the desired point, the tracking
/// error, the tilts against their limit, the torques and the last event before it.
pub fn view3d(sim: &Simulation, record: &StepRecord) -> String {
    let p = record.position;
    let d = record.reference_pos;
    // Tilts within ±π: how far from hanging down, whichever turn the pendulum is on.
    let tilt = record.tilt().map(|a| {
        let wrapped = a.rem_euclid(std::f64::consts::TAU);
        if wrapped > std::f64::consts::PI {
            wrapped - std::f64::consts::TAU
        } else {
            wrapped
        }
    });
    let limit = sim.scenario().controller.torque_limit_nm;
    let mut text = format!(
        "t = {:.2} s. Robot at X {}, Y {}; desired point at X {}, Y {}; tracking error {}. \
         Pendulum tilt x {}, y {} (horizontal at ±1.571 rad). Torque x {}, y {} (limit {limit:.2} N·m).",
        record.t_secs,
        signed(p.x, 3, "m"),
        signed(p.y, 3, "m"),
        signed(d.x, 3, "m"),
        signed(d.y, 3, "m"),
        mm((p - d).norm()),
        signed(tilt.x, 3, "rad"),
        signed(tilt.y, 3, "rad"),
        signed(record.torque.x, 3, "N·m"),
        signed(record.torque.y, 3, "N·m"),
    );
    let events = &sim.monitor().events;
    let before = events.partition_point(|e| e.t_secs <= record.t_secs);
    let over = events[..before]
        .iter()
        .filter(|e| matches!(e.kind, crate::sim::record::EventKind::OverTop { .. }))
        .count();
    if over > 0 {
        text.push_str(&format!(
            " The pendulum has gone over the top {over} times."
        ));
    }
    match before.checked_sub(1).and_then(|i| events.get(i)) {
        Some(event) => text.push_str(&format!(" Last event: {}.", event.message())),
        None => text.push_str(" No event yet."),
    }
    text
}

/// One series of a plot: its name, its values and its unit.
pub struct Series<'a> {
    pub name: &'a str,
    pub values: &'a [f64],
}

/// A time plot whose series share `unit`: each series' value at step `at` and its least
/// and greatest over the run so far.
pub fn time_plot(title: &str, unit: &str, t: &[f64], at: usize, series: &[Series<'_>]) -> String {
    let Some(&t_at) = t.get(at) else {
        return format!("{title}: no data yet.");
    };
    let span = t.last().copied().unwrap_or(0.0);
    let mut text = format!("{title} from 0 to {span:.2} s. At t = {t_at:.2} s:");
    for s in series {
        let Some(&now) = s.values.get(at) else {
            continue;
        };
        let (lo, hi) = s
            .values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        text.push_str(&format!(
            " {}: {} (from {} to {});",
            s.name,
            value(now, unit),
            value(lo, unit),
            value(hi, unit)
        ));
    }
    text.pop();
    text.push('.');
    text
}

/// A plot axis' label `name [unit]` as its name and unit (no unit: empty).
pub fn split_label(label: &str) -> (&str, &str) {
    label
        .strip_suffix(']')
        .and_then(|l| l.rsplit_once(" ["))
        .unwrap_or((label, ""))
}

/// The least and greatest finite value of `values`, if any is finite.
fn span(values: &[f64]) -> Option<(f64, f64)> {
    values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(None, |s, v| match s {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The XY plot at step `at`: the path in words, where the robot and the desired point are,
/// the distance between them, and the box the robot's track spans so far.
pub fn xy_path(path: &str, track: [&[f64]; 2], desired: [&[f64]; 2], at: usize) -> String {
    let point = |c: [&[f64]; 2]| Some((*c[0].get(at)?, *c[1].get(at)?));
    let (Some((x, y)), Some((dx, dy))) = (point(track), point(desired)) else {
        return format!("The path in the XY plane: {path}. No data yet.");
    };
    let m = |v: f64| signed(v, 3, "m");
    let mut text = format!(
        "The path in the XY plane: {path}. The robot is at X {}, Y {}; the desired point at \
         X {}, Y {}, {} away.",
        m(x),
        m(y),
        m(dx),
        m(dy),
        mm((x - dx).hypot(y - dy))
    );
    if let (Some((x_lo, x_hi)), Some((y_lo, y_hi))) =
        (span(&track[0][..=at]), span(&track[1][..=at]))
    {
        text.push_str(&format!(
            " Its track so far spans X from {} to {} and Y from {} to {}.",
            m(x_lo),
            m(x_hi),
            m(y_lo),
            m(y_hi)
        ));
    }
    text
}

/// A phase portrait (one quantity against another, `labels` such as `e_x [m]`) at step `at`:
/// where the trajectory is, and the box it spans.
pub fn portrait(labels: [&str; 2], columns: [&[f64]; 2], at: usize) -> String {
    let [(x_name, x_unit), (y_name, y_unit)] = labels.map(split_label);
    let (Some(&x), Some(&y)) = (columns[0].get(at), columns[1].get(at)) else {
        return "No data yet.".into();
    };
    let mut text = format!(
        "Now {x_name} {}, {y_name} {}.",
        value(x, x_unit),
        value(y, y_unit)
    );
    if let (Some((x_lo, x_hi)), Some((y_lo, y_hi))) = (span(columns[0]), span(columns[1])) {
        text.push_str(&format!(
            " The trajectory spans {x_name} from {} to {} and {y_name} from {} to {}.",
            value(x_lo, x_unit),
            value(x_hi, x_unit),
            value(y_lo, y_unit),
            value(y_hi, y_unit)
        ));
    }
    text
}

/// The sweep's heatmap: its metric and axes, the best and worst cells, and how many runs
/// diverged or have no value.
pub fn heatmap(r: &crate::sim::batch::sweep::SweepResult) -> String {
    use crate::sim::batch::Digits;
    use crate::sim::error::format_value;
    let metric = r.spec.metric;
    let show = |v: f64| metric.show_value(v, Digits::Brief);
    let axis = |a: &crate::sim::batch::sweep::Axis| {
        format!(
            "{} ({} values from {} to {})",
            a.param,
            a.steps,
            format_value(a.min),
            format_value(a.max)
        )
    };
    let (x, y) = (&r.spec.x, &r.spec.y);
    let mut text = format!(
        "Heatmap of {} over {} across and {} up.",
        metric.facts().title,
        axis(x),
        axis(y)
    );
    let cell = |(ix, iy, v): (usize, usize, f64)| {
        format!(
            "{} at {} = {}, {} = {}",
            show(v),
            x.param,
            format_value(r.x_values[ix]),
            y.param,
            format_value(r.y_values[iy])
        )
    };
    if let (Some(best), Some(worst)) = (r.best(), r.worst()) {
        text.push_str(&format!(" Best {}; worst {}.", cell(best), cell(worst)));
    }
    let finished = r.outcomes.iter().filter(|o| o.is_some()).count();
    let diverged = (r.outcomes.iter().zip(&r.completed))
        .filter(|(o, done)| o.is_some() && !**done)
        .count();
    let none = r.values.iter().filter(|v| v.is_nan()).count();
    text.push_str(&format!(
        " {finished} of {} runs done, {diverged} diverged; {none} cells without a value.",
        r.values.len()
    ));
    text
}

/// The Monte Carlo histogram: its metric over the runs, the range, the fullest bin, and the
/// shares over the top and diverged.
pub fn histogram(
    r: &crate::sim::batch::montecarlo::MonteCarloResult,
    bins: &[crate::sim::batch::montecarlo::Bin],
) -> String {
    use crate::sim::batch::Digits;
    let metric = r.spec.metric;
    let show = |v: f64| metric.show_value(v, Digits::Brief);
    let mut text = format!(
        "Histogram of {} over {} runs.",
        metric.facts().title,
        r.runs.len()
    );
    if let (Some(first), Some(last)) = (bins.first(), bins.last()) {
        text.push_str(&format!(" From {} to {}.", show(first.lo), show(last.hi)));
    }
    if let Some(fullest) = bins.iter().max_by_key(|b| b.count) {
        text.push_str(&format!(
            " The fullest bin, {} runs, from {} to {}.",
            fullest.count,
            show(fullest.lo),
            show(fullest.hi)
        ));
    }
    text.push_str(&format!(
        " {:.1} % went over the top, {:.1} % diverged.",
        100.0 * r.share_over_top(),
        100.0 * r.share_diverged()
    ));
    text
}

/// `v` in `unit`, with four significant digits, in mm when `unit` is m.
fn value(v: f64, unit: &str) -> String {
    if !v.is_finite() {
        return "none".into();
    }
    if unit == "m" {
        return mm(v);
    }
    let decimals = if v.abs() >= 100.0 {
        1
    } else if v.abs() >= 1.0 {
        3
    } else {
        4
    };
    signed(v, decimals, unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_time_plot_says_each_series_now_and_its_range() {
        let t = [0.0, 0.5, 1.0];
        let ex = [0.010, -0.002, 0.004];
        let ey = [0.0, 0.001, f64::NAN];
        let text = time_plot(
            "path error",
            "m",
            &t,
            1,
            &[
                Series {
                    name: "e_x",
                    values: &ex,
                },
                Series {
                    name: "e_y",
                    values: &ey,
                },
            ],
        );
        assert_eq!(
            text,
            "path error from 0 to 1.00 s. At t = 0.50 s: e_x: −2.0 mm (from −2.0 mm to 10.0 mm); \
             e_y: 1.0 mm (from 0.0 mm to 1.0 mm)."
        );
        assert_eq!(time_plot("tilt", "rad", &[], 0, &[]), "tilt: no data yet.");
    }

    #[test]
    fn the_3d_view_says_where_the_robot_is_and_what_happened() {
        let preset = crate::sim::presets::preset("fig4-7-printed").expect("preset");
        let mut sim = Simulation::new(preset).expect("runs");
        while sim.time() < 0.2 {
            let _ = sim.step();
        }
        let record = sim.records().last().expect("a record");
        let text = view3d(&sim, record);
        assert!(text.starts_with("t = 0.20 s. Robot at X "), "{text}");
        assert!(text.contains("tracking error "), "{text}");
        assert!(
            text.contains("gone over the top"),
            "the printed design's pendulum went over: {text}"
        );
        assert!(
            !text.contains("tilt x 15"),
            "tilts are said within ±π: {text}"
        );
    }

    #[test]
    fn the_xy_plot_and_a_portrait_say_where_the_trace_is_and_what_it_spans() {
        let (x, y) = ([0.0, 0.5, 1.0], [0.0, -0.25, 0.1]);
        let (dx, dy) = ([0.0, 0.5, 1.0], [0.0, -0.2, 0.1]);
        let text = xy_path("a circle of radius 1 m", [&x, &y], [&dx, &dy], 1);
        assert_eq!(
            text,
            "The path in the XY plane: a circle of radius 1 m. The robot is at X 0.500 m, \
             Y −0.250 m; the desired point at X 0.500 m, Y −0.200 m, 50.0 mm away. Its track so \
             far spans X from 0.000 m to 0.500 m and Y from −0.250 m to 0.000 m."
        );
        assert!(xy_path("a line", [&[], &[]], [&[], &[]], 0).ends_with("No data yet."));
        let text = portrait(["e_x [m]", "ė_x [m/s]"], [&x, &y], 2);
        assert_eq!(
            text,
            "Now e_x 1000.0 mm, ė_x 0.1000 m/s. The trajectory spans e_x from 0.0 mm to 1000.0 mm \
             and ė_x from −0.2500 m/s to 0.1000 m/s."
        );
    }

    #[test]
    fn the_heatmap_and_the_histogram_say_their_best_worst_and_failures() {
        use crate::sim::batch::montecarlo::{MonteCarloResult, MonteCarloSpec};
        use crate::sim::batch::sweep::{Axis, SweepResult, SweepSpec};
        use crate::sim::batch::{Metric, run_one};
        let base = crate::sim::presets::preset("fig4-7-corrected").expect("preset");
        let axis = |param: &str, min, max| Axis {
            param: param.into(),
            min,
            max,
            steps: 2,
        };
        let spec = SweepSpec {
            version: crate::sim::batch::SPEC_VERSION,
            base: base.clone(),
            x: axis("controller.smc.lambda", 10.0, 50.0),
            y: axis("controller.smc.gamma", 4.0, 40.0),
            metric: Metric::PeakTorque,
            duration_secs: 1.0,
        };
        let cells = spec.cells().expect("cells");
        let outcomes = cells.iter().map(|(_, _, s)| Some(run_one(s))).collect();
        let result = SweepResult::new(spec, outcomes);
        let text = heatmap(&result);
        let head = format!(
            "Heatmap of {} over controller.smc.lambda (2 values from 10 to 50) across and \
             controller.smc.gamma (2 values from 4 to 40) up.",
            Metric::PeakTorque.facts().title
        );
        assert!(text.starts_with(&head), "{text}");
        let (bx, by, best) = result.best().expect("a best cell");
        let shown = Metric::PeakTorque.show_value(best, crate::sim::batch::Digits::Brief);
        assert!(text.contains(&format!(" Best {shown} at ")), "{text}");
        let at = format!(
            "controller.smc.lambda = {}, controller.smc.gamma = {}",
            crate::sim::error::format_value(result.x_values[bx]),
            crate::sim::error::format_value(result.y_values[by])
        );
        assert!(text.contains(&at), "{text}");
        assert!(
            text.ends_with("4 of 4 runs done, 0 diverged; 0 cells without a value."),
            "{text}"
        );

        let mc = MonteCarloSpec {
            version: crate::sim::batch::SPEC_VERSION,
            base,
            runs: 4,
            spread_percent: 5.0,
            random_noise_seeds: false,
            seed: 3,
            metric: Metric::PeakTorque,
            duration_secs: 1.0,
        };
        let jobs = mc.jobs().expect("jobs");
        let outcomes = jobs.iter().map(|s| Some(run_one(s))).collect();
        let result = MonteCarloResult::new(mc, &jobs, outcomes);
        let bins = result.histogram(3);
        let text = histogram(&result, &bins);
        assert!(text.starts_with("Histogram of "), "{text}");
        assert!(text.contains(" over 4 runs. From "), "{text}");
        assert!(text.contains("The fullest bin, "), "{text}");
        assert!(
            text.ends_with("0.0 % went over the top, 0.0 % diverged."),
            "{text}"
        );
    }
}
