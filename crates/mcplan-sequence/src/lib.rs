//! Contact sequences (DESIGN.md §3): the planner's input, authored or detected from motion
//! capture. A state is a set of contacts (a robot contact point on a named scene surface) with
//! optional demonstrated posture and base pose; consecutive states differ by the action that
//! led from one to the next.

use std::collections::BTreeMap;

use mcplan_math::pose::{BasePose, Configuration, QUATERNION_TOLERANCE};
use serde::{Deserialize, Serialize};

/// The most states a sequence may have (the shipped climb has 8; each is a key-frame
/// optimisation and a transition to plan).
pub const MAX_STATES: usize = 1000;
/// The most contacts one state may hold (a robot has a handful of contact points).
pub const MAX_CONTACTS_PER_STATE: usize = 64;

/// Where a state is: on the ground, mixed (ground and obstacle), on the obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StateLabel {
    /// Every contact on the ground.
    G,
    /// Contacts on the ground and on the obstacle.
    M,
    /// Every contact on the obstacle.
    O,
}

/// One contact of a state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Robot contact point (`LHand`, `LFoot`, …).
    pub name: String,
    /// Scene surface it rests on (`ground`, `box.top`, or an obstacle name for its top).
    pub surface: String,
    /// Contact position on the surface (m, world; demonstrator scale before retargeting).
    pub position: [f64; 3],
    /// Orientation of the contact link (default: as the planner chooses; feet flat).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion_xyzw: Option<[f64; 4]>,
}

/// One state `(Cᵢ, Qᵢ)` of the sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactState {
    /// G, M or O.
    pub label: StateLabel,
    /// What led here from the previous state ("start", "place LHand", …).
    #[serde(default)]
    pub action: String,
    /// The contacts held in this state.
    #[serde(rename = "contact", alias = "contacts", default)]
    pub contacts: Vec<Contact>,
    /// Demonstrated joint posture (rad), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub posture: Option<BTreeMap<String, f64>>,
    /// Demonstrated base pose, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<BasePose>,
    /// Where a detected state lies in its recording (none for an authored state).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorded: Option<RecordedSpan>,
}

/// The frames and times of the recording a detected state spans, so that whatever is planned
/// from the state can be related to the demonstration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedSpan {
    /// First and last frame, in the file's numbering.
    pub frames: [usize; 2],
    /// Their times (s).
    pub time: [f64; 2],
}

impl ContactState {
    /// The contact named `name`, if held.
    pub fn contact(&self, name: &str) -> Option<&Contact> {
        self.contacts.iter().find(|c| c.name == name)
    }

    /// The demonstrated posture as a configuration (base pose if given).
    pub fn configuration(&self) -> Option<Configuration> {
        self.posture.as_ref().map(|joints| Configuration {
            base: self.base.clone(),
            joints: joints.clone(),
        })
    }
}

/// The format version of a contact sequence (`contact_sequence.json`, authored demonstrations).
/// 1.1 added a state's `recorded` span.
pub type SequenceFormat = mcplan_math::FormatVersion<1, 1>;

/// A contact sequence `CS = (C0, Q0) … (Cn, Qn)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSequence {
    /// The format version (optional in an authored file).
    #[serde(default)]
    pub schema_version: SequenceFormat,
    /// Where it came from: `"authored"`, or the motion-capture file it was detected in.
    pub source: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Length scale from the demonstrator to the robot (robot = scale × demonstrator).
    #[serde(default = "one")]
    pub scale: f64,
    /// Height of the obstacle in the demonstration (m, demonstrator scale), if known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obstacle_height: Option<f64>,
    /// The states, in order.
    #[serde(rename = "state", alias = "states")]
    pub states: Vec<ContactState>,
}

fn one() -> f64 {
    1.0
}

/// Why a sequence file was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SequenceError {
    /// TOML syntax or shape.
    #[error("contact sequence: {0}")]
    Toml(String),
    /// JSON syntax or shape.
    #[error("contact sequence: {0}")]
    Json(#[from] serde_json::Error),
    /// A value out of range or a name that does not resolve.
    #[error("contact sequence: {0}")]
    Invalid(String),
}

impl ContactSequence {
    /// Parses TOML (the authored form) and checks it.
    pub fn from_toml(text: &str) -> Result<Self, SequenceError> {
        let seq: Self = toml::from_str(text).map_err(|e| {
            let msg = e.message().to_string();
            match e.span() {
                Some(span) => {
                    let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                    SequenceError::Toml(format!("line {line}: {msg}"))
                }
                None => SequenceError::Toml(msg),
            }
        })?;
        seq.validate()?;
        Ok(seq)
    }

    /// Parses JSON (the plan-folder form) and checks it.
    pub fn from_json(text: &str) -> Result<Self, SequenceError> {
        let seq: Self = serde_json::from_str(text)?;
        seq.validate()?;
        Ok(seq)
    }

    /// Checks what serde cannot: finite numbers, a positive scale, non-empty states with
    /// unique contact names, unit quaternions.
    pub fn validate(&self) -> Result<(), SequenceError> {
        let bad = |m: String| Err(SequenceError::Invalid(m));
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return bad(format!("scale must be positive, got {}", self.scale));
        }
        if let Some(h) = self.obstacle_height
            && !(h.is_finite() && h > 0.0)
        {
            return bad(format!("obstacle_height must be positive, got {h}"));
        }
        if self.states.is_empty() {
            return bad("no state".into());
        }
        if self.states.len() > MAX_STATES {
            return bad(format!(
                "{} states, more than the limit of {MAX_STATES}",
                self.states.len()
            ));
        }
        for (i, s) in self.states.iter().enumerate() {
            if s.contacts.is_empty() {
                return bad(format!("state {i} has no contact"));
            }
            if s.contacts.len() > MAX_CONTACTS_PER_STATE {
                return bad(format!(
                    "state {i} has {} contacts, more than the limit of {MAX_CONTACTS_PER_STATE}",
                    s.contacts.len()
                ));
            }
            for (k, c) in s.contacts.iter().enumerate() {
                if s.contacts[..k].iter().any(|o| o.name == c.name) {
                    return bad(format!("state {i}: contact {:?} listed twice", c.name));
                }
                if !c.position.iter().all(|v| v.is_finite()) {
                    return bad(format!("state {i}: contact {:?} position is not finite", c.name));
                }
                if let Some(q) = c.quaternion_xyzw {
                    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                    if !n.is_finite() || (n - 1.0).abs() > QUATERNION_TOLERANCE {
                        return bad(format!(
                            "state {i}: contact {:?} quaternion is not unit (norm {n})",
                            c.name
                        ));
                    }
                }
            }
            if let Some(p) = &s.posture
                && let Some((name, v)) = p.iter().find(|(_, v)| !v.is_finite())
            {
                return bad(format!("state {i}: posture of {name} is not finite ({v})"));
            }
            if let Some(base) = &s.base
                && let Err(e) = base.to_iso()
            {
                return bad(format!("state {i}: base pose: {e}"));
            }
            if let Some(r) = &s.recorded
                && !(r.frames[0] <= r.frames[1] && r.time.iter().all(|t| t.is_finite()) && r.time[0] <= r.time[1])
            {
                return bad(format!(
                    "state {i}: recorded span frames {:?} at {:?} s is not an ordered, finite interval",
                    r.frames, r.time
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const AUTHORED: &str = r#"
source = "authored"
[[state]]
label = "G"
contact = [{ name = "LFoot", surface = "ground", position = [0.0, 0.1, 0.0] }]
"#;

    #[test]
    fn a_recorded_span_reads_back_and_an_authored_state_has_none() {
        let authored = ContactSequence::from_toml(AUTHORED).unwrap();
        assert_eq!(authored.states[0].recorded, None);
        let mut detected = authored.clone();
        detected.states[0].recorded = Some(RecordedSpan {
            frames: [12, 40],
            time: [0.48, 1.6],
        });
        let back = ContactSequence::from_json(&serde_json::to_string(&detected).unwrap()).unwrap();
        assert_eq!(back, detected);
        let toml_back = ContactSequence::from_toml(&toml::to_string(&detected).unwrap()).unwrap();
        assert_eq!(toml_back.states[0].recorded, detected.states[0].recorded);
        // Written without a span, a state has no `recorded` key (files of 1.0 are unchanged).
        assert!(!serde_json::to_string(&authored).unwrap().contains("recorded"));
    }

    #[test]
    fn a_disordered_or_non_finite_span_is_refused_in_one_line() {
        for (frames, time) in [
            ([40, 12], [0.48, 1.6]),
            ([12, 40], [1.6, 0.48]),
            ([12, 40], [f64::NAN, 1.6]),
        ] {
            let mut seq = ContactSequence::from_toml(AUTHORED).unwrap();
            seq.states[0].recorded = Some(RecordedSpan { frames, time });
            let e = seq.validate().unwrap_err().to_string();
            assert!(e.contains("state 0: recorded span") && !e.contains('\n'), "{e}");
        }
        let text = AUTHORED.replace(
            "label = \"G\"",
            "label = \"G\"\nrecorded = { frames = [3, 1], time = [0.0, 1.0] }",
        );
        let e = ContactSequence::from_toml(&text).unwrap_err().to_string();
        assert!(e.contains("recorded span"), "{e}");
    }

    #[test]
    fn a_version_1_0_file_still_reads() {
        let text = format!("schema_version = \"1.0\"\n{AUTHORED}");
        assert!(ContactSequence::from_toml(&text).is_ok());
    }
}
