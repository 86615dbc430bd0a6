//! The contact log: which robot contact point touched which scene surface when, and its
//! comparison with the planned contact phases.

use std::collections::BTreeMap;

use mcplan_model::math::Iso3;
use mcplan_model::math::Vec3;
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use mcplan_trajectory::SupportInterval;
use serde::{Deserialize, Serialize};

use crate::engine::{EngineContact, Solid};
use crate::sensed::SensedContacts;

/// A contact point or link and a surface, with the intervals they touched.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactRecord {
    /// A profile contact point (`LFoot` …) or, for a link without one, `link:<body name>`.
    pub contact: String,
    /// `ground`, `<obstacle>.top` or `<obstacle>.side`.
    pub surface: String,
    /// Touching intervals `[start, end]` (s), gaps shorter than the settings' `contact_gap`
    /// bridged.
    pub intervals: Vec<[f64; 2]>,
}

/// A planned support that was absent for longer than the settings' `contact_loss_time`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactLoss {
    /// Contact point.
    pub contact: String,
    /// Planned surface.
    pub surface: String,
    /// The planned support `[start, end]` (s).
    pub planned: [f64; 2],
    /// Start of the absence (s).
    pub start: f64,
    /// End of the absence (s).
    pub end: f64,
}

/// A contact no planned phase explains, longer than the settings' `contact_loss_time`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnplannedContact {
    /// Contact point or `link:<name>`.
    pub contact: String,
    /// Surface touched.
    pub surface: String,
    /// Start (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
}

/// Names engine contacts: each touching point is given to the robot contact point of its
/// body nearest to it, and its solid to a surface.
#[derive(Clone, Debug)]
pub(crate) struct ContactNamer {
    /// Per body: the contact points on it (name index, frame origin in the body frame).
    per_body: Vec<Vec<(usize, Vec3)>>,
    names: Vec<String>,
    /// Per solid (in [`Solid::index`] order): its top's name, then its side's (the ground's
    /// twice).
    surfaces: Vec<String>,
    /// Per solid: the height of its top (the ground's infinite: all of it is top).
    tops: Vec<f64>,
}

/// An engine contact named: a contact point (or link, past the contact points: see
/// [`ContactNamer::names`]) and a surface, both indices into the namer's tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) struct NamedContact {
    pub(crate) contact: usize,
    pub(crate) surface: usize,
}

/// Points within this of an obstacle's top height touch its top (m).
const TOP_TOLERANCE: f64 = 0.02;

impl ContactNamer {
    pub(crate) fn new(robot: &Robot, scene: &Scene) -> Self {
        let model = &robot.model;
        let mut per_body = vec![Vec::new(); model.bodies.len()];
        let mut names: Vec<String> = robot.contacts.iter().map(|c| c.name.clone()).collect();
        for (k, c) in robot.contacts.iter().enumerate() {
            // A toe is part of its sole: touches there are the sole's.
            if sole_of(robot, k).is_some() {
                continue;
            }
            let f = model.frame(c.frame);
            per_body[f.body.0].push((k, f.body_from_frame.translation.vector));
        }
        let link_names = model.bodies.iter().map(|b| format!("link:{}", b.name));
        let first_link = names.len();
        names.extend(link_names);
        for (b, list) in per_body.iter_mut().enumerate() {
            if list.is_empty() {
                list.push((first_link + b, Vec3::zeros()));
            }
        }
        let ground = scene.ground_surface().name;
        let mut surfaces = vec![ground.clone(), ground];
        let mut tops = vec![f64::INFINITY];
        for o in &scene.obstacles {
            surfaces.extend([o.top().name, format!("{}.side", o.name)]);
            tops.push(o.top_height());
        }
        Self {
            per_body,
            names,
            surfaces,
            tops,
        }
    }

    /// The contact point and surface of one engine contact, its body at `world_from_body`.
    pub(crate) fn name(&self, world_from_body: &Iso3, c: &EngineContact) -> NamedContact {
        let list = &self.per_body[c.body.0];
        let contact = if list.len() == 1 {
            list[0].0
        } else {
            let local = world_from_body
                .inverse_transform_point(&nalgebra::Point3::from(c.point))
                .coords;
            let dist = |p: Vec3| (p - local).norm();
            list.iter()
                .min_by(|a, b| dist(a.1).total_cmp(&dist(b.1)))
                .map_or(list[0].0, |x| x.0)
        };
        let solid = c.solid.index().min(self.tops.len() - 1);
        let top = c.point.z >= self.tops[solid] - TOP_TOLERANCE || c.solid == Solid::Ground;
        NamedContact {
            contact,
            surface: 2 * solid + usize::from(!top),
        }
    }

    pub(crate) fn contact_name(&self, k: usize) -> &str {
        &self.names[k]
    }

    pub(crate) fn surface_name(&self, s: usize) -> &str {
        &self.surfaces[s]
    }

    /// Every name [`Self::name`] can give: the contact points, then `link:<body>` per body.
    pub(crate) fn names(&self) -> &[String] {
        &self.names
    }
}

/// Whether a support with planned intervals `phases` (`[start, end]`, s) holds at `t` of a
/// motion lasting `duration`: the supports planned to its end go on while its last posture is
/// held.
pub(crate) fn supported_at(phases: &[[f64; 2]], t: f64, duration: f64) -> bool {
    phases
        .iter()
        .any(|p| p[0] <= t && (t <= p[1] || p[1] >= duration - 1e-9))
}

/// The sole a toe belongs to: for a radius-0 point contact on a body that carries a surface
/// contact (the planner's pivot when a foot breaks contact), that contact's index.
pub(crate) fn sole_of(robot: &Robot, k: usize) -> Option<usize> {
    let model = &robot.model;
    let c = &robot.contacts[k];
    if c.kind != mcplan_robot::ContactKind::Point || c.radius != 0.0 {
        return None;
    }
    let body = model.frame(c.frame).body;
    robot
        .contacts
        .iter()
        .position(|o| o.kind != mcplan_robot::ContactKind::Point && model.frame(o.frame).body == body)
}

/// Accumulates touching intervals per (contact, surface).
#[derive(Clone, Debug, Default)]
pub(crate) struct ContactLog {
    open: BTreeMap<(String, String), Vec<[f64; 2]>>,
    gap: f64,
    /// The step's (contact, surface) pairs, each once (a reused buffer).
    seen: Vec<NamedContact>,
}

impl ContactLog {
    pub(crate) fn new(gap: f64) -> Self {
        Self {
            open: BTreeMap::new(),
            gap,
            seen: Vec::new(),
        }
    }

    /// Marks every (contact, surface) of `sensed`, named by `namer`, touching over the step of
    /// length `dt` that ended when they were sensed.
    pub(crate) fn record(&mut self, sensed: &SensedContacts, namer: &ContactNamer, dt: f64) {
        self.seen.clear();
        self.seen.extend_from_slice(sensed.named());
        self.seen.sort_unstable();
        self.seen.dedup();
        for i in 0..self.seen.len() {
            let c = self.seen[i];
            self.touch(
                namer.contact_name(c.contact),
                namer.surface_name(c.surface),
                sensed.time,
                dt,
            );
        }
    }

    /// Marks (contact, surface) touching over the step ending at `t` of length `dt`.
    pub(crate) fn touch(&mut self, contact: &str, surface: &str, t: f64, dt: f64) {
        let intervals = self.open.entry((contact.to_string(), surface.to_string())).or_default();
        match intervals.last_mut() {
            Some(last) if t - last[1] <= self.gap + dt * 1.5 => last[1] = t,
            _ => intervals.push([t - dt, t]),
        }
    }

    pub(crate) fn records(&self) -> Vec<ContactRecord> {
        self.open
            .iter()
            .map(|((contact, surface), intervals)| ContactRecord {
                contact: contact.clone(),
                surface: surface.clone(),
                intervals: intervals.clone(),
            })
            .collect()
    }
}

/// Intervals of `[a, b]` not covered by the (sorted, disjoint) `cover`.
fn uncovered(a: f64, b: f64, cover: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = Vec::new();
    let mut t = a;
    for c in cover {
        if c[1] <= t {
            continue;
        }
        if c[0] >= b {
            break;
        }
        if c[0] > t {
            out.push([t, c[0].min(b)]);
        }
        t = t.max(c[1]);
        if t >= b {
            break;
        }
    }
    if t < b {
        out.push([t, b]);
    }
    out
}

/// Sorted union of intervals.
fn union(mut v: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    v.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut out: Vec<[f64; 2]> = Vec::new();
    for i in v {
        match out.last_mut() {
            Some(last) if i[0] <= last[1] => last[1] = last[1].max(i[1]),
            _ => out.push(i),
        }
    }
    out
}

/// Planned supports absent longer than `min_time` within the simulated time `end_time`.
pub(crate) fn contact_losses(
    records: &[ContactRecord],
    planned: &[SupportInterval],
    end_time: f64,
    min_time: f64,
) -> Vec<ContactLoss> {
    let mut out = Vec::new();
    for p in planned {
        let end = p.end.min(end_time);
        if end <= p.start {
            continue;
        }
        let cover: Vec<[f64; 2]> = records
            .iter()
            .filter(|r| r.contact == p.contact && r.surface == p.surface)
            .flat_map(|r| r.intervals.iter().copied())
            .collect();
        for gap in uncovered(p.start, end, &union(cover)) {
            if gap[1] - gap[0] > min_time {
                out.push(ContactLoss {
                    contact: p.contact.clone(),
                    surface: p.surface.clone(),
                    planned: [p.start, p.end],
                    start: gap[0],
                    end: gap[1],
                });
            }
        }
    }
    out
}

/// Touching no planned phase of the same contact and surface explains, longer than `min_time`.
pub(crate) fn unplanned_contacts(
    records: &[ContactRecord],
    planned: &[SupportInterval],
    min_time: f64,
) -> Vec<UnplannedContact> {
    let mut out = Vec::new();
    for r in records {
        let cover: Vec<[f64; 2]> = planned
            .iter()
            .filter(|p| p.contact == r.contact && p.surface == r.surface)
            .map(|p| [p.start, p.end])
            .collect();
        let cover = union(cover);
        for i in &r.intervals {
            for gap in uncovered(i[0], i[1], &cover) {
                if gap[1] - gap[0] > min_time {
                    out.push(UnplannedContact {
                        contact: r.contact.clone(),
                        surface: r.surface.clone(),
                        start: gap[0],
                        end: gap[1],
                    });
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_motions::ground_phase as phase;

    #[test]
    fn supports_hold_in_their_intervals_and_to_the_end_after_it() {
        let phases = [[0.0, 2.0], [5.0, 10.0]];
        assert!(supported_at(&phases, 0.0, 10.0) && supported_at(&phases, 2.0, 10.0));
        assert!(!supported_at(&phases, 3.0, 10.0) && !supported_at(&phases, -0.1, 10.0));
        // Planned to the end of the motion: held while its last posture is.
        assert!(supported_at(&phases, 12.0, 10.0));
        assert!(!supported_at(&[[0.0, 2.0]], 12.0, 10.0));
        assert!(!supported_at(&[], 1.0, 10.0));
    }

    #[test]
    fn log_bridges_short_gaps_and_splits_long_ones() {
        let mut log = ContactLog::new(0.01);
        let dt = 0.001;
        for k in 1..=100 {
            let t = k as f64 * dt;
            // Absent 0.050–0.055 (bridged) and 0.070–0.090 (a new interval).
            if !(0.050..0.055).contains(&t) && !(0.070..0.090).contains(&t) {
                log.touch("LFoot", "ground", t, dt);
            }
        }
        let r = log.records();
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].intervals.len(), 2, "{:?}", r[0].intervals);
    }

    #[test]
    fn losses_and_unplanned_contacts() {
        let records = vec![
            ContactRecord {
                contact: "LFoot".into(),
                surface: "ground".into(),
                intervals: vec![[0.0, 1.0], [1.2, 3.0]],
            },
            ContactRecord {
                contact: "LKnee".into(),
                surface: "ground".into(),
                intervals: vec![[2.0, 2.04], [2.5, 2.9]],
            },
        ];
        let planned = vec![phase("LFoot", 0.0, 3.0), phase("RFoot", 0.0, 3.0)];
        let losses = contact_losses(&records, &planned, 3.0, 0.05);
        assert_eq!(losses.len(), 2, "{losses:?}");
        assert!((losses[0].start - 1.0).abs() < 1e-12 && (losses[0].end - 1.2).abs() < 1e-12);
        assert_eq!(losses[1].contact, "RFoot");
        let unplanned = unplanned_contacts(&records, &planned, 0.05);
        assert_eq!(unplanned.len(), 1, "{unplanned:?}");
        assert_eq!(unplanned[0].contact, "LKnee");
        // Nothing lost beyond the simulated time.
        assert!(contact_losses(&records, &planned[..1], 1.0, 0.05).is_empty());
    }
}
