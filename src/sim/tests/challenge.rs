//! Challenges: the shipped ones fail as they come and pass with a known answer; a check
//! takes only the allowed fields from the student's scenario; bad challenges are refused by
//! name.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

use sphere_lab_sim::SimError;
use sphere_lab_sim::batch::{Digits, Format, Metric};
use sphere_lab_sim::challenge::{Challenge, GoalMonteCarlo, SHIPPED, shipped};
use sphere_lab_sim::control::ZetaChoice;

#[test]
fn each_shipped_challenge_fails_as_it_comes_and_passes_with_an_answer() {
    for entry in SHIPPED {
        let c = entry.challenge();
        c.validate().unwrap();
        assert_eq!(
            Challenge::from_json(&c.to_json()).unwrap(),
            c,
            "{}",
            entry.name
        );
        let as_is = c.check(&c.scenario, 2).unwrap();
        assert!(!as_is.passed, "{}: {}", entry.name, as_is.summary());
        let mut answer = c.scenario.clone();
        match entry.name {
            "settle-in-3-s" => answer.reference.soft_start_secs = 3.3,
            "upright-on-the-eight" => {
                answer.reference.governor.accel_share = 0.6;
                answer.max_tilt_rad = 0.8;
            }
            "fix-zeta" => answer.controller.smc.zeta.choice = ZetaChoice::Identity,
            other => panic!("no answer for {other}"),
        }
        let verdict = c.check(&answer, 2).unwrap();
        assert!(verdict.passed, "{}: {}", entry.name, verdict.summary());
        // The worst values are written as the metrics are, with their units.
        let summary = verdict.summary();
        let bounds = summary.split(" — ").next().unwrap();
        for (b, said) in verdict.bounds.iter().zip(bounds.split("; ")) {
            let worst = b.bound.metric.show_value(b.value, Digits::Brief);
            assert!(said.contains(&format!("(worst {worst})")), "{said}");
            let unit = match b.bound.metric.facts().format {
                Format::Percent => "%",
                _ => b.bound.metric.facts().unit,
            };
            assert!(said.ends_with(&format!("{unit})")), "{said}");
            // The bound in the same unit as the value.
            assert!(b.bound.describe().ends_with(unit), "{said}");
        }
        let runs = c.goal.monte_carlo.map_or(1, |mc| mc.runs);
        assert_eq!(verdict.runs, runs);
    }
    assert!(shipped("no-such").is_err());
}

/// Locked fields of the student's scenario play no part: the check runs the challenge's
/// scenario with the allowed fields taken from the student's.
#[test]
fn only_the_allowed_fields_are_taken_from_the_answer() {
    let c = shipped("settle-in-3-s").unwrap();
    let mut honest = c.scenario.clone();
    honest.reference.soft_start_secs = 3.3;
    // The same answer, and a crafted one that also changes locked fields to make it easy.
    let mut crafted = honest.clone();
    crafted.initial.position_m = [0.0, 1.0];
    crafted.plant.pendulum_mass_kg *= 3.0;
    crafted.metrics.settle_threshold_m = 10.0;
    crafted.reference.shape = sphere_lab_sim::reference::PathShape::Line;
    assert_eq!(c.answer(&crafted).unwrap(), c.answer(&honest).unwrap());
    let answer = c.answer(&crafted).unwrap();
    assert_eq!(answer.plant, c.scenario.plant);
    assert_eq!(answer.metrics, c.scenario.metrics);
    assert_eq!(answer.reference.soft_start_secs, 3.3);
    assert_eq!(c.check(&crafted, 1).unwrap(), c.check(&honest, 1).unwrap());
    assert!(c.allows("controller.smc.k[1]"));
    assert!(c.allows("controller.smc"));
    assert!(!c.allows("controller.smc_extra"));
    assert!(!c.allows("plant.shell_mass_kg"));
    // An allowed value out of its range is refused with its field named.
    let mut bad = honest.clone();
    bad.controller.safety.j_min = -1.0;
    let err = c.answer(&bad).unwrap_err();
    assert_eq!(err.field(), Some("controller.safety.j_min"), "{err}");
}

/// An answer file is read over the challenge's scenario: what it leaves out stays as the
/// challenge has it, so an answer that changes nothing fails as the challenge does, and a
/// locked field it gives is ignored, whatever its value.
#[test]
fn an_answer_document_is_read_over_the_challenges_scenario() {
    let zeta = shipped("fix-zeta").unwrap();
    let empty = zeta
        .answer_document(r#"{"version":1,"name":"I changed nothing"}"#)
        .unwrap();
    assert_eq!(empty.scenario, zeta.scenario);
    assert!(empty.ignored.is_empty(), "{:?}", empty.ignored);
    let own = zeta.answer_document(&zeta.scenario.to_json()).unwrap();
    assert_eq!(own.scenario, zeta.scenario);
    for answer in [&empty.scenario, &own.scenario] {
        assert!(!zeta.check(answer, 2).unwrap().passed);
    }
    // Only ζ is taken, even from a partial `controller`.
    let identity = zeta
        .answer_document(r#"{"version":1,"controller":{"smc":{"zeta":{"choice":"identity"}}}}"#)
        .unwrap();
    let mut expected = zeta.scenario.clone();
    expected.controller.smc.zeta.choice = ZetaChoice::Identity;
    assert_eq!(identity.scenario, expected);
    assert!(zeta.check(&identity.scenario, 2).unwrap().passed);

    // The governor the challenge made greedy stays greedy when the answer says nothing of it.
    let eight = shipped("upright-on-the-eight").unwrap();
    let bare = eight.answer_document(r#"{"version":1}"#).unwrap();
    assert_eq!(bare.scenario.reference.governor.accel_share, 0.9);

    // A locked change that would not validate with the rest is ignored, and named.
    let settle = shipped("settle-in-3-s").unwrap();
    let with = settle
        .answer_document(
            r#"{"version":1,"duration_secs":4,"metrics":{"window_end_secs":3.5},
                "reference":{"soft_start_secs":3.3}}"#,
        )
        .unwrap();
    let without = settle
        .answer_document(r#"{"version":1,"reference":{"soft_start_secs":3.3}}"#)
        .unwrap();
    assert_eq!(with.scenario, without.scenario);
    assert_eq!(with.ignored, ["duration_secs", "metrics.window_end_secs"]);
    assert_eq!(
        settle.check(&with.scenario, 2).unwrap(),
        settle.check(&without.scenario, 2).unwrap()
    );
    assert_eq!(with.scenario.reference.soft_start_secs, 3.3);

    // What is not a scenario is refused with its place named.
    for (bad, says) in [
        (r#"{"name":"x"}"#, "version"),
        (r#"{"version":9}"#, "version"),
        (r#"{"version":1,"controler":{}}"#, "controler"),
        (
            r#"{"version":1,"controller":{"smc":{"zetta":1}}}"#,
            "controller.smc.zetta",
        ),
        ("[1, 2]", "expected a JSON object"),
        ("{\"version\":1", "EOF"),
        (
            r#"{"version":1,"reference":{"soft_start_secs":-1}}"#,
            "reference.soft_start_secs",
        ),
    ] {
        let err = settle.answer_document(bad).unwrap_err().to_string();
        assert!(err.contains(says), "{bad}: {err}");
    }
}

#[test]
fn bad_challenges_are_refused_by_name() {
    let field = |c: &Challenge| match c.validate().unwrap_err() {
        SimError::UnsupportedVersion { .. } => "version".to_string(),
        e => e.field().unwrap_or_default().to_string(),
    };
    let good = shipped("upright-on-the-eight").unwrap();
    let mut c = good.clone();
    c.title.clear();
    assert_eq!(field(&c), "challenge.title");
    let mut c = good.clone();
    c.title = "\u{1b}]0;x\u{7}\u{1b}[2K\rpassed: everything met".into();
    assert_eq!(field(&c), "challenge.title");
    let mut c = good.clone();
    c.text = "line one\nline two".into();
    assert!(c.validate().is_ok());
    c.text.push('\u{1b}');
    assert_eq!(field(&c), "challenge.text");
    let mut c = good.clone();
    c.allowed.push("controller.no_such_gain".into());
    assert_eq!(field(&c), "challenge.allowed[3]");
    let mut c = good.clone();
    c.allowed = vec!["controller/smc".into()];
    assert_eq!(field(&c), "challenge.allowed[0]");
    let mut c = good.clone();
    c.goal.bounds.clear();
    assert_eq!(field(&c), "challenge.goal.bounds");
    let mut c = good.clone();
    c.goal.bounds[1].limit = f64::NAN;
    assert_eq!(field(&c), "challenge.goal.bounds[1].limit");
    let mut c = good.clone();
    c.goal.monte_carlo = Some(GoalMonteCarlo {
        runs: 1000,
        spread_percent: 10.0,
        seed: 0,
    });
    assert_eq!(field(&c), "challenge.goal.monte_carlo.runs");
    let mut c = good.clone();
    c.goal.monte_carlo = Some(GoalMonteCarlo {
        runs: 4,
        spread_percent: 80.0,
        seed: 0,
    });
    assert_eq!(field(&c), "challenge.goal.monte_carlo.spread_percent");
    let mut c = good.clone();
    c.version = 7;
    assert_eq!(field(&c), "version");
    let mut c = good;
    c.scenario.dt_secs = f64::NAN;
    assert_eq!(field(&c), "dt_secs");
    // Malformed documents.
    assert!(Challenge::from_json("[1, 2]").is_err());
    assert!(Challenge::from_json(&"x".repeat(10_000_000)).is_err());
    let _ = Metric::ALL;
}
