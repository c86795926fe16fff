//! Render pipelines: opaque and translucent solids, thick lines, the 2D overlay.

use std::borrow::Cow;

use super::gpu_types::{LineVertex, MeshInstance, OverlayVertex};
use super::mesh::MeshVertex;

/// Depth buffer format the renderer draws with.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

const COMMON_WGSL: &str = include_str!("../../shaders/common.wgsl");
const MESH_WGSL: &str = include_str!("../../shaders/mesh.wgsl");
const LINE_WGSL: &str = include_str!("../../shaders/line.wgsl");
const OVERLAY_WGSL: &str = include_str!("../../shaders/overlay.wgsl");

const MESH_VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
const MESH_INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 8] = wgpu::vertex_attr_array![
    2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
    6 => Float32x4, 7 => Float32x4, 8 => Float32x4, 9 => Float32x4
];
const LINE_ATTRIBUTES: [wgpu::VertexAttribute; 7] = wgpu::vertex_attr_array![
    0 => Float32x3, 1 => Float32, 2 => Float32x3, 3 => Float32, 4 => Unorm8x4, 5 => Unorm8x4,
    6 => Uint32
];
const OVERLAY_ATTRIBUTES: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4];

/// All pipelines of the renderer, for one target format and sample count.
#[derive(Debug)]
pub struct Pipelines {
    /// Opaque lit solids (depth write on, back faces culled).
    pub mesh_opaque: wgpu::RenderPipeline,
    /// Back faces of translucent solids (blended, no depth write).
    pub mesh_translucent_back: wgpu::RenderPipeline,
    /// Front faces of translucent solids (blended, no depth write).
    pub mesh_translucent_front: wgpu::RenderPipeline,
    /// Thick screen-space lines (opaque, depth write on).
    pub lines: wgpu::RenderPipeline,
    /// 2D overlay (blended, no depth test).
    pub overlay: wgpu::RenderPipeline,
}

fn shader(device: &wgpu::Device, label: &str, body: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(Cow::Owned(format!("{COMMON_WGSL}\n{body}"))),
    })
}

/// What differs between the pipelines built by [`Pipelines::new`].
struct Variant<'a> {
    label: &'a str,
    module: &'a wgpu::ShaderModule,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    cull_mode: Option<wgpu::Face>,
    depth_write: bool,
    depth_compare: wgpu::CompareFunction,
    blend: Option<wgpu::BlendState>,
    alpha_to_coverage: bool,
}

impl Pipelines {
    /// Builds every pipeline for `target_format` with `sample_count` samples and [`DEPTH_FORMAT`] depth.
    #[must_use]
    pub fn new(
        device: &wgpu::Device,
        layout: &wgpu::PipelineLayout,
        target_format: wgpu::TextureFormat,
        sample_count: u32,
    ) -> Self {
        let mesh = shader(device, "quadplan mesh shader", MESH_WGSL);
        let line = shader(device, "quadplan line shader", LINE_WGSL);
        let overlay = shader(device, "quadplan overlay shader", OVERLAY_WGSL);

        let mesh_buffers = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<MeshVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &MESH_VERTEX_ATTRIBUTES,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<MeshInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &MESH_INSTANCE_ATTRIBUTES,
            }),
        ];
        let line_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<LineVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &LINE_ATTRIBUTES,
        })];
        let overlay_buffers = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<OverlayVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &OVERLAY_ATTRIBUTES,
        })];

        let build = |v: Variant<'_>| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(v.label),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: v.module,
                    entry_point: Some("vs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    buffers: v.buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    strip_index_format: None,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode: v.cull_mode,
                    unclipped_depth: false,
                    polygon_mode: wgpu::PolygonMode::Fill,
                    conservative: false,
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(v.depth_write),
                    depth_compare: Some(v.depth_compare),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: sample_count,
                    mask: !0,
                    alpha_to_coverage_enabled: v.alpha_to_coverage,
                },
                fragment: Some(wgpu::FragmentState {
                    module: v.module,
                    entry_point: Some("fs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    // Alpha is never written: the picture stays opaque wherever it was cleared opaque.
                    targets: &[Some(wgpu::ColorTargetState {
                        format: target_format,
                        blend: v.blend,
                        write_mask: wgpu::ColorWrites::COLOR,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };

        let blend = Some(wgpu::BlendState::ALPHA_BLENDING);
        let multisampled = sample_count > 1;
        Self {
            mesh_opaque: build(Variant {
                label: "quadplan opaque meshes",
                module: &mesh,
                buffers: &mesh_buffers,
                cull_mode: Some(wgpu::Face::Back),
                depth_write: true,
                depth_compare: wgpu::CompareFunction::Less,
                blend: None,
                alpha_to_coverage: false,
            }),
            mesh_translucent_back: build(Variant {
                label: "quadplan translucent back faces",
                module: &mesh,
                buffers: &mesh_buffers,
                cull_mode: Some(wgpu::Face::Front),
                depth_write: false,
                depth_compare: wgpu::CompareFunction::Less,
                blend,
                alpha_to_coverage: false,
            }),
            mesh_translucent_front: build(Variant {
                label: "quadplan translucent front faces",
                module: &mesh,
                buffers: &mesh_buffers,
                cull_mode: Some(wgpu::Face::Back),
                depth_write: false,
                depth_compare: wgpu::CompareFunction::Less,
                blend,
                alpha_to_coverage: false,
            }),
            lines: build(Variant {
                label: "quadplan lines",
                module: &line,
                buffers: &line_buffers,
                cull_mode: None,
                depth_write: true,
                depth_compare: wgpu::CompareFunction::LessEqual,
                blend: None,
                alpha_to_coverage: multisampled,
            }),
            overlay: build(Variant {
                label: "quadplan overlay",
                module: &overlay,
                buffers: &overlay_buffers,
                cull_mode: None,
                depth_write: false,
                depth_compare: wgpu::CompareFunction::Always,
                blend,
                alpha_to_coverage: false,
            }),
        }
    }
}
