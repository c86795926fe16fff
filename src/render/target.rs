//! The textures one view renders into: optional MSAA colour, the single-sample output, depth.

use super::error::RenderError;
use super::pipelines::DEPTH_FORMAT;

/// Colour and depth textures of one size for the [`crate::render::Renderer`].
///
/// `output` is single-sampled and can be copied from (read back) and sampled (shown by the
/// editor as an image). With `sample_count > 1` the scene is drawn into a multisampled colour
/// texture and resolved into `output`.
#[derive(Debug)]
pub struct RenderTargets {
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
    sample_count: u32,
    output: wgpu::Texture,
    output_view: wgpu::TextureView,
    msaa_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
}

impl RenderTargets {
    /// Creates the textures.
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`] when a side is 0 or beyond `device.limits().max_texture_dimension_2d`;
    /// [`RenderError::InvalidSampleCount`] for sample counts other than 1 and 4.
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Result<Self, RenderError> {
        let max = device.limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::InvalidSize { width, height, max });
        }
        if !matches!(sample_count, 1 | 4) {
            return Err(RenderError::InvalidSampleCount(sample_count));
        }
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label: &str, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let output = texture(
            "quadplan output",
            format,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let msaa_view = (sample_count > 1).then(|| {
            texture(
                "quadplan msaa colour",
                format,
                sample_count,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&wgpu::TextureViewDescriptor::default())
        });
        // RENDER_ATTACHMENT only: a multisampled depth texture that may also be bound
        // fails silently on wgpu's GL backend.
        let depth = texture(
            "quadplan depth",
            DEPTH_FORMAT,
            sample_count,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        Ok(Self {
            width,
            height,
            format,
            sample_count,
            output_view: output.create_view(&wgpu::TextureViewDescriptor::default()),
            output,
            msaa_view,
            depth_view: depth.create_view(&wgpu::TextureViewDescriptor::default()),
        })
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// `[width, height]` in pixels.
    #[must_use]
    pub fn size(&self) -> [u32; 2] {
        [self.width, self.height]
    }

    /// Colour format.
    #[must_use]
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// MSAA sample count.
    #[must_use]
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// The single-sampled result texture.
    #[must_use]
    pub fn output_texture(&self) -> &wgpu::Texture {
        &self.output
    }

    /// A view of the single-sampled result.
    #[must_use]
    pub fn output_view(&self) -> &wgpu::TextureView {
        &self.output_view
    }

    /// `(color_view, resolve_target)` to pass to [`crate::render::Renderer::render`].
    #[must_use]
    pub fn color_attachment(&self) -> (&wgpu::TextureView, Option<&wgpu::TextureView>) {
        match &self.msaa_view {
            Some(msaa) => (msaa, Some(&self.output_view)),
            None => (&self.output_view, None),
        }
    }

    /// The depth view.
    #[must_use]
    pub fn depth_view(&self) -> &wgpu::TextureView {
        &self.depth_view
    }
}
