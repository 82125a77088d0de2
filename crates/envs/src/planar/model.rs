//! The constant part of the planar solver, read from a compiled `MjModel` (the MJCF stays the
//! one source of truth), and the check that the model is one the solver reproduces exactly.
//!
//! A model is accepted when every moving body turns about the world z axis only: hinges about
//! ±z, slides in the xy-plane, body frames rotated about z, Euler integration, fixed-gain motor
//! actuators on joints, no tendons, equality constraints, flexes, plugins, activations, friction
//! loss, gravity compensation, wind, ellipsoid fluid shapes or disabled stages; robot geoms may
//! touch other geoms only through declared `<pair>`s of a capsule and a box of the world body.
//! Anything else is refused with [`Unsupported`], which names it; such a model runs on MuJoCo.

use std::ops::Range;

use super::newton::NewtonSettings;

use mujoco_rs::mujoco_c::{
    mjtBias, mjtCone, mjtDisableBit, mjtDyn, mjtGain, mjtIntegrator, mjtJoint, mjtSolver, mjtTrn,
};
use mujoco_rs::prelude::{MjModel, MjtGeomBase, MjtObjBase};

/// Largest number of moving bodies and of degrees of freedom the solver takes (its scratch is
/// sized for them; the Snake has 5 and 7).
pub(crate) const MAX_BODIES: usize = 16;
pub(crate) const MAX_DOF: usize = 16;

/// `mjMINVAL` of MuJoCo's `mjmodel.h`.
pub(crate) const MJ_MINVAL: f64 = 1e-15;
/// `mjMINIMP` / `mjMAXIMP`: the clamp of solver impedances.
const MJ_MINIMP: f64 = 0.0001;
const MJ_MAXIMP: f64 = 0.9999;
/// MuJoCo's `mjMINMU`: the least friction coefficient a contact gets.
const MJ_MINMU: f64 = 1e-5;

/// Why a model cannot be stepped by the planar solver (the part of MuJoCo it lacks).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the planar solver cannot step this model: {0} (use physics = mujoco)")]
pub struct Unsupported(pub String);

fn refuse<T>(what: impl Into<String>) -> Result<T, Unsupported> {
    Err(Unsupported(what.into()))
}

/// How a joint moves its body, in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum JointKind {
    /// Rotation by `sign · (q − q0)` about the z axis through `anchor`.
    Hinge { sign: f64, anchor: [f64; 2] },
    /// Translation by `(q − q0)` along the in-plane unit `axis`.
    Slide { axis: [f64; 2] },
}

/// One hinge or slide joint (its qpos and dof addresses equal its index).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct JointModel {
    pub kind: JointKind,
    /// `qpos0`: the joint's zero.
    pub qpos0: f64,
    /// Spring stiffness and rest position (`jnt_stiffness`, `qpos_spring`).
    pub stiffness: f64,
    pub spring_ref: f64,
}

/// One axis `k` of a body's equivalent inertia box that the planar motion reaches, with the
/// fluid's coefficients on it. Linear: the axis's in-plane entries `F[0][k], F[1][k]` of
/// `mat(iquat)`, the viscous coefficient `−3π d β` and the quadratic drag `½ ρ b_i b_j` (force
/// `v_k·viscous − drag·|v_k|·v_k`). Angular: its z entry `F[2][k]`, `−π d³ β` and
/// `ρ b_k (b_i⁴ + b_j⁴) / 64` (MuJoCo divides by 64 last; a power of two scales exactly).
/// A coefficient MuJoCo skips (zero viscosity or density) is 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct FluidAxis {
    pub frame: [f64; 2],
    pub viscous: f64,
    pub drag: f64,
}

/// The equivalent inertia box of a body in MuJoCo's inertia-model fluid, as the axes it acts
/// on. Axes left out carry exactly zero velocity, so they add nothing (MuJoCo adds their
/// zeros).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FluidBox {
    pub linear: [FluidAxis; 3],
    pub n_linear: usize,
    /// `frame[0]` is `F[2][k]`.
    pub angular: [FluidAxis; 3],
    pub n_angular: usize,
}

/// One moving body.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BodyModel {
    /// Index of the parent among the moving bodies (`None`: the world).
    pub parent: Option<usize>,
    /// Offset from the parent frame and the rotation about z of `body_quat`: its angle and
    /// (cos, sin).
    pub pos: [f64; 2],
    pub angle: f64,
    pub rot: [f64; 2],
    /// Height of the body frame (constant; only wall checks use it).
    pub z: f64,
    pub joints: Range<usize>,
    pub mass: f64,
    /// Centre of mass in the body frame and the moment of inertia about z through it.
    pub ipos: [f64; 2],
    pub izz: f64,
    pub fluid: Option<FluidBox>,
}

/// A limited joint (MuJoCo's `mjCNSTR_LIMIT_JOINT`), with the solver parameters already clamped
/// and `refsafe`-adjusted as `getsolparam` does.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LimitModel {
    pub joint: usize,
    pub range: [f64; 2],
    pub margin: f64,
    pub solref: [f64; 2],
    pub solimp: [f64; 5],
    /// `dof_invweight0`, MuJoCo's `diagApprox` for a joint limit.
    pub invweight: f64,
}

/// A motor on a joint: `qfrc[dof] += gear · clamp(gain · clamp(ctrl))`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ActuatorModel {
    pub dof: usize,
    pub gear: f64,
    pub gain: f64,
    pub ctrl_range: Option<[f64; 2]>,
    pub force_range: Option<[f64; 2]>,
}

/// A robot capsule that has declared contact pairs with boxes of the world body.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct WallCapsule {
    /// Moving body of the capsule, its centre and unit axis in the body frame (3-d), its
    /// half-length and radius.
    pub body: usize,
    pub center: [f64; 3],
    pub axis: [f64; 3],
    pub half_length: f64,
    pub radius: f64,
    /// Its MuJoCo geom and the geom's rotation in the body frame (row-major).
    pub geom: usize,
    pub rot: [f64; 9],
    /// `body_invweight0`'s translational part of its body: MuJoCo's `diagApprox` per unit of a
    /// contact row (the world's part is 0).
    pub invweight: f64,
    /// Its pairs, in MuJoCo's order.
    pub pairs: Vec<WallPair>,
}

/// A declared contact pair of a [`WallCapsule`] with a box.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct WallPair {
    /// Index into [`PlanarModel::boxes`].
    pub wall: usize,
    /// The distance below which MuJoCo's narrowphase reports a contact (`pair_margin +
    /// pair_gap`; MuJoCo's margin argument).
    pub margin: f64,
    /// MuJoCo's pair index and the box's geom.
    pub pair: usize,
    pub box_geom: usize,
    /// `pair_margin` (the contact's `includemargin`: a contact at or beyond it makes no rows),
    /// the two tangential friction coefficients (at least `mjMINMU`), and the solver parameters
    /// with `getsolparam`'s clamps.
    pub include_margin: f64,
    pub friction: [f64; 2],
    pub solref: [f64; 2],
    pub solimp: [f64; 5],
}

/// A box of the world body: centre, rotation (row-major, box to world), half-sizes, and its
/// world-aligned bounding box `[min_x, min_y, max_x, max_y]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct WallBox {
    pub center: [f64; 3],
    pub rot: [f64; 9],
    pub half: [f64; 3],
    pub aabb: [f64; 4],
}

/// Everything constant the planar solver needs.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarModel {
    pub(crate) nv: usize,
    pub(crate) timestep: f64,
    pub(crate) gravity: [f64; 2],
    pub(crate) bodies: Vec<BodyModel>,
    pub(crate) joints: Vec<JointModel>,
    /// Moving-body index of each joint.
    pub(crate) joint_body: Vec<usize>,
    /// The dof before each one on its path to the world (`dof_parentid`), if any.
    pub(crate) dof_parent: Vec<Option<usize>>,
    /// The dof whose link carries each body's inertia: its last, or its nearest ancestor's.
    pub(crate) body_link: Vec<usize>,
    /// The first body carries the first three dofs (a planar free joint: the Swimmer's and the
    /// Snake's root slides and hinge), so the articulated-body algorithm solves them as one
    /// 3×3 block.
    pub(crate) root_block: bool,
    pub(crate) armature: Vec<f64>,
    pub(crate) damping: Vec<f64>,
    pub(crate) any_damping: bool,
    pub(crate) any_stiffness: bool,
    pub(crate) any_fluid: bool,
    pub(crate) actuators: Vec<ActuatorModel>,
    pub(crate) limits: Vec<LimitModel>,
    /// False unless MuJoCo's solver is Newton with at least one iteration, a tolerance of at
    /// most 1e-8 and warm start disabled: limit substeps then run on MuJoCo.
    pub(crate) limits_native: bool,
    /// MuJoCo's Newton settings, for the substeps whose limit set changes within the solve.
    pub(crate) newton: NewtonSettings,
    /// The robot capsules with wall pairs (the mazes), each with its pairs.
    pub(crate) capsules: Vec<WallCapsule>,
    /// `(capsule, pair within it)` in MuJoCo's pair order, the order of its contacts.
    pub(crate) pair_order: Vec<(usize, usize)>,
    /// Whether wall contacts can be solved here: every pair a pyramidal cone of dimension 3
    /// with `impratio` 1 (the rows `contacts.rs` builds).
    pub(crate) contacts_native: bool,
    pub(crate) boxes: Vec<WallBox>,
    pub(crate) warmstart: bool,
}

/// `mat(q)` of a unit quaternion `(w, x, y, z)`, row-major (MuJoCo's `mju_quat2Mat`).
pub(crate) fn quat_to_mat(q: [f64; 4]) -> [f64; 9] {
    let [w, x, y, z] = q;
    let (ww, xx, yy, zz) = (w * w, x * x, y * y, z * z);
    let (xy, zw, xz, yw, yz, xw) = (x * y, z * w, x * z, y * w, y * z, x * w);
    [
        ww + xx - yy - zz,
        2.0 * (xy - zw),
        2.0 * (xz + yw),
        2.0 * (xy + zw),
        ww - xx + yy - zz,
        2.0 * (yz - xw),
        2.0 * (xz - yw),
        2.0 * (yz + xw),
        ww - xx - yy + zz,
    ]
}

impl PlanarModel {
    /// Reads the planar solver's constants from `model`, or says what it cannot represent.
    pub fn from_mujoco(model: &MjModel) -> Result<Self, Unsupported> {
        let m = model.ffi();
        let opt = model.opt();
        let name = |kind: MjtObjBase, id: usize| object_name(model, kind, id);
        if opt.integrator != mjtIntegrator::mjINT_EULER as i32 {
            return refuse("the integrator is not Euler");
        }
        let counts = [
            (m.ntendon, "tendons"),
            (m.neq, "equality constraints"),
            (m.nflex, "flexes"),
            (m.nplugin, "plugins"),
            (m.na, "actuator activations"),
            (m.nmocap, "mocap bodies"),
        ];
        for (n, what) in counts {
            if n > 0 {
                return refuse(format!("the model has {what}"));
            }
        }
        if opt.wind.iter().any(|&w| w != 0.0) {
            return refuse("the fluid has wind");
        }
        let unsupported_disable = [
            (mjtDisableBit::mjDSBL_CONSTRAINT, "constraint"),
            (mjtDisableBit::mjDSBL_LIMIT, "limit"),
            (mjtDisableBit::mjDSBL_SPRING, "spring"),
            (mjtDisableBit::mjDSBL_DAMPER, "damper"),
            (mjtDisableBit::mjDSBL_GRAVITY, "gravity"),
            (mjtDisableBit::mjDSBL_CLAMPCTRL, "clampctrl"),
            (mjtDisableBit::mjDSBL_ACTUATION, "actuation"),
            (mjtDisableBit::mjDSBL_REFSAFE, "refsafe"),
            (mjtDisableBit::mjDSBL_EULERDAMP, "eulerdamp"),
            (mjtDisableBit::mjDSBL_CONTACT, "contact"),
        ];
        for (bit, flag) in unsupported_disable {
            if opt.disableflags & bit as i32 != 0 {
                return refuse(format!("the option flag `{flag}` is disabled"));
            }
        }
        // Every enable flag adds a stage whose outputs (energy, forward/inverse comparison,
        // sleeping, …) the planar path would leave stale, so none is accepted.
        if opt.enableflags != 0 {
            return refuse(format!("enabled option flags {:#x}", opt.enableflags));
        }
        if m.nsensor > 0 {
            // Sensors read MjData stages (accelerations, forces) the planar path does not fill.
            return refuse("the model has sensors");
        }
        if opt.disableactuator != 0 {
            return refuse("actuator groups are disabled");
        }

        let nbody = m.nbody as usize;
        let (nv, njnt) = (m.nv as usize, m.njnt as usize);
        if nv > MAX_DOF || nbody > MAX_BODIES + 1 {
            return refuse(format!(
                "the model has {nv} degrees of freedom and {} bodies (at most {MAX_DOF} and {MAX_BODIES})",
                nbody - 1
            ));
        }
        let jnt_type = model.jnt_type();
        for j in 0..njnt {
            let t = jnt_type[j];
            if t != mjtJoint::mjJNT_HINGE && t != mjtJoint::mjJNT_SLIDE {
                return refuse(format!(
                    "joint `{}` is a {t:?} joint (only hinges and slides)",
                    name(MjtObjBase::mjOBJ_JOINT, j)
                ));
            }
            if model.jnt_qposadr()[j] as usize != j || model.jnt_dofadr()[j] as usize != j {
                return refuse("joint addresses are not in order");
            }
        }
        if m.nq as usize != njnt || nv != njnt {
            return refuse("qpos or qvel has entries without a joint");
        }

        // Moving bodies are bodies 1.. of MuJoCo; static bodies other than the world are refused
        // unless they carry nothing (they would need their own frames).
        let weld = model.body_weldid();
        let mut bodies = Vec::with_capacity(nbody.saturating_sub(1));
        let mut joint_body = vec![0; njnt];
        let mut z_of = vec![0.0; nbody];
        let fluid_on = opt.viscosity > 0.0 || opt.density > 0.0;
        for b in 1..nbody {
            let bname = name(MjtObjBase::mjOBJ_BODY, b);
            if weld[b] == 0 {
                return refuse(format!("body `{bname}` is fixed to the world (put its geoms in the worldbody)"));
            }
            let parent = model.body_parentid()[b] as usize;
            let q = model.body_quat()[b];
            if q[1] != 0.0 || q[2] != 0.0 {
                return refuse(format!("body `{bname}` is rotated out of the plane"));
            }
            let half = q[3].atan2(q[0]);
            let phi = 2.0 * half;
            if model.body_gravcomp()[b] != 0.0 {
                return refuse(format!("body `{bname}` has gravity compensation"));
            }
            let pos = model.body_pos()[b];
            z_of[b] = z_of[parent] + pos[2];
            let jadr = model.body_jntadr()[b].max(0) as usize;
            let jnum = model.body_jntnum()[b] as usize;
            for j in jadr..jadr + jnum {
                joint_body[j] = b - 1;
            }
            let iq = model.body_iquat()[b];
            let iframe = quat_to_mat(iq);
            let inertia = model.body_inertia()[b];
            let mass = model.body_mass()[b];
            // (R I Rᵀ)_zz: the moment about z of the principal inertia `inertia` in frame `iq`.
            let izz = iframe[6] * iframe[6] * inertia[0]
                + iframe[7] * iframe[7] * inertia[1]
                + iframe[8] * iframe[8] * inertia[2];
            let geoms = model.body_geomadr()[b].max(0) as usize
                ..(model.body_geomadr()[b].max(0) + model.body_geomnum()[b]) as usize;
            if geoms.clone().any(|g| model.geom_fluid()[g][0] > 0.0) {
                return refuse(format!("body `{bname}` has a geom with fluidshape=\"ellipsoid\""));
            }
            let fluid =
                (fluid_on && mass >= MJ_MINVAL).then(|| fluid_box(inertia, mass, opt.viscosity, opt.density, &iframe));
            let ipos = model.body_ipos()[b];
            bodies.push(BodyModel {
                parent: (parent != 0).then(|| parent - 1),
                pos: [pos[0], pos[1]],
                angle: phi,
                rot: [phi.cos(), phi.sin()],
                z: z_of[b],
                joints: jadr..jadr + jnum,
                mass,
                ipos: [ipos[0], ipos[1]],
                izz,
                fluid,
            });
            if q[3] == 0.0 {
                // An identity frame keeps angle 0, cos = 1, sin = 0 exactly.
                let last = bodies.last_mut().expect("just pushed");
                (last.angle, last.rot) = (0.0, [1.0, 0.0]);
            }
        }

        let mut joints = Vec::with_capacity(njnt);
        let mut limits = Vec::new();
        for j in 0..njnt {
            let jname = name(MjtObjBase::mjOBJ_JOINT, j);
            let axis = model.jnt_axis()[j];
            let pos = model.jnt_pos()[j];
            let kind = if jnt_type[j] == mjtJoint::mjJNT_HINGE {
                if axis[0] != 0.0 || axis[1] != 0.0 || axis[2].abs() != 1.0 {
                    return refuse(format!("hinge `{jname}` does not turn about the z axis"));
                }
                JointKind::Hinge { sign: axis[2], anchor: [pos[0], pos[1]] }
            } else {
                if axis[2] != 0.0 {
                    return refuse(format!("slide `{jname}` leaves the plane"));
                }
                JointKind::Slide { axis: [axis[0], axis[1]] }
            };
            if model.jnt_stiffnesspoly()[j].iter().any(|&c| c != 0.0)
                || model.dof_dampingpoly()[j].iter().any(|&c| c != 0.0)
            {
                return refuse(format!("joint `{jname}` has a polynomial spring or damper"));
            }
            if model.jnt_actfrclimited()[j] || model.jnt_actgravcomp()[j] || model.jnt_actuatorid()[j] != -1 {
                return refuse(format!(
                    "joint `{jname}` has actuator force limits, gravity compensation or actuator damping"
                ));
            }
            if model.dof_frictionloss()[j] != 0.0 {
                return refuse(format!("joint `{jname}` has friction loss"));
            }
            joints.push(JointModel {
                kind,
                qpos0: model.qpos0()[j],
                stiffness: model.jnt_stiffness()[j],
                spring_ref: model.qpos_spring()[j],
            });
            if model.jnt_limited()[j] {
                limits.push(limit_model(j, model));
            }
        }

        let mut actuators = Vec::new();
        for a in 0..m.nu as usize {
            let aname = name(MjtObjBase::mjOBJ_ACTUATOR, a);
            let plain = model.actuator_trntype()[a] == mjtTrn::mjTRN_JOINT
                && model.actuator_dyntype()[a] == mjtDyn::mjDYN_NONE
                && model.actuator_gaintype()[a] == mjtGain::mjGAIN_FIXED
                && model.actuator_biastype()[a] == mjtBias::mjBIAS_NONE
                && model.actuator_delay()[a] == 0.0
                && model.actuator_history()[a][0] == 0
                && model.actuator_damping()[a] == 0.0
                && model.actuator_armature()[a] == 0.0
                && model.actuator_ctrlnum()[a] == 1
                && model.actuator_ctrladr()[a] as usize == a;
            if !plain {
                return refuse(format!("actuator `{aname}` is not a fixed-gain motor on a joint"));
            }
            let dof = model.actuator_trnid()[a][0] as usize;
            let range = |limited: bool, r: [f64; 2]| limited.then_some(r);
            actuators.push(ActuatorModel {
                dof,
                gear: model.actuator_gear()[a][0],
                gain: model.actuator_gainprm()[a][0],
                ctrl_range: range(model.actuator_ctrllimited()[a], model.actuator_ctrlrange()[a]),
                force_range: range(model.actuator_forcelimited()[a], model.actuator_forcerange()[a]),
            });
        }
        if m.nactuator != m.nu {
            return refuse("actuators with several controls");
        }

        let (capsules, pair_order, boxes) = wall_pairs(model)?;
        // Off-diagonal entries of the mass matrix exist only along these chains, so they must
        // be the ancestry the kinematics implies: the previous joint of the body, or the last
        // joint of the nearest ancestor body that has one.
        let mut dof_parent = vec![None; njnt];
        let mut body_link = vec![0; bodies.len()];
        for body in &bodies {
            let mut before = None;
            let mut a = body.parent;
            while let Some(p) = a {
                if !bodies[p].joints.is_empty() {
                    before = Some(bodies[p].joints.end - 1);
                    break;
                }
                a = bodies[p].parent;
            }
            for j in body.joints.clone() {
                dof_parent[j] = if j == body.joints.start { before } else { Some(j - 1) };
            }
        }
        for b in 0..bodies.len() {
            let mut a = Some(b);
            while let Some(p) = a {
                if !bodies[p].joints.is_empty() {
                    body_link[b] = bodies[p].joints.end - 1;
                    break;
                }
                a = bodies[p].parent;
            }
        }
        let islands_off = opt.disableflags & mjtDisableBit::mjDSBL_ISLAND as i32 != 0;
        let one_tree = dof_parent.iter().filter(|p| p.is_none()).count() <= 1;
        let armature = model.dof_armature().to_vec();
        let damping = model.dof_damping().to_vec();
        let root_block = bodies.first().is_some_and(|b| b.parent.is_none() && b.joints == (0..3));
        Ok(PlanarModel {
            nv,
            timestep: opt.timestep,
            gravity: [opt.gravity[0], opt.gravity[1]],
            any_damping: damping.iter().any(|&d| d > 0.0),
            any_stiffness: joints.iter().any(|j| j.stiffness != 0.0),
            any_fluid: bodies.iter().any(|b| b.fluid.is_some()),
            bodies,
            joints,
            joint_body,
            dof_parent,
            body_link,
            root_block,
            armature,
            damping,
            actuators,
            limits,
            // The limit solve gives MuJoCo's answer when MuJoCo's Newton solver starts from the
            // unconstrained acceleration (no warm start) and converges (at least one iteration,
            // the default tolerance or a tighter one); otherwise limit substeps go to MuJoCo.
            limits_native: opt.solver == mjtSolver::mjSOL_NEWTON as i32
                && opt.iterations >= 1
                && opt.tolerance <= 1e-8
                && opt.disableflags & mjtDisableBit::mjDSBL_WARMSTART as i32 != 0,
            newton: NewtonSettings {
                tolerance: opt.tolerance,
                ls_tolerance: opt.ls_tolerance,
                ls_iterations: opt.ls_iterations.max(0) as usize,
                iterations: opt.iterations.max(0) as usize,
                mean_inertia: islands_off.then_some(m.stat.meaninertia),
                // With islands, MuJoCo solves each kinematic tree's constraints apart and scales
                // its tolerances by that tree's inertia; one tree is one island.
                replayable: islands_off || one_tree,
            },
            contacts_native: opt.cone == mjtCone::mjCONE_PYRAMIDAL as i32
                && opt.impratio == 1.0
                && model.pair_dim().iter().all(|&d| d == 3),
            capsules,
            pair_order,
            boxes,
            warmstart: opt.disableflags & mjtDisableBit::mjDSBL_WARMSTART as i32 == 0,
        })
    }

    /// Number of degrees of freedom (= number of joints = `nq`).
    pub fn nv(&self) -> usize {
        self.nv
    }
}

/// An object's name for messages, or `#id` when it has none.
fn object_name(model: &MjModel, kind: MjtObjBase, id: usize) -> String {
    model.id_to_name(kind, id).map(str::to_string).unwrap_or_else(|| format!("#{id}"))
}

/// MuJoCo's equivalent inertia box of a body (`mj_inertiaBoxFluidModel`) as force coefficients.
fn fluid_box(inertia: [f64; 3], mass: f64, viscosity: f64, density: f64, frame: &[f64; 9]) -> FluidBox {
    let side = |a: f64, b: f64, c: f64| (MJ_MINVAL.max(b + c - a) / mass * 6.0).sqrt();
    let b = [
        side(inertia[0], inertia[1], inertia[2]),
        side(inertia[1], inertia[0], inertia[2]),
        side(inertia[2], inertia[0], inertia[1]),
    ];
    let diam = (b[0] + b[1] + b[2]) / 3.0;
    let pow4 = |x: f64| x * x * x * x;
    let (viscous, dense) = (viscosity > 0.0, density > 0.0);
    let angular_viscous = if viscous { -std::f64::consts::PI * diam * diam * diam * viscosity } else { 0.0 };
    let linear_viscous = if viscous { -3.0 * std::f64::consts::PI * diam * viscosity } else { 0.0 };
    let linear_drag = [0.5 * density * b[1] * b[2], 0.5 * density * b[0] * b[2], 0.5 * density * b[0] * b[1]];
    let angular_drag = [
        density * b[0] * (pow4(b[1]) + pow4(b[2])),
        density * b[1] * (pow4(b[0]) + pow4(b[2])),
        density * b[2] * (pow4(b[0]) + pow4(b[1])),
    ];
    let mut fluid =
        FluidBox { linear: [FluidAxis::default(); 3], n_linear: 0, angular: [FluidAxis::default(); 3], n_angular: 0 };
    for k in 0..3 {
        if frame[k] != 0.0 || frame[3 + k] != 0.0 {
            let drag = if dense { linear_drag[k] } else { 0.0 };
            fluid.linear[fluid.n_linear] = FluidAxis { frame: [frame[k], frame[3 + k]], viscous: linear_viscous, drag };
            fluid.n_linear += 1;
        }
        if frame[6 + k] != 0.0 {
            let drag = if dense { angular_drag[k] / 64.0 } else { 0.0 };
            fluid.angular[fluid.n_angular] = FluidAxis { frame: [frame[6 + k], 0.0], viscous: angular_viscous, drag };
            fluid.n_angular += 1;
        }
    }
    fluid
}

/// The limit constraint of joint `j` with `getsolparam`'s clamps.
fn limit_model(j: usize, model: &MjModel) -> LimitModel {
    let (solref, solimp) = sol_params(model.jnt_solref()[j], model.jnt_solimp()[j], model.opt().timestep);
    LimitModel {
        joint: j,
        range: model.jnt_range()[j],
        margin: model.jnt_margin()[j],
        solref,
        solimp,
        invweight: model.dof_invweight0()[j],
    }
}

/// `getsolparam`'s clamps of a constraint's `solref` and `solimp`.
fn sol_params(mut solref: [f64; 2], mut solimp: [f64; 5], timestep: f64) -> ([f64; 2], [f64; 5]) {
    if (solref[0] > 0.0) ^ (solref[1] > 0.0) {
        // MuJoCo replaces a mixed reference by the default (0.02, 1).
        solref = [0.02, 1.0];
    }
    if solref[0] > 0.0 {
        solref[0] = solref[0].max(2.0 * timestep);
    }
    solimp[0] = MJ_MAXIMP.min(MJ_MINIMP.max(solimp[0]));
    solimp[1] = MJ_MAXIMP.min(MJ_MINIMP.max(solimp[1]));
    solimp[2] = solimp[2].max(0.0);
    solimp[3] = MJ_MAXIMP.min(MJ_MINIMP.max(solimp[3]));
    solimp[4] = solimp[4].max(1.0);
    (solref, solimp)
}

/// The declared contact pairs (each a robot capsule against a box of the world body), and a
/// check that robot geoms touch nothing else.
#[allow(clippy::type_complexity)]
fn wall_pairs(model: &MjModel) -> Result<(Vec<WallCapsule>, Vec<(usize, usize)>, Vec<WallBox>), Unsupported> {
    let ngeom = model.ffi().ngeom as usize;
    let body_of = model.geom_bodyid();
    let (contype, conaffinity) = (model.geom_contype(), model.geom_conaffinity());
    let gname = |g: usize| object_name(model, MjtObjBase::mjOBJ_GEOM, g);
    for g in 0..ngeom {
        if body_of[g] == 0 {
            continue;
        }
        for h in 0..ngeom {
            if h != g
                && body_of[h] != body_of[g]
                && (contype[g] & conaffinity[h] != 0 || contype[h] & conaffinity[g] != 0)
            {
                return refuse(format!("geoms `{}` and `{}` can collide outside a declared pair", gname(g), gname(h)));
            }
        }
    }
    let mut capsules: Vec<WallCapsule> = Vec::new();
    let mut capsule_index = vec![usize::MAX; ngeom];
    let mut boxes: Vec<WallBox> = Vec::new();
    let mut box_index = vec![usize::MAX; ngeom];
    let mut order = Vec::new();
    for p in 0..model.ffi().npair as usize {
        let (g1, g2) = (model.pair_geom1()[p] as usize, model.pair_geom2()[p] as usize);
        let (wall, robot) = match (body_of[g1], body_of[g2]) {
            (0, b) if b != 0 => (g1, g2),
            (b, 0) if b != 0 => (g2, g1),
            _ => {
                return refuse(format!(
                    "contact pair `{}`–`{}` is not between the world and the robot",
                    gname(g1),
                    gname(g2)
                ));
            }
        };
        if model.geom_type()[wall] != MjtGeomBase::mjGEOM_BOX || model.geom_type()[robot] != MjtGeomBase::mjGEOM_CAPSULE
        {
            return refuse(format!("contact pair `{}`–`{}` is not a box against a capsule", gname(wall), gname(robot)));
        }
        if box_index[wall] == usize::MAX {
            box_index[wall] = boxes.len();
            let center = model.geom_pos()[wall];
            let rot = quat_to_mat(model.geom_quat()[wall]);
            let half = model.geom_size()[wall];
            // The world-aligned extent of a rotated box: Σ_k |R_ik| h_k per axis.
            let ext = |i: usize| (0..3).map(|k| rot[3 * i + k].abs() * half[k]).sum::<f64>();
            let (ex, ey) = (ext(0), ext(1));
            boxes.push(WallBox {
                center,
                rot,
                half,
                aabb: [center[0] - ex, center[1] - ey, center[0] + ex, center[1] + ey],
            });
        }
        if capsule_index[robot] == usize::MAX {
            capsule_index[robot] = capsules.len();
            let r = quat_to_mat(model.geom_quat()[robot]);
            let size = model.geom_size()[robot];
            let body = body_of[robot] as usize;
            capsules.push(WallCapsule {
                body: body - 1,
                center: model.geom_pos()[robot],
                axis: [r[2], r[5], r[8]],
                half_length: size[1],
                radius: size[0],
                geom: robot,
                rot: r,
                invweight: model.body_invweight0()[body][0],
                pairs: Vec::new(),
            });
        }
        let (solref, solimp) = sol_params(model.pair_solref()[p], model.pair_solimp()[p], model.opt().timestep);
        let friction = model.pair_friction()[p];
        let c = capsule_index[robot];
        order.push((c, capsules[c].pairs.len()));
        capsules[c].pairs.push(WallPair {
            wall: box_index[wall],
            margin: model.pair_margin()[p] + model.pair_gap()[p],
            pair: p,
            box_geom: wall,
            include_margin: model.pair_margin()[p],
            friction: [MJ_MINMU.max(friction[0]), MJ_MINMU.max(friction[1])],
            solref,
            solimp,
        });
    }
    Ok((capsules, order, boxes))
}
