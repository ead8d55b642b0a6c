//! The shared vectors of `schemas/vectors/` and their one matching rule
//! (schemas/vectors.schema.json; tests/vector_cases.py is the Python twin).
//!
//! match(expected, actual): numbers within the case's absolute tolerance; arrays element-wise
//! with equal length; objects over the expected keys only (extra keys in `actual` are ignored);
//! strings, booleans and null only the identical value.

use std::path::{Path, PathBuf};

use serde_json::Value;

use allocsvc_client::{Answer, Client, Error, Wait};

/// Tolerance of a case that names none.
pub const DEFAULT_TOLERANCE: f64 = 1e-9;

/// What a case expects.
#[derive(Debug, Clone, PartialEq)]
pub enum Expect {
    /// The reply must match this (an object, or an array for a batch).
    Reply(Value),
    /// The whole query must fail with this `error.code`.
    Error(String),
}

/// One case of a vector file.
#[derive(Debug, Clone)]
pub struct Case {
    /// File stem, e.g. `solve`.
    pub file: String,
    /// Position in the file's `cases`.
    pub index: usize,
    /// Key without prefix.
    pub key: String,
    pub description: String,
    /// Bytes to send: `raw_payload` verbatim, or `request` as JSON.
    pub payload: Vec<u8>,
    pub tolerance: f64,
    pub expect: Expect,
}

impl Case {
    /// `file[index]`, as the Python tests name it.
    pub fn id(&self) -> String {
        format!("{}[{}]", self.file, self.index)
    }
}

/// Every case of every `*.json` in `dir`, files in name order.
pub fn load_cases(dir: &Path) -> std::result::Result<Vec<Case>, String> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let mut cases = Vec::new();
    for path in files {
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let data: Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let stem = path
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let file_key = data["key"].as_str().ok_or(format!("{stem}: no key"))?;
        let list = data["cases"]
            .as_array()
            .ok_or(format!("{stem}: no cases"))?;
        for (index, case) in list.iter().enumerate() {
            let payload = match (case.get("raw_payload"), case.get("request")) {
                (Some(Value::String(raw)), _) => raw.as_bytes().to_vec(),
                (_, Some(request)) => serde_json::to_vec(request).expect("JSON serialises"),
                _ => return Err(format!("{stem}[{index}]: neither request nor raw_payload")),
            };
            let expect = match (case["expect"].get("error"), case["expect"].get("reply")) {
                (Some(Value::String(code)), _) => Expect::Error(code.clone()),
                (_, Some(reply)) => Expect::Reply(reply.clone()),
                _ => {
                    return Err(format!(
                        "{stem}[{index}]: expect has neither reply nor error"
                    ))
                }
            };
            cases.push(Case {
                file: stem.clone(),
                index,
                key: case["key"].as_str().unwrap_or(file_key).to_owned(),
                description: case["description"].as_str().unwrap_or_default().to_owned(),
                payload,
                tolerance: case["tolerance"].as_f64().unwrap_or(DEFAULT_TOLERANCE),
                expect,
            });
        }
    }
    Ok(cases)
}

fn short(value: &Value) -> String {
    let text = value.to_string();
    if text.len() > 200 {
        format!(
            "{}…",
            &text[..text.char_indices().nth(200).map_or(text.len(), |(i, _)| i)]
        )
    } else {
        text
    }
}

/// The matching rule: `Ok(())` or the JSON Pointer where `actual` departs from `expected`.
pub fn matches(expected: &Value, actual: &Value, tolerance: f64, path: &str) -> Result<(), String> {
    let here = if path.is_empty() { "/" } else { path };
    match expected {
        Value::Number(e) => {
            let e = e.as_f64().expect("a JSON number is an f64");
            match actual.as_f64() {
                Some(a) if (a - e).abs() <= tolerance => Ok(()),
                Some(a) => Err(format!("{here}: expected {e} ± {tolerance:e}, got {a}")),
                None => Err(format!(
                    "{here}: expected a number {e}, got {}",
                    short(actual)
                )),
            }
        }
        Value::Array(items) => {
            let Value::Array(got) = actual else {
                return Err(format!("{here}: expected an array, got {}", short(actual)));
            };
            if got.len() != items.len() {
                return Err(format!(
                    "{here}: expected {} items, got {}",
                    items.len(),
                    got.len()
                ));
            }
            for (i, (e, a)) in items.iter().zip(got).enumerate() {
                matches(e, a, tolerance, &format!("{path}/{i}"))?;
            }
            Ok(())
        }
        Value::Object(fields) => {
            let Value::Object(got) = actual else {
                return Err(format!("{here}: expected an object, got {}", short(actual)));
            };
            for (key, e) in fields {
                let Some(a) = got.get(key) else {
                    let keys: Vec<&String> = got.keys().collect();
                    return Err(format!("{here}: missing key {key:?} in {keys:?}"));
                };
                matches(e, a, tolerance, &format!("{path}/{key}"))?;
            }
            Ok(())
        }
        // Strings, booleans, null: only the identical value.
        _ if expected == actual => Ok(()),
        _ => Err(format!(
            "{here}: expected {}, got {}",
            short(expected),
            short(actual)
        )),
    }
}

/// Check one answer against the case: `Ok(())` or why not.
pub fn check(case: &Case, answer: &Answer) -> Result<(), String> {
    match (&case.expect, answer) {
        (Expect::Error(code), Err(body)) if body.code.as_str() == code => Ok(()),
        (Expect::Error(code), Err(body)) => Err(format!(
            "expected error {code}, got error {}: {}",
            body.code, body.message
        )),
        (Expect::Error(code), Ok(bytes)) => Err(format!(
            "expected error {code}, got a reply: {}",
            String::from_utf8_lossy(&bytes[..bytes.len().min(200)])
        )),
        (Expect::Reply(_), Err(body)) => Err(format!(
            "expected a reply, got error {}: {}",
            body.code, body.message
        )),
        (Expect::Reply(expected), Ok(bytes)) => {
            let actual: Value =
                serde_json::from_slice(bytes).map_err(|e| format!("reply is not JSON: {e}"))?;
            matches(expected, &actual, case.tolerance, "")
        }
    }
}

/// The result of one case.
#[derive(Debug, Clone)]
pub enum Outcome {
    Passed,
    Failed(String),
    /// The answering instance does not serve the case's key (its `info.keys` lacks it).
    Skipped(String),
}

/// Counts of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summary {
    pub passed: usize,
    pub failed: usize,
    pub skipped: usize,
}

impl Summary {
    /// `N passed, M failed` (`, K skipped` when some were).
    pub fn line(&self) -> String {
        let mut line = format!("{} passed, {} failed", self.passed, self.failed);
        if self.skipped > 0 {
            line += &format!(", {} skipped", self.skipped);
        }
        line
    }
}

/// Run every case against the service behind `client`, calling `report` after each.
pub fn run(client: &Client, cases: &[Case], mut report: impl FnMut(&Case, &Outcome)) -> Summary {
    // The keys the service serves (motion/plan may come later): ask its info once.
    let served: Option<Vec<String>> = client.info().wait().ok().map(|info| info.keys);
    let mut summary = Summary::default();
    for case in cases {
        let full = client.full_key(&case.key);
        let outcome = if served.as_ref().is_some_and(|keys| !keys.contains(&full)) {
            Outcome::Skipped(format!("the service does not serve {full}"))
        } else {
            match client.query_raw(&case.key, &case.payload).wait() {
                Ok(answer) => match check(case, &answer) {
                    Ok(()) => Outcome::Passed,
                    Err(why) => Outcome::Failed(why),
                },
                Err(e @ (Error::Timeout(_) | Error::NoService(_) | Error::Transport(_))) => {
                    Outcome::Failed(format!("no answer: {e}"))
                }
                Err(e) => Outcome::Failed(e.to_string()),
            }
        };
        match outcome {
            Outcome::Passed => summary.passed += 1,
            Outcome::Failed(_) => summary.failed += 1,
            Outcome::Skipped(_) => summary.skipped += 1,
        }
        report(case, &outcome);
    }
    summary
}

/// `schemas/vectors` of the allocsvc checkout: `$ALLOCSVC_VECTORS`, or the first
/// `schemas/vectors` found walking up from the current directory, then from this crate's source.
pub fn default_dir() -> Option<PathBuf> {
    if let Ok(dir) = std::env::var("ALLOCSVC_VECTORS") {
        return Some(PathBuf::from(dir));
    }
    let starts = [
        std::env::current_dir().ok(),
        Some(PathBuf::from(env!("CARGO_MANIFEST_DIR"))),
    ];
    for start in starts.into_iter().flatten() {
        for dir in start.ancestors() {
            let candidate = dir.join("schemas").join("vectors");
            if candidate.is_dir() {
                return Some(candidate);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use allocsvc_client::ErrorBody;
    use serde_json::json;

    fn ok(e: Value, a: Value) -> bool {
        matches(&e, &a, 1e-9, "").is_ok()
    }

    #[test]
    fn numbers_match_within_tolerance() {
        assert!(ok(json!(1.0), json!(1.0 + 5e-10)));
        assert!(!ok(json!(1.0), json!(1.0 + 2e-9)));
        assert!(ok(json!(2), json!(2.0)));
        assert!(matches(&json!(1.0), &json!(1.05), 0.1, "").is_ok());
        assert!(!ok(json!(1), json!("1")));
        assert!(!ok(json!(0), json!(false)));
    }

    #[test]
    fn arrays_need_equal_length() {
        assert!(ok(json!([1, 2]), json!([1, 2])));
        assert!(!ok(json!([1, 2]), json!([1, 2, 3])));
        assert!(!ok(json!([1]), json!({"0": 1})));
    }

    #[test]
    fn objects_match_over_expected_keys_only() {
        assert!(ok(json!({"a": 1}), json!({"a": 1, "b": 2})));
        assert!(!ok(json!({"a": 1, "c": 3}), json!({"a": 1})));
        let err = matches(
            &json!({"x": {"y": [0, 1]}}),
            &json!({"x": {"y": [0, 2]}}),
            1e-9,
            "",
        );
        assert!(err.unwrap_err().starts_with("/x/y/1:"));
    }

    #[test]
    fn strings_booleans_null_exactly() {
        assert!(ok(json!("optimal"), json!("optimal")));
        assert!(!ok(json!("optimal"), json!("infeasible")));
        assert!(ok(json!(null), json!(null)));
        assert!(!ok(json!(null), json!(0)));
        assert!(!ok(json!(true), json!(1)));
    }

    #[test]
    fn error_expectations_compare_the_code() {
        let case = Case {
            file: "t".into(),
            index: 0,
            key: "solve".into(),
            description: String::new(),
            payload: b"{".to_vec(),
            tolerance: 1e-9,
            expect: Expect::Error("invalid_json".into()),
        };
        let body = |code: &str| -> ErrorBody {
            serde_json::from_value(json!({"code": code, "message": "m"})).unwrap()
        };
        assert!(check(&case, &Err(body("invalid_json"))).is_ok());
        assert!(check(&case, &Err(body("invalid_request"))).is_err());
        assert!(check(&case, &Ok(b"{}".to_vec())).is_err());
    }

    #[test]
    fn the_shared_vectors_load() {
        let dir = default_dir().expect("schemas/vectors");
        let cases = load_cases(&dir).expect("vectors load");
        assert!(cases.iter().any(|c| c.key == "solve"));
        assert!(cases.iter().any(|c| c.key == "decompose"));
        assert!(cases.iter().any(|c| matches!(c.expect, Expect::Error(_))));
    }
}
