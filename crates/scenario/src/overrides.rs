//! `--set KEY=VALUE` overrides by dotted path.
//!
//! The scenario is converted to a JSON tree, the value at the path replaced, and the tree
//! converted back, so every field of every case can be overridden without per-field code. Enum
//! variant wrappers (`setup: RestitutionDry(...)`) are transparent in paths: `setup.radius_m`.

use crate::error::ScenarioError;
use crate::format::Scenario;
use serde_json::Value;

/// Applies `assignments` (each `dotted.path=value`) to the scenario, in order.
pub fn apply(scenario: &Scenario, assignments: &[String]) -> Result<Scenario, ScenarioError> {
    if assignments.is_empty() {
        return Ok(scenario.clone());
    }
    let mut tree = serde_json::to_value(scenario).expect("scenario serialises to JSON");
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
        *slot = parse_value(raw.trim(), slot);
        serde_json::from_value::<Scenario>(tree.clone()).map_err(|e| {
            ScenarioError::BadOverride {
                assignment: a.clone(),
                message: format!("invalid value for `{key}`: {e}"),
            }
        })?;
    }
    serde_json::from_value(tree).map_err(|e| ScenarioError::BadOverride {
        assignment: assignments.join(" "),
        message: e.to_string(),
    })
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
