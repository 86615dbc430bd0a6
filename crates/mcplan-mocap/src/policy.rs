//! The demo policy πd*(s, a) (thesis §5.1, Algorithm 1 steps 10–17): the detected states in
//! order, each with the action that led to it.

use mcplan_sequence::StateLabel;
use serde::Serialize;

/// What changed from one state to the next.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionKind {
    /// The initial state.
    Start,
    /// A link made a new contact (step 11).
    Place,
    /// Links broke contact and none made one (not in the thesis's two cases; named so the
    /// table stays readable).
    Lift,
    /// The same links are in contact, one was re-placed: the one that moved most (steps 13–15).
    Move,
}

/// One `(state, action)` pair.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PolicyEntry {
    /// State index in the sequence.
    pub state: usize,
    /// G, M or O.
    pub label: StateLabel,
    /// The state's contacts, `LINK@surface`.
    pub contacts: Vec<String>,
    /// The action's kind.
    pub action: ActionKind,
    /// The links it concerns (the new ones for `Place`, the moved one for `Move`).
    pub links: Vec<String>,
    /// For `Move`: how far the moved contact went (m).
    pub distance: Option<f64>,
}

impl PolicyEntry {
    /// The action in words (`place LHand on plateau1`, `move RFoot 0.42 m`, …).
    pub fn describe(&self, surfaces: &[String]) -> String {
        let links = self.links.join(", ");
        match self.action {
            ActionKind::Start => "start".into(),
            ActionKind::Place if surfaces.is_empty() => format!("place {links}"),
            ActionKind::Place => format!("place {links} on {}", surfaces.join(", ")),
            ActionKind::Lift => format!("lift {links}"),
            ActionKind::Move => format!("move {links} {:.2} m", self.distance.unwrap_or(0.0)),
        }
    }
}

/// The demo policy: the pairs in order, from the initial to the goal state.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct DemoPolicy {
    /// One entry per state.
    pub entries: Vec<PolicyEntry>,
}

/// A contact as the action rule compares them: which link, where, and which placement (a
/// contact broken and re-made is a new placement).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Held {
    pub link: String,
    pub surface: String,
    pub placement: usize,
    pub position: [f64; 3],
}

/// Algorithm 1 steps 10–15: a new link in contact, else (same links) the contact that moved
/// most; a pure removal is a lift.
pub(crate) fn action(prev: &[Held], next: &[Held]) -> (ActionKind, Vec<String>, Option<f64>) {
    let placed: Vec<String> = next
        .iter()
        .filter(|n| !prev.iter().any(|p| p.link == n.link && p.placement == n.placement))
        .map(|n| n.link.clone())
        .collect();
    let same_links = prev.len() == next.len() && next.iter().all(|n| prev.iter().any(|p| p.link == n.link));
    if same_links {
        let moved = next
            .iter()
            .filter_map(|n| {
                let p = prev.iter().find(|p| p.link == n.link)?;
                let d = (0..3)
                    .map(|k| (n.position[k] - p.position[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                Some((n.link.clone(), d))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((link, d)) = moved {
            return (ActionKind::Move, vec![link], Some(d));
        }
    }
    if !placed.is_empty() {
        return (ActionKind::Place, placed, None);
    }
    let lifted = prev
        .iter()
        .filter(|p| !next.iter().any(|n| n.link == p.link))
        .map(|p| p.link.clone())
        .collect();
    (ActionKind::Lift, lifted, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn held(link: &str, placement: usize, x: f64) -> Held {
        Held {
            link: link.into(),
            surface: "ground".into(),
            placement,
            position: [x, 0.0, 0.0],
        }
    }

    #[test]
    fn a_new_link_is_placed_a_lost_one_lifted_a_replaced_one_moved_most() {
        let a = [held("LFoot", 0, 0.0), held("RFoot", 1, 0.0)];
        let placed = [held("LFoot", 0, 0.0), held("RFoot", 1, 0.0), held("LHand", 2, 0.5)];
        assert_eq!(action(&a, &placed), (ActionKind::Place, vec!["LHand".into()], None));
        assert_eq!(action(&placed, &a), (ActionKind::Lift, vec!["LHand".into()], None));
        // Same links, both re-placed: the one that went furthest (step 15).
        let moved = [held("LFoot", 3, 0.2), held("RFoot", 4, 0.5)];
        let (kind, links, d) = action(&a, &moved);
        assert_eq!((kind, links), (ActionKind::Move, vec!["RFoot".to_string()]));
        assert!((d.unwrap() - 0.5).abs() < 1e-12);
    }
}
