//! Frames of a simulation with MuJoCo's offscreen renderer (EGL, headless; feature `render`).
//!
//! A frame shows a [`Scene`]: the camera of its [`View`] (following the robot, or over a whole
//! maze), and its markers (Gather's apples and bombs) added to MuJoCo's scene as decorations,
//! which the physics never sees. Frames are RGB rows from the top, `height × width × 3` bytes.

use mujoco_rs::mujoco_c::mjtGeom;
use mujoco_rs::prelude::MjvCamera;
use mujoco_rs::renderer::MjRenderer;

use crate::scene::{Scene, View};
use crate::{EnvError, Sim};

/// Decorations a frame can hold: Gather's 16 objects, a trail of 100 dots, and room to spare.
const MAX_MARKERS: usize = 128;

/// An offscreen renderer for the simulations of one model.
pub struct Renderer {
    inner: MjRenderer,
    width: usize,
    height: usize,
    root_body: usize,
}

impl Renderer {
    /// A renderer of `width × height` frames for `sim`'s model; at most the model's offscreen
    /// buffer (MuJoCo's default 640 × 480).
    pub fn new(sim: &Sim, width: usize, height: usize) -> Result<Renderer, EnvError> {
        let global = &sim.model().vis().global;
        let (max_w, max_h) = (global.offwidth.max(0) as usize, global.offheight.max(0) as usize);
        if width == 0 || height == 0 || width > max_w || height > max_h {
            return Err(EnvError::Render(format!(
                "a frame must be 1×1 to {max_w}×{max_h} (the model's offscreen buffer), not {width}×{height}"
            )));
        }
        let inner = MjRenderer::builder()
            .width(width as u32)
            .height(height as u32)
            .num_visual_user_geom(MAX_MARKERS as u32)
            .build(sim.model())
            .map_err(|e| {
                EnvError::Render(format!(
                    "no offscreen renderer could start ({e}): it needs EGL and a GL driver such as Mesa's, which scripts/setup.sh installs"
                ))
            })?;
        Ok(Renderer { inner, width, height, root_body: sim.root_body() })
    }

    /// `(width, height)` of the frames.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The frame of `sim`'s current state, showing `scene`.
    pub fn frame(&mut self, sim: &mut Sim, scene: &Scene) -> Result<Vec<u8>, EnvError> {
        let render = |e: mujoco_rs::renderer::RendererError| EnvError::Render(e.to_string());
        let camera = self.camera(sim, &scene.view);
        self.inner.set_camera(camera);
        let user = self.inner.user_scene_mut();
        user.clear_geom();
        for m in scene.markers.iter().take(MAX_MARKERS) {
            let r = m.kind.radius();
            let (pos, size) = ([m.at[0], m.at[1], r], [r; 3]);
            // SAFETY: a sphere made by mjv_initGeom has no material and no texture (`matid` and
            // `texid` −1) and is neither a flex nor a skin, so the renderer reads no index of
            // it; the scene has room for MAX_MARKERS (`num_visual_user_geom` above).
            #[allow(unsafe_code)]
            unsafe {
                user.create_geom(mjtGeom::mjGEOM_SPHERE, Some(size), Some(pos), None, Some(m.kind.rgba()));
            }
        }
        self.inner.sync_data(sim.data_mut()).map_err(render)?;
        self.inner.render().map_err(render)?;
        let rgb = self.inner.rgb_flat().ok_or_else(|| EnvError::Render("no RGB image".into()))?;
        Ok(rgb.to_vec())
    }

    /// MuJoCo's camera for `view`.
    fn camera(&self, sim: &Sim, view: &View) -> MjvCamera {
        match *view {
            View::Follow { distance, elevation } => {
                let mut camera = MjvCamera::new_tracking(self.root_body);
                (camera.distance, camera.elevation, camera.azimuth) = (distance, elevation, 90.0);
                camera
            }
            View::Overhead { centre, distance } => {
                let mut camera = MjvCamera::new_free(sim.model());
                camera.lookat = [centre[0], centre[1], 0.0];
                (camera.distance, camera.elevation, camera.azimuth) = (distance, -90.0, 90.0);
                camera
            }
        }
    }
}
