//! The feet step (Algorithm 1 step 1): both feet are in contact at the initial and goal
//! states, on the highest surface under them, where the runs do not already hold them.

use mcplan_scene::Surface;

use super::phases::PhaseSpan;
use super::runs::Runs;
use super::surfaces::Surfaces;
use super::{Context, DetectionSettings, Log};
use crate::mapping::{ContactSample, Side};
use crate::policy::Held;

/// Per phase, the feet to add to it (placements `usize::MAX − phase`, apart from every run's).
pub(super) fn feet(
    cx: &Context<'_>,
    phases: &[PhaseSpan],
    runs: &Runs,
    surfaces: &Surfaces,
    log: &mut Log,
) -> Vec<Vec<Held>> {
    let (settings, roles, first_frame) = (cx.settings, &cx.map.roles, cx.rec.first_frame);
    let (plain, ground_height) = (&surfaces.plain[..], surfaces.ground_height);
    let mut extra: Vec<Vec<Held>> = vec![Vec::new(); phases.len()];
    if !settings.add_feet || phases.is_empty() {
        return extra;
    }
    let (last, n) = (phases.len() - 1, cx.rec.frames());
    for (state, frame, which) in [(0, 0usize, "initial"), (last, n - 1, "goal")] {
        for side in Side::BOTH {
            let foot = &roles.foot(side).name;
            let Some(c) = roles.foot(side).index else {
                log.warnings
                    .push(format!("{foot} not in the mapping: not added at the {which} state"));
                continue;
            };
            // One state is both the initial and the goal state of a short clip: a foot
            // added as the initial one is not added again.
            if phases[state].runs.iter().any(|&r| runs.list[r].point == c)
                || extra[state].iter().any(|h| &h.link == foot)
            {
                continue;
            }
            let Some(s) = cx.series[c].samples[frame] else {
                log.warnings.push(format!(
                    "{foot} missing at frame {}: not added at the {which} state",
                    frame + first_frame
                ));
                continue;
            };
            let Some(k) = surface_under(&s, plain, settings) else {
                log.warnings.push(format!(
                    "{foot} is over no surface (or more than {} m below one) at frame {}: not added at the {which} state",
                    settings.z_below,
                    frame + first_frame
                ));
                continue;
            };
            log.notes.push(format!(
                "{foot} added at the {which} state on {} ({:.2} m above it at frame {})",
                plain[k].name,
                s.height - plain[k].height,
                frame + first_frame
            ));
            extra[state].push(Held {
                link: foot.clone(),
                surface: plain[k].name.clone(),
                placement: usize::MAX - state,
                position: [s.position.x, s.position.y, plain[k].height - ground_height],
            });
        }
    }
    extra
}

/// The highest surface under `s` that it is not below by more than a contact may penetrate.
fn surface_under(s: &ContactSample, surfaces: &[Surface], settings: &DetectionSettings) -> Option<usize> {
    let xy = [s.position.x, s.position.y];
    (0..surfaces.len())
        .filter(|&k| {
            surfaces[k].contains_xy(xy, -settings.bounds_margin) && surfaces[k].height <= s.height + settings.z_below
        })
        .max_by(|&a, &b| surfaces[a].height.total_cmp(&surfaces[b].height))
}

#[cfg(test)]
mod tests {
    use super::super::fixture::*;
    use super::*;

    /// The feet held in phase `i`: by its runs and added.
    fn feet_in(f: &Fixture, runs: &Runs, phases: &[PhaseSpan], extra: &[Vec<Held>], i: usize) -> Vec<String> {
        let mut v: Vec<String> = phases[i]
            .runs
            .iter()
            .map(|&r| f.map.contacts[runs.list[r].point].name.clone())
            .chain(extra[i].iter().map(|h| h.link.clone()))
            .filter(|l| l.ends_with("Foot"))
            .collect();
        v.sort();
        v
    }

    #[test]
    fn both_feet_are_in_the_initial_and_goal_states() {
        let f = fixture();
        let (surfaces, runs, phases, extra, log) = f.through_feet(&DetectionSettings::default());
        let last = phases.len() - 1;
        for i in [0, last] {
            assert_eq!(feet_in(&f, &runs, &phases, &extra, i), ["LFoot", "RFoot"], "phase {i}");
        }
        // The left foot starts in the air, 0.2 m over the ground: added there, at the
        // ground's height; the goal state has both feet already.
        assert_eq!(extra[0].len(), 1);
        let added = &extra[0][0];
        assert_eq!(
            (added.link.as_str(), added.surface.as_str()),
            ("LFoot", mcplan_scene::GROUND)
        );
        assert_eq!(
            added.position,
            [0.0, 0.1, surfaces.plain[0].height - surfaces.ground_height]
        );
        assert!(added.placement > runs.list.len(), "apart from every run's placement");
        assert!(extra[1..].iter().all(Vec::is_empty));
        assert_eq!(log.notes.len(), 1);
        assert!(
            log.notes[0].starts_with("LFoot added at the initial state on ground (0.20 m above it"),
            "{:?}",
            log.notes
        );
        assert!(log.warnings.is_empty());
        let off = DetectionSettings {
            add_feet: false,
            ..DetectionSettings::default()
        };
        assert!(f.through_feet(&off).3.iter().all(Vec::is_empty));
    }

    #[test]
    fn the_feet_are_the_mappings_foot_roles() {
        let f = fixture_with(
            r#"
            name = "one foot"
            [contact.left_sole]
            points = ["lf"]
            [contact.RFoot]
            points = ["rf"]
            [roles]
            left_foot = "left_sole"
            right_foot = "RFoot"
        "#,
        );
        let (_, _, _, extra, log) = f.through_feet(&DetectionSettings::default());
        assert_eq!(
            extra[0].iter().map(|h| h.link.as_str()).collect::<Vec<_>>(),
            ["left_sole"]
        );
        assert!(log.warnings.is_empty(), "{:?}", log.warnings);
        // A mapping with no right foot: nothing to add, and said.
        let f = fixture_with("name = \"left\"\n[contact.LFoot]\npoints = [\"lf\"]\n");
        let (_, _, _, extra, log) = f.through_feet(&DetectionSettings::default());
        assert_eq!(extra[0].iter().map(|h| h.link.as_str()).collect::<Vec<_>>(), ["LFoot"]);
        assert_eq!(
            log.warnings,
            [
                "RFoot not in the mapping: not added at the initial state",
                "RFoot not in the mapping: not added at the goal state"
            ]
        );
    }
}
