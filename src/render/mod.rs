//! The 3D renderer of quadplan: wgpu + glam only, no UI or planner dependency.
//!
//! Data flows one way: the planner glue fills a [`DrawScene`] (plain data), a long-lived
//! [`Renderer`] turns it into instanced draw calls, and either the editor paints it into its own
//! texture (from eframe's device) or [`OffscreenRenderer`] reads it back as a PNG.
//!
//! ```no_run
//! use quadplan::render::{Camera, DrawScene, OffscreenRenderer};
//! # fn main() -> Result<(), quadplan::render::RenderError> {
//! let scene = DrawScene::default();
//! let mut offscreen = OffscreenRenderer::new(640, 360)?;
//! let camera = Camera::framing(scene.workspace_min, scene.workspace_max, offscreen.aspect());
//! offscreen.render(&scene, &camera)?.write_png("scene.png")?;
//! println!("rendered with {}", offscreen.context().adapter_summary());
//! # Ok(()) }
//! ```

#![warn(missing_docs)]

mod buffer;
mod camera;
mod color;
mod error;
mod font;
mod frame;
mod gpu_types;
mod mesh;
mod offscreen;
mod overlay;
mod picture;
mod pipelines;
mod ray;
mod renderer;
pub mod samples;
mod scene;
mod style;
mod target;
mod vehicle;

pub use buffer::GrowBuffer;
pub use camera::Camera;
pub use color::{linear_to_srgb, linear_to_srgb8, path_color, rotor_color, srgb, srgb_to_linear};
pub use error::RenderError;
pub use frame::{FrameBuilder, FrameData, MeshBatch};
pub use gpu_types::{Globals, LineInstance, LineVertex, MeshInstance, OverlayVertex};
pub use mesh::{MeshKind, MeshLibrary, MeshRange, MeshVertex};
pub use offscreen::{padded_bytes_per_row, HeadlessContext, OffscreenRenderer, OffscreenTarget};
pub use overlay::{legend_vertices, LegendLayout};
pub use picture::RenderedImage;
pub use pipelines::{Pipelines, DEPTH_FORMAT};
pub use ray::{
    closest_point_on_ray, ray_plane_intersection, ray_point_distance, ray_sphere_hit, Ray,
};
pub use renderer::{FrameStats, Renderer};
pub use scene::{
    ControlHandle, DrawObstacle, DrawScene, PathLegend, PathVertex, VehicleGeometry, VehiclePose,
};
pub use style::RenderStyle;
pub use target::RenderTargets;
pub use vehicle::{rotor_centers, vehicle_parts, VehiclePart, ROTOR_DIRECTIONS};
