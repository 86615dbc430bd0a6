//! The states step: each phase with a contact becomes a state labelled G/M/O (Algorithm 1
//! step 8) with the action that led to it (steps 10–15), and the states make the sequence.

use std::collections::BTreeSet;

use mcplan_math::xyzw;
use mcplan_scene::{GROUND, Surface};
use mcplan_sequence::{Contact, ContactSequence, ContactState, RecordedSpan, StateLabel};

use super::phases::PhaseSpan;
use super::runs::Runs;
use super::surfaces::Surfaces;
use super::{Context, Phase};
use crate::MocapError;
use crate::policy::{self, ActionKind, DemoPolicy, Held, PolicyEntry};

/// The states step's result: one state, phase and policy entry per phase with a contact.
#[derive(Default)]
pub(super) struct States {
    pub states: Vec<ContactState>,
    pub phases: Vec<Phase>,
    pub policy: DemoPolicy,
}

/// The states of `phases`: each holds its runs and the feet `extra` adds to it. A phase
/// with no contact is left out, with a warning.
pub(super) fn states(
    cx: &Context<'_>,
    phases: &[PhaseSpan],
    runs: &Runs,
    extra: &[Vec<Held>],
    surfaces: &Surfaces,
    warnings: &mut Vec<String>,
) -> States {
    let (rec, frame_no) = (cx.rec, |f: usize| f + cx.rec.first_frame);
    let mut out = States::default();
    let mut prev: Vec<Held> = Vec::new();
    for (span, extra) in phases.iter().zip(extra) {
        let [a, b] = span.frames;
        let held = held(cx, span, runs, extra, &surfaces.plain);
        if held.is_empty() {
            warnings.push(format!(
                "frames {}–{}: no contact (flight or a missing point); state kept empty-handed out of the sequence",
                frame_no(a),
                frame_no(b)
            ));
            continue;
        }
        let label = label(&held);
        let (kind, links, distance) = if out.states.is_empty() {
            (ActionKind::Start, Vec::new(), None)
        } else {
            policy::action(&prev, &held)
        };
        let entry = PolicyEntry {
            state: out.states.len(),
            label,
            contacts: held.iter().map(|h| format!("{}@{}", h.link, h.surface)).collect(),
            action: kind,
            links,
            distance,
        };
        let action = describe(&entry, &held);
        let middle = (a + b) / 2;
        out.states.push(ContactState {
            label,
            action: action.clone(),
            contacts: contacts(cx, &held, runs, middle),
            posture: None,
            base: None,
            recorded: Some(RecordedSpan {
                frames: [frame_no(a), frame_no(b)],
                time: [rec.times[a], rec.times[b]],
            }),
        });
        out.phases.push(Phase {
            frames: [frame_no(a), frame_no(b)],
            time: [rec.times[a], rec.times[b]],
            label,
            contacts: entry.contacts.clone(),
            action,
            pelvis: pelvis_pose(cx, middle, surfaces.ground_height),
        });
        out.policy.entries.push(entry);
        prev = held;
    }
    out
}

/// The contacts held in `span`: its runs' and the added feet, by link name.
fn held(cx: &Context<'_>, span: &PhaseSpan, runs: &Runs, extra: &[Held], surfaces: &[Surface]) -> Vec<Held> {
    let mut held: Vec<Held> = span
        .runs
        .iter()
        .map(|&r| {
            let run = &runs.list[r];
            Held {
                link: cx.map.contacts[run.point].name.clone(),
                surface: surfaces[run.surface].name.clone(),
                placement: r,
                position: run.position,
            }
        })
        .collect();
    held.extend(extra.iter().cloned());
    held.sort_by(|x, y| x.link.cmp(&y.link));
    held
}

/// G on the ground alone, O off it alone, M mixed.
fn label(held: &[Held]) -> StateLabel {
    let on_ground = held.iter().filter(|h| h.surface == GROUND).count();
    if on_ground == held.len() {
        StateLabel::G
    } else if on_ground == 0 {
        StateLabel::O
    } else {
        StateLabel::M
    }
}

/// The action in words; a placement names the surfaces placed on.
fn describe(entry: &PolicyEntry, held: &[Held]) -> String {
    if entry.action != ActionKind::Place {
        return entry.describe(&[]);
    }
    let on_surfaces: Vec<String> = entry
        .links
        .iter()
        .filter_map(|l| held.iter().find(|h| &h.link == l).map(|h| h.surface.clone()))
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    entry.describe(&on_surfaces)
}

/// The sequence's contacts, each oriented as in its run's middle frame (an added foot: the
/// phase's, `middle`).
fn contacts(cx: &Context<'_>, held: &[Held], runs: &Runs, middle: usize) -> Vec<Contact> {
    held.iter()
        .map(|h| {
            let c = cx.map.contacts.iter().position(|m| m.name == h.link).unwrap_or(0);
            let run_frame = match runs.list.get(h.placement) {
                Some(run) => (run.frames[0] + run.frames[1]) / 2,
                None => middle,
            };
            Contact {
                name: h.link.clone(),
                surface: h.surface.clone(),
                position: h.position,
                quaternion_xyzw: cx.map.contact_pose_orientation(cx.rec, c, run_frame).map(|q| xyzw(&q)),
            }
        })
        .collect()
}

/// The pelvis role's position (above the ground) and orientation at `frame`, when the
/// mapping has it and the recording has its samples there.
fn pelvis_pose(cx: &Context<'_>, frame: usize, ground_height: f64) -> Option<([f64; 3], Option<[f64; 4]>)> {
    let k = cx.map.roles.pelvis.index?;
    let p = cx.map.segment_position(cx.rec, k, frame)?;
    let q = cx.map.segment_orientation(cx.rec, k, frame).map(|q| xyzw(&q));
    Some(([p.x, p.y, p.z - ground_height], q))
}

/// The contact sequence of `states`, checked; its obstacle height is the highest surface
/// off the ground a state touches.
pub(super) fn sequence(
    cx: &Context<'_>,
    states: Vec<ContactState>,
    surfaces: &Surfaces,
    mapping: &str,
) -> Result<ContactSequence, MocapError> {
    if states.is_empty() {
        return Err(MocapError::Detection("no contact detected in any frame".into()));
    }
    let obstacle_height = surfaces
        .detected
        .iter()
        .filter(|s| s.surface.name != GROUND)
        .filter(|s| {
            states
                .iter()
                .any(|st| st.contacts.iter().any(|c| c.surface == s.surface.name))
        })
        .map(|s| s.height_above_ground)
        .fold(None, |m: Option<f64>, h| Some(m.map_or(h, |m| m.max(h))))
        .filter(|h| *h > 0.0);
    let format = &cx.rec.format;
    let sequence = ContactSequence {
        schema_version: Default::default(),
        source: format!("{format} recording"),
        description: format!("detected from a {format} recording with the {mapping} mapping"),
        scale: 1.0,
        obstacle_height,
        states,
    };
    sequence
        .validate()
        .map_err(|e| MocapError::Detection(format!("the detected sequence is invalid: {e}")))?;
    Ok(sequence)
}

#[cfg(test)]
mod tests {
    use super::super::DetectionSettings;
    use super::super::fixture::*;
    use super::*;

    #[test]
    fn every_states_contacts_are_the_ones_held_over_its_frames() {
        let f = fixture();
        let settings = DetectionSettings::default();
        let (surfaces, runs, phases, extra, _) = f.through_feet(&settings);
        let cx = f.cx(&settings);
        let mut warnings = Vec::new();
        let out = states(&cx, &phases, &runs, &extra, &surfaces, &mut warnings);
        assert!(warnings.is_empty(), "every phase has a contact: {warnings:?}");
        assert_eq!(out.states.len(), phases.len());
        assert_eq!(out.phases.len(), phases.len());
        for (i, span) in phases.iter().enumerate() {
            let (state, phase) = (&out.states[i], &out.phases[i]);
            let [a, b] = span.frames;
            assert_eq!(phase.frames, [a, b]);
            assert_eq!(phase.time, [f.rec.times[a], f.rec.times[b]]);
            // The written sequence keeps the same span, so a plan can be related to the recording.
            let recorded = state.recorded.expect("a detected state says where it was recorded");
            assert_eq!((recorded.frames, recorded.time), (phase.frames, phase.time));
            if i > 0 {
                let before = out.states[i - 1].recorded.unwrap();
                assert!(before.frames[1] < recorded.frames[0] && before.time[1] < recorded.time[0]);
            }
            // The contacts: the phase's runs, each overlapping it, and the feet added.
            let mut expected: Vec<(String, String)> = Vec::new();
            for run in span.runs.iter().map(|&r| &runs.list[r]) {
                assert!(run.frames[0] <= b && a <= run.frames[1], "{run:?} is outside {a}–{b}");
                expected.push((
                    f.map.contacts[run.point].name.clone(),
                    surfaces.plain[run.surface].name.clone(),
                ));
            }
            expected.extend(extra[i].iter().map(|h| (h.link.clone(), h.surface.clone())));
            expected.sort();
            let got: Vec<(String, String)> = state
                .contacts
                .iter()
                .map(|c| (c.name.clone(), c.surface.clone()))
                .collect();
            assert_eq!(got, expected, "frames {a}–{b}");
            assert_eq!(
                phase.contacts,
                got.iter().map(|(l, s)| format!("{l}@{s}")).collect::<Vec<_>>()
            );
            let on_ground = got.iter().filter(|(_, s)| s == GROUND).count();
            let label = match on_ground {
                0 => StateLabel::O,
                k if k == got.len() => StateLabel::G,
                _ => StateLabel::M,
            };
            assert_eq!(state.label, label, "frames {a}–{b}");
            // The pelvis, at the phase's middle frame, above the ground.
            let (p, q) = phase.pelvis.unwrap();
            let pv = f.rec.points[3].samples[(a + b) / 2];
            assert_eq!(p, [pv[0], pv[1], pv[2] - surfaces.ground_height]);
            assert_eq!(q, None, "the fixture's pelvis has no orientation");
        }
        let actions: Vec<&str> = out.states.iter().map(|s| s.action.as_str()).collect();
        // The left foot added in the air at the start and its landing are the same links in
        // both states, so the rule of steps 13–15 reports a move of the one that moved most:
        // neither did (the added foot is placed where it lands, straight below).
        assert_eq!(
            actions,
            [
                "start",
                "move RFoot 0.00 m",
                "lift LFoot",
                "place LFoot on plateau1",
                "place LHand on plateau1",
                "lift LHand"
            ]
        );
        assert_eq!(out.policy.entries.len(), out.states.len());
        let seq = sequence(&cx, out.states, &surfaces, "fixture").unwrap();
        assert!((seq.obstacle_height.unwrap() - BOX).abs() < 1e-3);
        assert!(seq.description.ends_with("with the fixture mapping"));
    }

    #[test]
    fn a_phase_without_contact_is_left_out_and_no_state_is_an_error() {
        let f = fixture();
        let settings = DetectionSettings::default();
        let surfaces = f.surfaces();
        let runs = f.runs(&surfaces);
        let flight = [PhaseSpan {
            frames: [0, N - 1],
            runs: Vec::new(),
        }];
        let mut warnings = Vec::new();
        let out = states(
            &f.cx(&settings),
            &flight,
            &runs,
            &[Vec::new()],
            &surfaces,
            &mut warnings,
        );
        assert!(out.states.is_empty() && out.phases.is_empty());
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].starts_with("frames 0–399: no contact"), "{warnings:?}");
        let e = sequence(&f.cx(&settings), out.states, &surfaces, "fixture").unwrap_err();
        assert_eq!(e.to_string(), "detection: no contact detected in any frame");
    }
}
