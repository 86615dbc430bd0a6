//! Hostile input for every reader mcplan has (issue 23): the readers as the CLI calls them,
//! their shipped seed files, and structure-aware mutations of those files. Shared by the test
//! suite (`tests/hostile.rs`, a short proptest run) and the coverage-guided fuzz targets
//! (`fuzz/`, included there by path), so both try the same readers on the same mutations.
//!
//! Every input must end in success or a one-line error; the mutations of [`Mutation::MUST_REFUSE`]
//! (truncation inside a structure, counts larger than the file, non-finite physical values,
//! unknown units, short rows) must end in an error.
#![allow(dead_code, missing_docs)]

use std::sync::OnceLock;

/// One reader: a file kind mcplan reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reader {
    /// A URDF, loaded through the COMAN profile (`Robot::new`).
    Urdf,
    /// A robot profile, with the COMAN URDF.
    Profile,
    C3d,
    Bvh,
    Trc,
    Motive,
    Csv,
    DeepMimic,
    Mapping,
    Scene,
    /// A contact sequence, TOML (authored) or JSON (a plan folder's).
    Sequence,
    /// An IK problem (`mcplan ik --problem`), resolved against its robot.
    IkProblem,
    /// `--plan-settings`.
    PlanSettings,
    /// `--sim-settings` / `simulate --settings`.
    SimSettings,
    /// A plan folder's `motion.json`, what `simulate --plan` reads.
    PlanFolder,
}

pub const READERS: [Reader; 15] = [
    Reader::Urdf,
    Reader::Profile,
    Reader::C3d,
    Reader::Bvh,
    Reader::Trc,
    Reader::Motive,
    Reader::Csv,
    Reader::DeepMimic,
    Reader::Mapping,
    Reader::Scene,
    Reader::Sequence,
    Reader::IkProblem,
    Reader::PlanSettings,
    Reader::SimSettings,
    Reader::PlanFolder,
];

const COMAN_PROFILE: &str = include_str!("../../../../assets/models/coman/coman.toml");
const COMAN_URDF: &str = include_str!("../../../../assets/models/coman/coman_no_forearms_capsules.urdf");
const COMAN29_URDF: &str = include_str!("../../../../assets/models/coman/coman_no_xtion_capsules.urdf");

/// How a file's text is built, for the mutations that need to know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Syntax {
    Binary,
    Xml,
    Toml,
    Json,
    /// Rows of cells: the separator, the first data line (0-based).
    Rows(u8, usize),
    Bvh,
}

impl Reader {
    pub fn name(self) -> &'static str {
        match self {
            Reader::Urdf => "urdf",
            Reader::Profile => "profile",
            Reader::C3d => "c3d",
            Reader::Bvh => "bvh",
            Reader::Trc => "trc",
            Reader::Motive => "motive",
            Reader::Csv => "csv",
            Reader::DeepMimic => "deepmimic",
            Reader::Mapping => "mapping",
            Reader::Scene => "scene",
            Reader::Sequence => "sequence",
            Reader::IkProblem => "ik_problem",
            Reader::PlanSettings => "plan_settings",
            Reader::SimSettings => "sim_settings",
            Reader::PlanFolder => "plan_folder",
        }
    }

    /// The shipped files of this kind (a small one first), and a generated plan folder.
    pub fn seeds(self) -> Vec<Vec<u8>> {
        let t = |s: &str| s.as_bytes().to_vec();
        match self {
            Reader::Urdf => vec![t(COMAN_URDF)],
            Reader::Profile => vec![
                t(COMAN_PROFILE),
                t(include_str!("../../../../assets/models/coman/coman29.toml")),
            ],
            Reader::C3d => vec![
                include_bytes!("../../../../assets/mocap/cmu_85_12_breakdance_long.c3d").to_vec(),
                include_bytes!("../../../../assets/mocap/ezc3d_vicon_sample.c3d").to_vec(),
            ],
            Reader::Bvh => vec![
                t(include_str!("../../../../assets/mocap/cmu_05_11_dance_dazfriendly.bvh")),
                t(include_str!(
                    "../../../../assets/mocap/cmu_01_08_playground_climb_iclone.bvh"
                )),
            ],
            Reader::Trc => vec![t(include_str!(
                "../../../../assets/mocap/opensim_gait2392_subject01_walk1.trc"
            ))],
            Reader::Motive => vec![t(include_str!(
                "../../../../assets/mocap/optitrack_motive_v121_sample_take.csv"
            ))],
            Reader::Csv => vec![t(
                "time,LFoot_x,LFoot_y,LFoot_z,RFoot_x,RFoot_y,RFoot_z\n0,0,0.1,0,0,-0.1,0\n0.01,0,0.1,0.001,0,-0.1,0\n0.02,0.01,0.1,0.01,0,-0.1,0\n0.03,0.02,0.1,0.03,0,-0.1,0\n",
            )],
            Reader::DeepMimic => vec![t(include_str!(
                "../../../../assets/mocap/deepmimic/humanoid3d_crawl.txt"
            ))],
            Reader::Mapping => vec![
                t(include_str!("../../../../assets/mappings/cmu41_c3d.toml")),
                t(include_str!("../../../../assets/mappings/iclone_cc3_bvh.toml")),
                t(include_str!("../../../../assets/mappings/deepmimic_humanoid3d.toml")),
            ],
            Reader::Scene => vec![
                t(include_str!("../../../../assets/scenes/thesis_simulation.toml")),
                t(include_str!("../../../../assets/scenes/experiment_031.toml")),
            ],
            Reader::Sequence => vec![
                t(include_str!("../../../../demos/climb_box.toml")),
                mcplan_plan::ContactSequence::from_toml(include_str!("../../../../demos/climb_box.toml"))
                    .map(|s| serde_json::to_vec_pretty(&s).unwrap())
                    .unwrap(),
            ],
            Reader::IkProblem => vec![
                t(include_str!("../../../../examples/ik/standing.json")),
                t(include_str!("../../../../examples/ik/kneel_box.json")),
            ],
            Reader::PlanSettings => vec![
                t(
                    r#"{"motion": {"arc": {"safety_height": 0.05, "safety_distance": 0.01}, "trajectory": {"max_velocity": 0.05}}}"#,
                ),
                serde_json::to_vec_pretty(&mcplan_plan::PlanSettings::default()).unwrap(),
            ],
            Reader::SimSettings => vec![
                t(r#"{"self_positioning": true, "contact_seeking_speed": 0, "load_holding_gain": 0}"#),
                serde_json::to_vec_pretty(&mcplan_sim::SimulationSettings::default()).unwrap(),
            ],
            Reader::PlanFolder => vec![small_motion_json()],
        }
    }

    fn syntax(self) -> Syntax {
        match self {
            Reader::C3d => Syntax::Binary,
            Reader::Urdf => Syntax::Xml,
            Reader::Profile | Reader::Mapping | Reader::Scene => Syntax::Toml,
            Reader::DeepMimic | Reader::IkProblem | Reader::PlanSettings | Reader::SimSettings | Reader::PlanFolder => {
                Syntax::Json
            }
            Reader::Sequence => Syntax::Toml, // per seed: see `syntax_of`
            Reader::Bvh => Syntax::Bvh,
            Reader::Trc => Syntax::Rows(b'\t', 5),
            Reader::Motive => Syntax::Rows(b',', 7),
            Reader::Csv => Syntax::Rows(b',', 1),
        }
    }

    fn syntax_of(self, bytes: &[u8]) -> Syntax {
        match self {
            Reader::Sequence if bytes.first() == Some(&b'{') => Syntax::Json,
            _ => self.syntax(),
        }
    }

    /// Reads `bytes` as the CLI does, to the artifact it would use; `Err` is the message.
    pub fn read(self, bytes: &[u8]) -> Result<(), String> {
        let text = || std::str::from_utf8(bytes).map_err(|e| format!("not UTF-8: {e}"));
        let s = |e: &dyn std::fmt::Display| e.to_string();
        match self {
            Reader::Urdf => robot_from(COMAN_PROFILE, text()?),
            Reader::Profile => {
                // The URDF the profile names, as the CLI reads it beside the profile.
                let t = text()?;
                let profile = mcplan_robot::RobotProfile::from_toml(t).map_err(|e| s(&e))?;
                let urdf = match profile.urdf.as_str() {
                    "coman_no_forearms_capsules.urdf" => COMAN_URDF,
                    "coman_no_xtion_capsules.urdf" => COMAN29_URDF,
                    other => return Err(format!("cannot read {other}")),
                };
                robot_from(t, urdf)
            }
            Reader::C3d | Reader::Bvh | Reader::Trc | Reader::Motive | Reader::Csv | Reader::DeepMimic => {
                let name = match self {
                    Reader::C3d => "x.c3d",
                    Reader::Bvh => "x.bvh",
                    Reader::Trc => "x.trc",
                    Reader::DeepMimic => "x.txt",
                    _ => "x.csv",
                };
                let rec =
                    mcplan_mocap::read_bytes(name, bytes, &mcplan_mocap::ReadOptions::default()).map_err(|e| s(&e))?;
                rec.validate().map_err(|e| s(&e))
            }
            Reader::Mapping => mcplan_mocap::MappingProfile::from_toml(text()?)
                .map(drop)
                .map_err(|e| s(&e)),
            Reader::Scene => mcplan_scene::Scene::from_toml(text()?).map(drop).map_err(|e| s(&e)),
            Reader::Sequence => {
                let t = text()?;
                let seq = if t.trim_start().starts_with('{') {
                    mcplan_plan::ContactSequence::from_json(t)
                } else {
                    mcplan_plan::ContactSequence::from_toml(t)
                };
                seq.map(drop).map_err(|e| s(&e))
            }
            Reader::IkProblem => {
                let spec = mcplan_ik::spec::IkProblemSpec::from_json(text()?).map_err(|e| s(&e))?;
                if spec.robot != "coman" {
                    return Err(format!("unknown robot {:?}", spec.robot));
                }
                spec.resolve(coman()).map(drop).map_err(|e| s(&e))
            }
            Reader::PlanSettings => {
                let value: serde_json::Value = serde_json::from_str(text()?).map_err(|e| s(&e))?;
                let settings = mcplan_plan::PlanSettings::from_json_value(value).map_err(|e| s(&e))?;
                settings.validate().map_err(|e| s(&e))
            }
            Reader::SimSettings => {
                let settings: mcplan_sim::SimulationSettings = serde_json::from_str(text()?).map_err(|e| s(&e))?;
                settings.validate().map_err(|e| s(&e))
            }
            Reader::PlanFolder => mcplan_trajectory::Motion::from_json(text()?)
                .map(drop)
                .map_err(|e| s(&e)),
        }
    }
}

fn robot_from(profile: &str, urdf: &str) -> Result<(), String> {
    let profile = mcplan_robot::RobotProfile::from_toml(profile).map_err(|e| e.to_string())?;
    mcplan_robot::Robot::new(profile, urdf, None)
        .map(drop)
        .map_err(|e| e.to_string())
}

fn coman() -> &'static mcplan_robot::Robot {
    static ROBOT: OnceLock<mcplan_robot::Robot> = OnceLock::new();
    ROBOT.get_or_init(|| mcplan_robot::builtin("coman").unwrap())
}

/// A plan folder's `motion.json` of three waypoints on two joints, with a support phase.
fn small_motion_json() -> Vec<u8> {
    use mcplan_trajectory::{Motion, TrajectorySettings};
    let names = vec!["LKneeSag".to_string(), "RKneeSag".to_string()];
    let trajectory = mcplan_trajectory::Trajectory::through(
        names,
        vec![vec![0.4, 0.4], vec![0.5, 0.45], vec![0.4, 0.4]],
        &TrajectorySettings::default(),
    )
    .unwrap();
    let base = mcplan_trajectory::BasePlacement {
        position: [0.0, 0.0, 0.5],
        quaternion_xyzw: [0.0, 0.0, 0.0, 1.0],
    };
    let label = |state| mcplan_trajectory::WaypointLabel {
        kind: mcplan_trajectory::WaypointKind::KeyFrame,
        state,
    };
    let duration = trajectory.duration();
    let motion = Motion {
        schema_version: Default::default(),
        robot: "coman".into(),
        duration,
        initial_configuration: mcplan_trajectory::NamedConfiguration {
            base,
            joints: [("LKneeSag".to_string(), 0.4), ("RKneeSag".to_string(), 0.4)].into(),
        },
        trajectory,
        base: vec![base; 3],
        labels: vec![label(0), label(1), label(2)],
        contact_phases: vec![mcplan_trajectory::SupportInterval {
            contact: "LFoot".into(),
            surface: "ground".into(),
            start: 0.0,
            end: duration,
            position: [0.0, 0.07, 0.0],
        }],
    };
    let json = serde_json::to_vec_pretty(&motion).unwrap();
    Motion::from_json(std::str::from_utf8(&json).unwrap()).expect("the seed motion is valid");
    json
}

/// A structure-aware mutation; `at` picks where (taken modulo the candidates).
#[derive(Clone, Copy, Debug)]
pub enum Mutation {
    /// Cut inside a structure: a row short of cells, a JSON or XML value unclosed, a TOML
    /// value or array unfinished, a C3D file short of a data block, a BVH hierarchy or frame
    /// row unfinished.
    Truncate(u32),
    /// A declared count (frames, markers) made larger than the file holds.
    InflateCount(u32),
    /// A physical number replaced by a non-finite one (`nan`, `inf`, `1e999`).
    NonFinite(u32),
    /// A length unit replaced by an unknown one.
    UnknownUnit,
    /// A data row with a cell (or a frame value) left out.
    ShortRow(u32),
    /// Free edits: `n` bytes overwritten from `at` with `byte`, or lines deleted or doubled;
    /// only success or a one-line error is required.
    Overwrite(u32, u8, u8),
    DeleteLine(u32),
    DuplicateLine(u32),
}

impl Mutation {
    pub fn must_refuse(self) -> bool {
        matches!(
            self,
            Mutation::Truncate(_)
                | Mutation::InflateCount(_)
                | Mutation::NonFinite(_)
                | Mutation::UnknownUnit
                | Mutation::ShortRow(_)
        )
    }

    /// From fuzzer bytes: a class and a position.
    pub fn from_bytes(b: &[u8]) -> Mutation {
        let at = u32::from_le_bytes([
            b.get(1).copied().unwrap_or(0),
            b.get(2).copied().unwrap_or(0),
            b.get(3).copied().unwrap_or(0),
            b.get(4).copied().unwrap_or(0),
        ]);
        let (x, y) = (b.get(5).copied().unwrap_or(1), b.get(6).copied().unwrap_or(0));
        match b.first().copied().unwrap_or(0) % 8 {
            0 => Mutation::Truncate(at),
            1 => Mutation::InflateCount(at),
            2 => Mutation::NonFinite(at),
            3 => Mutation::UnknownUnit,
            4 => Mutation::ShortRow(at),
            5 => Mutation::Overwrite(at, x, y),
            6 => Mutation::DeleteLine(at),
            _ => Mutation::DuplicateLine(at),
        }
    }
}

fn pick<T: Clone>(candidates: &[T], at: u32) -> Option<T> {
    (!candidates.is_empty()).then(|| candidates[at as usize % candidates.len()].clone())
}

/// Byte offsets of line starts.
fn line_starts(b: &[u8]) -> Vec<usize> {
    std::iter::once(0)
        .chain(b.iter().enumerate().filter(|(_, c)| **c == b'\n').map(|(i, _)| i + 1))
        .filter(|&i| i < b.len())
        .collect()
}

fn line_at(b: &[u8], start: usize) -> &[u8] {
    let end = b[start..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(b.len(), |e| start + e);
    let line = &b[start..end];
    line.strip_suffix(b"\r").unwrap_or(line)
}

fn splice(b: &[u8], range: std::ops::Range<usize>, with: &[u8]) -> Vec<u8> {
    let mut out = b[..range.start].to_vec();
    out.extend_from_slice(with);
    out.extend_from_slice(&b[range.end..]);
    out
}

/// The byte ranges of numbers in physical fields: whole tokens that parse as numbers, outside
/// TOML comments and strings and XML names, in data rows only for row formats.
fn number_tokens(reader: Reader, b: &[u8]) -> Vec<std::ops::Range<usize>> {
    let syntax = reader.syntax_of(b);
    let delimiter = |c: u8| c.is_ascii_whitespace() || b"\"'=,[]{}():;<>/".contains(&c);
    let mut out = Vec::new();
    let first_line = match syntax {
        Syntax::Rows(_, first) => line_starts(b).get(first).copied().unwrap_or(b.len()),
        Syntax::Xml => b.windows(2).position(|w| w == b"?>").map_or(0, |p| p + 2),
        _ => 0,
    };
    // TOML, JSON: skip comments and strings. XML: numbers are attribute values, in quotes.
    let (mut in_string, mut in_comment) = (false, false);
    let mut i = first_line;
    while i < b.len() {
        let c = b[i];
        match c {
            b'\n' => in_comment = false,
            b'"' if !in_comment && syntax != Syntax::Binary && (i == 0 || b[i - 1] != b'\\') => {
                in_string = !in_string && matches!(syntax, Syntax::Toml | Syntax::Xml | Syntax::Json)
            }
            b'#' if syntax == Syntax::Toml && !in_string => in_comment = true,
            _ => {}
        }
        let wanted = match syntax {
            Syntax::Toml | Syntax::Json => !in_string && !in_comment,
            Syntax::Xml => in_string,
            _ => true,
        };
        if wanted && !delimiter(c) && (i == 0 || delimiter(b[i - 1])) {
            let end = (i..b.len()).find(|&k| delimiter(b[k])).unwrap_or(b.len());
            let token = std::str::from_utf8(&b[i..end]).unwrap_or("");
            if token.parse::<f64>().is_ok_and(f64::is_finite) && token.bytes().any(|d| d.is_ascii_digit()) {
                out.push(i..end);
            }
            i = end;
            continue;
        }
        i += 1;
    }
    out
}

/// Applies `m` to `seed`; `None` where the mutation does not apply to this reader.
pub fn mutate(reader: Reader, seed: &[u8], m: Mutation) -> Option<Vec<u8>> {
    let syntax = reader.syntax_of(seed);
    let lines = line_starts(seed);
    match m {
        Mutation::Truncate(at) => truncate(syntax, seed, &lines, at),
        Mutation::InflateCount(at) => inflate(reader, seed, at),
        Mutation::NonFinite(at) => {
            if syntax == Syntax::Binary {
                return c3d_point_nan(seed, at);
            }
            let r = pick(&number_tokens(reader, seed), at)?;
            // Generic CSV documents `nan` as a missing sample: only infinities there.
            let spellings: &[&[u8]] = match syntax {
                Syntax::Rows(b',', 1) => &[b"inf", b"-inf", b"1e999"],
                Syntax::Json => &[b"NaN", b"1e999", b"-1e999", b"Infinity"],
                _ => &[b"nan", b"inf", b"-inf", b"1e999"],
            };
            Some(splice(seed, r, spellings[(at / 7) as usize % spellings.len()]))
        }
        Mutation::UnknownUnit => unknown_unit(reader, seed),
        Mutation::ShortRow(at) => short_row(syntax, seed, &lines, at),
        Mutation::Overwrite(at, n, byte) => {
            let mut out = seed.to_vec();
            let start = at as usize % seed.len().max(1);
            for slot in out.iter_mut().skip(start).take(usize::from(n % 16) + 1) {
                *slot = byte;
            }
            Some(out)
        }
        Mutation::DeleteLine(at) => {
            let s = pick(&lines, at)?;
            let e = s + line_at(seed, s).len();
            Some(splice(seed, s..(e + 1).min(seed.len()), b""))
        }
        Mutation::DuplicateLine(at) => {
            let s = pick(&lines, at)?;
            let line = line_at(seed, s).to_vec();
            Some(splice(seed, s..s, &[line.as_slice(), b"\n"].concat()))
        }
    }
}

fn truncate(syntax: Syntax, seed: &[u8], lines: &[usize], at: u32) -> Option<Vec<u8>> {
    let cut = |p: usize| Some(seed[..p].to_vec());
    match syntax {
        // At least one whole 512-byte block gone: some point data is lost, whatever the padding.
        Syntax::Binary => cut(512 + at as usize % (seed.len().saturating_sub(1024)).max(1)),
        // Anywhere inside the root element or object.
        Syntax::Xml => {
            let close = seed.windows(8).rposition(|w| w == b"</robot>")?;
            cut(1 + at as usize % close)
        }
        Syntax::Json => {
            let close = seed.iter().rposition(|&c| c == b'}')?;
            cut(1 + at as usize % close)
        }
        // Just after `=`, `[` or `,` outside comments and strings: a value left unfinished.
        Syntax::Toml => {
            let mut spots = Vec::new();
            let (mut in_string, mut in_comment) = (false, false);
            for (i, &c) in seed.iter().enumerate() {
                match c {
                    b'\n' => in_comment = false,
                    b'"' if !in_comment => in_string = !in_string,
                    b'#' if !in_string => in_comment = true,
                    b'=' | b'[' | b',' if !in_string && !in_comment => spots.push(i + 1),
                    _ => {}
                }
            }
            cut(pick(&spots, at)?)
        }
        // Inside a data row, at least one cell gone.
        Syntax::Rows(sep, first) => {
            let data = lines.get(first..)?;
            let s = pick(data, at)?;
            let seps: Vec<usize> = line_at(seed, s)
                .iter()
                .enumerate()
                .filter(|(_, c)| **c == sep)
                .map(|(i, _)| s + i)
                .collect();
            cut(pick(&seps, at / 3)?)
        }
        // Inside the hierarchy, or inside a frame row (a value gone).
        Syntax::Bvh => {
            let motion = seed.windows(6).position(|w| w == b"MOTION")?;
            if at.is_multiple_of(2) {
                return cut(at as usize / 2 % motion);
            }
            let frame_time = seed.windows(11).position(|w| w == b"Frame Time:")?;
            let rows: Vec<usize> = lines.iter().copied().filter(|&l| l > frame_time).collect();
            let s = pick(&rows, at / 2)?;
            let line = line_at(seed, s);
            let gaps: Vec<usize> = line
                .iter()
                .enumerate()
                .filter(|(i, c)| **c == b' ' && *i > 0 && line[i - 1] != b' ')
                .map(|(i, _)| s + i)
                .collect();
            cut(pick(&gaps, at / 5)?)
        }
    }
}

fn replace_number_after(seed: &[u8], key: &[u8], f: impl Fn(u64) -> u64) -> Option<Vec<u8>> {
    let k = seed.windows(key.len()).position(|w| w == key)? + key.len();
    let start = k + seed[k..].iter().position(|c| c.is_ascii_digit())?;
    let end = start
        + seed[start..]
            .iter()
            .position(|c| !c.is_ascii_digit())
            .unwrap_or(seed.len() - start);
    let n: u64 = std::str::from_utf8(&seed[start..end]).ok()?.parse().ok()?;
    Some(splice(seed, start..end, f(n).to_string().as_bytes()))
}

fn inflate(reader: Reader, seed: &[u8], at: u32) -> Option<Vec<u8>> {
    let more = |n: u64| n + 1 + u64::from(at % 1_000_000) * (1 + u64::from(at % 3) * 1_000_000);
    match reader {
        Reader::Bvh => replace_number_after(seed, b"Frames:", more),
        Reader::Motive => replace_number_after(seed, b"Total Exported Frames,", more),
        Reader::Trc => {
            // The values line (line 3): NumFrames is its third cell, NumMarkers its fourth.
            let lines = line_starts(seed);
            let s = *lines.get(2)?;
            let line = line_at(seed, s);
            let cells: Vec<usize> = std::iter::once(0)
                .chain(
                    line.iter()
                        .enumerate()
                        .filter(|(_, c)| **c == b'\t')
                        .map(|(i, _)| i + 1),
                )
                .collect();
            let c = s + cells[2 + (at % 2) as usize];
            let end = c + seed[c..].iter().position(|ch| !ch.is_ascii_digit())?;
            let n: u64 = std::str::from_utf8(&seed[c..end]).ok()?.parse().ok()?;
            Some(splice(seed, c..end, more(n).to_string().as_bytes()))
        }
        Reader::C3d => {
            // Header bytes 8–9: the last frame.
            let last = c3d_word(seed, 8)?;
            let bigger = last.saturating_add(1 + (at % 60_000) as u16);
            (bigger != last).then(|| c3d_set_word(seed, 8, bigger))
        }
        _ => None,
    }
}

/// Whether a C3D is Intel (little-endian) on the processor byte of its parameter section.
fn c3d_intel(seed: &[u8]) -> Option<bool> {
    let block = usize::from(*seed.first()?).checked_sub(1)?;
    Some(*seed.get(block * 512 + 3)? == 84)
}

/// The header's 16-bit word at byte `at` (Intel files only: the seeds are).
fn c3d_word(seed: &[u8], at: usize) -> Option<u16> {
    c3d_intel(seed)?.then(|| u16::from_le_bytes([seed[at], seed[at + 1]]))
}

fn c3d_set_word(seed: &[u8], at: usize, v: u16) -> Vec<u8> {
    let mut out = seed.to_vec();
    out[at..at + 2].copy_from_slice(&v.to_le_bytes());
    out
}

/// A NaN in one point coordinate of a floating-point C3D (scale < 0), frame 0.
fn c3d_point_nan(seed: &[u8], at: u32) -> Option<Vec<u8>> {
    let points = usize::from(c3d_word(seed, 2)?);
    let scale = f32::from_le_bytes([seed[12], seed[13], seed[14], seed[15]]);
    let data_block = usize::from(c3d_word(seed, 16)?);
    if scale >= 0.0 || points == 0 || data_block == 0 {
        return None;
    }
    // A coordinate (x, y or z, not the residual) of a point whose residual says it is tracked.
    let base = (data_block - 1) * 512;
    let tracked: Vec<usize> = (0..points)
        .filter(|p| {
            let r = base + p * 16 + 12;
            seed.get(r..r + 4)
                .is_some_and(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) >= 0.0)
        })
        .collect();
    let p = pick(&tracked, at)?;
    let off = base + p * 16 + 4 * (at as usize / 7 % 3);
    let mut out = seed.to_vec();
    out.get_mut(off..off + 4)?.copy_from_slice(&f32::NAN.to_le_bytes());
    Some(out)
}

fn unknown_unit(reader: Reader, seed: &[u8]) -> Option<Vec<u8>> {
    let text = std::str::from_utf8(seed).ok();
    match reader {
        Reader::Motive => Some(
            text?
                .replacen("Length Units,Meters", "Length Units,Cubits", 1)
                .into_bytes(),
        ),
        Reader::Trc => Some(
            text?
                .replacen("\tmm\t", "\tcubits\t", 1)
                .replacen("\tmm\n", "\tcubits\n", 1)
                .into_bytes(),
        ),
        Reader::C3d => {
            let at = seed.windows(5).position(|w| w == b"UNITS")?;
            let mm = at + seed[at..].windows(2).position(|w| w == b"mm")?;
            let mut out = seed.to_vec();
            out[mm..mm + 2].copy_from_slice(b"cu");
            Some(out)
        }
        Reader::Mapping => {
            let t = text?;
            Some(match t.find("units = \"") {
                Some(i) => {
                    let s = i + "units = \"".len();
                    let e = s + t[s..].find('"')?;
                    format!("{}cubits{}", &t[..s], &t[e..]).into_bytes()
                }
                None if t.contains("[recording]") => t
                    .replacen("[recording]", "[recording]\nunits = \"cubits\"", 1)
                    .into_bytes(),
                None => format!("{t}\n[recording]\nunits = \"cubits\"\n").into_bytes(),
            })
        }
        _ => None,
    }
}

fn short_row(syntax: Syntax, seed: &[u8], lines: &[usize], at: u32) -> Option<Vec<u8>> {
    match syntax {
        // One cell of a data row removed (with its separator).
        Syntax::Rows(sep, first) => {
            let s = pick(lines.get(first..)?, at)?;
            let line = line_at(seed, s);
            let seps: Vec<usize> = line
                .iter()
                .enumerate()
                .filter(|(_, c)| **c == sep)
                .map(|(i, _)| s + i)
                .collect();
            let k = pick(&seps, at / 3)?;
            let next = seps.iter().copied().find(|&x| x > k).unwrap_or(s + line.len());
            Some(splice(seed, k..next, b""))
        }
        // One value of a frame row removed.
        Syntax::Bvh => {
            let frame_time = seed.windows(11).position(|w| w == b"Frame Time:")?;
            let rows: Vec<usize> = lines.iter().copied().filter(|&l| l > frame_time).collect();
            let s = pick(&rows, at)?;
            let line = line_at(seed, s);
            let start = line.iter().position(|c| !c.is_ascii_whitespace())?;
            let end = start
                + line[start..]
                    .iter()
                    .position(u8::is_ascii_whitespace)
                    .unwrap_or(line.len() - start);
            let end = end + line[end..].iter().take_while(|c| c.is_ascii_whitespace()).count();
            Some(splice(seed, s + start..s + end, b""))
        }
        // DeepMimic: one value of a frame array removed.
        Syntax::Json => {
            let frames = seed.windows(8).position(|w| w == b"\"Frames\"")?;
            let commas: Vec<usize> = seed[frames..]
                .iter()
                .enumerate()
                .filter(|(_, c)| **c == b',')
                .map(|(i, _)| frames + i)
                .filter(|&i| seed[i + 1..].iter().find(|c| !c.is_ascii_whitespace()) != Some(&b'['))
                .collect();
            let k = pick(&commas, at)?;
            let end = k + 1 + seed[k + 1..].iter().position(|c| *c == b',' || *c == b']')?;
            if seed[end] != b',' {
                return None;
            }
            Some(splice(seed, k..end, b""))
        }
        _ => None,
    }
}

/// Where `mutated` departs from `seed`: the line around the first differing byte, for
/// failure messages.
pub fn first_difference(seed: &[u8], mutated: &[u8]) -> String {
    let at = seed
        .iter()
        .zip(mutated)
        .position(|(a, b)| a != b)
        .unwrap_or(seed.len().min(mutated.len()));
    let start = mutated[..at.min(mutated.len())]
        .iter()
        .rposition(|&c| c == b'\n')
        .map_or(0, |p| p + 1);
    let end = mutated[start..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(mutated.len(), |e| start + e);
    let line = String::from_utf8_lossy(&mutated[start..end.min(start + 200)]);
    format!("byte {at}, line {:?}", line)
}

/// Reads `bytes` and judges the outcome: `Err` says what was wrong (an accepted mutation
/// that must be refused, an error of more than one line, an empty error).
pub fn judge(reader: Reader, bytes: &[u8], must_refuse: bool) -> Result<(), String> {
    // As `main` prints it: a newline a message quotes from the input (a JSON key `"a\nb"`,
    // found by the fuzzer in every serde error) is printed as a space.
    match reader.read(bytes).map_err(|e| e.replace('\n', " ")) {
        Ok(()) if must_refuse => Err(format!(
            "{}: a mutation that must be refused was accepted",
            reader.name()
        )),
        Ok(()) => Ok(()),
        Err(e) if e.trim().is_empty() => Err(format!("{}: empty error", reader.name())),
        Err(e) if e.contains('\n') => Err(format!("{}: error of more than one line: {e:?}", reader.name())),
        Err(_) => Ok(()),
    }
}

/// One fuzz input: byte 0 even reads the rest as the file itself; odd mutates a seed (byte 1
/// picks it) by the mutation of bytes 2… Panics on a finding, as a fuzz target must.
pub fn fuzz_one(reader: Reader, data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let (bytes, must_refuse, what) = if mode % 2 == 0 {
        (rest.to_vec(), false, "raw input".to_string())
    } else {
        let seeds = reader.seeds();
        let seed = &seeds[rest.first().copied().unwrap_or(0) as usize % seeds.len()];
        let m = Mutation::from_bytes(rest.get(1..).unwrap_or(&[]));
        let Some(bytes) = mutate(reader, seed, m) else { return };
        let what = format!("{m:?} at {}", first_difference(seed, &bytes));
        (bytes, m.must_refuse(), what)
    };
    if let Err(e) = judge(reader, &bytes, must_refuse) {
        panic!("{what}: {e}");
    }
}
