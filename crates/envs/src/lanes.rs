//! Simulations of one model stepped together: each control step's substeps run in the lanes of
//! vector registers, one simulation per lane, where a substep is smooth or settles its joint
//! limits; a lane whose substep comes within reach of a wall, needs MuJoCo's Newton iterations
//! or leaves MuJoCo's range takes that substep on the scalar path, as it would alone
//! (`planar/lane_solver.rs`). Every simulation ends bitwise where stepping it alone would have
//! left it, whichever lane it sat in and whoever shared the register.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::Sim;
use crate::physics::{PlanarStepper, SubstepCounts};
use crate::planar::{LaneSolver, LaneVector, Lanes, MAX_DOF, Substep, lane, put};

/// How many simulations a register holds on this CPU: 8 with AVX-512, 4 with AVX2, else 1 (no
/// lanes).
pub fn cpu_lane_width() -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return 8;
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            return 4;
        }
    }
    1
}

/// The width [`set_lane_width`] chose, 0 for the default.
static CHOSEN_WIDTH: AtomicUsize = AtomicUsize::new(0);

/// How many simulations step together in this process: what [`set_lane_width`] chose, else
/// what the environment variable `SNN4HRL_LANES` says, else 4; never more than
/// [`cpu_lane_width`].
pub fn lane_width() -> usize {
    let chosen = match CHOSEN_WIDTH.load(Ordering::Relaxed) {
        0 => *FROM_ENVIRONMENT.get_or_init(|| {
            std::env::var("SNN4HRL_LANES").ok().and_then(|v| v.trim().parse().ok()).map_or(0, supported_width)
        }),
        chosen => chosen,
    };
    match chosen {
        0 => DEFAULT_WIDTH.min(cpu_lane_width()),
        chosen => chosen.min(cpu_lane_width()),
    }
}

/// The width used unless chosen otherwise: 4, also where AVX-512 holds 8. Measured on the real
/// jobs (docs/RESULTS.md, "Environments in lanes"), eight lanes were no faster than four on
/// pre-training and slower on Gather and the mazes.
const DEFAULT_WIDTH: usize = 4;

/// `SNN4HRL_LANES`, read once (0: unset or not a number).
static FROM_ENVIRONMENT: OnceLock<usize> = OnceLock::new();

/// Steps at most `width` simulations together from now on in this process (1: each alone; 0:
/// the default). Results do not depend on it; `snn4hrl bench --lanes` measures
/// what it is worth. Widths between the supported ones are rounded down to 4 or 1.
pub fn set_lane_width(width: usize) {
    CHOSEN_WIDTH.store(supported_width(width), Ordering::Relaxed);
}

/// The supported width at most `width` (0 stays 0: the default).
fn supported_width(width: usize) -> usize {
    match width {
        0 => 0,
        8.. => 8,
        4..=7 => 4,
        _ => 1,
    }
}

/// The lane solver of a group of simulations; one per worker, as the simulations' own solvers.
#[derive(Clone, Debug)]
pub struct SimLanes {
    width: Width,
    /// Run as code compiled for the width's instructions (else the portable compilation).
    native: bool,
    counts: LaneCounts,
}

/// Where the substeps of a group went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LaneCounts {
    /// Substeps taken in the lanes (smooth, or settling their joint limits).
    pub lanes: u64,
    /// Of those, the ones with joint limits.
    pub lanes_limit: u64,
    /// Substeps handed to the scalar path (a wall within reach, MuJoCo's Newton iterations,
    /// out of range).
    pub scalar: u64,
}

impl LaneCounts {
    /// `self + other`.
    pub fn add(&mut self, other: &LaneCounts) {
        self.lanes += other.lanes;
        self.lanes_limit += other.lanes_limit;
        self.scalar += other.scalar;
    }

    /// One line: e.g. `in lanes 91.2 % (joint limits 8.0 %), scalar path 8.8 %`.
    pub fn summary(&self) -> String {
        let total = (self.lanes + self.scalar).max(1) as f64;
        let share = |n: u64| 100.0 * n as f64 / total;
        format!(
            "in lanes {:.1} % (joint limits {:.1} %), scalar path {:.1} %",
            share(self.lanes),
            share(self.lanes_limit),
            share(self.scalar)
        )
    }
}

#[derive(Clone, Debug)]
enum Width {
    One(Box<LaneSolver<1>>),
    Four(Box<LaneSolver<4>>),
    Eight(Box<LaneSolver<8>>),
}

impl SimLanes {
    /// Lanes for simulations of `sim`'s model, [`lane_width`] wide, or `None` where there is
    /// nothing to gain: one lane, a simulation on MuJoCo, or a model whose smooth substep lanes
    /// do not run (joint damping).
    pub fn new(sim: &Sim) -> Option<Self> {
        match lane_width() {
            1 => None,
            width => Self::with_width(sim, width, true),
        }
    }

    /// Lanes of `width` 1, 4 or 8, compiled for the CPU's instructions (`native`, where it has
    /// them) or portably; tests and benchmarks compare them.
    pub fn with_width(sim: &Sim, width: usize, native: bool) -> Option<Self> {
        let model = sim.planar_model()?.clone();
        let width = match width {
            1 => Width::One(Box::new(LaneSolver::new(model)?)),
            4 => Width::Four(Box::new(LaneSolver::new(model)?)),
            8 => Width::Eight(Box::new(LaneSolver::new(model)?)),
            _ => return None,
        };
        let cpu = cpu_lane_width();
        let native = native && matches!(width, Width::Four(_) | Width::Eight(_)) && cpu >= 4;
        let native = native && (cpu == 8 || !matches!(width, Width::Eight(_)));
        Some(SimLanes { width, native, counts: LaneCounts::default() })
    }

    /// Where the substeps went since the lanes were made (or the counts were taken), and zero.
    pub fn take_counts(&mut self) -> LaneCounts {
        std::mem::take(&mut self.counts)
    }

    /// Whether `sim` can join this group: a planar simulation of the same model.
    pub fn fits(&self, sim: &Sim) -> bool {
        let model = match &self.width {
            Width::One(s) => s.model(),
            Width::Four(s) => s.model(),
            Width::Eight(s) => s.model(),
        };
        sim.planar_model().is_some_and(|m| std::sync::Arc::ptr_eq(m, model) || **m == **model)
    }

    /// One control step of every simulation in `sims` (each with its controls set, as
    /// [`Sim::step_raw`] with them), a register's worth at a time.
    ///
    /// # Panics
    /// If a simulation is not planar; in debug builds, if one does not [`Self::fits`] this
    /// group (the model is compared in full).
    #[allow(unsafe_code)]
    pub fn step_raw(&mut self, sims: &mut [&mut Sim]) {
        debug_assert!(sims.iter().all(|s| self.fits(s)), "lanes step simulations of their own model only");
        debug_assert!(sims.windows(2).all(|p| p[0].frame_skip() == p[1].frame_skip()));
        let counts = &mut self.counts;
        match &mut self.width {
            Width::One(s) => step_chunks(s, sims, counts),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `native` is only true when the CPU has AVX2 (width 4) or AVX-512 (width 8).
            Width::Four(s) if self.native => unsafe { step_chunks_avx2(s, sims, counts) },
            #[cfg(target_arch = "x86_64")]
            Width::Eight(s) if self.native => unsafe { step_chunks_avx512(s, sims, counts) },
            Width::Four(s) => step_chunks(s, sims, counts),
            Width::Eight(s) => step_chunks(s, sims, counts),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn step_chunks_avx2(solver: &mut LaneSolver<4>, sims: &mut [&mut Sim], counts: &mut LaneCounts) {
    step_chunks(solver, sims, counts)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn step_chunks_avx512(solver: &mut LaneSolver<8>, sims: &mut [&mut Sim], counts: &mut LaneCounts) {
    step_chunks(solver, sims, counts)
}

#[inline(always)]
fn step_chunks<const W: usize>(solver: &mut LaneSolver<W>, sims: &mut [&mut Sim], counts: &mut LaneCounts) {
    for chunk in sims.chunks_mut(W) {
        step_chunk(solver, chunk, counts);
    }
}

/// Up to `W` simulations' control step: lanes past the chunk's end hold a copy of its last
/// simulation and are never stepped. What a simulation's stepper records of the substeps the
/// lanes take for it (the counts, the warm start, the clock) is handed over only when that
/// simulation next takes a substep on the scalar path, and at the end.
#[inline(always)]
fn step_chunk<const W: usize>(solver: &mut LaneSolver<W>, chunk: &mut [&mut Sim], taken: &mut LaneCounts) {
    let n = chunk.len();
    let substeps = chunk[0].frame_skip();
    let h = solver.model().timestep;
    let zero: LaneVector<W> = [Lanes::default(); MAX_DOF];
    let (mut qpos, mut qvel, mut ctrl) = (zero, zero, zero);
    let (mut live, mut native_limits) = ([false; W], [false; W]);
    let mut planar_time = [0.0; W];
    // Substeps taken in the lanes (smooth, with limits) not yet handed to each stepper.
    let mut unrecorded = [[0u64; 2]; W];
    for l in 0..W {
        let sim = &mut chunk[l.min(n - 1)];
        let (stepper, data, _) = sim.planar_parts();
        if l < n {
            stepper.begin(data);
            live[l] = true;
            native_limits[l] = stepper.native_limits();
        }
        take_from_stepper(stepper, &mut qpos, &mut qvel, l);
        put(&mut ctrl, stepper.state_mut().2, l);
    }
    let mut record = |stepper: &mut PlanarStepper, qacc: &[f64], counts: &mut SubstepCounts, done: &mut [u64; 2]| {
        let [smooth, limit] = std::mem::take(done);
        if smooth + limit > 0 {
            taken.lanes += smooth + limit;
            taken.lanes_limit += limit;
            stepper.taken_elsewhere(qacc, smooth, limit, counts);
        }
    };
    for _ in 0..substeps {
        let kinds = solver.substep(&mut qpos, &mut qvel, &ctrl, live, native_limits);
        for l in 0..n {
            match kinds[l] {
                Some(kind) => {
                    // The scalar path's `planar_time += h`, lane by lane.
                    planar_time[l] += h;
                    unrecorded[l][usize::from(kind != Substep::Smooth)] += 1;
                }
                None => {
                    let (stepper, data, counts) = chunk[l].planar_parts();
                    record(stepper, &solver.qacc(l), counts, &mut unrecorded[l]);
                    hand_to_stepper(stepper, &qpos, &qvel, l);
                    stepper.substep(data, counts, &mut planar_time[l]);
                    take_from_stepper(stepper, &mut qpos, &mut qvel, l);
                    taken.scalar += 1;
                }
            }
        }
    }
    for (l, sim) in chunk.iter_mut().enumerate() {
        let (stepper, data, counts) = sim.planar_parts();
        record(stepper, &solver.qacc(l), counts, &mut unrecorded[l]);
        hand_to_stepper(stepper, &qpos, &qvel, l);
        stepper.finish(data, planar_time[l]);
    }
}

/// Writes lane `l`'s state into `stepper` (before its scalar substep, and at the end).
#[inline(always)]
fn hand_to_stepper<const W: usize>(stepper: &mut PlanarStepper, qpos: &LaneVector<W>, qvel: &LaneVector<W>, l: usize) {
    let (q, v, _) = stepper.state_mut();
    let (nq, nv) = (q.len(), v.len());
    q.copy_from_slice(&lane(qpos, nq, l)[..nq]);
    v.copy_from_slice(&lane(qvel, nv, l)[..nv]);
}

/// Reads `stepper`'s state into lane `l` (at the start, and after its scalar substep).
#[inline(always)]
fn take_from_stepper<const W: usize>(
    stepper: &mut PlanarStepper,
    qpos: &mut LaneVector<W>,
    qvel: &mut LaneVector<W>,
    l: usize,
) {
    let (q, v, _) = stepper.state_mut();
    put(qpos, q, l);
    put(qvel, v, l);
}
