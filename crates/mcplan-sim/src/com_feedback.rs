//! CoM feedback through the supports: an outer loop, beyond the thesis's joint-level control,
//! that keeps the measured centre of mass over its planned place.
//!
//! Joint controllers alone track joint angles, not where the robot's weight is: an impedance
//! knee at K = 61 N·m/rad gives way 0.1 rad under 6 N·m, contacts roll or creep, and supports
//! take another share of the weight than planned, all of which move the base with the joints
//! on target. On the thesis climb the simulated base drifts 1.3 cm and 3° from the plan over
//! the 40 s before the second foot lifts, more than the CoM's 5 mm margin there.
//!
//! Each tick this loop solves, by damped least squares, for the velocity `v` (base and
//! joints) that moves the CoM horizontally by its error while every planned support stays
//! where it is (`J_c v = 0`, `J_com,xy v = Δc`), using only the joints between the base and a
//! support (a swinging limb keeps its path), and integrates the joint part into offsets of
//! the joint references with time constant `τ`. Only the two CoM coordinates are asked for:
//! a full base pose would over-determine the posture once a hand lands a centimetre from its
//! planned place, and the integrator would wind up against the contacts. Offsets of joints
//! that stop supporting (a foot that lifts) fade over `RELEASE_TIME`.

use mcplan_model::math::Vec3;
use mcplan_model::{FrameId, Kinematics};
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6xX};

/// Damping of the least squares (m).
const DAMPING: f64 = 2e-2;

/// Largest correction asked in one tick (rad, before the time constant).
const MAX_STEP: f64 = 0.05;

/// Largest offset of any joint reference (rad).
pub const MAX_OFFSET: f64 = 0.2;

/// Time over which the offset of a joint that no longer supports fades (s).
pub const RELEASE_TIME: f64 = 1.0;

/// A support the loop holds still: its frame and whether it holds orientation too (a sole).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldSupport {
    /// The contact frame.
    pub frame: FrameId,
    /// Surface contact (6 rows) rather than point contact (3 rows).
    pub surface: bool,
}

/// State and buffers of the loop.
#[derive(Clone, Debug)]
pub struct ComFeedback {
    time_constant: f64,
    offset: Vec<f64>,
    supporting: Vec<bool>,
    jac6: Matrix6xX<f64>,
    jac3: Matrix3xX<f64>,
}

impl ComFeedback {
    /// A loop with time constant `time_constant` (s, > 0) for a model with `nv` velocities
    /// and `nj` joints.
    pub fn new(time_constant: f64, nv: usize, nj: usize) -> Self {
        Self {
            time_constant,
            offset: vec![0.0; nj],
            supporting: vec![false; nj],
            jac6: Matrix6xX::zeros(nv),
            jac3: Matrix3xX::zeros(nv),
        }
    }

    /// The current offset of each joint's reference (rad).
    pub fn offset(&self) -> &[f64] {
        &self.offset
    }

    /// One tick: the CoM of `kin` against `planned_com` (xy), the supports held still,
    /// `passive` joints (released ankles) left out, over `dt` seconds.
    pub fn update(
        &mut self,
        kin: &Kinematics<'_>,
        planned_com: &Vec3,
        supports: &[HeldSupport],
        passive: &[bool],
        dt: f64,
    ) {
        let model = kin.model();
        let (base_nv, nv, nj) = (model.base_nv(), model.nv(), model.joints.len());
        // Joints between the base and a support carry the correction.
        self.supporting.fill(false);
        for s in supports {
            for j in model.support(model.frame(s.frame).body) {
                self.supporting[j.0] = !passive[j.0];
            }
        }
        let fade = (dt / RELEASE_TIME).min(1.0);
        for (o, &on) in self.offset.iter_mut().zip(&self.supporting) {
            if !on {
                *o -= *o * fade;
            }
        }
        if supports.is_empty() || base_nv == 0 {
            return;
        }
        let rows: usize = supports.iter().map(|s| if s.surface { 6 } else { 3 }).sum::<usize>() + 2;
        let column = |c: usize| c < base_nv || self.supporting[c - base_nv];
        let mut a = DMatrix::<f64>::zeros(rows, nv);
        let mut r = 0;
        for s in supports {
            kin.frame_jacobian_into(s.frame, &mut self.jac6);
            let n = if s.surface { 6 } else { 3 };
            for k in 0..n {
                for c in (0..nv).filter(|&c| column(c)) {
                    a[(r + k, c)] = self.jac6[(k, c)];
                }
            }
            r += n;
        }
        kin.com_jacobian_into(&mut self.jac3);
        for k in 0..2 {
            for c in (0..nv).filter(|&c| column(c)) {
                a[(r + k, c)] = self.jac3[(k, c)];
            }
        }
        let com = kin.com();
        let mut b = DVector::<f64>::zeros(rows);
        b[r] = planned_com.x - com.x;
        b[r + 1] = planned_com.y - com.y;
        let mut normal = &a * a.transpose();
        for i in 0..rows {
            normal[(i, i)] += DAMPING * DAMPING;
        }
        let Some(chol) = normal.cholesky() else { return };
        let v = a.transpose() * chol.solve(&b);
        let mut step: Vec<f64> = (0..nj).map(|j| v[base_nv + j]).collect();
        let largest = step.iter().fold(0.0f64, |m, s| m.max(s.abs()));
        if !largest.is_finite() {
            return;
        }
        if largest > MAX_STEP {
            step.iter_mut().for_each(|s| *s *= MAX_STEP / largest);
        }
        let gain = (dt / self.time_constant).min(1.0);
        for (j, (o, s)) in self.offset.iter_mut().zip(&step).enumerate() {
            if self.supporting[j] {
                *o = (*o + gain * s).clamp(-MAX_OFFSET, MAX_OFFSET);
            }
        }
    }
}
