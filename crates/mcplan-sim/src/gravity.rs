//! Gravity feed-forward (DESIGN.md §7): the joint torques that hold a posture against
//! gravity, less the share of the weight the contacts carry.
//!
//! The potential energy is `U(q) = M g z_com(q)`, so the torques that balance gravity when
//! nothing else does are `∂U/∂θ = M g J_com,z` (the joint columns of the CoM Jacobian: no
//! rigid-body dynamics are needed for a gravity term). When contacts carry the robot, the
//! joints between a contact and the base carry the body above them instead of the links
//! below: with vertical contact forces `f_i` at points `p_i`, static equilibrium of the joints
//! is `τ = ∂U/∂θ − Σ f_i J_{p_i,z}`. The `f_i` are the minimum-norm vertical forces that
//! balance the weight and its moment about the CoM (`Σ f_i = M g`, `Σ f_i (p_i − c)_xy = 0`),
//! clamped at zero; with them the base rows of the same expression vanish, so the
//! feed-forward is consistent with a floating base at rest.

use mcplan_model::math::Vec3;
use mcplan_model::{BodyId, GRAVITY, Kinematics};
use nalgebra::{Matrix3, Matrix3xX, Vector3};

/// Reusable buffers for [`gravity_torques`].
#[derive(Clone, Debug)]
pub struct GravityWorkspace {
    com_jacobian: Matrix3xX<f64>,
    point_jacobian: Matrix3xX<f64>,
    forces: Vec<f64>,
}

impl GravityWorkspace {
    /// Buffers for a model with `nv` velocity entries.
    pub fn new(nv: usize) -> Self {
        Self {
            com_jacobian: Matrix3xX::zeros(nv),
            point_jacobian: Matrix3xX::zeros(nv),
            forces: Vec::new(),
        }
    }
}

/// The minimum-norm vertical forces at `points` that carry weight `weight` with its line of
/// action through `com` (xy), clamped at zero and scaled to carry at most the weight.
/// Empty input gives no forces.
pub fn support_forces(points: &[Vec3], com: &Vec3, weight: f64, out: &mut Vec<f64>) {
    out.clear();
    if points.is_empty() {
        return;
    }
    // A f = b with rows [1, (x_i − c_x), (y_i − c_y)]: f = Aᵀ (A Aᵀ + εI)⁻¹ b. The tiny ε
    // keeps colinear or single contacts solvable (then the moment is balanced as well as
    // the points allow).
    let mut aat = Matrix3::<f64>::zeros();
    for p in points {
        let a = Vector3::new(1.0, p.x - com.x, p.y - com.y);
        aat += a * a.transpose();
    }
    aat += Matrix3::identity() * 1e-9 * (1.0 + aat.trace());
    let b = Vector3::new(weight, 0.0, 0.0);
    let Some(y) = aat.lu().solve(&b) else {
        out.extend(points.iter().map(|_| weight / points.len() as f64));
        return;
    };
    out.extend(points.iter().map(|p| {
        let a = Vector3::new(1.0, p.x - com.x, p.y - com.y);
        a.dot(&y).max(0.0)
    }));
    // With the CoM outside the contacts' hull no non-negative forces balance the moment, and
    // the clamped ones may sum far past the weight (nearby points, far CoM): the contacts
    // never carry more than the weight.
    let total: f64 = out.iter().sum();
    if total > weight {
        out.iter_mut().for_each(|f| *f *= weight / total);
    } else if total == 0.0 {
        out.iter_mut().for_each(|f| *f = weight / points.len() as f64);
    }
}

/// Writes into `out` (length nv) the generalized force `∂U/∂q − Σ f_i J_{p_i,z}ᵀ` of the
/// configuration `kin` is at, with contact points `contacts` (body, world point) carrying
/// vertical forces from [`support_forces`]. Its joint entries are the gravity feed-forward
/// torques; with no contacts they are `∂U/∂θ`.
pub fn gravity_torques(kin: &Kinematics<'_>, contacts: &[(BodyId, Vec3)], ws: &mut GravityWorkspace, out: &mut [f64]) {
    let model = kin.model();
    let weight = model.mass() * GRAVITY;
    kin.com_jacobian_into(&mut ws.com_jacobian);
    for (c, o) in out.iter_mut().enumerate() {
        *o = weight * ws.com_jacobian[(2, c)];
    }
    if contacts.is_empty() {
        return;
    }
    let points: Vec<Vec3> = contacts.iter().map(|(_, p)| *p).collect();
    support_forces(&points, &kin.com(), weight, &mut ws.forces);
    for ((body, p), f) in contacts.iter().zip(&ws.forces) {
        if *f == 0.0 {
            continue;
        }
        kin.body_point_jacobian_into(*body, p, &mut ws.point_jacobian);
        for (c, o) in out.iter_mut().enumerate() {
            *o -= f * ws.point_jacobian[(2, c)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mcplan_model::testing::SplitMix64;
    use mcplan_model::{Data, forward_kinematics};

    /// `∂U/∂θ` against central differences of the potential energy `M g z_com`.
    #[test]
    fn gravity_torques_are_the_gradient_of_potential_energy() {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let model = &robot.model;
        let mut data = Data::new(model);
        let mut ws = GravityWorkspace::new(model.nv());
        let mut rng = SplitMix64::new(11);
        let energy = |data: &mut Data, q: &nalgebra::DVector<f64>| {
            let kin = forward_kinematics(model, data, q).unwrap();
            model.mass() * GRAVITY * kin.com().z
        };
        for _ in 0..5 {
            let mut q = robot.home.clone();
            for j in 0..model.joints.len() {
                q[model.base_nq() + j] += 0.3 * (rng.uniform() - 0.5);
            }
            let mut tau = vec![0.0; model.nv()];
            {
                let kin = forward_kinematics(model, &mut data, &q).unwrap();
                gravity_torques(&kin, &[], &mut ws, &mut tau);
            }
            let h = 1e-6;
            for j in 0..model.joints.len() {
                let i = model.base_nq() + j;
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let fd = (energy(&mut data, &qp) - energy(&mut data, &qm)) / (2.0 * h);
                let v = tau[model.base_nv() + j];
                assert!((fd - v).abs() < 1e-6 * (1.0 + fd.abs()), "joint {j}: {v} vs {fd}");
            }
        }
    }

    /// With the feet carrying the robot, the base rows of the feed-forward are the residual
    /// of the floating base's static equilibrium: force z and the moments about x and y vanish.
    #[test]
    fn contact_share_balances_the_floating_base() {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let model = &robot.model;
        let mut data = Data::new(model);
        let mut ws = GravityWorkspace::new(model.nv());
        let kin = forward_kinematics(model, &mut data, &robot.home).unwrap();
        let mut contacts = Vec::new();
        for name in ["LFoot", "RFoot"] {
            let c = robot.contact(robot.contact_id(name).unwrap());
            let frame = model.frame(c.frame);
            for v in &c.vertices {
                let p = kin.world_from_frame(c.frame) * nalgebra::Point3::from(*v);
                contacts.push((frame.body, p.coords));
            }
        }
        let mut tau = vec![0.0; model.nv()];
        gravity_torques(&kin, &contacts, &mut ws, &mut tau);
        let weight = model.mass() * GRAVITY;
        // Base linear rows are in the base frame; at home the base is upright so z is z.
        assert!(tau[2].abs() < 1e-6 * weight, "vertical residual {}", tau[2]);
        assert!(
            tau[3].abs() < 1e-6 * weight && tau[4].abs() < 1e-6 * weight,
            "moments {:?}",
            &tau[3..5]
        );
        // And the knees now hold the body above them: the opposite sign of hanging legs.
        let knee = model.v_index(model.joint_id("LKneeSag").unwrap());
        let mut hanging = vec![0.0; model.nv()];
        gravity_torques(&kin, &[], &mut ws, &mut hanging);
        assert!(
            tau[knee] * hanging[knee] < 0.0,
            "knee {} vs hanging {}",
            tau[knee],
            hanging[knee]
        );
        let f: f64 = ws.forces.iter().sum();
        assert!((f - weight).abs() < 1e-6 * weight);
    }
}
