//! Plain-old-data structures uploaded to the GPU; their layouts match `shaders/*.wgsl`.

use bytemuck::{Pod, Zeroable};
use glam::{Affine3A, Mat3, Mat4, Vec3, Vec4};

use super::color::linear_to_srgb8;

/// Per-frame uniforms (bind group 0, binding 0 in every shader).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Globals {
    /// Clip-from-world transform.
    pub clip_from_world: [[f32; 4]; 4],
    /// Eye position (w unused).
    pub eye: [f32; 4],
    /// Unit direction towards the light (w unused).
    pub light_direction: [f32; 4],
    /// Viewport width, height, 1/width, 1/height (pixels).
    pub viewport: [f32; 4],
    /// Ambient, diffuse, rim strength, 1 when the shader must sRGB-encode its output.
    pub lighting: [f32; 4],
    /// Line alpha threshold below which fragments are discarded (0.5 without MSAA), then unused.
    pub line_params: [f32; 4],
}

/// One instance of a unit mesh (vertex buffer slot 1, per instance).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct MeshInstance {
    /// World-from-mesh transform, column major.
    pub world_from_mesh: [[f32; 4]; 4],
    /// Normal matrix column 0 (xyz) and how much the light shades it (w: 1 lit, 0 flat colour).
    pub normal_x_shading: [f32; 4],
    /// Normal matrix column 1 (xyz) and rim strength factor (w).
    pub normal_y_rim: [f32; 4],
    /// Normal matrix column 2 (xyz); w unused.
    pub normal_z: [f32; 4],
    /// Linear RGBA; alpha below 1 only in the translucent passes.
    pub color: [f32; 4],
}

impl MeshInstance {
    /// An instance with transform `world_from_mesh`, lit, in `color`; `None` if the transform is degenerate.
    #[must_use]
    pub fn new(world_from_mesh: Affine3A, color: Vec4) -> Option<Self> {
        let linear = Mat3::from(world_from_mesh.matrix3);
        let det = linear.determinant();
        if !det.is_finite() || det.abs() < 1e-12 {
            return None;
        }
        let normal = linear.inverse().transpose();
        Some(Self {
            world_from_mesh: Mat4::from(world_from_mesh).to_cols_array_2d(),
            normal_x_shading: normal.x_axis.extend(1.0).to_array(),
            normal_y_rim: normal.y_axis.extend(1.0).to_array(),
            normal_z: normal.z_axis.extend(0.0).to_array(),
            color: color.to_array(),
        })
    }

    /// Sets how much the directional light shades the instance (0 = flat colour).
    #[must_use]
    pub fn with_shading(mut self, shading: f32) -> Self {
        self.normal_x_shading[3] = shading;
        self
    }

    /// The instance's centre in the world (translation of its transform).
    #[must_use]
    pub fn center(&self) -> Vec3 {
        let c = self.world_from_mesh[3];
        Vec3::new(c[0], c[1], c[2])
    }
}

/// One screen-space thick line segment (CPU side; uploaded as four [`LineVertex`] corners).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct LineInstance {
    /// Start point (world).
    pub start: [f32; 3],
    /// Width in pixels.
    pub width_px: f32,
    /// End point (world).
    pub end: [f32; 3],
    /// Depth bias towards the camera, in clip-space depth units times w (0 for none).
    pub depth_bias: f32,
    /// Linear RGBA at the start.
    pub start_color: [f32; 4],
    /// Linear RGBA at the end.
    pub end_color: [f32; 4],
}

impl LineInstance {
    /// A segment of one colour.
    #[must_use]
    pub fn new(start: Vec3, end: Vec3, width_px: f32, color: Vec4) -> Self {
        Self::gradient(start, end, width_px, color, color)
    }

    /// A segment whose colour blends from `start_color` to `end_color`.
    #[must_use]
    pub fn gradient(
        start: Vec3,
        end: Vec3,
        width_px: f32,
        start_color: Vec4,
        end_color: Vec4,
    ) -> Self {
        Self {
            start: start.to_array(),
            width_px,
            end: end.to_array(),
            depth_bias: 0.0,
            start_color: start_color.to_array(),
            end_color: end_color.to_array(),
        }
    }
}

/// One corner of a line segment's quad as uploaded: four per segment, drawn with an index buffer.
///
/// Lines are expanded to plain vertices rather than drawn instanced: software rasterisers
/// (llvmpipe/lavapipe) pay a large cost per instance, which made 60,000 instanced segments
/// take ~0.4 s a frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct LineVertex {
    /// Segment start (world).
    pub start: [f32; 3],
    /// Width in pixels.
    pub width_px: f32,
    /// Segment end (world).
    pub end: [f32; 3],
    /// Depth bias towards the camera (see [`LineInstance::depth_bias`]).
    pub depth_bias: f32,
    /// Start colour, sRGB-encoded RGBA8 (decoded in the shader).
    pub start_color: [u8; 4],
    /// End colour, sRGB-encoded RGBA8.
    pub end_color: [u8; 4],
    /// Which corner of the quad: 0 start/−side, 1 end/−side, 2 end/+side, 3 start/+side.
    pub corner: u32,
}

impl LineVertex {
    /// The four corners of `line`.
    #[must_use]
    pub fn corners(line: &LineInstance) -> [Self; 4] {
        let start_color = linear_to_srgb8(Vec4::from(line.start_color));
        let end_color = linear_to_srgb8(Vec4::from(line.end_color));
        [0, 1, 2, 3].map(|corner| Self {
            start: line.start,
            width_px: line.width_px,
            end: line.end,
            depth_bias: line.depth_bias,
            start_color,
            end_color,
            corner,
        })
    }
}

/// One vertex of the 2D overlay (legend), in pixels from the top-left corner.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct OverlayVertex {
    /// Position (pixels, top-left origin).
    pub position_px: [f32; 2],
    /// Linear RGBA.
    pub color: [f32; 4],
}
