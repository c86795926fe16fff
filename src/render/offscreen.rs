//! Rendering without a window: a headless device, an off-screen target and its readback.

use std::sync::mpsc;

use super::camera::Camera;
use super::error::RenderError;
use super::picture::RenderedImage;
use super::renderer::Renderer;
use super::scene::DrawScene;
use super::target::RenderTargets;

/// How to get an adapter on a machine without a GPU.
const SOFTWARE_HINT: &str = "on a machine without a GPU install a software Vulkan driver \
(Debian/Ubuntu: `apt-get install mesa-vulkan-drivers libvulkan1`, giving lavapipe), or use \
Mesa's OpenGL (llvmpipe) with WGPU_BACKEND=gl";

/// An instance, adapter, device and queue made without a window.
///
/// Backends come from `WGPU_BACKEND` (e.g. `vulkan`, `gl`; all when unset), the power
/// preference from `WGPU_POWER_PREF`; a software (CPU) adapter is accepted.
#[derive(Clone, Debug)]
pub struct HeadlessContext {
    instance: wgpu::Instance,
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
}

impl HeadlessContext {
    /// Finds an adapter and creates a device with the adapter's limits.
    ///
    /// # Errors
    /// [`RenderError::NoAdapter`] (listing what was tried and how to get a software adapter) or
    /// [`RenderError::RequestDevice`].
    pub fn new() -> Result<Self, RenderError> {
        pollster::block_on(Self::new_async())
    }

    /// The async form of [`HeadlessContext::new`].
    ///
    /// # Errors
    /// As [`HeadlessContext::new`].
    pub async fn new_async() -> Result<Self, RenderError> {
        let descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends = descriptor.backends;
        let instance = wgpu::Instance::new(descriptor);
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        };
        let adapter = match instance.request_adapter(&options).await {
            Ok(adapter) => adapter,
            Err(error) => {
                let listed: Vec<String> = instance
                    .enumerate_adapters(backends)
                    .await
                    .iter()
                    .map(|a| describe(&a.get_info()))
                    .collect();
                let env = std::env::var("WGPU_BACKEND").unwrap_or_else(|_| "unset".to_owned());
                return Err(RenderError::NoAdapter {
                    tried: format!(
                        "backends {backends:?} (WGPU_BACKEND={env}); adapters listed: [{}]; request: {error}",
                        listed.join(", ")
                    ),
                    hint: SOFTWARE_HINT.to_owned(),
                });
            }
        };
        let info = adapter.get_info();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("quadplan headless device"),
                required_features: wgpu::Features::empty(),
                required_limits: adapter.limits(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::MemoryUsage,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|e| RenderError::RequestDevice {
                adapter: describe(&info),
                message: e.to_string(),
            })?;
        // Errors outside an error scope are logged rather than panicking the process.
        device.on_uncaptured_error(std::sync::Arc::new(|error: wgpu::Error| {
            log::error!("wgpu error: {error}");
        }));
        log::info!("rendering with {}", describe(&info));
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            info,
        })
    }

    /// The adapter's name, backend, type and driver.
    #[must_use]
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// One line naming the adapter, e.g. `llvmpipe (LLVM 15.0.6) (Vulkan, Cpu)`.
    #[must_use]
    pub fn adapter_summary(&self) -> String {
        describe(&self.info)
    }

    /// The wgpu instance.
    #[must_use]
    pub fn instance(&self) -> &wgpu::Instance {
        &self.instance
    }

    /// The adapter.
    #[must_use]
    pub fn adapter(&self) -> &wgpu::Adapter {
        &self.adapter
    }

    /// The device.
    #[must_use]
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue.
    #[must_use]
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// The MSAA sample count to use for `format`: `QUADPLAN_MSAA=1|4` when set, else 4 where
    /// the adapter supports it for the colour format and [`Renderer::DEPTH_FORMAT`], else 1.
    ///
    /// On wgpu's GL backend a multisampled depth texture that is also `TEXTURE_BINDING` renders
    /// nothing; [`RenderTargets`] gives depth `RENDER_ATTACHMENT` usage only, which works there,
    /// and [`OffscreenRenderer`] falls back to 1 sample should an image still come back empty.
    #[must_use]
    pub fn sample_count_for(&self, format: wgpu::TextureFormat) -> u32 {
        match std::env::var("QUADPLAN_MSAA").as_deref() {
            Ok("1") => return 1,
            Ok("4") => return 4,
            _ => {}
        }
        let color = self.adapter.get_texture_format_features(format);
        let depth = self
            .adapter
            .get_texture_format_features(Renderer::DEPTH_FORMAT);
        if color.flags.sample_count_supported(4) && depth.flags.sample_count_supported(4) {
            4
        } else {
            1
        }
    }
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
}

/// An off-screen colour + depth target of a fixed size with a readback buffer.
#[derive(Debug)]
pub struct OffscreenTarget {
    targets: RenderTargets,
    readback: wgpu::Buffer,
    padded_bytes_per_row: u32,
}

impl OffscreenTarget {
    /// The colour format of off-screen images (sRGB-encoded RGBA8).
    pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

    /// Creates a `width` x `height` target with `sample_count` (1 or 4) samples.
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`] for 0 or more than `device.limits().max_texture_dimension_2d`
    /// pixels a side; [`RenderError::InvalidSampleCount`].
    pub fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        sample_count: u32,
    ) -> Result<Self, RenderError> {
        let targets = RenderTargets::new(device, width, height, Self::FORMAT, sample_count)?;
        let padded_bytes_per_row = padded_bytes_per_row(width);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("quadplan readback"),
            size: u64::from(padded_bytes_per_row) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Self {
            targets,
            readback,
            padded_bytes_per_row,
        })
    }

    /// The colour and depth textures (e.g. to sample the output in a UI).
    #[must_use]
    pub fn targets(&self) -> &RenderTargets {
        &self.targets
    }

    /// `[width, height]` in pixels.
    #[must_use]
    pub fn size(&self) -> [u32; 2] {
        self.targets.size()
    }

    fn check(&self, renderer: &Renderer) -> Result<(), RenderError> {
        if renderer.sample_count() != self.targets.sample_count()
            || renderer.target_format() != Self::FORMAT
        {
            return Err(RenderError::Device(format!(
                "renderer built for {:?} x{} but the target is {:?} x{}",
                renderer.target_format(),
                renderer.sample_count(),
                Self::FORMAT,
                self.targets.sample_count()
            )));
        }
        Ok(())
    }

    /// Prepares and renders `scene`, submits and waits for the GPU, without reading back.
    ///
    /// # Errors
    /// [`RenderError::Device`] for a GPU validation/out-of-memory error or a mismatched renderer.
    pub fn draw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &mut Renderer,
        scene: &DrawScene,
        camera: &Camera,
    ) -> Result<(), RenderError> {
        self.submit(device, queue, renderer, scene, camera, false)?;
        wait(device)
    }

    /// Prepares, renders and reads back `scene` as an RGBA8 image.
    ///
    /// # Errors
    /// [`RenderError::Device`] for GPU errors, [`RenderError::Readback`] when mapping fails.
    pub fn render(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &mut Renderer,
        scene: &DrawScene,
        camera: &Camera,
    ) -> Result<RenderedImage, RenderError> {
        self.submit(device, queue, renderer, scene, camera, true)?;
        self.read_back(device)
    }

    fn submit(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        renderer: &mut Renderer,
        scene: &DrawScene,
        camera: &Camera,
        copy: bool,
    ) -> Result<(), RenderError> {
        self.check(renderer)?;
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        renderer.prepare(device, queue, scene, camera, self.size());
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("quadplan offscreen frame"),
        });
        let (color, resolve) = self.targets.color_attachment();
        renderer.render(&mut encoder, color, resolve, self.targets.depth_view());
        if copy {
            let [width, height] = self.size();
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: self.targets.output_texture(),
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &self.readback,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(self.padded_bytes_per_row),
                        rows_per_image: Some(height),
                    },
                },
                wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
            );
        }
        queue.submit([encoder.finish()]);
        let memory_error = pollster::block_on(memory.pop());
        let validation_error = pollster::block_on(validation.pop());
        match memory_error.or(validation_error) {
            Some(error) => Err(RenderError::Device(error.to_string())),
            None => Ok(()),
        }
    }

    fn read_back(&self, device: &wgpu::Device) -> Result<RenderedImage, RenderError> {
        let [width, height] = self.size();
        let slice = self.readback.slice(..);
        let (sender, receiver) = mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |result| {
            let _ = sender.send(result);
        });
        wait(device)?;
        receiver
            .recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let row_bytes = width as usize * 4;
        let mut rgba = Vec::with_capacity(row_bytes * height as usize);
        {
            let view = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Readback(format!("{e:?}")))?;
            for row in view.chunks(self.padded_bytes_per_row as usize) {
                let Some(pixels) = row.get(..row_bytes) else {
                    return Err(RenderError::Readback("short row in readback buffer".into()));
                };
                rgba.extend_from_slice(pixels);
            }
        }
        self.readback.unmap();
        RenderedImage::from_rgba(width, height, rgba)
            .ok_or_else(|| RenderError::Readback("readback size mismatch".into()))
    }
}

fn wait(device: &wgpu::Device) -> Result<(), RenderError> {
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map(|_| ())
        .map_err(|e| RenderError::Device(format!("waiting for the GPU: {e}")))
}

/// Bytes per row of a readback of `width` RGBA8 pixels, rounded up to `COPY_BYTES_PER_ROW_ALIGNMENT`.
#[must_use]
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let unpadded = width * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

/// A headless context, a renderer and an off-screen target together: the CLI's one-stop renderer.
#[derive(Debug)]
pub struct OffscreenRenderer {
    context: HeadlessContext,
    renderer: Renderer,
    target: OffscreenTarget,
}

impl OffscreenRenderer {
    /// Creates a device from the environment and a `width` x `height` target.
    ///
    /// # Errors
    /// As [`HeadlessContext::new`], [`Renderer::new`] and [`OffscreenTarget::new`].
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        Self::with_context(HeadlessContext::new()?, width, height)
    }

    /// Like [`OffscreenRenderer::new`] on an existing context (contexts are cheap to clone).
    ///
    /// # Errors
    /// As [`Renderer::new`] and [`OffscreenTarget::new`].
    pub fn with_context(
        context: HeadlessContext,
        width: u32,
        height: u32,
    ) -> Result<Self, RenderError> {
        let samples = context.sample_count_for(OffscreenTarget::FORMAT);
        let target = OffscreenTarget::new(context.device(), width, height, samples)?;
        let renderer = Renderer::new(context.device(), OffscreenTarget::FORMAT, samples)?;
        Ok(Self {
            context,
            renderer,
            target,
        })
    }

    /// Renders and reads back one image.
    ///
    /// # Errors
    /// As [`OffscreenTarget::render`].
    pub fn render(
        &mut self,
        scene: &DrawScene,
        camera: &Camera,
    ) -> Result<RenderedImage, RenderError> {
        let image = self.target.render(
            self.context.device(),
            self.context.queue(),
            &mut self.renderer,
            scene,
            camera,
        )?;
        // The clear colour is opaque, so an all-zero image means the driver dropped the pass
        // (seen with multisampled depth on GL): retry once without MSAA.
        if self.renderer.sample_count() > 1 && image.pixels().all(|p| p == [0; 4]) {
            log::warn!(
                "{} returned an empty MSAA image; falling back to 1 sample",
                self.context.adapter_summary()
            );
            let style = self.renderer.style().clone();
            let [width, height] = self.size();
            self.renderer = Renderer::new(self.context.device(), OffscreenTarget::FORMAT, 1)?;
            self.renderer.set_style(style);
            self.target = OffscreenTarget::new(self.context.device(), width, height, 1)?;
            return self.target.render(
                self.context.device(),
                self.context.queue(),
                &mut self.renderer,
                scene,
                camera,
            );
        }
        Ok(image)
    }

    /// Renders and waits for the GPU without reading back (for timing).
    ///
    /// # Errors
    /// As [`OffscreenTarget::draw`].
    pub fn draw(&mut self, scene: &DrawScene, camera: &Camera) -> Result<(), RenderError> {
        self.target.draw(
            self.context.device(),
            self.context.queue(),
            &mut self.renderer,
            scene,
            camera,
        )
    }

    /// Replaces the target with one of a new size (the renderer is kept).
    ///
    /// # Errors
    /// As [`OffscreenTarget::new`].
    pub fn resize(&mut self, width: u32, height: u32) -> Result<(), RenderError> {
        self.target = OffscreenTarget::new(
            self.context.device(),
            width,
            height,
            self.renderer.sample_count(),
        )?;
        Ok(())
    }

    /// `[width, height]` in pixels.
    #[must_use]
    pub fn size(&self) -> [u32; 2] {
        self.target.size()
    }

    /// Aspect ratio width / height, for [`Camera::frame_bounds`].
    #[must_use]
    pub fn aspect(&self) -> f32 {
        let [w, h] = self.size();
        w as f32 / h.max(1) as f32
    }

    /// The context (device, queue, adapter).
    #[must_use]
    pub fn context(&self) -> &HeadlessContext {
        &self.context
    }

    /// The renderer (e.g. to change its style).
    pub fn renderer_mut(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// The renderer.
    #[must_use]
    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// Which adapter renders.
    #[must_use]
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        self.context.adapter_info()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_padded_to_256_bytes() {
        assert_eq!(padded_bytes_per_row(1), 256);
        assert_eq!(padded_bytes_per_row(64), 256);
        assert_eq!(padded_bytes_per_row(65), 512);
        assert_eq!(padded_bytes_per_row(320), 1280);
    }
}
