//! The quadrotor model: body, four arms, four motor hubs and four rotor discs coloured by load.

use glam::{Affine3A, Quat, Vec3, Vec4};

use super::color::rotor_color;
use super::gpu_types::MeshInstance;
use super::mesh::MeshKind;
use super::scene::{VehicleGeometry, VehiclePose};
use super::style::RenderStyle;

/// Rotor axis positions in the body frame divided by the arm length: rotors 1..4 at +x, +y, −x, −y.
pub const ROTOR_DIRECTIONS: [Vec3; 4] = [Vec3::X, Vec3::Y, Vec3::NEG_X, Vec3::NEG_Y];

/// One solid part of the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehiclePart {
    /// Which unit mesh.
    pub mesh: MeshKind,
    /// The instance (transform, colour).
    pub instance: MeshInstance,
}

/// World positions of the four rotor centres (with the display scale applied), rotors 1..4.
#[must_use]
pub fn rotor_centers(pose: &VehiclePose, geometry: &VehicleGeometry) -> [Vec3; 4] {
    let world_from_body = body_transform(pose, geometry);
    let length = geometry.arm_length;
    ROTOR_DIRECTIONS
        .map(|d| world_from_body.transform_point3(d * length + Vec3::Z * (0.16 * length)))
}

fn body_transform(pose: &VehiclePose, geometry: &VehicleGeometry) -> Affine3A {
    let scale = if geometry.display_scale.is_finite() && geometry.display_scale > 0.0 {
        geometry.display_scale
    } else {
        1.0
    };
    Affine3A::from_scale_rotation_translation(
        Vec3::splat(scale),
        pose.world_from_body(),
        pose.position,
    )
}

/// The parts of the model at `pose`; `alpha` below 1 draws a faded ghost.
#[must_use]
pub fn vehicle_parts(
    pose: &VehiclePose,
    geometry: &VehicleGeometry,
    style: &RenderStyle,
    alpha: f32,
) -> Vec<VehiclePart> {
    let world_from_body = body_transform(pose, geometry);
    let length = geometry.arm_length.max(1e-4);
    let rotor_radius = geometry.rotor_radius.max(1e-4);
    let fade = |c: Vec4| {
        if alpha < 1.0 {
            // Ghosts: a little lighter and translucent.
            (c.truncate() * 0.75 + Vec3::splat(0.25)).extend(alpha)
        } else {
            c
        }
    };
    let mut parts = Vec::with_capacity(14);
    let mut push = |mesh: MeshKind, body_from_part: Affine3A, color: Vec4| {
        if let Some(instance) = MeshInstance::new(world_from_body * body_from_part, fade(color)) {
            parts.push(VehiclePart { mesh, instance });
        }
    };
    // Body: a flattened sphere.
    push(
        MeshKind::Sphere,
        Affine3A::from_scale(Vec3::new(0.32, 0.32, 0.14) * length),
        style.vehicle_body,
    );
    for (i, direction) in ROTOR_DIRECTIONS.iter().enumerate() {
        let rotation = Quat::from_rotation_arc(Vec3::X, *direction);
        // Arm from the centre to the rotor axis.
        let arm_color = if i == 0 {
            style.vehicle_front
        } else {
            style.vehicle_body
        };
        push(
            MeshKind::Cube,
            Affine3A::from_scale_rotation_translation(
                Vec3::new(0.5 * length, 0.045 * length, 0.035 * length),
                rotation,
                *direction * (0.5 * length),
            ),
            arm_color,
        );
        // Motor hub.
        push(
            MeshKind::Cylinder,
            Affine3A::from_scale_rotation_translation(
                Vec3::new(0.11 * length, 0.11 * length, 0.08 * length),
                Quat::IDENTITY,
                *direction * length + Vec3::Z * (0.06 * length),
            ),
            style.vehicle_body,
        );
        // Rotor disc coloured by speed / limit.
        let fraction = pose.rotor_fraction.get(i).copied().unwrap_or(0.0);
        push(
            MeshKind::Cylinder,
            Affine3A::from_scale_rotation_translation(
                Vec3::new(rotor_radius, rotor_radius, 0.02 * length),
                Quat::IDENTITY,
                *direction * length + Vec3::Z * (0.16 * length),
            ),
            rotor_color(fraction),
        );
    }
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotors_follow_the_paper_layout_and_attitude() {
        let geometry = VehicleGeometry {
            arm_length: 0.2,
            rotor_radius: 0.1,
            display_scale: 1.0,
        };
        let level = VehiclePose::level(Vec3::ZERO, 0.5);
        let centers = rotor_centers(&level, &geometry);
        let lift = Vec3::Z * 0.032;
        assert!(centers[0].distance(Vec3::new(0.2, 0.0, 0.0) + lift) < 1e-5);
        assert!(centers[1].distance(Vec3::new(0.0, 0.2, 0.0) + lift) < 1e-5);
        assert!(centers[2].distance(Vec3::new(-0.2, 0.0, 0.0) + lift) < 1e-5);
        assert!(centers[3].distance(Vec3::new(0.0, -0.2, 0.0) + lift) < 1e-5);
        // Yaw 90°: rotor 1 (+x body) points along +y in the world.
        let yawed = VehiclePose {
            yaw: std::f32::consts::FRAC_PI_2,
            ..level
        };
        let centers = rotor_centers(&yawed, &geometry);
        assert!(centers[0].distance(Vec3::new(0.0, 0.2, 0.0) + lift) < 1e-5);
        // Positive pitch about body y tips the nose (+x) down.
        let pitched = VehiclePose {
            pitch: 0.3,
            ..level
        };
        let centers = rotor_centers(&pitched, &geometry);
        assert!(centers[0].z < 0.0 && centers[2].z > 0.0);
        // Positive roll about body x lifts +y and lowers −y.
        let rolled = VehiclePose { roll: 0.3, ..level };
        let centers = rotor_centers(&rolled, &geometry);
        assert!(centers[1].z > centers[3].z);
    }

    #[test]
    fn model_has_body_arms_hubs_and_rotors() {
        let parts = vehicle_parts(
            &VehiclePose::level(Vec3::ONE, 0.2),
            &VehicleGeometry::default(),
            &RenderStyle::default(),
            1.0,
        );
        assert_eq!(parts.len(), 13);
        let ghost = vehicle_parts(
            &VehiclePose::level(Vec3::ONE, 0.2),
            &VehicleGeometry::default(),
            &RenderStyle::default(),
            0.3,
        );
        assert!(ghost.iter().all(|p| p.instance.color[3] < 0.5));
    }
}
