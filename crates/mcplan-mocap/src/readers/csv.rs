//! A generic CSV: a header row with a `time` column (s) and `<point>_x`, `<point>_y`,
//! `<point>_z` columns; other columns are ignored. Units and up axis are the mapping's (default
//! metres, z up). An empty or `nan` cell is a missing sample.

use crate::MocapError;
use crate::recording::{LengthUnit, ReadOptions, Recording, Track, UpAxis};

fn err(m: impl Into<String>) -> MocapError {
    MocapError::Csv(m.into())
}

/// Reads a generic CSV recording. Rows must all have the header's width.
pub fn read_csv(text: &str, options: &ReadOptions) -> Result<Recording, MocapError> {
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| err(MocapError::one_line(e)))?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    let time = header
        .iter()
        .position(|h| h.eq_ignore_ascii_case("time"))
        .ok_or_else(|| err("no `time` column in the header row"))?;
    let mut points: Vec<(String, [usize; 3])> = Vec::new();
    for (c, h) in header.iter().enumerate() {
        let lower = h.to_ascii_lowercase();
        let Some(base) = lower.strip_suffix("_x").map(|_| &h[..h.len() - 2]) else {
            continue;
        };
        let find = |suffix: &str| {
            header.iter().position(|o| {
                o.len() == h.len()
                    && o.get(..o.len() - 2) == Some(base)
                    && o.get(o.len() - 2..).is_some_and(|s| s.eq_ignore_ascii_case(suffix))
            })
        };
        let (Some(y), Some(z)) = (find("_y"), find("_z")) else {
            return Err(err(format!("column {h:?} has no matching {base}_y and {base}_z")));
        };
        if points.iter().any(|p| p.0 == base) {
            return Err(err(format!("point {base:?} appears twice")));
        }
        points.push((base.to_string(), [c, y, z]));
    }
    if points.is_empty() {
        return Err(err("no `<point>_x, <point>_y, <point>_z` columns"));
    }
    let mut times = Vec::new();
    let mut samples: Vec<Vec<[f64; 3]>> = vec![Vec::new(); points.len()];
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| match e.kind() {
            csv::ErrorKind::UnequalLengths { pos, expected_len, len } => err(format!(
                "line {}: {len} fields, the header has {expected_len} (ragged row)",
                pos.as_ref().map_or(i + 2, |p| p.line() as usize)
            )),
            _ => err(MocapError::one_line(&e)),
        })?;
        let line = i + 2;
        let value = |c: usize| -> Result<f64, MocapError> {
            let s = record.get(c).unwrap_or("").trim();
            if s.is_empty() || s.eq_ignore_ascii_case("nan") {
                return Ok(f64::NAN);
            }
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(format!("line {line}, column {:?}: {s:?} is not a number", header[c])))
        };
        let t = value(time)?;
        if t.is_nan() {
            return Err(err(format!("line {line}: no time")));
        }
        times.push(t);
        for (k, (_, cols)) in points.iter().enumerate() {
            let p = [value(cols[0])?, value(cols[1])?, value(cols[2])?];
            samples[k].push(if p.iter().any(|v| v.is_nan()) { [f64::NAN; 3] } else { p });
        }
    }
    if times.is_empty() {
        return Err(err("no data row"));
    }
    let mut rec = Recording::new("csv", times);
    rec.points = points
        .into_iter()
        .zip(samples)
        .map(|((name, _), samples)| Track { name, samples })
        .collect();
    rec.normalise(
        options.units.unwrap_or(LengthUnit::Metre),
        options.up.unwrap_or(UpAxis::Z),
    );
    rec.validate().map_err(|e| err(e.to_string()))?;
    Ok(rec)
}
