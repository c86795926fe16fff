//! Structural edits of the scene document: adding and deleting control points and obstacles,
//! moving and resizing obstacles. Each changes the draft only; the editor commits it (one undo
//! step) and the scene check refuses what the planner could not use.

use super::document::{path_mode, spanned};
use crate::scene::schema::{ObstacleDoc, PathMode, PointDoc, SceneDoc, ShapeKind};
use crate::scene::{MAX_CONTROL_POINTS, MIN_PATH_CONTROL_POINTS};

/// Smallest obstacle size kept by resizing (m).
const MIN_OBSTACLE_SIZE_M: f64 = 0.05;

/// The free path's listed interior points (None when the path is not free or not listed).
fn points_mut(doc: &mut SceneDoc) -> Option<&mut Vec<toml::Spanned<PointDoc>>> {
    if path_mode(doc) != PathMode::Free {
        return None;
    }
    doc.path
        .as_mut()
        .and_then(|p| p.get_mut().points.as_mut())
        .map(toml::Spanned::get_mut)
}

fn set_count(doc: &mut SceneDoc, count: usize) {
    if let Some(path) = doc.path.as_mut() {
        path.get_mut().control_points = Some(spanned(count as i64));
    }
}

/// Inserts a free point halfway between handle `handle` (0 = start, k = interior point k) and
/// the next one. The points must be listed (see `materialize_points`).
///
/// # Errors
/// When the path is not free, the points are not listed, the handle does not exist or the path
/// has the most control points allowed.
pub fn insert_point_after(doc: &mut SceneDoc, handle: usize) -> Result<(), String> {
    let start = *doc.start.get_ref().position.get_ref();
    let goal = *doc.goal.get_ref().position.get_ref();
    let Some(points) = points_mut(doc) else {
        return Err("control points can be added to a free path only".to_owned());
    };
    let count = points.len();
    if count >= MAX_CONTROL_POINTS {
        return Err(format!(
            "a path has at most {MAX_CONTROL_POINTS} control points"
        ));
    }
    if handle > count {
        return Err(format!("there is no control point {handle}"));
    }
    let position = |k: usize| -> [f64; 3] {
        match k {
            0 => start,
            k if k > count => goal,
            k => *points[k - 1].get_ref().position.get_ref(),
        }
    };
    let (a, b) = (position(handle), position(handle + 1));
    let middle = [0, 1, 2].map(|c| 0.5 * (a[c] + b[c]));
    points.insert(
        handle,
        spanned(PointDoc {
            position: spanned(middle),
            yaw_rad: None,
            yaw_deg: None,
            pinned: None,
        }),
    );
    set_count(doc, count + 1);
    Ok(())
}

/// Deletes interior point `index` (0-based among the interior points).
///
/// # Errors
/// When the path is not free or not listed, the point does not exist, or the path would have
/// fewer than the scene's minimum of control points.
pub fn delete_point(doc: &mut SceneDoc, index: usize) -> Result<(), String> {
    let Some(points) = points_mut(doc) else {
        return Err("control points can be deleted from a free path only".to_owned());
    };
    let count = points.len();
    if index >= count {
        return Err(format!("there is no control point {}", index + 1));
    }
    if count <= MIN_PATH_CONTROL_POINTS {
        return Err(format!(
            "a free path needs at least {MIN_PATH_CONTROL_POINTS} control points"
        ));
    }
    points.remove(index);
    set_count(doc, count - 1);
    Ok(())
}

/// A new obstacle of `kind` centred at `center`, about `size` m across.
pub fn new_obstacle(kind: ShapeKind, center: [f64; 3], size: f64) -> ObstacleDoc {
    let half = 0.5 * size;
    let mut o = ObstacleDoc {
        shape: spanned(kind),
        min: None,
        max: None,
        yaw_rad: None,
        yaw_deg: None,
        center: None,
        radius: None,
        center_xy: None,
        z_min: None,
        z_max: None,
    };
    match kind {
        ShapeKind::Box => {
            o.min = Some(spanned(center.map(|c| c - half)));
            o.max = Some(spanned(center.map(|c| c + half)));
        }
        ShapeKind::Sphere => {
            o.center = Some(spanned(center));
            o.radius = Some(spanned(half));
        }
        ShapeKind::Cylinder => {
            o.center_xy = Some(spanned([center[0], center[1]]));
            o.radius = Some(spanned(0.5 * half));
            o.z_min = Some(spanned(center[2] - half));
            o.z_max = Some(spanned(center[2] + half));
        }
    }
    o
}

/// Appends an obstacle; returns its index.
pub fn add_obstacle(doc: &mut SceneDoc, obstacle: ObstacleDoc) -> usize {
    doc.obstacles.push(spanned(obstacle));
    doc.obstacles.len() - 1
}

/// Deletes obstacle `index`; false when there is none.
pub fn delete_obstacle(doc: &mut SceneDoc, index: usize) -> bool {
    if index < doc.obstacles.len() {
        doc.obstacles.remove(index);
        true
    } else {
        false
    }
}

/// The centre of an obstacle as written (a cylinder's is the middle of its axis).
pub fn obstacle_center(o: &ObstacleDoc) -> Option<[f64; 3]> {
    let get3 = |v: &Option<toml::Spanned<[f64; 3]>>| v.as_ref().map(|s| *s.get_ref());
    let get = |v: &Option<toml::Spanned<f64>>| v.as_ref().map(|s| *s.get_ref());
    match *o.shape.get_ref() {
        ShapeKind::Box => {
            let (a, b) = (get3(&o.min)?, get3(&o.max)?);
            Some([0, 1, 2].map(|c| 0.5 * (a[c] + b[c])))
        }
        ShapeKind::Sphere => get3(&o.center),
        ShapeKind::Cylinder => {
            let c = o.center_xy.as_ref()?.get_ref();
            Some([c[0], c[1], 0.5 * (get(&o.z_min)? + get(&o.z_max)?)])
        }
    }
}

/// Moves obstacle `index` so that its centre is at `center`; false when it has none.
pub fn set_obstacle_center(doc: &mut SceneDoc, index: usize, center: [f64; 3]) -> bool {
    let Some(o) = doc.obstacles.get_mut(index).map(toml::Spanned::get_mut) else {
        return false;
    };
    let Some(old) = obstacle_center(o) else {
        return false;
    };
    let d = [0, 1, 2].map(|c| center[c] - old[c]);
    let shift3 = |v: &mut Option<toml::Spanned<[f64; 3]>>| {
        if let Some(v) = v.as_mut() {
            let v = v.get_mut();
            for c in 0..3 {
                v[c] += d[c];
            }
        }
    };
    let shift = |v: &mut Option<toml::Spanned<f64>>, by: f64| {
        if let Some(v) = v.as_mut() {
            *v.get_mut() += by;
        }
    };
    match *o.shape.get_ref() {
        ShapeKind::Box => {
            shift3(&mut o.min);
            shift3(&mut o.max);
        }
        ShapeKind::Sphere => shift3(&mut o.center),
        ShapeKind::Cylinder => {
            if let Some(c) = o.center_xy.as_mut() {
                let c = c.get_mut();
                c[0] += d[0];
                c[1] += d[1];
            }
            shift(&mut o.z_min, d[2]);
            shift(&mut o.z_max, d[2]);
        }
    }
    true
}

/// Scales obstacle `index` by `factor` about its centre (sizes stay above a few cm); false when
/// there is no such obstacle.
pub fn scale_obstacle(doc: &mut SceneDoc, index: usize, factor: f64) -> bool {
    if !(factor.is_finite() && factor > 0.0) {
        return false;
    }
    let Some(o) = doc.obstacles.get_mut(index).map(toml::Spanned::get_mut) else {
        return false;
    };
    let Some(center) = obstacle_center(o) else {
        return false;
    };
    let scaled = |half: f64| (half * factor).max(0.5 * MIN_OBSTACLE_SIZE_M);
    match *o.shape.get_ref() {
        ShapeKind::Box => {
            if let (Some(min), Some(max)) = (o.min.as_mut(), o.max.as_mut()) {
                let (min, max) = (min.get_mut(), max.get_mut());
                for c in 0..3 {
                    let half = scaled(0.5 * (max[c] - min[c]).abs());
                    min[c] = center[c] - half;
                    max[c] = center[c] + half;
                }
            }
        }
        ShapeKind::Sphere => {
            if let Some(r) = o.radius.as_mut() {
                *r.get_mut() = scaled(*r.get_ref());
            }
        }
        ShapeKind::Cylinder => {
            if let Some(r) = o.radius.as_mut() {
                *r.get_mut() = scaled(*r.get_ref());
            }
            if let (Some(lo), Some(hi)) = (o.z_min.as_mut(), o.z_max.as_mut()) {
                let half = scaled(0.5 * (*hi.get_ref() - *lo.get_ref()).abs());
                *lo.get_mut() = center[2] - half;
                *hi.get_mut() = center[2] + half;
            }
        }
    }
    true
}

/// Sets a box's side lengths keeping its centre; false when it is not a box.
pub fn set_box_size(o: &mut ObstacleDoc, size: [f64; 3]) -> bool {
    if *o.shape.get_ref() != ShapeKind::Box {
        return false;
    }
    let Some(center) = obstacle_center(o) else {
        return false;
    };
    let (Some(min), Some(max)) = (o.min.as_mut(), o.max.as_mut()) else {
        return false;
    };
    let (min, max) = (min.get_mut(), max.get_mut());
    for c in 0..3 {
        let half = 0.5 * size[c].max(MIN_OBSTACLE_SIZE_M);
        min[c] = center[c] - half;
        max[c] = center[c] + half;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::document::materialize_points;
    use crate::scene;

    fn free_doc() -> SceneDoc {
        let scene = scene::load(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/example1.toml"))
            .expect("example1 loads");
        let control = scene.problem().segments[0].path.control().to_vec();
        let mut doc = scene.doc().clone();
        materialize_points(&mut doc, &control);
        doc
    }

    fn count(doc: &SceneDoc) -> (usize, i64) {
        let path = doc.path.as_ref().unwrap().get_ref();
        (
            path.points.as_ref().unwrap().get_ref().len(),
            *path.control_points.as_ref().unwrap().get_ref(),
        )
    }

    #[test]
    fn inserting_and_deleting_points_keeps_np_in_step() {
        let mut doc = free_doc();
        let (n, np) = count(&doc);
        assert_eq!(n as i64, np);
        insert_point_after(&mut doc, 0).unwrap();
        assert_eq!(count(&doc), (n + 1, np + 1));
        let start = *doc.start.get_ref().position.get_ref();
        let points = doc.path.as_ref().unwrap().get_ref().points.clone().unwrap();
        let first = *points.get_ref()[0].get_ref().position.get_ref();
        let second = *points.get_ref()[1].get_ref().position.get_ref();
        for c in 0..3 {
            assert!((first[c] - 0.5 * (start[c] + second[c])).abs() < 1e-12);
        }
        assert!(scene::Scene::from_doc(doc.clone(), "t").is_ok());
        delete_point(&mut doc, 0).unwrap();
        assert_eq!(count(&doc), (n, np));
        assert!(insert_point_after(&mut doc, n + 1).is_err());
        while count(&doc).0 > MIN_PATH_CONTROL_POINTS {
            delete_point(&mut doc, 0).unwrap();
        }
        let refused = delete_point(&mut doc, 0).unwrap_err();
        assert!(refused.contains("at least"), "{refused}");
        assert!(scene::Scene::from_doc(doc, "t").is_ok());
    }

    #[test]
    fn obstacles_are_added_moved_resized_and_deleted() {
        let mut doc = free_doc();
        let before = doc.obstacles.len();
        for kind in [ShapeKind::Box, ShapeKind::Sphere, ShapeKind::Cylinder] {
            let i = add_obstacle(&mut doc, new_obstacle(kind, [7.0, 11.0, 7.0], 1.0));
            assert!(set_obstacle_center(&mut doc, i, [7.0, 12.0, 8.0]));
            let c = obstacle_center(doc.obstacles[i].get_ref()).unwrap();
            assert!((c[1] - 12.0).abs() < 1e-12 && (c[2] - 8.0).abs() < 1e-12);
            assert!(scale_obstacle(&mut doc, i, 2.0));
            let c2 = obstacle_center(doc.obstacles[i].get_ref()).unwrap();
            assert!(
                (0..3).all(|k| (c[k] - c2[k]).abs() < 1e-12),
                "scaling keeps the centre"
            );
        }
        let b = doc.obstacles[before].get_ref();
        let size = b.max.as_ref().unwrap().get_ref()[0] - b.min.as_ref().unwrap().get_ref()[0];
        assert!((size - 2.0).abs() < 1e-12);
        assert_eq!(doc.obstacles.len(), before + 3);
        assert!(scene::Scene::from_doc(doc.clone(), "t").is_ok());
        assert!(delete_obstacle(&mut doc, before));
        assert!(!delete_obstacle(&mut doc, 99));
        assert_eq!(doc.obstacles.len(), before + 2);
    }
}
