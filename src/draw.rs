//! Glue from planner data to the renderer's plain [`DrawScene`]: the one place that knows both.
//!
//! The renderer knows wgpu and glam only, the planner knows neither; the CLI's `render` command
//! and the editor both build what they draw here.

use crate::planner::obstacles::Obstacle;
use crate::planner::{Problem, Trajectory};
use crate::render::{
    ControlHandle, DrawObstacle, DrawScene, PathLegend, PathVertex, VehicleGeometry, VehiclePose,
};
use glam::{Quat, Vec2, Vec3};

/// How the path is coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PathColoring {
    /// By the largest rotor speed against its limit.
    #[default]
    RotorLoad,
    /// By speed.
    Speed,
}

/// What to draw besides the scene itself.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DrawOptions {
    /// Show the vehicle at this time (s), if any.
    pub vehicle_time_s: Option<f64>,
    /// Number of ghost poses spread evenly over the trajectory.
    pub ghosts: usize,
    /// Path colouring.
    pub coloring: PathColoring,
    /// Index of the highlighted control point of the first segment's path.
    pub highlighted_control_point: Option<usize>,
    /// Index of the highlighted obstacle.
    pub highlighted_obstacle: Option<usize>,
}

fn v3(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
}

/// The renderer's form of an obstacle.
pub fn draw_obstacle(obstacle: &Obstacle) -> DrawObstacle {
    match *obstacle {
        Obstacle::Box { min, max, yaw_rad } => DrawObstacle::Box {
            center: (v3(min) + v3(max)) * 0.5,
            half_extents: (v3(max) - v3(min)) * 0.5,
            rotation: Quat::from_rotation_z(yaw_rad as f32),
            highlighted: false,
        },
        Obstacle::Sphere { center, radius } => DrawObstacle::Sphere {
            center: v3(center),
            radius: radius as f32,
            highlighted: false,
        },
        Obstacle::Cylinder {
            center_xy,
            radius,
            z_min,
            z_max,
        } => DrawObstacle::Cylinder {
            center_xy: Vec2::new(center_xy[0] as f32, center_xy[1] as f32),
            radius: radius as f32,
            z_min: z_min as f32,
            z_max: z_max as f32,
            highlighted: false,
        },
    }
}

/// The vehicle's pose at time `t_s` on `trajectory`.
pub fn vehicle_pose(trajectory: &Trajectory, t_s: f64) -> VehiclePose {
    let sample = trajectory.sample(t_s);
    let limit = trajectory.vehicle.rotor_speed_max_radps;
    let [yaw, pitch, roll] = sample.attitude_rad;
    VehiclePose {
        position: v3(sample.position_m),
        yaw: yaw as f32,
        pitch: pitch as f32,
        roll: roll as f32,
        rotor_fraction: sample.rotor_speed_radps().map(|w| (w / limit) as f32),
    }
}

/// Builds what to draw: workspace, obstacles, start and goal from `problem`; the path, its
/// control points and the vehicle from `trajectory` when there is one (otherwise the problem's
/// initial control polygon).
pub fn draw_scene(
    problem: &Problem,
    trajectory: Option<&Trajectory>,
    options: &DrawOptions,
) -> DrawScene {
    let mut obstacles: Vec<DrawObstacle> = problem.obstacles.iter().map(draw_obstacle).collect();
    if let Some(o) = options
        .highlighted_obstacle
        .and_then(|i| obstacles.get_mut(i))
    {
        *o = o.with_highlight(true);
    }
    let first_path = trajectory
        .and_then(|t| t.segments.first().map(|s| s.path.control().to_vec()))
        .or_else(|| problem.segments.first().map(|s| s.path.control().to_vec()))
        .unwrap_or_default();
    let pinned = problem
        .segments
        .first()
        .map(|s| s.pinned.clone())
        .unwrap_or_default();
    let last = first_path.len().saturating_sub(1);
    let control_points = first_path
        .iter()
        .enumerate()
        .map(|(i, c)| ControlHandle {
            position: v3([c[0], c[1], c[2]]),
            pinned: i == 0 || i == last || pinned.get(i) == Some(&true),
            highlighted: options.highlighted_control_point == Some(i),
        })
        .collect();
    let (start, goal) = endpoints(problem);
    let mut scene = DrawScene {
        workspace_min: v3(problem.workspace.min),
        workspace_max: v3(problem.workspace.max),
        obstacles,
        path: Vec::new(),
        path_legend: PathLegend::None,
        control_points,
        start,
        goal,
        vehicle: None,
        ghosts: Vec::new(),
        vehicle_geometry: VehicleGeometry {
            arm_length: problem.vehicle.arm_length_m as f32,
            ..VehicleGeometry::default()
        },
    };
    let Some(trajectory) = trajectory else {
        return scene;
    };
    let total = trajectory.duration_s();
    let samples = trajectory.sample_every((total / 400.0).max(1e-3));
    let limit = trajectory.vehicle.rotor_speed_max_radps;
    let max_speed = samples
        .iter()
        .map(|s| s.speed_mps())
        .fold(0.0_f64, f64::max)
        .max(1e-6);
    scene.path_legend = match options.coloring {
        PathColoring::RotorLoad => PathLegend::RotorLoad,
        PathColoring::Speed => PathLegend::Speed {
            max_mps: max_speed as f32,
        },
    };
    scene.path = samples
        .iter()
        .map(|s| PathVertex {
            position: v3(s.position_m),
            value: match options.coloring {
                PathColoring::RotorLoad => {
                    let w = s.rotor_speed_radps().iter().copied().fold(0.0, f64::max);
                    (w / limit) as f32
                }
                PathColoring::Speed => (s.speed_mps() / max_speed) as f32,
            },
        })
        .collect();
    scene.vehicle = options.vehicle_time_s.map(|t| vehicle_pose(trajectory, t));
    if options.ghosts > 0 {
        scene.ghosts = (0..options.ghosts)
            .map(|k| vehicle_pose(trajectory, total * (k as f64 + 0.5) / options.ghosts as f64))
            .collect();
    }
    scene
}

/// Start and goal positions of the whole problem.
fn endpoints(problem: &Problem) -> (Vec3, Vec3) {
    let first = problem
        .segments
        .first()
        .and_then(|s| s.path.control().first());
    let last = problem
        .segments
        .last()
        .and_then(|s| s.path.control().last());
    match (first, last) {
        (Some(a), Some(b)) => (v3([a[0], a[1], a[2]]), v3([b[0], b[1], b[2]])),
        _ => (Vec3::ZERO, Vec3::ZERO),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::trajectory::{Motion, Path, Segment};
    use crate::planner::{SegmentSpec, Vehicle, Workspace};

    fn problem() -> Problem {
        Problem {
            vehicle: Vehicle::default(),
            workspace: Workspace {
                min: [0.0; 3],
                max: [10.0; 3],
            },
            obstacles: vec![Obstacle::Box {
                min: [2.0, 2.0, 0.0],
                max: [4.0, 5.0, 14.0],
                yaw_rad: 0.0,
            }],
            vehicle_radius_m: 0.3,
            fixed_altitude_m: None,
            segments: vec![SegmentSpec {
                path: Path::straight([1.0, 1.0, 1.0, 0.0], [8.0, 8.0, 5.0, 0.0], 8).unwrap(),
                pinned: vec![false; 8],
                imposed: false,
                yaw_free: true,
                motion_free: 3,
                motion_knot_grading: 0.0,
            }],
            samples: 20,
        }
    }

    #[test]
    fn scene_carries_problem_and_trajectory() {
        let p = problem();
        let trajectory = Trajectory {
            vehicle: p.vehicle,
            segments: vec![Segment {
                path: p.segments[0].path.clone(),
                motion: Motion::smoothstep(3),
                duration_s: 8.0,
            }],
        };
        let options = DrawOptions {
            vehicle_time_s: Some(4.0),
            ghosts: 3,
            highlighted_control_point: Some(2),
            ..DrawOptions::default()
        };
        let scene = draw_scene(&p, Some(&trajectory), &options);
        assert_eq!(scene.obstacles.len(), 1);
        assert_eq!(scene.control_points.len(), 8);
        assert!(scene.control_points[0].pinned && scene.control_points[7].pinned);
        assert!(!scene.control_points[3].pinned && scene.control_points[2].highlighted);
        assert_eq!(scene.ghosts.len(), 3);
        assert!(scene.path.len() > 100);
        assert!((scene.path[0].position - Vec3::new(1.0, 1.0, 1.0)).length() < 1e-5);
        let v = scene.vehicle.unwrap();
        assert!(v.rotor_fraction.iter().all(|f| *f > 0.5 && *f < 1.0));
        assert!(matches!(scene.path_legend, PathLegend::RotorLoad));
    }

    #[test]
    fn without_a_trajectory_only_the_scene_is_drawn() {
        let scene = draw_scene(&problem(), None, &DrawOptions::default());
        assert!(scene.path.is_empty() && scene.vehicle.is_none());
        assert_eq!(scene.control_points.len(), 8);
    }
}
