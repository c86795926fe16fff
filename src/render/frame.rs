//! Turns a [`DrawScene`] into the instance arrays and draw batches of one frame (CPU only).

use glam::{Affine3A, Quat, Vec2, Vec3, Vec4};

use super::camera::Camera;
use super::color::path_color;
use super::gpu_types::{LineInstance, MeshInstance, OverlayVertex};
use super::mesh::MeshKind;
use super::overlay::legend_vertices;
use super::scene::{DrawObstacle, DrawScene};
use super::style::RenderStyle;
use super::vehicle::vehicle_parts;

/// A run of consecutive instances of one mesh, drawn with one instanced draw call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshBatch {
    /// The unit mesh.
    pub mesh: MeshKind,
    /// First instance in [`FrameData::mesh_instances`].
    pub first_instance: u32,
    /// Number of instances.
    pub instance_count: u32,
}

/// Everything one frame uploads and draws.
#[derive(Clone, Debug, Default)]
pub struct FrameData {
    /// All mesh instances: the opaque ones first, then the translucent ones sorted back to front.
    pub mesh_instances: Vec<MeshInstance>,
    /// Batches of opaque instances (one per mesh kind).
    pub opaque_batches: Vec<MeshBatch>,
    /// Batches of translucent instances, in back-to-front order.
    pub translucent_batches: Vec<MeshBatch>,
    /// All thick line segments (grid, axes, edges, path, control polygon), one draw call.
    pub lines: Vec<LineInstance>,
    /// 2D overlay triangles (legend).
    pub overlay: Vec<OverlayVertex>,
}

/// Builds instance data; keeps its vectors between frames so steady-state frames do not allocate.
#[derive(Debug, Default)]
pub struct FrameBuilder {
    /// Pixels per metre at one metre from the eye (for the level of detail of circles).
    focal_px: f32,
    opaque: [Vec<MeshInstance>; 4],
    translucent: Vec<(f32, MeshKind, MeshInstance)>,
    data: FrameData,
}

impl FrameBuilder {
    /// The frame built last.
    #[must_use]
    pub fn data(&self) -> &FrameData {
        &self.data
    }

    /// Builds the frame for `scene` seen by `camera` in a viewport of `viewport` pixels.
    pub fn build(
        &mut self,
        scene: &DrawScene,
        camera: &Camera,
        viewport: Vec2,
        style: &RenderStyle,
    ) -> &FrameData {
        for list in &mut self.opaque {
            list.clear();
        }
        self.translucent.clear();
        self.data.lines.clear();
        self.data.overlay.clear();

        let min = scene.workspace_min.min(scene.workspace_max);
        let max = scene.workspace_min.max(scene.workspace_max);
        let diagonal = (max - min).length().max(1e-3);
        let eye = camera.eye();
        self.focal_px = viewport.y.max(1.0) / (2.0 * camera.tan_half_fov());

        if style.show_grid {
            self.ground_and_grid(min, max, style);
        }
        push_box_edges(
            &mut self.data.lines,
            Affine3A::from_scale_rotation_translation(
                (max - min) * 0.5,
                Quat::IDENTITY,
                (min + max) * 0.5,
            ),
            style.edge_width_px,
            style.workspace_edge,
        );
        for obstacle in &scene.obstacles {
            self.obstacle(obstacle, eye, style);
        }
        self.path(scene, style);
        if style.show_control_points {
            self.control_points(scene, style, diagonal);
        }
        self.markers(scene, style, diagonal, min.z);
        if let Some(pose) = &scene.vehicle {
            for part in vehicle_parts(pose, &scene.vehicle_geometry, style, 1.0) {
                self.push_opaque(part.mesh, part.instance);
            }
        }
        for pose in &scene.ghosts {
            // One sort key per ghost keeps its parts together (three runs: sphere, cubes, cylinders).
            let key = pose.position.distance_squared(eye);
            let mut parts = vehicle_parts(pose, &scene.vehicle_geometry, style, style.ghost_alpha);
            parts.sort_by_key(|p| p.mesh);
            for part in parts {
                self.translucent.push((key, part.mesh, part.instance));
            }
        }
        if style.show_legend {
            self.data.overlay = legend_vertices(scene.path_legend, viewport);
        }
        self.finish();
        &self.data
    }

    fn push_opaque(&mut self, mesh: MeshKind, instance: MeshInstance) {
        if let Some(list) = self.opaque.get_mut(mesh.index()) {
            list.push(instance);
        }
    }

    fn push_translucent(&mut self, mesh: MeshKind, instance: MeshInstance, eye: Vec3) {
        let distance = instance.center().distance_squared(eye);
        self.translucent.push((distance, mesh, instance));
    }

    fn push_solid(&mut self, mesh: MeshKind, instance: MeshInstance, eye: Vec3) {
        if instance.color[3] < 1.0 {
            self.push_translucent(mesh, instance, eye);
        } else {
            self.push_opaque(mesh, instance);
        }
    }

    fn ground_and_grid(&mut self, min: Vec3, max: Vec3, style: &RenderStyle) {
        let extent = max - min;
        let z = min.z;
        // Ground quad slightly below the grid so the lines never fight with it.
        let ground_center = Vec3::new((min.x + max.x) * 0.5, (min.y + max.y) * 0.5, z)
            - Vec3::Z * (extent.max_element() * 1e-3);
        let ground = Affine3A::from_scale_rotation_translation(
            Vec3::new(extent.x * 0.5, extent.y * 0.5, 1.0),
            Quat::IDENTITY,
            ground_center,
        );
        if let Some(instance) = MeshInstance::new(ground, style.ground) {
            self.push_opaque(MeshKind::Quad, instance.with_shading(0.0));
        }
        // 1 m lines, heavier every 5 m; coarser when the workspace is huge.
        let mut spacing = 1.0_f32;
        while extent.x.max(extent.y) / spacing > 200.0 {
            spacing *= 10.0;
        }
        let lines = &mut self.data.lines;
        for axis in 0..2 {
            let (lo, hi) = (min[axis], max[axis]);
            let (other_lo, other_hi) = (min[1 - axis], max[1 - axis]);
            let first = (lo / spacing).ceil() as i64;
            let last = (hi / spacing).floor() as i64;
            for k in first..=last {
                let at = k as f32 * spacing;
                let major = k.rem_euclid(5) == 0;
                let (mut a, mut b) = (Vec3::new(0.0, 0.0, z), Vec3::new(0.0, 0.0, z));
                a[axis] = at;
                b[axis] = at;
                a[1 - axis] = other_lo;
                b[1 - axis] = other_hi;
                let (width, color) = if major {
                    (style.grid_width_px[1], style.grid_major)
                } else {
                    (style.grid_width_px[0], style.grid_minor)
                };
                lines.push(LineInstance::new(a, b, width, color));
            }
        }
        // World axes at the origin (clamped into the workspace), 1 m or more long.
        let origin = Vec3::ZERO.clamp(min, max);
        let length = (extent.max_element() * 0.12).max(1.0);
        let axes = [
            (Vec3::X, Vec4::new(0.85, 0.05, 0.05, 1.0)),
            (Vec3::Y, Vec4::new(0.05, 0.6, 0.05, 1.0)),
            (Vec3::Z, Vec4::new(0.05, 0.1, 0.9, 1.0)),
        ];
        for (direction, color) in axes {
            let mut line = LineInstance::new(
                origin,
                origin + direction * length,
                style.axis_width_px,
                color,
            );
            line.depth_bias = 1.0;
            lines.push(line);
        }
    }

    fn obstacle(&mut self, obstacle: &DrawObstacle, eye: Vec3, style: &RenderStyle) {
        let highlighted = obstacle.is_highlighted();
        let fill = if highlighted {
            style.obstacle_highlight
        } else {
            style.obstacle
        };
        let edge = if highlighted {
            style.obstacle_highlight.truncate().extend(1.0) * 0.75
        } else {
            style.obstacle_edge
        };
        let edge_width = style.edge_width_px;
        match *obstacle {
            DrawObstacle::Box {
                center,
                half_extents,
                rotation,
                ..
            } => {
                let transform = Affine3A::from_scale_rotation_translation(
                    half_extents.abs(),
                    rotation.normalize(),
                    center,
                );
                if let Some(instance) = MeshInstance::new(transform, fill) {
                    self.push_solid(MeshKind::Cube, instance, eye);
                    push_box_edges(&mut self.data.lines, transform, edge_width, edge);
                }
            }
            DrawObstacle::Sphere { center, radius, .. } => {
                let transform = Affine3A::from_scale_rotation_translation(
                    Vec3::splat(radius.abs()),
                    Quat::IDENTITY,
                    center,
                );
                if let Some(instance) = MeshInstance::new(transform, fill) {
                    self.push_solid(MeshKind::Sphere, instance, eye);
                    let segments = self.circle_segments(radius.abs(), center, eye);
                    push_sphere_silhouette(
                        &mut self.data.lines,
                        segments,
                        center,
                        radius.abs(),
                        eye,
                        edge_width,
                        edge,
                    );
                }
            }
            DrawObstacle::Cylinder {
                center_xy,
                radius,
                z_min,
                z_max,
                ..
            } => {
                let (z_lo, z_hi) = (z_min.min(z_max), z_min.max(z_max));
                let center = center_xy.extend((z_lo + z_hi) * 0.5);
                let transform = Affine3A::from_scale_rotation_translation(
                    Vec3::new(radius.abs(), radius.abs(), (z_hi - z_lo) * 0.5),
                    Quat::IDENTITY,
                    center,
                );
                if let Some(instance) = MeshInstance::new(transform, fill) {
                    self.push_solid(MeshKind::Cylinder, instance, eye);
                    let segments = self.circle_segments(radius.abs(), center, eye);
                    push_cylinder_edges(
                        &mut self.data.lines,
                        segments,
                        center_xy,
                        radius.abs(),
                        [z_lo, z_hi],
                        eye,
                        edge_width,
                        edge,
                    );
                }
            }
        }
    }

    /// Segments for an outline circle: about one per 1.5 projected pixels of radius, 12 to 64.
    fn circle_segments(&self, radius: f32, center: Vec3, eye: Vec3) -> usize {
        let distance = center.distance(eye).max(1e-3);
        let radius_px = radius * self.focal_px / distance;
        ((radius_px / 1.5) as usize).clamp(12, CIRCLE_SEGMENTS)
    }

    fn path(&mut self, scene: &DrawScene, style: &RenderStyle) {
        let lines = &mut self.data.lines;
        lines.reserve(scene.path.len());
        for pair in scene.path.windows(2) {
            if let [a, b] = pair {
                lines.push(LineInstance::gradient(
                    a.position,
                    b.position,
                    style.path_width_px,
                    path_color(a.value),
                    path_color(b.value),
                ));
            }
        }
        if let [only] = scene.path.as_slice() {
            lines.push(LineInstance::new(
                only.position,
                only.position,
                style.path_width_px,
                path_color(only.value),
            ));
        }
    }

    fn control_points(&mut self, scene: &DrawScene, style: &RenderStyle, diagonal: f32) {
        for pair in scene.control_points.windows(2) {
            if let [a, b] = pair {
                self.data.lines.push(LineInstance::new(
                    a.position,
                    b.position,
                    style.control_polygon_width_px,
                    style.control_polygon,
                ));
            }
        }
        let radius = style.handle_radius.unwrap_or(diagonal * 0.008);
        for handle in &scene.control_points {
            let color = if handle.highlighted {
                style.handle_highlight
            } else if handle.pinned {
                style.handle_pinned
            } else {
                style.handle_free
            };
            let scale = if handle.highlighted { 1.35 } else { 1.0 };
            let transform = Affine3A::from_scale_rotation_translation(
                Vec3::splat(radius * scale),
                Quat::IDENTITY,
                handle.position,
            );
            if let Some(instance) = MeshInstance::new(transform, color.truncate().extend(1.0)) {
                self.push_opaque(MeshKind::Sphere, instance);
            }
        }
    }

    fn markers(&mut self, scene: &DrawScene, style: &RenderStyle, diagonal: f32, ground_z: f32) {
        let radius = style.marker_radius.unwrap_or(diagonal * 0.014);
        for (position, color) in [(scene.start, style.start), (scene.goal, style.goal)] {
            let color = color.truncate().extend(1.0);
            let transform = Affine3A::from_scale_rotation_translation(
                Vec3::splat(radius),
                Quat::IDENTITY,
                position,
            );
            if let Some(instance) = MeshInstance::new(transform, color) {
                self.push_opaque(MeshKind::Sphere, instance);
            }
            // A stake down to the ground and a cross on it show where the marker stands.
            let foot = Vec3::new(position.x, position.y, ground_z);
            if (position.z - ground_z).abs() > radius {
                self.data.lines.push(LineInstance::new(
                    position,
                    foot,
                    style.edge_width_px,
                    color,
                ));
            }
            for d in [Vec3::X, Vec3::Y] {
                self.data.lines.push(LineInstance::new(
                    foot - d * radius * 1.5,
                    foot + d * radius * 1.5,
                    style.edge_width_px * 1.5,
                    color,
                ));
            }
        }
    }

    fn finish(&mut self) {
        let data = &mut self.data;
        data.mesh_instances.clear();
        data.opaque_batches.clear();
        data.translucent_batches.clear();
        for kind in MeshKind::ALL {
            let Some(list) = self.opaque.get(kind.index()) else {
                continue;
            };
            if list.is_empty() {
                continue;
            }
            data.opaque_batches.push(MeshBatch {
                mesh: kind,
                first_instance: data.mesh_instances.len() as u32,
                instance_count: list.len() as u32,
            });
            data.mesh_instances.extend_from_slice(list);
        }
        // Back to front; ties keep their order so equal scenes give equal images.
        self.translucent
            .sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap_or(std::cmp::Ordering::Equal));
        let runs = 1 + self
            .translucent
            .windows(2)
            .filter(|w| w[0].1 != w[1].1)
            .count();
        if runs > MAX_TRANSLUCENT_RUNS {
            // Too many alternations of mesh kind (e.g. hundreds of mixed obstacles): one batch
            // per kind, each still back to front. Layers of one colour blend the same in any
            // order, so this is nearly invisible and keeps the draw calls bounded.
            self.translucent.sort_by_key(|t| t.1);
        }
        for (_, kind, instance) in &self.translucent {
            let index = data.mesh_instances.len() as u32;
            match data.translucent_batches.last_mut() {
                Some(batch) if batch.mesh == *kind => batch.instance_count += 1,
                _ => data.translucent_batches.push(MeshBatch {
                    mesh: *kind,
                    first_instance: index,
                    instance_count: 1,
                }),
            }
            data.mesh_instances.push(*instance);
        }
    }
}

/// Above this many runs of one mesh kind in back-to-front order, translucent instances are
/// batched per kind instead.
pub const MAX_TRANSLUCENT_RUNS: usize = 32;

/// The 12 edges of the transformed cube `[-1, 1]^3`.
fn push_box_edges(lines: &mut Vec<LineInstance>, transform: Affine3A, width: f32, color: Vec4) {
    let corner = |i: u32| {
        transform.transform_point3(Vec3::new(
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { -1.0 } else { 1.0 },
            if i & 4 == 0 { -1.0 } else { 1.0 },
        ))
    };
    for i in 0..8u32 {
        for bit in [1u32, 2, 4] {
            if i & bit == 0 {
                lines.push(LineInstance::new(corner(i), corner(i | bit), width, color));
            }
        }
    }
}

const CIRCLE_SEGMENTS: usize = 64;

fn push_circle(
    lines: &mut Vec<LineInstance>,
    segments: usize,
    center: Vec3,
    u: Vec3,
    v: Vec3,
    width: f32,
    color: Vec4,
) {
    let segments = segments.max(3);
    let point = |k: usize| {
        let angle = std::f32::consts::TAU * k as f32 / segments as f32;
        center + u * angle.cos() + v * angle.sin()
    };
    for k in 0..segments {
        lines.push(LineInstance::new(point(k), point(k + 1), width, color));
    }
}

/// The outline of a sphere as the eye sees it.
fn push_sphere_silhouette(
    lines: &mut Vec<LineInstance>,
    segments: usize,
    center: Vec3,
    radius: f32,
    eye: Vec3,
    width: f32,
    color: Vec4,
) {
    let to_eye = eye - center;
    let distance = to_eye.length();
    if distance <= radius * 1.001 {
        return;
    }
    let axis = to_eye / distance;
    let offset = radius * radius / distance;
    let circle_radius = radius * (1.0 - (radius / distance).powi(2)).sqrt();
    let u = axis.any_orthonormal_vector();
    let v = axis.cross(u);
    push_circle(
        lines,
        segments,
        center + axis * offset,
        u * circle_radius,
        v * circle_radius,
        width,
        color,
    );
}

/// Top and bottom rims of a vertical cylinder and its two vertical silhouette lines.
#[allow(clippy::too_many_arguments)]
fn push_cylinder_edges(
    lines: &mut Vec<LineInstance>,
    segments: usize,
    center_xy: Vec2,
    radius: f32,
    z: [f32; 2],
    eye: Vec3,
    width: f32,
    color: Vec4,
) {
    for height in z {
        push_circle(
            lines,
            segments,
            center_xy.extend(height),
            Vec3::X * radius,
            Vec3::Y * radius,
            width,
            color,
        );
    }
    let to_eye = eye.truncate() - center_xy;
    let distance = to_eye.length();
    if distance <= radius * 1.001 {
        return;
    }
    // Tangent points of the view lines on the circle.
    let angle = to_eye.y.atan2(to_eye.x);
    let spread = (radius / distance).acos();
    for side in [-1.0_f32, 1.0] {
        let a = angle + side * spread;
        let p = center_xy + Vec2::new(a.cos(), a.sin()) * radius;
        lines.push(LineInstance::new(
            p.extend(z[0]),
            p.extend(z[1]),
            width,
            color,
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::PathVertex;

    fn many_obstacles(n: usize) -> DrawScene {
        let obstacles = (0..n)
            .map(|i| {
                let x = (i % 40) as f32 * 0.5;
                let y = (i / 40) as f32 * 0.5;
                DrawObstacle::aabb(Vec3::new(x, y, 0.0), Vec3::new(x + 0.2, y + 0.2, 1.0))
            })
            .collect();
        DrawScene {
            workspace_max: Vec3::new(20.0, 20.0, 5.0),
            obstacles,
            path: (0..=100)
                .map(|i| PathVertex {
                    position: Vec3::new(i as f32 * 0.1, 1.0, 2.0),
                    value: i as f32 / 100.0,
                })
                .collect(),
            ..DrawScene::default()
        }
    }

    #[test]
    fn one_thousand_boxes_are_one_translucent_batch() {
        let scene = many_obstacles(1000);
        let camera = Camera::framing(scene.workspace_min, scene.workspace_max, 1.5);
        let mut builder = FrameBuilder::default();
        let data = builder.build(
            &scene,
            &camera,
            Vec2::new(300.0, 200.0),
            &RenderStyle::default(),
        );
        assert_eq!(data.translucent_batches.len(), 1);
        assert_eq!(data.translucent_batches[0].instance_count, 1000);
        assert!(data.opaque_batches.len() <= MeshKind::ALL.len());
        // 100 path segments plus grid, edges and markers.
        assert!(data.lines.len() >= 100 + 12 * 1000);
    }

    #[test]
    fn translucent_instances_are_sorted_back_to_front() {
        let scene = many_obstacles(50);
        let camera = Camera::framing(scene.workspace_min, scene.workspace_max, 1.5);
        let eye = camera.eye();
        let mut builder = FrameBuilder::default();
        let data = builder.build(
            &scene,
            &camera,
            Vec2::new(300.0, 200.0),
            &RenderStyle::default(),
        );
        let first = data.translucent_batches[0].first_instance as usize;
        let distances: Vec<f32> = data.mesh_instances[first..]
            .iter()
            .map(|i| i.center().distance(eye))
            .collect();
        assert!(distances.windows(2).all(|w| w[0] >= w[1]));
    }

    #[test]
    fn mixed_kinds_keep_global_order() {
        let mut scene = many_obstacles(0);
        scene.obstacles = vec![
            DrawObstacle::Sphere {
                center: Vec3::new(1.0, 1.0, 1.0),
                radius: 0.5,
                highlighted: false,
            },
            DrawObstacle::Cylinder {
                center_xy: Vec2::new(5.0, 5.0),
                radius: 0.5,
                z_min: 0.0,
                z_max: 2.0,
                highlighted: true,
            },
            DrawObstacle::aabb(Vec3::splat(8.0), Vec3::splat(9.0)),
        ];
        let camera = Camera::framing(scene.workspace_min, scene.workspace_max, 1.5);
        let mut builder = FrameBuilder::default();
        let data = builder.build(
            &scene,
            &camera,
            Vec2::new(300.0, 200.0),
            &RenderStyle::default(),
        );
        let total: u32 = data
            .translucent_batches
            .iter()
            .map(|b| b.instance_count)
            .sum();
        assert_eq!(total, 3);
        assert_eq!(data.translucent_batches.len(), 3);
    }

    #[test]
    fn many_mixed_kinds_are_batched_per_kind() {
        let scene = crate::render::samples::stress_scene(1000, 100);
        let camera = Camera::framing(scene.workspace_min, scene.workspace_max, 1.5);
        let mut builder = FrameBuilder::default();
        let data = builder.build(
            &scene,
            &camera,
            Vec2::new(300.0, 200.0),
            &RenderStyle::default(),
        );
        assert!(data.translucent_batches.len() <= MeshKind::ALL.len());
        let total: u32 = data
            .translucent_batches
            .iter()
            .map(|b| b.instance_count)
            .sum();
        assert_eq!(total as usize, 1000 + 13 * scene.ghosts.len());
    }
}
