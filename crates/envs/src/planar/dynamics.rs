//! The smooth dynamics of a planar tree of bodies, stage by stage as MuJoCo's
//! `mj_fwdPosition` / `mj_fwdVelocity` / `mj_fwdActuation` / `mj_fwdAcceleration` compute them
//! for such a model, in the planar spatial algebra of [`super::spatial`]:
//!
//! * [`PlanarData::kinematics`] (`mj_kinematics`, `mj_comPos`): each body's frame, centre of
//!   mass and inertia, each joint's motion subspace `S_j`;
//! * [`PlanarData::crb`] (`mj_crb`): the joint-space mass matrix `M_ij = S_iᵀ I^c_{b(j)} S_j`
//!   over composite inertias, plus armature;
//! * [`PlanarData::rne`] with the fluid (`mj_comVel`, `mj_rne`, `mj_passive`): the bias force
//!   `c(q, q̇)` (Coriolis, centrifugal and gravity) by recursive Newton–Euler with `q̈ = 0`, minus
//!   the inertia-model fluid force of every body;
//! * springs, dampers and motors; then `M q̈ = τ` by Cholesky.
//!
//! Positions are absolute, as MuJoCo's `xpos`; spatial vectors are taken about a reference
//! point on the robot (the first body's origin), as MuJoCo takes them about the subtree centre
//! of mass, so that a robot far from the world origin loses no precision.

use super::model::{JointKind, MAX_BODIES, MAX_DOF, PlanarModel};
use super::real::Real;
use super::spatial::{Force, Inertia, Motion, add_scaled, cross_force, cross_motion, dot};

/// A dense `MAX_DOF × MAX_DOF` matrix, row-major with stride `MAX_DOF`.
pub(crate) type Matrix = [f64; MAX_DOF * MAX_DOF];

/// Per-state quantities of the planar solver (MuJoCo's `mjData` for this model class).
///
/// The quantities of the smooth path (kinematics, the articulated-body algorithm) are numbers
/// of type `T`: `f64` for one state, or lanes of several states stepped together
/// (`lane_solver.rs`); the rest (the mass matrix and what the constrained substeps need) are
/// computed for one state only.
#[derive(Clone, Debug)]
pub struct PlanarData<T = f64> {
    nv: usize,
    /// Body frame origins (absolute), angles, `(cos, sin)`, centres of mass (absolute).
    pub(crate) origin: [[T; 2]; MAX_BODIES],
    pub(crate) angle: [T; MAX_BODIES],
    pub(crate) rot: [[T; 2]; MAX_BODIES],
    pub(crate) com: [[T; 2]; MAX_BODIES],
    /// Reference point of the spatial vectors.
    pub(crate) reference: [T; 2],
    pub(crate) inertia: [Inertia<T>; MAX_BODIES],
    composite: [Inertia; MAX_BODIES],
    pub(crate) velocity: [Motion<T>; MAX_BODIES],
    bias_acc: [Motion; MAX_BODIES],
    force: [Force; MAX_BODIES],
    /// Hinge anchors (absolute) and the motion subspace of each dof (MuJoCo's `cdof`).
    pub(crate) anchor: [[T; 2]; MAX_DOF],
    pub(crate) cdof: [Motion<T>; MAX_DOF],
    /// Per link (dof) of the articulated-body algorithm: `c`, `I^A`, `p^A`, `U`, `1/D`, `u`
    /// and the link's acceleration.
    pub(crate) link_c: [Motion<T>; MAX_DOF],
    pub(crate) link_ia: [crate::planar::aba::Sym3<T>; MAX_DOF],
    pub(crate) link_p: [Force<T>; MAX_DOF],
    pub(crate) link_u: [Force<T>; MAX_DOF],
    pub(crate) link_dinv: [T; MAX_DOF],
    pub(crate) link_tau: [T; MAX_DOF],
    pub(crate) link_a: [Motion<T>; MAX_DOF],
    /// The root block's `U` (one force per dof), `D⁻¹` and `u` (see `aba.rs`).
    pub(crate) root_u: [Force<T>; 3],
    pub(crate) root_dinv: crate::planar::aba::Sym3<T>,
    pub(crate) root_tau: [T; 3],
    /// Mass matrix (dense, stride `MAX_DOF`) and its `L D Lᵀ` factor (unit `L` below the
    /// diagonal, `1/D` on it).
    pub(crate) mass: Matrix,
    pub(crate) factor: Matrix,
    /// Fluid force in joint space (MuJoCo's `qfrc_fluid`) and bias, kept apart only by
    /// [`PlanarData::rne_parts`]; all smooth forces; accelerations.
    qfrc_fluid: [f64; MAX_DOF],
    qfrc_bias: [f64; MAX_DOF],
    /// `qfrc_fluid − qfrc_bias`, from one pass.
    qfrc_fluid_minus_bias: [f64; MAX_DOF],
    pub(crate) qfrc_smooth: [f64; MAX_DOF],
    pub(crate) qacc_smooth: [T; MAX_DOF],
    pub(crate) qacc: [f64; MAX_DOF],
}

impl PlanarData {
    /// Scratch sized for `model`.
    pub fn new(model: &PlanarModel) -> Self {
        PlanarData::zeroed(model)
    }
}

impl<T: Real> PlanarData<T> {
    /// Scratch sized for `model`, of any number type.
    pub(crate) fn zeroed(model: &PlanarModel) -> Self {
        let (zero, one) = (T::splat(0.0), T::splat(1.0));
        let inertia = Inertia { rot: zero, first_moment: [zero; 2], mass: zero };
        PlanarData {
            nv: model.nv,
            origin: [[zero; 2]; MAX_BODIES],
            angle: [zero; MAX_BODIES],
            rot: [[one, zero]; MAX_BODIES],
            com: [[zero; 2]; MAX_BODIES],
            reference: [zero; 2],
            inertia: [inertia; MAX_BODIES],
            composite: [Inertia::default(); MAX_BODIES],
            velocity: [[zero; 3]; MAX_BODIES],
            bias_acc: [[0.0; 3]; MAX_BODIES],
            force: [[0.0; 3]; MAX_BODIES],
            anchor: [[zero; 2]; MAX_DOF],
            cdof: [[zero; 3]; MAX_DOF],
            link_c: [[zero; 3]; MAX_DOF],
            link_ia: [[zero; 6]; MAX_DOF],
            link_p: [[zero; 3]; MAX_DOF],
            link_u: [[zero; 3]; MAX_DOF],
            link_dinv: [zero; MAX_DOF],
            link_tau: [zero; MAX_DOF],
            link_a: [[zero; 3]; MAX_DOF],
            root_u: [[zero; 3]; 3],
            root_dinv: [zero; 6],
            root_tau: [zero; 3],
            mass: [0.0; MAX_DOF * MAX_DOF],
            factor: [0.0; MAX_DOF * MAX_DOF],
            qfrc_fluid: [0.0; MAX_DOF],
            qfrc_bias: [0.0; MAX_DOF],
            qfrc_fluid_minus_bias: [0.0; MAX_DOF],
            qfrc_smooth: [0.0; MAX_DOF],
            qacc_smooth: [zero; MAX_DOF],
            qacc: [0.0; MAX_DOF],
        }
    }

    /// Frames, centres of mass, inertias and motion subspaces for `qpos`.
    ///
    /// Along each body's joints, in order: a hinge turns the frame by `sign·(q − q0)` about its
    /// anchor `a` (which stays put) and has `S = sign·(1, a_y, −a_x)`; a slide moves it by
    /// `(q − q0)·u` along its axis `u` turned into the world, with `S = (0, u_x, u_y)`.
    #[inline(always)]
    pub(crate) fn kinematics(&mut self, model: &PlanarModel, qpos: &[T]) {
        for (b, body) in model.bodies.iter().enumerate().take(MAX_BODIES) {
            let (mut o, mut theta, mut r) = match body.parent {
                Some(p) => {
                    let (op, rp) = (self.origin[p], self.rot[p]);
                    let o = [
                        op[0] + rp[0] * body.pos[0] - rp[1] * body.pos[1],
                        op[1] + rp[1] * body.pos[0] + rp[0] * body.pos[1],
                    ];
                    let r = [rp[0] * body.rot[0] - rp[1] * body.rot[1], rp[1] * body.rot[0] + rp[0] * body.rot[1]];
                    (o, self.angle[p] + body.angle, r)
                }
                None => (body.pos.map(T::splat), T::splat(body.angle), body.rot.map(T::splat)),
            };
            for j in body.joints.clone() {
                let joint = &model.joints[j];
                let dq = qpos[j] - joint.qpos0;
                match joint.kind {
                    JointKind::Hinge { sign, anchor } => {
                        let a =
                            [o[0] + r[0] * anchor[0] - r[1] * anchor[1], o[1] + r[1] * anchor[0] + r[0] * anchor[1]];
                        theta += dq * sign;
                        let (s, c) = theta.sin_and_cos();
                        r = [c, s];
                        o = [a[0] - (c * anchor[0] - s * anchor[1]), a[1] - (s * anchor[0] + c * anchor[1])];
                        self.anchor[j] = a;
                    }
                    JointKind::Slide { axis } => {
                        let u = [r[0] * axis[0] - r[1] * axis[1], r[1] * axis[0] + r[0] * axis[1]];
                        o = [o[0] + u[0] * dq, o[1] + u[1] * dq];
                        self.cdof[j] = [T::splat(0.0), u[0], u[1]];
                    }
                }
            }
            self.origin[b] = o;
            self.angle[b] = theta;
            self.rot[b] = r;
            let com =
                [o[0] + r[0] * body.ipos[0] - r[1] * body.ipos[1], o[1] + r[1] * body.ipos[0] + r[0] * body.ipos[1]];
            self.com[b] = com;
            // Spatial quantities about the reference point, the first body's origin (known once
            // that body's joints are done; bodies come in tree order, so it is body 0).
            if b == 0 {
                self.reference = o;
            }
            let reference = self.reference;
            for j in body.joints.clone() {
                if let JointKind::Hinge { sign, .. } = model.joints[j].kind {
                    let a = [self.anchor[j][0] - reference[0], self.anchor[j][1] - reference[1]];
                    self.cdof[j] = [T::splat(sign), a[1] * sign, a[0] * -sign];
                }
            }
            let c = [com[0] - reference[0], com[1] - reference[1]];
            self.inertia[b] = Inertia::of_body(body.mass, c, body.izz);
        }
    }
}

impl PlanarData {
    /// The joint-space mass matrix by the composite-rigid-body algorithm, plus armature.
    #[inline(always)]
    pub fn crb(&mut self, model: &PlanarModel) {
        let (nv, nb) = (model.nv, model.bodies.len());
        const N: usize = MAX_DOF;
        self.composite[..nb].copy_from_slice(&self.inertia[..nb]);
        for b in (0..nb).rev() {
            if let Some(p) = model.bodies[b].parent {
                let child = self.composite[b];
                self.composite[p].add(&child);
            }
        }
        for j in 0..nv {
            let b = model.joint_body[j];
            let f = self.composite[b].apply(&self.cdof[j]);
            // j and the dofs that move it: earlier ones of its body, then its ancestors'
            // (MuJoCo's `dof_parentid` chain).
            let mut i = j;
            loop {
                let mij = dot(&self.cdof[i], &f);
                self.mass[i * N + j] = mij;
                self.mass[j * N + i] = mij;
                match model.dof_parent[i] {
                    Some(p) => i = p,
                    None => break,
                }
            }
            self.mass[j * N + j] += model.armature[j];
        }
    }

    /// Body velocities, the bias force `c(q, q̇)` (gravity included, as MuJoCo's `qfrc_bias`)
    /// and the fluid force, by one recursive Newton–Euler pass with `q̈ = 0`.
    #[inline(always)]
    pub fn rne(&mut self, model: &PlanarModel, qvel: &[f64]) {
        self.rne_with(model, qvel, model.any_fluid);
    }

    /// [`Self::rne`], with the fluid force subtracted only when `with_fluid`.
    #[inline(always)]
    fn rne_with(&mut self, model: &PlanarModel, qvel: &[f64], with_fluid: bool) {
        let gravity_acc: Motion = [0.0, -model.gravity[0], -model.gravity[1]];
        for (b, body) in model.bodies.iter().enumerate() {
            let (mut v, mut a) = match body.parent {
                Some(p) => (self.velocity[p], self.bias_acc[p]),
                None => ([0.0; 3], gravity_acc),
            };
            for j in body.joints.clone() {
                // MuJoCo's `cdof_dot`: the rate `V × S` of the dof's subspace.
                let sdot = cross_motion(&v, &self.cdof[j]);
                v = add_scaled(&v, qvel[j], &self.cdof[j]);
                a = add_scaled(&a, qvel[j], &sdot);
            }
            self.velocity[b] = v;
            self.bias_acc[b] = a;
            let inertia = &self.inertia[b];
            let momentum = inertia.apply(&v);
            let ia = inertia.apply(&a);
            let vxh = cross_force(&v, &momentum);
            self.force[b] = [ia[0] + vxh[0], ia[1] + vxh[1], ia[2] + vxh[2]];
        }
        if with_fluid {
            for b in 0..model.bodies.len() {
                let f = self.fluid_force(model, b);
                let total = &mut self.force[b];
                total[0] -= f[0];
                total[1] -= f[1];
                total[2] -= f[2];
            }
        }
        self.project_forces(model);
        for j in 0..model.nv {
            self.qfrc_fluid_minus_bias[j] = -self.qfrc_bias[j];
        }
    }

    /// [`Self::rne`] with the bias and the fluid force kept apart, as MuJoCo's `qfrc_bias` and
    /// `qfrc_fluid` (for comparisons; one more pass).
    pub fn rne_parts(&mut self, model: &PlanarModel, qvel: &[f64]) {
        self.rne_with(model, qvel, false);
        let bias = self.qfrc_bias;
        for b in 0..model.bodies.len() {
            self.force[b] = self.fluid_force(model, b);
        }
        self.project_forces(model);
        self.qfrc_fluid = self.qfrc_bias;
        self.qfrc_bias = bias;
        for j in 0..model.nv {
            self.qfrc_fluid_minus_bias[j] = self.qfrc_fluid[j] - self.qfrc_bias[j];
        }
    }

    /// `Σ_subtree f` projected on each dof: `τ_j = S_j · f_{b(j)}` after accumulating children.
    #[inline(always)]
    fn project_forces(&mut self, model: &PlanarModel) {
        for b in (0..model.bodies.len()).rev() {
            if let Some(p) = model.bodies[b].parent {
                let f = self.force[b];
                let fp = &mut self.force[p];
                fp[0] += f[0];
                fp[1] += f[1];
                fp[2] += f[2];
            }
        }
        for j in 0..model.nv {
            self.qfrc_bias[j] = dot(&self.cdof[j], &self.force[model.joint_body[j]]);
        }
    }

    /// All smooth forces, `qfrc_actuator + qfrc_passive − qfrc_bias` (after [`Self::rne`]).
    #[inline(always)]
    pub fn smooth_force(&mut self, model: &PlanarModel, qpos: &[f64], qvel: &[f64], ctrl: &[f64]) {
        let mut tau = [0.0; MAX_DOF];
        joint_forces(model, qpos, qvel, ctrl, &mut tau);
        for j in 0..model.nv {
            self.qfrc_smooth[j] = tau[j] + self.qfrc_fluid_minus_bias[j];
        }
    }

    /// `qacc_smooth = M⁻¹ qfrc_smooth` (after [`Self::crb`] and [`Self::smooth_force`]).
    #[inline(always)]
    pub fn smooth_acceleration(&mut self, model: &PlanarModel) {
        let nv = model.nv;
        for i in 0..nv {
            self.factor[i * MAX_DOF..i * MAX_DOF + nv].copy_from_slice(&self.mass[i * MAX_DOF..i * MAX_DOF + nv]);
        }
        ldl_factor(&mut self.factor, nv);
        self.qacc_smooth = self.qfrc_smooth;
        ldl_solve(&self.factor, nv, &mut self.qacc_smooth);
    }

    /// The mass matrix, `nv × nv` row-major, for tests and diagnostics.
    pub fn mass_matrix(&self) -> Vec<f64> {
        (0..self.nv).flat_map(|i| self.mass[i * MAX_DOF..i * MAX_DOF + self.nv].to_vec()).collect()
    }

    /// The bias force `c(q, q̇)` (MuJoCo's `qfrc_bias`), after [`Self::rne_parts`].
    pub fn bias(&self) -> &[f64] {
        &self.qfrc_bias[..self.nv]
    }

    /// The fluid force (MuJoCo's `qfrc_fluid`), after [`Self::rne_parts`].
    pub fn fluid(&self) -> &[f64] {
        &self.qfrc_fluid[..self.nv]
    }

    /// The acceleration of the last step (MuJoCo's `qacc`).
    pub fn qacc(&self) -> &[f64] {
        &self.qacc[..self.nv]
    }
}

impl<T: Real> PlanarData<T> {
    /// MuJoCo's inertia-box fluid force on body `b` (`mj_inertiaBoxFluidModel`) as a spatial
    /// force about the reference point: the body's velocity at its centre of mass in its inertial
    /// frame, viscous and quadratic terms per box axis, turned back to the world.
    #[inline(always)]
    pub(crate) fn fluid_force(&self, model: &PlanarModel, b: usize) -> Force<T> {
        let zero = T::splat(0.0);
        let Some(fluid) = &model.bodies[b].fluid else { return [zero; 3] };
        let v = &self.velocity[b];
        let c = [self.com[b][0] - self.reference[0], self.com[b][1] - self.reference[1]];
        let omega = v[0];
        let lin = [v[1] - omega * c[1], v[2] + omega * c[0]];
        let [cos, sin] = self.rot[b];
        // Body-frame velocity of the centre of mass, then per inertial axis k (frame F):
        // v_k = F[0][k] u₀ + F[1][k] u₁, ω_k = F[2][k] ω; force −β_l v_k − ½ρ b_i b_j |v_k| v_k,
        // torque −β_a ω_k − ρ b_k (b_i⁴ + b_j⁴) |ω_k| ω_k / 64; back through F and the heading.
        let u = [cos * lin[0] + sin * lin[1], -sin * lin[0] + cos * lin[1]];
        let mut w = [zero; 2];
        for axis in &fluid.linear[..fluid.n_linear] {
            let [f0, f1] = axis.frame;
            let vk = u[0] * f0 + u[1] * f1;
            let l = vk * axis.viscous - vk.magnitude() * axis.drag * vk;
            w[0] += l * f0;
            w[1] += l * f1;
        }
        let mut torque = zero;
        for axis in &fluid.angular[..fluid.n_angular] {
            let f2 = axis.frame[0];
            let wk = omega * f2;
            let a = wk * axis.viscous - wk.magnitude() * axis.drag * wk;
            torque += a * f2;
        }
        let force = [cos * w[0] - sin * w[1], sin * w[0] + cos * w[1]];
        [torque + c[0] * force[1] - c[1] * force[0], force[0], force[1]]
    }
}

/// Springs, dampers and motors in joint space (`qfrc_spring + qfrc_damper + qfrc_actuator`):
/// `−k (q − q_spring) − b q̇ + gear · clamp(gain · clamp(ctrl))`.
#[inline(always)]
pub(crate) fn joint_forces<T: Real>(model: &PlanarModel, qpos: &[T], qvel: &[T], ctrl: &[T], tau: &mut [T; MAX_DOF]) {
    for j in 0..model.nv {
        let mut passive = T::splat(0.0);
        if model.any_stiffness {
            let joint = &model.joints[j];
            passive += -(qpos[j] - joint.spring_ref) * joint.stiffness;
        }
        if model.any_damping {
            passive += -qvel[j] * model.damping[j];
        }
        tau[j] = passive;
    }
    for (a, act) in model.actuators.iter().enumerate() {
        let mut u = ctrl[a];
        if let Some([lo, hi]) = act.ctrl_range {
            u = u.clamped(lo, hi);
        }
        let mut force = u * act.gain;
        if let Some([lo, hi]) = act.force_range {
            force = force.clamped(lo, hi);
        }
        tau[act.dof] += force * act.gear;
    }
}

/// In-place `A = L D Lᵀ` of a symmetric positive definite `n × n` matrix (stride
/// `MAX_DOF`): unit `L` strictly below the diagonal, `1/D` on it.
#[inline(always)]
pub(crate) fn ldl_factor(a: &mut Matrix, n: usize) {
    const N: usize = MAX_DOF;
    let n = n.min(N);
    // Below the diagonal, rows not yet reached hold W = L·D; row j becomes L when reached.
    let (mut l, mut dinv) = ([0.0f64; MAX_DOF], [0.0f64; MAX_DOF]);
    for j in 0..n {
        let mut d = a[j * N + j];
        for k in 0..j {
            l[k] = a[j * N + k] * dinv[k];
            d -= a[j * N + k] * l[k];
        }
        for i in j + 1..n {
            let mut s = a[i * N + j];
            for k in 0..j {
                s -= a[i * N + k] * l[k];
            }
            a[i * N + j] = s;
        }
        dinv[j] = 1.0 / d;
        a[j * N + j] = dinv[j];
        a[j * N..j * N + j].copy_from_slice(&l[..j]);
    }
}

/// Column `k` of the inverse, `x = A⁻¹ e_k`, from the factor of [`ldl_factor`].
#[inline(always)]
pub(crate) fn ldl_column(f: &Matrix, n: usize, k: usize, x: &mut [f64; MAX_DOF]) {
    *x = [0.0; MAX_DOF];
    x[k] = 1.0;
    ldl_solve(f, n, x);
}

/// Solves `L D Lᵀ x = b` in place with the factor of [`ldl_factor`].
#[inline(always)]
pub(crate) fn ldl_solve(f: &Matrix, n: usize, x: &mut [f64; MAX_DOF]) {
    const N: usize = MAX_DOF;
    let n = n.min(N);
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= f[i * N + k] * x[k];
        }
        x[i] = s;
    }
    for i in 0..n {
        x[i] *= f[i * N + i];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= f[k * N + i] * x[k];
        }
        x[i] = s;
    }
}
