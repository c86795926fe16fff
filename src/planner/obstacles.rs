//! Obstacles and clearance, queried through `parry3d-f64`.
//!
//! The vehicle is a sphere of a given radius; the clearance constraint is
//! `signed_distance(p, obstacle) ≥ radius`. The signed distance of a convex shape is C¹ outside it,
//! with gradient equal to the outward unit normal at the closest point.

use parry3d_f64::math::{Pose, Rot3, Vector};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Ball, Cuboid, Cylinder};
use serde::{Deserialize, Serialize};

/// An obstacle shape in world coordinates (metres, radians).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase", deny_unknown_fields)]
pub enum Obstacle {
    /// A box: `min`/`max` corners when axis-aligned; optionally rotated by `yaw_rad` about its
    /// vertical centre axis.
    Box {
        /// Lower corner before rotation.
        min: [f64; 3],
        /// Upper corner before rotation.
        max: [f64; 3],
        /// Rotation about the box's vertical axis through its centre.
        #[serde(default)]
        yaw_rad: f64,
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: [f64; 3],
        /// Radius in m.
        radius: f64,
    },
    /// A vertical cylinder (axis along z).
    Cylinder {
        /// Centre of the base circle in x, y.
        center_xy: [f64; 2],
        /// Radius in m.
        radius: f64,
        /// Bottom height.
        z_min: f64,
        /// Top height.
        z_max: f64,
    },
}

/// Signed distance and its gradient with respect to the query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Distance to the surface; negative inside.
    pub distance_m: f64,
    /// ∂distance/∂point (unit length).
    pub gradient: [f64; 3],
}

impl Obstacle {
    /// Checks the geometry: finite numbers, positive sizes.
    pub fn validate(&self) -> Result<(), String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match self {
            Obstacle::Box { min, max, yaw_rad } => {
                if !finite(min) || !finite(max) || !yaw_rad.is_finite() {
                    return Err("box corners and yaw_rad must be finite numbers".into());
                }
                if (0..3).any(|c| max[c] <= min[c]) {
                    return Err(format!(
                        "box max {max:?} must exceed min {min:?} on every axis"
                    ));
                }
            }
            Obstacle::Sphere { center, radius } => {
                if !(finite(center) && radius.is_finite() && *radius > 0.0) {
                    return Err("sphere needs a finite center and a positive radius".into());
                }
            }
            Obstacle::Cylinder {
                center_xy,
                radius,
                z_min,
                z_max,
            } => {
                if !(finite(center_xy) && radius.is_finite() && *radius > 0.0) {
                    return Err("cylinder needs a finite center_xy and a positive radius".into());
                }
                if !(z_min.is_finite() && z_max.is_finite() && z_max > z_min) {
                    return Err("cylinder needs finite z_min < z_max".into());
                }
            }
        }
        Ok(())
    }

    /// The parry shape query for this obstacle.
    pub fn collider(&self) -> Collider {
        match *self {
            Obstacle::Box { min, max, yaw_rad } => {
                let center = Vector::new(
                    0.5 * (min[0] + max[0]),
                    0.5 * (min[1] + max[1]),
                    0.5 * (min[2] + max[2]),
                );
                let half = Vector::new(
                    0.5 * (max[0] - min[0]),
                    0.5 * (max[1] - min[1]),
                    0.5 * (max[2] - min[2]),
                );
                Collider {
                    shape: ColliderShape::Cuboid(Cuboid::new(half)),
                    pose: Pose::from_parts(center, Rot3::from_rotation_z(yaw_rad)),
                }
            }
            Obstacle::Sphere { center, radius } => Collider {
                shape: ColliderShape::Ball(Ball::new(radius)),
                pose: Pose::from_translation(Vector::new(center[0], center[1], center[2])),
            },
            Obstacle::Cylinder {
                center_xy,
                radius,
                z_min,
                z_max,
            } => Collider {
                // parry's cylinder axis is local y: turn it onto world z.
                shape: ColliderShape::Cylinder(Cylinder::new(0.5 * (z_max - z_min), radius)),
                pose: Pose::from_parts(
                    Vector::new(center_xy[0], center_xy[1], 0.5 * (z_min + z_max)),
                    Rot3::from_rotation_x(std::f64::consts::FRAC_PI_2),
                ),
            },
        }
    }

    /// The footprint polygon in the xy-plane (counter-clockwise) inflated by `margin`, used to
    /// build routes around obstacles. Circles become regular polygons that contain the circle.
    pub fn footprint(&self, margin: f64) -> Vec<[f64; 2]> {
        match *self {
            Obstacle::Box { min, max, yaw_rad } => {
                let c = [0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1])];
                let h = [
                    0.5 * (max[0] - min[0]) + margin,
                    0.5 * (max[1] - min[1]) + margin,
                ];
                let (s, co) = yaw_rad.sin_cos();
                [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
                    .iter()
                    .map(|[sx, sy]| {
                        let (lx, ly) = (sx * h[0], sy * h[1]);
                        [c[0] + co * lx - s * ly, c[1] + s * lx + co * ly]
                    })
                    .collect()
            }
            Obstacle::Sphere { center, radius } => {
                circle_polygon([center[0], center[1]], radius + margin)
            }
            Obstacle::Cylinder {
                center_xy, radius, ..
            } => circle_polygon(center_xy, radius + margin),
        }
    }

    /// Height range covered by the obstacle.
    pub fn z_range(&self) -> [f64; 2] {
        match *self {
            Obstacle::Box { min, max, .. } => [min[2], max[2]],
            Obstacle::Sphere { center, radius } => [center[2] - radius, center[2] + radius],
            Obstacle::Cylinder { z_min, z_max, .. } => [z_min, z_max],
        }
    }
}

fn circle_polygon(center: [f64; 2], radius: f64) -> Vec<[f64; 2]> {
    const SIDES: usize = 8;
    // Circumscribed polygon: its edges touch the circle.
    let r = radius / (std::f64::consts::PI / SIDES as f64).cos();
    (0..SIDES)
        .map(|k| {
            let a = (k as f64 + 0.5) * std::f64::consts::TAU / SIDES as f64;
            [center[0] + r * a.cos(), center[1] + r * a.sin()]
        })
        .collect()
}

/// The supported parry shapes.
#[derive(Debug, Clone)]
pub enum ColliderShape {
    /// A box.
    Cuboid(Cuboid),
    /// A sphere.
    Ball(Ball),
    /// A cylinder (axis along its local y).
    Cylinder(Cylinder),
}

/// A parry shape with its pose, ready for queries.
#[derive(Debug, Clone)]
pub struct Collider {
    shape: ColliderShape,
    pose: Pose,
}

impl Collider {
    /// Signed distance from `point` to the surface, and its gradient.
    pub fn clearance(&self, point: [f64; 3]) -> Clearance {
        let p = Vector::new(point[0], point[1], point[2]);
        let projection = match &self.shape {
            ColliderShape::Cuboid(s) => s.project_point(&self.pose, p, false),
            ColliderShape::Ball(s) => s.project_point(&self.pose, p, false),
            ColliderShape::Cylinder(s) => s.project_point(&self.pose, p, false),
        };
        let offset = p - projection.point;
        let length = offset.length();
        let sign = if projection.is_inside { -1.0 } else { 1.0 };
        let gradient = if length > 1e-12 {
            let n = offset * (sign / length);
            [n.x, n.y, n.z]
        } else {
            // On the surface: any unit direction is a subgradient; point away from the centre.
            let away = p - self.pose.translation;
            let l = away.length().max(1e-12);
            [away.x / l, away.y / l, away.z / l]
        };
        Clearance {
            distance_m: sign * length,
            gradient,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_gradient(c: &Collider, p: [f64; 3]) -> [f64; 3] {
        let h = 1e-6;
        std::array::from_fn(|k| {
            let mut a = p;
            let mut b = p;
            a[k] += h;
            b[k] -= h;
            (c.clearance(a).distance_m - c.clearance(b).distance_m) / (2.0 * h)
        })
    }

    fn shapes() -> Vec<Obstacle> {
        vec![
            Obstacle::Box {
                min: [2.0, 2.0, 0.0],
                max: [4.0, 5.0, 14.0],
                yaw_rad: 0.0,
            },
            Obstacle::Box {
                min: [2.0, 2.0, 0.0],
                max: [4.0, 5.0, 3.0],
                yaw_rad: 0.4,
            },
            Obstacle::Sphere {
                center: [5.0, 5.0, 5.0],
                radius: 1.5,
            },
            Obstacle::Cylinder {
                center_xy: [6.0, 3.0],
                radius: 1.0,
                z_min: 0.0,
                z_max: 4.0,
            },
        ]
    }

    #[test]
    fn distances_are_signed_and_gradients_are_exact() {
        let points = [
            [1.0, 1.0, 5.0],
            [3.2, 3.5, 1.5],
            [7.5, 3.2, 2.0],
            [5.0, 5.0, 7.2],
            [6.2, 3.1, 5.5],
            [0.3, 6.0, 2.0],
        ];
        for o in shapes() {
            let c = o.collider();
            for p in points {
                let clear = c.clearance(p);
                let fd = fd_gradient(&c, p);
                for k in 0..3 {
                    assert!(
                        (fd[k] - clear.gradient[k]).abs() < 1e-5,
                        "{o:?} at {p:?}: {fd:?} vs {:?}",
                        clear.gradient
                    );
                }
            }
        }
    }

    #[test]
    fn known_distances() {
        let boxed = shapes()[0].collider();
        assert!((boxed.clearance([1.0, 3.0, 5.0]).distance_m - 1.0).abs() < 1e-12);
        assert!((boxed.clearance([3.0, 3.0, 5.0]).distance_m + 1.0).abs() < 1e-12);
        let ball = shapes()[2].collider();
        assert!((ball.clearance([5.0, 5.0, 8.0]).distance_m - 1.5).abs() < 1e-12);
        let cyl = shapes()[3].collider();
        assert!((cyl.clearance([8.0, 3.0, 2.0]).distance_m - 1.0).abs() < 1e-12);
        assert!((cyl.clearance([6.0, 3.0, 6.0]).distance_m - 2.0).abs() < 1e-12);
    }

    #[test]
    fn invalid_geometry_is_refused() {
        let flat = Obstacle::Box {
            min: [0.0, 0.0, 0.0],
            max: [1.0, 0.0, 1.0],
            yaw_rad: 0.0,
        };
        assert!(flat.validate().is_err());
        let nan = Obstacle::Sphere {
            center: [f64::NAN, 0.0, 0.0],
            radius: 1.0,
        };
        assert!(nan.validate().is_err());
    }
}
