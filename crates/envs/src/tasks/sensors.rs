//! The LIDAR-like sensors of the downstream tasks (SPEC §6.1, §6.2).
//!
//! **Maze rays**: `n` rays over `span` around the heading `ori`, ray `k` at angle
//! `ori − span/2 + k·span/(n − 1)`. For each ray, the nearest wall and the nearest goal cell hit
//! within `range` give intensities `(range − d)/range`; then the weaker of the two readings of
//! the ray is zeroed (ties keep the wall). Exact ray–rectangle intersection (slab method), each
//! ray against four rectangles at a time in the vector lanes ([`RectColumns`]), with the numbers
//! of one rectangle after the other.
//!
//! **Gather bins**: `n` bins over `span` around `ori`; an object at distance `d < range` and
//! bearing `β` (relative to `ori`, wrapped to `(−π, π]`) with `|β| ≤ span/2` falls in bin
//! `⌊(β + span/2)/(span/n)⌋` (clamped to the last bin) with intensity `1 − d/range`; a bin shows
//! its nearest object (rllab writes them farthest first, so a nearer one overwrites).

use std::f64::consts::PI;

use crate::tasks::maze_layout::Rect;

/// Distance along the ray from `p` in direction `(cos θ, sin θ)` to `rect`, if it is hit.
/// A ray starting inside the rectangle hits it at distance 0.
pub fn ray_rect_distance(p: [f64; 2], theta: f64, rect: &Rect) -> Option<f64> {
    ray_rect_distance_along(p, [theta.cos(), theta.sin()], rect)
}

/// [`ray_rect_distance`] with the ray's direction `(cos θ, sin θ)` already taken.
fn ray_rect_distance_along(p: [f64; 2], dir: [f64; 2], rect: &Rect) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for (axis, (lo, hi)) in [(rect.x0, rect.x1), (rect.y0, rect.y1)].into_iter().enumerate() {
        if dir[axis].abs() < 1e-12 {
            if p[axis] < lo || p[axis] > hi {
                return None;
            }
        } else {
            let (a, b) = ((lo - p[axis]) / dir[axis], (hi - p[axis]) / dir[axis]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
            if t0 > t1 {
                return None;
            }
        }
    }
    Some(t0)
}

/// Rectangles held by coordinate for the maze rays: the `x0`, `x1`, `y0` and `y1` of
/// [`LANES`] rectangles side by side, then the rectangles that do not fill a group.
#[derive(Clone, Debug, PartialEq)]
pub struct RectColumns {
    all: Vec<Rect>,
    groups: Vec<[[f64; LANES]; 4]>,
    tail: Vec<Rect>,
    /// Whether the CPU runs AVX2 code.
    avx2: bool,
}

/// Rectangles a ray meets at once.
const LANES: usize = 4;

impl RectColumns {
    /// `rects` by coordinate.
    pub fn new(rects: &[Rect]) -> RectColumns {
        let chunks = rects.chunks_exact(LANES);
        let tail = chunks.remainder().to_vec();
        let groups = chunks
            .map(|c| {
                let column = |f: fn(&Rect) -> f64| std::array::from_fn(|l| f(&c[l]));
                [column(|r| r.x0), column(|r| r.x1), column(|r| r.y0), column(|r| r.y1)]
            })
            .collect();
        #[cfg(target_arch = "x86_64")]
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        RectColumns { all: rects.to_vec(), groups, tail, avx2 }
    }
}

/// Wall and goal readings of the maze rays, written into `walls` and `goals` (length `n`).
#[allow(clippy::too_many_arguments)]
pub fn maze_readings(
    p: [f64; 2],
    ori: f64,
    wall_rects: &RectColumns,
    goal_rects: &RectColumns,
    span: f64,
    range: f64,
    walls: &mut [f64],
    goals: &mut [f64],
) {
    let n = walls.len();
    let intensity = |rects: &RectColumns, dir: [f64; 2]| -> f64 {
        let d = nearest_hit(p, dir, rects);
        if d < range { (range - d) / range } else { 0.0 }
    };
    for k in 0..n {
        let theta = if n > 1 { ori - span / 2.0 + k as f64 * span / (n - 1) as f64 } else { ori };
        let dir = [theta.cos(), theta.sin()];
        let (w, g) = (intensity(wall_rects, dir), intensity(goal_rects, dir));
        if w >= g {
            walls[k] = w;
            goals[k] = 0.0;
        } else {
            walls[k] = 0.0;
            goals[k] = g;
        }
    }
}

/// The distance along the ray from `p` in direction `dir` to the nearest rectangle of `rects`
/// it hits (infinity for none), as [`ray_rect_distance_along`] gives it for each rectangle. A
/// ray along an axis takes that function; any other, [`hit_distance`] over the rectangles in
/// groups, compiled with AVX2 where the CPU has it.
#[allow(unsafe_code)]
fn nearest_hit(p: [f64; 2], dir: [f64; 2], rects: &RectColumns) -> f64 {
    if dir[0].abs() < 1e-12 || dir[1].abs() < 1e-12 {
        return rects.all.iter().filter_map(|r| ray_rect_distance_along(p, dir, r)).fold(f64::INFINITY, f64::min);
    }
    #[cfg(target_arch = "x86_64")]
    if rects.avx2 {
        // SAFETY: `avx2` is only true when the CPU reports AVX2.
        return unsafe { nearest_hit_avx2(p, dir, rects) };
    }
    nearest_hit_portable(p, dir, rects)
}

/// [`nearest_hit_portable`] compiled with AVX2: the same operations in the same order.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn nearest_hit_avx2(p: [f64; 2], dir: [f64; 2], rects: &RectColumns) -> f64 {
    nearest_hit_portable(p, dir, rects)
}

/// The least [`hit_distance`] over `rects`, the rectangles of a group in the lanes of one
/// minimum each. No distance is NaN and a minimum rounds nothing, so any order of the minima
/// gives the same distance (up to the sign of a zero, which the readings do not see).
#[inline(always)]
fn nearest_hit_portable(p: [f64; 2], dir: [f64; 2], rects: &RectColumns) -> f64 {
    let mut near = [f64::INFINITY; LANES];
    for [x0, x1, y0, y1] in &rects.groups {
        for l in 0..LANES {
            near[l] = near[l].min(hit_distance(p, dir, [x0[l], x1[l], y0[l], y1[l]]));
        }
    }
    let tail = rects.tail.iter().map(|r| hit_distance(p, dir, [r.x0, r.x1, r.y0, r.y1]));
    near.into_iter().chain(tail).fold(f64::INFINITY, f64::min)
}

/// [`ray_rect_distance_along`] of the rectangle `[x0, x1, y0, y1]` for a ray along no axis, a
/// miss as infinity, without its early returns: `t0` only grows and `t1` only shrinks, and
/// neither is ever NaN (`0.max(NaN)` is 0, `∞.min(NaN)` is ∞), so a miss after the first axis
/// is still one after the second.
#[inline(always)]
fn hit_distance(p: [f64; 2], dir: [f64; 2], [x0, x1, y0, y1]: [f64; 4]) -> f64 {
    let (ax, bx) = ((x0 - p[0]) / dir[0], (x1 - p[0]) / dir[0]);
    let (ay, by) = ((y0 - p[1]) / dir[1], (y1 - p[1]) / dir[1]);
    let t0 = 0.0f64.max(ax.min(bx)).max(ay.min(by));
    let t1 = f64::INFINITY.min(ax.max(bx)).min(ay.max(by));
    if t0 > t1 { f64::INFINITY } else { t0 }
}

/// Wraps an angle to `(−π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = (a + PI).rem_euclid(2.0 * PI) - PI;
    if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// Gather bin readings for `objects` (positions) seen from `p` with heading `ori`, into `out`.
///
/// Each bin keeps its nearest object, which is what writing them farthest first leaves (an
/// intensity depends on the distance alone, so ties do not matter); `out` holds the nearest
/// distance per bin until the end, so nothing is allocated.
pub fn gather_readings(p: [f64; 2], ori: f64, objects: &[[f64; 2]], span: f64, range: f64, out: &mut [f64]) {
    let n = out.len();
    out.fill(f64::INFINITY);
    for o in objects {
        let (dx, dy) = (o[0] - p[0], o[1] - p[1]);
        let (d, b) = ((dx * dx + dy * dy).sqrt(), wrap_angle(dy.atan2(dx) - ori));
        if d < range && b.abs() <= span / 2.0 {
            let bin = (((b + span / 2.0) / (span / n as f64)).floor() as usize).min(n - 1);
            out[bin] = out[bin].min(d);
        }
    }
    for v in out.iter_mut() {
        *v = if v.is_finite() { 1.0 - *v / range } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_rectangle_known_distances() {
        let r = Rect { x0: 2.0, x1: 3.0, y0: -1.0, y1: 1.0 };
        assert_eq!(ray_rect_distance([0.0, 0.0], 0.0, &r), Some(2.0));
        assert_eq!(ray_rect_distance([0.0, 0.0], PI, &r), None);
        assert!(ray_rect_distance([0.0, 0.0], PI / 2.0, &r).is_none());
        // 45° up: enters the slab x ≥ 2 at t = 2√2 where y = 2 > 1: miss.
        assert!(ray_rect_distance([0.0, 0.0], PI / 4.0, &r).is_none());
        // From inside: distance 0.
        assert_eq!(ray_rect_distance([2.5, 0.0], 1.0, &r), Some(0.0));
        // atan(0.5) hits the near face at x = 2, y = 1 (the corner): distance √5.
        let d = ray_rect_distance([0.0, 0.0], 0.5f64.atan(), &r).unwrap();
        assert!((d - 5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn maze_ray_readings_known_answers() {
        // 20 rays over 2π starting at ori − π; ray k at −π + k·2π/19. With ori = −π + 0 the
        // first ray points along +x... choose ori = π so ray 0 is at angle 0 (+x).
        // Wall 4 ahead on +x: intensity (10 − 4)/10 = 0.6 in ray 0 (and ray 19, also at 2π).
        let wall = [Rect { x0: 4.0, x1: 5.0, y0: -0.5, y1: 0.5 }];
        let goal = [Rect { x0: -3.0, x1: -2.0, y0: -0.5, y1: 0.5 }];
        let (mut w, mut g) = ([0.0; 20], [0.0; 20]);
        let (wall, goal) = (RectColumns::new(&wall), RectColumns::new(&goal));
        maze_readings([0.0, 0.0], PI, &wall, &goal, 2.0 * PI, 10.0, &mut w, &mut g);
        assert!((w[0] - 0.6).abs() < 1e-12 && (w[19] - 0.6).abs() < 1e-12, "{w:?}");
        // Goal at distance 2 on −x: ray at angle π is between rays 9 (−π + 9·2π/19 ≈ 2.98) and
        // 10 (≈ 3.31): ray 9 at 2.976 rad hits x = −2 at y = 2·tan(π − 2.976) ≈ 0.33 ≤ 0.5.
        let d9 = 2.0 / (PI - (9.0 * 2.0 * PI / 19.0)).cos();
        assert!((g[9] - (10.0 - d9) / 10.0).abs() < 1e-12, "{g:?}");
        assert_eq!(w[9], 0.0, "the stronger goal reading zeroes the wall reading");
        // Nothing else within range on the ±y rays.
        assert_eq!(w[5], 0.0);
        assert_eq!(g[0], 0.0);
        // A wall in front of the goal on the same ray wins and zeroes the goal reading.
        let walls = RectColumns::new(&[Rect { x0: -1.5, x1: -1.0, y0: -1.0, y1: 1.0 }]);
        maze_readings([0.0, 0.0], PI, &walls, &goal, 2.0 * PI, 10.0, &mut w, &mut g);
        assert!(w[9] > 0.85 && g[9] == 0.0);
    }

    /// The readings as the rays took them before [`RectColumns`]: every rectangle in turn,
    /// [`ray_rect_distance_along`] with its early returns.
    #[allow(clippy::too_many_arguments)]
    fn one_rectangle_after_the_other(
        p: [f64; 2],
        ori: f64,
        wall_rects: &[Rect],
        goal_rects: &[Rect],
        span: f64,
        range: f64,
        walls: &mut [f64],
        goals: &mut [f64],
    ) {
        let n = walls.len();
        let intensity = |rects: &[Rect], dir: [f64; 2]| -> f64 {
            let d = rects.iter().filter_map(|r| ray_rect_distance_along(p, dir, r)).fold(f64::INFINITY, f64::min);
            if d < range { (range - d) / range } else { 0.0 }
        };
        for k in 0..n {
            let theta = if n > 1 { ori - span / 2.0 + k as f64 * span / (n - 1) as f64 } else { ori };
            let dir = [theta.cos(), theta.sin()];
            let (w, g) = (intensity(wall_rects, dir), intensity(goal_rects, dir));
            (walls[k], goals[k]) = if w >= g { (w, 0.0) } else { (0.0, g) };
        }
    }

    #[test]
    fn rays_against_groups_of_rectangles_read_bitwise_as_one_rectangle_after_the_other() {
        use crate::tasks::maze_layout::{MazeId, MazeLayout};
        let mut rng = snn4hrl_core::Rng::new(5);
        let (mut poses, mut along_an_axis, mut seen) = (0, 0, 0);
        for maze in [MazeId::Maze0, MazeId::Maze1, MazeId::Maze2, MazeId::Maze3] {
            for cell_size in [2.0, 3.0, 7.0] {
                let layout = MazeLayout::new(maze, cell_size);
                let (walls, goal) = (layout.walls(), [layout.goal()]);
                let (wall_columns, goal_columns) = (RectColumns::new(&walls), RectColumns::new(&goal));
                let lo = walls.iter().fold([f64::INFINITY; 2], |m, r| [m[0].min(r.x0), m[1].min(r.y0)]);
                let hi = walls.iter().fold([f64::NEG_INFINITY; 2], |m, r| [m[0].max(r.x1), m[1].max(r.y1)]);
                for i in 0..600 {
                    let mut p = [
                        lo[0] - 1.0 + (hi[0] - lo[0] + 2.0) * rng.uniform(),
                        lo[1] - 1.0 + (hi[1] - lo[1] + 2.0) * rng.uniform(),
                    ];
                    // On a wall's edge or corner, and once nowhere (a simulation gone NaN).
                    let r = walls[i % walls.len()];
                    match i % 6 {
                        1 => p[0] = r.x0,
                        2 => p[1] = r.y1,
                        3 => p = [r.x1, r.y0],
                        _ if i == 599 => p = [f64::NAN; 2],
                        _ => {}
                    }
                    // Headings that put rays along the axes (ray 0 at ori − π), and any other.
                    let ori = match i % 4 {
                        0 => PI,
                        1 => PI / 2.0 + PI,
                        _ => (2.0 * rng.uniform() - 1.0) * PI,
                    };
                    let range = if i % 2 == 0 { 10.0 } else { cell_size * 1.5 };
                    let (mut w, mut g, mut w_ref, mut g_ref) = ([0.0; 20], [0.0; 20], [0.0; 20], [0.0; 20]);
                    maze_readings(p, ori, &wall_columns, &goal_columns, 2.0 * PI, range, &mut w, &mut g);
                    one_rectangle_after_the_other(p, ori, &walls, &goal, 2.0 * PI, range, &mut w_ref, &mut g_ref);
                    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
                    assert_eq!(bits(&w), bits(&w_ref), "{maze:?}, s = {cell_size}, p {p:?}, ori {ori}");
                    assert_eq!(bits(&g), bits(&g_ref), "{maze:?}, s = {cell_size}, p {p:?}, ori {ori}");
                    poses += 1;
                    along_an_axis += usize::from(ori == PI || ori == PI / 2.0 + PI);
                    seen += w.iter().chain(&g).filter(|v| **v > 0.0 && **v < 1.0).count();
                }
            }
        }
        assert!(along_an_axis > poses / 3 && seen > poses * 2, "{along_an_axis} along an axis, {seen} readings seen");
    }

    #[test]
    fn gather_bins_known_answers() {
        // 10 bins over 2π, heading 0: bin width 36°, bin = ⌊(β + π)/(π/5)⌋.
        // An apple at (3, 0): β = 0 → bin 5, intensity 1 − 3/6 = 0.5.
        // An apple at (0, 2): β = 90° → (90 + 180)/36 = 7.5 → bin 7, intensity 2/3.
        // A farther apple in bin 5 (at (5, 0.1)) is overwritten by the nearer one.
        let mut out = [0.0; 10];
        gather_readings([0.0, 0.0], 0.0, &[[3.0, 0.0], [0.0, 2.0], [5.0, 0.1]], 2.0 * PI, 6.0, &mut out);
        assert!((out[5] - 0.5).abs() < 1e-12, "{out:?}");
        assert!((out[7] - (1.0 - 2.0 / 6.0)).abs() < 1e-12);
        assert_eq!(out.iter().filter(|v| **v > 0.0).count(), 2);
        // Heading π/2 turns the frame: (0, 2) is now straight ahead → bin 5.
        gather_readings([0.0, 0.0], PI / 2.0, &[[0.0, 2.0]], 2.0 * PI, 6.0, &mut out);
        assert!((out[5] - 2.0 / 3.0).abs() < 1e-12, "{out:?}");
        // Out of range, or behind with a span of π: not seen.
        gather_readings([0.0, 0.0], 0.0, &[[7.0, 0.0], [-2.0, 0.0]], PI, 6.0, &mut out);
        assert!(out.iter().all(|v| *v == 0.0));
        // Exactly at +span/2 lands in the last bin (clamped).
        gather_readings([0.0, 0.0], 0.0, &[[0.0, 1.0]], PI, 6.0, &mut out);
        assert!(out[9] > 0.0);
    }

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
    }
}
