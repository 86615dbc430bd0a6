//! The support schedule: the motion's planned contact phases per support, which hold at a
//! plan time, which joints the plan releases, and after a run the phases on the simulation's
//! clock. Its moving part, the plan clock that waits for late landings, is
//! [`PlanClock`](crate::plan_clock::PlanClock); this part is constant over a run.

use mcplan_model::JointId;
use mcplan_robot::{ChainKind, Robot};
use mcplan_trajectory::{Motion, SupportInterval};

use crate::contact_log::{sole_of, supported_at};
use crate::plan_clock::PlanClock;

/// The planned supports of one motion for one robot.
#[derive(Clone, Debug)]
pub(crate) struct SupportSchedule {
    /// Per robot contact point, the one its support counts as (a toe's is its sole).
    sole: Vec<usize>,
    /// Per robot contact point: its planned support intervals (plan time, s); a toe's phases
    /// are its sole's.
    supports: Vec<Vec<[f64; 2]>>,
    /// Per joint: the planned support intervals of the contact points below it.
    below: Vec<Vec<[f64; 2]>>,
    /// Plan time of the first arm support, when self-positioning starts (thesis §4.6; s).
    release_time: f64,
    /// The motion's duration (s).
    duration: f64,
}

impl SupportSchedule {
    /// The schedule of `motion`'s contact phases; phases of contacts `robot` lacks are left out.
    pub(crate) fn new(robot: &Robot, motion: &Motion) -> Self {
        let model = &robot.model;
        let sole: Vec<usize> = (0..robot.contacts.len())
            .map(|k| sole_of(robot, k).unwrap_or(k))
            .collect();
        let mut supports: Vec<Vec<[f64; 2]>> = vec![Vec::new(); robot.contacts.len()];
        for p in &motion.contact_phases {
            if let Some(k) = robot.contacts.iter().position(|c| c.name == p.contact) {
                supports[sole[k]].push([p.start, p.end]);
            }
        }
        // A self-positioning joint is released only while a contact below it (its foot) is a
        // planned support: a foot the plan lifts is positioned again (its ankle would
        // otherwise dangle, and the swing would start from wherever the free ankle drifted).
        let below = (0..model.joints.len())
            .map(|j| {
                motion
                    .contact_phases
                    .iter()
                    .filter(|p| {
                        robot.contact_id(&p.contact).is_some_and(|c| {
                            let body = model.frame(robot.contact(c).frame).body;
                            model.support(body).contains(&JointId(j))
                        })
                    })
                    .map(|p| [p.start, p.end])
                    .collect()
            })
            .collect();
        let release_time = motion
            .contact_phases
            .iter()
            .filter(|p| on_an_arm(robot, &p.contact))
            .map(|p| p.start)
            .fold(f64::INFINITY, f64::min);
        Self {
            sole,
            supports,
            below,
            release_time,
            duration: motion.duration,
        }
    }

    /// A plan clock over these supports at step `dt`, waiting at most `max_wait` per landing.
    pub(crate) fn clock(&self, dt: f64, max_wait: f64) -> PlanClock {
        PlanClock::new(&self.supports, dt, max_wait)
    }

    /// The support robot contact point `k` counts as (a toe's is its sole), or `None` for an
    /// index past the contact points (a link).
    pub(crate) fn support_of(&self, k: usize) -> Option<usize> {
        self.sole.get(k).copied()
    }

    /// Per robot contact point, into `out`: whether the plan has it as a support at plan time
    /// `t`. Supports planned to the end of the motion go on while its last posture is held.
    pub(crate) fn planned_at(&self, t: f64, out: &mut Vec<bool>) {
        out.clear();
        out.extend(self.supports.iter().map(|p| supported_at(p, t, self.duration)));
    }

    /// Per joint, into `out`: whether it is released at plan time `t` (from the first arm
    /// support on, while a contact below it is a planned support).
    pub(crate) fn released_at(&self, t: f64, out: &mut [bool]) {
        for (r, below) in out.iter_mut().zip(&self.below) {
            *r = t >= self.release_time && below.iter().any(|p| p[0] <= t && t <= p[1]);
        }
    }

    /// Plan time at which self-positioning starts (s; infinite without an arm support).
    pub(crate) fn release_time(&self) -> f64 {
        self.release_time
    }

    /// `motion`'s planned phases on the simulation's clock as `clock` ran it; those planned to
    /// the end of the motion go on through `settle_time`, and a planned toe pivot is support
    /// by its sole.
    pub(crate) fn on_simulation_clock(
        &self,
        robot: &Robot,
        motion: &Motion,
        clock: &PlanClock,
        settle_time: f64,
    ) -> Vec<SupportInterval> {
        let mut planned = motion.contact_phases.clone();
        for p in &mut planned {
            let to_end = p.end >= motion.duration - 1e-9;
            p.start = clock.time_left(p.start);
            p.end = if to_end {
                clock.time_reached(motion.duration) + settle_time
            } else {
                clock.time_reached(p.end)
            };
            if let Some(k) = robot.contacts.iter().position(|c| c.name == p.contact)
                && self.sole[k] != k
            {
                p.contact = robot.contacts[self.sole[k]].name.clone();
            }
        }
        planned
    }
}

/// Whether a contact point belongs to an arm chain (a hand or elbow support).
fn on_an_arm(robot: &Robot, contact: &str) -> bool {
    robot
        .contact_id(contact)
        .and_then(|c| robot.chain_of(c))
        .is_some_and(|chain| chain.kind == ChainKind::Arm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_motions::ground_phase as phase;

    const DT: f64 = 1e-3;

    /// Home held 4 s: the left sole hands over to its toe at 2 s and lifts at 2.5 s, the right
    /// sole stays, the left hand lands at 1 s and stays.
    fn fixture() -> (Robot, Motion) {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let mut motion = crate::test_motions::hold_home(&robot, 4.0);
        let d = motion.duration;
        motion.contact_phases = vec![
            phase("LFoot", 0.0, 2.0),
            phase("LToe", 2.0, 2.5),
            phase("RFoot", 0.0, d),
            phase("LHand", 1.0, d),
        ];
        (robot, motion)
    }

    #[test]
    fn a_late_landing_moves_the_phases_after_it_by_its_wait() {
        let (robot, motion) = fixture();
        let d = motion.duration;
        let schedule = SupportSchedule::new(&robot, &motion);
        let id = |c: &str| robot.contact_id(c).unwrap().0;
        let (left, toe, hand) = (id("LFoot"), id("LToe"), id("LHand"));
        // The toe's phase is its sole's support; the hand lands at 1 s; nothing else lands.
        assert_eq!(schedule.support_of(toe), Some(left));
        let mut planned = Vec::new();
        schedule.planned_at(0.5, &mut planned);
        assert!(planned[left] && !planned[hand] && !planned[toe]);
        schedule.planned_at(2.2, &mut planned);
        assert!(planned[left] && planned[hand], "the toe holds the left support");
        schedule.planned_at(3.0, &mut planned);
        assert!(!planned[left] && planned[id("RFoot")]);
        // The hand touches 0.4 s late: the clock waits for it there, and only there.
        let mut clock = schedule.clock(DT, 1.0);
        let mut k = 0u64;
        while clock.time() < d - 0.5 * DT {
            k += 1;
            let now = k as f64 * DT;
            clock.advance(now, |s| s != hand || now >= 1.4);
        }
        let waited = k as f64 * DT - d;
        assert!((waited - 0.4).abs() < 2.0 * DT, "the clock waited {waited} s");
        let waits = clock.waits(k as f64 * DT, |s| robot.contacts[s].name.clone());
        assert_eq!(waits.len(), 1, "{waits:?}");
        assert!(waits[0].contact == "LHand" && waits[0].touched && waits[0].planned == 1.0);
        // On the simulation's clock: before the landing unmoved, from it on by the wait, the
        // phases to the end through the settling, the toe's pivot as its sole's.
        let settle = 1.0;
        let on_sim = schedule.on_simulation_clock(&robot, &motion, &clock, settle);
        let near = |a: f64, b: f64| (a - b).abs() < 2.0 * DT;
        assert_eq!(on_sim.len(), 4);
        assert!(on_sim[0].start == 0.0 && near(on_sim[0].end, 2.0 + waited));
        assert_eq!(on_sim[1].contact, "LFoot", "the toe's pivot is the sole's support");
        assert!(near(on_sim[1].start, 2.0 + waited) && near(on_sim[1].end, 2.5 + waited));
        assert!(near(on_sim[2].end, d + waited + settle));
        assert!(near(on_sim[3].start, 1.4) && near(on_sim[3].end, d + waited + settle));
    }

    #[test]
    fn ankles_are_released_from_the_first_arm_support_while_their_foot_supports() {
        let (robot, motion) = fixture();
        let schedule = SupportSchedule::new(&robot, &motion);
        assert_eq!(schedule.release_time(), 1.0, "the hand is on an arm");
        let model = &robot.model;
        let nj = model.joints.len();
        let joint = |n: &str| model.joint_id(n).unwrap().0;
        let (left, right) = (joint("LAnkSag"), joint("RAnkSag"));
        let mut released = vec![true; nj];
        schedule.released_at(0.9, &mut released);
        assert!(!released[left] && !released[right], "before the hand lands");
        schedule.released_at(1.5, &mut released);
        assert!(released[left] && released[right]);
        // The left foot lifts at 2.5 s (its toe holds it to then): its ankle is positioned again.
        schedule.released_at(2.4, &mut released);
        assert!(released[left]);
        schedule.released_at(3.0, &mut released);
        assert!(!released[left] && released[right]);
        // No arm support: never released.
        let mut feet_only = motion.clone();
        feet_only.contact_phases.retain(|p| p.contact != "LHand");
        let schedule = SupportSchedule::new(&robot, &feet_only);
        assert_eq!(schedule.release_time(), f64::INFINITY);
        schedule.released_at(3.0, &mut released);
        assert!(!released.contains(&true));
    }
}
