//! Synthetic scenes (like the project's examples 1 and 3) for the demo, benches and tests.

use glam::{Vec2, Vec3};

use super::scene::{
    ControlHandle, DrawObstacle, DrawScene, PathLegend, PathVertex, VehicleGeometry, VehiclePose,
};

/// A point of a clamped uniform cubic B-spline with control points `points` at `u ∈ [0, 1]`.
#[must_use]
pub fn bspline_point(points: &[Vec3], u: f32) -> Vec3 {
    let n = points.len();
    if n < 4 {
        // Too few points for a cubic: a polyline.
        return match n {
            0 => Vec3::ZERO,
            1 => points[0],
            _ => {
                let x = u.clamp(0.0, 1.0) * (n - 1) as f32;
                let i = (x.floor() as usize).min(n - 2);
                points[i].lerp(points[i + 1], x - i as f32)
            }
        };
    }
    let degree = 3;
    let spans = n - degree;
    // Knots: 0,0,0,0, 1..spans-1, spans,spans,spans,spans (divided by spans).
    let knot = |i: usize| -> f32 {
        if i <= degree {
            0.0
        } else if i >= n {
            1.0
        } else {
            (i - degree) as f32 / spans as f32
        }
    };
    let u = u.clamp(0.0, 1.0);
    let span = ((u * spans as f32).floor() as usize).min(spans - 1) + degree;
    // de Boor.
    let mut d: Vec<Vec3> = (0..=degree).map(|j| points[j + span - degree]).collect();
    for r in 1..=degree {
        for j in (r..=degree).rev() {
            let i = j + span - degree;
            let denominator = knot(i + degree + 1 - r) - knot(i);
            let alpha = if denominator > 0.0 {
                (u - knot(i)) / denominator
            } else {
                0.0
            };
            d[j] = d[j - 1].lerp(d[j], alpha);
        }
    }
    d[degree]
}

/// Samples the spline into `count` path vertices; `value` is a synthetic speed profile:
/// 0 at both ends, lower in curves.
#[must_use]
pub fn sample_path(control: &[Vec3], count: usize) -> Vec<PathVertex> {
    let count = count.max(2);
    let points: Vec<Vec3> = (0..count)
        .map(|i| bspline_point(control, i as f32 / (count - 1) as f32))
        .collect();
    let mut vertices = Vec::with_capacity(count);
    for (i, p) in points.iter().enumerate() {
        let prev = points[i.saturating_sub(1)];
        let next = points[(i + 1).min(count - 1)];
        let turn = if i == 0 || i + 1 == count {
            0.0
        } else {
            let a = (*p - prev).normalize_or_zero();
            let b = (next - *p).normalize_or_zero();
            (1.0 - a.dot(b)).max(0.0) * (count as f32)
        };
        let s = i as f32 / (count - 1) as f32;
        let ends = (std::f32::consts::PI * s).sin().powf(0.6);
        vertices.push(PathVertex {
            position: *p,
            value: (ends / (1.0 + 4.0 * turn)).clamp(0.0, 1.0),
        });
    }
    vertices
}

/// A pose on the path at parameter `u`, heading along the tangent and tilted into the motion.
#[must_use]
pub fn pose_on_path(control: &[Vec3], u: f32, rotor_fraction: [f32; 4]) -> VehiclePose {
    let p = bspline_point(control, u);
    let ahead = bspline_point(control, (u + 0.01).min(1.0));
    let behind = bspline_point(control, (u - 0.01).max(0.0));
    let tangent = (ahead - behind).normalize_or(Vec3::X);
    let bend = (ahead + behind - 2.0 * p) * 400.0;
    VehiclePose {
        position: p,
        yaw: tangent.y.atan2(tangent.x),
        pitch: 0.25,
        roll: (-bend.dot(Vec3::Z.cross(tangent))).clamp(-0.5, 0.5) * 0.3,
        rotor_fraction,
    }
}

fn handles(control: &[Vec3]) -> Vec<ControlHandle> {
    let last = control.len().saturating_sub(1);
    control
        .iter()
        .enumerate()
        .map(|(i, p)| ControlHandle {
            position: *p,
            pinned: i == 0 || i == last,
            highlighted: false,
        })
        .collect()
}

/// Control points of the example-3 route (z = 5 plane, around boxes A, B and C).
#[must_use]
pub fn example3_control_points() -> Vec<Vec3> {
    [
        (1.5, 0.5),
        (3.0, 0.9),
        (4.6, 1.2),
        (4.5, 3.3),
        (4.6, 4.5),
        (6.6, 4.3),
        (8.2, 4.6),
        (8.6, 6.5),
        (8.5, 8.5),
    ]
    .into_iter()
    .map(|(x, y)| Vec3::new(x, y, 5.0))
    .collect()
}

/// Like the project's example 3: workspace x, y ∈ [0, 10], z ∈ [0, 14]; three vertical boxes
/// spanning z 0..14; a path in the z = 5 plane from (1.5, 0.5, 5) to (8.5, 8.5, 5) around them.
/// `path_vertices` sets how finely the path is sampled.
#[must_use]
pub fn example3_scene(path_vertices: usize) -> DrawScene {
    let control = example3_control_points();
    let path = sample_path(&control, path_vertices);
    DrawScene {
        workspace_min: Vec3::ZERO,
        workspace_max: Vec3::new(10.0, 10.0, 14.0),
        obstacles: vec![
            DrawObstacle::aabb(Vec3::new(2.0, 2.0, 0.0), Vec3::new(4.0, 5.0, 14.0)),
            DrawObstacle::aabb(Vec3::new(5.0, 2.0, 0.0), Vec3::new(8.0, 3.0, 14.0)),
            DrawObstacle::aabb(Vec3::new(5.0, 5.5, 0.0), Vec3::new(7.0, 7.5, 14.0)),
        ],
        path,
        path_legend: PathLegend::Speed { max_mps: 4.0 },
        control_points: handles(&control),
        start: Vec3::new(1.5, 0.5, 5.0),
        goal: Vec3::new(8.5, 8.5, 5.0),
        vehicle: Some(pose_on_path(&control, 0.8, [0.62, 0.78, 0.95, 0.7])),
        ghosts: [0.2, 0.58]
            .into_iter()
            .map(|u| pose_on_path(&control, u, [0.5; 4]))
            .collect(),
        vehicle_geometry: VehicleGeometry {
            display_scale: 4.0,
            ..VehicleGeometry::default()
        },
    }
}

/// Control points of the example-1 curve from (1, 1, 0) to (12, 6, 9).
#[must_use]
pub fn example1_control_points() -> Vec<Vec3> {
    vec![
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(2.0, 2.5, 1.5),
        Vec3::new(4.5, 6.0, 2.5),
        Vec3::new(7.0, 9.0, 4.0),
        Vec3::new(10.5, 9.5, 6.0),
        Vec3::new(12.5, 7.5, 8.0),
        Vec3::new(12.0, 6.0, 9.0),
    ]
}

/// Like the project's example 1: workspace [0, 14]^3, a smooth 3D curve from (1, 1, 0) to
/// (12, 6, 9), with a sphere and a cylinder nearby and the rotor load as path colour.
#[must_use]
pub fn example1_scene(path_vertices: usize) -> DrawScene {
    let control = example1_control_points();
    let mut path = sample_path(&control, path_vertices);
    // Rotor load: high while climbing and turning.
    let count = path.len().max(2) as f32;
    for (i, v) in path.iter_mut().enumerate() {
        let s = i as f32 / (count - 1.0);
        let climb = (std::f32::consts::PI * s).sin();
        v.value =
            (0.3 + 0.45 * climb + 0.25 * (std::f32::consts::TAU * s * 1.5).sin().abs() * climb)
                .clamp(0.0, 1.0);
    }
    DrawScene {
        workspace_min: Vec3::ZERO,
        workspace_max: Vec3::splat(14.0),
        obstacles: vec![
            DrawObstacle::Sphere {
                center: Vec3::new(8.0, 4.0, 3.0),
                radius: 2.0,
                highlighted: false,
            },
            DrawObstacle::Cylinder {
                center_xy: Vec2::new(4.0, 10.5),
                radius: 1.2,
                z_min: 0.0,
                z_max: 10.0,
                highlighted: true,
            },
        ],
        path,
        path_legend: PathLegend::RotorLoad,
        control_points: handles(&control),
        start: Vec3::new(1.0, 1.0, 0.0),
        goal: Vec3::new(12.0, 6.0, 9.0),
        vehicle: Some(pose_on_path(&control, 0.55, [0.55, 0.72, 0.93, 1.0])),
        ghosts: [0.2, 0.4, 0.75]
            .into_iter()
            .map(|u| pose_on_path(&control, u, [0.6; 4]))
            .collect(),
        vehicle_geometry: VehicleGeometry {
            display_scale: 4.0,
            ..VehicleGeometry::default()
        },
    }
}

/// A large scene for benchmarks: `obstacles` boxes, spheres and cylinders on a grid and a path
/// of `segments` segments winding through the workspace.
#[must_use]
pub fn stress_scene(obstacles: usize, segments: usize) -> DrawScene {
    let side = (obstacles as f32).sqrt().ceil().max(1.0) as usize;
    let extent = 50.0_f32;
    let cell = extent / side as f32;
    let list = (0..obstacles)
        .map(|i| {
            let (ix, iy) = (i % side, i / side);
            let c = Vec3::new((ix as f32 + 0.5) * cell, (iy as f32 + 0.5) * cell, 2.0);
            let r = cell * 0.25;
            match i % 3 {
                0 => DrawObstacle::aabb(c - Vec3::new(r, r, 2.0), c + Vec3::new(r, r, 2.0)),
                1 => DrawObstacle::Sphere {
                    center: c,
                    radius: r,
                    highlighted: false,
                },
                _ => DrawObstacle::Cylinder {
                    center_xy: c.truncate(),
                    radius: r,
                    z_min: 0.0,
                    z_max: 4.0,
                    highlighted: false,
                },
            }
        })
        .collect();
    let path = (0..=segments)
        .map(|i| {
            let s = i as f32 / segments.max(1) as f32;
            let a = s * std::f32::consts::TAU * 3.0;
            PathVertex {
                position: Vec3::new(
                    extent * (0.5 + 0.4 * s * a.cos()),
                    extent * (0.5 + 0.4 * s * a.sin()),
                    1.0 + 6.0 * s,
                ),
                value: s,
            }
        })
        .collect();
    let control: Vec<Vec3> = (0..40)
        .map(|i| Vec3::new(i as f32 * 1.2, 2.0, 5.0))
        .collect();
    DrawScene {
        workspace_min: Vec3::ZERO,
        workspace_max: Vec3::new(extent, extent, 10.0),
        obstacles: list,
        path,
        path_legend: PathLegend::Speed { max_mps: 10.0 },
        control_points: handles(&control),
        start: Vec3::new(25.0, 25.0, 1.0),
        goal: Vec3::new(45.0, 25.0, 7.0),
        vehicle: Some(VehiclePose::level(Vec3::new(25.0, 25.0, 4.0), 0.6)),
        ghosts: (0..10)
            .map(|i| VehiclePose::level(Vec3::new(5.0 + i as f32 * 4.0, 45.0, 5.0), 0.5))
            .collect(),
        vehicle_geometry: VehicleGeometry::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bspline_is_clamped_to_its_end_points() {
        let control = example1_control_points();
        assert!(bspline_point(&control, 0.0).distance(control[0]) < 1e-5);
        assert!(bspline_point(&control, 1.0).distance(control[6]) < 1e-5);
    }

    #[test]
    fn example3_path_avoids_the_boxes() {
        let scene = example3_scene(400);
        for v in &scene.path {
            for o in &scene.obstacles {
                if let DrawObstacle::Box {
                    center,
                    half_extents,
                    ..
                } = o
                {
                    let d = (v.position - *center).abs() - *half_extents;
                    assert!(d.max_element() > 0.2, "path at {} inside {o:?}", v.position);
                }
            }
        }
    }
}
