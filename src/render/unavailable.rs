//! The offscreen renderer of a build without the `render` cargo feature: the same API as
//! `offscreen::OffscreenRenderer`, whose constructor always fails with
//! [`RenderError::NotBuilt`], so that code rendering frames optionally (`evaluate --frames`)
//! compiles in both configurations and reports the missing feature at run time.

use glam::UVec2;

use super::{Camera, FrameInput, RenderError, RgbaImage};

/// No offscreen rendering in this build: [`OffscreenRenderer::new`] always fails.
#[derive(Debug)]
pub struct OffscreenRenderer {
    size: UVec2,
}

impl OffscreenRenderer {
    /// Always [`RenderError::NotBuilt`]: this build has no GPU rendering.
    pub fn new(_width: u32, _height: u32) -> Result<Self, RenderError> {
        Err(RenderError::NotBuilt)
    }

    /// The frame size, pixels (never reached: no renderer can be built).
    pub fn size(&self) -> UVec2 {
        self.size
    }

    /// The adapter's name (never reached: no renderer can be built).
    pub fn describe(&self) -> String {
        "no renderer (built without the `render` feature)".into()
    }

    /// Always [`RenderError::NotBuilt`] (never reached: no renderer can be built).
    pub fn render(
        &mut self,
        _camera: &Camera,
        _frame: &FrameInput,
    ) -> Result<RgbaImage, RenderError> {
        Err(RenderError::NotBuilt)
    }
}
