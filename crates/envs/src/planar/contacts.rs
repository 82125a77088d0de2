//! Wall contacts as MuJoCo's pyramidal friction cones (`condim` 3), solved by the planar solver.
//!
//! Where a contact is and which way it pushes comes from MuJoCo's own narrowphase: the caller's
//! [`Narrowphase`] runs `mjc_CapsuleBox` on each declared pair that may touch, in MuJoCo's pair
//! order, so the contact list is MuJoCo's. From each contact (distance, point, normal `n`) this
//! module builds what `mj_makeConstraint` builds:
//!
//! * the contact frame: `n`, a first tangent `t₁` (the world's y axis with its component along
//!   `n` removed, or the z axis where `n` is within 60° of y), and `t₂ = n × t₁`;
//! * the contact Jacobian `Jc = J(box) − J(capsule) = −J_p`, with `J_p` the translational
//!   Jacobian of the contact point on the capsule's body (the box is the world's);
//! * the cone's four edges, in MuJoCo's order: `n·Jc + μ₁ t₁·Jc`, `n·Jc − μ₁ t₁·Jc`,
//!   `n·Jc + μ₂ t₂·Jc`, `n·Jc − μ₂ t₂·Jc`, each one-sided like a joint limit, with the contact's
//!   distance as `pos` and `includemargin` (the pair's margin) as margin; a contact at or beyond
//!   it makes no rows;
//! * for every edge `R = 2 μ₁² R₀` with `R₀ = max(mjMINVAL, (1 − imp)/imp · (1 + μ₁²) w)`, `w`
//!   the body's translational `body_invweight0` (the world adds 0) and `imp` from `solimp`
//!   (with `impratio` 1, the only value accepted), and `aref = −B·(J q̇) − K·imp·(pos − margin)`
//!   with `K`, `B` from `solref`.
//!
//! The rows then go to the Newton replay with the limit rows (`newton.rs`).

use super::dynamics::PlanarData;
use super::limits::{impedance, stiffness_damping};
use super::model::{JointKind, MAX_DOF, MJ_MINVAL, PlanarModel, WallCapsule, WallPair};
use super::newton::Row;

/// One contact of MuJoCo's narrowphase (its `mjPreContact`), with the pair it came from.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Contact {
    pub dist: f64,
    pub pos: [f64; 3],
    pub normal: [f64; 3],
    /// Index into the model's capsules, and of the pair within the capsule's.
    pub capsule: usize,
    pub pair: usize,
}

/// MuJoCo's capsule–box narrowphase, as the caller can run it.
pub(crate) trait Narrowphase {
    /// Places the geoms at `qpos` exactly as MuJoCo does (its own kinematics: the contact
    /// points of a capsule lying on a box's face jump with the last bit of its pose).
    fn place(&mut self, qpos: &[f64]);

    /// Appends the contacts of `capsule` against the box of `pair` at the placed state to
    /// `out` (with `capsule` and `pair` left for the caller to fill).
    fn capsule_box(&mut self, capsule: &WallCapsule, pair: &WallPair, out: &mut Vec<Contact>);
}

/// MuJoCo's frame of a contact from its normal: `[n, t₁, t₂]`.
#[inline(always)]
pub(crate) fn frame(n: [f64; 3]) -> [[f64; 3]; 3] {
    let axis = if n[1] < 0.5 && n[1] > -0.5 { [0.0, 1.0, 0.0] } else { [0.0, 0.0, 1.0] };
    let along = n[0] * axis[0] + n[1] * axis[1] + n[2] * axis[2];
    let mut t1 = [axis[0] - along * n[0], axis[1] - along * n[1], axis[2] - along * n[2]];
    let norm = (t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]).sqrt();
    t1 = [t1[0] / norm, t1[1] / norm, t1[2] / norm];
    let t2 = [n[1] * t1[2] - n[2] * t1[1], n[2] * t1[0] - n[0] * t1[2], n[0] * t1[1] - n[1] * t1[0]];
    [n, t1, t2]
}

/// The translational Jacobian of the world point `p` carried by `body`: rows x and y (the
/// planar motion leaves z alone).
#[inline(always)]
fn point_jacobian(model: &PlanarModel, data: &PlanarData, body: usize, p: [f64; 3]) -> [[f64; MAX_DOF]; 2] {
    let mut jac = [[0.0; MAX_DOF]; 2];
    let mut b = Some(body);
    while let Some(bi) = b {
        let body = &model.bodies[bi];
        for j in body.joints.clone() {
            match model.joints[j].kind {
                JointKind::Hinge { sign, .. } => {
                    let a = data.anchor[j];
                    jac[0][j] = -sign * (p[1] - a[1]);
                    jac[1][j] = sign * (p[0] - a[0]);
                }
                JointKind::Slide { .. } => {
                    jac[0][j] = data.cdof[j][1];
                    jac[1][j] = data.cdof[j][2];
                }
            }
        }
        b = body.parent;
    }
    jac
}

/// Appends the four cone edges of each contact to `rows`.
#[inline(always)]
pub(crate) fn rows(model: &PlanarModel, data: &PlanarData, qvel: &[f64], contacts: &[Contact], rows: &mut Vec<Row>) {
    let nv = model.nv;
    for c in contacts {
        let capsule = &model.capsules[c.capsule];
        let pair = &capsule.pairs[c.pair];
        if c.dist >= pair.include_margin {
            // MuJoCo keeps it in its list, excluded: no rows.
            continue;
        }
        let jp = point_jacobian(model, data, capsule.body, c.pos);
        let [n, t1, t2] = frame(c.normal);
        // `v·Jc` for a frame row `v`: `Jc = −J_p`, whose z row is 0.
        let project = |v: [f64; 3]| {
            let mut out = [0.0; MAX_DOF];
            for k in 0..nv {
                out[k] = -(v[0] * jp[0][k] + v[1] * jp[1][k]);
            }
            out
        };
        let (jn, jt) = (project(n), [project(t1), project(t2)]);
        let imp = impedance(&pair.solimp, c.dist, pair.include_margin);
        let [k, b] = stiffness_damping(&pair.solref, &pair.solimp);
        // Every edge's regulariser comes from the first friction coefficient's normal row
        // (`impratio` 1): `R = 2 μ₁² R₀`, `R₀ = (1 − imp)/imp · (1 + μ₁²) w`.
        let mu0 = pair.friction[0];
        let r0 = MJ_MINVAL.max((1.0 - imp) * ((1.0 + mu0 * mu0) * capsule.invweight) / imp);
        let r = 2.0 * mu0 * mu0 * r0;
        for (t, mu) in jt.iter().zip(pair.friction) {
            for sign in [1.0, -1.0] {
                let mut j = [0.0; MAX_DOF];
                for i in 0..nv {
                    j[i] = jn[i] + sign * mu * t[i];
                }
                let vel: f64 = (0..nv).map(|i| j[i] * qvel[i]).sum();
                let aref = -b * vel - k * imp * (c.dist - pair.include_margin);
                rows.push(Row { j, r, aref });
            }
        }
    }
}
