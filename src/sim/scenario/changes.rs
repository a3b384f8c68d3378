//! What an edit changed: the fields of a scenario that differ from the one it came from.

use super::Scenario;
use crate::error::format_value;

/// One field that differs between two scenarios: its path and both values, as text.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// The field's path, e.g. `controller.smc.k[0]` or `observer.kind`.
    pub path: String,
    /// Its value in the edited scenario.
    pub now: String,
    /// Its value in the scenario it came from.
    pub was: String,
}

/// The fields of `edited` that differ from `from`, in document order (name and description
/// aside): leaves of their JSON, and a whole array or object where one side lacks it.
pub fn changes(from: &Scenario, edited: &Scenario) -> Vec<Change> {
    use serde_json::Value;
    fn shown(v: &Value) -> String {
        match v {
            Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), format_value),
            Value::String(s) => s.clone(),
            other => {
                let text = other.to_string();
                match text.char_indices().nth(60) {
                    Some((end, _)) => format!("{}…", &text[..end]),
                    None => text,
                }
            }
        }
    }
    fn walk(path: &str, was: &Value, now: &Value, out: &mut Vec<Change>) {
        match (was, now) {
            (Value::Object(a), Value::Object(b)) => {
                for (key, value) in b {
                    let at = if path.is_empty() {
                        key.clone()
                    } else {
                        format!("{path}.{key}")
                    };
                    match a.get(key) {
                        Some(old) => walk(&at, old, value, out),
                        None => out.push(Change {
                            path: at,
                            now: shown(value),
                            was: "none".into(),
                        }),
                    }
                }
            }
            (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
                for (i, (old, value)) in a.iter().zip(b).enumerate() {
                    walk(&format!("{path}[{i}]"), old, value, out);
                }
            }
            _ if was != now => out.push(Change {
                path: path.to_string(),
                now: shown(now),
                was: shown(was),
            }),
            _ => {}
        }
    }
    let mut out = Vec::new();
    let value = |s: &Scenario| {
        let mut v = serde_json::to_value(s).unwrap_or_default();
        if let Some(fields) = v.as_object_mut() {
            fields.remove("name");
            fields.remove("description");
        }
        v
    };
    walk("", &value(from), &value(edited), &mut out);
    out
}
