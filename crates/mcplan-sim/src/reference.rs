//! The reference the controllers track: the motion's joint spline at a plan time, in model
//! order, with the planned base; and the planned configuration's CoM.

use mcplan_model::math::{Vec3, iso_from_quat, quat_from_xyzw};
use mcplan_model::{Data, JointId, Model};
use mcplan_robot::Robot;
use mcplan_trajectory::{BasePlacement, Motion};
use nalgebra::{DVector, UnitQuaternion};

use crate::SimError;

/// Which model joint each of the motion's spline joints is (constant over a run).
#[derive(Clone, Debug)]
pub(crate) struct MotionReference {
    joints: Vec<JointId>,
}

/// The reference at one tick.
#[derive(Clone, Debug)]
pub struct Reference {
    /// Joint positions, model order (rad); joints the motion does not name hold their
    /// initial value.
    pub position: Vec<f64>,
    /// Joint velocities, model order (rad/s); zero once the motion has ended.
    pub velocity: Vec<f64>,
    /// The planned base.
    pub base: BasePlacement,
    /// The spline's values, spline order (reused buffers).
    spline_position: Vec<f64>,
    spline_velocity: Vec<f64>,
}

impl Reference {
    /// The planned base's orientation; a quaternion more than 1e-3 from unit length is taken
    /// as level.
    pub fn base_rotation(&self) -> UnitQuaternion<f64> {
        quat_from_xyzw(self.base.quaternion_xyzw, 1e-3).unwrap_or_else(UnitQuaternion::identity)
    }
}

impl MotionReference {
    /// The joint map of `motion` onto `robot`; an error if it names a joint the robot lacks.
    pub(crate) fn new(robot: &Robot, motion: &Motion) -> Result<Self, SimError> {
        let model = &robot.model;
        let joints = motion
            .trajectory
            .joint_names
            .iter()
            .map(|name| {
                model.joint_id(name).ok_or_else(|| SimError::Motion {
                    robot: robot.profile.name.clone(),
                    reason: format!("trajectory names unknown joint {name:?}"),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { joints })
    }

    /// The reference at rest at configuration `q0`, before the first evaluation.
    pub(crate) fn initial(&self, model: &Model, motion: &Motion, q0: &DVector<f64>) -> Reference {
        let nj = model.joints.len();
        Reference {
            position: (0..nj).map(|j| q0[model.q_index(JointId(j))]).collect(),
            velocity: vec![0.0; nj],
            base: motion.initial_configuration.base,
            spline_position: vec![0.0; self.joints.len()],
            spline_velocity: vec![0.0; self.joints.len()],
        }
    }

    /// `motion`'s reference at plan time `t` (within the motion) into `out`; `moving`: the
    /// motion has not ended (after it, its last posture is held at rest).
    pub(crate) fn evaluate(&self, motion: &Motion, t: f64, moving: bool, out: &mut Reference) {
        let traj = &motion.trajectory;
        traj.position_at(t, &mut out.spline_position);
        if moving {
            traj.velocity_at(t, &mut out.spline_velocity);
        } else {
            out.spline_velocity.fill(0.0);
        }
        for (i, j) in self.joints.iter().enumerate() {
            out.position[j.0] = out.spline_position[i];
            out.velocity[j.0] = out.spline_velocity[i];
        }
        out.base = motion.base_at(t);
    }
}

/// The CoM of a planned configuration: base from the plan, joints from the reference.
#[derive(Clone, Debug)]
pub(crate) struct PlannedCom {
    q: DVector<f64>,
    data: Data,
}

impl PlannedCom {
    pub(crate) fn new(model: &Model) -> Self {
        Self {
            q: mcplan_model::configuration::neutral(model),
            data: Data::new(model),
        }
    }

    /// The CoM of `robot` at the reference `r`.
    pub(crate) fn com(&mut self, robot: &Robot, r: &Reference) -> Result<Vec3, SimError> {
        let model = &robot.model;
        let pose = iso_from_quat(Vec3::from(r.base.position), &r.base_rotation());
        mcplan_model::configuration::set_base_pose(model, &mut self.q, &pose);
        for (j, p) in r.position.iter().enumerate() {
            self.q[model.q_index(JointId(j))] = *p;
        }
        mcplan_model::forward_kinematics(model, &mut self.data, &self.q)
            .map(|k| k.com())
            .map_err(|e| SimError::Motion {
                robot: robot.profile.name.clone(),
                reason: e.to_string(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mcplan_trajectory::{Trajectory, TrajectorySettings};

    #[test]
    fn the_reference_is_the_spline_where_it_names_a_joint_and_rest_elsewhere() {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let model = &robot.model;
        // A spline of the left knee alone, 0.4 → 0.9 rad at 0.2 rad/s.
        let mut motion = crate::test_motions::hold_home(&robot, 1.0);
        let settings = TrajectorySettings {
            max_velocity: 0.2,
            min_segment_duration: 0.01,
        };
        motion.trajectory =
            Trajectory::through(vec!["LKneeSag".into()], vec![vec![0.4], vec![0.9]], &settings).unwrap();
        motion.duration = motion.trajectory.duration();
        let q0 = crate::initial_configuration(&robot, &motion).unwrap();
        let map = MotionReference::new(&robot, &motion).unwrap();
        let mut r = map.initial(model, &motion, &q0);
        let (knee, hip) = (model.joint_id("LKneeSag").unwrap(), model.joint_id("LHipSag").unwrap());
        let t = 0.5 * motion.duration;
        map.evaluate(&motion, t, true, &mut r);
        let (mut p, mut v) = ([0.0], [0.0]);
        motion.trajectory.position_at(t, &mut p);
        motion.trajectory.velocity_at(t, &mut v);
        assert_eq!(r.position[knee.0], p[0]);
        assert!((p[0] - 0.65).abs() < 1e-9, "half-way by symmetry: {}", p[0]);
        // At mid-segment the joint with the largest move runs at the speed limit.
        assert!((r.velocity[knee.0] - 0.2).abs() < 1e-9, "{}", r.velocity[knee.0]);
        assert_eq!(r.velocity[knee.0], v[0]);
        assert_eq!(
            r.position[hip.0],
            q0[model.q_index(hip)],
            "unnamed joints hold their start"
        );
        assert_eq!(r.velocity[hip.0], 0.0);
        assert_eq!(r.base.position, motion.base_at(t).position);
        // Once the motion has ended the last posture is held at rest.
        map.evaluate(&motion, motion.duration, false, &mut r);
        assert!((r.position[knee.0] - 0.9).abs() < 1e-12);
        assert!(r.velocity.iter().all(|v| *v == 0.0));
        // A spline joint the robot lacks is a clear one-line error.
        motion.trajectory.joint_names[0] = "LKneeX".into();
        let e = MotionReference::new(&robot, &motion).unwrap_err().to_string();
        assert!(
            e.contains("trajectory names unknown joint \"LKneeX\"") && !e.contains('\n'),
            "{e}"
        );
    }
}
