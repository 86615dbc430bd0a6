//! `mcplan detect`: a motion-capture recording → its contact sequence (thesis §5.1), printed as
//! a table and written as JSON or TOML with --out.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result, bail};
use mcplan_mocap::{Detection, DetectionSettings, contact_sequence_from_file};

/// What `mcplan detect` was asked.
pub struct Options<'a> {
    /// The recording.
    pub mocap: &'a Path,
    /// A shipped mapping name or a mapping TOML path.
    pub mapping: &'a str,
    /// A built-in scene or a scene TOML path; none: surfaces from rest plateaus.
    pub scene: Option<&'a str>,
    /// Where to write the sequence (`.json` or `.toml`).
    pub out: Option<&'a Path>,
}

/// Runs the detection and returns the table.
pub fn run(o: &Options<'_>) -> Result<String> {
    let mapping = crate::io::load_mapping(o.mapping)?;
    let scene = o.scene.map(crate::io::load_scene).transpose()?;
    // Check the output's extension before the work, so a typo costs nothing.
    let format = match o.out {
        None => None,
        Some(p) => Some(match p.extension().and_then(|e| e.to_str()) {
            Some("json") => OutFormat::Json,
            Some("toml") => OutFormat::Toml,
            _ => bail!("--out {}: the extension must be .json or .toml", p.display()),
        }),
    };
    let d = contact_sequence_from_file(o.mocap, &mapping, scene.as_ref(), &DetectionSettings::default())
        .with_context(|| format!("{}", o.mocap.display()))?;
    if let (Some(path), Some(format)) = (o.out, format) {
        let text = match format {
            OutFormat::Json => serde_json::to_string_pretty(&d.sequence)? + "\n",
            OutFormat::Toml => toml::to_string(&d.sequence).context("cannot write the sequence as TOML")?,
        };
        // Written whole to a sibling and renamed: a failure never leaves half a file.
        let tmp = path.with_extension("partial");
        std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
        std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(table(&d, o.out))
}

enum OutFormat {
    Json,
    Toml,
}

fn table(d: &Detection, out: Option<&Path>) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{}: {} states; ground at z = {:.3} m in the recording",
        d.sequence.source,
        d.phases.len(),
        d.ground_height
    );
    for s in &d.surfaces {
        let _ = writeln!(
            t,
            "surface {:<10} {:>6.3} m above ground{}",
            s.surface.name,
            s.height_above_ground,
            if s.inferred {
                format!(" (inferred, {} resting frames)", s.rest_frames)
            } else {
                String::new()
            }
        );
    }
    let _ = writeln!(
        t,
        "{:>5}  {:>11}  {:>15}  {:<5}  {:<40}  action",
        "state", "frames", "time (s)", "label", "contacts"
    );
    for (i, p) in d.phases.iter().enumerate() {
        let _ = writeln!(
            t,
            "{i:>5}  {:>5}–{:<5}  {:>7.3}–{:<7.3}  {:<5}  {:<40}  {}",
            p.frames[0],
            p.frames[1],
            p.time[0],
            p.time[1],
            format!("{:?}", p.label),
            p.contacts.join(" "),
            p.action
        );
    }
    for (link, source) in &d.orientation_sources {
        let _ = writeln!(t, "orientation {link}: {source}");
    }
    for n in &d.notes {
        let _ = writeln!(t, "note: {n}");
    }
    for w in &d.warnings {
        let _ = writeln!(t, "warning: {w}");
    }
    if let Some(p) = out {
        let _ = writeln!(t, "wrote {}", p.display());
    }
    t
}
