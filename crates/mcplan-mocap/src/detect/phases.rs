//! The phases step: frames with the same runs held make a phase (Algorithm 1 step 8's
//! per-frame contact sets); phases shorter than `min_state` merge into a neighbour.

use super::DetectionSettings;
use super::runs::Runs;

/// A phase: its frames and the runs held in it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct PhaseSpan {
    /// First and last frame (indices).
    pub frames: [usize; 2],
    /// Indices into [`Runs::list`], by contact point.
    pub runs: Vec<usize>,
}

/// The phases of `n` frames, in order; they cover every frame once.
pub(super) fn phases(runs: &Runs, n: usize, settings: &DetectionSettings, dt: f64) -> Vec<PhaseSpan> {
    let min_frames = ((settings.min_state / dt).round() as usize).max(1);
    merge_short(contact_sets(runs, n), min_frames)
}

/// Maximal stretches of frames with the same runs held.
fn contact_sets(runs: &Runs, n: usize) -> Vec<PhaseSpan> {
    let mut out: Vec<PhaseSpan> = Vec::new();
    for f in 0..n {
        let held: Vec<usize> = (0..runs.on.len()).filter_map(|c| runs.at(c, f)).collect();
        match out.last_mut() {
            Some(p) if p.runs == held => p.frames[1] = f,
            _ => out.push(PhaseSpan {
                frames: [f, f],
                runs: held,
            }),
        }
    }
    out
}

/// A phase shorter than `min_frames` joins the one before it (a short first phase the one
/// after it), and neighbours with the same runs join.
fn merge_short(phases: Vec<PhaseSpan>, min_frames: usize) -> Vec<PhaseSpan> {
    let len = |p: &PhaseSpan| p.frames[1] + 1 - p.frames[0];
    let mut merged: Vec<PhaseSpan> = Vec::new();
    for p in phases {
        let short = len(&p) < min_frames;
        let only_one = merged.len() == 1;
        match merged.last_mut() {
            Some(last) if short => last.frames[1] = p.frames[1],
            Some(last) if last.runs == p.runs => last.frames[1] = p.frames[1],
            Some(last) if len(last) < min_frames && only_one => {
                // A short first phase joins the next one.
                *last = PhaseSpan {
                    frames: [last.frames[0], p.frames[1]],
                    runs: p.runs,
                };
            }
            _ => merged.push(p),
        }
    }
    merged
}
