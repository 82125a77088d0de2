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

use super::dynamics::PlanarData;
use super::model::{MAX_BODIES, MAX_DOF, PlanarModel};
use super::spatial::{Force, Inertia, Motion, add_scaled, cross_force, cross_motion, dot};

/// A symmetric 3×3 matrix `[a00, a01, a02, a11, a12, a22]` (an articulated inertia).
pub(crate) type Sym3 = [f64; 6];

#[inline]
fn sym_of(i: &Inertia) -> Sym3 {
    let [hx, hy] = i.first_moment;
    [i.rot, -hy, hx, i.mass, 0.0, i.mass]
}

#[inline]
fn sym_apply(a: &Sym3, m: &Motion) -> Force {
    [
        a[0] * m[0] + a[1] * m[1] + a[2] * m[2],
        a[1] * m[0] + a[3] * m[1] + a[4] * m[2],
        a[2] * m[0] + a[4] * m[1] + a[5] * m[2],
    ]
}

#[inline]
fn sym_add(a: &mut Sym3, b: &Sym3) {
    for k in 0..6 {
        a[k] += b[k];
    }
}

impl PlanarData {
    /// `qacc_smooth = M⁻¹ (τ + fluid − bias)` for the joint forces `tau` (after
    /// [`PlanarData::kinematics`]); keeps the factors for [`Self::inverse_mass_column`].
    pub fn aba(&mut self, model: &PlanarModel, qvel: &[f64], tau: &[f64; MAX_DOF]) {
        let (nv, nb) = (model.nv.min(MAX_DOF), model.bodies.len().min(MAX_BODIES));
        // Velocities and the velocity-product accelerations c of each link, then each body's
        // inertia and velocity-product and fluid forces on the link that carries it. Bodies come
        // in tree order, so a body without joints adds to a link already cleared.
        for (b, body) in model.bodies.iter().enumerate().take(nb) {
            let mut v = match body.parent {
                Some(p) => self.velocity[p],
                None => [0.0; 3],
            };
            for j in body.joints.clone() {
                self.link_c[j] = cross_motion(&v, &self.cdof[j]).map(|x| x * qvel[j]);
                v = add_scaled(&v, qvel[j], &self.cdof[j]);
                self.link_ia[j] = [0.0; 6];
                self.link_p[j] = [0.0; 3];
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
        for j in (0..nv).rev() {
            let s = self.cdof[j];
            let ia = self.link_ia[j];
            let u_vec = sym_apply(&ia, &s);
            let dinv = 1.0 / (dot(&s, &u_vec) + model.armature[j]);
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
        let base: Motion = [0.0, -model.gravity[0], -model.gravity[1]];
        for j in 0..nv {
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

    /// Column `k` of `M⁻¹` (the acceleration a unit force on dof `k` gives, with no velocity
    /// terms and no gravity) from the factors of the last [`Self::aba`]: the backward pass runs
    /// only up `k`'s chain of ancestors, where the force is felt.
    pub fn inverse_mass_column(&self, model: &PlanarModel, k: usize, x: &mut [f64; MAX_DOF]) {
        let nv = model.nv.min(MAX_DOF);
        let mut u = [0.0f64; MAX_DOF];
        // p of the link being visited, handed down the chain.
        let mut p = [0.0f64; 3];
        let mut j = Some(k);
        while let Some(i) = j {
            let ui = if i == k { 1.0 } else { -dot(&self.cdof[i], &p) };
            u[i] = ui;
            let (uv, c) = (self.link_u[i], ui * self.link_dinv[i]);
            p = [p[0] + uv[0] * c, p[1] + uv[1] * c, p[2] + uv[2] * c];
            j = model.dof_parent[i];
        }
        let mut a = [[0.0f64; 3]; MAX_DOF];
        for i in 0..nv {
            let before = match model.dof_parent[i] {
                Some(q) => a[q],
                None => [0.0; 3],
            };
            x[i] = self.link_dinv[i] * (u[i] - dot(&self.link_u[i], &before));
            a[i] = add_scaled(&before, x[i], &self.cdof[i]);
        }
    }
}
