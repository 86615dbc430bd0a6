//! Judging a run: the per-joint tracking and torque statistics, the fall watch, and the
//! verdict at the end.

use mcplan_model::{JointId, Model};
use mcplan_scene::Scene;
use nalgebra::DVector;

use crate::control::{ControllerLaws, JointMode};
use crate::engine::{EngineContact, Solid};
use crate::report::{Fall, JointTorque, JointTracking};
use crate::state::Commanded;

/// Time simulated after a fall is detected, so the report shows where it ends up (s).
const AFTER_FALL: f64 = 0.2;

/// Per joint, over the ticks recorded: the tracking error and the peak commanded torque.
pub(crate) struct TrackingLog {
    joints: Vec<JointStats>,
    ticks: u64,
}

#[derive(Clone, Debug, Default)]
struct JointStats {
    sum_sq: f64,
    max_err: f64,
    peak: f64,
    peak_time: f64,
}

impl TrackingLog {
    pub(crate) fn new(model: &Model) -> Self {
        Self {
            joints: vec![JointStats::default(); model.joints.len()],
            ticks: 0,
        }
    }

    /// Adds tick `c`: each joint's |reference − measured| and the torque its command gives
    /// at the measured state.
    pub(crate) fn record(&mut self, model: &Model, c: &Commanded<'_>) {
        self.ticks += 1;
        let (q, qd, reference, commands) = (c.q(), c.joint_velocity(), &c.reference().position, c.commands());
        for (j, s) in self.joints.iter_mut().enumerate() {
            let theta = q[model.q_index(JointId(j))];
            let e = (reference[j] - theta).abs();
            s.sum_sq += e * e;
            s.max_err = s.max_err.max(e);
            let tau = commands[j].torque_at(theta, qd[j]).abs();
            if tau > s.peak {
                s.peak = tau;
                s.peak_time = c.time();
            }
        }
    }

    /// Per joint: the tracking (RMS and largest error, under the mode `laws` give it) and
    /// the peak torque against the URDF's effort limit.
    pub(crate) fn finish(&self, model: &Model, laws: &ControllerLaws) -> (Vec<JointTracking>, Vec<JointTorque>) {
        let n = self.ticks.max(1) as f64;
        let tracking = self
            .joints
            .iter()
            .enumerate()
            .map(|(j, s)| JointTracking {
                joint: model.joints[j].name.clone(),
                mode: match laws.mode(JointId(j)) {
                    JointMode::Pid => "pid".into(),
                    JointMode::Impedance => "impedance".into(),
                },
                rms: (s.sum_sq / n).sqrt(),
                max: s.max_err,
            })
            .collect();
        let torques = self
            .joints
            .iter()
            .enumerate()
            .map(|(j, s)| JointTorque {
                joint: model.joints[j].name.clone(),
                peak: s.peak,
                time: s.peak_time,
                effort_limit: Some(model.joints[j].effort_limit).filter(|e| e.is_finite()),
            })
            .collect();
        (tracking, torques)
    }
}

/// Watches for a fall: the base lower than planned by `fall_drop`, or tilted from the planned
/// base by more than `fall_tilt`.
pub(crate) struct FallWatch {
    fall_drop: f64,
    fall_tilt: f64,
    ground: f64,
    fall: Option<Fall>,
}

impl FallWatch {
    pub(crate) fn new(fall_drop: f64, fall_tilt: f64, ground: f64) -> Self {
        Self {
            fall_drop,
            fall_tilt,
            ground,
            fall: None,
        }
    }

    /// Checks tick `c`; the first tick past a threshold is the fall.
    pub(crate) fn check(&mut self, c: &Commanded<'_>) {
        if self.fall.is_some() {
            return;
        }
        let (q, planned) = (c.q(), &c.reference().base);
        let drop = planned.position[2] - q[2];
        let tilt = c.base_tilt();
        if drop > self.fall_drop || tilt > self.fall_tilt {
            self.fall = Some(Fall {
                time: c.time(),
                base_height: q[2] - self.ground,
                planned_base_height: planned.position[2] - self.ground,
                tilt,
                reason: if drop > self.fall_drop { "base drop" } else { "tilt" }.into(),
            });
        }
    }

    /// The fall, if any.
    pub(crate) fn fall(&self) -> Option<&Fall> {
        self.fall.as_ref()
    }

    /// Whether the run has shown enough after the fall at simulation time `t` (s).
    pub(crate) fn seen_enough(&self, t: f64) -> bool {
        self.fall.as_ref().is_some_and(|f| t > f.time + AFTER_FALL)
    }

    pub(crate) fn finish(self) -> Option<Fall> {
        self.fall
    }
}

/// Success: not fallen, and at the end touching only obstacles (no ground) with the base
/// above the highest obstacle top touched.
pub(crate) fn judge(
    scene: &Scene,
    q: &DVector<f64>,
    contacts: &[EngineContact],
    fell: Option<&Fall>,
) -> (bool, String) {
    if let Some(f) = fell {
        return (false, format!("fell at {:.2} s ({})", f.time, f.reason));
    }
    if scene.obstacles.is_empty() {
        return (false, "stood to the end (no obstacle to climb)".into());
    }
    if contacts.iter().any(|c| c.solid == Solid::Ground) {
        return (false, "did not fall, but still touches the ground at the end".into());
    }
    let top = contacts
        .iter()
        .filter_map(|c| match c.solid {
            Solid::Obstacle(k) => Some(scene.obstacles[k].top_height()),
            Solid::Ground => None,
        })
        .reduce(f64::max);
    let Some(top) = top else {
        return (false, "no contact at the end".into());
    };
    if q[2] <= top {
        return (
            false,
            format!(
                "on the obstacle but the base ({:.3} m) is not above its top ({top:.3} m)",
                q[2]
            ),
        );
    }
    (
        true,
        "supported by the obstacle alone at the end, base above its top".into(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{SimulationContext, SimulationState};
    use crate::{SimulationSettings, test_motions};

    #[test]
    fn tracking_is_the_error_and_the_torque_of_the_ticks_it_was_given() {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let model = &robot.model;
        let motion = test_motions::crouch(&robot, 0.9, 0.2);
        let scene = test_motions::flat_ground();
        let settings = SimulationSettings::default();
        let context = SimulationContext::new(&robot, &scene, &motion, &settings).unwrap();
        let mut state = SimulationState::new(&context).unwrap();
        let mut log = TrackingLog::new(model);
        let nj = model.joints.len();
        let (mut sum_sq, mut max, mut peak) = (vec![0.0; nj], vec![0.0f64; nj], vec![(0.0f64, 0.0); nj]);
        let ticks = 400;
        for _ in 0..ticks {
            let tick = state.control(&context).unwrap();
            log.record(model, &tick);
            for j in 0..nj {
                let theta = tick.q()[model.q_index(JointId(j))];
                let e = tick.reference().position[j] - theta;
                sum_sq[j] += e * e;
                max[j] = max[j].max(e.abs());
                // The command's torque at the measured state: τ = K(θt − θ) − Dθ̇ + τff.
                let c = tick.commands()[j];
                let tau = (c.stiffness * (c.target - theta) - c.damping * tick.joint_velocity()[j] + c.torque).abs();
                if tau > peak[j].0 {
                    peak[j] = (tau, tick.time());
                }
            }
            tick.step().unwrap();
        }
        let (tracking, torques) = log.finish(model, context.laws());
        for j in 0..nj {
            let rms = (sum_sq[j] / f64::from(ticks)).sqrt();
            assert!(
                (tracking[j].rms - rms).abs() <= 1e-15 + 1e-12 * rms,
                "{}",
                tracking[j].joint
            );
            assert_eq!(tracking[j].max, max[j]);
            assert!((torques[j].peak - peak[j].0).abs() <= 1e-9 * peak[j].0.max(1.0));
            assert_eq!(torques[j].time, peak[j].1);
        }
        // The knees are under impedance, the hips under the PID; the crouch loads the knees.
        let knee = model.joint_id("LKneeSag").unwrap().0;
        assert_eq!(tracking[knee].mode, "impedance");
        assert_eq!(tracking[model.joint_id("LHipSag").unwrap().0].mode, "pid");
        assert!(torques[knee].peak > 1.0, "{:?}", torques[knee]);
    }
}
