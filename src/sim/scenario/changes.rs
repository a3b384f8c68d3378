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
                            now: shown(&at, value),
                            was: "none".into(),
                            path: at,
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
                now: shown(path, now),
                was: shown(path, was),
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
        // What a file leaves out when it is empty or default, written out on both sides.
        if let Some(reference) = v.get_mut("reference").and_then(Value::as_object_mut) {
            let drive = serde_json::to_value(&s.reference.drive).unwrap_or_default();
            reference.entry("drive").or_insert(drive);
            reference.entry("drawn").or_insert(Value::Array(Vec::new()));
        }
        v
    };
    walk("", &value(from), &value(edited), &mut out);
    out
}

/// The value at `path` as a person reads it: drive mode's moves and a drawn path in words,
/// numbers as messages write them, other arrays and objects as JSON cut at 60 characters.
fn shown(path: &str, v: &serde_json::Value) -> String {
    use serde_json::Value;
    match (path, v) {
        ("reference.drive.commands", Value::Array(moves)) => {
            let end = moves
                .last()
                .and_then(|m| m.get("time_secs")?.as_f64())
                .unwrap_or(0.0);
            match moves.len() {
                0 => "no moves".into(),
                1 => format!("1 move at {} s", format_value(end)),
                n => format!("{n} moves over {} s", format_value(end)),
            }
        }
        ("reference.drawn", Value::Array(points)) if points.is_empty() => "none".into(),
        ("reference.drawn", Value::Array(points)) => {
            format!("a drawn path of {} points", points.len())
        }
        (_, Value::Number(n)) => n.as_f64().map_or_else(|| n.to_string(), format_value),
        (_, Value::String(s)) => s.clone(),
        _ => {
            let text = v.to_string();
            match text.char_indices().nth(60) {
                Some((end, _)) => format!("{}…", &text[..end]),
                None => text,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::drive::DriveCommand;

    #[test]
    fn a_drive_and_a_drawn_path_are_told_in_words() {
        let from = crate::presets::preset("fig4-7-corrected").unwrap();
        let mut driven = from.clone();
        driven.reference.drive.commands = (0..12)
            .map(|i| DriveCommand {
                time_secs: 0.5 + f64::from(i) * 0.75,
                stick: [0.0, 1.0],
            })
            .collect();
        driven.reference.drawn = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
        let said: Vec<String> = changes(&from, &driven)
            .iter()
            .map(|c| format!("{} = {} (was {})", c.path, c.now, c.was))
            .collect();
        assert_eq!(
            said,
            [
                "reference.drawn = a drawn path of 3 points (was none)",
                "reference.drive.commands = 12 moves over 8.75 s (was none)",
            ]
        );
        assert!(changes(&from, &from).is_empty());
    }
}
