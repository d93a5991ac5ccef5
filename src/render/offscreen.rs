//! Offscreen rendering (feature `render`): a frame into an RGBA8 texture, read back to memory
//! as an [`RgbaImage`] (PNG output in [`super::image`]).
//!
//! The target is `Rgba8Unorm` (not sRGB), so a colour of the [`Palette`](super::Palette)
//! arrives in the image as `round(255 · c)` and tests can compare pixels exactly.
//!
//! ```no_run
//! use std::sync::Arc;
//! use blendchair::render::{Camera, FrameInput, OffscreenRenderer};
//! let scene = Arc::new(blendchair::scene::Scene::load("scenes/open_doorway.ron").unwrap());
//! let frame = FrameInput::from_scene(scene.clone(), Default::default(), scene.start);
//! let mut r = OffscreenRenderer::new(1280, 720).unwrap();
//! let camera = Camera::fit_scene(&scene, r.size());
//! r.render(&camera, &frame).unwrap().write_png("frame.png".as_ref()).unwrap();
//! ```

use glam::UVec2;

pub use super::image::RgbaImage;
use super::{Camera, FrameInput, Gpu, RenderError, SceneRenderer, Style};

/// The offscreen target's format.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Renders frames into an offscreen texture of a fixed size and reads them back.
pub struct OffscreenRenderer {
    pub gpu: Gpu,
    pub scene: SceneRenderer,
    size: UVec2,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl OffscreenRenderer {
    /// A renderer on a headless adapter (the software one where there is no GPU).
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        Self::with_gpu(Gpu::headless()?, width, height, Style::default())
    }

    /// A renderer on a given GPU context with a given style.
    pub fn with_gpu(gpu: Gpu, width: u32, height: u32, style: Style) -> Result<Self, RenderError> {
        let max = gpu.max_texture_side();
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::Size {
                width,
                height,
                reason: format!("each side must be between 1 and {max} pixels on this adapter"),
            });
        }
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("blendchair offscreen"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (width * 4).div_ceil(align) * align;
        let readback = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("blendchair readback"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let scene = SceneRenderer::new(&gpu.device, FORMAT, style);
        Ok(Self {
            gpu,
            scene,
            size: UVec2::new(width, height),
            texture,
            view,
            readback,
            padded_row,
        })
    }

    /// The frame size, pixels.
    pub fn size(&self) -> UVec2 {
        self.size
    }

    /// The adapter's name and backend (as [`Gpu::describe`]).
    pub fn describe(&self) -> String {
        self.gpu.describe()
    }

    /// Renders one frame and reads it back.
    pub fn render(
        &mut self,
        camera: &Camera,
        frame: &FrameInput,
    ) -> Result<RgbaImage, RenderError> {
        let draw = self
            .scene
            .draw(&self.gpu, &self.view, self.size, camera, frame);
        let mut encoder = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("blendchair readback"),
            });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.size.y),
                },
            },
            wgpu::Extent3d {
                width: self.size.x,
                height: self.size.y,
                depth_or_array_layers: 1,
            },
        );
        self.gpu.queue.submit([draw, encoder.finish()]);
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.gpu
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Gpu(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Gpu(e.to_string()))?
            .map_err(|e| RenderError::Gpu(e.to_string()))?;
        let row = (self.size.x * 4) as usize;
        let mut pixels = Vec::with_capacity(row * self.size.y as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Gpu(e.to_string()))?;
            for y in 0..self.size.y as usize {
                let start = y * self.padded_row as usize;
                pixels.extend_from_slice(&data[start..start + row]);
            }
        }
        self.readback.unmap();
        Ok(RgbaImage {
            width: self.size.x,
            height: self.size.y,
            pixels,
        })
    }
}
