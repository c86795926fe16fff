//! The long-lived [`Renderer`]: pipelines and reusable GPU buffers; `prepare` then `render`.

use glam::{Vec2, Vec3};
use wgpu::util::DeviceExt;

use super::buffer::GrowBuffer;
use super::camera::Camera;
use super::color::linear_to_srgb;
use super::error::RenderError;
use super::frame::{FrameBuilder, MeshBatch};
use super::gpu_types::{Globals, LineVertex};
use super::mesh::{MeshKind, MeshLibrary, MeshRange};
use super::pipelines::{Pipelines, DEPTH_FORMAT};
use super::scene::DrawScene;
use super::style::RenderStyle;

/// Counts describing the frame prepared last.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Draw calls `render`/`paint` will issue.
    pub draw_calls: u32,
    /// Mesh instances uploaded (solids, handles, markers, vehicle parts).
    pub mesh_instances: u32,
    /// Thick line segments uploaded (grid, edges, path, control polygon).
    pub line_segments: u32,
    /// Overlay vertices uploaded (legend).
    pub overlay_vertices: u32,
    /// How often any GPU buffer was re-created to grow since the renderer was made.
    pub buffer_reallocations: u64,
}

/// Draws a [`DrawScene`] with wgpu into any colour + depth target it is given.
///
/// Create it once per device and target format (eframe's device in the editor, a
/// [`crate::render::HeadlessContext`] off screen); call [`Renderer::prepare`] each frame, then
/// [`Renderer::render`] (which begins its own pass) or [`Renderer::paint`] (into a pass you began,
/// with a [`DEPTH_FORMAT`] depth attachment and the same sample count).
#[derive(Debug)]
pub struct Renderer {
    target_format: wgpu::TextureFormat,
    sample_count: u32,
    style: RenderStyle,
    pipelines: Pipelines,
    bind_group: wgpu::BindGroup,
    globals: wgpu::Buffer,
    mesh_vertices: wgpu::Buffer,
    mesh_indices: wgpu::Buffer,
    mesh_ranges: [MeshRange; 4],
    mesh_instances: GrowBuffer,
    lines: GrowBuffer,
    line_indices: GrowBuffer,
    line_index_segments: u32,
    line_vertices: Vec<LineVertex>,
    overlay: GrowBuffer,
    builder: FrameBuilder,
    opaque_batches: Vec<MeshBatch>,
    translucent_batches: Vec<MeshBatch>,
    line_count: u32,
    overlay_count: u32,
    stats: FrameStats,
}

impl Renderer {
    /// The depth format `paint` expects in the caller's pass.
    pub const DEPTH_FORMAT: wgpu::TextureFormat = DEPTH_FORMAT;

    /// Builds pipelines and buffers for `target_format` with `sample_count` (1 or 4) samples.
    ///
    /// # Errors
    /// [`RenderError::InvalidSampleCount`] for other counts; [`RenderError::Device`] when wgpu
    /// rejects a shader or pipeline.
    pub fn new(
        device: &wgpu::Device,
        target_format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Result<Self, RenderError> {
        if !matches!(sample_count, 1 | 4) {
            return Err(RenderError::InvalidSampleCount(sample_count));
        }
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("quadplan globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("quadplan globals layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("quadplan globals"),
            layout: &bind_group_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("quadplan pipeline layout"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let pipelines = Pipelines::new(device, &layout, target_format, sample_count);
        let library = MeshLibrary::new(32);
        let mesh_vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("quadplan mesh vertices"),
            contents: bytemuck::cast_slice(&library.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let mesh_indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("quadplan mesh indices"),
            contents: bytemuck::cast_slice(&library.indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let renderer = Self {
            target_format,
            sample_count,
            style: RenderStyle::default(),
            pipelines,
            bind_group,
            globals,
            mesh_vertices,
            mesh_indices,
            mesh_ranges: library.ranges,
            mesh_instances: GrowBuffer::new(
                device,
                "quadplan mesh instances",
                wgpu::BufferUsages::VERTEX,
            ),
            lines: GrowBuffer::new(
                device,
                "quadplan line instances",
                wgpu::BufferUsages::VERTEX,
            ),
            line_indices: GrowBuffer::new(
                device,
                "quadplan line indices",
                wgpu::BufferUsages::INDEX,
            ),
            line_index_segments: 0,
            line_vertices: Vec::new(),
            overlay: GrowBuffer::new(
                device,
                "quadplan overlay vertices",
                wgpu::BufferUsages::VERTEX,
            ),
            builder: FrameBuilder::default(),
            opaque_batches: Vec::new(),
            translucent_batches: Vec::new(),
            line_count: 0,
            overlay_count: 0,
            stats: FrameStats::default(),
        };
        match pollster::block_on(scope.pop()) {
            Some(error) => Err(RenderError::Device(error.to_string())),
            None => Ok(renderer),
        }
    }

    /// The colour format the pipelines were built for.
    #[must_use]
    pub fn target_format(&self) -> wgpu::TextureFormat {
        self.target_format
    }

    /// The MSAA sample count the pipelines were built for.
    #[must_use]
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    /// The current look.
    #[must_use]
    pub fn style(&self) -> &RenderStyle {
        &self.style
    }

    /// Replaces the look; takes effect at the next [`Renderer::prepare`].
    pub fn set_style(&mut self, style: RenderStyle) {
        self.style = style;
    }

    /// Counts of the frame prepared last.
    #[must_use]
    pub fn stats(&self) -> FrameStats {
        self.stats
    }

    /// The clear colour `render` uses, as wgpu wants it for this target format.
    #[must_use]
    pub fn clear_color(&self) -> wgpu::Color {
        let c = self.style.background;
        let encode = |x: f32| {
            if self.target_format.is_srgb() {
                f64::from(x)
            } else {
                f64::from(linear_to_srgb(x))
            }
        };
        wgpu::Color {
            r: encode(c.x),
            g: encode(c.y),
            b: encode(c.z),
            a: 1.0,
        }
    }

    /// Builds and uploads the frame: uniforms and instance buffers (grown only when too small).
    ///
    /// `viewport_size` is the target's size in pixels; zero sizes draw nothing.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &DrawScene,
        camera: &Camera,
        viewport_size: [u32; 2],
    ) -> FrameStats {
        let viewport = Vec2::new(viewport_size[0] as f32, viewport_size[1] as f32);
        let aspect = viewport.x / viewport.y.max(1.0);
        let globals = Globals {
            clip_from_world: camera.clip_from_world(aspect).to_cols_array_2d(),
            eye: camera.eye().extend(1.0).to_array(),
            light_direction: light_direction(camera).extend(0.0).to_array(),
            viewport: [
                viewport.x.max(1.0),
                viewport.y.max(1.0),
                1.0 / viewport.x.max(1.0),
                1.0 / viewport.y.max(1.0),
            ],
            lighting: [
                self.style.ambient,
                self.style.diffuse,
                self.style.rim,
                if self.target_format.is_srgb() {
                    0.0
                } else {
                    1.0
                },
            ],
            line_params: [if self.sample_count > 1 { 0.0 } else { 0.5 }, 0.0, 0.0, 0.0],
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));

        let data = self.builder.build(scene, camera, viewport, &self.style);
        self.mesh_instances
            .write(device, queue, bytemuck::cast_slice(&data.mesh_instances));
        self.line_vertices.clear();
        self.line_vertices.reserve(data.lines.len() * 4);
        for line in &data.lines {
            self.line_vertices.extend(LineVertex::corners(line));
        }
        self.lines
            .write(device, queue, bytemuck::cast_slice(&self.line_vertices));
        let segments = data.lines.len() as u32;
        if segments > self.line_index_segments {
            // The index pattern only depends on the count: rewritten only when it grows.
            let capacity = segments.next_power_of_two().max(1024);
            let indices: Vec<u32> = (0..capacity)
                .flat_map(|i| {
                    let v = 4 * i;
                    [v, v + 1, v + 2, v, v + 2, v + 3]
                })
                .collect();
            self.line_indices
                .write(device, queue, bytemuck::cast_slice(&indices));
            self.line_index_segments = capacity;
        }
        self.overlay
            .write(device, queue, bytemuck::cast_slice(&data.overlay));
        self.opaque_batches.clone_from(&data.opaque_batches);
        self.translucent_batches
            .clone_from(&data.translucent_batches);
        let empty = viewport_size[0] == 0 || viewport_size[1] == 0;
        self.line_count = if empty { 0 } else { data.lines.len() as u32 };
        self.overlay_count = if empty { 0 } else { data.overlay.len() as u32 };
        if empty {
            self.opaque_batches.clear();
            self.translucent_batches.clear();
        }
        let draw_calls = self.opaque_batches.len() as u32
            + 2 * self.translucent_batches.len() as u32
            + u32::from(self.line_count > 0)
            + u32::from(self.overlay_count > 0);
        self.stats = FrameStats {
            draw_calls,
            mesh_instances: data.mesh_instances.len() as u32,
            line_segments: data.lines.len() as u32,
            overlay_vertices: data.overlay.len() as u32,
            buffer_reallocations: self.mesh_instances.reallocations()
                + self.lines.reallocations()
                + self.line_indices.reallocations()
                + self.overlay.reallocations(),
        };
        self.stats
    }

    /// Begins a render pass that clears `color_view` and `depth_view`, draws the prepared frame,
    /// and resolves into `resolve_target` when `color_view` is multisampled.
    pub fn render(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        color_view: &wgpu::TextureView,
        resolve_target: Option<&wgpu::TextureView>,
        depth_view: &wgpu::TextureView,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("quadplan scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color_view,
                depth_slice: None,
                resolve_target,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(self.clear_color()),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        self.paint(&mut pass);
    }

    /// Draws the prepared frame into a pass the caller began (same format, sample count, with depth).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(0, &self.bind_group, &[]);
        if let Some(instances) = self.mesh_instances.slice() {
            pass.set_vertex_buffer(0, self.mesh_vertices.slice(..));
            pass.set_vertex_buffer(1, instances);
            pass.set_index_buffer(self.mesh_indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.set_pipeline(&self.pipelines.mesh_opaque);
            for batch in &self.opaque_batches {
                self.draw_batch(pass, batch);
            }
        }
        if self.line_count > 0 {
            if let (Some(lines), Some(indices)) = (self.lines.slice(), self.line_indices.slice()) {
                pass.set_pipeline(&self.pipelines.lines);
                pass.set_vertex_buffer(0, lines);
                pass.set_index_buffer(indices, wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..6 * self.line_count, 0, 0..1);
            }
        }
        if !self.translucent_batches.is_empty() {
            if let Some(instances) = self.mesh_instances.slice() {
                pass.set_vertex_buffer(0, self.mesh_vertices.slice(..));
                pass.set_vertex_buffer(1, instances);
                pass.set_index_buffer(self.mesh_indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.set_pipeline(&self.pipelines.mesh_translucent_back);
                for batch in &self.translucent_batches {
                    self.draw_batch(pass, batch);
                }
                pass.set_pipeline(&self.pipelines.mesh_translucent_front);
                for batch in &self.translucent_batches {
                    self.draw_batch(pass, batch);
                }
            }
        }
        if self.overlay_count > 0 {
            if let Some(overlay) = self.overlay.slice() {
                pass.set_pipeline(&self.pipelines.overlay);
                pass.set_vertex_buffer(0, overlay);
                pass.draw(0..self.overlay_count, 0..1);
            }
        }
    }

    fn draw_batch(&self, pass: &mut wgpu::RenderPass<'_>, batch: &MeshBatch) {
        let range = self.mesh_range(batch.mesh);
        pass.draw_indexed(
            range.first_index..range.first_index + range.index_count,
            range.base_vertex,
            batch.first_instance..batch.first_instance + batch.instance_count,
        );
    }

    fn mesh_range(&self, kind: MeshKind) -> MeshRange {
        self.mesh_ranges
            .get(kind.index())
            .copied()
            .unwrap_or_default()
    }
}

/// A light from the upper left behind the viewer, tilted towards world up so tops are bright.
fn light_direction(camera: &Camera) -> Vec3 {
    let toward =
        -0.45 * camera.right() + 0.45 * camera.up() + 0.6 * camera.eye_direction() + 0.6 * Vec3::Z;
    toward.try_normalize().unwrap_or(Vec3::Z)
}
