//! JSON reading with errors that name the offending field.
//!
//! serde_json's own messages give a line and column but not the field, and it rejects the
//! `NaN`/`Infinity` tokens that Python's `json.dumps` writes. So model files are first parsed to a
//! [`serde_json::Value`] (retrying with such tokens quoted, so that the field holding one can be
//! named), then each field is read by hand with its JSON path in every error.

use crate::error::{MdpError, Result};
use serde_json::{Map, Value};

/// Parses `text` to a JSON object; `what` names the document in errors.
pub(crate) fn parse_object(text: &str, what: &str) -> Result<Map<String, Value>> {
    let value = match serde_json::from_str::<Value>(text) {
        Ok(v) => v,
        Err(strict) => match serde_json::from_str::<Value>(&quote_non_finite(text)) {
            // Only non-finite number tokens were wrong: the field readers will name them.
            Ok(v) => v,
            Err(_) => {
                let near = last_key_before(text, strict.line(), strict.column())
                    .map(|k| format!(" (near field `{k}`)"))
                    .unwrap_or_default();
                return Err(MdpError::Json(format!(
                    "malformed {what} JSON{near}: {strict}"
                )));
            }
        },
    };
    match value {
        Value::Object(map) => Ok(map),
        other => Err(MdpError::invalid(
            what,
            format!("expected a JSON object, got {}", type_name(&other)),
        )),
    }
}

/// Rejects keys not in `known`, naming the first unknown one with its path.
pub(crate) fn deny_unknown(map: &Map<String, Value>, path: &str, known: &[&str]) -> Result<()> {
    for key in map.keys() {
        if !known.contains(&key.as_str()) {
            return Err(MdpError::invalid(
                join(path, key),
                format!("unknown field; expected one of: {}", known.join(", ")),
            ));
        }
    }
    Ok(())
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

/// Reads a finite number.
pub(crate) fn as_f64(v: &Value, field: &str) -> Result<f64> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(MdpError::invalid(
            field,
            format!("expected a finite number, got {}", type_name(v)),
        )),
    }
}

/// Reads a non-negative integer that fits `u32`.
pub(crate) fn as_u32(v: &Value, field: &str) -> Result<u32> {
    if let Some(x) = v.as_u64() {
        return u32::try_from(x).map_err(|_| {
            MdpError::invalid(field, format!("{x} is too large (at most {})", u32::MAX))
        });
    }
    if let Some(x) = v.as_f64() {
        if x.is_finite() && x.fract() == 0.0 && x >= 0.0 && x <= f64::from(u32::MAX) {
            // 10.0 is accepted as 10; truncation cannot happen (checked above).
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            return Ok(x as u32);
        }
    }
    Err(MdpError::invalid(
        field,
        format!("expected a non-negative integer, got {}", describe(v)),
    ))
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

/// Reads an object.
pub(crate) fn as_object<'a>(v: &'a Value, field: &str) -> Result<&'a Map<String, Value>> {
    v.as_object().ok_or_else(|| {
        MdpError::invalid(field, format!("expected an object, got {}", type_name(v)))
    })
}

/// Reads an array of finite numbers.
pub(crate) fn as_f64_vec(v: &Value, field: &str) -> Result<Vec<f64>> {
    as_array(v, field)?
        .iter()
        .enumerate()
        .map(|(i, x)| as_f64(x, &format!("{field}[{i}]")))
        .collect()
}

fn describe(v: &Value) -> String {
    match v {
        Value::Number(n) => n.to_string(),
        other => type_name(other),
    }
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

    #[test]
    fn nan_token_is_quoted_and_then_named() {
        let m = parse_object(r#"{"probs": [NaN, 1.0]}"#, "model").unwrap();
        let err = as_f64_vec(&m["probs"], "probs").unwrap_err().to_string();
        assert!(err.contains("probs[0]") && err.contains("NaN"), "{err}");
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
    fn u32_rejects_negative_and_fraction() {
        assert!(as_u32(&serde_json::json!(-1), "n").is_err());
        assert!(as_u32(&serde_json::json!(1.5), "n").is_err());
        assert_eq!(as_u32(&serde_json::json!(10.0), "n").unwrap(), 10);
    }
}
