//! The one reader of the JSON documents Sphere Lab accepts — scenarios and job specs — from
//! files, share links and saved state alike.
//!
//! A document is one JSON object with a `version` field, and nothing after it. Numbers are
//! read round-trip exactly (serde_json's `float_roundtrip`), a leading byte-order mark is
//! skipped, and errors name the document, the field's path and what is wrong. Optional parts
//! inside a versioned document keep their defaults.

use serde::de::DeserializeOwned;

use super::error::SimError;

/// Parses `text` as the document called `document` ("scenario", "sweep spec", …), at most
/// `limit` bytes. `shape` is the document's skeleton (a default one, serialized): wherever it
/// has an object, the text must have an object too, not an array of the fields' values.
pub fn parse<T: DeserializeOwned>(
    text: &str,
    document: &'static str,
    limit: usize,
    shape: &serde_json::Value,
) -> Result<T, SimError> {
    if text.len() > limit {
        return Err(SimError::InputTooLarge {
            document,
            bytes: text.len(),
            limit,
        });
    }
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let json_error = |path: String, e: serde_json::Error| SimError::Json {
        document,
        message: message(&e, &path),
        path,
    };
    // The structure first, where the text is JSON at all: one object with a version.
    let value = serde_json::from_str::<serde_json::Value>(text);
    if let Err(e) = &value {
        // A text that is not one object says so at any depth of nesting.
        if let Some(found) = not_an_object(text, e) {
            return Err(SimError::Json {
                document,
                path: String::new(),
                message: found,
            });
        }
    }
    if let Ok(value) = value {
        let Some(object) = value.as_object() else {
            return Err(SimError::Json {
                document,
                path: String::new(),
                message: format!("expected a JSON object {{ … }}, found {}", kind(&value)),
            });
        };
        if !object.contains_key("version") {
            return Err(SimError::MissingField {
                document,
                field: "version",
            });
        }
        if let Some((path, message)) = misshapen(&value, shape, String::new()) {
            return Err(SimError::Json {
                document,
                path,
                message,
            });
        }
    }
    // Then the fields, with the path of whatever is wrong, and nothing after the object.
    let de = &mut serde_json::Deserializer::from_str(text);
    let parsed = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        // A document cut off inside an object ends its path in `?` (a key never read).
        let path = e.path().to_string();
        let path = path.trim_end_matches('?').trim_end_matches('.').to_string();
        let inner = e.into_inner();
        match choices::<T>(text, &path, &inner) {
            Some(message) => SimError::Json {
                document,
                path,
                message,
            },
            None => json_error(path, inner),
        }
    })?;
    de.end().map_err(|e| json_error(String::new(), e))?;
    Ok(parsed)
}

/// The first place where `value` has an array and `shape` an object, or lacks the `version`
/// that `shape` has (a scenario inside a spec states its version too): its path and what is
/// wrong. Arrays in `shape` give their first element as the shape of every element.
fn misshapen(
    value: &serde_json::Value,
    shape: &serde_json::Value,
    path: String,
) -> Option<(String, String)> {
    use serde_json::Value;
    let at = |name: &str| {
        if path.is_empty() {
            name.to_string()
        } else {
            format!("{path}.{name}")
        }
    };
    match (shape, value) {
        (Value::Object(_), Value::Array(_)) => Some((
            path.clone(),
            format!(
                "expected an object {{ … }} of named fields, found {}",
                kind(value)
            ),
        )),
        (Value::Object(fields), Value::Object(given)) => {
            if fields.contains_key("version") && !given.contains_key("version") {
                return Some((
                    at("version"),
                    "missing: every scenario states its format version, e.g. \"version\": 1".into(),
                ));
            }
            fields
                .iter()
                .find_map(|(name, shape)| misshapen(given.get(name)?, shape, at(name)))
        }
        (Value::Array(shapes), Value::Array(items)) => {
            let shape = shapes.first()?;
            items
                .iter()
                .enumerate()
                .find_map(|(i, item)| misshapen(item, shape, format!("{path}[{i}]")))
        }
        _ => None,
    }
}

/// For serde_json's bare "expected value" (a name-valued field given `null`, a number, …):
/// what was found there and the names the field takes, learnt by reading the document again
/// with a name no field has in that place.
fn choices<T: DeserializeOwned>(text: &str, path: &str, e: &serde_json::Error) -> Option<String> {
    if !e.to_string().starts_with("expected value") {
        return None;
    }
    let mut value: serde_json::Value = serde_json::from_str(text).ok()?;
    let pointer = format!("/{}", path.replace(['.', '['], "/").replace(']', ""));
    let slot = value.pointer_mut(&pointer)?;
    let found = kind(slot);
    *slot = serde_json::Value::from("\u{1}");
    let again = serde_path_to_error::deserialize::<_, T>(value).err()?;
    let text = again.into_inner().to_string();
    let names = text.split_once("expected ").map(|(_, names)| names)?;
    Some(format!("found {found}, expected {names}"))
}

/// serde_json's message, with the one that misleads put plainly: "trailing characters" is
/// content after the document at the top level, and inside it an array longer than the field
/// (three numbers for an `[x, y]` pair).
fn message(e: &serde_json::Error, path: &str) -> String {
    let text = e.to_string();
    if !(e.is_syntax() && text.starts_with("trailing characters")) {
        return text;
    }
    let place = format!("line {}, column {}", e.line(), e.column());
    if path.is_empty() || path == "." {
        format!("content after the end of the document at {place}")
    } else {
        format!("an array with more elements than the field takes (at {place})")
    }
}

/// For a text nested deeper than serde_json reads: "expected a JSON object { … }, found an
/// array" where it is an array, as for a shallow one, and where an object nests too deeply;
/// `None` for other errors.
fn not_an_object(text: &str, e: &serde_json::Error) -> Option<String> {
    if !e.to_string().starts_with("recursion limit exceeded") {
        return None;
    }
    let found = match text.trim_start().chars().next()? {
        '{' => {
            return Some(format!(
                "nested more than 128 levels deep at line {}, column {}",
                e.line(),
                e.column()
            ));
        }
        '[' => "an array",
        _ => return None,
    };
    Some(format!("expected a JSON object {{ … }}, found {found}"))
}

/// serde_json's message for a text it could not read as a JSON value, with the ones that
/// mislead put plainly ([`not_an_object`]).
pub(crate) fn value_error(text: &str, e: &serde_json::Error) -> String {
    not_an_object(text, e).unwrap_or_else(|| e.to_string())
}

fn kind(value: &serde_json::Value) -> &'static str {
    match value {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    fn parse_scenario(text: &str) -> Result<Scenario, SimError> {
        parse(text, "scenario", 1 << 20, &Scenario::shape())
    }

    #[test]
    fn arrays_are_not_objects_and_names_say_their_choices() {
        let with = |edit: &dyn Fn(&mut serde_json::Value)| {
            let mut v: serde_json::Value =
                serde_json::from_str(&Scenario::default().to_json()).unwrap();
            edit(&mut v);
            parse_scenario(&v.to_string())
                .map(|_| ())
                .unwrap_err()
                .to_string()
        };
        let plant = with(&|v| v["plant"] = serde_json::json!([3, 2, 0.2, 0.075, 9.81]));
        assert!(plant.contains("at `plant`: expected an object"), "{plant}");
        let controller = with(&|v| v["controller"] = serde_json::json!([]));
        assert!(controller.contains("at `controller`"), "{controller}");
        let governor = with(&|v| v["reference"]["governor"] = serde_json::json!([true, 0.7]));
        assert!(governor.contains("at `reference.governor`"), "{governor}");
        let kind = with(&|v| v["observer"]["kind"] = serde_json::Value::Null);
        assert!(kind.contains("found null, expected one of `"), "{kind}");
        assert!(kind.contains("paper_literal"), "{kind}");
        let kind = with(&|v| v["observer"]["kind"] = serde_json::json!(3));
        assert!(kind.contains("found a number, expected one of `"), "{kind}");
    }

    #[test]
    fn documents_need_an_object_with_a_version_and_nothing_after() {
        let ok = Scenario::default().to_json();
        assert!(parse_scenario(&ok).is_ok());
        assert!(parse_scenario(&format!("\u{feff}{ok}")).is_ok());
        for bad in ["{}", "[]", "3", "{\"name\": \"x\"}"] {
            let err = parse_scenario(bad).unwrap_err().to_string();
            assert!(err.contains("scenario"), "{bad}: {err}");
        }
        assert!(matches!(
            parse_scenario("{}"),
            Err(SimError::MissingField {
                field: "version",
                ..
            })
        ));
        let cut = &ok[..ok.find("\"plant\"").unwrap() + 30];
        let err = parse_scenario(cut).unwrap_err().to_string();
        assert!(err.contains("at `plant`") && !err.contains('?'), "{err}");
        for tail in [" garbage", "\0", " {}"] {
            assert!(parse_scenario(&format!("{ok}{tail}")).is_err(), "{tail:?}");
        }
    }

    #[test]
    fn nesting_says_the_same_at_any_depth() {
        for depth in [1, 100, 127, 200, 10_000] {
            let text = format!("{}{}", "[".repeat(depth), "]".repeat(depth));
            let err = parse_scenario(&text).unwrap_err().to_string();
            assert!(
                err.contains("expected a JSON object { … }, found an array"),
                "{depth}: {err}"
            );
        }
        let deep = format!("{{\"version\": 1, \"plant\": {}", "{\"a\":".repeat(300));
        let err = parse_scenario(&deep).unwrap_err().to_string();
        assert!(err.contains("nested more than 128 levels deep"), "{err}");
    }

    #[test]
    fn numbers_round_trip_exactly() {
        let text = "{\"version\": 1, \"dt_secs\": 0.0012345678901234567}";
        let s = parse_scenario(text).unwrap();
        assert_eq!(s.dt_secs, 0.0012345678901234567);
        assert_eq!(s.dt_secs.to_bits(), 0.0012345678901234567f64.to_bits());
    }
}
