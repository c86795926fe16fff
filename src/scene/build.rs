//! From a parsed [`SceneDoc`] to the planner's [`Problem`] and [`PlanSettings`], checking every
//! value on the way: each refusal names the key and the line it came from.

use super::error::{SceneError, Source};
use super::schema::{
    ObstacleDoc, PathDoc, PathMode, PointDoc, PoseDoc, SceneDoc, ShapeKind, SolverDoc, VehicleDoc,
    YawMode,
};
use crate::planner::model::VehicleError;
use crate::planner::obstacles::Obstacle;
use crate::planner::trajectory::MAX_KNOT_GRADING;
use crate::planner::{Path, PlanSettings, Problem, SegmentSpec, Vehicle, Workspace};
use serde::Deserialize;
use std::ops::Range;
use std::time::Duration;
use toml::Spanned;

/// Default radius of the vehicle's clearance sphere (m).
pub const DEFAULT_VEHICLE_RADIUS_M: f64 = 0.3;
/// Default number of free path control points Np.
pub const DEFAULT_PATH_CONTROL_POINTS: usize = 9;
/// Fewest free path control points: a quintic needs six in all, start and goal included.
pub const MIN_PATH_CONTROL_POINTS: usize = 4;
/// Default number of free motion-profile control points Nm.
pub const DEFAULT_MOTION_CONTROL_POINTS: usize = 2;
/// Default constraint samples per segment.
pub const DEFAULT_SAMPLES: usize = 60;
/// Control points of each straight leg of an imposed polyline.
pub const LEG_CONTROL_POINTS: usize = 6;
/// Most control points of a path or motion profile (the SQP's Hessian is dense: 1000 free path
/// points are already 4000 variables).
pub const MAX_CONTROL_POINTS: usize = 1000;
/// Most constraint samples per segment.
pub const MAX_SAMPLES: usize = 10_000;
/// Most waypoints of an imposed polyline (each leg is solved on its own thread).
pub const MAX_WAYPOINTS: usize = 256;
/// Largest iteration, route, verify-factor and refinement counts (typo guards).
const MAX_ITERATIONS: usize = 1_000_000;
const MAX_ROUTES: usize = 64;
const MAX_VERIFY_FACTOR: usize = 1000;
const MAX_REFINEMENTS: usize = 100;
/// Largest time limit accepted (s).
const MAX_TIME_LIMIT_S: f64 = 1.0e6;
/// Tolerance on "equal" coordinates written by hand (m or rad).
const EQUAL_TOL: f64 = 1e-9;

type Result<T> = std::result::Result<T, SceneError>;

/// A required key's value, or the error `missing` makes for it.
fn required<T: Copy>(
    value: Option<&Spanned<T>>,
    key: &str,
    missing: &dyn Fn(&str) -> SceneError,
) -> Result<T> {
    value.map(|v| *v.get_ref()).ok_or_else(|| missing(key))
}

/// Checks `doc` and builds the planning problem and settings.
pub(crate) fn build(doc: &SceneDoc, src: Source<'_>) -> Result<(Problem, PlanSettings)> {
    let vehicle_radius_m = match &doc.vehicle_radius_m {
        Some(r) if !(r.get_ref().is_finite() && *r.get_ref() >= 0.0) => {
            return Err(src.invalid(
                r.span(),
                "vehicle_radius_m",
                format!("must be a finite number >= 0 (m), got {}", r.get_ref()),
            ))
        }
        Some(r) => *r.get_ref(),
        None => DEFAULT_VEHICLE_RADIUS_M,
    };
    let vehicle = vehicle(doc.vehicle.as_ref(), src)?;
    let workspace = workspace(doc, src)?;
    let fixed_altitude_m = match &doc.fixed_altitude_m {
        Some(z) => {
            let v = *z.get_ref();
            if !v.is_finite() || v < workspace.min[2] || v > workspace.max[2] {
                return Err(src.invalid(
                    z.span(),
                    "fixed_altitude_m",
                    format!(
                        "must be a finite height inside the workspace's z range [{}, {}], got {v}",
                        workspace.min[2], workspace.max[2]
                    ),
                ));
            }
            Some(v)
        }
        None => None,
    };
    let obstacles = doc
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| obstacle(i, o, src))
        .collect::<Result<Vec<_>>>()?;
    let env = Env {
        src,
        vehicle: &vehicle,
        workspace,
        fixed_altitude_m,
        obstacles: &obstacles,
        vehicle_radius_m,
    };
    let start = env.pose("start", &doc.start)?;
    let goal = env.pose("goal", &doc.goal)?;
    if distance([start[0], start[1], start[2]], [goal[0], goal[1], goal[2]]) <= EQUAL_TOL {
        return Err(src.invalid(
            doc.goal.get_ref().position.span(),
            "goal.position",
            "equals start.position: the planner needs a displacement",
        ));
    }
    let motion_doc = doc.motion.as_ref().map(|m| m.get_ref());
    let free = match motion_doc.and_then(|m| m.control_points.as_ref()) {
        Some(n) => count(src, n, "motion.control_points", 1, MAX_CONTROL_POINTS)?,
        None => DEFAULT_MOTION_CONTROL_POINTS,
    };
    let knot_grading = match motion_doc.and_then(|m| m.knot_grading.as_ref()) {
        Some(g) => {
            let v = *g.get_ref();
            if !(0.0..=MAX_KNOT_GRADING).contains(&v) {
                return Err(src.invalid(
                    g.span(),
                    "motion.knot_grading",
                    format!("must be a number from 0 to {MAX_KNOT_GRADING}, got {v}"),
                ));
            }
            v
        }
        None => 0.0,
    };
    let motion = MotionSize { free, knot_grading };
    let (samples, settings) = solver(doc.solver.as_ref(), src)?;
    let default_path = Spanned::new(0..0, PathDoc::default());
    let path = doc.path.as_ref().unwrap_or(&default_path);
    let segments = env.segments(path, start, goal, motion)?;
    let problem = Problem {
        vehicle,
        workspace,
        obstacles,
        vehicle_radius_m,
        fixed_altitude_m,
        segments,
        samples,
    };
    Ok((problem, settings))
}

/// A count written as an integer, from `min` to `max`.
/// The motion profile's size: free control points per segment and knot grading.
#[derive(Debug, Clone, Copy)]
struct MotionSize {
    free: usize,
    knot_grading: f64,
}

fn count(src: Source<'_>, n: &Spanned<i64>, field: &str, min: usize, max: usize) -> Result<usize> {
    let v = *n.get_ref();
    if v < min as i64 || v > max as i64 {
        return Err(src.invalid(
            n.span(),
            field,
            format!("must be an integer from {min} to {max}, got {v}"),
        ));
    }
    usize::try_from(v).map_err(|_| src.invalid(n.span(), field, format!("out of range: {v}")))
}

/// An angle given as `*_rad` or `*_deg` (not both), in radians.
fn angle(
    src: Source<'_>,
    table: &str,
    rad: Option<&Spanned<f64>>,
    deg: Option<&Spanned<f64>>,
) -> Result<Option<(f64, Range<usize>, String)>> {
    let (value, span, field) = match (rad, deg) {
        (Some(_), Some(d)) => {
            return Err(src.invalid(
                d.span(),
                format!("{table}yaw_deg"),
                "give yaw_rad or yaw_deg, not both",
            ))
        }
        (Some(r), None) => (*r.get_ref(), r.span(), format!("{table}yaw_rad")),
        (None, Some(d)) => (
            d.get_ref().to_radians(),
            d.span(),
            format!("{table}yaw_deg"),
        ),
        (None, None) => return Ok(None),
    };
    if !value.is_finite() {
        return Err(src.invalid(span, field, "must be a finite angle"));
    }
    Ok(Some((value, span, field)))
}

fn finite3(src: Source<'_>, p: &Spanned<[f64; 3]>, field: &str) -> Result<[f64; 3]> {
    let v = *p.get_ref();
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(src.invalid(
            p.span(),
            field,
            format!("every coordinate must be a finite number, got {v:?}"),
        ))
    }
}

/// The `[vehicle]` table over Table I defaults, checked with [`Vehicle::validate`].
fn vehicle(doc: Option<&Spanned<VehicleDoc>>, src: Source<'_>) -> Result<Vehicle> {
    let Some(doc) = doc else {
        return Ok(Vehicle::default());
    };
    let mut table = toml::Table::new();
    // Which scene key set each vehicle field, for pointing at it later.
    let mut origin: Vec<(String, String, Range<usize>)> = Vec::new();
    for (key, value) in doc.get_ref() {
        let name = key.get_ref().as_str();
        let field = format!("vehicle.{name}");
        let (target, converted) = match name.strip_suffix("_deg") {
            Some(stem) => {
                let degrees = match value.get_ref() {
                    toml::Value::Float(f) => *f,
                    toml::Value::Integer(i) => *i as f64,
                    other => {
                        return Err(src.invalid(
                            value.span(),
                            field,
                            format!("must be a number of degrees, got a {}", other.type_str()),
                        ))
                    }
                };
                (
                    format!("{stem}_rad"),
                    toml::Value::Float(degrees.to_radians()),
                )
            }
            None => (name.to_string(), value.get_ref().clone()),
        };
        if let Some((_, other, _)) = origin.iter().find(|(t, _, _)| *t == target) {
            return Err(src.invalid(
                key.span(),
                field,
                format!("sets the same parameter as vehicle.{other}"),
            ));
        }
        // One key at a time over the defaults, so that an error names its key.
        let mut single = toml::Table::new();
        single.insert(target.clone(), converted.clone());
        if let Err(e) = Vehicle::deserialize(toml::Value::Table(single)) {
            let message = e.message().to_string();
            return Err(if message.starts_with("unknown field") {
                src.invalid(
                    key.span(),
                    field,
                    format!(
                        "unknown vehicle parameter `{name}` (parameters: {}; angles also as *_deg)",
                        vehicle_fields().join(", ")
                    ),
                )
            } else {
                src.invalid(value.span(), field, message)
            });
        }
        table.insert(target.clone(), converted);
        origin.push((target, name.to_string(), value.span()));
    }
    let vehicle = Vehicle::deserialize(toml::Value::Table(table))
        .map_err(|e| src.invalid(doc.span(), "vehicle", e.message().to_string()))?;
    vehicle.validate().map_err(|error| {
        let place = |fields: &[&str]| {
            fields
                .iter()
                .find_map(|f| origin.iter().find(|(t, _, _)| t == f))
                .map(|(_, name, span)| (format!("vehicle.{name}"), span.clone()))
                .unwrap_or_else(|| ("vehicle".to_string(), doc.span()))
        };
        let (field, span, message) = match &error {
            VehicleError::NotPositive { field, value } => {
                let (f, s) = place(&[field]);
                (
                    f,
                    s,
                    format!("must be a finite positive number, got {value}"),
                )
            }
            VehicleError::CannotHover { .. } => {
                let (f, s) = place(&[
                    "rotor_speed_max_radps",
                    "mass_kg",
                    "thrust_coeff",
                    "gravity_mps2",
                ]);
                (f, s, format!("the vehicle cannot hover: {error}"))
            }
            VehicleError::TorqueTooLow { .. } => {
                let (f, s) = place(&["torque_max_nm", "drag_coeff", "mass_kg", "thrust_coeff"]);
                (f, s, format!("the vehicle cannot hover: {error}"))
            }
            VehicleError::MinAboveHover { .. } => {
                let (f, s) = place(&["rotor_speed_min_radps", "mass_kg", "thrust_coeff"]);
                (f, s, error.to_string())
            }
        };
        src.invalid(span, field, message)
    })?;
    Ok(vehicle)
}

/// The names of [`Vehicle`]'s fields, read from its serialised defaults.
fn vehicle_fields() -> Vec<String> {
    match toml::Value::try_from(Vehicle::default()) {
        Ok(toml::Value::Table(t)) => t.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

fn workspace(doc: &SceneDoc, src: Source<'_>) -> Result<Workspace> {
    let ws = doc.workspace.get_ref();
    let min = finite3(src, &ws.min, "workspace.min")?;
    let max = finite3(src, &ws.max, "workspace.max")?;
    if (0..3).any(|c| max[c] <= min[c]) {
        return Err(src.invalid(
            ws.max.span(),
            "workspace.max",
            format!("must exceed workspace.min {min:?} on every axis, got {max:?}"),
        ));
    }
    Ok(Workspace { min, max })
}

fn obstacle(index: usize, doc: &Spanned<ObstacleDoc>, src: Source<'_>) -> Result<Obstacle> {
    let o = doc.get_ref();
    let prefix = format!("obstacles[{index}]");
    let kind = *o.shape.get_ref();
    let keys: [(&str, Option<Range<usize>>); 9] = [
        ("min", o.min.as_ref().map(Spanned::span)),
        ("max", o.max.as_ref().map(Spanned::span)),
        ("yaw_rad", o.yaw_rad.as_ref().map(Spanned::span)),
        ("yaw_deg", o.yaw_deg.as_ref().map(Spanned::span)),
        ("center", o.center.as_ref().map(Spanned::span)),
        ("radius", o.radius.as_ref().map(Spanned::span)),
        ("center_xy", o.center_xy.as_ref().map(Spanned::span)),
        ("z_min", o.z_min.as_ref().map(Spanned::span)),
        ("z_max", o.z_max.as_ref().map(Spanned::span)),
    ];
    let allowed: &[&str] = match kind {
        ShapeKind::Box => &["min", "max", "yaw_rad", "yaw_deg"],
        ShapeKind::Sphere => &["center", "radius"],
        ShapeKind::Cylinder => &["center_xy", "radius", "z_min", "z_max"],
    };
    for (key, span) in &keys {
        if let Some(span) = span {
            if !allowed.contains(key) {
                return Err(src.invalid(
                    span.clone(),
                    format!("{prefix}.{key}"),
                    format!(
                        "not a key of a {} obstacle (its keys: {})",
                        kind.name(),
                        allowed.join(", ")
                    ),
                ));
            }
        }
    }
    let missing = |key: &str| {
        src.invalid(
            doc.span(),
            format!("{prefix}.{key}"),
            format!("a {} obstacle needs `{key}`", kind.name()),
        )
    };
    let obstacle = match kind {
        ShapeKind::Box => {
            let yaw_rad = angle(
                src,
                &format!("{prefix}."),
                o.yaw_rad.as_ref(),
                o.yaw_deg.as_ref(),
            )?
            .map_or(0.0, |(v, _, _)| v);
            Obstacle::Box {
                min: required(o.min.as_ref(), "min", &missing)?,
                max: required(o.max.as_ref(), "max", &missing)?,
                yaw_rad,
            }
        }
        ShapeKind::Sphere => Obstacle::Sphere {
            center: required(o.center.as_ref(), "center", &missing)?,
            radius: required(o.radius.as_ref(), "radius", &missing)?,
        },
        ShapeKind::Cylinder => Obstacle::Cylinder {
            center_xy: required(o.center_xy.as_ref(), "center_xy", &missing)?,
            radius: required(o.radius.as_ref(), "radius", &missing)?,
            z_min: required(o.z_min.as_ref(), "z_min", &missing)?,
            z_max: required(o.z_max.as_ref(), "z_max", &missing)?,
        },
    };
    obstacle
        .validate()
        .map_err(|message| src.invalid(doc.span(), prefix, message))?;
    Ok(obstacle)
}

/// Solver settings and the sample count (which lives in the problem).
fn solver(doc: Option<&Spanned<SolverDoc>>, src: Source<'_>) -> Result<(usize, PlanSettings)> {
    let mut settings = PlanSettings::default();
    let Some(doc) = doc else {
        return Ok((DEFAULT_SAMPLES, settings));
    };
    let s = doc.get_ref();
    let samples = match &s.samples {
        Some(n) => count(src, n, "solver.samples", 2, MAX_SAMPLES)?,
        None => DEFAULT_SAMPLES,
    };
    if let Some(n) = &s.max_iterations {
        settings.sqp.max_iterations = count(src, n, "solver.max_iterations", 1, MAX_ITERATIONS)?;
    }
    if let Some(t) = &s.time_limit_s {
        let v = *t.get_ref();
        if !(v.is_finite() && v > 0.0 && v <= MAX_TIME_LIMIT_S) {
            return Err(src.invalid(
                t.span(),
                "solver.time_limit_s",
                format!("must be a positive number of seconds up to {MAX_TIME_LIMIT_S}, got {v}"),
            ));
        }
        settings.sqp.time_limit = Duration::from_secs_f64(v);
    }
    if let Some(n) = &s.max_routes {
        settings.max_routes = count(src, n, "solver.max_routes", 1, MAX_ROUTES)?;
    }
    if let Some(n) = &s.verify_factor {
        settings.verify_factor = count(src, n, "solver.verify_factor", 10, MAX_VERIFY_FACTOR)?;
    }
    if let Some(n) = &s.max_refinements {
        settings.max_refinements = count(src, n, "solver.max_refinements", 0, MAX_REFINEMENTS)?;
    }
    if let Some(b) = &s.bowed_starts {
        settings.bowed_starts = *b.get_ref();
    }
    if let Some(n) = &s.coarse_motion_points {
        let most = MAX_CONTROL_POINTS;
        settings.coarse_motion_points =
            Some(count(src, n, "solver.coarse_motion_points", 1, most)?);
    }
    Ok((samples, settings))
}

/// What the per-point checks need.
struct Env<'a> {
    src: Source<'a>,
    vehicle: &'a Vehicle,
    workspace: Workspace,
    fixed_altitude_m: Option<f64>,
    obstacles: &'a [Obstacle],
    vehicle_radius_m: f64,
}

impl Env<'_> {
    /// A finite position inside the workspace, at the fixed altitude if there is one.
    fn position(&self, p: &Spanned<[f64; 3]>, field: &str) -> Result<[f64; 3]> {
        let v = finite3(self.src, p, field)?;
        if !self.workspace.contains(v, 0.0) {
            return Err(self.src.invalid(
                p.span(),
                field,
                format!(
                    "{v:?} lies outside the workspace {:?}..{:?}",
                    self.workspace.min, self.workspace.max
                ),
            ));
        }
        if let Some(z) = self.fixed_altitude_m {
            if (v[2] - z).abs() > EQUAL_TOL {
                return Err(self.src.invalid(
                    p.span(),
                    field,
                    format!("z = {} must equal fixed_altitude_m = {z}", v[2]),
                ));
            }
        }
        Ok(v)
    }

    /// Start or goal: position, clearance from every obstacle and yaw within its limit.
    fn pose(&self, table: &str, doc: &Spanned<PoseDoc>) -> Result<[f64; 4]> {
        let pose = doc.get_ref();
        let field = format!("{table}.position");
        let p = self.position(&pose.position, &field)?;
        for (i, o) in self.obstacles.iter().enumerate() {
            let distance = o.collider().clearance(p).distance_m;
            if distance < self.vehicle_radius_m {
                return Err(self.src.invalid(
                    pose.position.span(),
                    field,
                    format!(
                        "{p:?} is {distance:.3} m from obstacles[{i}] ({}), less than \
                         vehicle_radius_m = {}",
                        shape_name(o),
                        self.vehicle_radius_m
                    ),
                ));
            }
        }
        let yaw = self.yaw(
            &format!("{table}."),
            pose.yaw_rad.as_ref(),
            pose.yaw_deg.as_ref(),
        )?;
        Ok([p[0], p[1], p[2], yaw.unwrap_or(0.0)])
    }

    /// A yaw within the vehicle's yaw limit.
    fn yaw(
        &self,
        table: &str,
        rad: Option<&Spanned<f64>>,
        deg: Option<&Spanned<f64>>,
    ) -> Result<Option<f64>> {
        let Some((v, span, field)) = angle(self.src, table, rad, deg)? else {
            return Ok(None);
        };
        let limit = self.vehicle.yaw_max_rad;
        if v.abs() > limit {
            return Err(self.src.invalid(
                span,
                field,
                format!("|yaw| = {v} rad exceeds the vehicle's yaw_max_rad = {limit}"),
            ));
        }
        Ok(Some(v))
    }

    /// The segments of the path.
    fn segments(
        &self,
        doc: &Spanned<PathDoc>,
        start: [f64; 4],
        goal: [f64; 4],
        motion: MotionSize,
    ) -> Result<Vec<SegmentSpec>> {
        let path = doc.get_ref();
        let mode = path.mode.as_ref().map_or(PathMode::Free, |m| *m.get_ref());
        let misplaced = |key: &str, span: Range<usize>, wanted: &str| {
            self.src.invalid(
                span,
                format!("path.{key}"),
                format!("only used with path.mode = \"{wanted}\""),
            )
        };
        match mode {
            PathMode::Free => {
                if let Some(w) = &path.waypoints {
                    return Err(misplaced("waypoints", w.span(), "imposed"));
                }
                if let Some(s) = &path.spline {
                    return Err(misplaced("spline", s.span(), "imposed"));
                }
                self.free_segment(path, start, goal, motion)
                    .map(|s| vec![s])
            }
            PathMode::Imposed => {
                if let Some(n) = &path.control_points {
                    return Err(misplaced("control_points", n.span(), "free"));
                }
                if let Some(y) = &path.yaw {
                    return Err(misplaced("yaw", y.span(), "free"));
                }
                if let Some(p) = &path.points {
                    return Err(misplaced("points", p.span(), "free"));
                }
                match (&path.waypoints, &path.spline) {
                    (Some(w), None) => self.polyline(w, start, goal, motion),
                    (None, Some(s)) => self.spline(s, start, goal, motion).map(|s| vec![s]),
                    (Some(_), Some(s)) => Err(self.src.invalid(
                        s.span(),
                        "path.spline",
                        "give path.waypoints or path.spline, not both",
                    )),
                    (None, None) => Err(self.src.invalid(
                        path.mode.as_ref().map_or(doc.span(), Spanned::span),
                        "path.mode",
                        "an imposed path needs path.waypoints or path.spline",
                    )),
                }
            }
        }
    }

    fn free_segment(
        &self,
        path: &PathDoc,
        start: [f64; 4],
        goal: [f64; 4],
        motion: MotionSize,
    ) -> Result<SegmentSpec> {
        let np = match &path.control_points {
            Some(n) => count(
                self.src,
                n,
                "path.control_points",
                MIN_PATH_CONTROL_POINTS,
                MAX_CONTROL_POINTS,
            )?,
            None => DEFAULT_PATH_CONTROL_POINTS,
        };
        let yaw_free = path.yaw.as_ref().map_or(YawMode::Free, |y| *y.get_ref()) == YawMode::Free;
        let mut initial = Path::straight(start, goal, np + 2).ok_or_else(|| {
            self.src.invalid(
                0..0,
                "path.control_points",
                "cannot build a spline with this many control points",
            )
        })?;
        let mut pinned = vec![false; np + 2];
        pinned[0] = true;
        pinned[np + 1] = true;
        if let Some(points) = &path.points {
            let list = points.get_ref();
            if list.len() != np {
                return Err(self.src.invalid(
                    points.span(),
                    "path.points",
                    format!(
                        "needs exactly path.control_points = {np} entries, got {}",
                        list.len()
                    ),
                ));
            }
            for (i, point) in list.iter().enumerate() {
                let (p, yaw, pin) = self.point(i, point, yaw_free)?;
                let slot = &mut initial.control_mut()[i + 1];
                slot[0] = p[0];
                slot[1] = p[1];
                slot[2] = p[2];
                if let Some(yaw) = yaw {
                    slot[3] = yaw;
                }
                pinned[i + 1] = pin;
            }
        }
        Ok(SegmentSpec {
            path: initial,
            pinned,
            imposed: false,
            yaw_free,
            motion_free: motion.free,
            motion_knot_grading: motion.knot_grading,
        })
    }

    /// One `[[path.points]]` entry: position, optional yaw, pinned flag.
    fn point(
        &self,
        i: usize,
        doc: &Spanned<PointDoc>,
        yaw_free: bool,
    ) -> Result<([f64; 3], Option<f64>, bool)> {
        let point = doc.get_ref();
        let prefix = format!("path.points[{i}]");
        let p = self.position(&point.position, &format!("{prefix}.position"))?;
        let yaw = self.yaw(
            &format!("{prefix}."),
            point.yaw_rad.as_ref(),
            point.yaw_deg.as_ref(),
        )?;
        if let (false, Some(s)) = (yaw_free, point.yaw_rad.as_ref().or(point.yaw_deg.as_ref())) {
            return Err(self.src.invalid(
                s.span(),
                format!("{prefix}.yaw_rad"),
                "path.yaw = \"fixed\" interpolates yaw from start to goal: give no yaw here",
            ));
        }
        let pinned = point.pinned.as_ref().is_some_and(|p| *p.get_ref());
        Ok((p, yaw, pinned))
    }

    /// An imposed polyline: one straight rest-to-rest segment per leg, yaw spread by arc length.
    fn polyline(
        &self,
        doc: &Spanned<Vec<Spanned<[f64; 3]>>>,
        start: [f64; 4],
        goal: [f64; 4],
        motion: MotionSize,
    ) -> Result<Vec<SegmentSpec>> {
        let list = doc.get_ref();
        if list.len() < 2 || list.len() > MAX_WAYPOINTS {
            return Err(self.src.invalid(
                doc.span(),
                "path.waypoints",
                format!(
                    "needs from 2 (start and goal) to {MAX_WAYPOINTS} waypoints, got {}",
                    list.len()
                ),
            ));
        }
        let mut points = Vec::with_capacity(list.len());
        for (i, w) in list.iter().enumerate() {
            let field = format!("path.waypoints[{i}]");
            let p = self.position(w, &field)?;
            if let Some(&previous) = points.last() {
                if distance(previous, p) <= EQUAL_TOL {
                    return Err(self
                        .src
                        .invalid(w.span(), field, "repeats the previous waypoint"));
                }
            }
            points.push(p);
        }
        let ends = [(0, start, "start"), (list.len() - 1, goal, "goal")];
        for (i, end, name) in ends {
            if distance(points[i], [end[0], end[1], end[2]]) > EQUAL_TOL {
                return Err(self.src.invalid(
                    list[i].span(),
                    format!("path.waypoints[{i}]"),
                    format!(
                        "must equal {name}.position {:?}, got {:?}",
                        [end[0], end[1], end[2]],
                        points[i]
                    ),
                ));
            }
        }
        let total: f64 = points.windows(2).map(|w| distance(w[0], w[1])).sum();
        let mut travelled = 0.0;
        let mut corners = Vec::with_capacity(points.len());
        for (i, &p) in points.iter().enumerate() {
            if i > 0 {
                travelled += distance(points[i - 1], p);
            }
            let yaw = if i + 1 == points.len() {
                goal[3]
            } else {
                start[3] + (goal[3] - start[3]) * travelled / total
            };
            corners.push([p[0], p[1], p[2], yaw]);
        }
        corners
            .windows(2)
            .map(|leg| {
                let path = Path::straight(leg[0], leg[1], LEG_CONTROL_POINTS).ok_or_else(|| {
                    self.src
                        .invalid(doc.span(), "path.waypoints", "cannot build a leg")
                })?;
                Ok(SegmentSpec {
                    path,
                    pinned: vec![true; LEG_CONTROL_POINTS],
                    imposed: true,
                    yaw_free: false,
                    motion_free: motion.free,
                    motion_knot_grading: motion.knot_grading,
                })
            })
            .collect()
    }

    /// An imposed spline given by all its control points.
    fn spline(
        &self,
        doc: &Spanned<Vec<Spanned<[f64; 4]>>>,
        start: [f64; 4],
        goal: [f64; 4],
        motion: MotionSize,
    ) -> Result<SegmentSpec> {
        let list = doc.get_ref();
        let min = MIN_PATH_CONTROL_POINTS + 2;
        let max = MAX_CONTROL_POINTS + 2;
        if list.len() < min || list.len() > max {
            return Err(self.src.invalid(
                doc.span(),
                "path.spline",
                format!(
                    "needs from {min} control points (a quintic B-spline) to {max}, got {}",
                    list.len()
                ),
            ));
        }
        let mut control = Vec::with_capacity(list.len());
        for (i, c) in list.iter().enumerate() {
            let field = format!("path.spline[{i}]");
            let v = *c.get_ref();
            if !v.iter().all(|x| x.is_finite()) {
                return Err(self.src.invalid(
                    c.span(),
                    field,
                    format!("every entry must be a finite number, got {v:?}"),
                ));
            }
            let position = Spanned::new(c.span(), [v[0], v[1], v[2]]);
            self.position(&position, &field)?;
            control.push(v);
        }
        let ends = [(0, start, "start"), (list.len() - 1, goal, "goal")];
        for (i, end, name) in ends {
            if (0..4).any(|c| (control[i][c] - end[c]).abs() > EQUAL_TOL) {
                return Err(self.src.invalid(
                    list[i].span(),
                    format!("path.spline[{i}]"),
                    format!(
                        "must equal the {name} [x, y, z, yaw_rad] {end:?}, got {:?}",
                        control[i]
                    ),
                ));
            }
        }
        let count = control.len();
        let path = Path::new(control).ok_or_else(|| {
            self.src
                .invalid(doc.span(), "path.spline", "not a valid B-spline")
        })?;
        Ok(SegmentSpec {
            path,
            pinned: vec![true; count],
            imposed: true,
            yaw_free: false,
            motion_free: motion.free,
            motion_knot_grading: motion.knot_grading,
        })
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>().sqrt()
}

fn shape_name(o: &Obstacle) -> &'static str {
    match o {
        Obstacle::Box { .. } => "box",
        Obstacle::Sphere { .. } => "sphere",
        Obstacle::Cylinder { .. } => "cylinder",
    }
}
