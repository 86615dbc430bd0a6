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
