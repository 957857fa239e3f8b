//! `--set KEY=VALUE` overrides by dotted path.
//!
//! The scenario is converted to a JSON tree, the value at the path replaced, and the tree
//! converted back, so every field of every case can be overridden without per-field code. Enum
//! variant wrappers (`setup: RestitutionDry(...)`) are transparent in paths: `setup.radius_m`.
//!
//! JSON has no NaN or infinity, but a scenario file may hold them (RON reads `NaN`, `inf`) and a
//! value may name them (`--set material.density_kg_m3=inf`, `--set 'setup.radii_m=[NaN, 1e-3]'`):
//! while the scenario is a JSON tree each stands as a marker number, and the scenario read back is
//! given its non-finite numbers again through RON text, so that validation refuses each one with
//! its field and valid range (instead of a JSON type error naming some other assignment).

use crate::error::ScenarioError;
use crate::format::{non_finite, Scenario};
use serde_json::Value;

/// Stand-ins of the non-finite numbers in the JSON tree, with their RON spelling: integers below
/// 2^53 (exact in `f64`) that no scenario is expected to hold as a float.
const MARKERS: [(f64, &str); 3] = [
    (9_007_199_254_740_941.0, "NaN"),
    (9_007_199_254_740_931.0, "inf"),
    (9_007_199_254_740_921.0, "-inf"),
];

/// The marker of a non-finite `v`.
fn marker(v: f64) -> f64 {
    if v.is_nan() {
        MARKERS[0].0
    } else if v > 0.0 {
        MARKERS[1].0
    } else {
        MARKERS[2].0
    }
}

/// `text` with the markers spelled as the non-finite numbers they stand for (for messages).
fn unmark(text: &str) -> String {
    let mut out = text.to_string();
    for (m, name) in MARKERS {
        out = out.replace(&format!("{m:?}"), name);
        out = out.replace(&format!("{m}"), name);
    }
    out
}

/// Applies `assignments` (each `dotted.path=value`) to the scenario, in order.
pub fn apply(scenario: &Scenario, assignments: &[String]) -> Result<Scenario, ScenarioError> {
    if assignments.is_empty() {
        return Ok(scenario.clone());
    }
    let mut tree = serde_json::to_value(scenario).expect("scenario serialises to JSON");
    // the file's own non-finite numbers (JSON null in the tree) become markers
    let from_file = non_finite(scenario);
    for (path, v) in &from_file {
        if let Some(slot) = find_mut(&mut tree, path) {
            *slot = Value::from(marker(*v));
        }
    }
    let mut marked = !from_file.is_empty();
    for a in assignments {
        let Some((key, raw)) = a.split_once('=') else {
            return Err(ScenarioError::BadOverride {
                assignment: a.clone(),
                message: "expected KEY=VALUE, e.g. contact.damping_ratio=0.3".into(),
            });
        };
        let key = key.trim();
        let slot = find_mut(&mut tree, key).ok_or_else(|| ScenarioError::UnknownPath {
            key: key.into(),
            suggestions: nearest(&leaf_paths(&serde_json::to_value(scenario).unwrap()), key),
        })?;
        let raw = raw.trim();
        // a bare word for a text field (`description=inf`) is text, not a number
        let raw = if slot.is_string() && !raw.contains(['(', '[', '{']) {
            raw.to_string()
        } else {
            let (r, m) = mark_non_finite(raw);
            marked |= m;
            r
        };
        *slot = parse_value(&raw, slot);
        serde_json::from_value::<Scenario>(tree.clone()).map_err(|e| {
            ScenarioError::BadOverride {
                assignment: a.clone(),
                message: unmark(&format!("invalid value for `{key}`: {e}")),
            }
        })?;
    }
    let sc: Scenario = serde_json::from_value(tree).map_err(|e| ScenarioError::BadOverride {
        assignment: assignments.join(" "),
        message: unmark(&e.to_string()),
    })?;
    if !marked {
        return Ok(sc);
    }
    restore_non_finite(&sc).ok_or_else(|| ScenarioError::BadOverride {
        assignment: assignments.join(" "),
        message: "a value is not a finite number (NaN and infinities are refused)".into(),
    })
}

/// `raw` with each token outside quotes that reads as a non-finite number (`NaN`, `inf`,
/// `-inf`, `infinity`, any case) replaced by its marker, and whether there was one.
fn mark_non_finite(raw: &str) -> (String, bool) {
    let mut out = String::with_capacity(raw.len());
    let mut token = String::new();
    let mut quoted = false;
    let mut any = false;
    let mut flush = |token: &mut String, out: &mut String| {
        match token.parse::<f64>() {
            Ok(v) if !v.is_finite() => {
                out.push_str(&format!("{:?}", marker(v)));
                any = true;
            }
            _ => out.push_str(token),
        }
        token.clear();
    };
    for ch in raw.chars() {
        if quoted {
            out.push(ch);
            quoted = ch != '"';
        } else if ch == '"' || ch.is_whitespace() || "()[]{},:".contains(ch) {
            flush(&mut token, &mut out);
            out.push(ch);
            quoted = ch == '"';
        } else {
            token.push(ch);
        }
    }
    flush(&mut token, &mut out);
    (out, any)
}

/// The scenario with its markers made non-finite again, through RON text (which has `NaN` and
/// `inf`); None if RON cannot carry it back (it always can for the scenario's types).
fn restore_non_finite(sc: &Scenario) -> Option<Scenario> {
    let mut text = ron::to_string(sc).ok()?;
    for (m, name) in MARKERS {
        text = text.replace(&format!("{m:?}"), name);
    }
    ron::from_str(&text).ok()
}

/// Parses a command-line value: JSON first (numbers, booleans, arrays, null), RON enum variants
/// with fields `Name(a: 1, b: 2)`, RON-style tuples `(a, b)` as arrays, `Some(x)` as `x`, `None`
/// as null, anything else as a string.
fn parse_value(raw: &str, old: &Value) -> Value {
    let mut s = raw.to_string();
    if let Some(inner) = s.strip_prefix("Some(").and_then(|r| r.strip_suffix(')')) {
        s = inner.to_string();
    }
    if s == "None" {
        return Value::Null;
    }
    // a RON enum variant with fields, `Name(field: value, ...)`: `{"Name": {...}}`
    if let Some(open) = s.find('(') {
        let name = &s[..open];
        if s.ends_with(')')
            && name.starts_with(|c: char| c.is_ascii_uppercase())
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            if let Some(fields) = ron::from_str::<ron::Value>(&s[open..])
                .ok()
                .and_then(|v| serde_json::to_value(v).ok())
            {
                let mut m = serde_json::Map::new();
                m.insert(name.to_string(), fields);
                return Value::Object(m);
            }
        }
    }
    if s.starts_with('(') && s.ends_with(')') {
        s = format!("[{}]", &s[1..s.len() - 1]);
    }
    if let Ok(v) = serde_json::from_str::<Value>(&s) {
        return v;
    }
    let _ = old;
    Value::String(raw.to_string())
}

fn segments(key: &str) -> Vec<String> {
    let mut out = vec![];
    for part in key.split('.') {
        let mut rest = part;
        if let Some(b) = rest.find('[') {
            if b > 0 {
                out.push(rest[..b].to_string());
            }
            rest = &rest[b..];
            while let Some(stripped) = rest.strip_prefix('[') {
                let e = stripped.find(']').unwrap_or(stripped.len());
                out.push(stripped[..e].to_string());
                rest = stripped.get(e + 1..).unwrap_or("");
            }
        } else {
            out.push(rest.to_string());
        }
    }
    out
}

fn is_variant_wrapper(m: &serde_json::Map<String, Value>) -> Option<&String> {
    if m.len() == 1 {
        let k = m.keys().next().unwrap();
        if k.chars().next().is_some_and(|c| c.is_ascii_uppercase()) {
            return Some(k);
        }
    }
    None
}

fn find_mut<'a>(mut v: &'a mut Value, key: &str) -> Option<&'a mut Value> {
    for seg in segments(key) {
        loop {
            match v {
                Value::Object(m) => {
                    if m.contains_key(&seg) {
                        v = m.get_mut(&seg).unwrap();
                        break;
                    }
                    let w = is_variant_wrapper(m)?.clone();
                    v = m.get_mut(&w).unwrap();
                }
                Value::Array(a) => {
                    let k: usize = seg.parse().ok()?;
                    v = a.get_mut(k)?;
                    break;
                }
                _ => return None,
            }
        }
    }
    Some(v)
}

/// Every settable path of a tree (leaves and whole arrays), variant wrappers skipped.
pub fn leaf_paths(v: &Value) -> Vec<String> {
    fn walk(v: &Value, prefix: &str, out: &mut Vec<String>) {
        let join = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        match v {
            Value::Object(m) => {
                if let Some(w) = is_variant_wrapper(m) {
                    return walk(&m[w], prefix, out);
                }
                for (k, x) in m {
                    walk(x, &join(k), out);
                }
            }
            Value::Array(a) => {
                out.push(prefix.to_string());
                for (k, x) in a.iter().enumerate() {
                    if x.is_object() || x.is_array() {
                        walk(x, &join(&k.to_string()), out);
                    } else {
                        out.push(join(&k.to_string()));
                    }
                }
            }
            _ => out.push(prefix.to_string()),
        }
    }
    let mut out = vec![];
    walk(v, "", &mut out);
    out
}

fn nearest(paths: &[String], key: &str) -> String {
    let mut scored: Vec<(f64, &String)> = paths
        .iter()
        .map(|p| {
            let last_p = p.rsplit('.').next().unwrap_or(p);
            let last_k = key.rsplit('.').next().unwrap_or(key);
            let s = strsim::jaro_winkler(p, key).max(strsim::jaro_winkler(last_p, last_k));
            (s, p)
        })
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
    scored
        .iter()
        .take(4)
        .map(|(_, p)| p.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_tokens_are_marked_outside_quotes() {
        let (s, any) = mark_non_finite("[NaN, 1e-3, -inf, Infinity]");
        assert!(any);
        assert_eq!(
            s,
            "[9007199254740941.0, 1e-3, 9007199254740921.0, 9007199254740931.0]"
        );
        let (s, any) = mark_non_finite("Rate(flow_rate_m3_s: nan, initial_pressure_pa: 6e6)");
        assert!(
            any && s.contains("flow_rate_m3_s: 9007199254740941.0"),
            "{s}"
        );
        assert_eq!(mark_non_finite("\"inf\""), ("\"inf\"".to_string(), false));
        assert_eq!(mark_non_finite("Sphere"), ("Sphere".to_string(), false));
        assert_eq!(
            unmark("floating point `9007199254740931.0`"),
            "floating point `inf`"
        );
    }

    #[test]
    fn every_shipped_scenario_survives_the_ron_round_trip() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut n = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_some_and(|e| e == "ron") {
                let text = std::fs::read_to_string(&p).unwrap();
                let sc = crate::parse(&text, &p.display().to_string()).unwrap();
                assert_eq!(
                    restore_non_finite(&sc).as_ref(),
                    Some(&sc),
                    "{}",
                    p.display()
                );
                n += 1;
            }
        }
        assert!(n >= 14);
    }
}
