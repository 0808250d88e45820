//! One CSV row per trial (`trials*.csv`, readable with `pandas.read_csv`).
//!
//! Angles are degrees (people read the file); the pre-grasp angles are written with 3 decimals
//! and the end-grasp with 6, so rewriting a parsed row gives the same bytes.

use std::path::Path;

use serde::{Deserialize, Serialize, Serializer};

use crate::error::{Result, format_err};
use mogt_envs::grasp::{PreGrasp, SfrTrial, StopReason};

/// The CSV header line (without the newline).
pub const HEADER: &str = "pregrasp_id,trial,spread_deg,f12_deg,f3_deg,held,spilled,steps,ticks,stop,\
end_spread_deg,end_p1_deg,end_p2_deg,end_p3_deg,end_d1_deg,end_d2_deg,end_d3_deg,trace_offset,trace_len";

/// One trial's record.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRecord {
    /// Pre-grasp id in the sweep's grid.
    pub pregrasp_id: u32,
    /// Trial number at this pre-grasp (0-based).
    pub trial: u32,
    /// Pre-grasp spread, F1=F2 and F3 base angles, degrees (3 decimals).
    pub pregrasp_deg: [f64; 3],
    /// Objects held after the lift.
    pub held: u32,
    /// Objects spilled out of both bins.
    pub spilled: u32,
    /// SFR steps.
    pub steps: u32,
    /// Control ticks.
    pub ticks: u32,
    /// Why the SFR ended.
    pub stop: StopReason,
    /// End-grasp joints, degrees (6 decimals).
    pub end_grasp_deg: [f64; 7],
    /// Byte offset of this trial's trace block in the traces file.
    pub trace_offset: u64,
    /// Length of the trace block, bytes (0 when traces are off).
    pub trace_len: u32,
}

fn round(x: f64, d: i32) -> f64 {
    let s = 10f64.powi(d);
    (x * s).round() / s
}

fn fixed3<S: Serializer>(v: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:.3}"))
}

fn fixed6<S: Serializer>(v: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:.6}"))
}

/// The CSV row: the columns of [`HEADER`], in order (csv + serde read and write it).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Row {
    pregrasp_id: u32,
    trial: u32,
    #[serde(serialize_with = "fixed3")]
    spread_deg: f64,
    #[serde(serialize_with = "fixed3")]
    f12_deg: f64,
    #[serde(serialize_with = "fixed3")]
    f3_deg: f64,
    held: u32,
    spilled: u32,
    steps: u32,
    ticks: u32,
    stop: StopReason,
    #[serde(serialize_with = "fixed6")]
    end_spread_deg: f64,
    #[serde(serialize_with = "fixed6")]
    end_p1_deg: f64,
    #[serde(serialize_with = "fixed6")]
    end_p2_deg: f64,
    #[serde(serialize_with = "fixed6")]
    end_p3_deg: f64,
    #[serde(serialize_with = "fixed6")]
    end_d1_deg: f64,
    #[serde(serialize_with = "fixed6")]
    end_d2_deg: f64,
    #[serde(serialize_with = "fixed6")]
    end_d3_deg: f64,
    trace_offset: u64,
    trace_len: u32,
}

impl From<&TrialRecord> for Row {
    fn from(r: &TrialRecord) -> Self {
        let [spread_deg, f12_deg, f3_deg] = r.pregrasp_deg;
        let e = r.end_grasp_deg;
        Self {
            pregrasp_id: r.pregrasp_id,
            trial: r.trial,
            spread_deg,
            f12_deg,
            f3_deg,
            held: r.held,
            spilled: r.spilled,
            steps: r.steps,
            ticks: r.ticks,
            stop: r.stop,
            end_spread_deg: e[0],
            end_p1_deg: e[1],
            end_p2_deg: e[2],
            end_p3_deg: e[3],
            end_d1_deg: e[4],
            end_d2_deg: e[5],
            end_d3_deg: e[6],
            trace_offset: r.trace_offset,
            trace_len: r.trace_len,
        }
    }
}

impl From<Row> for TrialRecord {
    fn from(r: Row) -> Self {
        Self {
            pregrasp_id: r.pregrasp_id,
            trial: r.trial,
            pregrasp_deg: [r.spread_deg, r.f12_deg, r.f3_deg],
            held: r.held,
            spilled: r.spilled,
            steps: r.steps,
            ticks: r.ticks,
            stop: r.stop,
            end_grasp_deg: [
                r.end_spread_deg,
                r.end_p1_deg,
                r.end_p2_deg,
                r.end_p3_deg,
                r.end_d1_deg,
                r.end_d2_deg,
                r.end_d3_deg,
            ],
            trace_offset: r.trace_offset,
            trace_len: r.trace_len,
        }
    }
}

impl TrialRecord {
    /// The record of a finished trial (angles rounded as they are written).
    #[must_use]
    pub fn new(p: &PreGrasp, trial: u32, t: &SfrTrial, trace_offset: u64, trace_len: u32) -> Self {
        let (s, a, b) = p.degrees();
        Self {
            pregrasp_id: p.id,
            trial,
            pregrasp_deg: [round(s, 3), round(a, 3), round(b, 3)],
            held: t.held as u32,
            spilled: t.spilled as u32,
            steps: t.steps,
            ticks: t.ticks,
            stop: t.stop,
            end_grasp_deg: t.end_grasp.map(|v| round(v.to_degrees(), 6)).to_array(),
            trace_offset,
            trace_len,
        }
    }

    /// Appends the CSV line (with newline) to `out`.
    pub fn write_csv(&self, out: &mut String) {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        // Writing numbers and fixed words into memory cannot fail.
        let _ = w.serialize(Row::from(self));
        if let Ok(bytes) = w.into_inner() {
            out.push_str(&String::from_utf8_lossy(&bytes));
        }
    }
}

/// Parses a trials file's text: the header and every complete line. Returns the records and the
/// byte length of the complete part (a partial last line, left by a kill, is not counted).
///
/// # Errors
/// A missing or wrong header, or a malformed complete line (naming its line number).
pub fn parse_csv(text: &str, path: &Path) -> Result<(Vec<TrialRecord>, usize)> {
    let complete = text.rfind('\n').map_or(0, |i| i + 1);
    let body = &text[..complete];
    match body.lines().next() {
        None => return Ok((Vec::new(), 0)),
        Some(h) if h == HEADER => {}
        Some(h) => {
            return Err(format_err(
                path,
                format!("unexpected header {:?}", mogt_mdp::json::excerpt(h)),
            ));
        }
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(body.as_bytes());
    let mut records = Vec::new();
    for (i, row) in reader.deserialize::<Row>().enumerate() {
        let row = row.map_err(|e| {
            let line = e.position().map_or(i as u64 + 2, csv::Position::line);
            let msg = match e.kind() {
                csv::ErrorKind::Deserialize { err, .. } => match err.field() {
                    Some(f) => format!(
                        "bad {} ({err})",
                        HEADER.split(',').nth(f as usize).unwrap_or("field")
                    ),
                    None => err.to_string(),
                },
                csv::ErrorKind::UnequalLengths { len, .. } => {
                    format!("{len} fields, expected 19")
                }
                _ => e.to_string(),
            };
            format_err(path, format!("line {line}: {msg}"))
        })?;
        records.push(row.into());
    }
    Ok((records, complete))
}

/// Reads all records of a trials file.
///
/// # Errors
/// I/O or format errors.
pub fn read_csv(path: &Path) -> Result<Vec<TrialRecord>> {
    let text = std::fs::read_to_string(path).map_err(crate::error::io(path))?;
    Ok(parse_csv(&text, path)?.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_is_byte_exact() {
        let p = PreGrasp {
            id: 17,
            ..PreGrasp::from_degrees(40.0, 33.0, 9.0)
        };
        let t = SfrTrial {
            held: 3,
            spilled: 1,
            steps: 12,
            ticks: 15,
            stop: StopReason::Stalled,
            end_grasp: mogt_envs::world::HandConfig::from_array([
                0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7,
            ]),
            physics_steps: 400,
        };
        let r = TrialRecord::new(&p, 4, &t, 1234, 56);
        let mut line = String::new();
        r.write_csv(&mut line);
        let text = format!("{HEADER}\n{line}");
        let (back, n) = parse_csv(&text, Path::new("t.csv")).unwrap();
        assert_eq!(n, text.len());
        assert_eq!(back, vec![r.clone()]);
        let mut again = String::new();
        back[0].write_csv(&mut again);
        assert_eq!(again, line);
        assert!(line.starts_with("17,4,40.000,33.000,9.000,3,1,12,15,stalled,"));
    }

    #[test]
    fn partial_last_line_is_not_counted_and_bad_lines_fail() {
        let text =
            format!("{HEADER}\n0,0,0.000,30.000,0.000,1,0,3,3,stalled,0,1,2,3,4,5,6,0,0\n5,1,0.0");
        let (recs, n) = parse_csv(&text, Path::new("t.csv")).unwrap();
        assert_eq!(recs.len(), 1);
        assert_eq!(&text[n..], "5,1,0.0");
        let bad = format!("{HEADER}\n0,0,x\n");
        assert!(
            parse_csv(&bad, Path::new("t.csv"))
                .unwrap_err()
                .to_string()
                .contains("line 2")
        );
        assert!(parse_csv("a,b\n", Path::new("t.csv")).is_err());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn any_record_round_trips(
            id in 0u32..9000, trial in 0u32..1000, held in 0u32..40, spilled in 0u32..40,
            steps in 0u32..100_000, ticks in 0u32..100_000, stalled in any::<bool>(),
            pre in proptest::array::uniform3(0.0f64..180.0),
            end in proptest::array::uniform7(0.0f64..180.0),
            off in 16u64..u64::MAX / 2, len in 0u32..u32::MAX,
        ) {
            let r = TrialRecord {
                pregrasp_id: id, trial, held, spilled, steps, ticks,
                pregrasp_deg: pre.map(|v| round(v, 3)),
                stop: if stalled { StopReason::Stalled } else { StopReason::Completed },
                end_grasp_deg: end.map(|v| round(v, 6)),
                trace_offset: off, trace_len: len,
            };
            let mut line = String::new();
            r.write_csv(&mut line);
            let text = format!("{HEADER}\n{line}");
            let (back, n) = parse_csv(&text, Path::new("p.csv")).unwrap();
            prop_assert_eq!(n, text.len());
            let mut again = String::new();
            back[0].write_csv(&mut again);
            prop_assert_eq!(again, line);
        }

        #[test]
        fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
            let _ = parse_csv(&text, Path::new("p.csv"));
            let _ = parse_csv(&format!("{HEADER}\n{text}\n"), Path::new("p.csv"));
        }
    }
}
