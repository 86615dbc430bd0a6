//! Event-based execution: the reference's clock waits for a late landing.
//!
//! A plan is open loop in time: at its landing time a hand is planned on the box, and from
//! then on the plan shifts weight onto it. A hand that is not there yet (tracking lag, a box
//! lower than planned, a base that drifted) is made to carry the robot all the same. So the
//! plan's clock stops at a planned landing until the support touches, while the contact
//! seeking ([`crate::contact_seeking`]) moves it in, for at most `max_wait` per landing.
//!
//! The plan's times map to the simulation's by the waits: a landing planned at `s` is expected
//! when the clock leaves `s`, a break planned at `e` when the clock reaches `e`. Contact
//! losses are judged on that mapping, so a landing the clock waited for is not a loss, a
//! support that lifts later is, and the report lists every wait.

use serde::{Deserialize, Serialize};

/// One wait of the plan's clock for a late landing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandingWait {
    /// The contact point waited for.
    pub contact: String,
    /// Its planned landing, on the plan's clock (s).
    pub planned: f64,
    /// When the wait began, on the simulation's clock (s).
    pub start: f64,
    /// How long the plan's clock stood (s).
    pub duration: f64,
    /// Whether the support touched; `false`: the wait ran out and the plan went on.
    pub touched: bool,
}

/// A planned landing: a support (robot contact index), its plan time, how long the clock
/// has waited for it, and once resolved when the wait ended and whether it touched.
#[derive(Clone, Copy, Debug)]
struct Landing {
    support: usize,
    time: f64,
    waited: f64,
    resolved: Option<(f64, bool)>,
}

/// The plan's clock.
#[derive(Clone, Debug)]
pub(crate) struct PlanClock {
    dt: f64,
    /// Ticks the clock has advanced: the plan time is `ticks × dt`, exact on the tick grid.
    ticks: u64,
    max_wait: f64,
    landings: Vec<Landing>,
    /// Per wait tick run: the plan time it stood at and for how long (s).
    holds: Vec<(f64, f64)>,
}

impl PlanClock {
    /// A clock over the planned support intervals `supports` (per robot contact index, plan
    /// times), waiting at most `max_wait` seconds per landing (0: the plan's own clock).
    /// Intervals from the start are no landings, nor is one that begins where another of the
    /// same support ends (a sole handing over to its toe).
    pub(crate) fn new(supports: &[Vec<[f64; 2]>], dt: f64, max_wait: f64) -> Self {
        let mut landings = Vec::new();
        for (k, phases) in supports.iter().enumerate() {
            for p in phases {
                let handover = phases.iter().any(|q| (q[1] - p[0]).abs() < 1e-9);
                if p[0] > 1e-9 && !handover {
                    landings.push(Landing {
                        support: k,
                        time: p[0],
                        waited: 0.0,
                        resolved: None,
                    });
                }
            }
        }
        landings.sort_by(|a, b| a.time.total_cmp(&b.time));
        Self {
            dt,
            ticks: 0,
            max_wait,
            landings,
            holds: Vec::new(),
        }
    }

    /// The plan time now (s).
    pub(crate) fn time(&self) -> f64 {
        self.ticks as f64 * self.dt
    }

    /// Most simulated time all waits can add (s).
    pub(crate) fn max_delay(&self) -> f64 {
        self.landings.len() as f64 * self.max_wait
    }

    /// One tick at simulation time `now` (s), after the step: the clock stands while a
    /// landing due by now has not `touching(support)` and has waited less than `max_wait`.
    pub(crate) fn advance(&mut self, now: f64, touching: impl Fn(usize) -> bool) {
        let tau = self.time();
        let mut hold = false;
        for l in self.landings.iter_mut() {
            if l.time > tau {
                break;
            }
            if l.resolved.is_some() {
                continue;
            }
            let touched = touching(l.support);
            if touched || l.waited >= self.max_wait - 1e-12 {
                l.resolved = Some((now, touched));
            } else {
                l.waited += self.dt;
                hold = true;
            }
        }
        if hold {
            match self.holds.last_mut() {
                Some((t, d)) if *t == tau => *d += self.dt,
                _ => self.holds.push((tau, self.dt)),
            }
        } else {
            self.ticks += 1;
        }
    }

    /// The simulation time at which the clock left plan time `s`, after any wait there: when
    /// a support planned to land at `s` is expected.
    pub(crate) fn time_left(&self, s: f64) -> f64 {
        // A wait for `s` stands at the first tick at or after it.
        s + self.delay(|t| t < s + self.dt - 1e-9)
    }

    /// The simulation time at which the clock reached plan time `e`, before any wait there:
    /// when a support planned to break at `e` is expected to lift.
    pub(crate) fn time_reached(&self, e: f64) -> f64 {
        e + self.delay(|t| t < e - 1e-9)
    }

    fn delay(&self, before: impl Fn(f64) -> bool) -> f64 {
        self.holds.iter().filter(|(t, _)| before(*t)).map(|(_, d)| d).sum()
    }

    /// The waits, with each contact named by `name(support)`, in the order they ended; a
    /// wait still running at `now` is listed as not touched.
    pub(crate) fn waits(&self, now: f64, name: impl Fn(usize) -> String) -> Vec<LandingWait> {
        let mut out: Vec<LandingWait> = self
            .landings
            .iter()
            .filter(|l| l.waited > 0.0)
            .map(|l| {
                let (end, touched) = l.resolved.unwrap_or((now, false));
                LandingWait {
                    contact: name(l.support),
                    planned: l.time,
                    start: end - l.waited,
                    duration: l.waited,
                    touched,
                }
            })
            .collect();
        out.sort_by(|a, b| (a.start + a.duration).total_cmp(&(b.start + b.duration)));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    /// Runs the clock to plan time `until`, with `touch(support, sim time)`; returns the
    /// simulated time it took.
    fn run(clock: &mut PlanClock, until: f64, touch: impl Fn(usize, f64) -> bool) -> f64 {
        let mut k = 0u64;
        while clock.time() < until - 1e-9 {
            let now = (k + 1) as f64 * DT;
            clock.advance(now, |s| touch(s, now));
            k += 1;
            assert!(k < 10_000_000, "the clock never reached {until}");
        }
        k as f64 * DT
    }

    #[test]
    fn a_support_touching_in_time_costs_no_wait() {
        let supports = vec![vec![[0.0, 5.0]], vec![[1.0, 5.0]]];
        let mut clock = PlanClock::new(&supports, DT, 3.0);
        let took = run(&mut clock, 5.0, |_, _| true);
        assert!((took - 5.0).abs() < 1e-9);
        assert!(clock.waits(took, |s| s.to_string()).is_empty());
        assert_eq!(clock.time_left(1.0), 1.0);
    }

    #[test]
    fn a_late_landing_stops_the_clock_until_it_touches() {
        // Support 1 lands at 1 s planned but touches at 1.75 s of simulation.
        let supports = vec![vec![[0.0, 2.0], [2.0, 5.0]], vec![[1.0, 5.0]]];
        let mut clock = PlanClock::new(&supports, DT, 3.0);
        let took = run(&mut clock, 5.0, |s, now| s == 0 || now >= 1.75);
        let waits = clock.waits(took, |s| format!("c{s}"));
        assert_eq!(waits.len(), 1, "{waits:?}");
        let w = &waits[0];
        assert_eq!(w.contact, "c1");
        assert!(w.touched);
        assert!((w.duration - 0.75).abs() < 2.0 * DT, "{w:?}");
        assert!((w.start - 1.0).abs() < 2.0 * DT, "{w:?}");
        assert!((took - 5.75).abs() < 2.0 * DT, "{took}");
        // The landing is expected when the clock left 1 s; a break before it is not moved,
        // one after it by the wait. The sole's hand-over at 2 s is no landing.
        assert!((clock.time_left(1.0) - 1.75).abs() < 2.0 * DT);
        assert_eq!(clock.time_reached(0.5), 0.5);
        assert!((clock.time_reached(2.0) - 2.75).abs() < 2.0 * DT);
        assert!((clock.time_left(2.0) - 2.75).abs() < 2.0 * DT);
    }

    #[test]
    fn a_landing_that_never_comes_waits_max_wait_once() {
        let supports = vec![vec![[0.0, 9.0]], vec![[1.0, 3.0], [4.0, 9.0]]];
        let mut clock = PlanClock::new(&supports, DT, 0.5);
        assert_eq!(clock.max_delay(), 1.0);
        let took = run(&mut clock, 9.0, |s, _| s == 0);
        let waits = clock.waits(took, |s| s.to_string());
        assert_eq!(waits.len(), 2, "{waits:?}");
        for (w, planned) in waits.iter().zip([1.0, 4.0]) {
            assert!(!w.touched);
            assert_eq!(w.planned, planned);
            assert!((w.duration - 0.5).abs() < 2.0 * DT, "{w:?}");
        }
        assert!((took - 10.0).abs() < 3.0 * DT, "{took}");
    }

    #[test]
    fn zero_max_wait_is_the_plans_own_clock() {
        let supports = vec![vec![[1.0, 2.0]]];
        let mut clock = PlanClock::new(&supports, DT, 0.0);
        let took = run(&mut clock, 2.0, |_, _| false);
        assert!((took - 2.0).abs() < 1e-9);
        assert!(clock.waits(took, |s| s.to_string()).is_empty());
    }
}
