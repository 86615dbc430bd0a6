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

#[cfg(test)]
mod tests {
    use super::super::fixture::*;
    use super::super::runs::Run;
    use super::*;

    const MIN: usize = 10; // min_state (0.1 s) at 100 Hz

    /// The phases cover `0..n` in order, each at least `MIN` frames, each holding runs that
    /// overlap it and are held together, exactly, over `MIN` frames of it.
    fn check(phases: &[PhaseSpan], runs: &Runs, n: usize) {
        assert_eq!(phases.first().map(|p| p.frames[0]), Some(0));
        assert_eq!(phases.last().map(|p| p.frames[1]), Some(n - 1));
        for w in phases.windows(2) {
            assert_eq!(w[0].frames[1] + 1, w[1].frames[0], "{w:?}");
            assert_ne!(w[0].runs, w[1].runs, "neighbours with the same contacts: {w:?}");
        }
        for p in phases {
            let [a, b] = p.frames;
            assert!(b + 1 - a >= MIN, "{p:?}");
            let mut longest = 0;
            let mut stretch = 0;
            for f in a..=b {
                let held: Vec<usize> = (0..runs.on.len()).filter_map(|c| runs.at(c, f)).collect();
                stretch = if held == p.runs { stretch + 1 } else { 0 };
                longest = longest.max(stretch);
            }
            assert!(longest >= MIN, "{p:?}: its contacts are held together {longest} frames");
        }
    }

    #[test]
    fn the_fixtures_phases_follow_its_contacts() {
        let f = fixture();
        let runs = f.runs(&f.surfaces());
        let phases = f.phases(&runs);
        check(&phases, &runs, N);
        let names = |p: &PhaseSpan| -> Vec<&str> {
            p.runs
                .iter()
                .map(|&r| f.map.contacts[runs.list[r].point].name.as_str())
                .collect()
        };
        let seen: Vec<Vec<&str>> = phases.iter().map(names).collect();
        assert_eq!(
            seen,
            [
                vec!["RFoot"],
                vec!["LFoot", "RFoot"],
                vec!["RFoot"],
                vec!["LFoot", "RFoot"],
                vec!["LFoot", "LHand", "RFoot"],
                vec!["LFoot", "RFoot"],
            ]
        );
    }

    fn run(point: usize, frames: [usize; 2]) -> Run {
        Run {
            point,
            frames,
            surface: 0,
            position: [0.0; 3],
        }
    }

    #[test]
    fn short_phases_merge_into_a_neighbour() {
        // Point 0 holds all along; point 1 for frames 0–4 (a short first phase), then
        // 30–69 with a 3-frame flicker of point 2 at 50–52.
        let n = 100;
        let list = vec![run(0, [0, 99]), run(1, [0, 4]), run(1, [30, 69]), run(2, [50, 52])];
        let mut on = vec![vec![None; n]; 3];
        for r in &list {
            for slot in &mut on[r.point][r.frames[0]..=r.frames[1]] {
                *slot = Some(0);
            }
        }
        let runs = Runs { on, list };
        let phases = phases(&runs, n, &DetectionSettings::default(), 0.01);
        let expected = [([0, 29], vec![0]), ([30, 69], vec![0, 2]), ([70, 99], vec![0])];
        let got: Vec<([usize; 2], Vec<usize>)> = phases.iter().map(|p| (p.frames, p.runs.clone())).collect();
        assert_eq!(got, expected);
        check(&phases, &runs, n);
    }
}
