//! JSON reading with errors that name the offending field.
//!
//! serde_json's own messages give a line and column but not the field, and it rejects the
//! `NaN`/`Infinity` tokens that Python's `json.dumps` writes. So model files are first parsed to a
//! [`serde_json::Value`] (retrying with such tokens quoted, so that the field holding one can be
//! named), then each field is read by hand with its JSON path in every error. Serde-derived
//! configs are read with [`from_json`], whose errors carry the field path too. Duplicate keys are
//! rejected in both: JSON leaves them undefined and serde_json would keep the last one.

use std::cell::RefCell;
use std::collections::HashSet;

use crate::error::{MdpError, Result};
use serde::de::{DeserializeOwned, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};

/// Longest value quoted in an error message, characters; longer ones are cut with `...`.
const QUOTE_MAX: usize = 80;

/// `s` for an error message: cut to a readable length, so a huge input is not echoed back.
#[must_use]
pub fn excerpt(s: &str) -> String {
    match s.char_indices().nth(QUOTE_MAX) {
        Some((i, _)) => format!("{}... ({} bytes)", &s[..i], s.len()),
        None => s.to_string(),
    }
}

/// Parses a serde type from `text`; `what` names the document. Errors name the field path
/// (`scene.pile.count`, `actions[0].probs[2]`), including for the `NaN`/`Infinity` tokens that
/// Python's `json.dumps` writes; duplicate keys are rejected.
///
/// # Errors
/// [`MdpError::Json`] for malformed text, [`MdpError::Invalid`] naming the field otherwise.
pub fn from_json<T: DeserializeOwned>(text: &str, what: &str) -> Result<T> {
    match deserialize_at_path::<T>(text) {
        Ok(value) => {
            reject_duplicate_keys(text)?;
            Ok(value)
        }
        Err((_, e)) if e.is_syntax() || e.is_eof() => Err(syntax_error(text, what, &e)),
        Err((path, e)) => Err(field_error(&path, &e, what)),
    }
}

/// `T` from `text`, or serde_path_to_error's path (empty at the top level) with the error.
fn deserialize_at_path<T: DeserializeOwned>(
    text: &str,
) -> std::result::Result<T, (String, serde_json::Error)> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        (path, e.into_inner())
    })?;
    de.end().map_err(|e| (String::new(), e))?;
    Ok(value)
}

/// The error of text that is not JSON: a bare non-finite number token named by its field, or
/// the parser's message with the nearest field before the fault.
fn syntax_error(text: &str, what: &str, strict: &serde_json::Error) -> MdpError {
    if let Ok(v) = serde_json::from_str::<Value>(&quote_non_finite(text)) {
        if let Some((path, token)) = first_non_finite(&v, String::new()) {
            return MdpError::invalid(
                path,
                format!("expected a finite number, got {token} (JSON has no NaN or Infinity)"),
            );
        }
    }
    let near = last_key_before(text, strict.line(), strict.column())
        .map(|k| format!(" (near field `{k}`)"))
        .unwrap_or_default();
    MdpError::Json(format!("malformed {what} JSON{near}: {strict}"))
}

/// A data error at `path` as [`MdpError::Invalid`]; a missing, unknown or repeated field is
/// named by its own path (`actions[0].probs`), not its parent's.
fn field_error(path: &str, e: &serde_json::Error, what: &str) -> MdpError {
    let msg = e.to_string();
    let named = ["missing field `", "unknown field `", "duplicate field `"]
        .iter()
        .find_map(|p| msg.strip_prefix(p))
        .and_then(|rest| rest.split('`').next());
    let field = match named {
        // serde_path_to_error has already entered an unknown key, not a missing one.
        Some(key) if path == key || path.ends_with(&format!(".{key}")) => path.to_string(),
        Some(key) => join(path, &excerpt(key)),
        None if path.is_empty() => what.to_string(),
        None => path.to_string(),
    };
    MdpError::invalid(field, msg)
}

/// The path and token of the first non-finite number (quoted by [`quote_non_finite`]) in `v`.
fn first_non_finite(v: &Value, path: String) -> Option<(String, String)> {
    match v {
        Value::String(s) if is_non_finite_token(s) => Some((path, s.clone())),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_non_finite(x, format!("{path}[{i}]"))),
        Value::Object(map) => map
            .iter()
            .find_map(|(k, x)| first_non_finite(x, join(&path, k))),
        _ => None,
    }
}

/// Accepts a non-negative integer, also written as an integral float (`10.0`, as numpy and
/// some JSON writers give it).
///
/// # Errors
/// Anything else, or a value over `u32::MAX`.
pub fn de_u32<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<u32, D::Error> {
    de_u32_max(d, u32::MAX)
}

/// As [`de_u32`], with the limit `max` named in the error.
///
/// # Errors
/// Anything but a non-negative integer of at most `max`.
pub fn de_u32_max<'de, D: serde::Deserializer<'de>>(
    d: D,
    max: u32,
) -> std::result::Result<u32, D::Error> {
    let x = <f64 as serde::Deserialize>::deserialize(d)?;
    if !(x.is_finite() && x.fract() == 0.0 && x >= 0.0) {
        return Err(serde::de::Error::custom(format!(
            "expected a non-negative integer, got {x}"
        )));
    }
    if x > f64::from(max) {
        return Err(serde::de::Error::custom(format!(
            "{x} is too large (at most {max})"
        )));
    }
    // Integral and in range (checked above): the cast is exact.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Ok(x as u32)
}

/// Fails with the path of the first key that appears twice in one object of `text` (which must
/// already be known to parse, possibly after [`quote_non_finite`]).
fn reject_duplicate_keys(text: &str) -> Result<()> {
    let found = RefCell::new(None);
    let seed = NoDuplicates {
        path: String::new(),
        found: &found,
    };
    // Syntax errors are left to the real parse, which names the nearest field.
    let _ = seed.deserialize(&mut serde_json::Deserializer::from_str(text));
    match found.into_inner() {
        Some(path) => Err(MdpError::invalid(
            path,
            "duplicate key (each field may appear once)",
        )),
        None => Ok(()),
    }
}

/// Walks a JSON document, recording the path of the first duplicated key.
struct NoDuplicates<'a> {
    path: String,
    found: &'a RefCell<Option<String>>,
}

impl<'de> DeserializeSeed<'de> for NoDuplicates<'_> {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> std::result::Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for NoDuplicates<'_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> std::result::Result<(), E> {
        Ok(())
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<(), A::Error> {
        let mut i = 0usize;
        loop {
            let child = NoDuplicates {
                path: format!("{}[{i}]", self.path),
                found: self.found,
            };
            if seq.next_element_seed(child)?.is_none() {
                return Ok(());
            }
            i += 1;
        }
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            let path = join(&self.path, &excerpt(&key));
            if !seen.insert(key) {
                *self.found.borrow_mut() = Some(path);
                return Err(serde::de::Error::custom("duplicate key"));
            }
            map.next_value_seed(NoDuplicates {
                path,
                found: self.found,
            })?;
        }
        Ok(())
    }
}

/// Parses `text` to a JSON object; `what` names the document in errors.
pub(crate) fn parse_object(text: &str, what: &str) -> Result<Map<String, Value>> {
    let value = match serde_json::from_str::<Value>(text) {
        Ok(v) => {
            reject_duplicate_keys(text)?;
            v
        }
        Err(strict) => {
            let quoted = quote_non_finite(text);
            match serde_json::from_str::<Value>(&quoted) {
                // Only non-finite number tokens were wrong: the field readers will name them.
                Ok(v) => {
                    reject_duplicate_keys(&quoted)?;
                    v
                }
                Err(_) => {
                    let near = last_key_before(text, strict.line(), strict.column())
                        .map(|k| format!(" (near field `{k}`)"))
                        .unwrap_or_default();
                    return Err(MdpError::Json(format!(
                        "malformed {what} JSON{near}: {strict}"
                    )));
                }
            }
        }
    };
    match value {
        Value::Object(map) => Ok(map),
        other => Err(MdpError::invalid(
            what,
            format!("expected a JSON object, got {}", type_name(&other)),
        )),
    }
}

/// `path.key`, or `key` at the top level.
pub(crate) fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// A readable name of a JSON value's type (non-finite tokens, quoted on retry, show as such).
pub(crate) fn type_name(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(_) => "a boolean".into(),
        Value::Number(_) => "a number".into(),
        Value::String(s) if is_non_finite_token(s) => s.clone(),
        Value::String(_) => "a string".into(),
        Value::Array(_) => "an array".into(),
        Value::Object(_) => "an object".into(),
    }
}

/// Reads a string.
pub(crate) fn as_str<'a>(v: &'a Value, field: &str) -> Result<&'a str> {
    match v {
        Value::String(s) if !is_non_finite_token(s) => Ok(s),
        _ => Err(MdpError::invalid(
            field,
            format!("expected a string, got {}", type_name(v)),
        )),
    }
}

/// Reads an array.
pub(crate) fn as_array<'a>(v: &'a Value, field: &str) -> Result<&'a Vec<Value>> {
    v.as_array()
        .ok_or_else(|| MdpError::invalid(field, format!("expected an array, got {}", type_name(v))))
}

const NON_FINITE: [&str; 6] = ["-Infinity", "Infinity", "-NaN", "NaN", "-inf", "inf"];

fn is_non_finite_token(s: &str) -> bool {
    NON_FINITE.contains(&s)
}

/// Quotes bare `NaN`/`Infinity` tokens outside strings so the document parses.
fn quote_non_finite(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 16);
    let mut in_string = false;
    let mut escaped = false;
    let mut rest = text;
    while let Some(c) = rest.chars().next() {
        if in_string {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
            rest = &rest[c.len_utf8()..];
            continue;
        }
        if c == '"' {
            in_string = true;
            out.push(c);
            rest = &rest[1..];
            continue;
        }
        if let Some(tok) = NON_FINITE.iter().find(|t| rest.starts_with(**t)) {
            out.push('"');
            out.push_str(tok);
            out.push('"');
            rest = &rest[tok.len()..];
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// The last `"key":` that starts before (line, column), 1-based as serde_json reports them.
fn last_key_before(text: &str, line: usize, column: usize) -> Option<String> {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            offset += column.min(l.len());
            break;
        }
        offset += l.len();
    }
    let head = text.get(..offset.min(text.len()))?;
    let mut best = None;
    let bytes = head.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'"' {
            let start = i + 1;
            let mut j = start;
            while j < bytes.len() && bytes[j] != b'"' {
                if bytes[j] == b'\\' {
                    j += 1;
                }
                j += 1;
            }
            if j >= bytes.len() {
                break;
            }
            let mut k = j + 1;
            while k < bytes.len() && bytes[k].is_ascii_whitespace() {
                k += 1;
            }
            if k < bytes.len() && bytes[k] == b':' {
                best = head.get(start..j).map(str::to_string);
            }
            i = j + 1;
        } else {
            i += 1;
        }
    }
    best
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;

    /// The message of the error `text` must give.
    fn message<T: DeserializeOwned + std::fmt::Debug>(text: &str, what: &str) -> String {
        from_json::<T>(text, what).unwrap_err().to_string()
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Probs {
        probs: Vec<f64>,
        #[serde(default, deserialize_with = "de_u32")]
        n: u32,
    }

    #[test]
    fn nan_token_is_named_by_its_field() {
        let err = message::<Probs>(r#"{"probs": [1.0, NaN]}"#, "model");
        assert!(err.contains("`probs[1]`") && err.contains("NaN"), "{err}");
        let err = message::<Probs>(r#"{"probs": [-Infinity]}"#, "model");
        assert!(
            err.contains("`probs[0]`") && err.contains("-Infinity"),
            "{err}"
        );
    }

    #[test]
    fn missing_and_unknown_fields_are_named_by_their_own_path() {
        let err = message::<Outer>(r#"{"inner": {}}"#, "config");
        assert!(err.contains("for `inner.count`:"), "{err}");
        let err = message::<Probs>(r#"{"probs": [], "colour": 1}"#, "model");
        assert!(err.contains("for `colour`:"), "{err}");
        let err = message::<Outer>(r#"{"inner": {"count": 1, "size": 2}}"#, "config");
        assert!(err.contains("for `inner.size`:"), "{err}");
        let err = message::<Probs>("1", "model");
        assert!(err.contains("`model`"), "{err}");
    }

    #[test]
    fn strings_containing_nan_are_left_alone() {
        assert_eq!(quote_non_finite(r#"{"a":"NaN x"}"#), r#"{"a":"NaN x"}"#);
    }

    #[test]
    fn malformed_json_names_the_nearest_field() {
        let err = parse_object("{\"n\": 10,\n \"discount\": 0.9.5}", "model")
            .unwrap_err()
            .to_string();
        assert!(err.contains("discount"), "{err}");
    }

    #[test]
    fn non_object_is_rejected() {
        assert!(parse_object("[1]", "model").is_err());
    }

    #[test]
    fn u32_accepts_integral_floats_and_rejects_the_rest() {
        let n = |v: &str| from_json::<Probs>(&format!(r#"{{"probs": [], "n": {v}}}"#), "m");
        assert_eq!(n("10.0").unwrap().n, 10);
        assert_eq!(n("7").unwrap().n, 7);
        for bad in ["-1", "1.5", "1e12", "\"3\"", "NaN"] {
            let err = n(bad).unwrap_err().to_string();
            assert!(err.contains("`n`"), "{bad}: {err}");
        }
    }

    #[test]
    fn duplicate_keys_are_rejected_with_their_path() {
        let err = parse_object(r#"{"n": 10, "n": 20}"#, "model")
            .unwrap_err()
            .to_string();
        assert!(err.contains("`n`") && err.contains("duplicate"), "{err}");
        let err = parse_object(r#"{"a": [{"x": NaN, "x": 1}]}"#, "model")
            .unwrap_err()
            .to_string();
        assert!(err.contains("a[0].x"), "{err}");
        assert!(parse_object(r#"{"a": {"x": 1}, "b": {"x": 1}}"#, "model").is_ok());
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        inner: Inner,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        count: u32,
    }

    #[test]
    fn serde_errors_name_the_field_path() {
        let err = message::<Outer>(r#"{"inner": {"count": -1}}"#, "config");
        assert!(err.contains("`inner.count`"), "{err}");
        let err = message::<Outer>(r#"{"inner": {"count": 1}} x"#, "config");
        assert!(err.contains("malformed config JSON"), "{err}");
        let err = message::<Outer>(r#"{"inner": {"count": 1, "count": 2}}"#, "config");
        assert!(
            err.contains("inner.count") && err.contains("duplicate"),
            "{err}"
        );
    }

    #[test]
    fn long_values_are_cut_in_messages() {
        let long = "x".repeat(10_000);
        let e = excerpt(&long);
        assert!(e.len() < 120 && e.ends_with("(10000 bytes)"), "{e}");
        assert_eq!(excerpt("BEPG"), "BEPG");
    }
}
