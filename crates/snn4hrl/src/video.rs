//! Videos of what a run learned (`snn4hrl video`, `snn4hrl.video`), rendered with MuJoCo's
//! offscreen renderer and encoded as H.264 MP4 by Debian's `ffmpeg` (which `scripts/setup.sh`
//! installs):
//!
//! * an SNN run: each latent's rollout from the origin, one after the other;
//! * a flat policy's run: its rollout;
//! * a Multi-policy skill set: each member's rollout the same way;
//! * a hierarchy run: one rollout of its manager on its maze or Gather.
//!
//! Each clip carries a caption: the latent, the member, or the skill the manager chose at that
//! robot step. Skills act by their mean action (a clip shows what the skill does, not its
//! noise); the manager samples its choices as in training. Frames show the task as the sensors
//! see it ([`snn4hrl_envs::Scene`]: a maze from above with its goal, Gather's apples and bombs
//! around the robot; in pre-training the whole path from above), with the path so far drawn as a
//! trail. A clip is
//! rolled out first and then filmed by replaying its robot actions on the bare task it ran on,
//! reset from the same stream: bitwise the same trajectory (checked at every step). The file is
//! written whole or not at all.

use std::fmt;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;
use snn4hrl_algo::sampler::{LatentChoice, PathPolicy, path_rng};
use snn4hrl_algo::trainable::TrainablePolicy;
use snn4hrl_core::{Env, Rng};
use snn4hrl_envs::{Marker, MarkerKind, Renderer, Scene, TaskEnv, View};

use crate::api::Policy;
use crate::config::RunParams;
use crate::error::InputError;
use crate::train::manager;
use crate::visit::lock_for_output;
use crate::{plot, setup, skills};

/// What to film.
#[derive(Clone, Debug)]
pub struct Request {
    /// One latent of an SNN (or member of a skill set) only; `None`: every one.
    pub latent: Option<usize>,
    /// Robot steps per clip (default: the run's path length).
    pub steps: Option<usize>,
    /// A frame every this many robot steps (default: 1 for skills; for a hierarchy as many as
    /// keep the video within 750 frames).
    pub every: Option<usize>,
    /// Frame width in pixels (even; at most 640).
    pub width: usize,
    /// Frame height in pixels (even; at most 480).
    pub height: usize,
    /// Seed of the start states (and of the manager's choices).
    pub seed: u64,
}

impl Default for Request {
    fn default() -> Self {
        Request { latent: None, steps: None, every: None, width: 480, height: 480, seed: 0 }
    }
}

/// A video written.
#[derive(Clone, Debug)]
pub struct Video {
    /// The MP4 file.
    pub path: PathBuf,
    /// Frames in it.
    pub frames: usize,
    /// Frames per second: real time at one frame per robot step.
    pub fps: f64,
    /// A frame every this many robot steps.
    pub every: usize,
    /// The clips' captions, in order.
    pub clips: Vec<String>,
}

/// One line: the file, its frames and length, the clips.
impl fmt::Display for Video {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let speed = if self.every > 1 { format!(", {}× real time", self.every) } else { String::new() };
        write!(
            f,
            "video: {} ({} frames, {:.1} s at {:.0} fps{speed}): {}",
            self.path.display(),
            self.frames,
            self.frames as f64 / self.fps,
            self.fps,
            self.clips.join(", ")
        )
    }
}

/// Films the run or skill set in `dir` into `out` (see the module); holds the directory's lock
/// while the video goes into it, as every writer of a run directory does.
pub fn record(dir: &Path, request: &Request, out: &Path) -> Result<Video> {
    if request.width == 0 || request.height == 0 || request.width % 2 == 1 || request.height % 2 == 1 {
        return Err(InputError::new(format!(
            "a video's frames need an even width and height (H.264), not {}×{}",
            request.width, request.height
        ))
        .into());
    }
    if request.steps == Some(0) || request.every == Some(0) {
        return Err(InputError::new("--steps and --every must be ≥ 1").into());
    }
    if out.extension().is_none_or(|e| e != "mp4") {
        return Err(InputError::new(format!("{}: a video is written as .mp4", out.display())).into());
    }
    let _lock = lock_for_output(dir, out)?;
    let mut film = Film::new(request, out);
    if let Some(members) = skills::members(dir)? {
        let chosen = chosen(request.latent, members.len(), "member")?;
        for i in chosen {
            film.gaussian(&members[i], 0, &format!("policy {i} of {}", members.len()))?;
        }
    } else {
        let params = RunParams::load(dir)?;
        skills::not_a_transition_run(dir, &params)?;
        if params.config.switch_time > 0 {
            if request.latent.is_some() {
                return Err(InputError::new(
                    "--latent picks a skill of an SNN run; a hierarchy's manager picks its own",
                )
                .into());
            }
            film.manager(dir, &params)?;
        } else {
            let k = params.config.num_skills;
            if k == 0 {
                if request.latent.is_some_and(|z| z > 0) {
                    return Err(
                        InputError::new(format!("{} is a flat policy: it has no latents", dir.display())).into()
                    );
                }
                film.gaussian(dir, 0, &format!("{} (flat policy)", params.preset))?;
            } else {
                for z in chosen(request.latent, k, "latent")? {
                    film.gaussian(dir, z, &format!("latent {z} of {k}"))?;
                }
            }
        }
    }
    film.finish()
}

/// The indices a request picks among `n`.
fn chosen(latent: Option<usize>, n: usize, what: &str) -> Result<Vec<usize>, InputError> {
    match latent {
        None => Ok((0..n).collect()),
        Some(z) if z < n => Ok(vec![z]),
        Some(z) => {
            Err(InputError::new(format!("{what} {z} does not exist: there are {n} (0 … {})", n.saturating_sub(1))))
        }
    }
}

/// A video being made: its encoder (started at the first frame) and what it holds so far.
struct Film<'a> {
    request: &'a Request,
    out: &'a Path,
    encoder: Option<Encoder>,
    clips: Vec<String>,
    every: usize,
    fps: f64,
}

impl<'a> Film<'a> {
    fn new(request: &'a Request, out: &'a Path) -> Self {
        Film { request, out, encoder: None, clips: Vec::new(), every: 1, fps: 25.0 }
    }

    /// Renders the current state of `env` as `scene` shows it, captions it and appends it to
    /// the video.
    fn shoot(
        &mut self,
        renderer: &mut Renderer,
        env: &mut TaskEnv,
        scene: &Scene,
        caption: &str,
        dt: f64,
    ) -> Result<()> {
        let mut frame = renderer.frame(env.sim_mut(), scene).map_err(|e| anyhow!("{e}"))?;
        let (w, h) = (self.request.width, self.request.height);
        draw_caption(&mut frame, w, h, caption)?;
        if self.encoder.is_none() {
            self.fps = 1.0 / dt;
            self.encoder = Some(Encoder::start(self.out, w, h, self.fps)?);
        }
        self.encoder.as_mut().expect("started above").push(&frame)
    }

    /// One clip of the Gaussian policy of the run in `dir` under `latent`, by its mean actions
    /// from a start state of its task.
    fn gaussian(&mut self, dir: &Path, latent: usize, caption: &str) -> Result<()> {
        let params = RunParams::load(dir)?;
        let resolved = params.config.resolve()?;
        let mut env = setup::envs(resolved.task, 1)?.pop().expect("one environment");
        let mut policy = Policy::load(dir).map_err(InputError::new)?;
        let steps = self.request.steps.unwrap_or(params.config.max_path_length);
        self.every = self.request.every.unwrap_or(1);
        let start = Rng::stream(&[self.request.seed, latent as u64]);
        let (mut obs, mut next) = (vec![0.0; env.obs_dim()], vec![0.0; env.obs_dim()]);
        let mut action = vec![0.0; env.action_dim()];
        let mut rollout = Rollout { start: start.clone(), actions: Vec::new(), coms: Vec::new() };
        env.reset(&mut start.clone(), &mut obs);
        for _ in 0..steps {
            policy.mean(&obs, latent, &mut action).map_err(InputError::new)?;
            let step = env.step(&action, &mut next);
            std::mem::swap(&mut obs, &mut next);
            rollout.actions.extend_from_slice(&action);
            rollout.coms.push(step.com);
            if step.done {
                break;
            }
        }
        self.replay(dir, &mut env, &rollout, &|_| caption.to_string())?;
        self.clips.push(caption.to_string());
        Ok(())
    }

    /// One rollout of the trained manager of the hierarchy run in `dir`, over its skills.
    fn manager(&mut self, dir: &Path, params: &RunParams) -> Result<()> {
        let (_, trainer) = manager::trained(dir, 1, |_| {})?;
        let resolved = params.config.resolve()?;
        let skills_dir = manager::recorded_skills(dir, params)?;
        let mut env = manager::hier_envs(&resolved, &params.config, &skills_dir, 1)?.0.pop().expect("one env");
        let steps = self.request.steps.unwrap_or(params.config.max_path_length);
        self.every = self.request.every.unwrap_or(steps.div_ceil(750).max(1));
        let actor = trainer.policy.actor(&trainer.params, LatentChoice::Uniform);
        let mut rng = path_rng(self.request.seed, u64::MAX - 3, 0);
        // The task's own reset draws from the stream after the hierarchy's first draw.
        let mut start = rng.clone();
        start.next_u64();
        env.record_trace();
        env.record_actions();
        let (mut obs, mut next) = (vec![0.0; env.obs_dim()], vec![0.0; env.obs_dim()]);
        let mut choice = vec![0.0; trainer.policy.choices()];
        let mut scratch = Default::default();
        env.reset(&mut rng, &mut obs);
        let (mut trace, mut actions, mut ended) = (Vec::new(), Vec::new(), false);
        while trace.len() < steps {
            actor.act(&obs, 0, &mut rng, &mut scratch, &mut choice);
            let step = env.step(&choice, &mut next);
            std::mem::swap(&mut obs, &mut next);
            trace.extend(env.take_trace());
            actions.extend(env.take_actions());
            if step.done {
                ended = trace.len() <= steps;
                break;
            }
            // A random T's path ends at max_path_length robot steps, however long the film.
            if env.path_spent() {
                break;
            }
        }
        trace.truncate(steps);
        actions.truncate(steps * env.inner().action_dim());
        let rollout = Rollout { start, actions, coms: trace.iter().map(|(c, _)| *c).collect() };
        let k = env.num_skills();
        let caption = |t: usize| format!("{} — skill {} of {k}, robot step {t}", params.preset, trace[t].1);
        self.replay(dir, env.inner_mut(), &rollout, &caption)?;
        let mut last = None;
        for (t, (_, skill)) in trace.iter().enumerate() {
            if last != Some(*skill) {
                self.clips.push(format!("skill {skill} from step {t}"));
                last = Some(*skill);
            }
        }
        if ended {
            let what = if params.config.task.starts_with("maze") { "goal reached" } else { "the task ended" };
            self.clips.push(format!("{what} at step {}", trace.len()));
        }
        Ok(())
    }

    /// Films `rollout` by replaying its robot actions on `env`, the task it ran on, reset from
    /// the same stream: bitwise the same trajectory, checked at every step. The path so far is
    /// drawn as a trail; on the pre-training task the camera looks down on the whole path from
    /// above.
    fn replay(
        &mut self,
        dir: &Path,
        env: &mut TaskEnv,
        rollout: &Rollout,
        caption: &dyn Fn(usize) -> String,
    ) -> Result<()> {
        let mut renderer =
            Renderer::new(env.sim_mut(), self.request.width, self.request.height).map_err(|e| anyhow!("{e}"))?;
        let dt = env.sim_mut().step_seconds();
        let (ad, mut obs) = (env.action_dim(), vec![0.0; env.obs_dim()]);
        env.reset(&mut rollout.start.clone(), &mut obs);
        let pretraining = matches!(env, TaskEnv::Pretrain(_));
        let mut path = vec![env.com()];
        path.extend_from_slice(&rollout.coms);
        let fitted = View::over(&path, 1.5);
        for (t, com) in rollout.coms.iter().enumerate() {
            if t % self.every == 0 {
                let mut scene = env.scene();
                if pretraining {
                    scene.view = fitted;
                }
                let gap = path.len().div_ceil(100).max(1);
                scene.markers.extend(path[..=t].iter().step_by(gap).map(|&at| Marker { at, kind: MarkerKind::Trail }));
                self.shoot(&mut renderer, env, &scene, &caption(t), dt)?;
            }
            let step = env.step(&rollout.actions[t * ad..(t + 1) * ad], &mut obs);
            if step.com != *com {
                anyhow::bail!("the replay of {}'s rollout left it at robot step {t}", dir.display());
            }
        }
        Ok(())
    }

    /// Closes the encoder: the file goes into place whole.
    fn finish(self) -> Result<Video> {
        let encoder = self.encoder.ok_or_else(|| InputError::new("nothing to film: no clip has a frame"))?;
        let frames = encoder.frames;
        encoder.finish()?;
        Ok(Video { path: self.out.to_path_buf(), frames, fps: self.fps, every: self.every, clips: self.clips })
    }
}

/// A rollout to film: the stream its task started from, its robot actions (row-major) and the
/// centre of mass after each.
struct Rollout {
    start: Rng,
    actions: Vec<f64>,
    coms: Vec<[f64; 2]>,
}

/// Writes `text` over the top of the RGB frame, white on a dark band.
fn draw_caption(frame: &mut [u8], width: usize, height: usize, text: &str) -> Result<()> {
    plot::ensure_font()?;
    let font_px = (height as f64 / 24.0).clamp(10.0, 22.0);
    let band = (font_px * 1.5) as i32;
    let root = BitMapBackend::with_buffer(frame, (width as u32, height as u32)).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<_>| anyhow!("cannot draw the caption: {e}");
    root.draw(&Rectangle::new([(0, 0), (width as i32, band)], BLACK.mix(0.6).filled())).map_err(err)?;
    let style = ("sans-serif", font_px).into_font().color(&WHITE);
    root.draw(&Text::new(text.to_string(), (band / 4, band / 6), style)).map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// `ffmpeg` turning raw RGB frames on its input into an H.264 MP4, written to a temporary file
/// beside the target and renamed into place when it ends well.
struct Encoder {
    child: Child,
    stdin: Option<ChildStdin>,
    part: PathBuf,
    out: PathBuf,
    frames: usize,
}

impl Encoder {
    fn start(out: &Path, width: usize, height: usize, fps: f64) -> Result<Encoder> {
        let part = out.with_extension("mp4.part");
        if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).with_context(|| format!("cannot create {}", parent.display()))?;
        }
        let mut child = Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s"])
            .arg(format!("{width}x{height}"))
            .arg("-r")
            .arg(format!("{fps}"))
            .args(["-i", "-", "-an", "-c:v", "libx264", "-preset", "medium", "-crf", "28", "-pix_fmt", "yuv420p"])
            .args(["-movflags", "+faststart", "-f", "mp4"])
            .arg(&part)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::NotFound => anyhow!(
                    "ffmpeg not found: videos are encoded by Debian's ffmpeg; run scripts/setup.sh (or apt-get install ffmpeg)"
                ),
                _ => anyhow!("cannot start ffmpeg: {e}"),
            })?;
        let stdin = child.stdin.take();
        Ok(Encoder { child, stdin, part, out: out.to_path_buf(), frames: 0 })
    }

    fn push(&mut self, frame: &[u8]) -> Result<()> {
        let stdin = self.stdin.as_mut().expect("open until finish");
        if let Err(e) = stdin.write_all(frame) {
            return Err(self.failure(&format!("ffmpeg stopped taking frames ({e})")));
        }
        self.frames += 1;
        Ok(())
    }

    /// What ffmpeg said, after it ended; the temporary file is removed.
    fn failure(&mut self, what: &str) -> anyhow::Error {
        self.stdin.take();
        let mut said = String::new();
        if let Some(mut err) = self.child.stderr.take() {
            let _ = err.read_to_string(&mut said);
        }
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.part);
        let said = said.lines().rfind(|l| !l.trim().is_empty()).unwrap_or("").trim();
        anyhow!("{what}: {said}")
    }

    fn finish(mut self) -> Result<()> {
        self.stdin.take();
        let status = self.child.wait().context("waiting for ffmpeg")?;
        if !status.success() {
            return Err(self.failure(&format!("ffmpeg failed ({status})")));
        }
        std::fs::rename(&self.part, &self.out)
            .with_context(|| format!("cannot move the video into place at {}", self.out.display()))
    }
}

impl Drop for Encoder {
    /// A video abandoned half way (an error, a panic) leaves no file behind.
    fn drop(&mut self) {
        if self.stdin.take().is_some() {
            let _ = self.child.kill();
            let _ = self.child.wait();
            let _ = std::fs::remove_file(&self.part);
        }
    }
}
