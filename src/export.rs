//! Headless picture export: solve a scene (optionally), build what to draw, render it off
//! screen on whatever adapter wgpu finds (a software one on machines without a GPU) and write a
//! PNG atomically. Used by `quadplan render`.

use crate::draw::{draw_scene, DrawOptions};
use crate::planner::{plan, Control, Plan, Problem};
use crate::render::{Camera, OffscreenRenderer, RenderError};
use glam::Vec3;
use std::path::Path;

/// What to show and from where.
#[derive(Debug, Clone, PartialEq)]
pub struct PictureSpec {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Vehicle at this time (s); `None` with no ghosts shows it at T/2.
    pub time_s: Option<f64>,
    /// Ghost poses spread over the trajectory (instead of the single vehicle when `time_s` is
    /// `None`).
    pub ghosts: usize,
    /// Camera as (azimuth, elevation) in radians and distance in m; `None` frames the scene.
    pub camera: Option<[f32; 3]>,
}

impl Default for PictureSpec {
    fn default() -> Self {
        Self {
            width: 1280,
            height: 720,
            time_s: None,
            ghosts: 0,
            camera: None,
        }
    }
}

/// The result of an export.
#[derive(Debug)]
pub struct Exported {
    /// The solve, when one ran.
    pub plan: Option<Plan>,
    /// Which adapter and backend rendered the picture.
    pub adapter: String,
}

/// The camera for a picture: the given angles and distance around the workspace centre, or the
/// default view framing the workspace.
pub fn picture_camera(problem: &Problem, camera: Option<[f32; 3]>, aspect: f32) -> Camera {
    let min = Vec3::from_array(problem.workspace.min.map(|v| v as f32));
    let max = Vec3::from_array(problem.workspace.max.map(|v| v as f32));
    match camera {
        Some([azimuth, elevation, distance]) => Camera {
            target: (min + max) * 0.5,
            azimuth,
            elevation,
            distance,
            ..Camera::default()
        },
        None => Camera::framing(min, max, aspect),
    }
}

/// Solves `problem` unless `solve` is false, renders it as `spec` says and writes `out` (PNG).
///
/// # Errors
/// No usable adapter, an invalid size, a GPU failure, or a PNG that cannot be written.
pub fn export_picture(
    problem: &Problem,
    settings: &crate::planner::PlanSettings,
    solve: bool,
    spec: &PictureSpec,
    out: &Path,
) -> Result<Exported, RenderError> {
    // Refuse a bad size before spending time on the solve.
    let mut renderer = OffscreenRenderer::new(spec.width, spec.height)?;
    let plan = solve.then(|| plan(problem, settings, None, Control::default()));
    let trajectory = plan.as_ref().map(|p| &p.trajectory);
    let time_s = match (spec.time_s, spec.ghosts, trajectory) {
        (Some(t), _, Some(tr)) => Some(t.clamp(0.0, tr.duration_s())),
        (None, 0, Some(tr)) => Some(0.5 * tr.duration_s()),
        _ => None,
    };
    let options = DrawOptions {
        vehicle_time_s: time_s,
        ghosts: spec.ghosts,
        ..DrawOptions::default()
    };
    let scene = draw_scene(problem, trajectory, &options);
    let camera = picture_camera(problem, spec.camera, renderer.aspect());
    let image = renderer.render(&scene, &camera)?;
    image.write_png(out)?;
    Ok(Exported {
        plan,
        adapter: renderer.context().adapter_summary(),
    })
}
