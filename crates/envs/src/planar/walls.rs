//! Which substeps may touch a wall: a conservative test on the declared capsule–box pairs.
//!
//! MuJoCo creates a contact for a pair only when the two geoms are closer than the pair's
//! margin. A capsule is its axis segment swollen by its radius, so if the segment misses the box
//! grown by `radius + margin + SAFETY` along each of its axes (a superset of the box's
//! neighbourhood of that radius), no contact can exist and the substep is smooth. Otherwise
//! MuJoCo's narrowphase looks at the pairs that pass ([`pairs_in_reach`]) and the contacts it
//! finds are solved here (`contacts.rs`); without a narrowphase the substep goes to MuJoCo.

use super::dynamics::PlanarData;
use super::model::{PlanarModel, WallCapsule, WallPair};

/// Extra clearance (length units) on top of the margin, far above rounding.
const SAFETY: f64 = 1e-6;

/// True when some declared pair may be in contact at the state of `data` (after kinematics).
///
/// Each capsule's axis segment is placed once, then held against each of its boxes: the
/// boxes' world-aligned bounds first, the slab test for those it may reach.
#[inline(always)]
pub(crate) fn may_touch(model: &PlanarModel, data: &PlanarData) -> bool {
    model.capsules.iter().any(|capsule| {
        let axis = Placed::new(capsule, model, data);
        capsule.pairs.iter().any(|pair| axis.may_touch(capsule, pair, model))
    })
}

/// The test of [`may_touch`] for every declared pair, each capsule placed once: `reach[k]`
/// for MuJoCo's pair `k`.
#[inline(always)]
pub(crate) fn pairs_in_reach(model: &PlanarModel, data: &PlanarData, reach: &mut Vec<bool>) {
    reach.clear();
    reach.resize(model.pair_order.len(), false);
    for capsule in &model.capsules {
        let axis = Placed::new(capsule, model, data);
        for pair in &capsule.pairs {
            reach[pair.pair] = axis.may_touch(capsule, pair, model);
        }
    }
}

/// A capsule's axis segment in the world, with its world-aligned bounds.
struct Placed {
    ends: [[f64; 3]; 2],
    low: [f64; 2],
    high: [f64; 2],
}

impl Placed {
    #[inline(always)]
    fn new(capsule: &WallCapsule, model: &PlanarModel, data: &PlanarData) -> Self {
        let b = capsule.body;
        let (o, [c, s]) = (data.origin[b], data.rot[b]);
        let z = model.bodies[b].z;
        let turn = |v: [f64; 3]| [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]];
        let center = turn(capsule.center);
        let center = [o[0] + center[0], o[1] + center[1], z + center[2]];
        let axis = turn(capsule.axis);
        let hl = capsule.half_length;
        let p0 = [center[0] - hl * axis[0], center[1] - hl * axis[1], center[2] - hl * axis[2]];
        let p1 = [center[0] + hl * axis[0], center[1] + hl * axis[1], center[2] + hl * axis[2]];
        Placed { ends: [p0, p1], low: [p0[0].min(p1[0]), p0[1].min(p1[1])], high: [p0[0].max(p1[0]), p0[1].max(p1[1])] }
    }

    /// The bounds first, then the slab test against the box grown by radius and margin.
    #[inline(always)]
    fn may_touch(&self, capsule: &WallCapsule, pair: &WallPair, model: &PlanarModel) -> bool {
        let grow = capsule.radius + pair.margin + SAFETY;
        let wall = &model.boxes[pair.wall];
        if self.high[0] + grow < wall.aabb[0]
            || self.low[0] - grow > wall.aabb[2]
            || self.high[1] + grow < wall.aabb[1]
            || self.low[1] - grow > wall.aabb[3]
        {
            return false;
        }
        let local = |p: [f64; 3]| {
            let d = [p[0] - wall.center[0], p[1] - wall.center[1], p[2] - wall.center[2]];
            let r = &wall.rot;
            [
                r[0] * d[0] + r[3] * d[1] + r[6] * d[2],
                r[1] * d[0] + r[4] * d[1] + r[7] * d[2],
                r[2] * d[0] + r[5] * d[1] + r[8] * d[2],
            ]
        };
        let [p0, p1] = self.ends;
        segment_hits_box(local(p0), local(p1), [wall.half[0] + grow, wall.half[1] + grow, wall.half[2] + grow])
    }
}

/// Slab test: does the segment `a → e` meet the box `|x_k| ≤ half_k`?
#[inline(always)]
fn segment_hits_box(a: [f64; 3], e: [f64; 3], half: [f64; 3]) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..3 {
        let d = e[k] - a[k];
        if d == 0.0 {
            if a[k].abs() > half[k] {
                return false;
            }
            continue;
        }
        let (mut lo, mut hi) = ((-half[k] - a[k]) / d, (half[k] - a[k]) / d);
        if lo > hi {
            std::mem::swap(&mut lo, &mut hi);
        }
        t0 = t0.max(lo);
        t1 = t1.min(hi);
        if t0 > t1 {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::segment_hits_box;

    #[test]
    fn the_slab_test_knows_near_misses() {
        let half = [1.0, 1.0, 1.0];
        assert!(segment_hits_box([-3.0, 0.0, 0.0], [3.0, 0.0, 0.0], half));
        assert!(!segment_hits_box([-3.0, 1.01, 0.0], [3.0, 1.01, 0.0], half));
        // Passes the corner diagonally outside: x + y = 2.1 never reaches (1, 1).
        assert!(!segment_hits_box([2.1, 0.0, 0.0], [0.0, 2.1, 0.0], half));
        assert!(segment_hits_box([1.9, 0.0, 0.0], [0.0, 1.9, 0.0], half));
        // Ends inside.
        assert!(segment_hits_box([0.5, 0.5, 0.5], [5.0, 5.0, 5.0], half));
    }
}
