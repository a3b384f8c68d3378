//! Share links and saved state: the scenario travels in the URL fragment or in eframe's
//! storage, and is validated like any other input. A bad or hostile link says what is wrong
//! and loads the defaults; its size is bounded before anything is decoded.

use anyhow::{Context, anyhow, bail};
use base64::Engine;
use base64::engine::general_purpose::URL_SAFE_NO_PAD;
use serde::{Deserialize, Serialize};

use crate::app::lesson;
use crate::app::platform::lean::{Backend, Rendering};
use crate::app::view_ids::{DEFAULT_VIEWS, View, parse_views};
use crate::sim::Scenario;
use crate::sim::challenge::{self, Challenge, MAX_CHALLENGE_BYTES};
use crate::sim::presets::preset;
use crate::sim::scenario::MAX_SCENARIO_BYTES;

/// Longest fragment read, characters: a base64 challenge and a base64 scenario (a student's
/// answer) of the largest allowed sizes.
pub const MAX_FRAGMENT_CHARS: usize = (MAX_CHALLENGE_BYTES + MAX_SCENARIO_BYTES) * 4 / 3 + 64;

/// What a link asks for: a scenario (and the preset it is, if any) and the options.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkRequest {
    pub scenario: Scenario,
    /// The preset's name, when the link names one.
    pub preset: Option<String>,
    pub options: LinkOptions,
}

/// The sweep of the performance figures (`sweep=bench` or `bench-rbf` in a link, `--start-sweep` natively).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchmarkSweep {
    RbfOff,
    RbfOn,
}

/// What a link asks of the app besides its scenario. A new option is a field here, an arm in
/// [`parse_fragment`] and a line in [`LinkOptions::over`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinkOptions {
    /// Start playing at once.
    pub play: bool,
    /// Start the benchmark sweep at once (`sweep=bench`, or `sweep=bench-rbf` with the RBF on).
    pub start_sweep: Option<BenchmarkSweep>,
    /// Show this instant (`t=SECONDS`): the run is simulated that far, s.
    pub view_secs: Option<f64>,
    /// Embed mode (`embed=1`) with the views of `show=` (default 3D and XY).
    pub embed: Option<Vec<View>>,
    /// A lesson and its step (from 0) to open (`lesson=ID&step=N`, N from 1); the scenario
    /// is then the step's.
    pub lesson: Option<(&'static str, usize)>,
    /// How to draw (`rendering=auto|full|lean`).
    pub rendering: Option<Rendering>,
    /// The browser's graphics API (`backend=auto|webgl|webgpu`).
    pub backend: Option<Backend>,
    /// Draw only one label (`floor=1`): the frame rate of eframe and wgpu alone.
    pub render_floor: bool,
    /// A challenge to answer (`challenge=NAME` of a shipped one, or `challenge=BASE64URL(JSON)`);
    /// the link's scenario, if any, is then the answer so far.
    pub challenge: Option<Box<Challenge>>,
}

impl LinkOptions {
    /// `link`'s options over `self` (the app's own, from its command line or page): switches
    /// add up, the later instant wins, and what the link names replaces what it does not.
    pub fn over(self, link: LinkOptions) -> LinkOptions {
        LinkOptions {
            play: self.play || link.play,
            start_sweep: self.start_sweep.or(link.start_sweep),
            view_secs: match (self.view_secs, link.view_secs) {
                (Some(a), Some(b)) => Some(a.max(b)),
                (a, b) => a.or(b),
            },
            embed: link.embed.or(self.embed),
            lesson: link.lesson.or(self.lesson),
            rendering: link.rendering.or(self.rendering),
            backend: link.backend.or(self.backend),
            render_floor: self.render_floor || link.render_floor,
            challenge: link.challenge.or(self.challenge),
        }
    }
}

/// Parses `#preset=NAME&play=1` or `#scenario=BASE64URL(JSON)&play=1`. `Ok(None)` for an
/// empty fragment.
pub fn parse_fragment(fragment: &str) -> anyhow::Result<Option<LinkRequest>> {
    if fragment.len() > MAX_FRAGMENT_CHARS {
        bail!(
            "the link is {} characters long, more than the {MAX_FRAGMENT_CHARS} a scenario needs",
            fragment.len()
        );
    }
    let fragment = fragment.trim_start_matches('#').trim();
    if fragment.is_empty() {
        return Ok(None);
    }
    let (mut scenario, mut name) = (None, None);
    let mut o = LinkOptions::default();
    let (mut embed, mut views, mut lesson, mut step) = (false, None, None, None);
    for pair in fragment.split('&').filter(|p| !p.is_empty()) {
        let (key, value) = pair.split_once('=').unwrap_or((pair, ""));
        match key {
            "preset" => {
                scenario = Some(preset(value)?);
                name = Some(value.to_string());
            }
            "scenario" => scenario = Some(Scenario::from_json(&decoded("scenario", value)?)?),
            "challenge" => {
                o.challenge = Some(Box::new(match challenge::shipped(value) {
                    Ok(shipped) => shipped,
                    Err(_) => Challenge::from_json(&encoded_challenge(value)?)?,
                }));
            }
            "play" => o.play = matches!(value, "1" | "true" | ""),
            "embed" => embed = matches!(value, "1" | "true" | ""),
            "show" => views = Some(parse_views(value)?),
            "t" => {
                let t = value
                    .parse::<f64>()
                    .ok()
                    .filter(|t| t.is_finite() && *t >= 0.0);
                let shown: String = value.chars().take(32).collect();
                o.view_secs = Some(t.ok_or_else(|| {
                    anyhow!("the link's t = `{shown}` is not allowed: a time in seconds, 0 or more")
                })?);
            }
            "lesson" => lesson = Some(lesson::lesson(value)?),
            "step" => step = Some(value.to_string()),
            "floor" => o.render_floor = matches!(value, "1" | "true" | ""),
            "rendering" => o.rendering = Some(named("rendering", value, &Rendering::NAMES)?),
            "backend" => o.backend = Some(named("backend", value, &Backend::NAMES)?),
            "sweep" if value == "bench" => o.start_sweep = Some(BenchmarkSweep::RbfOff),
            "sweep" if value == "bench-rbf" => o.start_sweep = Some(BenchmarkSweep::RbfOn),
            other => {
                let shown: String = other.chars().take(32).collect();
                bail!(
                    "the link has an unknown part `{shown}` (expected preset, scenario, challenge, lesson, step, play, t, embed, show, rendering, backend, floor or sweep=bench / bench-rbf)"
                );
            }
        }
    }
    o.lesson = match (lesson, step) {
        (Some(lesson), step) => {
            if scenario.is_some() {
                bail!("a lesson link loads its own scenarios: drop the preset or scenario part");
            }
            let step = step.map_or(Ok(0), |v| lesson::parse_step(lesson, &v))?;
            let first = &lesson.steps[step];
            scenario = Some(first.scenario()?);
            name = first.edit.is_none().then(|| first.preset.to_string());
            Some((lesson.id, step))
        }
        (None, Some(_)) => bail!("the link's step = … only applies to a lesson: add lesson=…"),
        (None, None) => None,
    };
    if let Some(c) = &o.challenge {
        if name.is_some() || o.lesson.is_some() {
            bail!("a challenge link loads its own scenario: drop the preset or lesson part");
        }
        // The link's scenario is the answer so far: only its allowed fields count.
        scenario = Some(match &scenario {
            Some(answer) => c.answer(answer)?,
            None => c.scenario.clone(),
        });
    }
    match scenario {
        Some(scenario) => {
            let duration = scenario.duration_secs;
            if views.is_some() && !embed {
                bail!("the link's show = … only applies to an embed: add embed=1");
            }
            if let Some(t) = o.view_secs.filter(|t| *t > duration) {
                bail!(
                    "the link's t = {t} is not allowed: a time in [0, {duration}] s (the scenario's duration)"
                );
            }
            o.embed = embed.then(|| views.unwrap_or_else(|| DEFAULT_VIEWS.to_vec()));
            Ok(Some(LinkRequest {
                scenario,
                preset: name,
                options: o,
            }))
        }
        None => Err(anyhow!("the link names neither a preset nor a scenario")),
    }
}

/// The text a link's `key` carries as base64url.
fn decoded(key: &str, value: &str) -> anyhow::Result<String> {
    let bytes = URL_SAFE_NO_PAD
        .decode(value)
        .with_context(|| format!("the link's {key} is not valid base64"))?;
    String::from_utf8(bytes).map_err(|_| anyhow!("the link's {key} is not UTF-8 text"))
}

/// The JSON text of a challenge a link carries as base64url; anything that does not decode to
/// a JSON object was meant as a name, and is named with the shipped challenges listed.
fn encoded_challenge(value: &str) -> anyhow::Result<String> {
    let text = decoded("challenge", value)
        .ok()
        .filter(|text| text.trim_start().starts_with('{'));
    text.ok_or_else(|| {
        let shown: String = value.chars().take(32).collect();
        let names: Vec<&str> = challenge::SHIPPED.iter().map(|c| c.name).collect();
        anyhow!(
            "the link's challenge = `{shown}` is not allowed: one of {}, or a challenge as \
             base64url JSON",
            names.join(", ")
        )
    })
}

/// The fragment that opens `challenge` (with the student's `answer` so far, when given).
pub fn challenge_fragment(challenge: &Challenge, answer: Option<&Scenario>) -> String {
    let encoded = URL_SAFE_NO_PAD.encode(challenge.to_json());
    let answer = answer.map_or(String::new(), |a| {
        format!("&scenario={}", URL_SAFE_NO_PAD.encode(a.to_json()))
    });
    format!("challenge={encoded}{answer}")
}

/// The choice of `names` that `value` names, or an error naming the link's `key` and the
/// allowed names.
fn named<T: Copy>(key: &str, value: &str, names: &[(&str, T)]) -> anyhow::Result<T> {
    if let Some((_, choice)) = names.iter().find(|(name, _)| *name == value) {
        return Ok(*choice);
    }
    let shown: String = value.chars().take(32).collect();
    let allowed: Vec<&str> = names.iter().map(|(name, _)| *name).collect();
    bail!(
        "the link's {key} = `{shown}` is not allowed: one of {}",
        allowed.join(", ")
    )
}

/// The backend `fragment` asks for, read before the app starts (the app's own reading of
/// the link names a bad value).
pub fn backend_of(fragment: &str) -> Backend {
    fragment
        .trim_start_matches('#')
        .split('&')
        .find_map(|pair| pair.strip_prefix("backend="))
        .and_then(|value| named("backend", value, &Backend::NAMES).ok())
        .unwrap_or_default()
}

/// The fragment that reproduces `scenario` (without the leading `#`), shown at `view_secs`
/// when given.
pub fn scenario_fragment(scenario: &Scenario, play: bool, view_secs: Option<f64>) -> String {
    let encoded = URL_SAFE_NO_PAD.encode(scenario.to_json());
    let play = if play { "&play=1" } else { "" };
    let view = view_secs.map_or(String::new(), |t| format!("&t={t}"));
    format!("scenario={encoded}{play}{view}")
}

/// Key of the user's preferences in eframe's storage, kept apart from the saved state so that
/// a link bringing its own scenario keeps them.
pub const PREFERENCES_KEY: &str = "sphere-lab/preferences";

/// What the user chose about keys and motion, kept between sessions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Preferences {
    /// Letters and punctuation as shortcuts (WCAG 2.1.4 lets a user turn them off).
    pub character_keys: bool,
    /// Reduced motion where the user chose it against the system's setting; `None` follows
    /// the system.
    pub reduced_motion: Option<bool>,
}

impl Default for Preferences {
    fn default() -> Self {
        Self {
            character_keys: true,
            reduced_motion: None,
        }
    }
}

impl Preferences {
    /// The preferences shown (`reduced_motion` as it is now, `system` as the system asks):
    /// reduced motion is kept only where it differs from the system's.
    pub fn of(character_keys: bool, reduced_motion: bool, system: bool) -> Self {
        Self {
            character_keys,
            reduced_motion: (reduced_motion != system).then_some(reduced_motion),
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// The stored preferences, or why they were discarded.
    pub fn parse(text: &str) -> anyhow::Result<Self> {
        if text.len() > 1024 {
            bail!("the saved preferences are more than 1024 bytes");
        }
        let value: serde_json::Value =
            serde_json::from_str(text).context("the saved preferences are unreadable")?;
        if !value.is_object() {
            bail!("the saved preferences are not a JSON object");
        }
        serde_json::from_value(value).context("the saved preferences are unreadable")
    }
}

/// Key of the saved state in eframe's storage.
pub const STORAGE_KEY: &str = "sphere-lab/state";
/// Version of [`SavedState`].
pub const SAVED_STATE_VERSION: u32 = 1;

/// What the app keeps between sessions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedState {
    pub version: u32,
    /// The scenario, as its JSON text, so that it goes through the same validation as a file.
    pub scenario_json: String,
    pub preset: Option<String>,
    pub speed: f64,
}

impl SavedState {
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// The stored scenario, or why it was discarded.
    pub fn parse(text: &str) -> anyhow::Result<(Scenario, Option<String>, f64)> {
        if text.len() > MAX_FRAGMENT_CHARS {
            bail!("the saved state is too large");
        }
        let saved: SavedState =
            serde_json::from_str(text).context("the saved state is unreadable")?;
        if saved.version != SAVED_STATE_VERSION {
            bail!(
                "the saved state has version {}, this build reads {SAVED_STATE_VERSION}",
                saved.version
            );
        }
        let scenario =
            Scenario::from_json(&saved.scenario_json).context("the saved scenario is invalid")?;
        let speed = if crate::app::session::clock::SPEED_RANGE.contains(&saved.speed) {
            saved.speed
        } else {
            1.0
        };
        Ok((scenario, saved.preset, speed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preferences_round_trip_and_bad_ones_say_why() {
        let chosen = Preferences::of(false, true, false);
        assert_eq!(chosen.reduced_motion, Some(true));
        assert_eq!(Preferences::parse(&chosen.to_json()).unwrap(), chosen);
        // Reduced motion as the system asks is not kept: it follows the system.
        assert_eq!(Preferences::of(true, true, true), Preferences::default());
        assert_eq!(Preferences::parse("{}").unwrap(), Preferences::default());
        for bad in ["", "[]", r#"{"character_keys": 1}"#, r#"{"evil": true}"#] {
            let e = Preferences::parse(bad).unwrap_err();
            assert!(format!("{e:#}").contains("preferences"), "{bad}: {e:#}");
        }
        assert!(Preferences::parse(&" ".repeat(2000)).is_err());
    }

    #[test]
    fn preset_and_scenario_links_round_trip() {
        let r = parse_fragment("#preset=fig4-7-corrected&play=1")
            .unwrap()
            .unwrap();
        assert!(r.options.play);
        assert_eq!(r.preset.as_deref(), Some("fig4-7-corrected"));
        let mut s = preset("fig8-9-corrected").unwrap();
        s.controller.smc.lambda = [12.5, 7.0];
        let back = parse_fragment(&scenario_fragment(&s, false, None))
            .unwrap()
            .unwrap();
        assert_eq!(back.scenario, s);
        assert!(!back.options.play);
        assert_eq!(back.options.start_sweep, None);
        assert_eq!(back.options.view_secs, None);
        let at = parse_fragment(&scenario_fragment(&s, true, Some(0.087)))
            .unwrap()
            .unwrap();
        assert_eq!((at.options.play, at.options.view_secs), (true, Some(0.087)));
        let embed = parse_fragment("#embed=1&preset=fig4-7-printed&show=3d,tilt")
            .unwrap()
            .unwrap();
        assert_eq!(
            embed.options.embed,
            Some(vec![
                View::View3d,
                View::Time(crate::app::view_ids::TimePlot::Tilt)
            ])
        );
        assert_eq!(parse_fragment("").unwrap(), None);
        let bench = parse_fragment("#preset=fig4-7-corrected&sweep=bench-rbf")
            .unwrap()
            .unwrap();
        assert_eq!(bench.options.start_sweep, Some(BenchmarkSweep::RbfOn));
    }

    /// A challenge link reproduces its locks, goal and text; the scenario a link carries with
    /// it counts only in its allowed fields, so a crafted link cannot unlock anything.
    #[test]
    fn challenge_links_round_trip_and_keep_their_locks() {
        let named = parse_fragment("challenge=fix-zeta&embed=1")
            .unwrap()
            .unwrap();
        let c = *named.options.challenge.clone().unwrap();
        assert_eq!(c, challenge::shipped("fix-zeta").unwrap());
        assert_eq!(named.scenario, c.scenario);
        assert!(named.options.embed.is_some());
        let mut answer = c.scenario.clone();
        answer.controller.smc.zeta.choice = crate::sim::control::ZetaChoice::Identity;
        // Locked fields changed in the link's scenario are the challenge's again.
        let mut crafted = answer.clone();
        crafted.plant.pendulum_mass_kg = 1.0;
        crafted.observer.kind = crate::sim::observer::ObserverKind::ModelBased;
        let fragment = challenge_fragment(&c, Some(&crafted));
        let r = parse_fragment(&fragment).unwrap().unwrap();
        assert_eq!(*r.options.challenge.unwrap(), c);
        assert_eq!(r.scenario, c.answer(&answer).unwrap());
        assert_eq!(r.scenario.plant, c.scenario.plant);
        assert_eq!(r.scenario.observer, c.scenario.observer);
        let unknown = parse_fragment("challenge=no-such-challenge").unwrap_err();
        let said = format!("{unknown:#}");
        assert!(said.contains("no-such-challenge"), "{said}");
        for shipped in challenge::SHIPPED {
            assert!(said.contains(shipped.name), "{said}");
        }
        assert!(parse_fragment("challenge=fix-zeta&preset=fig4-7-printed").is_err());
        let bad = URL_SAFE_NO_PAD.encode(r#"{"version": 1, "title": ""}"#);
        assert!(parse_fragment(&format!("challenge={bad}")).is_err());
    }

    #[test]
    fn the_backend_is_read_before_the_app_starts() {
        let link = "#preset=fig4-7-corrected&backend=webgl&play=1";
        assert_eq!(backend_of(link), Backend::WebGl);
        let request = parse_fragment(link).unwrap().unwrap();
        assert_eq!(request.options.backend, Some(Backend::WebGl));
        assert_eq!(backend_of("#preset=fig4-7-corrected"), Backend::Auto);
        assert_eq!(
            backend_of("#backend=vulkan"),
            Backend::Auto,
            "the app names it"
        );
    }

    #[test]
    fn bad_links_say_what_is_wrong() {
        let too_long = "a".repeat(MAX_FRAGMENT_CHARS + 1);
        let bad_value = URL_SAFE_NO_PAD.encode(r#"{"version": 1, "plant": {"shell_mass_kg": -1}}"#);
        let cases = [
            ("#preset=nope", "unknown preset"),
            ("#scenario=!!!", "base64"),
            (
                &format!("#scenario={bad_value}") as &str,
                "plant.shell_mass_kg",
            ),
            ("#evil=1", "unknown part"),
            (
                "#preset=fig4-7-corrected&sweep=huge",
                "unknown part `sweep`",
            ),
            ("#preset=fig4-7-corrected&show=3d", "add embed=1"),
            (
                "#preset=fig4-7-corrected&embed=1&show=pie",
                "`pie` is not a view",
            ),
            ("#play=1", "neither"),
            ("#preset=fig4-7-corrected&t=-1", "t = `-1` is not allowed"),
            ("#preset=fig4-7-corrected&t=NaN", "t = `NaN` is not allowed"),
            (
                "#preset=fig4-7-corrected&t=1e9",
                "(the scenario's duration)",
            ),
            (
                "#preset=fig4-7-corrected&backend=vulkan",
                "backend = `vulkan` is not allowed: one of auto, webgl, webgpu",
            ),
            (
                "#preset=fig4-7-corrected&rendering=fast",
                "rendering = `fast` is not allowed: one of auto, full, lean",
            ),
            (&too_long as &str, "characters long"),
        ];
        for (fragment, expected) in cases {
            let err = format!("{:#}", parse_fragment(fragment).unwrap_err());
            assert!(err.contains(expected), "{fragment:.40}: {err}");
        }
    }

    #[test]
    fn saved_state_round_trips_and_rejects_garbage() {
        let s = preset("on-reference").unwrap();
        let saved = SavedState {
            version: SAVED_STATE_VERSION,
            scenario_json: s.to_json(),
            preset: Some("on-reference".into()),
            speed: 2.0,
        };
        let (back, name, speed) = SavedState::parse(&saved.to_json()).unwrap();
        assert_eq!(
            (back, name.as_deref(), speed),
            (s, Some("on-reference"), 2.0)
        );
        assert!(
            SavedState::parse("{not json").is_err_and(|e| format!("{e:#}").contains("unreadable"))
        );
        let old = SavedState {
            version: 0,
            ..saved.clone()
        };
        assert!(
            SavedState::parse(&old.to_json()).is_err_and(|e| format!("{e:#}").contains("version"))
        );
        let bad = SavedState {
            scenario_json: "{\"version\": 1, \"dt_secs\": 5}".into(),
            ..saved
        };
        assert!(
            SavedState::parse(&bad.to_json()).is_err_and(|e| format!("{e:#}").contains("dt_secs"))
        );
    }
}
