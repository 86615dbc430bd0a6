//! Forward kinematics and everything read off it: placements, Jacobians, centre of mass.
//!
//! [`forward_kinematics`] returns a [`Kinematics`] view; poses and Jacobians can only be read
//! through it, so "call FK first" is a type, not a comment.

use nalgebra::{DVector, Dyn, Matrix3xX, Matrix6xX, Point3, U3, U6};

use crate::data::Data;
use crate::error::ModelError;
use crate::math::{Iso3, Vec3, iso_from_quat, quaternion_from_xyzw, rot_about_axis};
use crate::model::{BodyId, FrameId, JointKind, Model, RootJoint};

/// The kinematic state of one configuration: valid while the borrowed [`Data`] is.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics<'a> {
    model: &'a Model,
    data: &'a Data,
}

/// Computes the world placement of every body and frame, every joint axis and the centre
/// of mass for configuration `q` (length `model.nq()`).
///
/// The base quaternion is normalised, not checked: validating user input is the job of
/// whoever built `q` (see `Model::q_from_named` in the robot layer). Allocates nothing.
pub fn forward_kinematics<'a>(
    model: &'a Model,
    data: &'a mut Data,
    q: &DVector<f64>,
) -> Result<Kinematics<'a>, ModelError> {
    if q.len() != model.nq() {
        return Err(ModelError::DimensionMismatch {
            what: "configuration",
            expected: model.nq(),
            got: q.len(),
        });
    }
    if !data.fits(model) {
        *data = Data::new(model);
    }
    let base_nq = model.base_nq();
    data.world_from_body[0] = match model.root {
        RootJoint::FreeFlyer => {
            let quat = nalgebra::UnitQuaternion::new_normalize(quaternion_from_xyzw([q[3], q[4], q[5], q[6]]));
            iso_from_quat(Vec3::new(q[0], q[1], q[2]), &quat)
        }
        RootJoint::Fixed(world_from_root) => world_from_root,
    };
    for (k, joint) in model.joints.iter().enumerate() {
        let b = k + 1;
        let angle = q[base_nq + k];
        let parent = data.world_from_body[joint.parent.0];
        // Most URDF joint origins are pure translations: skip the rotation product then.
        let world_from_joint = if model.placement_is_translation[k] {
            Iso3::from_parts(
                nalgebra::Translation3::from(
                    parent.rotation * joint.parent_from_joint.translation.vector + parent.translation.vector,
                ),
                parent.rotation,
            )
        } else {
            parent * joint.parent_from_joint
        };
        let world_from_body = match joint.kind {
            JointKind::Revolute | JointKind::Continuous => Iso3::from_parts(
                world_from_joint.translation,
                rotate_about_local_axis(&world_from_joint.rotation, &joint.axis, angle),
            ),
            JointKind::Prismatic => Iso3::from_parts(
                nalgebra::Translation3::from(
                    world_from_joint.translation.vector + world_from_joint.rotation * (joint.axis * angle),
                ),
                world_from_joint.rotation,
            ),
        };
        data.joint_axis_world[k] = world_from_joint.rotation * joint.axis;
        data.joint_origin_world[k] = world_from_body.translation.vector;
        data.world_from_body[b] = world_from_body;
    }
    for (f, frame) in model.frames.iter().enumerate() {
        let body = &data.world_from_body[frame.body.0];
        data.world_from_frame[f] = if model.frame_is_translation[f] {
            Iso3::from_parts(
                nalgebra::Translation3::from(
                    body.rotation * frame.body_from_frame.translation.vector + body.translation.vector,
                ),
                body.rotation,
            )
        } else {
            body * frame.body_from_frame
        };
    }
    // Subtree centres of mass, leaves to root (bodies are topologically ordered).
    for (b, body) in model.bodies.iter().enumerate() {
        let c = data.world_from_body[b] * Point3::from(body.inertia.com);
        data.weighted[b] = body.inertia.mass * c.coords;
    }
    for b in (1..model.bodies.len()).rev() {
        if let Some(p) = model.bodies[b].parent {
            let w = data.weighted[b];
            data.weighted[p.0] += w;
        }
    }
    for b in 0..model.bodies.len() {
        let m = model.subtree_mass[b];
        data.subtree_com[b] = if m > 0.0 {
            data.weighted[b] / m
        } else {
            data.world_from_body[b].translation.vector
        };
    }
    Ok(Kinematics { model, data })
}

/// `r · Rot(axis, angle)`, with the product done column-wise for the axis-aligned joints
/// (two columns mix, one is copied) — the common case on humanoids.
#[inline]
fn rotate_about_local_axis(r: &nalgebra::Rotation3<f64>, axis: &Vec3, angle: f64) -> nalgebra::Rotation3<f64> {
    let m = r.matrix();
    let (s, c) = angle.sin_cos();
    let mix = |i: usize, j: usize| -> (Vec3, Vec3) {
        let (a, b) = (m.column(i).into_owned(), m.column(j).into_owned());
        (a * c + b * s, b * c - a * s)
    };
    let out = if *axis == Vec3::x() {
        let (c1, c2) = mix(1, 2);
        nalgebra::Matrix3::from_columns(&[m.column(0).into_owned(), c1, c2])
    } else if *axis == Vec3::y() {
        let (c2, c0) = mix(2, 0);
        nalgebra::Matrix3::from_columns(&[c0, m.column(1).into_owned(), c2])
    } else if *axis == Vec3::z() {
        let (c0, c1) = mix(0, 1);
        nalgebra::Matrix3::from_columns(&[c0, c1, m.column(2).into_owned()])
    } else {
        m * rot_about_axis(axis, angle).matrix()
    };
    nalgebra::Rotation3::from_matrix_unchecked(out)
}

impl<'a> Kinematics<'a> {
    /// The model these kinematics belong to.
    pub fn model(&self) -> &'a Model {
        self.model
    }

    /// World placement of a frame.
    pub fn world_from_frame(&self, frame: FrameId) -> &'a Iso3 {
        &self.data.world_from_frame[frame.0]
    }

    /// World placement of a body.
    pub fn world_from_body(&self, body: BodyId) -> &'a Iso3 {
        &self.data.world_from_body[body.0]
    }

    /// World position of the centre of mass (m).
    pub fn com(&self) -> Vec3 {
        self.data.subtree_com[0]
    }

    /// World centre of mass of the subtree rooted at `body` (m).
    pub fn subtree_com(&self, body: BodyId) -> Vec3 {
        self.data.subtree_com[body.0]
    }

    /// World axis of each moving joint.
    pub fn joint_axis_world(&self, joint: crate::JointId) -> Vec3 {
        self.data.joint_axis_world[joint.0]
    }

    /// 6×nv Jacobian of `frame` at its origin, rows linear then angular velocity in world
    /// axes ("local world aligned", DESIGN.md §2). `out` is resized only if its width is wrong.
    pub fn frame_jacobian_into(&self, frame: FrameId, out: &mut Matrix6xX<f64>) {
        let f = &self.model.frames[frame.0];
        let p = self.data.world_from_frame[frame.0].translation.vector;
        self.body_jacobian_at(f.body, &p, out);
    }

    /// 3×nv Jacobian of the linear velocity of the point `point_in_frame` rigidly attached to
    /// `frame` (world axes).
    pub fn point_jacobian_into(&self, frame: FrameId, point_in_frame: &Vec3, out: &mut Matrix3xX<f64>) {
        let f = &self.model.frames[frame.0];
        let p = self.data.world_from_frame[frame.0] * Point3::from(*point_in_frame);
        self.body_point_jacobian_into(f.body, &p.coords, out);
    }

    /// 3×nv linear-velocity Jacobian of the world point `point_world` moving with `body`
    /// (used for distance constraints at witness points).
    pub fn body_point_jacobian_into(&self, body: BodyId, point_world: &Vec3, out: &mut Matrix3xX<f64>) {
        let nv = self.model.nv();
        if out.ncols() != nv {
            *out = Matrix3xX::zeros(nv);
        }
        let o = out.as_mut_slice(); // column c is o[3c .. 3c + 3]
        o.fill(0.0);
        let base_nv = self.model.base_nv();
        if base_nv == 6 {
            let r = self.data.world_from_body[0].rotation.matrix();
            let d = point_world - self.data.world_from_body[0].translation.vector;
            for c in 0..3 {
                let rc = r.column(c);
                let rc = Vec3::new(rc[0], rc[1], rc[2]);
                o[3 * c..3 * c + 3].copy_from_slice(rc.as_slice());
                o[3 * (3 + c)..3 * (3 + c) + 3].copy_from_slice(rc.cross(&d).as_slice());
            }
        }
        for &j in self.model.support(body) {
            let a = &self.data.joint_axis_world[j.0];
            let col = match self.model.joints[j.0].kind {
                JointKind::Prismatic => *a,
                _ => a.cross(&(point_world - self.data.joint_origin_world[j.0])),
            };
            let c = base_nv + j.0;
            o[3 * c..3 * c + 3].copy_from_slice(col.as_slice());
        }
    }

    fn body_jacobian_at(&self, body: BodyId, p: &Vec3, out: &mut Matrix6xX<f64>) {
        let nv = self.model.nv();
        if out.ncols() != nv {
            *out = Matrix6xX::zeros(nv);
        }
        // Column-major 6 × nv: column c is out[6c .. 6c + 6]. Raw slices keep the hot loop
        // free of per-element bounds checks.
        let o = out.as_mut_slice();
        o.fill(0.0);
        let base_nv = self.model.base_nv();
        if base_nv == 6 {
            // v_base and ω_base are in the base frame: ṗ = R v + (R ω) × (p − p_b).
            let r = self.data.world_from_body[0].rotation.matrix();
            let d = p - self.data.world_from_body[0].translation.vector;
            for c in 0..3 {
                let rc = r.column(c);
                let rc = Vec3::new(rc[0], rc[1], rc[2]);
                let lin = rc.cross(&d); // −[d]× r_c = r_c × d
                let col = &mut o[6 * c..6 * c + 3];
                col.copy_from_slice(rc.as_slice());
                let col = &mut o[6 * (3 + c)..6 * (3 + c) + 6];
                col[..3].copy_from_slice(lin.as_slice());
                col[3..].copy_from_slice(rc.as_slice());
            }
        }
        for &j in self.model.support(body) {
            let a = self.data.joint_axis_world[j.0];
            let c = base_nv + j.0;
            let col = &mut o[6 * c..6 * c + 6];
            match self.model.joints[j.0].kind {
                JointKind::Prismatic => col[..3].copy_from_slice(a.as_slice()),
                _ => {
                    let lin = a.cross(&(p - self.data.joint_origin_world[j.0]));
                    col[..3].copy_from_slice(lin.as_slice());
                    col[3..].copy_from_slice(a.as_slice());
                }
            }
        }
    }

    /// 3×nv Jacobian of the centre of mass (world axes).
    ///
    /// Column of joint j: (m_sub(j) / M) · a_j × (c_sub(j) − o_j), the subtree below j
    /// turning rigidly about the joint axis.
    pub fn com_jacobian_into(&self, out: &mut Matrix3xX<f64>) {
        let nv = self.model.nv();
        if out.ncols() != nv {
            *out = Matrix3xX::zeros(nv);
        }
        let o = out.as_mut_slice();
        let total = self.model.mass();
        let base_nv = self.model.base_nv();
        if base_nv == 6 {
            let r = self.data.world_from_body[0].rotation.matrix();
            let d = self.com() - self.data.world_from_body[0].translation.vector;
            for c in 0..3 {
                let rc = r.column(c);
                let rc = Vec3::new(rc[0], rc[1], rc[2]);
                o[3 * c..3 * c + 3].copy_from_slice(rc.as_slice());
                o[3 * (3 + c)..3 * (3 + c) + 3].copy_from_slice(rc.cross(&d).as_slice());
            }
        }
        for (k, joint) in self.model.joints.iter().enumerate() {
            let b = k + 1;
            let share = if total > 0.0 {
                self.model.subtree_mass[b] / total
            } else {
                0.0
            };
            let a = self.data.joint_axis_world[k];
            let col = match joint.kind {
                JointKind::Prismatic => share * a,
                _ => share * a.cross(&(self.data.subtree_com[b] - self.data.joint_origin_world[k])),
            };
            let c = base_nv + k;
            o[3 * c..3 * c + 3].copy_from_slice(col.as_slice());
        }
    }

    /// Convenience: a fresh 6×nv frame Jacobian (allocates; use the `_into` form in loops).
    pub fn frame_jacobian(&self, frame: FrameId) -> Matrix6xX<f64> {
        let mut j = nalgebra::OMatrix::<f64, U6, Dyn>::zeros(self.model.nv());
        self.frame_jacobian_into(frame, &mut j);
        j
    }

    /// Convenience: a fresh 3×nv CoM Jacobian (allocates).
    pub fn com_jacobian(&self) -> Matrix3xX<f64> {
        let mut j = nalgebra::OMatrix::<f64, U3, Dyn>::zeros(self.model.nv());
        self.com_jacobian_into(&mut j);
        j
    }
}
