//! Plain data the renderer draws: the planner glue fills a [`DrawScene`] each frame.
//!
//! World frame: z up, metres, radians, `f32` glam types.

use glam::{Quat, Vec2, Vec3};

/// Everything to draw in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawScene {
    /// Lower corner of the workspace box (the ground grid lies at `workspace_min.z`).
    pub workspace_min: Vec3,
    /// Upper corner of the workspace box.
    pub workspace_max: Vec3,
    /// Obstacles, drawn as translucent lit solids.
    pub obstacles: Vec<DrawObstacle>,
    /// The trajectory as a polyline; each vertex carries a colour-map value in `[0, 1]`.
    pub path: Vec<PathVertex>,
    /// What the path's `value` means (shown by the legend).
    pub path_legend: PathLegend,
    /// Control points of the path spline; the control polygon joins consecutive handles.
    pub control_points: Vec<ControlHandle>,
    /// Start position (green marker).
    pub start: Vec3,
    /// Goal position (magenta marker).
    pub goal: Vec3,
    /// The vehicle at the current time, if any.
    pub vehicle: Option<VehiclePose>,
    /// Faded vehicle poses along the path (e.g. at regular time steps).
    pub ghosts: Vec<VehiclePose>,
    /// Dimensions of the vehicle model.
    pub vehicle_geometry: VehicleGeometry,
}

impl Default for DrawScene {
    fn default() -> Self {
        Self {
            workspace_min: Vec3::ZERO,
            workspace_max: Vec3::splat(10.0),
            obstacles: Vec::new(),
            path: Vec::new(),
            path_legend: PathLegend::default(),
            control_points: Vec::new(),
            start: Vec3::ZERO,
            goal: Vec3::splat(10.0),
            vehicle: None,
            ghosts: Vec::new(),
            vehicle_geometry: VehicleGeometry::default(),
        }
    }
}

/// One obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DrawObstacle {
    /// An oriented box.
    Box {
        /// Centre in the world frame (m).
        center: Vec3,
        /// Half the side lengths along the box's own axes (m).
        half_extents: Vec3,
        /// World-from-box rotation.
        rotation: Quat,
        /// Drawn in the highlight colour (e.g. hovered or selected in the editor).
        highlighted: bool,
    },
    /// A sphere.
    Sphere {
        /// Centre in the world frame (m).
        center: Vec3,
        /// Radius (m).
        radius: f32,
        /// Drawn in the highlight colour.
        highlighted: bool,
    },
    /// A vertical cylinder (axis along world z).
    Cylinder {
        /// Axis position in the xy-plane (m).
        center_xy: Vec2,
        /// Radius (m).
        radius: f32,
        /// Bottom height (m).
        z_min: f32,
        /// Top height (m).
        z_max: f32,
        /// Drawn in the highlight colour.
        highlighted: bool,
    },
}

impl DrawObstacle {
    /// An axis-aligned box from its two corners (not highlighted).
    #[must_use]
    pub fn aabb(min: Vec3, max: Vec3) -> Self {
        Self::Box {
            center: (min + max) * 0.5,
            half_extents: ((max - min) * 0.5).abs(),
            rotation: Quat::IDENTITY,
            highlighted: false,
        }
    }

    /// The obstacle's centre (for a cylinder, the middle of its axis).
    #[must_use]
    pub fn center(&self) -> Vec3 {
        match *self {
            Self::Box { center, .. } | Self::Sphere { center, .. } => center,
            Self::Cylinder {
                center_xy,
                z_min,
                z_max,
                ..
            } => center_xy.extend((z_min + z_max) * 0.5),
        }
    }

    /// Whether the obstacle is drawn highlighted.
    #[must_use]
    pub fn is_highlighted(&self) -> bool {
        match *self {
            Self::Box { highlighted, .. }
            | Self::Sphere { highlighted, .. }
            | Self::Cylinder { highlighted, .. } => highlighted,
        }
    }

    /// Returns a copy with the highlight flag set to `on`.
    #[must_use]
    pub fn with_highlight(mut self, on: bool) -> Self {
        match &mut self {
            Self::Box { highlighted, .. }
            | Self::Sphere { highlighted, .. }
            | Self::Cylinder { highlighted, .. } => *highlighted = on,
        }
        self
    }
}

/// One vertex of the drawn trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathVertex {
    /// Position in the world frame (m).
    pub position: Vec3,
    /// Colour-map value in `[0, 1]` (values outside are clamped).
    pub value: f32,
}

/// What a path vertex's `value` stands for.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum PathLegend {
    /// `value` = speed / `max_mps`.
    Speed {
        /// The speed (m/s) that maps to 1.
        max_mps: f32,
    },
    /// `value` = the largest rotor speed divided by the rotor speed limit.
    RotorLoad,
    /// No particular meaning; the legend is not drawn.
    #[default]
    None,
}

/// A draggable control point of the path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlHandle {
    /// Position in the world frame (m).
    pub position: Vec3,
    /// Pinned handles (e.g. the end points) are drawn in a different colour.
    pub pinned: bool,
    /// The hovered or selected handle.
    pub highlighted: bool,
}

/// The vehicle's position, attitude and rotor speeds at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehiclePose {
    /// Centre of mass in the world frame (m).
    pub position: Vec3,
    /// Yaw (rad): world_from_body = Rz(yaw) * Ry(pitch) * Rx(roll).
    pub yaw: f32,
    /// Pitch (rad).
    pub pitch: f32,
    /// Roll (rad).
    pub roll: f32,
    /// Rotor speed divided by its limit for rotors 1..4 (+x, +y, −x, −y in the body frame).
    pub rotor_fraction: [f32; 4],
}

impl VehiclePose {
    /// A level pose at `position` with all rotors at `fraction`.
    #[must_use]
    pub fn level(position: Vec3, fraction: f32) -> Self {
        Self {
            position,
            yaw: 0.0,
            pitch: 0.0,
            roll: 0.0,
            rotor_fraction: [fraction; 4],
        }
    }

    /// World-from-body rotation, ZYX Euler: Rz(yaw) * Ry(pitch) * Rx(roll).
    #[must_use]
    pub fn world_from_body(&self) -> Quat {
        Quat::from_rotation_z(self.yaw)
            * Quat::from_rotation_y(self.pitch)
            * Quat::from_rotation_x(self.roll)
    }
}

/// Dimensions of the drawn vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleGeometry {
    /// Distance from the centre to each rotor axis (m); rotor 1 at +x·L, 2 at +y·L, 3 at −x·L, 4 at −y·L.
    pub arm_length: f32,
    /// Rotor disc radius (m).
    pub rotor_radius: f32,
    /// The model is drawn this many times its true size so it is visible in a large scene.
    pub display_scale: f32,
}

impl Default for VehicleGeometry {
    fn default() -> Self {
        Self {
            arm_length: 0.2,
            rotor_radius: 0.1,
            display_scale: 3.0,
        }
    }
}
