//! Distinct initial routes: around obstacles, and to either side of the straight line.
//!
//! A local optimizer started from the straight line finds the optimum of the corridor it starts
//! in. To find the better corridor, the planner starts from several routes: shortest paths in the
//! visibility graph of the obstacles' footprints (inflated by the vehicle radius and a margin),
//! enumerated in order of length (Yen's k shortest paths) and kept only when they pass the
//! obstacles differently (a crossing signature per obstacle).
//!
//! Without obstacles a free path still has more than one local optimum, and the straight line
//! can sit on the watershed between them; on request the planner then starts from the line
//! bowed to either side instead ([`bowed_paths`], `PlanSettings::bowed_starts`).

use super::obstacles::Obstacle;
use super::problem::{Problem, SegmentSpec};
use super::trajectory::Path;
use std::collections::{BinaryHeap, HashSet};

type P2 = [f64; 2];

/// Up to `max_routes - 1` initial paths through distinct corridors, shortest first.
pub fn candidate_paths(problem: &Problem, spec: &SegmentSpec, max_routes: usize) -> Vec<Path> {
    let control = spec.path.control();
    let (start, goal) = (control[0], control[control.len() - 1]);
    let z_lo = start[2].min(goal[2]);
    let z_hi = start[2].max(goal[2]);
    let margin = problem.vehicle_radius_m + 0.15;
    let obstacles: Vec<&Obstacle> = problem
        .obstacles
        .iter()
        .filter(|o| {
            let [a, b] = o.z_range();
            a <= z_hi + margin && b >= z_lo - margin
        })
        .collect();
    if obstacles.is_empty() {
        return Vec::new();
    }
    let polygons: Vec<Vec<P2>> = obstacles.iter().map(|o| o.footprint(margin)).collect();
    let ws = problem.workspace;
    let mut nodes: Vec<P2> = vec![[start[0], start[1]], [goal[0], goal[1]]];
    for poly in &polygons {
        for &v in poly {
            let inside_ws =
                v[0] >= ws.min[0] && v[0] <= ws.max[0] && v[1] >= ws.min[1] && v[1] <= ws.max[1];
            if inside_ws && !polygons.iter().any(|p| strictly_inside(p, v)) {
                nodes.push(v);
            }
        }
    }
    let n = nodes.len();
    let mut adjacency = vec![Vec::new(); n];
    for i in 0..n {
        for j in i + 1..n {
            if visible(&polygons, nodes[i], nodes[j]) {
                let d = dist(nodes[i], nodes[j]);
                adjacency[i].push((j, d));
                adjacency[j].push((i, d));
            }
        }
    }
    let paths = yen_k_shortest(&adjacency, 0, 1, max_routes * 4);
    let mut signatures = HashSet::new();
    // The straight line's signature counts as taken: the caller already starts from it.
    signatures.insert(signature(&polygons, &[nodes[0], nodes[1]]));
    let mut result = Vec::new();
    for (_, path) in paths {
        let points: Vec<P2> = path.iter().map(|&i| nodes[i]).collect();
        if !signatures.insert(signature(&polygons, &points)) {
            continue;
        }
        if let Some(p) = polyline_to_spline(&points, start, goal, spec, problem) {
            result.push(p);
        }
        if result.len() + 1 >= max_routes {
            break;
        }
    }
    result
}

fn dist(a: P2, b: P2) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn cross(o: P2, a: P2, b: P2) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Strictly inside a counter-clockwise convex polygon.
fn strictly_inside(poly: &[P2], p: P2) -> bool {
    (0..poly.len()).all(|k| cross(poly[k], poly[(k + 1) % poly.len()], p) > 1e-9)
}

fn segments_cross(a: P2, b: P2, c: P2, d: P2) -> bool {
    let d1 = cross(c, d, a);
    let d2 = cross(c, d, b);
    let d3 = cross(a, b, c);
    let d4 = cross(a, b, d);
    d1 * d2 < -1e-12 && d3 * d4 < -1e-12
}

fn visible(polygons: &[Vec<P2>], a: P2, b: P2) -> bool {
    for poly in polygons {
        let m = poly.len();
        for k in 0..m {
            if segments_cross(a, b, poly[k], poly[(k + 1) % m]) {
                return false;
            }
        }
        // A chord between two vertices of the same polygon passes through its interior.
        for t in [0.25, 0.5, 0.75] {
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            if strictly_inside(poly, p) {
                return false;
            }
        }
    }
    true
}

/// Per obstacle: signed crossings of the route with the ray from the footprint's centroid
/// towards +y. Routes passing an obstacle on different sides get different signatures.
fn signature(polygons: &[Vec<P2>], route: &[P2]) -> Vec<i32> {
    polygons
        .iter()
        .map(|poly| {
            let c = poly
                .iter()
                .fold([0.0, 0.0], |acc, v| [acc[0] + v[0], acc[1] + v[1]]);
            let c = [c[0] / poly.len() as f64, c[1] / poly.len() as f64];
            let mut count = 0;
            for w in route.windows(2) {
                let (a, b) = (w[0], w[1]);
                if (a[0] - c[0]) * (b[0] - c[0]) < 0.0 {
                    let t = (c[0] - a[0]) / (b[0] - a[0]);
                    let y = a[1] + t * (b[1] - a[1]);
                    if y > c[1] {
                        count += if b[0] > a[0] { 1 } else { -1 };
                    }
                }
            }
            count
        })
        .collect()
}

fn dijkstra(
    adjacency: &[Vec<(usize, f64)>],
    source: usize,
    target: usize,
    banned_nodes: &HashSet<usize>,
    banned_edges: &HashSet<(usize, usize)>,
) -> Option<(f64, Vec<usize>)> {
    #[derive(PartialEq)]
    struct Item(f64, usize);
    impl Eq for Item {}
    impl PartialOrd for Item {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Item {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            o.0.total_cmp(&self.0)
        }
    }
    let n = adjacency.len();
    let mut best = vec![f64::INFINITY; n];
    let mut prev = vec![usize::MAX; n];
    let mut heap = BinaryHeap::new();
    best[source] = 0.0;
    heap.push(Item(0.0, source));
    while let Some(Item(d, u)) = heap.pop() {
        if d > best[u] {
            continue;
        }
        if u == target {
            break;
        }
        for &(v, w) in &adjacency[u] {
            if banned_nodes.contains(&v) || banned_edges.contains(&(u, v)) {
                continue;
            }
            if d + w < best[v] {
                best[v] = d + w;
                prev[v] = u;
                heap.push(Item(d + w, v));
            }
        }
    }
    if !best[target].is_finite() {
        return None;
    }
    let mut path = vec![target];
    let mut at = target;
    while at != source {
        at = prev[at];
        path.push(at);
    }
    path.reverse();
    Some((best[target], path))
}

fn path_cost(adjacency: &[Vec<(usize, f64)>], path: &[usize]) -> f64 {
    path.windows(2)
        .map(|w| {
            adjacency[w[0]]
                .iter()
                .find(|(v, _)| *v == w[1])
                .map_or(f64::INFINITY, |(_, d)| *d)
        })
        .sum()
}

/// Yen's algorithm: the `k` shortest loopless paths from `source` to `target`.
fn yen_k_shortest(
    adjacency: &[Vec<(usize, f64)>],
    source: usize,
    target: usize,
    k: usize,
) -> Vec<(f64, Vec<usize>)> {
    let mut found: Vec<(f64, Vec<usize>)> = Vec::new();
    let Some(first) = dijkstra(adjacency, source, target, &HashSet::new(), &HashSet::new()) else {
        return found;
    };
    found.push(first);
    let mut candidates: Vec<(f64, Vec<usize>)> = Vec::new();
    while found.len() < k {
        let last = found[found.len() - 1].1.clone();
        for i in 0..last.len() - 1 {
            let spur = last[i];
            let root = &last[..=i];
            let mut banned_edges = HashSet::new();
            for (_, p) in &found {
                if p.len() > i && p[..=i] == *root {
                    banned_edges.insert((p[i], p[i + 1]));
                    banned_edges.insert((p[i + 1], p[i]));
                }
            }
            let banned_nodes: HashSet<usize> = root[..i].iter().copied().collect();
            if let Some((_, tail)) = dijkstra(adjacency, spur, target, &banned_nodes, &banned_edges)
            {
                let mut total = root[..i].to_vec();
                total.extend(tail);
                let cost = path_cost(adjacency, &total);
                if !candidates.iter().any(|(_, p)| *p == total)
                    && !found.iter().any(|(_, p)| *p == total)
                {
                    candidates.push((cost, total));
                }
            }
        }
        if candidates.is_empty() {
            break;
        }
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        found.push(candidates.remove(0));
    }
    found
}

/// Share of the chord's length by which [`bowed_paths`] bows the straight line at its middle.
pub const BOW_FRACTION: f64 = 0.05;

/// For a free path that starts as the straight line from start to goal: that line bowed
/// sideways, once to each side, by [`BOW_FRACTION`] of its length at the middle (a half sine
/// over the control points), horizontally and perpendicular to the chord (along x for a
/// vertical chord). Pinned control points and yaw stay as they are, and every point stays in
/// the workspace. Empty for any other path (an imposed one, or a user's own initial guess).
///
/// Why: the straight line can lie on the watershed between two local optima, so that which one
/// the SQP reaches turns on details such as the sample count. Example 1 (no obstacles) reaches
/// 5.9326 s or 5.9548 s from the straight line depending on the sample count alone (the worse
/// at 50, 55, 62, 65 and 80 samples, the better at 58, 60 and 70), and 5.9326 s at every one
/// of those counts from the better of the two bowed lines.
pub fn bowed_paths(problem: &Problem, spec: &SegmentSpec) -> Vec<Path> {
    let control = spec.path.control();
    let count = control.len();
    let (start, goal) = (control[0], control[count - 1]);
    let has_free_points = (1..count - 1).any(|i| spec.pinned.get(i) != Some(&true));
    let Some(straight) = Path::straight(start, goal, count) else {
        return Vec::new();
    };
    let is_straight = straight
        .control()
        .iter()
        .zip(control)
        .all(|(a, b)| (0..4).all(|c| (a[c] - b[c]).abs() <= 1e-9 * (1.0 + a[c].abs())));
    if spec.imposed || !has_free_points || !is_straight {
        return Vec::new();
    }
    let chord: [f64; 3] = std::array::from_fn(|c| goal[c] - start[c]);
    let length = chord.iter().map(|v| v * v).sum::<f64>().sqrt();
    let horizontal = chord[0].hypot(chord[1]);
    let side = if horizontal > 1e-9 * (1.0 + length) {
        [-chord[1] / horizontal, chord[0] / horizontal, 0.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let ws = problem.workspace;
    [1.0, -1.0]
        .iter()
        .filter_map(|&sign| {
            let mut path = spec.path.clone();
            for (i, point) in path.control_mut().iter_mut().enumerate() {
                if i == 0 || i + 1 == count || spec.pinned.get(i) == Some(&true) {
                    continue;
                }
                let u = i as f64 / (count - 1) as f64;
                let offset = sign * BOW_FRACTION * length * (std::f64::consts::PI * u).sin();
                for c in 0..3 {
                    point[c] = (point[c] + side[c] * offset).clamp(ws.min[c], ws.max[c]);
                }
            }
            (path != spec.path).then_some(path)
        })
        .collect()
}

/// Control points spread along the polyline by arc length at the Greville abscissae, height and
/// yaw interpolated between the end points.
fn polyline_to_spline(
    points: &[P2],
    start: [f64; 4],
    goal: [f64; 4],
    spec: &SegmentSpec,
    problem: &Problem,
) -> Option<Path> {
    let count = spec.path.control().len();
    let template = Path::new(spec.path.control().to_vec())?;
    let greville = template.basis().greville();
    let lengths: Vec<f64> = points.windows(2).map(|w| dist(w[0], w[1])).collect();
    let total: f64 = lengths.iter().sum();
    if total <= 0.0 {
        return None;
    }
    let at = |u: f64| -> P2 {
        let mut target = u * total;
        for (k, &l) in lengths.iter().enumerate() {
            if target <= l || k + 1 == lengths.len() {
                let t = if l > 0.0 { (target / l).min(1.0) } else { 0.0 };
                let (a, b) = (points[k], points[k + 1]);
                return [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            }
            target -= l;
        }
        points[points.len() - 1]
    };
    let ws = problem.workspace;
    let mut control: Vec<[f64; 4]> = greville
        .iter()
        .map(|&u| {
            let xy = at(u);
            [
                xy[0].clamp(ws.min[0], ws.max[0]),
                xy[1].clamp(ws.min[1], ws.max[1]),
                start[2] + u * (goal[2] - start[2]),
                start[3] + u * (goal[3] - start[3]),
            ]
        })
        .collect();
    // Pinned control points stay where the user put them.
    for (i, c) in control.iter_mut().enumerate() {
        if i == 0 || i + 1 == count || spec.pinned.get(i) == Some(&true) {
            *c = spec.path.control()[i];
        }
    }
    Path::new(control)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_shortest_paths_in_a_square() {
        // 0 - 2 - 1 and 0 - 3 - 1, plus a long detour 0 - 4 - 1.
        let mut adj = vec![Vec::new(); 5];
        let mut edge = |a: usize, b: usize, d: f64| {
            adj[a].push((b, d));
            adj[b].push((a, d));
        };
        edge(0, 2, 1.0);
        edge(2, 1, 1.0);
        edge(0, 3, 1.0);
        edge(3, 1, 1.5);
        edge(0, 4, 3.0);
        edge(4, 1, 3.0);
        let paths = yen_k_shortest(&adj, 0, 1, 5);
        let costs: Vec<f64> = paths.iter().map(|p| p.0).collect();
        assert_eq!(costs[..3], [2.0, 2.5, 6.0]);
    }

    fn free_line(count: usize) -> (Problem, SegmentSpec) {
        let path = Path::straight([1.0, 1.0, 0.0, 0.0], [12.0, 6.0, 9.0, 0.0], count).unwrap();
        let spec = SegmentSpec {
            path,
            pinned: vec![false; count],
            imposed: false,
            yaw_free: true,
            motion_free: 2,
            motion_knot_grading: 0.0,
        };
        let problem = Problem {
            vehicle: crate::planner::model::Vehicle::default(),
            workspace: crate::planner::problem::Workspace {
                min: [0.0; 3],
                max: [14.0; 3],
            },
            obstacles: Vec::new(),
            vehicle_radius_m: 0.3,
            fixed_altitude_m: None,
            segments: vec![spec.clone()],
            samples: 60,
        };
        (problem, spec)
    }

    #[test]
    fn the_straight_line_is_bowed_to_both_sides_by_the_share_of_its_length() {
        let (problem, mut spec) = free_line(11);
        spec.pinned[3] = true;
        let bowed = bowed_paths(&problem, &spec);
        assert_eq!(bowed.len(), 2);
        let line = spec.path.control();
        let chord = [11.0, 5.0, 9.0];
        let length = (121.0_f64 + 25.0 + 81.0).sqrt();
        let side = [-5.0 / 146.0_f64.sqrt(), 11.0 / 146.0_f64.sqrt(), 0.0];
        for (path, sign) in bowed.iter().zip([1.0, -1.0]) {
            for (i, (p, q)) in path.control().iter().zip(line).enumerate() {
                let d: [f64; 4] = std::array::from_fn(|c| p[c] - q[c]);
                // Yaw, the end points and the pinned point stay; the others move sideways only.
                assert_eq!(d[3], 0.0);
                if i == 0 || i == 10 || i == 3 {
                    assert_eq!(d, [0.0; 4], "point {i}");
                    continue;
                }
                let along: f64 = (0..3).map(|c| d[c] * chord[c]).sum();
                assert!(along.abs() < 1e-12, "point {i} moved along the chord");
                let expected =
                    sign * BOW_FRACTION * length * (std::f64::consts::PI * i as f64 / 10.0).sin();
                let sideways: f64 = (0..3).map(|c| d[c] * side[c]).sum();
                assert!((sideways - expected).abs() < 1e-12, "point {i}: {sideways}");
            }
        }
    }

    #[test]
    fn only_a_free_straight_line_is_bowed() {
        let (problem, spec) = free_line(9);
        let imposed = SegmentSpec {
            imposed: true,
            ..spec.clone()
        };
        assert!(bowed_paths(&problem, &imposed).is_empty());
        let all_pinned = SegmentSpec {
            pinned: vec![true; 9],
            ..spec.clone()
        };
        assert!(bowed_paths(&problem, &all_pinned).is_empty());
        let mut own_guess = spec.clone();
        own_guess.path.control_mut()[4][2] += 1.0;
        assert!(bowed_paths(&problem, &own_guess).is_empty());
    }

    #[test]
    fn bowed_points_stay_in_the_workspace() {
        let (mut problem, spec) = free_line(9);
        // A workspace whose y range ends at the line: the side towards +y is clipped to it.
        problem.workspace.max[1] = 6.0;
        problem.workspace.min[0] = 1.0;
        for path in bowed_paths(&problem, &spec) {
            assert!(path
                .control()
                .iter()
                .all(|p| problem.workspace.contains([p[0], p[1], p[2]], 0.0)));
        }
    }

    #[test]
    fn signatures_tell_sides_apart() {
        let square = vec![[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]];
        let below = signature(std::slice::from_ref(&square), &[[0.0, 0.0], [3.0, 0.0]]);
        let above = signature(&[square], &[[0.0, 0.0], [0.0, 3.0], [3.0, 3.0], [3.0, 0.0]]);
        assert_ne!(below, above);
    }
}
