//! Planar spatial algebra: rigid motion in the xy-plane as 3-vectors, written in world
//! coordinates at the world origin (Featherstone, *Rigid Body Dynamics Algorithms*, ch. 2, in
//! its planar form).
//!
//! * A motion `m = (ω, v₀ₓ, v₀ᵧ)`: angular velocity about +z and the velocity of the body-fixed
//!   point that is at the origin, `v₀ = v_p − ω ẑ × p` for any point `p` of the body.
//! * A force `f = (τ, fₓ, fᵧ)`: the moment about the origin and the force.
//! * The power is the dot product `m · f`.
//!
//! Everything is generic over the number type ([`Real`]): `f64` for one state, lanes for several.

use super::real::Real;

/// A planar motion vector `(ω, v₀ₓ, v₀ᵧ)`.
pub type Motion<T = f64> = [T; 3];
/// A planar force vector `(τ, fₓ, fᵧ)` (moment about the origin).
pub type Force<T = f64> = [T; 3];

/// `a · b`.
#[inline(always)]
pub(crate) fn dot<T: Real>(a: &[T; 3], b: &[T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a + s·b`.
#[inline(always)]
pub(crate) fn add_scaled<T: Real>(a: &[T; 3], s: T, b: &[T; 3]) -> [T; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// The motion cross product `m × n`, the rate of change of `n` carried by a body moving with
/// `m`. With `ẑ × ẑ = 0`: `(0, −ω_m n_vy + ω_n m_vy, ω_m n_vx − ω_n m_vx)`.
#[inline(always)]
pub(crate) fn cross_motion<T: Real>(m: &Motion<T>, n: &Motion<T>) -> Motion<T> {
    [T::splat(0.0), -m[0] * n[2] + n[0] * m[2], m[0] * n[1] - n[0] * m[1]]
}

/// The force cross product `m ×* f`: `(v_x f_y − v_y f_x, −ω f_y, ω f_x)`.
#[inline(always)]
pub(crate) fn cross_force<T: Real>(m: &Motion<T>, f: &Force<T>) -> Force<T> {
    [m[1] * f[2] - m[2] * f[1], -m[0] * f[2], m[0] * f[1]]
}

/// A planar spatial inertia at the world origin, a symmetric 3×3 matrix:
///
/// ```text
/// ⎡ I_c + m|c|²   −m c_y   m c_x ⎤
/// ⎢ −m c_y          m        0   ⎥
/// ⎣ m c_x           0        m   ⎦
/// ```
///
/// for mass `m`, centre of mass `c` and moment of inertia `I_c` about the z axis through `c`.
/// Composite inertias are sums of these, so `mass` and `first_moment` are kept as sums too.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inertia<T = f64> {
    /// Moment about the z axis through the origin, `I_c + m|c|²`.
    pub rot: T,
    /// First moment of mass `m c`.
    pub first_moment: [T; 2],
    /// Mass.
    pub mass: T,
}

impl<T: Real> Inertia<T> {
    /// The inertia of a body of `mass` with its centre at `com` and moment `izz` about it.
    #[inline(always)]
    pub(crate) fn of_body(mass: f64, com: [T; 2], izz: f64) -> Self {
        // Constants on the right of a product or a sum: the same operation, bit for bit.
        Inertia {
            rot: (com[0] * com[0] + com[1] * com[1]) * mass + izz,
            first_moment: [com[0] * mass, com[1] * mass],
            mass: T::splat(mass),
        }
    }

    /// `self + other` (composite bodies).
    #[inline(always)]
    pub(crate) fn add(&mut self, other: &Inertia<T>) {
        self.rot += other.rot;
        self.first_moment[0] += other.first_moment[0];
        self.first_moment[1] += other.first_moment[1];
        self.mass += other.mass;
    }

    /// The momentum `I m` of a motion.
    #[inline(always)]
    pub(crate) fn apply(&self, m: &Motion<T>) -> Force<T> {
        let [hx, hy] = self.first_moment;
        [self.rot * m[0] - hy * m[1] + hx * m[2], -hy * m[0] + self.mass * m[1], hx * m[0] + self.mass * m[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inertia_gives_the_kinetic_energy_of_a_point_mass() {
        // A point mass 2 at c = (1, 0) turning at ω = 3 about the origin moves at 3 along +y:
        // T = ½·2·3² = 9, and ½ mᵀ I m must agree.
        let i = Inertia::of_body(2.0, [1.0, 0.0], 0.0);
        let m = [3.0, 0.0, 0.0];
        assert_eq!(0.5 * dot(&m, &i.apply(&m)), 9.0);
    }

    #[test]
    fn cross_products_are_dual() {
        // (m × n) · f = −n · (m ×* f) for all m, n, f.
        let (m, n, f) = ([0.3, -1.2, 0.7], [-0.4, 2.0, 0.5], [1.1, -0.3, 0.9]);
        let lhs = dot(&cross_motion(&m, &n), &f);
        let rhs = -dot(&n, &cross_force(&m, &f));
        assert!((lhs - rhs).abs() < 1e-15, "{lhs} vs {rhs}");
        assert_eq!(cross_motion(&m, &m), [0.0; 3]);
    }
}
