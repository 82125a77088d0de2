//! MuJoCo's forward kinematics for the wall capsules only, bit for bit.
//!
//! Before its narrowphase runs, a wall-contact substep needs the robot's capsules where
//! `mj_kinematics` puts them: the contact points of a capsule lying on a box's face jump with
//! the last bit of its pose, so the planar solver's own kinematics will not do. `mj_kinematics`
//! also places every other geom, site and inertial frame of the model, and in a maze most geoms
//! are the walls, which never move: that took about a seventh of a maze job. [`CapsulePoses`]
//! computes what the narrowphase reads, `geom_xpos` and `geom_xmat` of the capsules, by the
//! operations `mj_kinematics` performs on them, in its order:
//!
//! * each body from its parent: `x = R_parent · p_body + x_parent`, `q = q_parent ⊗ q_body`
//!   (a body of the world takes `p_body`, `q_body` as they are);
//! * each of its joints in turn, with `a` and `p_j` the joint's axis and position in the body:
//!   the anchor `x_a = q · p_j + x` (rotating by `q`); a slide moves `x += (q · a)(θ − θ₀)`; a
//!   hinge turns `q = q ⊗ (cos ½(θ − θ₀), a sin ½(θ − θ₀))` (the unit quaternion where
//!   `θ = θ₀`) and sets `x = x_a − q · p_j`;
//! * `q` normalised (left alone when its norm is within `mjMINVAL` of 1), and `R = R(q)`;
//! * each capsule from its body, by its `geom_sameframe`: `x_g = R · p_g + x` and
//!   `R_g = R(q ⊗ q_g)`, or the position and/or rotation of the body's frame or of its inertial
//!   frame (itself placed from the body's frame by the same rule, with `body_sameframe`).
//!
//! MuJoCo is built without fused multiply-adds and Rust fuses none on its own, and the sines go
//! to the same C library, so the numbers are MuJoCo's; the test holds them against
//! `mj_kinematics` on random poses. Models whose bodies this does not cover (a free or ball
//! joint, a mocap body) give `None`, and their substeps place the geoms by `mj_kinematics` as
//! before.
//!
//! The walls are the world's geoms, so their poses are `mj_kinematics`' once and for all: they
//! are taken when the placement is built and written back with each pair's narrowphase
//! ([`CapsulePoses::place_box`]), so no `MjData` state is assumed. The rest of the `MjData` is
//! left as it was: the next MuJoCo stage to run on it (a handed-off `mj_step`, or the refresh
//! after the control step) recomputes all of it.

use mujoco_rs::mujoco_c::{mjtJoint, mjtSameFrame};
use mujoco_rs::prelude::{MjData, MjModel};
use std::sync::Arc;

/// MuJoCo's `mjMINVAL`.
const MJ_MINVAL: f64 = 1e-15;

/// How a joint moves its body.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Motion {
    Slide,
    Hinge,
}

/// One joint of a body, as `mj_kinematics` reads it.
#[derive(Clone, Copy, Debug)]
struct Joint {
    motion: Motion,
    qpos_address: usize,
    qpos0: f64,
    axis: [f64; 3],
    pos: [f64; 3],
}

/// One body below the world: its parent (0 for the world), its pose in the parent and its
/// joints.
#[derive(Clone, Debug)]
struct Body {
    parent: usize,
    pos: [f64; 3],
    quat: [f64; 4],
    joints: Vec<Joint>,
}

/// Whether a frame placed by `frame` reads the body's inertial frame.
fn needs_inertia(frame: mjtSameFrame) -> bool {
    matches!(frame, mjtSameFrame::mjSAMEFRAME_INERTIA | mjtSameFrame::mjSAMEFRAME_INERTIAROT)
}

/// A frame fixed in a body (a geom's, or the body's inertial frame): its offset and rotation
/// there, and what MuJoCo places it from (its `geom_sameframe` or `body_sameframe`).
#[derive(Clone, Copy, Debug)]
struct Local {
    frame: mjtSameFrame,
    pos: [f64; 3],
    quat: [f64; 4],
}

/// A placed frame: position and row-major rotation.
type Pose = ([f64; 3], [f64; 9]);

impl Local {
    /// `mj_local2Global`: the frame placed from its body's pose `(x, q, R)` and, where it reads
    /// it, the body's inertial frame.
    #[inline(always)]
    fn place(&self, x: [f64; 3], q: [f64; 4], r: &[f64; 9], inertia: Option<&Pose>) -> Pose {
        let inertia = || inertia.expect("the inertial frame is placed first");
        use mjtSameFrame::{
            mjSAMEFRAME_BODY as BODY, mjSAMEFRAME_BODYROT as BODYROT, mjSAMEFRAME_INERTIA as INERTIA,
            mjSAMEFRAME_INERTIAROT as INERTIAROT, mjSAMEFRAME_NONE as NONE,
        };
        let pos = match self.frame {
            NONE | BODYROT | INERTIAROT => add(mul_mat_vec(r, self.pos), x),
            BODY => x,
            INERTIA => inertia().0,
        };
        let mat = match self.frame {
            NONE => quat_to_mat(mul_quat(q, self.quat)),
            BODY | BODYROT => *r,
            INERTIA | INERTIAROT => inertia().1,
        };
        (pos, mat)
    }
}

/// One capsule geom: its body, the body's inertial frame where the geom is placed from it, and
/// the geom's own frame.
#[derive(Clone, Copy, Debug)]
struct Capsule {
    geom: usize,
    body: usize,
    inertia: Option<Local>,
    local: Local,
}

/// The capsules' poses as `mj_kinematics` computes them, for one model: what it needs of the
/// model, the world's geoms as it placed them, and scratch for the bodies' poses.
#[derive(Clone, Debug)]
pub(crate) struct CapsulePoses {
    bodies: Vec<Body>,
    capsules: Vec<Capsule>,
    /// By geom id: the `geom_xpos` and `geom_xmat` of each geom of the world (`None` for the
    /// robot's).
    world: Vec<Option<Pose>>,
    /// Per body (the world first): position, orientation as a quaternion and as a row-major
    /// matrix.
    xpos: Vec<[f64; 3]>,
    xquat: Vec<[f64; 4]>,
    xmat: Vec<[f64; 9]>,
}

impl CapsulePoses {
    /// The placement of `geoms` (the capsules' geom ids) in `model`, or `None` where a body or a
    /// geom is one this does not reproduce.
    pub(crate) fn new(model: &MjModel, geoms: impl IntoIterator<Item = usize>) -> Option<Self> {
        let m = model.ffi();
        let nbody = m.nbody as usize;
        if m.nmocap > 0 {
            return None;
        }
        let (jnt_type, qposadr, qpos0) = (model.jnt_type(), model.jnt_qposadr(), model.qpos0());
        let mut bodies = Vec::with_capacity(nbody.saturating_sub(1));
        for b in 1..nbody {
            let first = model.body_jntadr()[b].max(0) as usize;
            let count = model.body_jntnum()[b] as usize;
            let joints = (first..first + count)
                .map(|j| {
                    let motion = match jnt_type[j] {
                        mjtJoint::mjJNT_SLIDE => Motion::Slide,
                        mjtJoint::mjJNT_HINGE => Motion::Hinge,
                        _ => return None,
                    };
                    let address = qposadr[j] as usize;
                    Some(Joint {
                        motion,
                        qpos_address: address,
                        qpos0: qpos0[address],
                        axis: model.jnt_axis()[j],
                        pos: model.jnt_pos()[j],
                    })
                })
                .collect::<Option<Vec<_>>>()?;
            bodies.push(Body {
                parent: model.body_parentid()[b] as usize,
                pos: model.body_pos()[b],
                quat: model.body_quat()[b],
                joints,
            });
        }
        let capsules = geoms
            .into_iter()
            .map(|g| {
                let body = model.geom_bodyid()[g] as usize;
                let local =
                    Local { frame: model.geom_sameframe()[g], pos: model.geom_pos()[g], quat: model.geom_quat()[g] };
                let inertia = Local {
                    frame: model.body_sameframe()[body],
                    pos: model.body_ipos()[body],
                    quat: model.body_iquat()[body],
                };
                // A body's inertial frame is placed from the body's frame alone.
                let usable = body > 0 && !needs_inertia(inertia.frame);
                usable.then_some(Capsule {
                    geom: g,
                    body,
                    inertia: needs_inertia(local.frame).then_some(inertia),
                    local,
                })
            })
            .collect::<Option<Vec<_>>>()?;
        let mut placed = MjData::new(model);
        placed.kinematics();
        let world = (0..m.ngeom as usize)
            .map(|g| (model.geom_bodyid()[g] == 0).then(|| (placed.geom_xpos()[g], placed.geom_xmat()[g])))
            .collect();
        let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        Some(CapsulePoses {
            bodies,
            capsules,
            world,
            xpos: vec![[0.0; 3]; nbody],
            xquat: vec![[1.0, 0.0, 0.0, 0.0]; nbody],
            xmat: vec![identity; nbody],
        })
    }

    /// Writes `qpos` into `data` and the capsules' `geom_xpos` and `geom_xmat` at it.
    pub(crate) fn place(&mut self, data: &mut MjData<Arc<MjModel>>, qpos: &[f64]) {
        data.qpos_mut().copy_from_slice(qpos);
        for (i, body) in self.bodies.iter().enumerate() {
            let b = i + 1;
            let (mut x, mut q) = if body.parent > 0 {
                let p = body.parent;
                (add(mul_mat_vec(&self.xmat[p], body.pos), self.xpos[p]), mul_quat(self.xquat[p], body.quat))
            } else {
                (body.pos, body.quat)
            };
            for joint in &body.joints {
                let axis = rotate(joint.axis, q);
                let anchor = add(rotate(joint.pos, q), x);
                let angle = qpos[joint.qpos_address] - joint.qpos0;
                match joint.motion {
                    Motion::Slide => x = [x[0] + axis[0] * angle, x[1] + axis[1] * angle, x[2] + axis[2] * angle],
                    Motion::Hinge => {
                        q = mul_quat(q, axis_angle(joint.axis, angle));
                        let offset = rotate(joint.pos, q);
                        x = [anchor[0] - offset[0], anchor[1] - offset[1], anchor[2] - offset[2]];
                    }
                }
            }
            normalize(&mut q);
            self.xpos[b] = x;
            self.xquat[b] = q;
            self.xmat[b] = quat_to_mat(q);
        }
        for capsule in &self.capsules {
            let b = capsule.body;
            let (x, q, r) = (self.xpos[b], self.xquat[b], &self.xmat[b]);
            let inertia = capsule.inertia.map(|frame| frame.place(x, q, r, None));
            let (pos, mat) = capsule.local.place(x, q, r, inertia.as_ref());
            data.geom_xpos_mut()[capsule.geom] = pos;
            data.geom_xmat_mut()[capsule.geom] = mat;
        }
    }

    /// Writes the pose of the world's geom `geom` (a wall) into `data`, as `mj_kinematics` left
    /// it.
    ///
    /// # Panics
    /// If `geom` is not a geom of the world.
    pub(crate) fn place_box(&self, data: &mut MjData<Arc<MjModel>>, geom: usize) {
        let (pos, mat) = self.world[geom].expect("walls are geoms of the world");
        data.geom_xpos_mut()[geom] = pos;
        data.geom_xmat_mut()[geom] = mat;
    }
}

/// `a + b`.
#[inline(always)]
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `R v` for a row-major 3 × 3 `R`, each row summed left to right.
#[inline(always)]
fn mul_mat_vec(r: &[f64; 9], v: [f64; 3]) -> [f64; 3] {
    [
        r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
        r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
        r[6] * v[0] + r[7] * v[1] + r[8] * v[2],
    ]
}

/// The Hamilton product `a ⊗ b` of quaternions `(w, x, y, z)`.
#[inline(always)]
fn mul_quat(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// `v` rotated by the unit quaternion `q = (w, u)`: `t = w v + u × v`, then `v + 2 u × t`
/// (`v` itself for the identity).
#[inline(always)]
fn rotate(v: [f64; 3], q: [f64; 4]) -> [f64; 3] {
    if q == [1.0, 0.0, 0.0, 0.0] {
        return v;
    }
    let t = [
        q[0] * v[0] + q[2] * v[2] - q[3] * v[1],
        q[0] * v[1] + q[3] * v[0] - q[1] * v[2],
        q[0] * v[2] + q[1] * v[1] - q[2] * v[0],
    ];
    [
        v[0] + 2.0 * (q[2] * t[2] - q[3] * t[1]),
        v[1] + 2.0 * (q[3] * t[0] - q[1] * t[2]),
        v[2] + 2.0 * (q[1] * t[1] - q[2] * t[0]),
    ]
}

/// The rotation by `angle` about the unit `axis` (the identity for a zero angle).
#[inline(always)]
fn axis_angle(axis: [f64; 3], angle: f64) -> [f64; 4] {
    if angle == 0.0 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let s = (angle * 0.5).sin();
    [(angle * 0.5).cos(), axis[0] * s, axis[1] * s, axis[2] * s]
}

/// `q / |q|`, unless `|q|` is within `mjMINVAL` of 1 (kept) or below it (the identity).
#[inline(always)]
fn normalize(q: &mut [f64; 4]) {
    let norm = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if norm < MJ_MINVAL {
        *q = [1.0, 0.0, 0.0, 0.0];
    } else if (norm - 1.0).abs() > MJ_MINVAL {
        let inverse = 1.0 / norm;
        for x in q.iter_mut() {
            *x *= inverse;
        }
    }
}

/// The row-major rotation matrix of a unit quaternion: MuJoCo's `mju_quat2Mat`, which gives the
/// identity exactly (positive zeros) for the identity.
#[inline(always)]
fn quat_to_mat(q: [f64; 4]) -> [f64; 9] {
    if q == [1.0, 0.0, 0.0, 0.0] {
        return [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    }
    crate::planar::quat_to_mat(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planar::PlanarModel;
    use crate::{MazeConfig, MazeId, Robot, TaskConfig};
    use snn4hrl_core::Rng;

    #[test]
    fn capsule_poses_are_bitwise_mj_kinematics() {
        // Random poses, joints anywhere in (and a little beyond) their range, some at exactly
        // their reference angle (the identity rotation's branch): every capsule's geom_xpos
        // and geom_xmat against MuJoCo's own, bit for bit. On these robots many operations are
        // exact (turns about z, joints at their bodies' origins), so the order of those is not
        // held here; the rest is: a sine one ulp off fails this (tried).
        let mut placed = 0;
        for robot in [Robot::Swimmer, Robot::Snake] {
            for maze in [MazeId::Maze0, MazeId::Maze2] {
                let model = TaskConfig::Maze(MazeConfig::paper(robot, maze)).model().unwrap();
                let planar = PlanarModel::from_mujoco(&model).unwrap();
                let geoms: Vec<usize> = planar.capsules.iter().map(|c| c.geom).collect();
                assert!(!geoms.is_empty());
                let mut poses = CapsulePoses::new(&model, geoms.iter().copied()).unwrap();
                let (mut ours, mut theirs) = (MjData::new(model.clone()), MjData::new(model.clone()));
                ours.forward();
                let nq = model.ffi().nq as usize;
                let mut rng = Rng::new(11);
                for trial in 0..2000 {
                    let qpos: Vec<f64> = (0..nq)
                        .map(|j| match rng.below(8) {
                            0 => model.qpos0()[j],
                            _ if j < 2 => rng.uniform_range(-6.0, 6.0),
                            _ => rng.uniform_range(-4.0, 4.0),
                        })
                        .collect();
                    poses.place(&mut ours, &qpos);
                    theirs.qpos_mut().copy_from_slice(&qpos);
                    theirs.kinematics();
                    for &g in &geoms {
                        let bits = |x: &[f64]| x.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
                        assert_eq!(
                            (bits(&ours.geom_xpos()[g]), bits(&ours.geom_xmat()[g])),
                            (bits(&theirs.geom_xpos()[g]), bits(&theirs.geom_xmat()[g])),
                            "{robot:?} {maze:?}, trial {trial}, geom {g}: {:?} {:?} against {:?} {:?}",
                            ours.geom_xpos()[g],
                            ours.geom_xmat()[g],
                            theirs.geom_xpos()[g],
                            theirs.geom_xmat()[g]
                        );
                        placed += 1;
                    }
                }
            }
        }
        assert!(placed > 20_000, "{placed} capsules placed");
    }

    #[test]
    fn a_joint_it_does_not_reproduce_is_refused() {
        // The Ant's torso hangs on a free joint: no placement, so its substeps would keep
        // `mj_kinematics`.
        let model = Robot::Ant.model().unwrap();
        assert!(CapsulePoses::new(&model, [1]).is_none());
    }
}
