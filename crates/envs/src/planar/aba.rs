//! The articulated-body algorithm (Featherstone, *Rigid Body Dynamics Algorithms*, ch. 7) in
//! the planar spatial algebra: `q̈ = M⁻¹ (τ − c(q, q̇) + fluid)` in three passes over the dofs,
//! without forming or factoring `M`.
//!
//! Each dof is a link of its own (the earlier dofs of a body are massless links; the body's
//! inertia sits on its last dof, and a body without dofs adds to the link that carries it), so
//! the chain of links is MuJoCo's `dof_parentid` chain. With `U = I^A S`, `D = Sᵀ U + armature`,
//! `u = τ − Sᵀ p^A`, the backward pass hands `I^A − U D⁻¹ Uᵀ` and `p^A + I^a c + U D⁻¹ u` to the
//! parent link; the forward pass gives `q̈ = D⁻¹ (u − Uᵀ a′)` with `a′ = a_parent + c`, where
//! `c = v_parent × S q̇` and the base accelerates at `−g`. The same factors then apply `M⁻¹` to
//! any other force ([`PlanarData::inverse_mass_column`]), as the joint-limit solve needs.
//!
//! When the first body carries the first three dofs (the robots' root slides and hinge: a
//! planar free joint), those three are one link with a 3×3 `S`, `U`, `D` (Featherstone's
//! multi-dof joint): `D⁻¹` by cofactors takes one division, where the three single-dof links
//! took three in a row, and `c` is the sum of the three links' terms.

use super::dynamics::PlanarData;
use super::model::{MAX_BODIES, MAX_DOF, PlanarModel};
use super::real::Real;
use super::spatial::{Force, Inertia, Motion, add_scaled, cross_force, cross_motion, dot};

/// A symmetric 3×3 matrix `[a00, a01, a02, a11, a12, a22]` (an articulated inertia).
pub(crate) type Sym3<T = f64> = [T; 6];

/// Dofs of a root block ([`PlanarModel`]'s `root_block`).
const ROOT_DOFS: usize = 3;

#[inline(always)]
fn sym_of<T: Real>(i: &Inertia<T>) -> Sym3<T> {
    let [hx, hy] = i.first_moment;
    [i.rot, -hy, hx, i.mass, T::splat(0.0), i.mass]
}

#[inline(always)]
fn sym_apply<T: Real>(a: &Sym3<T>, m: &Motion<T>) -> Force<T> {
    [
        a[0] * m[0] + a[1] * m[1] + a[2] * m[2],
        a[1] * m[0] + a[3] * m[1] + a[4] * m[2],
        a[2] * m[0] + a[4] * m[1] + a[5] * m[2],
    ]
}

#[inline(always)]
fn sym_add<T: Real>(a: &mut Sym3<T>, b: &Sym3<T>) {
    for k in 0..6 {
        a[k] += b[k];
    }
}

impl<T: Real> PlanarData<T> {
    /// `qacc_smooth = M⁻¹ (τ + fluid − bias)` for the joint forces `tau` (after
    /// [`PlanarData::kinematics`]); keeps the factors for [`PlanarData::inverse_mass_column`].
    #[inline(always)]
    pub(crate) fn aba(&mut self, model: &PlanarModel, qvel: &[T], tau: &[T; MAX_DOF]) {
        let zero = T::splat(0.0);
        let (nv, nb) = (model.nv.min(MAX_DOF), model.bodies.len().min(MAX_BODIES));
        // Velocities and the velocity-product accelerations c of each link, then each body's
        // inertia and velocity-product and fluid forces on the link that carries it. Bodies come
        // in tree order, so a body without joints adds to a link already cleared.
        for (b, body) in model.bodies.iter().enumerate().take(nb) {
            let mut v = match body.parent {
                Some(p) => self.velocity[p],
                None => [zero; 3],
            };
            for j in body.joints.clone() {
                let c = cross_motion(&v, &self.cdof[j]);
                self.link_c[j] = [c[0] * qvel[j], c[1] * qvel[j], c[2] * qvel[j]];
                v = add_scaled(&v, qvel[j], &self.cdof[j]);
                self.link_ia[j] = [zero; 6];
                self.link_p[j] = [zero; 3];
            }
            self.velocity[b] = v;
            let link = model.body_link[b];
            let inertia = self.inertia[b];
            let mut p = cross_force(&v, &inertia.apply(&v));
            if model.any_fluid {
                let f = self.fluid_force(model, b);
                p = [p[0] - f[0], p[1] - f[1], p[2] - f[2]];
            }
            sym_add(&mut self.link_ia[link], &sym_of(&inertia));
            let lp = &mut self.link_p[link];
            lp[0] += p[0];
            lp[1] += p[1];
            lp[2] += p[2];
        }
        // With a root block, the backward pass stops at the root body's three dofs.
        let first = if model.root_block { ROOT_DOFS } else { 0 };
        for j in (first..nv).rev() {
            let s = self.cdof[j];
            let ia = self.link_ia[j];
            let u_vec = sym_apply(&ia, &s);
            let dinv = T::splat(1.0) / (dot(&s, &u_vec) + model.armature[j]);
            let u = tau[j] - dot(&s, &self.link_p[j]);
            (self.link_u[j], self.link_dinv[j], self.link_tau[j]) = (u_vec, dinv, u);
            if let Some(parent) = model.dof_parent[j] {
                let [u0, u1, u2] = u_vec;
                let ia_a = [
                    ia[0] - u0 * u0 * dinv,
                    ia[1] - u0 * u1 * dinv,
                    ia[2] - u0 * u2 * dinv,
                    ia[3] - u1 * u1 * dinv,
                    ia[4] - u1 * u2 * dinv,
                    ia[5] - u2 * u2 * dinv,
                ];
                let iac = sym_apply(&ia_a, &self.link_c[j]);
                let k = u * dinv;
                let p = self.link_p[j];
                let pa = [p[0] + iac[0] + u0 * k, p[1] + iac[1] + u1 * k, p[2] + iac[2] + u2 * k];
                sym_add(&mut self.link_ia[parent], &ia_a);
                let lp = &mut self.link_p[parent];
                lp[0] += pa[0];
                lp[1] += pa[1];
                lp[2] += pa[2];
            }
        }
        let base: Motion<T> = [zero, T::splat(-model.gravity[0]), T::splat(-model.gravity[1])];
        if model.root_block {
            self.root_factor(model, tau);
            // a′ = base + c₀ + c₁ + c₂, then D q̈ = u − Uᵀ a′ and a = a′ + S q̈ for the root.
            let c = [self.link_c[0], self.link_c[1], self.link_c[2]];
            let a = [
                base[0] + c[0][0] + c[1][0] + c[2][0],
                base[1] + c[0][1] + c[1][1] + c[2][1],
                base[2] + c[0][2] + c[1][2] + c[2][2],
            ];
            let (t, u) = (self.root_tau, self.root_u);
            let r = [t[0] - dot(&u[0], &a), t[1] - dot(&u[1], &a), t[2] - dot(&u[2], &a)];
            let qacc = sym_apply(&self.root_dinv, &r);
            self.qacc_smooth[..ROOT_DOFS].copy_from_slice(&qacc);
            self.link_a[ROOT_DOFS - 1] = self.root_motion(&a, &qacc);
        }
        for j in first..nv {
            let before = match model.dof_parent[j] {
                Some(p) => self.link_a[p],
                None => base,
            };
            let c = self.link_c[j];
            let a = [before[0] + c[0], before[1] + c[1], before[2] + c[2]];
            let qacc = self.link_dinv[j] * (self.link_tau[j] - dot(&self.link_u[j], &a));
            self.qacc_smooth[j] = qacc;
            self.link_a[j] = add_scaled(&a, qacc, &self.cdof[j]);
        }
    }

    /// The root block's factors from the root body's articulated inertia and bias force:
    /// `U_l = I^A S_l`, `D⁻¹` of `D = Sᵀ I^A S + diag(armature)` (by cofactors: one division
    /// where the chain of single dofs waits on three), and `u = τ − Sᵀ p^A`.
    #[inline(always)]
    fn root_factor(&mut self, model: &PlanarModel, tau: &[T; MAX_DOF]) {
        let (ia, pa) = (self.link_ia[ROOT_DOFS - 1], self.link_p[ROOT_DOFS - 1]);
        let s = [self.cdof[0], self.cdof[1], self.cdof[2]];
        let u = [sym_apply(&ia, &s[0]), sym_apply(&ia, &s[1]), sym_apply(&ia, &s[2])];
        let d = |l: usize, m: usize| dot(&s[l], &u[m]);
        let [a, b, c] = [d(0, 0) + model.armature[0], d(0, 1), d(0, 2)];
        let [e, f, g] = [d(1, 1) + model.armature[1], d(1, 2), d(2, 2) + model.armature[2]];
        let cof = [e * g - f * f, c * f - b * g, b * f - c * e, a * g - c * c, b * c - a * f, a * e - b * b];
        let inv_det = T::splat(1.0) / (a * cof[0] + b * cof[1] + c * cof[2]);
        self.root_dinv = [
            cof[0] * inv_det,
            cof[1] * inv_det,
            cof[2] * inv_det,
            cof[3] * inv_det,
            cof[4] * inv_det,
            cof[5] * inv_det,
        ];
        self.root_u = u;
        self.root_tau = [tau[0] - dot(&s[0], &pa), tau[1] - dot(&s[1], &pa), tau[2] - dot(&s[2], &pa)];
    }

    /// `a + Σ_l S_l x_l` over the root block's dofs.
    #[inline(always)]
    fn root_motion(&self, a: &Motion<T>, x: &[T; 3]) -> Motion<T> {
        let a = add_scaled(a, x[0], &self.cdof[0]);
        let a = add_scaled(&a, x[1], &self.cdof[1]);
        add_scaled(&a, x[2], &self.cdof[2])
    }
}

impl PlanarData {
    /// Column `k` of `M⁻¹` (the acceleration a unit force on dof `k` gives, with no velocity
    /// terms and no gravity) from the factors of the last [`Self::aba`]: the backward pass runs
    /// only up `k`'s chain of ancestors, where the force is felt.
    #[inline(always)]
    pub fn inverse_mass_column(&self, model: &PlanarModel, k: usize, x: &mut [f64; MAX_DOF]) {
        let nv = model.nv.min(MAX_DOF);
        let first = if model.root_block { ROOT_DOFS } else { 0 };
        let mut u = [0.0f64; MAX_DOF];
        // p of the link being visited, handed down the chain.
        let mut p = [0.0f64; 3];
        let mut j = Some(k);
        // Whether the force reaches the root block (`k`'s chain runs through it).
        let mut at_root = false;
        while let Some(i) = j {
            if i < first {
                at_root = true;
                break;
            }
            let ui = if i == k { 1.0 } else { -dot(&self.cdof[i], &p) };
            u[i] = ui;
            let (uv, c) = (self.link_u[i], ui * self.link_dinv[i]);
            p = [p[0] + uv[0] * c, p[1] + uv[1] * c, p[2] + uv[2] * c];
            j = model.dof_parent[i];
        }
        let mut a = [[0.0f64; 3]; MAX_DOF];
        if model.root_block {
            let mut r = [0.0; ROOT_DOFS];
            if k < ROOT_DOFS {
                r[k] = 1.0;
            } else if at_root {
                r = [-dot(&self.cdof[0], &p), -dot(&self.cdof[1], &p), -dot(&self.cdof[2], &p)];
            }
            let root = sym_apply(&self.root_dinv, &r);
            x[..ROOT_DOFS].copy_from_slice(&root);
            a[ROOT_DOFS - 1] = self.root_motion(&[0.0; 3], &root);
        }
        for i in first..nv {
            let before = match model.dof_parent[i] {
                Some(q) => a[q],
                None => [0.0; 3],
            };
            x[i] = self.link_dinv[i] * (u[i] - dot(&self.link_u[i], &before));
            a[i] = add_scaled(&before, x[i], &self.cdof[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Robot;
    use crate::planar::dynamics::{ldl_column, ldl_factor};
    use mujoco_rs::prelude::MjModel;
    use snn4hrl_core::Rng;

    /// Two Swimmers side by side: two kinematic trees, the first with a root block.
    fn two_swimmers() -> MjModel {
        let xml = Robot::Swimmer.mjcf().replace("<!--TASK_CONTACT-->", "");
        let (start, end) = (xml.find("<body name=\"torso\"").unwrap(), xml.find("<!--TASK_WORLDBODY-->").unwrap());
        let second = xml[start..end]
            .replace("name=\"", "name=\"b_")
            .replace("<body name=\"b_torso\" pos=\"0 0 0\"", "<body name=\"b_torso\" pos=\"0 3 0\"");
        MjModel::from_xml_string(&xml.replace("<!--TASK_WORLDBODY-->", &second)).unwrap()
    }

    #[test]
    fn columns_of_the_inverse_mass_are_those_of_the_mass_matrix() {
        let models = [
            Robot::Swimmer.model().unwrap().as_ref().clone(),
            Robot::Snake.model().unwrap().as_ref().clone(),
            two_swimmers(),
        ];
        let mut rng = Rng::new(3);
        for (m, mj) in models.iter().enumerate() {
            let model = PlanarModel::from_mujoco(mj).unwrap();
            assert!(model.root_block, "model {m}");
            let nv = model.nv;
            let mut data = PlanarData::new(&model);
            for _ in 0..50 {
                let qpos: Vec<f64> = (0..nv).map(|_| rng.uniform_range(-3.0, 3.0)).collect();
                let qvel: Vec<f64> = (0..nv).map(|_| rng.normal()).collect();
                data.kinematics(&model, &qpos);
                data.crb(&model);
                data.aba(&model, &qvel, &[0.0; MAX_DOF]);
                let mut factor = data.mass;
                ldl_factor(&mut factor, nv);
                for k in 0..nv {
                    let (mut x, mut want) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
                    ldl_column(&factor, nv, k, &mut want);
                    data.inverse_mass_column(&model, k, &mut x);
                    let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                    for i in 0..nv {
                        assert!((x[i] - want[i]).abs() <= 1e-11 * scale, "model {m}, column {k}: {x:?} vs {want:?}");
                    }
                }
            }
        }
    }
}
