//! Challenges: a teacher's task on a scenario. A challenge locks every field of its scenario
//! but those it allows, and sets a goal: bounds on metrics of the run, or of every run of a
//! seeded Monte Carlo of plant spreads. A student's answer is checked deterministically on the
//! challenge's own scenario with only the allowed fields taken from the student's
//! ([`Challenge::answer`]), so no panel, pasted scenario or crafted link can change a locked
//! field of what is checked.

use std::sync::atomic::{AtomicBool, AtomicUsize};

use serde::{Deserialize, Serialize};

use crate::batch::montecarlo::{MAX_SPREAD_PERCENT, MonteCarloSpec};
use crate::batch::{Digits, Format, Metric, RunOutcome, SPEC_VERSION, run_all};
use crate::error::{SimError, format_value};
use crate::scenario::Scenario;

/// Format version of challenge documents.
pub const CHALLENGE_VERSION: u32 = 1;
/// Most fields a challenge may allow.
pub const MAX_ALLOWED: usize = 128;
/// Most bounds of a goal.
pub const MAX_BOUNDS: usize = 8;
/// Most runs of a challenge's Monte Carlo (a check should take seconds).
pub const MAX_CHECK_RUNS: u32 = 64;
/// Largest challenge document, bytes (its scenario's limit and room for the rest).
pub const MAX_CHALLENGE_BYTES: usize = crate::scenario::MAX_SCENARIO_BYTES + 16 * 1024;

/// A task: a scenario with most of it locked, and a goal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Challenge {
    /// Format version, [`CHALLENGE_VERSION`].
    pub version: u32,
    /// Title, 1–80 characters.
    pub title: String,
    /// What to do, up to 2000 characters.
    #[serde(default)]
    pub text: String,
    /// The scenario the student starts from and the check runs.
    pub scenario: Scenario,
    /// The fields the student may change, as paths into the scenario (`controller.smc.k[0]`;
    /// a path allows everything under it, `controller.smc.zeta` its choice and values).
    pub allowed: Vec<String>,
    /// What the answer must reach.
    pub goal: Goal,
}

/// What an answer must reach: every bound, on the run or on every run of a Monte Carlo.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// Each metric at most its limit (at least, for a metric where higher is better).
    pub bounds: Vec<Bound>,
    /// Judge every run of a seeded Monte Carlo of plant spreads instead of the one run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub monte_carlo: Option<GoalMonteCarlo>,
}

/// A bound on one metric.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// The metric.
    pub metric: Metric,
    /// Its limit, in the metric's unit: at most (at least where higher is better).
    pub limit: f64,
}

/// The Monte Carlo a goal judges over.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalMonteCarlo {
    /// Runs, 1–[`MAX_CHECK_RUNS`].
    pub runs: u32,
    /// Half-width of each plant parameter's spread, %.
    pub spread_percent: f64,
    /// Seed of the draws.
    #[serde(default)]
    pub seed: u64,
}

impl Bound {
    /// Whether `value` meets the bound (a value that is not a number never does).
    pub fn met_by(&self, value: f64) -> bool {
        if self.metric.higher_is_better() {
            value >= self.limit
        } else {
            value <= self.limit
        }
    }

    /// "path RMS error ≤ 0.01 m".
    pub fn describe(&self) -> String {
        let sign = if self.metric.higher_is_better() {
            "≥"
        } else {
            "≤"
        };
        let facts = self.metric.facts();
        let limit = match facts.format {
            Format::Percent => format!("{} %", format_value(100.0 * self.limit)),
            _ if facts.unit.is_empty() => format_value(self.limit),
            _ => format!("{} {}", format_value(self.limit), facts.unit),
        };
        format!("{} {sign} {limit}", facts.title)
    }
}

/// One bound's result: the worst value over the runs checked.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BoundResult {
    /// The bound.
    pub bound: Bound,
    /// The worst value over the runs (NaN when a run gave none).
    pub value: f64,
    /// Whether every run met it.
    pub met: bool,
}

/// The outcome of a check.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// Every bound met on every run, and every run completed.
    pub passed: bool,
    /// Per bound, in the goal's order.
    pub bounds: Vec<BoundResult>,
    /// Runs checked, and how many of them diverged.
    pub runs: u32,
    /// Runs that diverged (a diverged run fails the goal).
    pub diverged: u32,
}

impl Verdict {
    /// "passed: path RMS error 3.1e-3 m ≤ 0.01 m; …" in one line.
    pub fn summary(&self) -> String {
        let head = if self.passed { "passed" } else { "not yet" };
        let parts: Vec<String> = self
            .bounds
            .iter()
            .map(|b| {
                let met = if b.met { "met" } else { "missed" };
                let worst = b.bound.metric.show_value(b.value, Digits::Brief);
                format!("{} {met} (worst {worst})", b.bound.describe())
            })
            .collect();
        let runs = match (self.runs, self.diverged) {
            (1, 0) => String::new(),
            (1, _) => " — the run diverged".to_string(),
            (n, 0) => format!(" — over {n} runs"),
            (n, d) => format!(" — over {n} runs, {d} diverged"),
        };
        format!("{head}: {}{runs}", parts.join("; "))
    }
}

/// `controller.smc.k[0]` as the JSON pointer `/controller/smc/k/0`; `None` when it is not
/// a path of names and indices.
fn pointer(path: &str) -> Option<String> {
    let mut out = String::new();
    for segment in path.split('.') {
        let (name, indices) = match segment.split_once('[') {
            None => (segment, None),
            Some((name, rest)) => (name, Some(rest)),
        };
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return None;
        }
        out.push('/');
        out.push_str(name);
        let Some(indices) = indices else { continue };
        if !indices.ends_with(']') {
            return None;
        }
        for index in format!("[{indices}").split_terminator(']') {
            let digits = index.strip_prefix('[')?;
            if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit()) {
                return None;
            }
            out.push('/');
            out.push_str(digits);
        }
    }
    Some(out)
}

/// An answer document as the check reads it ([`Challenge::answer_document`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Answer {
    /// What is checked.
    pub scenario: Scenario,
    /// The document's fields that the challenge locks and that differ from the challenge's
    /// values (ignored), as paths.
    pub ignored: Vec<String>,
}

/// `value` merged into `slot`: objects field by field, anything else replaced.
fn merge(slot: &mut serde_json::Value, value: &serde_json::Value) {
    match (slot, value) {
        (serde_json::Value::Object(slot), serde_json::Value::Object(value)) => {
            for (name, v) in value {
                match slot.get_mut(name) {
                    Some(s) => merge(s, v),
                    None => {
                        slot.insert(name.clone(), v.clone());
                    }
                }
            }
        }
        (slot, value) => *slot = value.clone(),
    }
}

/// The path of the first field of `value` that the scenario's `shape` has no room for.
fn unknown_field(
    value: &serde_json::Value,
    shape: &serde_json::Value,
    path: String,
) -> Option<String> {
    let (serde_json::Value::Object(given), serde_json::Value::Object(fields)) = (value, shape)
    else {
        return None;
    };
    given.iter().find_map(|(name, v)| {
        let at = if path.is_empty() {
            name.clone()
        } else {
            format!("{path}.{name}")
        };
        match fields.get(name) {
            None => Some(at),
            Some(shape) => unknown_field(v, shape, at),
        }
    })
}

/// The paths of the leaves of `theirs` (arrays count as leaves) whose value did not make it
/// into `checked`.
fn ignored_leaves(
    theirs: &serde_json::Value,
    checked: &serde_json::Value,
    path: String,
    out: &mut Vec<String>,
) {
    match theirs {
        serde_json::Value::Object(fields) => {
            for (name, v) in fields {
                let at = if path.is_empty() {
                    name.clone()
                } else {
                    format!("{path}.{name}")
                };
                let inner = checked.get(name).unwrap_or(&serde_json::Value::Null);
                ignored_leaves(v, inner, at, out);
            }
        }
        leaf if !same(leaf, checked) => out.push(path),
        _ => {}
    }
}

/// Whether two leaves hold the same value (`20` and `20.0` do).
fn same(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(a), Some(b)) => a == b,
        _ => a == b,
    }
}

impl Challenge {
    /// Parses and validates a challenge document.
    pub fn from_json(text: &str) -> Result<Self, SimError> {
        let shape = serde_json::json!({ "scenario": Scenario::shape(), "goal": {} });
        let challenge: Self =
            crate::document::parse(text, "challenge", MAX_CHALLENGE_BYTES, &shape)?;
        challenge.validate()?;
        Ok(challenge)
    }

    /// The challenge as JSON, as [`Challenge::from_json`] reads it.
    pub fn to_json(&self) -> String {
        // Pretty like a scenario's JSON: the scenario inside is written by the same code.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks every part; errors name the field (`challenge.allowed[2]`, …).
    pub fn validate(&self) -> Result<(), SimError> {
        if self.version != CHALLENGE_VERSION {
            return Err(SimError::UnsupportedVersion {
                document: "challenge",
                found: self.version,
                supported: CHALLENGE_VERSION,
            });
        }
        let chars = self.title.chars().count();
        if !(1..=80).contains(&chars) {
            return Err(SimError::invalid(
                "challenge.title",
                format!("{chars} characters"),
                "1 to 80 characters",
            ));
        }
        if self.title.chars().any(char::is_control) {
            return Err(SimError::invalid(
                "challenge.title",
                format!("{:?}", self.title.chars().take(80).collect::<String>()),
                "text without control characters (no escapes, tabs or line breaks)",
            ));
        }
        if self.text.chars().any(|c| c.is_control() && c != '\n') {
            return Err(SimError::invalid(
                "challenge.text",
                "a control character",
                "text without control characters other than line breaks",
            ));
        }
        let chars = self.text.chars().count();
        if chars > 2000 {
            return Err(SimError::invalid(
                "challenge.text",
                format!("{chars} characters"),
                "at most 2000 characters",
            ));
        }
        self.scenario.validate()?;
        if self.allowed.len() > MAX_ALLOWED {
            return Err(SimError::invalid(
                "challenge.allowed",
                format!("{} fields", self.allowed.len()),
                format!("at most {MAX_ALLOWED} fields"),
            ));
        }
        let document = serde_json::to_value(&self.scenario).unwrap_or_default();
        for (i, path) in self.allowed.iter().enumerate() {
            let found = pointer(path).and_then(|p| document.pointer(&p).map(|_| ()));
            if found.is_none() {
                return Err(SimError::invalid(
                    format!("challenge.allowed[{i}]"),
                    path.chars().take(80).collect::<String>(),
                    "a field of the challenge's scenario, e.g. controller.smc.k[0]",
                ));
            }
        }
        let bounds = &self.goal.bounds;
        if !(1..=MAX_BOUNDS).contains(&bounds.len()) {
            return Err(SimError::invalid(
                "challenge.goal.bounds",
                format!("{} bounds", bounds.len()),
                format!("1 to {MAX_BOUNDS} bounds"),
            ));
        }
        for (i, b) in bounds.iter().enumerate() {
            if !b.limit.is_finite() {
                return Err(SimError::invalid(
                    format!("challenge.goal.bounds[{i}].limit"),
                    b.limit,
                    "a finite number",
                ));
            }
        }
        if let Some(mc) = &self.goal.monte_carlo {
            if !(1..=MAX_CHECK_RUNS).contains(&mc.runs) {
                return Err(SimError::invalid(
                    "challenge.goal.monte_carlo.runs",
                    mc.runs,
                    format!("1 to {MAX_CHECK_RUNS} runs"),
                ));
            }
            if !(mc.spread_percent.is_finite()
                && (0.0..=MAX_SPREAD_PERCENT).contains(&mc.spread_percent))
            {
                return Err(SimError::invalid(
                    "challenge.goal.monte_carlo.spread_percent",
                    mc.spread_percent,
                    format!("0 to {MAX_SPREAD_PERCENT} %"),
                ));
            }
        }
        Ok(())
    }

    /// Whether the field at `path` (a panel field's path, `controller.smc.k[0]`) may be
    /// changed: it or a path above it is allowed.
    pub fn allows(&self, path: &str) -> bool {
        self.allowed.iter().any(|a| {
            path == a
                || path
                    .strip_prefix(a.as_str())
                    .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
        })
    }

    /// What is checked for the student's scenario `student`: the challenge's scenario with the
    /// allowed fields taken from the student's, validated (an error names the field).
    pub fn answer(&self, student: &Scenario) -> Result<Scenario, SimError> {
        let mut base = serde_json::to_value(&self.scenario).unwrap_or_default();
        let theirs = serde_json::to_value(student).unwrap_or_default();
        for path in &self.allowed {
            let Some(p) = pointer(path) else { continue };
            if let (Some(value), Some(slot)) = (theirs.pointer(&p), base.pointer_mut(&p)) {
                *slot = value.clone();
            }
        }
        // Read back as any scenario document is (which validates it).
        Scenario::from_json(&base.to_string())
    }

    /// What is checked for the answer document `text` (a scenario file, all of it or only
    /// the fields the student changed): the challenge's scenario with each allowed field the
    /// document gives merged in, everything else kept as the challenge has it. So an answer
    /// that leaves a field out leaves it as the challenge set it, and a locked field it gives
    /// is ignored, whatever its value. The document is read as a scenario is (size, one
    /// object, its version, no unknown field); the result is validated with the field named.
    pub fn answer_document(&self, text: &str) -> Result<Answer, SimError> {
        use crate::scenario::{MAX_SCENARIO_BYTES, SCENARIO_VERSION};
        let document = "answer";
        if text.len() > MAX_SCENARIO_BYTES {
            return Err(SimError::InputTooLarge {
                document,
                bytes: text.len(),
                limit: MAX_SCENARIO_BYTES,
            });
        }
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let theirs: serde_json::Value = serde_json::from_str(text).map_err(|e| SimError::Json {
            document,
            path: String::new(),
            message: crate::document::value_error(text, &e),
        })?;
        let Some(object) = theirs.as_object() else {
            return Err(SimError::Json {
                document,
                path: String::new(),
                message: "expected a JSON object { … } of the scenario's fields".into(),
            });
        };
        match object.get("version").map(|v| v.as_u64()) {
            None => {
                return Err(SimError::MissingField {
                    document,
                    field: "version",
                });
            }
            Some(Some(v)) if v == u64::from(SCENARIO_VERSION) => {}
            Some(found) => {
                return Err(SimError::UnsupportedVersion {
                    document,
                    found: found
                        .and_then(|v| u32::try_from(v).ok())
                        .unwrap_or(u32::MAX),
                    supported: SCENARIO_VERSION,
                });
            }
        }
        if let Some(path) = unknown_field(&theirs, &Scenario::shape(), String::new()) {
            return Err(SimError::Json {
                document,
                path,
                message: "no scenario has this field".into(),
            });
        }
        let mut base = serde_json::to_value(&self.scenario).unwrap_or_default();
        for path in &self.allowed {
            let Some(p) = pointer(path) else { continue };
            if let (Some(value), Some(slot)) = (theirs.pointer(&p), base.pointer_mut(&p)) {
                merge(slot, value);
            }
        }
        let mut ignored = Vec::new();
        ignored_leaves(&theirs, &base, String::new(), &mut ignored);
        ignored.retain(|path| path != "version" && path != "name");
        Ok(Answer {
            scenario: Scenario::from_json(&base.to_string())?,
            ignored,
        })
    }

    /// The runs a check of `answer` makes: the answer itself, or the Monte Carlo's draws.
    pub fn runs(&self, answer: &Scenario) -> Result<Vec<Scenario>, SimError> {
        match &self.goal.monte_carlo {
            None => Ok(vec![answer.clone()]),
            Some(mc) => MonteCarloSpec {
                version: SPEC_VERSION,
                base: answer.clone(),
                runs: mc.runs,
                spread_percent: mc.spread_percent,
                random_noise_seeds: false,
                seed: mc.seed,
                metric: Metric::default(),
                duration_secs: answer.duration_secs,
            }
            .jobs(),
        }
    }

    /// The verdict on the outcomes of [`Self::runs`] (`None`: a run that did not start).
    pub fn judge(&self, outcomes: &[Option<RunOutcome>]) -> Verdict {
        let diverged = outcomes
            .iter()
            .filter(|o| o.as_ref().is_none_or(|o| o.error.is_some()))
            .count() as u32;
        let bounds: Vec<BoundResult> = self
            .goal
            .bounds
            .iter()
            .map(|&bound| {
                let values: Vec<f64> = outcomes
                    .iter()
                    .map(|o| o.as_ref().map_or(f64::NAN, |o| bound.metric.of(&o.metrics)))
                    .collect();
                let met = values.iter().all(|&v| bound.met_by(v));
                // The value farthest on the wrong side; NaN when any run gave none.
                let value = if values.is_empty() || values.iter().any(|v| v.is_nan()) {
                    f64::NAN
                } else if bound.metric.higher_is_better() {
                    values.iter().copied().fold(f64::INFINITY, f64::min)
                } else {
                    values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                };
                BoundResult { bound, value, met }
            })
            .collect();
        Verdict {
            passed: diverged == 0 && bounds.iter().all(|b| b.met),
            bounds,
            runs: outcomes.len() as u32,
            diverged,
        }
    }

    /// Checks `student`'s answer on `threads` threads: [`Self::answer`], [`Self::runs`],
    /// [`Self::judge`].
    pub fn check(&self, student: &Scenario, threads: usize) -> Result<Verdict, SimError> {
        let runs = self.runs(&self.answer(student)?)?;
        let outcomes = run_all(
            &runs,
            threads,
            &AtomicBool::new(false),
            &AtomicUsize::new(0),
        );
        Ok(self.judge(&outcomes))
    }
}

/// A challenge that ships with Sphere Lab: a name for links and menus, and how it is made.
pub struct ShippedChallenge {
    /// Its name (`#challenge=settle-in-3-s` opens it).
    pub name: &'static str,
    build: fn() -> Challenge,
}

impl ShippedChallenge {
    /// The challenge.
    pub fn challenge(&self) -> Challenge {
        (self.build)()
    }
}

/// The challenges that ship, in the order the menu lists them.
pub const SHIPPED: [ShippedChallenge; 3] = [
    ShippedChallenge {
        name: "settle-in-3-s",
        build: settle_in_3_s,
    },
    ShippedChallenge {
        name: "upright-on-the-eight",
        build: upright_on_the_eight,
    },
    ShippedChallenge {
        name: "fix-zeta",
        build: fix_zeta,
    },
];

/// The shipped challenge called `name`.
pub fn shipped(name: &str) -> Result<Challenge, SimError> {
    SHIPPED
        .iter()
        .find(|c| c.name == name)
        .map(ShippedChallenge::challenge)
        .ok_or_else(|| {
            SimError::invalid(
                "challenge",
                name.chars().take(64).collect::<String>(),
                format!(
                    "one of {}",
                    SHIPPED
                        .iter()
                        .map(|c| c.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })
}

fn preset(name: &str) -> Scenario {
    crate::presets::preset(name).unwrap_or_default()
}

fn bound(metric: Metric, limit: f64) -> Bound {
    Bound { metric, limit }
}

/// The corrected eq. 52 of figs. 4–7 settles in about 4.4 s, most of it the 5 s soft start.
fn settle_in_3_s() -> Challenge {
    Challenge {
        version: CHALLENGE_VERSION,
        title: "Settle the figs. 4–7 start within 3 s".into(),
        text: "The corrected design of figs. 4–7 joins the circle in about 4.4 s. Make the path \
               error settle below 1 cm within 3 s, without the pendulum passing 1.2 rad. You \
               may change the sliding-mode gains, the safety limits and the soft start."
            .into(),
        scenario: preset("fig4-7-corrected"),
        allowed: vec![
            "controller.smc".into(),
            "controller.safety".into(),
            "reference.soft_start_secs".into(),
        ],
        goal: Goal {
            bounds: vec![
                bound(Metric::SettlingTime, 3.0),
                bound(Metric::MaxTilt, 1.2),
                bound(Metric::OverTopCount, 0.0),
            ],
            monte_carlo: None,
        },
    }
}

/// The robust figure-eight made greedy: it asks for 90 % of the capacity at a 1 rad limit.
fn upright_on_the_eight() -> Challenge {
    let mut scenario = preset("robust-figure-eight");
    scenario.reference.governor.accel_share = 0.9;
    scenario.max_tilt_rad = 1.0;
    Challenge {
        version: CHALLENGE_VERSION,
        title: "Upright on the figure-eight, whatever the robot".into(),
        text: "This robust design asks for 90 % of what the robot holds at a 1 rad tilt limit, \
               and robots 25 % off the nominal one throw the pendulum over the top. Keep every \
               pendulum down in a Monte Carlo of 24 robots within ±25 %, while still covering at \
               least half of the path on the clock. You may change the tilt limit, the speed \
               governor and the tilt cascade's gains."
            .into(),
        scenario,
        allowed: vec![
            "max_tilt_rad".into(),
            "reference.governor".into(),
            "controller.cascade".into(),
        ],
        goal: Goal {
            bounds: vec![
                bound(Metric::OverTopCount, 0.0),
                bound(Metric::ProgressShare, 0.5),
            ],
            monte_carlo: Some(GoalMonteCarlo {
                runs: 24,
                spread_percent: 25.0,
                seed: 1,
            }),
        },
    }
}

/// The printed design diverges within seconds (`docs/errata.md` §3: the printed ζ cross-couples
/// the axes).
fn fix_zeta() -> Challenge {
    Challenge {
        version: CHALLENGE_VERSION,
        title: "Beat the printed design's divergence with ζ alone".into(),
        text: "The paper's design as printed diverges about 2 s into figs. 4–7. Change only the \
               sliding-surface matrix ζ so that the run lasts its 20 s and stays, in RMS, within \
               3 m of the desired point. (The pendulum will still go over the top: the paper's \
               observer cannot see it. That is the next lesson.)"
            .into(),
        scenario: preset("fig4-7-printed"),
        allowed: vec!["controller.smc.zeta".into()],
        goal: Goal {
            bounds: vec![bound(Metric::RmsError, 3.0)],
            monte_carlo: None,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_become_json_pointers() {
        assert_eq!(
            pointer("controller.smc.k[0]").as_deref(),
            Some("/controller/smc/k/0")
        );
        assert_eq!(
            pointer("observer.poles[1].rate[0][1]").as_deref(),
            Some("/observer/poles/1/rate/0/1")
        );
        assert_eq!(pointer("max_tilt_rad").as_deref(), Some("/max_tilt_rad"));
        for bad in ["", "a..b", "a[", "a[x]", "a/b", "a[0", "~0"] {
            assert_eq!(pointer(bad), None, "{bad}");
        }
    }
}
