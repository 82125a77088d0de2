//! Which substeps may touch a wall: a conservative test on the declared capsule–box pairs.
//!
//! MuJoCo creates a contact for a pair only when the two geoms are closer than the pair's
//! margin. A capsule is its axis segment swollen by its radius, so if the segment misses the box
//! grown by `radius + margin + SAFETY` along each of its axes (a superset of the box's
//! neighbourhood of that radius), no contact can exist and the substep is smooth. Otherwise
//! MuJoCo's narrowphase looks at the pairs that pass ([`WallReach::pair`]) and the contacts it
//! finds are solved here (`contacts.rs`); without a narrowphase the substep goes to MuJoCo.

use super::dynamics::PlanarData;
use super::model::{PlanarModel, WallCapsule, WallPair};
use super::real::Real;
use super::simd::Lanes;

/// Extra clearance (length units) on top of the margin, far above rounding.
const SAFETY: f64 = 1e-6;

/// The wall test of one solver, with its scratch: the capsules placed at the last state tested
/// and, when that state was near a wall, which declared pairs may touch.
#[derive(Clone, Debug)]
pub(crate) struct WallReach {
    /// The largest growth any pair's test gives a capsule: `radius + margin + SAFETY`, the same
    /// sum [`Placed::may_touch`] takes (so no pair's is above it).
    reach: f64,
    placed: Vec<Placed>,
    /// By MuJoCo's pair index; valid after a [`Self::test`] that returned true.
    pairs: Vec<bool>,
}

impl WallReach {
    pub(crate) fn new(model: &PlanarModel) -> Self {
        let grows = model.capsules.iter().flat_map(|c| c.pairs.iter().map(move |p| c.radius + p.margin + SAFETY));
        WallReach { reach: grows.fold(0.0, f64::max), placed: Vec::new(), pairs: Vec::new() }
    }

    /// True when some declared pair may be in contact at the state of `data` (after kinematics);
    /// then [`Self::pair`] tells which.
    ///
    /// Each capsule's axis segment is placed once. First the bounds of all of them together,
    /// grown by the largest reach, are held against every box's bounds: away from the walls
    /// (most substeps) that settles it. Each pair's bounds test is implied by this one (a
    /// capsule's bounds lie inside the union, its growth is at most the reach, and rounding is
    /// monotone), so the answer is the per-pair one: near a wall, each capsule's segment is held
    /// against each of its boxes, the bounds first, the slab test for those it may reach.
    #[inline(always)]
    pub(crate) fn test(&mut self, model: &PlanarModel, data: &PlanarData) -> bool {
        self.placed.clear();
        let (mut low, mut high) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for capsule in &model.capsules {
            let axis = Placed::new(capsule, model, data);
            grow_bounds(&mut low, &mut high, &axis.low, &axis.high);
            self.placed.push(axis);
        }
        if !self.near_some_box(model, low, high) {
            return false;
        }
        self.pairs.clear();
        self.pairs.resize(model.pair_order.len(), false);
        let mut any = false;
        for (capsule, axis) in model.capsules.iter().zip(&self.placed) {
            for pair in &capsule.pairs {
                let touch = axis.may_touch(capsule, pair, model);
                self.pairs[pair.pair] = touch;
                any |= touch;
            }
        }
        any
    }

    /// [`Self::test`] in every lane: whether some declared pair may touch at the lane's state.
    /// The capsules are placed by the same operations in every lane, so each lane's answer is
    /// the one `test` gives on that state alone. The robot-wide bounds settle most lanes; a lane
    /// they leave near a wall has its capsules held against their boxes one by one.
    #[inline(always)]
    pub(crate) fn touch_in_lanes<const W: usize>(&self, model: &PlanarModel, data: &PlanarData<Lanes<W>>) -> [bool; W] {
        let (mut low, mut high) = ([Lanes::splat(f64::INFINITY); 2], [Lanes::splat(f64::NEG_INFINITY); 2]);
        for capsule in &model.capsules {
            let (_, l, h) = place(capsule, model, data);
            grow_bounds(&mut low, &mut high, &l, &h);
        }
        let near = self.near_some_box_in_lanes(model, low, high);
        if !near.contains(&true) {
            return near;
        }
        let mut touch = [false; W];
        for capsule in &model.capsules {
            let (ends, low, high) = place(capsule, model, data);
            for l in 0..W {
                if !near[l] || touch[l] {
                    continue;
                }
                let axis = Placed {
                    ends: ends.map(|p| p.map(|x| x.lane(l))),
                    low: low.map(|x| x.lane(l)),
                    high: high.map(|x| x.lane(l)),
                };
                touch[l] = capsule.pairs.iter().any(|pair| axis.may_touch(capsule, pair, model));
            }
        }
        touch
    }

    /// Whether bounds `low`–`high`, grown by the reach, meet some box's bounds.
    #[inline(always)]
    fn near_some_box(&self, model: &PlanarModel, low: [f64; 2], high: [f64; 2]) -> bool {
        let [near] = self.near_some_box_in_lanes::<1>(model, low.map(|x| Lanes([x])), high.map(|x| Lanes([x])));
        near
    }

    /// [`Self::near_some_box`] in every lane at once, each box held against all the lanes
    /// together.
    #[inline(always)]
    fn near_some_box_in_lanes<const W: usize>(
        &self,
        model: &PlanarModel,
        low: [Lanes<W>; 2],
        high: [Lanes<W>; 2],
    ) -> [bool; W] {
        let reach = self.reach;
        let (right, top) = (high[0].0.map(|x| x + reach), high[1].0.map(|x| x + reach));
        let (left, bottom) = (low[0].0.map(|x| x - reach), low[1].0.map(|x| x - reach));
        let mut near = [false; W];
        for wall in &model.boxes {
            for l in 0..W {
                near[l] |= !((right[l] < wall.aabb[0])
                    | (left[l] > wall.aabb[2])
                    | (top[l] < wall.aabb[1])
                    | (bottom[l] > wall.aabb[3]));
            }
        }
        near
    }

    /// Whether MuJoCo's pair `k` may touch, at the state of the last [`Self::test`] that returned
    /// true.
    #[inline(always)]
    pub(crate) fn pair(&self, k: usize) -> bool {
        self.pairs[k]
    }
}

/// A capsule's axis segment in the world, with its world-aligned bounds.
#[derive(Clone, Copy, Debug)]
struct Placed {
    ends: [[f64; 3]; 2],
    low: [f64; 2],
    high: [f64; 2],
}

impl Placed {
    #[inline(always)]
    fn new(capsule: &WallCapsule, model: &PlanarModel, data: &PlanarData) -> Self {
        let (ends, low, high) = place(capsule, model, data);
        Placed { ends, low, high }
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

/// A capsule's axis segment at the state of `data` (any number type): its ends and its
/// world-aligned bounds. (Constants on the right of a product or a sum: the same operation, bit
/// for bit.)
#[inline(always)]
fn place<T: Real>(capsule: &WallCapsule, model: &PlanarModel, data: &PlanarData<T>) -> ([[T; 3]; 2], [T; 2], [T; 2]) {
    let b = capsule.body;
    let (o, [c, s]) = (data.origin[b], data.rot[b]);
    let z = model.bodies[b].z;
    let turn = |v: [f64; 3]| [c * v[0] - s * v[1], s * v[0] + c * v[1], T::splat(v[2])];
    let center = turn(capsule.center);
    let center = [o[0] + center[0], o[1] + center[1], center[2] + z];
    let axis = turn(capsule.axis);
    let hl = capsule.half_length;
    let p0 = [center[0] - axis[0] * hl, center[1] - axis[1] * hl, center[2] - axis[2] * hl];
    let p1 = [center[0] + axis[0] * hl, center[1] + axis[1] * hl, center[2] + axis[2] * hl];
    ([p0, p1], [p0[0].minimum(p1[0]), p0[1].minimum(p1[1])], [p0[0].maximum(p1[0]), p0[1].maximum(p1[1])])
}

/// Widens `low`–`high` to cover `l`–`h`.
#[inline(always)]
fn grow_bounds<T: Real>(low: &mut [T; 2], high: &mut [T; 2], l: &[T; 2], h: &[T; 2]) {
    *low = [low[0].minimum(l[0]), low[1].minimum(l[1])];
    *high = [high[0].maximum(h[0]), high[1].maximum(h[1])];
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
    use super::{Placed, WallReach, segment_hits_box};
    use crate::planar::{Lanes, MAX_DOF, PlanarData, PlanarModel, put};
    use crate::{MazeConfig, MazeId, Robot, TaskConfig};
    use snn4hrl_core::Rng;

    #[test]
    fn the_robot_wide_bounds_decide_as_the_pairs_do() {
        // Poses all over each maze: near walls, grazing them, inside them and in the open. The
        // answer with the robot-wide bounds first must be the pair-by-pair one, pair for pair,
        // and in lanes the one of each lane's pose alone.
        for robot in [Robot::Swimmer, Robot::Snake] {
            for maze in [MazeId::Maze0, MazeId::Maze3] {
                let config = MazeConfig::paper(robot, maze);
                let planar = PlanarModel::from_mujoco(&TaskConfig::Maze(config).model().unwrap()).unwrap();
                let (mut data, mut walls) = (PlanarData::new(&planar), WallReach::new(&planar));
                let (mut near, mut far) = (0, 0);
                let mut rng = Rng::new(9);
                let spread = 3.0 * config.cell_size;
                let (mut lane_qpos, mut lane_data) = ([Lanes::<4>::default(); MAX_DOF], PlanarData::zeroed(&planar));
                for k in 0..4000 {
                    let mut qpos = vec![rng.uniform_range(-spread, spread), rng.uniform_range(-spread, spread)];
                    qpos.extend((2..planar.nv()).map(|_| rng.uniform_range(-3.2, 3.2)));
                    data.kinematics(&planar, &qpos);
                    let mut by_pairs = vec![false; planar.pair_order.len()];
                    for capsule in &planar.capsules {
                        let axis = Placed::new(capsule, &planar, &data);
                        for pair in &capsule.pairs {
                            by_pairs[pair.pair] = axis.may_touch(capsule, pair, &planar);
                        }
                    }
                    let any = by_pairs.iter().any(|&p| p);
                    assert_eq!(walls.test(&planar, &data), any, "{robot:?} {maze:?} at {qpos:?}");
                    // The same pose in lane `k % 4` of four, beside the poses before it.
                    put(&mut lane_qpos, &qpos, k % 4);
                    lane_data.kinematics(&planar, &lane_qpos);
                    assert_eq!(walls.touch_in_lanes(&planar, &lane_data)[k % 4], any, "in lanes, at {qpos:?}");
                    if any {
                        let pairs: Vec<bool> = (0..by_pairs.len()).map(|k| walls.pair(k)).collect();
                        assert_eq!(pairs, by_pairs, "{robot:?} {maze:?} at {qpos:?}");
                    }
                    (near, far) = if any { (near + 1, far) } else { (near, far + 1) };
                }
                assert!(near > 400 && far > 400, "{robot:?} {maze:?}: {near} near a wall, {far} not");
            }
        }
    }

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
