//! Maze structures of the paper (SPEC §6.1) and their geometry.
//!
//! A structure is a grid of cells, rows listed from `y = 0` upwards: `1` wall, `0` free, `r`
//! start, `g` goal. Cell `(row i, column j)` has its centre at `(j·s − x_r, i·s − y_r)` where
//! `(x_r, y_r) = (j_r·s, i_r·s)` is the start cell's, so the start is at the origin.

use std::str::FromStr;

/// One cell of a structure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// Free space.
    Free,
    /// A wall block.
    Wall,
    /// The start (free).
    Start,
    /// The goal (free).
    Goal,
}

/// An axis-aligned rectangle `[x0, x1] × [y0, y1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub x0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y0: f64,
    /// Top edge.
    pub y1: f64,
}

impl Rect {
    /// True if `p` is inside or on the border.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p[0] >= self.x0 && p[0] <= self.x1 && p[1] >= self.y0 && p[1] <= self.y1
    }
    /// Centre.
    pub fn centre(&self) -> [f64; 2] {
        [(self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0]
    }
}

/// The mazes of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MazeId {
    /// Benchmark U-maze (forward, left, left).
    Maze0,
    /// Its reflection (backwards, right, right).
    Maze1,
    /// X-maze, goal in the North-East corner.
    Maze2,
    /// X-maze, goal in the South-West corner.
    Maze3,
}

impl FromStr for MazeId {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "maze0" => Ok(MazeId::Maze0),
            "maze1" => Ok(MazeId::Maze1),
            "maze2" => Ok(MazeId::Maze2),
            "maze3" => Ok(MazeId::Maze3),
            _ => Err(format!("unknown maze `{s}` (known: maze0, maze1, maze2, maze3)")),
        }
    }
}

impl MazeId {
    /// Its name, as the tasks and presets spell it (`maze0` …).
    pub fn name(self) -> &'static str {
        match self {
            MazeId::Maze0 => "maze0",
            MazeId::Maze1 => "maze1",
            MazeId::Maze2 => "maze2",
            MazeId::Maze3 => "maze3",
        }
    }

    /// The structure, rows from `y = 0` upwards.
    pub fn structure(self) -> &'static [&'static str] {
        match self {
            MazeId::Maze0 => &["11111", "1r001", "11101", "1g001", "11111"],
            MazeId::Maze1 => &["11111", "100r1", "10111", "100g1", "11111"],
            MazeId::Maze2 => &["1111111", "1001001", "1000001", "110r011", "1000001", "10010g1", "1111111"],
            MazeId::Maze3 => &["1111111", "1g01001", "1000001", "110r011", "1000001", "1001001", "1111111"],
        }
    }
}

/// A maze laid out with cell size `s`.
#[derive(Clone, Debug, PartialEq)]
pub struct MazeLayout {
    cells: Vec<Vec<Cell>>,
    cell_size: f64,
    start: (usize, usize),
    goal: (usize, usize),
}

impl MazeLayout {
    /// Lays out `maze` with cells of side `cell_size`.
    pub fn new(maze: MazeId, cell_size: f64) -> Self {
        Self::parse(maze.structure(), cell_size).expect("built-in structures are valid")
    }

    /// Parses rows of `0 1 r g` characters (row 0 is `y = 0`). Exactly one `r` and one `g`.
    pub fn parse(rows: &[&str], cell_size: f64) -> Result<Self, String> {
        let mut cells = Vec::new();
        let (mut start, mut goal) = (None, None);
        for (i, row) in rows.iter().enumerate() {
            let mut r = Vec::new();
            for (j, c) in row.chars().enumerate() {
                r.push(match c {
                    '0' => Cell::Free,
                    '1' => Cell::Wall,
                    'r' if start.is_none() => {
                        start = Some((i, j));
                        Cell::Start
                    }
                    'g' if goal.is_none() => {
                        goal = Some((i, j));
                        Cell::Goal
                    }
                    _ => return Err(format!("bad or repeated cell `{c}` at row {i}, column {j}")),
                });
            }
            cells.push(r);
        }
        let start = start.ok_or("the structure has no start `r`")?;
        let goal = goal.ok_or("the structure has no goal `g`")?;
        Ok(MazeLayout { cells, cell_size, start, goal })
    }

    /// Cell side `s`.
    pub fn cell_size(&self) -> f64 {
        self.cell_size
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.cells.len()
    }

    /// The cell at row `i`, column `j`.
    pub fn cell(&self, i: usize, j: usize) -> Cell {
        self.cells[i][j]
    }

    /// Centre of cell `(i, j)` in the world frame (start at the origin).
    pub fn centre(&self, i: usize, j: usize) -> [f64; 2] {
        let s = self.cell_size;
        [(j as f64 - self.start.1 as f64) * s, (i as f64 - self.start.0 as f64) * s]
    }

    /// The square of cell `(i, j)`.
    pub fn square(&self, i: usize, j: usize) -> Rect {
        let [cx, cy] = self.centre(i, j);
        let h = self.cell_size / 2.0;
        Rect { x0: cx - h, x1: cx + h, y0: cy - h, y1: cy + h }
    }

    /// Every wall square, row by row.
    pub fn walls(&self) -> Vec<Rect> {
        let mut out = Vec::new();
        for (i, row) in self.cells.iter().enumerate() {
            for (j, c) in row.iter().enumerate() {
                if *c == Cell::Wall {
                    out.push(self.square(i, j));
                }
            }
        }
        out
    }

    /// The goal square.
    pub fn goal(&self) -> Rect {
        self.square(self.goal.0, self.goal.1)
    }

    /// True if `p` (the robot's CoM) is inside the goal cell, border included.
    pub fn at_goal(&self, p: [f64; 2]) -> bool {
        self.goal().contains(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_is_the_origin_and_cells_are_where_the_structure_says() {
        // Maze 0, s = 2: start at row 1, column 1; goal at row 3, column 1 → centre (0, 4).
        let m = MazeLayout::new(MazeId::Maze0, 2.0);
        assert_eq!(m.centre(1, 1), [0.0, 0.0]);
        assert_eq!(m.goal().centre(), [0.0, 4.0]);
        assert_eq!(m.cell(2, 1), Cell::Wall, "the wall between start and goal");
        assert_eq!(m.cell(2, 3), Cell::Free, "the passage on the right");
        // 25 cells, free: (1,1) (1,2) (1,3) (2,3) (3,1) (3,2) (3,3) → 18 walls.
        assert_eq!(m.walls().len(), 18);
        // The wall right above the start spans x ∈ [−1, 1], y ∈ [1, 3].
        assert!(m.walls().contains(&Rect { x0: -1.0, x1: 1.0, y0: 1.0, y1: 3.0 }));
        // Maze 1 is the mirror image: goal at (0, 4) as well, passage on the left.
        let m1 = MazeLayout::new(MazeId::Maze1, 2.0);
        assert_eq!(m1.goal().centre(), [0.0, 4.0]);
        assert_eq!(m1.cell(2, 1), Cell::Free);
    }

    #[test]
    fn x_mazes_put_the_goal_in_opposite_corners() {
        let (m2, m3) = (MazeLayout::new(MazeId::Maze2, 3.0), MazeLayout::new(MazeId::Maze3, 3.0));
        assert_eq!(m2.centre(3, 3), [0.0, 0.0]);
        assert_eq!(m2.goal().centre(), [6.0, 6.0]);
        assert_eq!(m3.goal().centre(), [-6.0, -6.0]);
    }

    #[test]
    fn goal_detection_includes_the_border() {
        // Goal of Maze 0 at s = 2 is [−1, 1] × [3, 5].
        let m = MazeLayout::new(MazeId::Maze0, 2.0);
        assert!(m.at_goal([0.0, 3.0]));
        assert!(m.at_goal([1.0, 5.0]));
        assert!(!m.at_goal([0.0, 2.999_999]));
        assert!(!m.at_goal([1.000_001, 4.0]));
    }

    #[test]
    fn parse_rejects_bad_structures() {
        assert!(MazeLayout::parse(&["1r1", "1x1"], 1.0).is_err());
        assert!(MazeLayout::parse(&["1r1", "1r1"], 1.0).is_err());
        assert!(MazeLayout::parse(&["101"], 1.0).is_err());
    }
}
