//! Contact seeking: a planned support that is not touching its surface moves towards it until
//! it does, an outer loop beyond the thesis's joint-level control.
//!
//! With four to six supports on one plane and every joint position-controlled, the robot is
//! a closed chain whose contact forces the joint errors decide: the base tilts a few degrees
//! from the plan (creep, compliance of the impedance joints) and whichever support the tilt
//! raises carries nothing and lifts off. On the thesis climb a forearm lifts this way when the
//! second foot does, even with the CoM on its planned place to 0.1 mm and 2 cm inside the
//! support (forearms set wider, the CoM feedback on). A planned landing the drift makes late
//! is the same: the hand stops a few millimetres above the box.
//!
//! Measured on the thesis climb (rapier, the thesis controllers, 1 cm/s): the planned supports
//! are lost for 4.1 / 5.9 / 12.3 s in all at 0.25 / 0.275 / 0.31 m, against 35 / 95 / 167 s
//! without. What is left is the forearm rocking at the second foot's lift, where the plan's
//! CoM is 5 mm inside the support. Offsets are kept small ([`MAX_OFFSET`]): at 0.2 rad the
//! climb at 0.31 m tipped over.
//!
//! Each tick that a planned support is not touching its surface, this loop solves by damped
//! least squares for the joint move (the base left to the physics) that brings its point along
//! the surface's inward normal at `speed` while the supports that touch stay where they are,
//! and integrates it into offsets of the joint references. Offsets stay while every support
//! touches; those of joints no planned support uses fade over
//! [`RELEASE_TIME`].
//!
//! **Load holding.** Seeking acts once a support has lifted; a rocking robot lifts a forearm
//! within a tenth of a second of unloading it, and the support is lost before the seeking
//! brings it back. So a touching point support (hand, elbow, knee) whose normal force falls
//! below half of what it carried over the last seconds ([`LOAD_TIME`]), or below a small
//! [`PRELOAD`], is pressed in already, at `gain × (max(½ F_recent, F_pre) − F)` up to
//! [`MAX_PRESS_SPEED`]. The press never lifts a support, and leaves a planned, slow transfer
//! of weight alone (a support unloaded over the seconds of a weight shift keeps above half its
//! recent load). Its offsets are its own and fade over [`PRESS_RELEASE`]: kept for good,
//! presses that each unload the other supports a little drift the load off one of them for
//! good (at 0.275 m the right hand carried 0 N for 10 s and lifted before the knee landed).
//! Soles are held, not pressed: their three position rows would tilt them.
//!
//! Measured on the thesis climb (rapier, 1 cm/s seeking, gain 1e-3 m/(N·s), the upper arms'
//! capsules then on the box beside the elbows, before the simulator collided them as their
//! meshes): supports lost 0.2 / 0 / 2.8 s at 0.25 / 0.275 / 0.31 m against 1.9 / 1.3 / 3.6 s
//! without; the right hand no longer lifts when the left knee does. Over the twelve cases of
//! `mcplan sweep` that end on the box, 41 s lost against 47 s without. Without the preload,
//! 1.0 / 0.7 / 1.0 s but 69 s over the sweep. With the meshes and an 8 N preload: nothing lost
//! at the three heights. With the press fading over 1 s the forearm rocks again
//! (1.4 / 0.8 / 3.0 s); over 10 s, 3.4 / 0.7 / 12.9 s; never fading, 1.3 / 0.9 / 2.2 s but 61 s
//! lost with the robot started 5 cm nearer the box. Pressing below 70 % of the recent load (7.5 s at 0.275 m) and
//! a two-sided loop towards the minimum-norm shares of the weight (88 s; the 0.31 m climb
//! falls) were worse.

use mcplan_model::math::Vec3;
use mcplan_model::{FrameId, Kinematics};
use nalgebra::{DMatrix, Matrix6xX};

use crate::com_feedback::RELEASE_TIME;

/// Largest offset of any joint reference (rad): a few centimetres at a hand.
pub const MAX_OFFSET: f64 = 0.05;

/// Damping of the least squares (m).
const DAMPING: f64 = 2e-2;

/// How long a support that touches again keeps moving in (s): it presses about
/// `speed × PRESS_TIME` in, so a contact regained at the detection threshold does not chatter.
pub const PRESS_TIME: f64 = 0.1;

/// How long a support must be apart from its surface before it is moved (s): the engine's
/// contacts flicker for a step or two (the contact log bridges 10 ms gaps too), and the first
/// step has none yet.
pub const LIFT_TIME: f64 = 0.01;

/// Time constant of the low-pass on a support's measured normal force (s): the engine's
/// contact impulses jitter from step to step.
pub const FORCE_TIME: f64 = 0.02;

/// Time constant of a support's recent load, the force load holding keeps half of (s).
pub const LOAD_TIME: f64 = 2.0;

/// Time over which load holding's offsets fade once the press stops (s): a press answers a
/// rocking robot, and kept for good it would drift the posture and use up the seeking's room.
pub const PRESS_RELEASE: f64 = 5.0;

/// Least force load holding keeps on a touching point support (N): a hand or elbow that
/// carries nothing has no recent load to hold, and lifts at the first rock. The value and
/// the alternatives tried: BENCHMARKS.md, "Design findings per crate" (`contact_seeking.rs`).
pub const PRELOAD: f64 = 8.0;

/// Fastest press of an unloading support (m/s).
pub const MAX_PRESS_SPEED: f64 = 0.03;

/// A support's touch history.
#[derive(Clone, Copy, Debug, Default)]
struct Debounce {
    /// Time touching without a break (s).
    touched: f64,
    /// Time apart without a break (s).
    apart: f64,
    /// Being moved in.
    seeking: bool,
    /// Its normal force, low-passed over [`FORCE_TIME`] (N).
    force: f64,
    /// Its recent load, low-passed over [`LOAD_TIME`] (N).
    load: f64,
}

/// A planned support as the loop sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeekSupport {
    /// The contact frame.
    pub frame: FrameId,
    /// The surface's outward normal (unit).
    pub normal: Vec3,
    /// Whether the engine reports the contact touching.
    pub touching: bool,
    /// The normal force the engine reports on it after the last step (N).
    pub force: f64,
    /// A point support (hand, elbow, knee), which load holding presses in; a sole is held.
    pub point: bool,
}

/// State and buffers of the loop.
#[derive(Clone, Debug)]
pub struct ContactSeeking {
    speed: f64,
    holding_gain: f64,
    /// The seeking's offsets.
    seek: Vec<f64>,
    /// Load holding's own offsets, which fade over [`PRESS_RELEASE`] once the press stops.
    press: Vec<f64>,
    /// Their sum, the loop's output.
    offset: Vec<f64>,
    /// Joints some planned support reaches through this tick.
    planned: Vec<bool>,
    joints: Vec<usize>,
    /// Per planned support frame: its touch history.
    state: Vec<(FrameId, Debounce)>,
    /// This tick, per support: the speeds it is sought and pressed in at (m/s; 0 stays).
    moving: Vec<[f64; 2]>,
    jac6: Matrix6xX<f64>,
}

impl ContactSeeking {
    /// A loop moving lifted supports at `speed` (m/s, > 0) and pressing unloading point
    /// supports in at `holding_gain` (m/(N·s), 0: no load holding), for a model with `nv`
    /// velocities and `nj` joints.
    pub fn new(speed: f64, holding_gain: f64, nv: usize, nj: usize) -> Self {
        Self {
            speed,
            holding_gain,
            seek: vec![0.0; nj],
            press: vec![0.0; nj],
            offset: vec![0.0; nj],
            planned: vec![false; nj],
            joints: Vec::with_capacity(nj),
            state: Vec::new(),
            moving: Vec::new(),
            jac6: Matrix6xX::zeros(nv),
        }
    }

    /// The current offset of each joint's reference (rad).
    pub fn offset(&self) -> &[f64] {
        &self.offset
    }

    /// One tick over `dt` seconds: the planned `supports` at the state of `kin`, `passive`
    /// joints (released ankles) left out.
    pub fn update(&mut self, kin: &Kinematics<'_>, supports: &[SeekSupport], passive: &[bool], dt: f64) {
        self.track(kin, supports, passive, dt);
        for ((o, s), p) in self.offset.iter_mut().zip(&self.seek).zip(&self.press) {
            *o = s + p;
        }
    }

    fn track(&mut self, kin: &Kinematics<'_>, supports: &[SeekSupport], passive: &[bool], dt: f64) {
        let model = kin.model();
        let base_nv = model.base_nv();
        self.planned.fill(false);
        for s in supports {
            for j in model.support(model.frame(s.frame).body) {
                self.planned[j.0] = true;
            }
        }
        let fade = (dt / RELEASE_TIME).min(1.0);
        for (o, &on) in self.seek.iter_mut().zip(&self.planned) {
            if !on {
                *o -= *o * fade;
            }
        }
        let leak = (dt / PRESS_RELEASE).min(1.0);
        self.press.iter_mut().for_each(|p| *p -= *p * leak);
        // A support that leaves the plan forgets its history (a later landing starts afresh).
        self.state.retain(|(f, _)| supports.iter().any(|s| s.frame == *f));
        self.moving.clear();
        for s in supports {
            let k = match self.state.iter().position(|(f, _)| *f == s.frame) {
                Some(k) => k,
                None => {
                    // The low-passes start at the first reading, so a support planned while
                    // it already carries its load is not pressed for it.
                    let first = Debounce {
                        force: s.force,
                        load: s.force,
                        ..Debounce::default()
                    };
                    self.state.push((s.frame, first));
                    self.state.len() - 1
                }
            };
            let d = &mut self.state[k].1;
            d.force += (s.force - d.force) * (dt / FORCE_TIME).min(1.0);
            d.load += (s.force - d.load) * (dt / LOAD_TIME).min(1.0);
            if s.touching {
                d.apart = 0.0;
                d.touched += dt;
                if d.seeking && d.touched >= PRESS_TIME {
                    d.seeking = false;
                }
            } else {
                d.touched = 0.0;
                d.apart += dt;
                if d.apart >= LIFT_TIME {
                    d.seeking = true;
                }
            }
            let press = if s.point && s.touching && !d.seeking {
                (self.holding_gain * ((0.5 * d.load).max(PRELOAD) - d.force)).clamp(0.0, MAX_PRESS_SPEED)
            } else {
                0.0
            };
            self.moving.push([if d.seeking { self.speed } else { 0.0 }, press]);
        }
        if self.moving.iter().all(|&m| m == [0.0, 0.0]) {
            return;
        }
        // One least squares over the supports' joints, two right-hand sides (seeking, press):
        // the moved supports go along −n at their speeds, the others stay where they are (a
        // forearm lifted at its elbow turns about its hand, which the joints of its own chain
        // alone cannot do).
        self.joints.clear();
        self.joints
            .extend((0..self.planned.len()).filter(|&j| self.planned[j] && !passive[j]));
        let (rows, cols) = (3 * supports.len(), self.joints.len());
        if cols == 0 {
            return;
        }
        let mut a = DMatrix::<f64>::zeros(rows, cols);
        let mut b = DMatrix::<f64>::zeros(rows, 2);
        for (i, s) in supports.iter().enumerate() {
            kin.frame_jacobian_into(s.frame, &mut self.jac6);
            for (c, &j) in self.joints.iter().enumerate() {
                for k in 0..3 {
                    a[(3 * i + k, c)] = self.jac6[(k, base_nv + j)];
                }
            }
            for (m, speed) in self.moving[i].iter().enumerate() {
                for k in 0..3 {
                    b[(3 * i + k, m)] = -speed * dt * s.normal[k];
                }
            }
        }
        let mut normal = &a * a.transpose();
        for i in 0..rows {
            normal[(i, i)] += DAMPING * DAMPING;
        }
        let Some(chol) = normal.cholesky() else { return };
        let d = a.transpose() * chol.solve(&b);
        if d.iter().all(|x| x.is_finite()) {
            for (c, &j) in self.joints.iter().enumerate() {
                self.seek[j] = (self.seek[j] + d[(c, 0)]).clamp(-MAX_OFFSET, MAX_OFFSET);
                self.press[j] = (self.press[j] + d[(c, 1)]).clamp(-MAX_OFFSET, MAX_OFFSET);
            }
        }
    }
}
