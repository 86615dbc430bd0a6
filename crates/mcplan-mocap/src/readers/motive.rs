//! OptiTrack Motive CSV exports (format 1.2x): a line of comma-separated key/value metadata,
//! then the Type, Name, ID, property and axis rows (the axis row starts with `Frame`), then one
//! row per frame. An empty cell means "not tracked". Rigid bodies give their position as a
//! point and their rotation (`X Y Z W`) as an orientation.

use std::collections::BTreeMap;

use crate::MocapError;
use crate::recording::{LengthUnit, OrientationTrack, ReadOptions, Recording, Track, UpAxis};

fn err(m: impl Into<String>) -> MocapError {
    MocapError::Motive(m.into())
}

/// Reads a Motive CSV export (y up unless told; units from `Length Units`).
pub fn read_motive(text: &str, options: &ReadOptions) -> Result<Recording, MocapError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(text.as_bytes());
    let mut rows: Vec<Vec<String>> = Vec::new();
    for r in reader.records() {
        let r = r.map_err(|e| err(MocapError::one_line(e)))?;
        rows.push(r.iter().map(|c| c.trim().to_string()).collect());
    }
    let meta = rows.first().ok_or_else(|| err("empty file"))?;
    if meta.first().map(String::as_str) != Some("Format Version") {
        return Err(err("the first line must be the metadata (Format Version, …)"));
    }
    let metadata: BTreeMap<&str, &str> = meta
        .chunks(2)
        .filter(|c| c.len() == 2)
        .map(|c| (c[0].as_str(), c[1].as_str()))
        .collect();
    let axis_row = rows
        .iter()
        .position(|r| r.first().map(String::as_str) == Some("Frame"))
        .ok_or_else(|| err("no header row starting with \"Frame\" (expected Type, Name, ID, property and axis rows after the metadata)"))?;
    if axis_row < 4 {
        return Err(err(format!(
            "only {} header rows before the axis row; expected Type, Name, ID and property rows",
            axis_row.saturating_sub(1)
        )));
    }
    let (types, names, properties, axes) = (
        &rows[axis_row - 4],
        &rows[axis_row - 3],
        &rows[axis_row - 1],
        &rows[axis_row],
    );
    if !types
        .iter()
        .skip(2)
        .any(|t| t.contains("Marker") || t.contains("Rigid Body"))
    {
        return Err(err(
            "the Type row (4 rows above \"Frame\") names no Marker or Rigid Body",
        ));
    }
    let get = |r: &Vec<String>, c: usize| r.get(c).map_or("", |s| s.as_str()).to_string();
    // (name, property) → axis letter → column.
    let mut groups: Vec<((String, String), BTreeMap<String, usize>)> = Vec::new();
    for c in 2..axes.len() {
        let (name, property, axis) = (get(names, c), get(properties, c), get(axes, c));
        if axis.is_empty() || name.is_empty() {
            continue; // marker quality, mean error: not geometry
        }
        let key = (name, property);
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => {
                g.1.insert(axis, c);
            }
            None => groups.push((key, BTreeMap::from([(axis, c)]))),
        }
    }
    let data = &rows[axis_row + 1..];
    if data.is_empty() {
        return Err(err("no data row"));
    }
    if let Some(declared) = metadata.get("Total Exported Frames")
        && declared.parse::<usize>().ok() != Some(data.len())
    {
        return Err(err(format!(
            "Total Exported Frames is {declared} but the file has {} frame rows (truncated?)",
            data.len()
        )));
    }
    // Motive writes every cell of a frame (an untracked one empty): a short row is a cut or
    // damaged file, not missing markers.
    if let Some(i) = data.iter().position(|r| r.len() != axes.len()) {
        return Err(err(format!(
            "line {}: {} of the {} cells of the axis row (a short or long row)",
            axis_row + 2 + i + 1,
            data[i].len(),
            axes.len()
        )));
    }
    // Every cell of a frame is a number or empty, the columns read below and the rest
    // (marker quality, mean error) alike: a NaN anywhere is a damaged export.
    for (i, row) in data.iter().enumerate() {
        if let Some(bad) = row
            .iter()
            .find(|c| !c.is_empty() && !c.parse::<f64>().is_ok_and(f64::is_finite))
        {
            return Err(err(format!("line {}: {bad:?} is not a number", axis_row + 2 + i + 1)));
        }
    }
    let number = |i: usize, c: usize| -> Result<f64, MocapError> {
        let s = data[i].get(c).map_or("", |s| s.as_str());
        if s.is_empty() {
            return Ok(f64::NAN);
        }
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| err(format!("line {}: {s:?} is not a number", axis_row + 2 + i + 1)))
    };
    let mut times = Vec::with_capacity(data.len());
    for i in 0..data.len() {
        let t = number(i, 1)?;
        if t.is_nan() {
            return Err(err(format!("line {}: no time", axis_row + 2 + i + 1)));
        }
        times.push(t);
    }
    let mut rec = Recording::new("motive", times);
    for ((name, property), cols) in &groups {
        let axis = |a: &str| cols.get(a).copied();
        match (property.as_str(), axis("X"), axis("Y"), axis("Z"), axis("W")) {
            ("Position", Some(x), Some(y), Some(z), _) => {
                let mut samples = Vec::with_capacity(data.len());
                for i in 0..data.len() {
                    let p = [number(i, x)?, number(i, y)?, number(i, z)?];
                    samples.push(if p.iter().any(|v| v.is_nan()) { [f64::NAN; 3] } else { p });
                }
                if rec.points.iter().any(|t| &t.name == name) {
                    return Err(err(format!("position of {name:?} listed twice")));
                }
                rec.points.push(Track {
                    name: name.clone(),
                    samples,
                });
            }
            ("Rotation", Some(x), Some(y), Some(z), Some(w)) => {
                let mut samples = Vec::with_capacity(data.len());
                for i in 0..data.len() {
                    let q = [number(i, x)?, number(i, y)?, number(i, z)?, number(i, w)?];
                    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                    samples.push(if n.is_finite() && n > 0.5 {
                        q.map(|v| v / n)
                    } else {
                        [f64::NAN; 4]
                    });
                }
                rec.orientations.push(OrientationTrack {
                    name: name.clone(),
                    samples,
                });
            }
            _ => {}
        }
    }
    if rec.points.is_empty() {
        return Err(err("no Position columns with X, Y and Z"));
    }
    let empty = rec.points.iter().filter(|t| t.missing() == t.samples.len()).count();
    if empty > 0 {
        rec.notes.push(format!("{empty} points are never tracked"));
    }
    let units_text = metadata.get("Length Units").copied();
    let unit = match (options.units, units_text.map(LengthUnit::parse)) {
        (Some(u), _) | (None, Some(Some(u))) => u,
        (None, None) => {
            // Exports before 1.2 have no such key; Motive's default unit is the metre.
            rec.notes
                .push("no Length Units: assumed metres (Motive's default)".into());
            LengthUnit::Metre
        }
        (None, Some(None)) => {
            return Err(err(format!(
                "Length Units {:?} not understood (expected Meters, Centimeters, Millimeters or Inches); set `units` in the mapping",
                units_text.unwrap_or_default()
            )));
        }
    };
    rec.normalise(unit, options.up.unwrap_or(UpAxis::Y));
    rec.validate().map_err(|e| err(e.to_string()))?;
    Ok(rec)
}
