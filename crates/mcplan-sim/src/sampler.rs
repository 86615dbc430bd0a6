//! The plot-rate record of a run: at every `plot_rate_hz` tick, the measured state against the
//! plan (the report's [`TimeSeries`]), the configuration, and the force on each contact.

use mcplan_model::BodyId;
use mcplan_model::math::Vec3;
use mcplan_stability::SupportPolygon;
use nalgebra::Vector2;

use crate::SimError;
use crate::reference::PlannedCom;
use crate::report::{ContactForces, TimeSeries};
use crate::state::{Commanded, SimulationContext};

/// Samples ticks at the plot rate.
pub(crate) struct Sampler {
    /// Ticks between samples.
    every: u64,
    planned_com: PlannedCom,
    samples: Samples,
}

/// What the sampler recorded.
pub(crate) struct Samples {
    pub(crate) series: TimeSeries,
    /// The measured configurations at the times of `series`.
    pub(crate) configurations: Vec<Vec<f64>>,
    pub(crate) contact_forces: ContactForces,
}

impl Sampler {
    /// A sampler at `context`'s plot rate (at least every tick).
    pub(crate) fn new(context: &SimulationContext<'_>) -> Self {
        let rate = context.settings.plot_rate_hz;
        Self {
            every: ((1.0 / rate) / context.timestep()).round().max(1.0) as u64,
            planned_com: PlannedCom::new(&context.robot.model),
            samples: Samples {
                series: TimeSeries::default(),
                configurations: Vec::new(),
                contact_forces: ContactForces {
                    names: context.namer.names().to_vec(),
                    samples: Vec::new(),
                },
            },
        }
    }

    /// Records tick `c` if it falls on the plot rate: the measured state, and the forces of the
    /// step before it on the contacts named after that step.
    pub(crate) fn record(&mut self, context: &SimulationContext<'_>, c: &Commanded<'_>) -> Result<(), SimError> {
        if !c.tick().is_multiple_of(self.every) {
            return Ok(());
        }
        let (q, reference, sensed) = (c.q(), c.reference(), c.sensed());
        let planned_com = self.planned_com.com(context.robot, reference)?;
        let com = c.com();
        let s = &mut self.samples;
        s.configurations.push(q.as_slice().to_vec());
        let forces = &mut s.contact_forces;
        forces.samples.push(sensed.forces_by_name(forces.names.len()));
        let series = &mut s.series;
        let planned = Vec3::from(reference.base.position);
        series.time.push(c.time());
        series.base_height.push(q[2] - context.scene.ground.height);
        series.com_margin.push(com_margin(sensed.points(), &com));
        series.base_tilt_error.push(c.base_tilt());
        series
            .base_position_error
            .push((Vec3::new(q[0], q[1], q[2]) - planned).norm());
        series.com_error.push((planned_com - com).xy().norm());
        series
            .planned_com_margin
            .push(com_margin(sensed.points(), &planned_com));
        Ok(())
    }

    pub(crate) fn finish(self) -> Samples {
        self.samples
    }
}

/// Signed margin of the CoM xy in the hull of the contact points, if they span an area.
fn com_margin(points: impl ExactSizeIterator<Item = (BodyId, Vec3)>, com: &Vec3) -> Option<f64> {
    if points.len() < 3 {
        return None;
    }
    let xy: Vec<Vector2<f64>> = points.map(|(_, p)| Vector2::new(p.x, p.y)).collect();
    let polygon = SupportPolygon::from_points(&xy);
    if polygon.is_degenerate() {
        return None;
    }
    Some(polygon.signed_margin(&Vector2::new(com.x, com.y)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::SimulationState;
    use crate::{SimulationSettings, test_motions};

    #[test]
    fn the_series_at_the_plot_rate_are_the_states_it_was_given() {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let motion = test_motions::crouch(&robot, 0.9, 0.2);
        let scene = test_motions::flat_ground();
        let settings = SimulationSettings {
            plot_rate_hz: 250.0,
            ..Default::default()
        };
        let context = SimulationContext::new(&robot, &scene, &motion, &settings).unwrap();
        let mut state = SimulationState::new(&context).unwrap();
        let mut sampler = Sampler::new(&context);
        // What each tick measured: time, configuration, tilt, CoM, the sensed forces' sum.
        let mut given = Vec::new();
        for _ in 0..300 {
            let tick = state.control(&context).unwrap();
            sampler.record(&context, &tick).unwrap();
            let force: f64 = tick.sensed().contacts.iter().map(|c| c.normal_force).sum();
            given.push((tick.time(), tick.q().clone(), tick.base_tilt(), tick.com(), force));
            tick.step().unwrap();
        }
        let s = sampler.finish();
        // 250 Hz at 1 kHz: every fourth tick, from the first.
        assert_eq!(s.series.time.len(), 75);
        assert_eq!(s.configurations.len(), 75);
        assert_eq!(s.contact_forces.samples.len(), 75);
        for (i, (t, q, tilt, com, force)) in given.iter().step_by(4).enumerate() {
            assert_eq!(s.series.time[i], *t);
            assert_eq!(s.configurations[i], q.as_slice());
            assert_eq!(s.series.base_height[i], q[2]);
            assert_eq!(s.series.base_tilt_error[i], *tilt);
            let row: f64 = s.contact_forces.samples[i].iter().sum();
            assert!(
                (row - force).abs() <= 1e-9 * force.max(1.0),
                "sample {i}: {row} N of {force} N"
            );
            // The CoM against the plan's: the planned base with the spline's joints then.
            let planned_base = motion.base_at(*t);
            let mut planned = robot.home.clone();
            let pose = mcplan_model::math::iso_from_quat(
                Vec3::from(planned_base.position),
                &mcplan_model::math::quat_from_xyzw(planned_base.quaternion_xyzw, 1e-6).unwrap(),
            );
            mcplan_model::configuration::set_base_pose(&robot.model, &mut planned, &pose);
            let mut spline = vec![0.0; motion.trajectory.joint_count()];
            motion.trajectory.position_at(*t, &mut spline);
            for (name, v) in motion.trajectory.joint_names.iter().zip(&spline) {
                planned[robot.model.q_index(robot.model.joint_id(name).unwrap())] = *v;
            }
            let mut data = mcplan_model::Data::new(&robot.model);
            let planned_com = mcplan_model::forward_kinematics(&robot.model, &mut data, &planned)
                .unwrap()
                .com();
            assert!((s.series.com_error[i] - (planned_com - com).xy().norm()).abs() < 1e-12);
            // Standing on both soles: the CoM inside their polygon once they touch.
            if i > 0 {
                assert!(s.series.com_margin[i].is_some_and(|m| m > 0.0), "sample {i}");
            }
        }
        assert!(s.series.com_margin[0].is_none(), "nothing sensed before the first step");
    }
}
