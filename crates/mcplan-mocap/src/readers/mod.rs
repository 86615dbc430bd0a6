//! One reader per format, each producing a [`Recording`] in world
//! conventions; [`read_file`] picks one by extension (and content, for `.csv` and `.txt`).

pub mod bvh;
pub mod c3d;
pub mod csv;
pub mod deepmimic;
pub mod motive;
pub mod trc;

use std::path::Path;

use crate::MocapError;
use crate::recording::{ReadOptions, Recording};

/// Files larger than this are refused before reading: 256 MiB, some 60 times the largest
/// shipped recording (a 3.9 MB BVH), and what the text readers hold in memory stays a few GB.
pub const MAX_FILE_BYTES: u64 = 256 << 20;

/// A recording's file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// C3D.
    C3d,
    /// Biovision hierarchy.
    Bvh,
    /// OpenSim TRC.
    Trc,
    /// OptiTrack Motive CSV export.
    Motive,
    /// `time, <point>_x, <point>_y, <point>_z, …`.
    Csv,
    /// DeepMimic motion clip (JSON).
    DeepMimic,
}

/// The format of a file called `name` with contents starting `head`.
pub fn sniff(name: &str, head: &[u8]) -> Result<Format, MocapError> {
    let ext = Path::new(name)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let text_start = String::from_utf8_lossy(&head[..head.len().min(64)])
        .trim_start()
        .to_string();
    Ok(match ext.as_str() {
        "c3d" => Format::C3d,
        "bvh" => Format::Bvh,
        "trc" => Format::Trc,
        "csv" if text_start.starts_with("Format Version") => Format::Motive,
        "csv" => Format::Csv,
        "json" | "txt" if text_start.starts_with('{') => Format::DeepMimic,
        _ => {
            return Err(MocapError::UnknownFormat(format!(
                "{name}: unknown recording format (expected .c3d, .bvh, .trc, .csv, or a DeepMimic .txt/.json)"
            )));
        }
    })
}

/// Reads the bytes of a file called `name` (its extension picks the reader).
pub fn read_bytes(name: &str, bytes: &[u8], options: &ReadOptions) -> Result<Recording, MocapError> {
    let format = sniff(name, bytes)?;
    if format == Format::C3d {
        return c3d::read_c3d(bytes, options);
    }
    let text = std::str::from_utf8(bytes)
        .map_err(|e| MocapError::UnknownFormat(format!("{name}: not UTF-8 text (byte {})", e.valid_up_to())))?;
    match format {
        Format::Bvh => bvh::read_bvh(text, options),
        Format::Trc => trc::read_trc(text, options),
        Format::Motive => motive::read_motive(text, options),
        Format::Csv => csv::read_csv(text, options),
        Format::DeepMimic => deepmimic::read_deepmimic(text, options),
        Format::C3d => unreachable!("handled above"),
    }
}

/// Reads a recording file.
pub fn read_file(path: &Path, options: &ReadOptions) -> Result<Recording, MocapError> {
    let io = |e: std::io::Error| MocapError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        return Err(MocapError::Io {
            path: path.display().to_string(),
            reason: "is a directory".into(),
        });
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(MocapError::Io {
            path: path.display().to_string(),
            reason: format!(
                "{} bytes is larger than the {} byte limit for recordings (MAX_FILE_BYTES)",
                meta.len(),
                MAX_FILE_BYTES
            ),
        });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    read_bytes(&path.display().to_string(), &bytes, options)
}
