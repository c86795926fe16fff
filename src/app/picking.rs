//! What the pointer is over in the 3D view: a control handle, the start or goal marker, or an
//! obstacle (ray against box, sphere or vertical cylinder), and the axis-constrained drag.

use crate::render::{ray_sphere_hit, DrawObstacle, DrawScene, Ray};
use glam::{Vec2, Vec3};

/// Pick radius of a control handle and of the start and goal markers (m).
pub const HANDLE_PICK_RADIUS_M: f32 = 0.35;

/// Something that can be selected and dragged in the viewport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pick {
    /// A control handle of the first segment's path (index in [`DrawScene::control_points`];
    /// interior handles only, start and goal are [`Pick::Start`] and [`Pick::Goal`]).
    Point(usize),
    /// The start marker.
    Start,
    /// The goal marker.
    Goal,
    /// Obstacle `i` of the problem.
    Obstacle(usize),
}

impl Pick {
    /// Where the picked thing is (its centre).
    pub fn position(self, scene: &DrawScene) -> Option<Vec3> {
        match self {
            Pick::Point(i) => scene.control_points.get(i).map(|h| h.position),
            Pick::Start => Some(scene.start),
            Pick::Goal => Some(scene.goal),
            Pick::Obstacle(i) => scene.obstacles.get(i).map(DrawObstacle::center),
        }
    }
}

/// The nearest pickable thing along `ray`. Handles and markers win over an obstacle they are
/// in front of or inside of (they are small and drawn on top). Interior handles count only
/// when `points_editable`.
pub fn pick(scene: &DrawScene, ray: &Ray, points_editable: bool) -> Option<Pick> {
    let last = scene.control_points.len().saturating_sub(1);
    let handles = scene
        .control_points
        .iter()
        .enumerate()
        .filter(|(i, _)| points_editable && *i != 0 && *i != last)
        .map(|(i, h)| (Pick::Point(i), h.position))
        .chain([(Pick::Start, scene.start), (Pick::Goal, scene.goal)])
        .filter_map(|(p, at)| ray_sphere_hit(ray, at, HANDLE_PICK_RADIUS_M).map(|t| (p, t)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if handles.is_some() {
        return handles.map(|(p, _)| p);
    }
    scene
        .obstacles
        .iter()
        .enumerate()
        .filter_map(|(i, o)| ray_obstacle_hit(ray, o).map(|t| (Pick::Obstacle(i), t)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(p, _)| p)
}

/// Distance along `ray` to the first hit with `obstacle` (the exit point when the ray starts
/// inside).
pub fn ray_obstacle_hit(ray: &Ray, obstacle: &DrawObstacle) -> Option<f32> {
    match *obstacle {
        DrawObstacle::Sphere { center, radius, .. } => ray_sphere_hit(ray, center, radius),
        DrawObstacle::Box {
            center,
            half_extents,
            rotation,
            ..
        } => {
            let inverse = rotation.inverse();
            let origin = inverse * (ray.origin - center);
            let direction = inverse * ray.direction;
            slab_hit(origin, direction, -half_extents, half_extents)
        }
        DrawObstacle::Cylinder {
            center_xy,
            radius,
            z_min,
            z_max,
            ..
        } => cylinder_hit(ray, center_xy, radius, z_min, z_max),
    }
}

/// Ray (origin, direction) against the axis-aligned box `min..max`.
fn slab_hit(origin: Vec3, direction: Vec3, min: Vec3, max: Vec3) -> Option<f32> {
    let mut near = f32::NEG_INFINITY;
    let mut far = f32::INFINITY;
    for c in 0..3 {
        let (o, d) = (origin[c], direction[c]);
        if d.abs() < 1e-12 {
            if o < min[c] || o > max[c] {
                return None;
            }
            continue;
        }
        let (a, b) = ((min[c] - o) / d, (max[c] - o) / d);
        near = near.max(a.min(b));
        far = far.min(a.max(b));
    }
    first_non_negative(near, far)
}

fn first_non_negative(near: f32, far: f32) -> Option<f32> {
    if near > far || far < 0.0 {
        None
    } else if near >= 0.0 {
        Some(near)
    } else {
        Some(far)
    }
}

/// Ray against a vertical cylinder with flat caps.
fn cylinder_hit(ray: &Ray, center_xy: Vec2, radius: f32, z_min: f32, z_max: f32) -> Option<f32> {
    // Side: solve |(o + t d).xy - c|² = r² for the interval inside the infinite cylinder.
    let o = ray.origin.truncate() - center_xy;
    let d = ray.direction.truncate();
    let a = d.length_squared();
    let (mut near, mut far) = if a < 1e-12 {
        if o.length_squared() > radius * radius {
            return None;
        }
        (f32::NEG_INFINITY, f32::INFINITY)
    } else {
        let b = o.dot(d);
        let c = o.length_squared() - radius * radius;
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        ((-b - root) / a, (-b + root) / a)
    };
    // Caps: intersect with the slab z_min..z_max.
    let (oz, dz) = (ray.origin.z, ray.direction.z);
    if dz.abs() < 1e-12 {
        if oz < z_min || oz > z_max {
            return None;
        }
    } else {
        let (p, q) = ((z_min - oz) / dz, (z_max - oz) / dz);
        near = near.max(p.min(q));
        far = far.min(p.max(q));
    }
    first_non_negative(near, far)
}

/// The point on the line through `anchor` along `axis` closest to `ray` (for a drag held to one
/// world axis), as the distance along the axis; `None` when the ray runs along the axis.
pub fn axis_parameter(ray: &Ray, anchor: Vec3, axis: Vec3) -> Option<f32> {
    // Closest points of two lines: anchor + s·axis and origin + t·direction.
    let w = anchor - ray.origin;
    let b = axis.dot(ray.direction);
    let denom = 1.0 - b * b;
    if denom.abs() < 1e-6 {
        return None;
    }
    let d = axis.dot(w);
    let e = ray.direction.dot(w);
    Some((b * e - d) / denom)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::ControlHandle;
    use glam::Quat;

    fn ray(origin: Vec3, direction: Vec3) -> Ray {
        Ray::new(origin, direction).unwrap()
    }

    #[test]
    fn boxes_rotated_boxes_and_cylinders_are_hit_where_they_are() {
        let r = ray(Vec3::new(-10.0, 0.0, 0.0), Vec3::X);
        let b = DrawObstacle::aabb(Vec3::splat(-1.0), Vec3::splat(1.0));
        assert!((ray_obstacle_hit(&r, &b).unwrap() - 9.0).abs() < 1e-5);
        let rotated = DrawObstacle::Box {
            center: Vec3::ZERO,
            half_extents: Vec3::new(1.0, 0.1, 1.0),
            rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            highlighted: false,
        };
        // Turned by 90°, its thin side faces x.
        assert!((ray_obstacle_hit(&r, &rotated).unwrap() - 9.9).abs() < 1e-4);
        let miss = ray(Vec3::new(-10.0, 3.0, 0.0), Vec3::X);
        assert!(ray_obstacle_hit(&miss, &b).is_none());
        let cylinder = DrawObstacle::Cylinder {
            center_xy: Vec2::ZERO,
            radius: 2.0,
            z_min: -1.0,
            z_max: 1.0,
            highlighted: false,
        };
        assert!((ray_obstacle_hit(&r, &cylinder).unwrap() - 8.0).abs() < 1e-5);
        let down = ray(Vec3::new(0.5, 0.0, 10.0), -Vec3::Z);
        assert!((ray_obstacle_hit(&down, &cylinder).unwrap() - 9.0).abs() < 1e-5);
        assert!(ray_obstacle_hit(&ray(Vec3::new(0.0, 0.0, 2.0), Vec3::X), &cylinder).is_none());
    }

    #[test]
    fn handles_win_over_obstacles_behind_them() {
        let scene = DrawScene {
            obstacles: vec![DrawObstacle::aabb(
                Vec3::new(4.0, -1.0, -1.0),
                Vec3::splat(6.0),
            )],
            control_points: vec![
                ControlHandle {
                    position: Vec3::new(-5.0, 0.0, 0.0),
                    pinned: true,
                    highlighted: false,
                },
                ControlHandle {
                    position: Vec3::new(2.0, 0.0, 0.0),
                    pinned: false,
                    highlighted: false,
                },
                ControlHandle {
                    position: Vec3::new(9.0, 0.0, 0.0),
                    pinned: true,
                    highlighted: false,
                },
            ],
            start: Vec3::new(-5.0, 0.0, 0.0),
            goal: Vec3::new(9.0, 0.0, 5.0),
            ..DrawScene::default()
        };
        let r = ray(Vec3::new(0.0, 0.0, 0.0), Vec3::X);
        assert_eq!(pick(&scene, &r, true), Some(Pick::Point(1)));
        assert_eq!(pick(&scene, &r, false), Some(Pick::Obstacle(0)));
        let back = ray(Vec3::new(0.0, 0.0, 0.0), -Vec3::X);
        assert_eq!(pick(&scene, &back, true), Some(Pick::Start));
    }

    #[test]
    fn axis_drag_follows_the_ray_along_the_axis() {
        // Looking down -y at the x axis: the ray through x = 3 gives s = 3.
        let r = ray(Vec3::new(3.0, 10.0, 0.0), -Vec3::Y);
        let s = axis_parameter(&r, Vec3::ZERO, Vec3::X).unwrap();
        assert!((s - 3.0).abs() < 1e-5);
        assert!(axis_parameter(&r, Vec3::ZERO, Vec3::Y).is_none());
    }
}
