//! Rays and the pure geometric helpers used for picking and dragging.

use glam::Vec3;

/// A half-line `origin + t * direction`, `t >= 0`, with a unit `direction`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts (the camera eye for picking rays).
    pub origin: Vec3,
    /// Unit direction.
    pub direction: Vec3,
}

impl Ray {
    /// A ray from `origin` along `direction` (normalised here); `None` if `direction` is zero or not finite.
    #[must_use]
    pub fn new(origin: Vec3, direction: Vec3) -> Option<Self> {
        let direction = direction.try_normalize()?;
        Some(Self { origin, direction })
    }

    /// The point at parameter `t` (metres along the ray).
    #[must_use]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.direction * t
    }
}

/// Distance along `ray` to the first hit with the sphere (`center`, `radius`), if any.
///
/// A ray starting inside the sphere hits it where it leaves (the far intersection).
#[must_use]
pub fn ray_sphere_hit(ray: &Ray, center: Vec3, radius: f32) -> Option<f32> {
    let oc = ray.origin - center;
    let b = oc.dot(ray.direction);
    let c = oc.length_squared() - radius * radius;
    let discriminant = b * b - c;
    if discriminant < 0.0 || radius <= 0.0 {
        return None;
    }
    let root = discriminant.sqrt();
    let near = -b - root;
    let far = -b + root;
    if near >= 0.0 {
        Some(near)
    } else if far >= 0.0 {
        Some(far)
    } else {
        None
    }
}

/// The point of `ray` closest to `point`, as `(t, closest_point)`; `t` is clamped to `t >= 0`.
#[must_use]
pub fn closest_point_on_ray(ray: &Ray, point: Vec3) -> (f32, Vec3) {
    let t = (point - ray.origin).dot(ray.direction).max(0.0);
    (t, ray.at(t))
}

/// Distance from `point` to the nearest point of `ray`.
#[must_use]
pub fn ray_point_distance(ray: &Ray, point: Vec3) -> f32 {
    let (_, closest) = closest_point_on_ray(ray, point);
    closest.distance(point)
}

/// Where `ray` crosses the plane through `plane_point` with normal `plane_normal`, as `(t, point)`.
///
/// `None` when the ray is parallel to the plane or the plane is behind the ray's origin.
/// For dragging, use the plane through the grabbed point facing the camera
/// (normal = [`crate::render::Camera::forward`]).
#[must_use]
pub fn ray_plane_intersection(
    ray: &Ray,
    plane_point: Vec3,
    plane_normal: Vec3,
) -> Option<(f32, Vec3)> {
    let denom = ray.direction.dot(plane_normal);
    if denom.abs() < 1e-8 {
        return None;
    }
    let t = (plane_point - ray.origin).dot(plane_normal) / denom;
    if t < 0.0 || !t.is_finite() {
        return None;
    }
    Some((t, ray.at(t)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x_ray() -> Ray {
        Ray {
            origin: Vec3::ZERO,
            direction: Vec3::X,
        }
    }

    #[test]
    fn new_normalises_and_rejects_zero() {
        let ray = Ray::new(Vec3::ONE, Vec3::new(0.0, 3.0, 4.0));
        assert!(ray.is_some_and(|r| (r.direction.length() - 1.0).abs() < 1e-6));
        assert!(Ray::new(Vec3::ONE, Vec3::ZERO).is_none());
        assert!(Ray::new(Vec3::ONE, Vec3::NAN).is_none());
    }

    #[test]
    fn sphere_hit_in_front_behind_inside_and_miss() {
        let ray = x_ray();
        let hit = ray_sphere_hit(&ray, Vec3::new(5.0, 0.0, 0.0), 1.0);
        assert!(hit.is_some_and(|t| (t - 4.0).abs() < 1e-5), "{hit:?}");
        assert_eq!(ray_sphere_hit(&ray, Vec3::new(-5.0, 0.0, 0.0), 1.0), None);
        assert_eq!(ray_sphere_hit(&ray, Vec3::new(5.0, 2.0, 0.0), 1.0), None);
        let inside = ray_sphere_hit(&ray, Vec3::ZERO, 2.0);
        assert!(inside.is_some_and(|t| (t - 2.0).abs() < 1e-5), "{inside:?}");
        // Tangent ray touches at one point.
        let tangent = ray_sphere_hit(&ray, Vec3::new(3.0, 1.0, 0.0), 1.0);
        assert!(
            tangent.is_some_and(|t| (t - 3.0).abs() < 1e-3),
            "{tangent:?}"
        );
    }

    #[test]
    fn closest_point_projects_and_clamps() {
        let ray = x_ray();
        let (t, p) = closest_point_on_ray(&ray, Vec3::new(3.0, 2.0, -1.0));
        assert!((t - 3.0).abs() < 1e-6);
        assert!(p.distance(Vec3::new(3.0, 0.0, 0.0)) < 1e-6);
        let (t, p) = closest_point_on_ray(&ray, Vec3::new(-3.0, 4.0, 0.0));
        assert_eq!(t, 0.0);
        assert_eq!(p, Vec3::ZERO);
        assert!((ray_point_distance(&ray, Vec3::new(-3.0, 4.0, 0.0)) - 5.0).abs() < 1e-6);
    }

    #[test]
    fn plane_intersection_front_parallel_behind() {
        let ray = Ray {
            origin: Vec3::new(0.0, 0.0, 10.0),
            direction: Vec3::NEG_Z,
        };
        let hit = ray_plane_intersection(&ray, Vec3::new(1.0, 1.0, 2.0), Vec3::Z);
        assert!(hit.is_some_and(
            |(t, p)| (t - 8.0).abs() < 1e-5 && p.distance(Vec3::new(0.0, 0.0, 2.0)) < 1e-5
        ));
        assert!(ray_plane_intersection(&ray, Vec3::ZERO, Vec3::X).is_none());
        assert!(ray_plane_intersection(&ray, Vec3::new(0.0, 0.0, 11.0), Vec3::Z).is_none());
    }
}
