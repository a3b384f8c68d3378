//! Embed mode: a chromeless Sphere Lab for an iframe (`#embed=1&preset=…&show=3d,xy`), and
//! its postMessage protocol with the host page.
//!
//! To the host: `sphere-lab:ready` (`preset`, `scenario`) once a scenario runs, again after
//! each load; `sphere-lab:size` (`width`, `height` in CSS pixels) when the frame's size
//! changes; `sphere-lab:error` (`message`) for each new error; `sphere-lab:time` (`t`,
//! `latest`, `playing`) at most four times a second while the time shown moves;
//! `sphere-lab:result` (`challenge`, its title; `passed`; `metrics`, each bound's metric name
//! and its worst value over the runs checked; `scenario`, the answer checked) after each check
//! of a challenge ([`crate::sim::challenge`]). From the
//! host: `sphere-lab:load` (`fragment`, a link fragment such as `preset=fig4-7-corrected`),
//! `sphere-lab:play`, `sphere-lab:pause`, and `sphere-lab:check` (check the challenge being
//! answered, as its *Check* button does).

use serde_json::json;
use web_time::Instant;

use crate::app::notices::{Level, Notices};
pub use crate::app::platform::host::HostCommand;
use crate::app::view_ids::View;

/// The `sphere-lab:result` message of a challenge's check: its title, whether it passed, each
/// bound's metric and worst value (null when not a number), and the scenario checked.
pub fn result_message(
    challenge: &str,
    answer: &crate::sim::Scenario,
    verdict: &crate::sim::challenge::Verdict,
) -> serde_json::Value {
    let metrics: serde_json::Map<String, serde_json::Value> = verdict
        .bounds
        .iter()
        .map(|b| (b.bound.metric.name().to_string(), json!(b.value)))
        .collect();
    json!({
        "type": "sphere-lab:result",
        "challenge": challenge,
        "passed": verdict.passed,
        "metrics": metrics,
        "scenario": answer,
    })
}

/// Most `sphere-lab:time` messages per second.
const TIME_MESSAGES_PER_SEC: f64 = 4.0;

/// Embed mode: the views a host page asked for, and what it was told.
pub struct Embed {
    /// The views shown, in a grid.
    pub views: Vec<View>,
    /// What the host was last told.
    pub host: HostLink,
}

impl Embed {
    /// Embed mode with `views`.
    pub fn new(views: Vec<View>) -> Self {
        Self {
            views,
            host: HostLink::default(),
        }
    }
}

/// What was last told to the host, so that each message goes once.
#[derive(Default)]
pub struct HostLink {
    ready_for: Option<u64>,
    /// How many notices had been pushed when the run was ready: only errors after it are
    /// this run's.
    notices_at_ready: u64,
    size: Option<[f32; 2]>,
    error: Option<String>,
    time: Option<(Instant, f64)>,
}

/// The state a frame reports.
pub struct Report<'a> {
    /// The edited run's number (a new one after each load).
    pub run: u64,
    /// Its preset, if one.
    pub preset: Option<&'a str>,
    /// Its scenario's name.
    pub scenario: &'a str,
    /// The frame's size, CSS pixels.
    pub size: [f32; 2],
    /// The run's own failure, if any.
    pub failure: Option<&'a str>,
    /// The notices: an error among those pushed since the run's `ready` is reported, and no
    /// earlier one (an earlier load's error is not pinned on this run).
    pub notices: &'a Notices,
    /// The time shown and the latest, s; whether playing.
    pub time: (f64, f64, bool),
}

impl HostLink {
    /// The messages this frame owes the host, as JSON values.
    pub fn messages(&mut self, r: &Report<'_>) -> Vec<serde_json::Value> {
        let mut out = Vec::new();
        if self.ready_for != Some(r.run) {
            self.ready_for = Some(r.run);
            self.notices_at_ready = r.notices.since(0).1;
            self.error = None;
            out.push(
                json!({"type": "sphere-lab:ready", "preset": r.preset, "scenario": r.scenario}),
            );
        }
        if self.size != Some(r.size) {
            self.size = Some(r.size);
            out.push(json!({"type": "sphere-lab:size", "width": r.size[0], "height": r.size[1]}));
        }
        let (new, _) = r.notices.since(self.notices_at_ready);
        let error = r.failure.or_else(|| {
            let last = new.iter().rev().find(|n| n.level == Level::Error);
            last.map(|n| n.text.as_str())
        });
        if error.is_some() && error != self.error.as_deref() {
            self.error = error.map(str::to_string);
            out.push(json!({"type": "sphere-lab:error", "message": error}));
        }
        let (t, latest, playing) = r.time;
        let due = self.time.is_none_or(|(at, last)| {
            last != t && at.elapsed().as_secs_f64() >= 1.0 / TIME_MESSAGES_PER_SEC
        });
        if due {
            self.time = Some((Instant::now(), t));
            out.push(
                json!({"type": "sphere-lab:time", "t": t, "latest": latest, "playing": playing}),
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_message_goes_once() {
        let mut link = HostLink::default();
        let mut notices = Notices::default();
        let kinds = |m: Vec<serde_json::Value>| -> Vec<String> {
            m.iter()
                .map(|v| v["type"].as_str().unwrap().to_string())
                .collect()
        };
        let mut messages = |run, failure, t, notices: &Notices| {
            kinds(link.messages(&Report {
                run,
                preset: Some("fig4-7-corrected"),
                scenario: "x",
                size: [320.0, 240.0],
                failure,
                notices,
                time: (t, t, true),
            }))
        };
        assert_eq!(
            messages(1, None, 0.0, &notices),
            ["sphere-lab:ready", "sphere-lab:size", "sphere-lab:time"]
        );
        assert!(
            messages(1, None, 0.01, &notices).is_empty(),
            "time at most 4/s"
        );
        assert_eq!(
            messages(1, Some("bad"), 0.0, &notices),
            ["sphere-lab:error"]
        );
        assert!(messages(1, Some("bad"), 0.0, &notices).is_empty());
        assert_eq!(
            messages(2, Some("bad"), 0.0, &notices),
            ["sphere-lab:ready", "sphere-lab:error"]
        );
        // An error said before this run's ready is not this run's.
        notices.push(Level::Error, "the earlier run diverged");
        assert!(messages(2, Some("bad"), 0.0, &notices).is_empty());
        assert_eq!(messages(3, None, 0.0, &notices), ["sphere-lab:ready"]);
        assert!(messages(3, None, 0.0, &notices).is_empty());
        notices.push(Level::Warning, "a warning is not an error");
        assert!(messages(3, None, 0.0, &notices).is_empty());
        notices.push(Level::Error, "Link not loaded: …");
        assert_eq!(messages(3, None, 0.0, &notices), ["sphere-lab:error"]);
    }
}
