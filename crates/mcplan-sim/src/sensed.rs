//! What the robot feels after a step: the engine's contacts, each named once, and per planned
//! support whether it touches and the normal force on it. The plan clock, the contact log
//! and, at the next tick, the feed-forward and the contact seeking all read this one record.

use mcplan_model::BodyId;
use mcplan_model::math::Vec3;

use crate::contact_log::{ContactNamer, NamedContact};
use crate::engine::{Engine, EngineContact};
use crate::schedule::SupportSchedule;

/// The contacts after one engine step.
#[derive(Clone, Debug)]
pub struct SensedContacts {
    /// Engine time when they were sensed (s).
    pub time: f64,
    /// The robot–scene contacts, as the engine reported them.
    pub contacts: Vec<EngineContact>,
    /// Per entry of `contacts`: the contact point (or link) and surface it is named as.
    named: Vec<NamedContact>,
    /// Per robot contact point (a toe's is its sole's): whether it touches.
    touching: Vec<bool>,
    /// Per robot contact point (likewise): the normal force on it (N).
    force: Vec<f64>,
}

impl SensedContacts {
    /// Nothing touching yet, for a robot with `contact_points` contact points.
    pub(crate) fn none(contact_points: usize) -> Self {
        Self {
            time: 0.0,
            contacts: Vec::new(),
            named: Vec::new(),
            touching: vec![false; contact_points],
            force: vec![0.0; contact_points],
        }
    }

    /// Reads the contacts of `engine` after its last step.
    pub(crate) fn sense(&mut self, engine: &dyn Engine, namer: &ContactNamer, schedule: &SupportSchedule) {
        self.time = engine.time();
        self.contacts.clear();
        engine.contacts(&mut self.contacts);
        self.named.clear();
        self.named
            .extend(self.contacts.iter().map(|c| namer.name(&engine.body_pose(c.body), c)));
        // Per support (a toe's is its sole's; named contacts past the contact points are
        // links, no support).
        self.touching.fill(false);
        self.force.fill(0.0);
        for (n, e) in self.named.iter().zip(&self.contacts) {
            if let Some(k) = schedule.support_of(n.contact) {
                self.touching[k] = true;
                self.force[k] += e.normal_force;
            }
        }
    }

    /// Per entry of [`Self::contacts`], its name.
    pub(crate) fn named(&self) -> &[NamedContact] {
        &self.named
    }

    /// Whether robot contact point `k` (a support: a sole, not its toe) touches.
    pub fn touching(&self, k: usize) -> bool {
        self.touching[k]
    }

    /// The normal force on robot contact point `k` (N).
    pub fn force(&self, k: usize) -> f64 {
        self.force[k]
    }

    /// The normal force on each contact point and link (in [`ContactNamer::names`] order,
    /// `names` entries), summed over the engine's contacts on it.
    pub(crate) fn forces_by_name(&self, names: usize) -> Vec<f64> {
        let mut forces = vec![0.0; names];
        for (n, e) in self.named.iter().zip(&self.contacts) {
            forces[n.contact] += e.normal_force;
        }
        forces
    }

    /// Each contact's body and world point.
    pub fn points(&self) -> impl ExactSizeIterator<Item = (BodyId, Vec3)> + '_ {
        self.contacts.iter().map(|c| (c.body, c.point))
    }
}
