//! What a frame of a task shows besides the model itself: where the camera looks, and the
//! task's objects that are no part of its physics (Gather's apples and bombs), drawn as
//! decorations so that no trajectory changes by a bit.

use crate::tasks::maze_layout::MazeLayout;

/// Where the camera looks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum View {
    /// Follows the robot's root body from `distance` away, `elevation` degrees above the floor
    /// (negative: looking down), from behind along +y.
    Follow {
        /// Distance from the robot.
        distance: f64,
        /// Elevation in degrees (−90: straight down).
        elevation: f64,
    },
    /// Looks straight down on `centre` from `distance` away, not moving.
    Overhead {
        /// The point under the camera.
        centre: [f64; 2],
        /// Height of the camera over it.
        distance: f64,
    },
}

/// A kind of object drawn on the floor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkerKind {
    /// Gather's apple (+1): green.
    Apple,
    /// Gather's bomb (−1): red.
    Bomb,
    /// A point of the path the robot's centre of mass took: a small yellow dot.
    Trail,
}

impl MarkerKind {
    /// Its colour, RGBA in [0, 1].
    pub fn rgba(self) -> [f32; 4] {
        match self {
            MarkerKind::Apple => [0.1, 0.85, 0.1, 1.0],
            MarkerKind::Bomb => [0.9, 0.1, 0.1, 1.0],
            MarkerKind::Trail => [0.95, 0.8, 0.1, 1.0],
        }
    }

    /// Its radius: Gather's catch range is 1, so an object's ball of 0.3 sits well inside the
    /// disc where it is caught; a trail's dots are small.
    pub fn radius(self) -> f64 {
        match self {
            MarkerKind::Apple | MarkerKind::Bomb => 0.3,
            MarkerKind::Trail => 0.06,
        }
    }
}

/// An object on the floor at `at` (x, y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Marker {
    /// Position (x, y).
    pub at: [f64; 2],
    /// What it is.
    pub kind: MarkerKind,
}

impl View {
    /// Straight down on the box that holds `points`, with `margin` around it.
    pub fn over(points: &[[f64; 2]], margin: f64) -> View {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in points {
            (x0, x1, y0, y1) = (x0.min(p[0]), x1.max(p[0]), y0.min(p[1]), y1.max(p[1]));
        }
        if points.is_empty() {
            (x0, x1, y0, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let extent = (x1 - x0).max(y1 - y0) + 2.0 * margin;
        // MuJoCo's default field of view is 45°: a square of side s fills it from 1.2 s away.
        View::Overhead { centre: [(x0 + x1) / 2.0, (y0 + y1) / 2.0], distance: 1.25 * extent }
    }
}

/// What a frame shows: the view and the objects.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Where the camera looks.
    pub view: View,
    /// The objects drawn on the floor.
    pub markers: Vec<Marker>,
}

impl Scene {
    /// The robot seen from above and behind, close enough to see its gait (pre-training).
    pub fn following() -> Scene {
        Scene { view: View::Follow { distance: 5.0, elevation: -45.0 }, markers: Vec::new() }
    }

    /// The whole maze from straight above, with its goal (a site of the model).
    pub fn maze(layout: &MazeLayout) -> Scene {
        let corners = layout.walls().iter().flat_map(|w| [[w.x0, w.y0], [w.x1, w.y1]]).collect::<Vec<_>>();
        Scene { view: View::over(&corners, 0.0), markers: Vec::new() }
    }

    /// Gather: the robot followed from a height at which the disc its sensors see (radius
    /// `sensor_range`) fills the frame, and the objects still on the floor.
    pub fn gather(sensor_range: f64, apples: &[[f64; 2]], bombs: &[[f64; 2]]) -> Scene {
        let markers = apples
            .iter()
            .map(|&at| Marker { at, kind: MarkerKind::Apple })
            .chain(bombs.iter().map(|&at| Marker { at, kind: MarkerKind::Bomb }))
            .collect();
        Scene { view: View::Follow { distance: 2.6 * sensor_range, elevation: -75.0 }, markers }
    }
}
