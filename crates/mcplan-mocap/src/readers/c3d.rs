//! C3D through `c3dio`, behind our own size checks: c3dio aborts allocating ~100 GB on
//! inflated header counts, panics on some impossible block numbers, and silently loads part of
//! a truncated file (DESIGN.md §6), so the header is checked against the file length first and
//! the frame count after.

use c3dio::C3d;

use crate::MocapError;
use crate::recording::{LengthUnit, ReadOptions, Recording, Track, UpAxis, uniform_times};

const BLOCK: usize = 512;

/// What the 512-byte header promises, read without c3dio.
#[derive(Debug)]
struct Header {
    points: usize,
    frames: usize,
    data_block: usize,
    big_endian: bool,
}

fn err(m: impl Into<String>) -> MocapError {
    MocapError::C3d(m.into())
}

fn check_header(bytes: &[u8]) -> Result<Header, MocapError> {
    if bytes.len() < BLOCK {
        return Err(err(format!(
            "truncated: {} bytes is shorter than the 512-byte header",
            bytes.len()
        )));
    }
    if bytes[1] != 0x50 {
        return Err(err("not a C3D file (no 0x50 key in the header)"));
    }
    let parameter_block = bytes[0] as usize;
    if parameter_block < 2 {
        return Err(err(format!(
            "parameter section at block {parameter_block}, must follow the header"
        )));
    }
    if bytes.len() < BLOCK * parameter_block {
        return Err(err(format!(
            "truncated: the parameter section (block {parameter_block}) lies beyond the file's {} bytes",
            bytes.len()
        )));
    }
    let processor = bytes[BLOCK * (parameter_block - 1) + 3];
    let big_endian = match processor {
        84 | 85 => false,
        86 => true,
        p => return Err(err(format!("unknown processor type {p} in the parameter section"))),
    };
    let word = |i: usize| {
        let b = [bytes[i], bytes[i + 1]];
        if big_endian {
            u16::from_be_bytes(b)
        } else {
            u16::from_le_bytes(b)
        }
    } as usize;
    let points = word(2);
    let analog_per_frame = word(4);
    let (first, last) = (word(6), word(8));
    let data_block = word(16);
    if last < first {
        return Err(err(format!("last frame {last} before first frame {first}")));
    }
    if data_block <= parameter_block {
        return Err(err(format!(
            "data section (block {data_block}) does not follow the parameter section (block {parameter_block})"
        )));
    }
    // The sign of the scale factor says float (negative) or integer storage; the sign bit
    // sits in a different byte for each processor type (Intel, DEC, MIPS).
    let negative = match processor {
        84 => bytes[15] & 0x80 != 0,
        85 => bytes[13] & 0x80 != 0,
        _ => bytes[12] & 0x80 != 0,
    };
    let scale_zero = bytes[12..16].iter().all(|&b| b == 0);
    let float = negative || scale_zero;
    let bytes_per_frame = points * if float { 16 } else { 8 } + analog_per_frame * if float { 4 } else { 2 };
    let frames = last - first + 1;
    let data_offset = BLOCK * (data_block - 1);
    let needed = frames.saturating_mul(bytes_per_frame);
    let available = bytes.len().saturating_sub(data_offset);
    if data_offset > bytes.len() || needed > available {
        return Err(err(format!(
            "truncated: the header promises {frames} frames of {bytes_per_frame} bytes ({needed} bytes from byte {data_offset}), the file holds {available}"
        )));
    }
    Ok(Header {
        points,
        frames,
        data_block,
        big_endian,
    })
}

/// One record of the parameter chain, as c3dio will walk it.
struct Record {
    /// Offset of its `next` field in the section.
    next_field: usize,
    /// Where the chain goes after it (c3dio: the `next` value, unsigned, plus `next_field`).
    following: usize,
    /// A parameter with a zero dimension: an empty array.
    empty: bool,
}

/// Walks the parameter chain exactly as c3dio 0.8 does (section = the bytes from 512 to the
/// data block, first record at 4, a record with group id 0 or past the end stops it) and
/// checks every byte c3dio will index lies inside the section: c3dio indexes without bounds
/// checks, so a malformed section would panic it.
fn walk_parameters(bytes: &[u8], data_block: usize, big_endian: bool) -> Result<Vec<Record>, MocapError> {
    let end = (BLOCK * (data_block - 1)).min(bytes.len());
    let section = bytes.get(BLOCK..end).unwrap_or(&[]);
    if section.len() < BLOCK {
        return Err(err("parameter section shorter than one block"));
    }
    let len = section.len();
    let bad = |at: usize, what: &str| err(format!("parameter section malformed at byte {}: {what}", BLOCK + at));
    let u16_at = |i: usize| {
        let w = [section[i], section[i + 1]];
        usize::from(if big_endian {
            u16::from_be_bytes(w)
        } else {
            u16::from_le_bytes(w)
        })
    };
    let mut records = Vec::new();
    let mut groups: Vec<(u8, &[u8])> = Vec::new();
    let mut trial_fields: Vec<(usize, &[u8])> = Vec::new();
    let mut index = 4;
    while index + 1 < len && section[index + 1] != 0 {
        let id = section[index + 1] as i8;
        let group = id < 0;
        if id == i8::MIN || section[index] == 0x80 {
            // c3dio takes `abs()` of both: −128 overflows.
            return Err(bad(index, "a name length or group id of -128"));
        }
        let name_len = (section[index] as i8).unsigned_abs() as usize;
        let next_field = index + 2 + name_len;
        if next_field + 2 > len {
            return Err(bad(index, "a name runs past the section"));
        }
        let name = &section[index + 2..next_field];
        if group {
            groups.push((id.unsigned_abs(), name));
        }
        let following = u16_at(next_field) + next_field;
        let mut i = next_field + 2;
        let mut empty = false;
        if !group {
            if i + 2 > len {
                return Err(bad(i, "a parameter header runs past the section"));
            }
            let size = match section[i] as i8 {
                -1 | 1 => 1,
                2 => 2,
                4 => 4,
                t => return Err(bad(i, &format!("unknown data type {t}"))),
            };
            let dims = section[i + 1] as usize;
            i += 2;
            if i + dims > len {
                return Err(bad(i, "dimensions run past the section"));
            }
            let d = &section[i..i + dims];
            empty = d.contains(&0);
            // c3dio drops zero (and, but for characters, unit) dimensions before sizing.
            // Checked: c3dio's own product overflows (a panic) on many large dimensions.
            let bytes_of_data = d
                .iter()
                .filter(|&&x| x != 0)
                .try_fold(size as usize, |n: usize, &x| {
                    n.checked_mul(usize::from(x)).filter(|&n| n <= len)
                })
                .ok_or_else(|| bad(i, "a parameter's data is larger than the section"))?;
            i += dims;
            if !empty {
                if name.eq_ignore_ascii_case(b"ACTUAL_START_FIELD") || name.eq_ignore_ascii_case(b"ACTUAL_END_FIELD") {
                    trial_fields.push((
                        usize::from(id.unsigned_abs()),
                        &section[i..(i + bytes_of_data).min(len)],
                    ));
                }
                i += bytes_of_data;
            }
        }
        if !empty {
            if i >= len {
                return Err(bad(i, "a description length lies past the section"));
            }
            if i + 1 + section[i] as usize > len {
                return Err(bad(i, "a description runs past the section"));
            }
        }
        records.push(Record {
            next_field,
            following,
            empty,
        });
        index = following;
    }
    // TRIAL:ACTUAL_{START,END}_FIELD are two 16-bit words, low then high; c3dio multiplies the
    // high word by 65535 in 16 bits and subtracts start from end unchecked.
    let trial = groups
        .iter()
        .find(|(_, n)| n.eq_ignore_ascii_case(b"TRIAL"))
        .map(|g| usize::from(g.0));
    let mut fields = Vec::new();
    for (gid, data) in trial_fields {
        if Some(gid) == trial {
            let words: Vec<u16> = data
                .chunks_exact(2)
                .map(|w| {
                    if big_endian {
                        u16::from_be_bytes([w[0], w[1]])
                    } else {
                        u16::from_le_bytes([w[0], w[1]])
                    }
                })
                .collect();
            if words.len() == 2 && words[1] > 1 {
                return Err(err(format!("TRIAL field {words:?} out of range")));
            }
            if words.len() == 2 {
                fields.push(usize::from(words[0]) + usize::from(words[1]) * 65535);
            }
        }
    }
    if let [start, end] = fields[..]
        && end < start
    {
        return Err(err(format!(
            "TRIAL:ACTUAL_END_FIELD {end} before ACTUAL_START_FIELD {start}"
        )));
    }
    Ok(records)
}

/// A copy of `bytes` whose parameter chain skips parameters with a zero dimension (an empty
/// array: `FORCE_PLATFORM:CORNERS [3, 4, 0]` with no plate), which C3D allows and c3dio 0.8
/// rejects as `InvalidParameterData`; `None` when there is none. Marker reading needs none of
/// them.
fn unlink_empty_parameters(bytes: &[u8], records: &[Record], big_endian: bool) -> Result<Option<Vec<u8>>, MocapError> {
    if !records.iter().any(|r| r.empty) {
        return Ok(None);
    }
    let mut out = bytes.to_vec();
    let mut previous: Option<usize> = None;
    for r in records {
        match (r.empty, previous) {
            (true, Some(p)) => {
                let skip = u16::try_from(r.following - p)
                    .map_err(|_| err("cannot skip an empty parameter: the chain link would overflow"))?;
                let w = if big_endian {
                    skip.to_be_bytes()
                } else {
                    skip.to_le_bytes()
                };
                out[BLOCK + p..BLOCK + p + 2].copy_from_slice(&w);
            }
            (true, None) => return Err(err("the first parameter record is an empty array")),
            (false, _) => previous = Some(r.next_field),
        }
    }
    Ok(Some(out))
}

/// Reads a C3D file's markers. Labels keep their subject prefix (`Male:LTOE`; mappings may
/// omit it), units come from `POINT:UNITS`, up from `POINT:Y_SCREEN` (z unless it says `+Y`),
/// and a sample whose residual is negative is missing (NaN).
pub fn read_c3d(bytes: &[u8], options: &ReadOptions) -> Result<Recording, MocapError> {
    let header = check_header(bytes)?;
    if header.points == 0 {
        return Err(err("no 3-D point in the file"));
    }
    let records = walk_parameters(bytes, header.data_block, header.big_endian)?;
    let patched = unlink_empty_parameters(bytes, &records, header.big_endian)?;
    let input = patched.as_deref().unwrap_or(bytes);
    // The checks above cover what we know c3dio 0.8 indexes, negates and multiplies
    // unchecked; a panic it still has in store becomes an error rather than a crash.
    let parsed = std::panic::catch_unwind(|| C3d::from_bytes(input).map_err(|e| format!("{e:?}")))
        .map_err(|_| err("c3dio panicked on this file (malformed parameter section)"))?;
    let c3d = parsed.map_err(|e| err(format!("c3dio rejected the file: {}", MocapError::one_line(e))))?;
    let p = &c3d.points;
    let frames = p.rows();
    if frames < header.frames {
        return Err(err(format!(
            "truncated: {frames} of the {} frames the header promises could be read",
            header.frames
        )));
    }
    if p.cols() != header.points {
        return Err(err(format!(
            "{} point columns read, the header says {}",
            p.cols(),
            header.points
        )));
    }
    let rate = f64::from(p.frame_rate);
    if !(rate.is_finite() && rate > 0.0) {
        return Err(err(format!("frame rate {rate} is not positive")));
    }
    let units_text: String = p.units.iter().collect();
    let file_unit = LengthUnit::parse(&units_text);
    let mut rec = Recording::new("c3d", uniform_times(frames, 1.0 / rate));
    let unit = match (options.units, file_unit) {
        (Some(u), _) => u,
        (None, Some(u)) => u,
        // Without the parameter, the C3D convention (and every writer we know) is mm.
        (None, None) if units_text.trim().trim_matches('\0').is_empty() => {
            rec.notes.push("no POINT:UNITS: assumed mm".into());
            LengthUnit::Millimetre
        }
        (None, None) => {
            return Err(err(format!(
                "POINT:UNITS {:?} not understood (expected mm, cm, m or in); set `units` in the mapping",
                units_text.trim()
            )));
        }
    };
    let screen_up = p.y_screen.map(|c| c.iter().collect::<String>());
    let up = options.up.unwrap_or(match screen_up.as_deref() {
        Some("+Y") => UpAxis::Y,
        _ => UpAxis::Z,
    });
    let mut missing = 0usize;
    for j in 0..p.cols() {
        let name = p
            .labels
            .get(j)
            .map_or_else(|| format!("point{}", j + 1), |l| l.trim().to_string());
        let mut samples = Vec::with_capacity(frames);
        for i in 0..frames {
            let m = &p.points[i][j];
            if m.residual < 0.0 {
                samples.push([f64::NAN; 3]);
                missing += 1;
            } else if !(m.residual.is_finite() && m.point.iter().all(|v| v.is_finite())) {
                // A tracked sample (residual ≥ 0) must be a place: a NaN here is damage, not
                // a gap (writers mark gaps with a negative residual).
                return Err(err(format!(
                    "frame {}, point {name:?}: {:?} with residual {} is not finite",
                    i + 1,
                    m.point,
                    m.residual
                )));
            } else {
                samples.push(m.point.map(f64::from));
            }
        }
        rec.points.push(Track { name, samples });
    }
    if missing > 0 {
        rec.notes
            .push(format!("{missing} marker samples missing (negative residual)"));
    }
    rec.normalise(unit, up);
    rec.validate()?;
    Ok(rec)
}
