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
/// `limit` bytes.
pub fn parse<T: DeserializeOwned>(
    text: &str,
    document: &'static str,
    limit: usize,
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
    if let Ok(value) = serde_json::from_str::<serde_json::Value>(text) {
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
    }
    // Then the fields, with the path of whatever is wrong, and nothing after the object.
    let de = &mut serde_json::Deserializer::from_str(text);
    let parsed = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let path = e.path().to_string();
        json_error(path, e.into_inner())
    })?;
    de.end().map_err(|e| json_error(String::new(), e))?;
    Ok(parsed)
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
        parse(text, "scenario", 1 << 20)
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
        for tail in [" garbage", "\0", " {}"] {
            assert!(parse_scenario(&format!("{ok}{tail}")).is_err(), "{tail:?}");
        }
    }

    #[test]
    fn numbers_round_trip_exactly() {
        let text = "{\"version\": 1, \"dt_secs\": 0.0012345678901234567}";
        let s = parse_scenario(text).unwrap();
        assert_eq!(s.dt_secs, 0.0012345678901234567);
        assert_eq!(s.dt_secs.to_bits(), 0.0012345678901234567f64.to_bits());
    }
}
