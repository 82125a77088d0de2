//! Can any sequence of a skill set's skills reach a maze's goal? A beam search over skill
//! sequences, one skill per decision, from the start state.
//!
//! A *decision* runs one skill for up to T steps from a saved state ([`Branching::expand`]). At
//! depth d the search expands every kept state with every skill, keeps one state per cell of a
//! coarse grid (the nearest to the goal), ranks them by their distance to the goal **along the
//! free space** ([`DistanceField`]: the shortest 8-connected path through cells of side h that
//! are not inside a wall, so a U-maze is not mistaken for a short one), and keeps the `beam`
//! best. It stops at the first state whose expansion reached the goal: no sequence of fewer
//! decisions was found. Every expansion's randomness comes from a stream named by the seed, the
//! depth, the sequence so far and the skill, so the result does not depend on the thread count
//! and a found sequence can be replayed from the start.

use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap};

use snn4hrl_envs::Rect;

/// One decision's outcome.
#[derive(Clone, Debug)]
pub struct Outcome<S> {
    /// The state after it.
    pub state: S,
    /// The CoM after it.
    pub com: [f64; 2],
    /// Robot steps it took (T, or fewer if the goal ended it).
    pub steps: usize,
    /// Whether it reached the goal.
    pub reached: bool,
}

/// A task that can be branched: run skill `k` for one decision from a saved state.
pub trait Branching {
    /// A saved state.
    type State: Clone + Send + Sync;
    /// The start state and its CoM.
    fn start(&mut self) -> (Self::State, [f64; 2]);
    /// Runs skill `k` for one decision of at most `steps` robot steps from `from`, with
    /// randomness from the stream `key`.
    fn expand(&mut self, from: &Self::State, key: &[u64], k: usize, steps: usize) -> Outcome<Self::State>;
}

/// Distances to the goal along the free space, on a grid of side `h`.
#[derive(Clone, Debug)]
pub struct DistanceField {
    x0: f64,
    y0: f64,
    h: f64,
    nx: usize,
    ny: usize,
    dist: Vec<f64>,
}

impl DistanceField {
    /// The field over `bounds` with cells of side `h`: a cell is free if its centre is in no
    /// wall; the goal's cells are at distance 0; moves go to the 8 neighbours (length h or
    /// h√2) between free cells.
    pub fn new(bounds: Rect, walls: &[Rect], goal: Rect, h: f64) -> Self {
        let nx = ((bounds.x1 - bounds.x0) / h).ceil().max(1.0) as usize;
        let ny = ((bounds.y1 - bounds.y0) / h).ceil().max(1.0) as usize;
        let centre = |i: usize, j: usize| [bounds.x0 + (i as f64 + 0.5) * h, bounds.y0 + (j as f64 + 0.5) * h];
        let free: Vec<bool> = (0..nx * ny).map(|c| !walls.iter().any(|w| w.contains(centre(c % nx, c / nx)))).collect();
        let mut dist = vec![f64::INFINITY; nx * ny];
        let mut heap = BinaryHeap::new();
        for c in 0..nx * ny {
            if free[c] && goal.contains(centre(c % nx, c / nx)) {
                dist[c] = 0.0;
                heap.push(Reverse(0.0, c));
            }
        }
        while let Some(Reverse(d, c)) = heap.pop() {
            if d > dist[c] {
                continue;
            }
            let (i, j) = ((c % nx) as i64, (c / nx) as i64);
            for (di, dj) in [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)] {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= nx as i64 || b >= ny as i64 {
                    continue;
                }
                let n = b as usize * nx + a as usize;
                // A diagonal move may not cut a wall's corner.
                let corner_free =
                    di == 0 || dj == 0 || (free[j as usize * nx + a as usize] && free[b as usize * nx + i as usize]);
                let step = if di != 0 && dj != 0 { h * std::f64::consts::SQRT_2 } else { h };
                if free[n] && corner_free && d + step < dist[n] {
                    dist[n] = d + step;
                    heap.push(Reverse(d + step, n));
                }
            }
        }
        DistanceField { x0: bounds.x0, y0: bounds.y0, h, nx, ny, dist }
    }

    /// The distance of `p` to the goal (∞ outside the grid or in a closed-off part). A point in
    /// a cell whose centre is inside a wall (a CoM hugging the wall) takes its nearest free
    /// neighbour's distance plus one step, so it is not ranked as unreachable.
    pub fn at(&self, p: [f64; 2]) -> f64 {
        let (i, j) = (((p[0] - self.x0) / self.h).floor() as i64, ((p[1] - self.y0) / self.h).floor() as i64);
        let cell = |a: i64, b: i64| {
            if a < 0 || b < 0 || a >= self.nx as i64 || b >= self.ny as i64 {
                f64::INFINITY
            } else {
                self.dist[b as usize * self.nx + a as usize]
            }
        };
        let d = cell(i, j);
        if d.is_finite() {
            return d;
        }
        let mut best = f64::INFINITY;
        for (di, dj) in [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)] {
            best = best.min(cell(i + di, j + dj) + self.h);
        }
        best
    }
}

/// A heap entry ordered by smallest distance first.
#[derive(PartialEq)]
struct Reverse(f64, usize);

impl Eq for Reverse {}

impl PartialOrd for Reverse {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Reverse {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// How far to search.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// Skills to choose from at each decision.
    pub skills: usize,
    /// Robot steps per decision (T).
    pub switch_time: usize,
    /// Robot steps in all (the task's path length); the last decision gets what is left.
    pub path_length: usize,
    /// States kept per depth.
    pub beam: usize,
    /// Side of the grid on which kept states must differ.
    pub diversity_cell: f64,
    /// Seed of the expansions' random streams.
    pub seed: u64,
}

/// A sequence and where it led.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Skill per decision.
    pub skills: Vec<usize>,
    /// CoM at its end.
    pub com: [f64; 2],
    /// Distance to the goal along the free space at its end.
    pub distance: f64,
    /// Robot steps it took.
    pub steps: usize,
    /// Whether its last decision reached the goal.
    pub reached: bool,
}

/// What the search found.
#[derive(Clone, Debug)]
pub struct Found {
    /// The first sequence that reached the goal, else the one that ended nearest to it.
    pub best: Candidate,
    /// The start's distance to the goal.
    pub start_distance: f64,
    /// Decisions expanded.
    pub expansions: usize,
}

/// One expansion: (index of the kept state, skill, outcome).
type Expanded<S> = (usize, usize, Outcome<S>);

/// The random stream of the decision after `prefix` with skill `k`.
pub fn stream_key(seed: u64, prefix: &[usize], k: usize) -> Vec<u64> {
    let mut key = vec![seed, 0x5EA2C4, prefix.len() as u64];
    key.extend(prefix.iter().map(|&s| s as u64));
    key.push(k as u64);
    key
}

/// Searches with one [`Branching`] per worker thread (results do not depend on their number).
pub fn search<B: Branching + Send>(
    workers: &mut [B],
    field: &DistanceField,
    settings: Settings,
    mut progress: impl FnMut(usize, f64),
) -> Found {
    let (start, start_com) = workers[0].start();
    let start_distance = field.at(start_com);
    let mut best = Candidate { skills: vec![], com: start_com, distance: start_distance, steps: 0, reached: false };
    let mut frontier: Vec<(Candidate, B::State)> = vec![(best.clone(), start)];
    let mut expansions = 0;
    let max_decisions = settings.path_length.div_ceil(settings.switch_time.max(1));
    for depth in 0..max_decisions {
        let steps = settings.switch_time.min(settings.path_length - depth * settings.switch_time);
        // Every (kept state, skill) pair, expanded in parallel in a fixed order.
        let jobs: Vec<(usize, usize)> =
            (0..frontier.len()).flat_map(|f| (0..settings.skills).map(move |k| (f, k))).collect();
        let chunk = jobs.len().div_ceil(workers.len());
        let frontier_ref = &frontier;
        let results: Vec<Vec<Expanded<B::State>>> = std::thread::scope(|scope| {
            let handles: Vec<_> = workers
                .iter_mut()
                .zip(jobs.chunks(chunk.max(1)))
                .map(|(w, part)| {
                    scope.spawn(move || {
                        part.iter()
                            .map(|&(f, k)| {
                                let (cand, state) = &frontier_ref[f];
                                let key = stream_key(settings.seed, &cand.skills, k);
                                (f, k, w.expand(state, &key, k, steps))
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().expect("a search worker panicked")).collect()
        });
        expansions += jobs.len();
        let mut children: Vec<(Candidate, B::State)> = Vec::with_capacity(jobs.len());
        for (f, k, out) in results.into_iter().flatten() {
            let parent = &frontier[f].0;
            let mut skills = parent.skills.clone();
            skills.push(k);
            let cand = Candidate {
                skills,
                com: out.com,
                distance: if out.reached { 0.0 } else { field.at(out.com) },
                steps: parent.steps + out.steps,
                reached: out.reached,
            };
            children.push((cand, out.state));
        }
        if let Some((c, _)) = children.iter().find(|(c, _)| c.reached) {
            return Found { best: c.clone(), start_distance, expansions };
        }
        // One state per diversity cell (the nearest to the goal), then the `beam` nearest.
        let order = |a: &Candidate, b: &Candidate| a.distance.total_cmp(&b.distance).then(a.skills.cmp(&b.skills));
        let mut per_cell: BTreeMap<(i64, i64), (Candidate, B::State)> = BTreeMap::new();
        for (c, s) in children {
            let cell = (
                (c.com[0] / settings.diversity_cell).floor() as i64,
                (c.com[1] / settings.diversity_cell).floor() as i64,
            );
            match per_cell.get(&cell) {
                Some((kept, _)) if order(kept, &c) != Ordering::Greater => {}
                _ => {
                    per_cell.insert(cell, (c, s));
                }
            }
        }
        let mut kept: Vec<(Candidate, B::State)> = per_cell.into_values().collect();
        kept.sort_by(|a, b| order(&a.0, &b.0));
        kept.truncate(settings.beam);
        if let Some((c, _)) = kept.first()
            && c.distance < best.distance
        {
            best = c.clone();
        }
        progress(expansions, best.distance);
        frontier = kept;
    }
    Found { best, start_distance, expansions }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn4hrl_envs::{MazeId, MazeLayout};

    /// A known answer: a point that each decision moves one cell right, left, up or down
    /// (skills 0–3) unless a wall is there; skills 4 and 5 stay put.
    struct GridWalker {
        layout: MazeLayout,
        walls: Vec<Rect>,
    }

    impl Branching for GridWalker {
        type State = [f64; 2];
        fn start(&mut self) -> ([f64; 2], [f64; 2]) {
            ([0.0, 0.0], [0.0, 0.0])
        }
        fn expand(&mut self, from: &[f64; 2], _key: &[u64], k: usize, _steps: usize) -> Outcome<[f64; 2]> {
            let s = self.layout.cell_size();
            let step = [[s, 0.0], [-s, 0.0], [0.0, s], [0.0, -s], [0.0, 0.0], [0.0, 0.0]][k];
            let to = [from[0] + step[0], from[1] + step[1]];
            let state = if self.walls.iter().any(|w| w.contains(to)) { *from } else { to };
            Outcome { state, com: state, steps: 1, reached: self.layout.at_goal(state) }
        }
    }

    fn maze0(cell: f64) -> (Vec<GridWalker>, DistanceField) {
        let layout = MazeLayout::new(MazeId::Maze0, cell);
        let walls = layout.walls();
        // Maze 0 is 5 × 5 cells with the start at row 1, column 1.
        let bounds = Rect { x0: -1.5 * cell, x1: 3.5 * cell, y0: -1.5 * cell, y1: 3.5 * cell };
        let field = DistanceField::new(bounds, &walls, layout.goal(), cell / 4.0);
        let workers = (0..3).map(|_| GridWalker { layout: layout.clone(), walls: walls.clone() }).collect();
        (workers, field)
    }

    fn settings(max_decisions: usize) -> Settings {
        Settings { skills: 6, switch_time: 1, path_length: max_decisions, beam: 4, diversity_cell: 0.5, seed: 1 }
    }

    #[test]
    fn the_u_maze_is_solved_by_its_one_shortest_sequence() {
        // Maze 0 (U): from the start, right twice, up twice, left twice; the goal is two cells
        // above the start, behind a wall, so a straight-line distance would lead into the wall.
        let (mut workers, field) = maze0(2.0);
        let found = search(&mut workers, &field, settings(10), |_, _| {});
        assert!(found.best.reached, "{found:?}");
        assert_eq!(found.best.skills, vec![0, 0, 2, 2, 1, 1]);
        assert_eq!(found.best.com, [0.0, 4.0]);
        // Along the free cells the start is 8 cells of the grid from the goal's edge, not 1.
        assert!(found.start_distance > 4.0, "{}", found.start_distance);
    }

    #[test]
    fn too_few_decisions_report_the_nearest_sequence_and_threads_do_not_matter() {
        let (mut workers, field) = maze0(2.0);
        let four = search(&mut workers, &field, settings(4), |_, _| {});
        assert!(!four.best.reached);
        assert_eq!(four.best.skills, vec![0, 0, 2, 2], "the far corner, 2 cells from the goal");
        let (mut one, _) = maze0(2.0);
        let single = search(&mut one[..1], &field, settings(4), |_, _| {});
        assert_eq!(single.best, four.best);
        assert_eq!(single.expansions, four.expansions);
    }

    #[test]
    fn the_distance_field_goes_around_walls() {
        let layout = MazeLayout::new(MazeId::Maze0, 1.0);
        let bounds = Rect { x0: -1.5, x1: 3.5, y0: -1.5, y1: 3.5 };
        let field = DistanceField::new(bounds, &layout.walls(), layout.goal(), 0.25);
        // The goal is the cell centred at (0, 2); (0, 0) is 1 cell below, behind the wall at
        // (0, 1): around it is about 2 + 2 + 1.5 cells, far more than the 1.5 straight up.
        assert_eq!(field.at([0.0, 2.0]), 0.0);
        assert!(field.at([0.0, 0.0]) > 4.0, "{}", field.at([0.0, 0.0]));
        // Deep inside the wall: unreachable; just inside its edge: the free neighbour's distance.
        assert!(field.at([0.0, 1.0]).is_infinite(), "inside the wall");
        let edge = field.at([0.0, 0.55]);
        assert!(edge.is_finite() && edge <= field.at([0.0, 0.45]) + 0.25, "{edge}");
    }
}
