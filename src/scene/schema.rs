//! The serde types of a scene file, exactly as written by hand.
//!
//! Every key is optional unless its type says otherwise, and unknown keys are refused
//! (`deny_unknown_fields` on every table). Values that are validated later carry their place in
//! the file ([`Spanned`]) so that a semantic error can name its line; [`Spanned`] compares by
//! value only, so two documents with the same content are equal wherever their text stood.
//!
//! Units are SI and angles radians; degrees are accepted only through keys named `*_deg`.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use toml::Spanned;

/// A whole scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDoc {
    /// Display name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text describing the scene.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Radius of the sphere around the vehicle centre that must stay clear of obstacles (m,
    /// default 0.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_radius_m: Option<Spanned<f64>>,
    /// Altitude of a planar scene (m): z is then not optimised, and start and goal must lie at it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed_altitude_m: Option<Spanned<f64>>,
    /// Vehicle parameters overriding the paper's Table I.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<Spanned<VehicleDoc>>,
    /// The box the vehicle centre must stay in.
    pub workspace: Spanned<WorkspaceDoc>,
    /// Where the vehicle starts, at rest.
    pub start: Spanned<PoseDoc>,
    /// Where the vehicle ends, at rest.
    pub goal: Spanned<PoseDoc>,
    /// The geometric path: free (optimised) or imposed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<Spanned<PathDoc>>,
    /// The motion profile λ(t).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Spanned<MotionDoc>>,
    /// Obstacles, in order (their index names them in results).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Spanned<ObstacleDoc>>,
    /// Solver settings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub solver: Option<Spanned<SolverDoc>>,
}

/// The `[vehicle]` table: any subset of [`crate::planner::Vehicle`]'s fields by their names, plus
/// `*_deg` spellings of its `*_rad` fields. Kept as a map so that it follows the vehicle's fields
/// as they are; values are checked when the scene is built.
pub type VehicleDoc = BTreeMap<Spanned<String>, Spanned<toml::Value>>;

/// The `[workspace]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceDoc {
    /// Lower corner (m).
    pub min: Spanned<[f64; 3]>,
    /// Upper corner (m).
    pub max: Spanned<[f64; 3]>,
}

/// A rest configuration: `[start]` or `[goal]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseDoc {
    /// Position of the vehicle centre (m).
    pub position: Spanned<[f64; 3]>,
    /// Yaw α (rad, default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_rad: Option<Spanned<f64>>,
    /// Yaw α in degrees (instead of `yaw_rad`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<Spanned<f64>>,
}

/// Whether the path is optimised or given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PathMode {
    /// The path's interior control points are decision variables.
    #[default]
    Free,
    /// The path is given (`waypoints` or `spline`); only the motion along it is optimised.
    Imposed,
}

/// Whether yaw is optimised along a free path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum YawMode {
    /// Yaw control points are decision variables.
    #[default]
    Free,
    /// Yaw is interpolated from start to goal and not optimised.
    Fixed,
}

/// The `[path]` table.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathDoc {
    /// `"free"` (default) or `"imposed"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<Spanned<PathMode>>,
    /// Free mode: Np, the number of interior control points (start and goal come on top).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control_points: Option<Spanned<i64>>,
    /// Free mode: `"free"` (default) or `"fixed"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw: Option<Spanned<YawMode>>,
    /// Free mode: initial guess (and pins) for the Np interior control points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Spanned<Vec<Spanned<PointDoc>>>>,
    /// Imposed mode: a polyline from start to goal, the vehicle resting at each corner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waypoints: Option<Spanned<Vec<Spanned<[f64; 3]>>>>,
    /// Imposed mode: every B-spline control point `[x, y, z, yaw_rad]`, start and goal included.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spline: Option<Spanned<Vec<Spanned<[f64; 4]>>>>,
}

/// One interior control point of a free path (`[[path.points]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointDoc {
    /// Position (m).
    pub position: Spanned<[f64; 3]>,
    /// Yaw (rad); default: interpolated between start and goal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_rad: Option<Spanned<f64>>,
    /// Yaw in degrees (instead of `yaw_rad`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<Spanned<f64>>,
    /// Whether the point stays where it is (default false).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pinned: Option<Spanned<bool>>,
}

/// The `[motion]` table.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionDoc {
    /// Nm, the free motion-profile control points per segment (default 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control_points: Option<Spanned<i64>>,
    /// How far the interior knots crowd towards both ends, 0 (uniform, the paper's; default) to
    /// 0.9 (end spans a tenth of the uniform width).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knot_grading: Option<Spanned<f64>>,
}

/// The kinds of obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    /// `min`, `max`, optional `yaw_rad` (or `yaw_deg`).
    Box,
    /// `center`, `radius`.
    Sphere,
    /// `center_xy`, `radius`, `z_min`, `z_max` (vertical axis).
    Cylinder,
}

impl ShapeKind {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            ShapeKind::Box => "box",
            ShapeKind::Sphere => "sphere",
            ShapeKind::Cylinder => "cylinder",
        }
    }
}

/// One `[[obstacles]]` entry; which keys it needs depends on `shape`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleDoc {
    /// The kind of obstacle.
    pub shape: Spanned<ShapeKind>,
    /// Box: lower corner before rotation (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<Spanned<[f64; 3]>>,
    /// Box: upper corner before rotation (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<Spanned<[f64; 3]>>,
    /// Box: rotation about its vertical centre axis (rad, default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_rad: Option<Spanned<f64>>,
    /// Box: rotation in degrees (instead of `yaw_rad`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<Spanned<f64>>,
    /// Sphere: centre (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<Spanned<[f64; 3]>>,
    /// Sphere or cylinder: radius (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<Spanned<f64>>,
    /// Cylinder: centre of the base circle in x, y (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_xy: Option<Spanned<[f64; 2]>>,
    /// Cylinder: bottom height (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_min: Option<Spanned<f64>>,
    /// Cylinder: top height (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_max: Option<Spanned<f64>>,
}

/// The `[solver]` table.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverDoc {
    /// Constraint samples per segment on the optimisation grid (default 60).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<Spanned<i64>>,
    /// Most SQP iterations per run (default 300).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<Spanned<i64>>,
    /// Wall-clock limit of each SQP run in s (default 30).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit_s: Option<Spanned<f64>>,
    /// Most distinct routes around obstacles to try (default 6).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_routes: Option<Spanned<i64>>,
    /// Dense check on this many times the grid's samples (default 10, at least 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verify_factor: Option<Spanned<i64>>,
    /// Most grid refinements where the dense check fails (default 16).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_refinements: Option<Spanned<i64>>,
    /// Start a free path without obstacles from the straight line bowed to either side, two
    /// routes, instead of from the straight line (default false).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bowed_starts: Option<Spanned<bool>>,
    /// Solve first with this many free motion control points, then the full Nm from there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coarse_motion_points: Option<Spanned<i64>>,
}
