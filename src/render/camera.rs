//! The orbit camera: target, azimuth, elevation, distance, perspective projection.

use glam::{Mat4, Vec2, Vec3, Vec4, Vec4Swizzles};

use super::ray::Ray;

/// Largest elevation magnitude (rad), just short of the poles so `look_at` stays defined.
const MAX_ELEVATION: f32 = 1.55;

/// An orbit camera looking at `target` from `distance` metres, z up.
///
/// The eye sits at `target + distance * (cos(el) cos(az), cos(el) sin(az), sin(el))`.
/// Pixels are measured from the top-left corner of the viewport, x right, y down.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The point the camera orbits around and looks at (world, m).
    pub target: Vec3,
    /// Angle of the eye around world z, from +x towards +y (rad).
    pub azimuth: f32,
    /// Angle of the eye above the xy-plane (rad), kept within ±89°.
    pub elevation: f32,
    /// Distance from the eye to the target (m).
    pub distance: f32,
    /// Vertical field of view (rad).
    pub fov_y: f32,
}

impl Default for Camera {
    /// Looking at the origin from 20 m, from the front right and above (like matplotlib's 3D default).
    fn default() -> Self {
        Self {
            target: Vec3::ZERO,
            azimuth: (-60.0_f32).to_radians(),
            elevation: 30.0_f32.to_radians(),
            distance: 20.0,
            fov_y: 40.0_f32.to_radians(),
        }
    }
}

impl Camera {
    /// Unit vector from the target towards the eye.
    #[must_use]
    pub fn eye_direction(&self) -> Vec3 {
        let (sin_az, cos_az) = self.azimuth.sin_cos();
        let (sin_el, cos_el) = self.elevation.sin_cos();
        Vec3::new(cos_el * cos_az, cos_el * sin_az, sin_el)
    }

    /// The eye position (world, m).
    #[must_use]
    pub fn eye(&self) -> Vec3 {
        self.target + self.eye_direction() * self.distance
    }

    /// Unit viewing direction, from the eye towards the target.
    #[must_use]
    pub fn forward(&self) -> Vec3 {
        -self.eye_direction()
    }

    /// Unit vector pointing right on screen.
    #[must_use]
    pub fn right(&self) -> Vec3 {
        self.forward()
            .cross(Vec3::Z)
            .try_normalize()
            .unwrap_or(Vec3::X)
    }

    /// Unit vector pointing up on screen.
    #[must_use]
    pub fn up(&self) -> Vec3 {
        self.right().cross(self.forward())
    }

    /// `tan(fov_y / 2)`, with the field of view kept within (0.06°, 177°).
    #[must_use]
    pub fn tan_half_fov(&self) -> f32 {
        let fov = if self.fov_y.is_finite() {
            self.fov_y
        } else {
            0.7
        };
        (fov.clamp(1e-3, 3.1) * 0.5).tan()
    }

    /// Near clip distance (m), proportional to the orbit distance.
    #[must_use]
    pub fn near(&self) -> f32 {
        (self.distance * 0.01).max(1e-3)
    }

    /// Far clip distance (m), proportional to the orbit distance.
    #[must_use]
    pub fn far(&self) -> f32 {
        self.near() * 1.0e4
    }

    /// View-from-world transform (right-handed, camera looks down −z).
    #[must_use]
    pub fn view_from_world(&self) -> Mat4 {
        let (eye, r, u, f) = (self.eye(), self.right(), self.up(), self.forward());
        Mat4::from_cols(
            Vec4::new(r.x, u.x, -f.x, 0.0),
            Vec4::new(r.y, u.y, -f.y, 0.0),
            Vec4::new(r.z, u.z, -f.z, 0.0),
            Vec4::new(-r.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
        )
    }

    /// Clip-from-view perspective projection (wgpu depth range 0..1) for width/height `aspect`.
    #[must_use]
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        let (near, far) = (self.near(), self.far());
        let f = 1.0 / self.tan_half_fov();
        let depth = far / (near - far);
        Mat4::from_cols(
            Vec4::new(f / sanitize_aspect(aspect), 0.0, 0.0, 0.0),
            Vec4::new(0.0, f, 0.0, 0.0),
            Vec4::new(0.0, 0.0, depth, -1.0),
            Vec4::new(0.0, 0.0, near * depth, 0.0),
        )
    }

    /// Clip-from-world transform for width/height `aspect`.
    #[must_use]
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_view(aspect) * self.view_from_world()
    }

    /// Rotates the eye around the target by the given angles (rad); elevation is clamped to ±89°.
    pub fn orbit(&mut self, delta_azimuth: f32, delta_elevation: f32) {
        self.azimuth = (self.azimuth + delta_azimuth).rem_euclid(std::f32::consts::TAU);
        self.elevation = (self.elevation + delta_elevation).clamp(-MAX_ELEVATION, MAX_ELEVATION);
    }

    /// Moves the target (and eye) so the scene follows a mouse drag of `pixel_delta`.
    pub fn pan(&mut self, pixel_delta: Vec2, viewport_size: Vec2) {
        let height = viewport_size.y.max(1.0);
        let metres_per_pixel = 2.0 * self.distance * self.tan_half_fov() / height;
        self.target +=
            (-self.right() * pixel_delta.x + self.up() * pixel_delta.y) * metres_per_pixel;
    }

    /// Multiplies the distance by `factor` (< 1 moves closer), kept positive.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance * factor).clamp(1e-3, 1e7);
        }
    }

    /// Keeps the viewing angles and places target and distance so the box `min..max` fits the view.
    pub fn frame_bounds(&mut self, min: Vec3, max: Vec3, aspect: f32) {
        let (min, max) = (min.min(max), min.max(max));
        let center = (min + max) * 0.5;
        let aspect = sanitize_aspect(aspect);
        let tan_y = self.tan_half_fov();
        let tan_x = tan_y * aspect;
        let (right, up, back) = (self.right(), self.up(), self.eye_direction());
        let mut distance: f32 = 1e-2;
        for i in 0..8 {
            let corner = Vec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            );
            let offset = corner - center;
            let toward_eye = offset.dot(back);
            distance = distance
                .max(toward_eye + offset.dot(right).abs() / tan_x)
                .max(toward_eye + offset.dot(up).abs() / tan_y);
        }
        self.target = center;
        // A small margin so nothing touches the border.
        self.distance = distance * 1.06;
    }

    /// A camera at the given angles that frames the box `min..max`.
    #[must_use]
    pub fn framing(min: Vec3, max: Vec3, aspect: f32) -> Self {
        let mut camera = Self::default();
        camera.frame_bounds(min, max, aspect);
        camera
    }

    /// The picking ray through `pixel` (top-left origin, pixel centres at `+0.5`).
    #[must_use]
    pub fn world_from_pixel_ray(&self, pixel: Vec2, viewport_size: Vec2) -> Ray {
        let size = viewport_size.max(Vec2::ONE);
        let ndc = Vec2::new(2.0 * pixel.x / size.x - 1.0, 1.0 - 2.0 * pixel.y / size.y);
        let tan_y = self.tan_half_fov();
        let tan_x = tan_y * size.x / size.y;
        let direction =
            self.forward() + self.right() * (ndc.x * tan_x) + self.up() * (ndc.y * tan_y);
        Ray {
            origin: self.eye(),
            direction: direction.try_normalize().unwrap_or(self.forward()),
        }
    }

    /// The pixel (top-left origin) where `world` appears, or `None` when it is behind the eye.
    ///
    /// Points outside the viewport give coordinates outside `0..viewport_size`.
    #[must_use]
    pub fn project(&self, world: Vec3, viewport_size: Vec2) -> Option<Vec2> {
        let size = viewport_size.max(Vec2::ONE);
        let clip = self.clip_from_world(size.x / size.y) * world.extend(1.0);
        if clip.w <= self.near() * 0.5 {
            return None;
        }
        let ndc = clip.xy() / clip.w;
        Some(Vec2::new(
            (ndc.x + 1.0) * 0.5 * size.x,
            (1.0 - ndc.y) * 0.5 * size.y,
        ))
    }
}

fn sanitize_aspect(aspect: f32) -> f32 {
    if aspect.is_finite() && aspect > 1e-4 {
        aspect
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIZE: Vec2 = Vec2::new(320.0, 240.0);

    #[test]
    fn target_projects_to_viewport_centre() {
        let camera = Camera {
            target: Vec3::new(1.0, 2.0, 3.0),
            ..Camera::default()
        };
        let pixel = camera.project(camera.target, SIZE);
        assert!(
            pixel.is_some_and(|p| p.distance(SIZE * 0.5) < 1e-3),
            "{pixel:?}"
        );
    }

    #[test]
    fn point_behind_eye_does_not_project() {
        let camera = Camera::default();
        let behind = camera.eye() - camera.forward() * 5.0;
        assert_eq!(camera.project(behind, SIZE), None);
    }

    #[test]
    fn screen_axes_point_the_right_way() {
        let camera = Camera::default();
        let centre = SIZE * 0.5;
        let right = camera.project(camera.target + camera.right(), SIZE);
        let up = camera.project(camera.target + camera.up(), SIZE);
        assert!(right.is_some_and(|p| p.x > centre.x + 1.0 && (p.y - centre.y).abs() < 1e-2));
        assert!(up.is_some_and(|p| p.y < centre.y - 1.0 && (p.x - centre.x).abs() < 1e-2));
        // z up in the world appears up on screen at positive elevation.
        let z = camera.project(camera.target + Vec3::Z, SIZE);
        assert!(z.is_some_and(|p| p.y < centre.y));
    }

    #[test]
    fn pixel_ray_passes_through_projected_point() {
        let camera = Camera {
            target: Vec3::new(5.0, 5.0, 2.0),
            azimuth: 0.7,
            elevation: 0.4,
            distance: 17.0,
            fov_y: 0.9,
        };
        for world in [
            Vec3::new(5.0, 5.0, 2.0),
            Vec3::new(1.0, 8.0, 0.0),
            Vec3::new(9.0, 2.0, 6.0),
        ] {
            let pixel = camera.project(world, SIZE);
            assert!(pixel.is_some());
            let pixel = pixel.unwrap_or_default();
            let ray = camera.world_from_pixel_ray(pixel, SIZE);
            let distance = crate::render::ray::ray_point_distance(&ray, world);
            assert!(distance < 1e-3, "{world} -> {pixel} -> {distance}");
        }
    }

    #[test]
    fn frame_bounds_keeps_every_corner_inside() {
        for aspect in [0.5_f32, 1.0, 16.0 / 9.0, 3.0] {
            let size = Vec2::new(240.0 * aspect, 240.0);
            let min = Vec3::new(0.0, 0.0, 0.0);
            let max = Vec3::new(10.0, 10.0, 14.0);
            let camera = Camera::framing(min, max, aspect);
            let mut extent_min = Vec2::splat(f32::MAX);
            let mut extent_max = Vec2::splat(f32::MIN);
            for i in 0..8 {
                let corner = Vec3::new(
                    if i & 1 == 0 { min.x } else { max.x },
                    if i & 2 == 0 { min.y } else { max.y },
                    if i & 4 == 0 { min.z } else { max.z },
                );
                let p = camera.project(corner, size);
                assert!(p.is_some());
                let p = p.unwrap_or_default();
                extent_min = extent_min.min(p);
                extent_max = extent_max.max(p);
            }
            assert!(extent_min.cmpge(Vec2::ZERO).all(), "{aspect}: {extent_min}");
            assert!(extent_max.cmple(size).all(), "{aspect}: {extent_max}");
            // Tight: the box fills most of one dimension.
            let fill = ((extent_max - extent_min) / size).max_element();
            assert!(fill > 0.8, "{aspect}: fill {fill}");
        }
    }

    #[test]
    fn orbit_clamps_elevation_and_zoom_stays_positive() {
        let mut camera = Camera::default();
        camera.orbit(0.1, 10.0);
        assert!(camera.elevation <= MAX_ELEVATION);
        camera.orbit(0.0, -20.0);
        assert!(camera.elevation >= -MAX_ELEVATION);
        let before = camera.distance;
        camera.zoom(0.5);
        assert!((camera.distance - before * 0.5).abs() < 1e-4);
        camera.zoom(-1.0);
        camera.zoom(f32::NAN);
        assert!((camera.distance - before * 0.5).abs() < 1e-4);
    }

    #[test]
    fn pan_moves_target_against_the_drag() {
        let mut camera = Camera::default();
        let before = camera.project(Vec3::ZERO, SIZE).unwrap_or_default();
        camera.pan(Vec2::new(10.0, 0.0), SIZE);
        let after = camera.project(Vec3::ZERO, SIZE).unwrap_or_default();
        // Dragging right by 10 px moves the world right by 10 px on screen.
        assert!((after.x - before.x - 10.0).abs() < 0.05, "{before} {after}");
    }
}
