//! BVH (Biovision hierarchy), parsed here: `HIERARCHY` with per-joint channel orders,
//! `OFFSET`s and `End Site`s, then `MOTION` with `Frames:` and `Frame Time:`; forward
//! kinematics gives every joint's and end site's world position and orientation.

use nalgebra::{UnitQuaternion, Vector3};

use crate::MocapError;
use crate::recording::{LengthUnit, MAX_RECORDING_SAMPLES, OrientationTrack, ReadOptions, Recording, Track, UpAxis};

/// One BVH channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Translation along x.
    Xposition,
    /// Translation along y.
    Yposition,
    /// Translation along z.
    Zposition,
    /// Rotation about x (degrees).
    Xrotation,
    /// Rotation about y (degrees).
    Yrotation,
    /// Rotation about z (degrees).
    Zrotation,
}

impl Channel {
    fn parse(s: &str) -> Option<Self> {
        Some(match s.to_ascii_lowercase().as_str() {
            "xposition" => Self::Xposition,
            "yposition" => Self::Yposition,
            "zposition" => Self::Zposition,
            "xrotation" => Self::Xrotation,
            "yrotation" => Self::Yrotation,
            "zrotation" => Self::Zrotation,
            _ => return None,
        })
    }

    /// The name BVH files use.
    pub fn name(self) -> &'static str {
        match self {
            Self::Xposition => "Xposition",
            Self::Yposition => "Yposition",
            Self::Zposition => "Zposition",
            Self::Xrotation => "Xrotation",
            Self::Yrotation => "Yrotation",
            Self::Zrotation => "Zrotation",
        }
    }

    fn is_rotation(self) -> bool {
        matches!(self, Self::Xrotation | Self::Yrotation | Self::Zrotation)
    }
}

/// A joint or end site of the hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct BvhJoint {
    /// Joint name; an end site is named `<parent>_End`.
    pub name: String,
    /// Index of the parent joint (`None` for the root); parents come before children.
    pub parent: Option<usize>,
    /// Translation from the parent, in the parent's frame (file units).
    pub offset: [f64; 3],
    /// Channels in file order (empty for end sites).
    pub channels: Vec<Channel>,
    /// Whether this is an `End Site`.
    pub end_site: bool,
}

/// A parsed BVH file.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// Joints in file order (depth first).
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Channel values, one row per frame, in joint then channel order.
    pub motion: Vec<Vec<f64>>,
}

struct Tokens<'a> {
    items: Vec<(usize, &'a str)>,
    next: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let items = text
            .lines()
            .enumerate()
            .flat_map(|(i, l)| l.split_whitespace().map(move |t| (i + 1, t)))
            .collect();
        Self { items, next: 0 }
    }

    fn line(&self) -> usize {
        self.items.get(self.next).or(self.items.last()).map_or(1, |t| t.0)
    }

    fn take(&mut self, what: &str) -> Result<&'a str, MocapError> {
        let t = self
            .items
            .get(self.next)
            .ok_or_else(|| MocapError::Bvh(format!("file ends where {what} was expected (line {})", self.line())))?;
        self.next += 1;
        Ok(t.1)
    }

    fn expect(&mut self, word: &str) -> Result<(), MocapError> {
        let line = self.line();
        let t = self.take(word)?;
        if t.eq_ignore_ascii_case(word) {
            Ok(())
        } else {
            Err(MocapError::Bvh(format!("line {line}: expected {word:?}, found {t:?}")))
        }
    }

    fn number(&mut self, what: &str) -> Result<f64, MocapError> {
        let line = self.line();
        let t = self.take(what)?;
        parse_number(t).ok_or_else(|| MocapError::Bvh(format!("line {line}: {what} {t:?} is not a finite number")))
    }
}

/// `.0083333` and `-.5` are numbers in CMU conversions; NaN and infinities are not.
fn parse_number(t: &str) -> Option<f64> {
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// Deepest joint nesting accepted. A human skeleton is about 10 deep (hips to finger tip);
/// this leaves room for any rig while keeping forward kinematics and the round trip linear.
pub const MAX_BVH_DEPTH: usize = 256;

/// Parses BVH text. Errors name the line. Time is linear in the text's length.
pub fn parse_bvh(text: &str) -> Result<Bvh, MocapError> {
    let mut tok = Tokens::new(text);
    tok.expect("HIERARCHY")?;
    let mut joints: Vec<BvhJoint> = Vec::new();
    let mut names: std::collections::HashSet<String> = std::collections::HashSet::new();
    let mut end_sites: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
    // An explicit stack rather than recursion: deep nesting in a hostile file cannot overflow.
    let mut stack: Vec<usize> = Vec::new();
    let mut started = false;
    loop {
        let line = tok.line();
        let word = tok.take("a joint")?;
        match word.to_ascii_uppercase().as_str() {
            "ROOT" | "JOINT" => {
                if word.eq_ignore_ascii_case("ROOT") != stack.is_empty() || (started && stack.is_empty()) {
                    return Err(MocapError::Bvh(format!(
                        "line {line}: {word} out of place (one ROOT, JOINTs inside it)"
                    )));
                }
                started = true;
                if stack.len() == MAX_BVH_DEPTH {
                    return Err(MocapError::Bvh(format!(
                        "line {line}: joints nested deeper than {MAX_BVH_DEPTH}"
                    )));
                }
                let name = tok.take("a joint name")?.to_string();
                if !names.insert(name.clone()) {
                    return Err(MocapError::Bvh(format!("line {line}: joint {name:?} defined twice")));
                }
                tok.expect("{")?;
                tok.expect("OFFSET")?;
                let offset = [
                    tok.number("OFFSET x")?,
                    tok.number("OFFSET y")?,
                    tok.number("OFFSET z")?,
                ];
                let cline = tok.line();
                tok.expect("CHANNELS")?;
                let n = tok.number("channel count")?;
                if !(n.fract() == 0.0 && (0.0..=6.0).contains(&n)) {
                    return Err(MocapError::Bvh(format!(
                        "line {cline}: joint {name:?}: {n} channels (0 to 6 allowed)"
                    )));
                }
                let mut channels = Vec::new();
                for _ in 0..n as usize {
                    let l = tok.line();
                    let c = tok.take("a channel")?;
                    let ch = Channel::parse(c)
                        .ok_or_else(|| MocapError::Bvh(format!("line {l}: joint {name:?}: unknown channel {c:?}")))?;
                    if channels.contains(&ch) {
                        return Err(MocapError::Bvh(format!(
                            "line {l}: joint {name:?}: channel {c} listed twice"
                        )));
                    }
                    channels.push(ch);
                }
                joints.push(BvhJoint {
                    name,
                    parent: stack.last().copied(),
                    offset,
                    channels,
                    end_site: false,
                });
                stack.push(joints.len() - 1);
            }
            "END" => {
                let Some(&parent) = stack.last() else {
                    return Err(MocapError::Bvh(format!("line {line}: End Site outside a joint")));
                };
                tok.expect("Site")?;
                tok.expect("{")?;
                tok.expect("OFFSET")?;
                let offset = [
                    tok.number("OFFSET x")?,
                    tok.number("OFFSET y")?,
                    tok.number("OFFSET z")?,
                ];
                tok.expect("}")?;
                let base = format!("{}_End", joints[parent].name);
                // The next free suffix per joint, so many end sites stay linear.
                let k = end_sites.entry(parent).or_insert(1);
                let mut name = base.clone();
                while names.contains(&name) {
                    *k += 1;
                    name = format!("{base}{k}");
                }
                names.insert(name.clone());
                joints.push(BvhJoint {
                    name,
                    parent: Some(parent),
                    offset,
                    channels: Vec::new(),
                    end_site: true,
                });
            }
            "}" => {
                if stack.pop().is_none() {
                    return Err(MocapError::Bvh(format!("line {line}: unmatched \"}}\"")));
                }
            }
            "MOTION" if started && stack.is_empty() => break,
            _ => {
                return Err(MocapError::Bvh(format!(
                    "line {line}: unexpected {word:?} in the hierarchy"
                )));
            }
        }
    }
    let motion_line = tok.items[tok.next - 1].0;
    tok.expect("Frames:")?;
    let n = tok.number("the frame count")?;
    if !(n.fract() == 0.0 && n >= 1.0) {
        return Err(MocapError::Bvh(format!("Frames: {n} is not a positive whole number")));
    }
    let frames = n as usize;
    tok.expect("Frame")?;
    tok.expect("Time:")?;
    let frame_time = tok.number("the frame time")?;
    if frame_time <= 0.0 {
        return Err(MocapError::Bvh(format!("Frame Time: {frame_time} is not positive")));
    }
    let width: usize = joints.iter().map(|j| j.channels.len()).sum();
    if width == 0 {
        return Err(MocapError::Bvh("the hierarchy has no channel: nothing moves".into()));
    }
    // Frame rows are lines: a row with the wrong number of values is an error on its line
    // rather than a silent shift of every later value.
    let header_end_line = tok.items.get(tok.next - 1).map_or(motion_line, |t| t.0);
    let mut motion = Vec::with_capacity(frames.min(1 << 20));
    for (i, line) in text.lines().enumerate().skip(header_end_line) {
        let values: Vec<&str> = line.split_whitespace().collect();
        if values.is_empty() {
            continue;
        }
        if motion.len() == frames {
            return Err(MocapError::Bvh(format!(
                "line {}: more frames than Frames: {frames}",
                i + 1
            )));
        }
        if values.len() != width {
            return Err(MocapError::Bvh(format!(
                "line {}: frame {} has {} values, the hierarchy has {width} channels",
                i + 1,
                motion.len(),
                values.len()
            )));
        }
        let row = values
            .iter()
            .map(|v| {
                parse_number(v).ok_or_else(|| MocapError::Bvh(format!("line {}: {v:?} is not a finite number", i + 1)))
            })
            .collect::<Result<Vec<f64>, _>>()?;
        motion.push(row);
    }
    if motion.len() != frames {
        return Err(MocapError::Bvh(format!(
            "truncated: Frames: {frames} but {} frame rows",
            motion.len()
        )));
    }
    Ok(Bvh {
        joints,
        frame_time,
        motion,
    })
}

impl Bvh {
    /// World position (file units) and orientation of every joint and end site at `frame`.
    /// Rotation channels compose in their listed order (`Z X Y` is `Rz·Rx·Ry`, intrinsic);
    /// translation channels add to the offset.
    pub fn world_poses(&self, frame: usize) -> Vec<(Vector3<f64>, UnitQuaternion<f64>)> {
        let row = &self.motion[frame];
        let mut out: Vec<(Vector3<f64>, UnitQuaternion<f64>)> = Vec::with_capacity(self.joints.len());
        let mut k = 0;
        for j in &self.joints {
            let mut t = Vector3::from(j.offset);
            let mut r = UnitQuaternion::identity();
            for c in &j.channels {
                let v = row[k];
                k += 1;
                match c {
                    Channel::Xposition => t.x += v,
                    Channel::Yposition => t.y += v,
                    Channel::Zposition => t.z += v,
                    Channel::Xrotation => r *= UnitQuaternion::from_axis_angle(&Vector3::x_axis(), v.to_radians()),
                    Channel::Yrotation => r *= UnitQuaternion::from_axis_angle(&Vector3::y_axis(), v.to_radians()),
                    Channel::Zrotation => r *= UnitQuaternion::from_axis_angle(&Vector3::z_axis(), v.to_radians()),
                }
            }
            out.push(match j.parent {
                None => (t, r),
                Some(p) => {
                    let (pp, pr) = out[p];
                    (pp + pr * t, pr * r)
                }
            });
        }
        out
    }

    /// Whether frame 0 is a rest (T-)pose prepended to the take, as cgspeed's CMU conversions
    /// do: its rotations average under 1° (a few joints keep a small rest angle) while the
    /// rest of the take averages over 2°.
    pub fn first_frame_is_t_pose(&self) -> bool {
        if self.motion.len() < 2 {
            return false;
        }
        let mean_rotation = |row: &Vec<f64>| {
            let (mut sum, mut n, mut k) = (0.0, 0usize, 0);
            for j in &self.joints {
                for c in &j.channels {
                    if c.is_rotation() {
                        sum += row[k].abs();
                        n += 1;
                    }
                    k += 1;
                }
            }
            if n == 0 { f64::NAN } else { sum / n as f64 }
        };
        let first = mean_rotation(&self.motion[0]);
        let later: Vec<f64> = self.motion[1..].iter().take(200).map(mean_rotation).collect();
        let take = later.iter().sum::<f64>() / later.len() as f64;
        first < 1.0 && take > 2.0
    }

    /// Vertical extent of the rest pose (offsets only) along `up`, in file units: the
    /// figure's height, used to guess the unit.
    pub fn rest_height(&self, up: UpAxis) -> f64 {
        let mut pos: Vec<Vector3<f64>> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let o = Vector3::from(j.offset);
            pos.push(j.parent.map_or(o, |p| pos[p] + o));
        }
        let axis = if up == UpAxis::Y { 1 } else { 2 };
        let lo = pos.iter().map(|p| p[axis]).fold(f64::INFINITY, f64::min);
        let hi = pos.iter().map(|p| p[axis]).fold(f64::NEG_INFINITY, f64::max);
        hi - lo
    }

    /// Writes the BVH text back (the round trip of the property tests).
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::from("HIERARCHY\n");
        let mut open: Vec<usize> = Vec::new();
        for (i, j) in self.joints.iter().enumerate() {
            while let Some(&top) = open.last() {
                if Some(top) == j.parent {
                    break;
                }
                open.pop();
                let _ = writeln!(s, "{}}}", "  ".repeat(open.len()));
            }
            let pad = "  ".repeat(open.len());
            let [x, y, z] = j.offset;
            if j.end_site {
                let _ = writeln!(s, "{pad}End Site\n{pad}{{\n{pad}  OFFSET {x} {y} {z}\n{pad}}}");
                continue;
            }
            let kind = if j.parent.is_none() { "ROOT" } else { "JOINT" };
            let _ = writeln!(s, "{pad}{kind} {}\n{pad}{{\n{pad}  OFFSET {x} {y} {z}", j.name);
            let names: Vec<&str> = j.channels.iter().map(|c| c.name()).collect();
            let _ = writeln!(s, "{pad}  CHANNELS {} {}", names.len(), names.join(" "));
            open.push(i);
        }
        while open.pop().is_some() {
            let _ = writeln!(s, "{}}}", "  ".repeat(open.len()));
        }
        let _ = writeln!(
            s,
            "MOTION\nFrames: {}\nFrame Time: {}",
            self.motion.len(),
            self.frame_time
        );
        for row in &self.motion {
            let v: Vec<String> = row.iter().map(|x| x.to_string()).collect();
            let _ = writeln!(s, "{}", v.join(" "));
        }
        s
    }
}

/// The unit a figure of rest height `h` (file units) is most plausibly written in, for a
/// human 1–2.5 m tall.
fn guess_unit(h: f64) -> Option<LengthUnit> {
    if (1.0..3.0).contains(&h) {
        Some(LengthUnit::Metre)
    } else if (40.0..100.0).contains(&h) {
        Some(LengthUnit::Inch)
    } else if (100.0..300.0).contains(&h) {
        Some(LengthUnit::Centimetre)
    } else if (1000.0..3000.0).contains(&h) {
        Some(LengthUnit::Millimetre)
    } else {
        None
    }
}

/// Reads a BVH file into world positions of every joint and end site (and joint
/// orientations). Frames keep the file's numbering and time even when a T-pose frame 0 is
/// dropped; the unit is guessed from the figure's height unless given, y is up unless told.
pub fn read_bvh(text: &str, options: &ReadOptions) -> Result<Recording, MocapError> {
    let bvh = parse_bvh(text)?;
    let up = options.up.unwrap_or(UpAxis::Y);
    let mut notes = Vec::new();
    let unit = match options.units {
        Some(u) => u,
        None => {
            let h = bvh.rest_height(up);
            let u = guess_unit(h).ok_or_else(|| {
                MocapError::Bvh(format!(
                    "cannot tell the unit from a rest height of {h:.3} file units; set `units` in the mapping"
                ))
            })?;
            notes.push(format!("unit guessed from the rest height {h:.2}: {u:?}"));
            u
        }
    };
    let skip = usize::from(bvh.first_frame_is_t_pose() && !options.keep_t_pose);
    if skip == 1 {
        notes.push("frame 0 is a T-pose (rotations average under 1°): dropped".into());
    }
    let frames = bvh.motion.len() - skip;
    if frames == 0 {
        return Err(MocapError::Bvh("no frame after the T-pose".into()));
    }
    let tracks = bvh.joints.len() + bvh.joints.iter().filter(|j| !j.end_site).count();
    if tracks.saturating_mul(frames) > MAX_RECORDING_SAMPLES {
        return Err(MocapError::Bvh(format!(
            "{tracks} tracks × {frames} frames is more than the limit of {MAX_RECORDING_SAMPLES} samples"
        )));
    }
    let times = (skip..bvh.motion.len()).map(|i| i as f64 * bvh.frame_time).collect();
    let mut rec = Recording::new("bvh", times);
    rec.first_frame = skip;
    rec.notes = notes;
    rec.points = bvh
        .joints
        .iter()
        .map(|j| Track {
            name: j.name.clone(),
            samples: Vec::with_capacity(frames),
        })
        .collect();
    rec.orientations = bvh
        .joints
        .iter()
        .filter(|j| !j.end_site)
        .map(|j| OrientationTrack {
            name: j.name.clone(),
            samples: Vec::with_capacity(frames),
        })
        .collect();
    for f in skip..bvh.motion.len() {
        let poses = bvh.world_poses(f);
        let mut o = 0;
        for (k, (j, (p, r))) in bvh.joints.iter().zip(poses).enumerate() {
            rec.points[k].samples.push([p.x, p.y, p.z]);
            if !j.end_site {
                rec.orientations[o].samples.push([r.i, r.j, r.k, r.w]);
                o += 1;
            }
        }
    }
    rec.normalise(unit, up);
    rec.validate()?;
    Ok(rec)
}
