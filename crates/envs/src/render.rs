//! Frames of a simulation with MuJoCo's offscreen renderer (EGL, headless; feature `render`).
//!
//! The camera follows the robot's root body from above and behind it (elevation −45°, 5 away:
//! the Swimmer and the Snake fill a third of the frame, a maze's walls show around them), as a
//! video of a skill wants. Frames are RGB rows from the top, `height × width × 3` bytes.

use mujoco_rs::prelude::MjvCamera;
use mujoco_rs::renderer::MjRenderer;

use crate::{EnvError, Sim};

/// An offscreen renderer for the simulations of one model.
pub struct Renderer {
    inner: MjRenderer,
    width: usize,
    height: usize,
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
        let mut camera = MjvCamera::new_tracking(sim.root_body());
        camera.distance = 5.0;
        camera.elevation = -45.0;
        camera.azimuth = 90.0;
        let inner = MjRenderer::builder()
            .width(width as u32)
            .height(height as u32)
            .camera(camera)
            .build(sim.model())
            .map_err(|e| EnvError::Render(e.to_string()))?;
        Ok(Renderer { inner, width, height })
    }

    /// `(width, height)` of the frames.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The frame of `sim`'s current state.
    pub fn frame(&mut self, sim: &mut Sim) -> Result<Vec<u8>, EnvError> {
        let render = |e: mujoco_rs::renderer::RendererError| EnvError::Render(e.to_string());
        self.inner.sync_data(sim.data_mut()).map_err(render)?;
        self.inner.render().map_err(render)?;
        let rgb = self.inner.rgb_flat().ok_or_else(|| EnvError::Render("no RGB image".into()))?;
        Ok(rgb.to_vec())
    }
}
