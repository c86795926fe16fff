//! Colours and sizes of everything the renderer draws.

use glam::Vec4;

use super::color::srgb;

/// The look of the picture: palette (linear RGBA) and sizes. `RenderStyle::default()` is tuned for reports.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderStyle {
    /// Clear colour where nothing is drawn.
    pub background: Vec4,
    /// The ground quad under the grid.
    pub ground: Vec4,
    /// Minor (1 m) grid lines.
    pub grid_minor: Vec4,
    /// Major (5 m) grid lines.
    pub grid_major: Vec4,
    /// Workspace wire box.
    pub workspace_edge: Vec4,
    /// Obstacle fill; alpha below 1 makes obstacles translucent.
    pub obstacle: Vec4,
    /// Highlighted obstacle fill.
    pub obstacle_highlight: Vec4,
    /// Obstacle edge lines.
    pub obstacle_edge: Vec4,
    /// Control polygon lines.
    pub control_polygon: Vec4,
    /// Free control points.
    pub handle_free: Vec4,
    /// Pinned control points.
    pub handle_pinned: Vec4,
    /// The highlighted control point.
    pub handle_highlight: Vec4,
    /// Start marker.
    pub start: Vec4,
    /// Goal marker.
    pub goal: Vec4,
    /// Vehicle body and arms.
    pub vehicle_body: Vec4,
    /// The front (+x, rotor 1) arm, so the heading is visible.
    pub vehicle_front: Vec4,
    /// Alpha of ghost poses.
    pub ghost_alpha: f32,
    /// Path width (pixels).
    pub path_width_px: f32,
    /// Grid line widths (pixels): minor, major.
    pub grid_width_px: [f32; 2],
    /// Axis line width (pixels).
    pub axis_width_px: f32,
    /// Edge line width (pixels) of obstacles and the workspace box.
    pub edge_width_px: f32,
    /// Control polygon line width (pixels).
    pub control_polygon_width_px: f32,
    /// Control point radius (m); `None` picks 0.8 % of the workspace diagonal.
    pub handle_radius: Option<f32>,
    /// Start/goal marker radius (m); `None` picks 1.4 % of the workspace diagonal.
    pub marker_radius: Option<f32>,
    /// Draw the colour-bar legend of the path value.
    pub show_legend: bool,
    /// Draw the control polygon and control points.
    pub show_control_points: bool,
    /// Draw the ground grid and the world axes.
    pub show_grid: bool,
    /// Ambient light level.
    pub ambient: f32,
    /// Strength of the directional light.
    pub diffuse: f32,
    /// Strength of the rim (silhouette) term.
    pub rim: f32,
}

impl Default for RenderStyle {
    fn default() -> Self {
        Self {
            background: srgb(246, 247, 250, 1.0),
            ground: srgb(228, 232, 238, 1.0),
            grid_minor: srgb(196, 202, 212, 1.0),
            grid_major: srgb(150, 158, 172, 1.0),
            workspace_edge: srgb(110, 118, 132, 1.0),
            obstacle: srgb(70, 130, 190, 0.32),
            obstacle_highlight: srgb(255, 150, 40, 0.55),
            obstacle_edge: srgb(40, 80, 130, 1.0),
            control_polygon: srgb(90, 100, 115, 1.0),
            handle_free: srgb(250, 250, 252, 1.0),
            handle_pinned: srgb(70, 75, 85, 1.0),
            handle_highlight: srgb(255, 200, 0, 1.0),
            start: srgb(30, 185, 60, 1.0),
            goal: srgb(225, 30, 160, 1.0),
            vehicle_body: srgb(55, 60, 70, 1.0),
            vehicle_front: srgb(230, 80, 40, 1.0),
            ghost_alpha: 0.3,
            path_width_px: 5.0,
            grid_width_px: [1.0, 1.8],
            axis_width_px: 3.0,
            edge_width_px: 1.5,
            control_polygon_width_px: 1.5,
            handle_radius: None,
            marker_radius: None,
            show_legend: true,
            show_control_points: true,
            show_grid: true,
            ambient: 0.45,
            diffuse: 0.6,
            rim: 0.25,
        }
    }
}
