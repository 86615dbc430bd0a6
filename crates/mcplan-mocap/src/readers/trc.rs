//! TRC, OpenSim's marker format: a `PathFileType` line, a line of keys and one of values
//! (`DataRate`, `NumFrames`, `NumMarkers`, `Units`, …), the names row (each marker spans three
//! tab columns), the `X1 Y1 Z1 …` row, then `Frame# Time x y z …` rows; an empty cell is a
//! missing sample.

use crate::MocapError;
use crate::recording::{LengthUnit, ReadOptions, Recording, Track, UpAxis};

fn err(m: impl Into<String>) -> MocapError {
    MocapError::Trc(m.into())
}

/// Reads a TRC file (y up unless told otherwise, units from its `Units` key).
pub fn read_trc(text: &str, options: &ReadOptions) -> Result<Recording, MocapError> {
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() < 5 || !lines[0].starts_with("PathFileType") {
        return Err(err(
            "not a TRC file (the first line must start with PathFileType, then 4 header lines)",
        ));
    }
    let keys: Vec<&str> = lines[1].split('\t').map(str::trim).collect();
    let values: Vec<&str> = lines[2].split('\t').map(str::trim).collect();
    let value = |k: &str| {
        keys.iter()
            .position(|x| x.eq_ignore_ascii_case(k))
            .and_then(|i| values.get(i).copied())
    };
    let declared_markers = value("NumMarkers").and_then(|v| v.parse::<usize>().ok());
    let declared_frames = value("NumFrames").and_then(|v| v.parse::<usize>().ok());
    let unit_text = value("Units").unwrap_or("");
    let names_row: Vec<&str> = lines[3].split('\t').collect();
    if names_row.len() < 3 || !names_row[0].trim().eq_ignore_ascii_case("Frame#") {
        return Err(err("line 4 must be the names row (Frame#, Time, marker names)"));
    }
    let names: Vec<String> = names_row[2..]
        .iter()
        .map(|s| s.trim())
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect();
    if names.is_empty() {
        return Err(err("no marker name on line 4"));
    }
    if let Some(n) = declared_markers
        && n != names.len()
    {
        return Err(err(format!(
            "NumMarkers is {n} but line 4 names {} markers",
            names.len()
        )));
    }
    let mut times = Vec::new();
    let mut samples: Vec<Vec<[f64; 3]>> = vec![Vec::new(); names.len()];
    let mut width: Option<usize> = None;
    for (i, line) in lines.iter().enumerate().skip(5) {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split('\t').map(str::trim).collect();
        let cell = |k: usize| cells.get(k).copied().unwrap_or("");
        if !cell(0).parse::<f64>().is_ok_and(f64::is_finite) {
            return Err(err(format!(
                "line {}: frame number {:?} is not a number",
                i + 1,
                cell(0)
            )));
        }
        let t: f64 = cell(1)
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| err(format!("line {}: time {:?} is not a number", i + 1, cell(1))))?;
        // A missing marker is written as empty cells, so a row never has fewer cells than
        // the markers need: a short row is a cut or damaged file.
        if cells.len() < 2 + 3 * names.len() {
            return Err(err(format!(
                "line {}: {} cells, {} markers need {} (a short row)",
                i + 1,
                cells.len(),
                names.len(),
                2 + 3 * names.len()
            )));
        }
        // Every row as wide as the first: a cell lost inside a row shifts every later value.
        if let Some(w) = width
            && w != cells.len()
        {
            return Err(err(format!(
                "line {}: {} cells, the first data row has {w} (a short or long row)",
                i + 1,
                cells.len()
            )));
        }
        width = Some(cells.len());
        let used = cells.iter().rposition(|c| !c.is_empty()).map_or(0, |k| k + 1);
        if used > 2 + 3 * names.len() {
            return Err(err(format!(
                "line {}: {} values for {} markers",
                i + 1,
                used - 2,
                names.len()
            )));
        }
        times.push(t);
        for (m, track) in samples.iter_mut().enumerate() {
            let mut p = [f64::NAN; 3];
            let mut empty = 0;
            for (a, v) in p.iter_mut().enumerate() {
                let c = cell(2 + 3 * m + a);
                if c.is_empty() {
                    empty += 1;
                    continue;
                }
                *v = c
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| err(format!("line {}: {} {:?} is not a number", i + 1, names[m], c)))?;
            }
            if empty > 0 {
                p = [f64::NAN; 3];
            }
            track.push(p);
        }
    }
    if times.is_empty() {
        return Err(err("no data row"));
    }
    let mut rec = Recording::new("trc", times);
    if let Some(n) = declared_frames
        && n != rec.frames()
    {
        return Err(err(format!(
            "NumFrames is {n} but the file has {} data rows (truncated?)",
            rec.frames()
        )));
    }
    let unit = match (options.units, LengthUnit::parse(unit_text)) {
        (Some(u), _) | (None, Some(u)) => u,
        (None, None) => {
            return Err(err(format!(
                "Units {unit_text:?} not understood; set `units` in the mapping"
            )));
        }
    };
    rec.points = names
        .into_iter()
        .zip(samples)
        .map(|(name, samples)| Track { name, samples })
        .collect();
    rec.normalise(unit, options.up.unwrap_or(UpAxis::Y));
    rec.validate().map_err(|e| err(e.to_string()))?;
    Ok(rec)
}
