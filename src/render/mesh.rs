//! Unit meshes shared by all instanced solids: cube, sphere, cylinder and ground quad.
//!
//! All meshes are indexed triangle lists with counter-clockwise front faces and outward normals.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// One vertex of a unit mesh.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct MeshVertex {
    /// Position in the mesh's own frame.
    pub position: [f32; 3],
    /// Unit outward normal.
    pub normal: [f32; 3],
}

/// The unit shapes every solid is an instance of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MeshKind {
    /// The cube `[-1, 1]^3` (scale by half extents).
    Cube,
    /// The unit sphere.
    Sphere,
    /// The cylinder of radius 1 around z, `z ∈ [-1, 1]`, with caps.
    Cylinder,
    /// The square `[-1, 1]^2` at z = 0 facing +z.
    Quad,
}

impl MeshKind {
    /// Every kind, in the order of [`MeshLibrary::ranges`].
    pub const ALL: [MeshKind; 4] = [Self::Cube, Self::Sphere, Self::Cylinder, Self::Quad];

    /// Index into [`MeshKind::ALL`].
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            Self::Cube => 0,
            Self::Sphere => 1,
            Self::Cylinder => 2,
            Self::Quad => 3,
        }
    }
}

/// Where one mesh lives inside the shared vertex and index arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct MeshRange {
    /// First index in the index array.
    pub first_index: u32,
    /// Number of indices.
    pub index_count: u32,
    /// Added to every index of this mesh.
    pub base_vertex: i32,
}

/// All unit meshes packed into one vertex array and one index array.
#[derive(Clone, Debug, Default)]
pub struct MeshLibrary {
    /// Vertices of every mesh.
    pub vertices: Vec<MeshVertex>,
    /// Indices of every mesh, relative to its `base_vertex`.
    pub indices: Vec<u32>,
    /// One range per [`MeshKind`], in [`MeshKind::ALL`] order.
    pub ranges: [MeshRange; 4],
}

impl MeshLibrary {
    /// Builds the library; `segments` sets the tessellation of round shapes (at least 8).
    #[must_use]
    pub fn new(segments: u32) -> Self {
        let segments = segments.max(8);
        let mut library = Self::default();
        for kind in MeshKind::ALL {
            let (vertices, indices) = match kind {
                MeshKind::Cube => cube(),
                MeshKind::Sphere => sphere(segments, segments / 2),
                MeshKind::Cylinder => cylinder(segments),
                MeshKind::Quad => quad(),
            };
            let range = MeshRange {
                first_index: library.indices.len() as u32,
                index_count: indices.len() as u32,
                base_vertex: library.vertices.len() as i32,
            };
            library.vertices.extend(vertices);
            library.indices.extend(indices);
            if let Some(slot) = library.ranges.get_mut(kind.index()) {
                *slot = range;
            }
        }
        library
    }

    /// The range of `kind`.
    #[must_use]
    pub fn range(&self, kind: MeshKind) -> MeshRange {
        self.ranges.get(kind.index()).copied().unwrap_or_default()
    }
}

fn vertex(position: Vec3, normal: Vec3) -> MeshVertex {
    MeshVertex {
        position: position.to_array(),
        normal: normal.to_array(),
    }
}

fn cube() -> (Vec<MeshVertex>, Vec<u32>) {
    let mut vertices = Vec::with_capacity(24);
    let mut indices = Vec::with_capacity(36);
    for axis in 0..3 {
        for sign in [1.0_f32, -1.0] {
            let mut normal = Vec3::ZERO;
            normal[axis] = sign;
            // Two tangents with tangent_u x tangent_v = normal (counter-clockwise seen from outside).
            let mut u = Vec3::ZERO;
            u[(axis + 1) % 3] = 1.0;
            let v = normal.cross(u);
            let base = vertices.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                vertices.push(vertex(normal + u * a + v * b, normal));
            }
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    (vertices, indices)
}

fn sphere(longitudes: u32, latitudes: u32) -> (Vec<MeshVertex>, Vec<u32>) {
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    for i in 0..=latitudes {
        let theta = std::f32::consts::PI * i as f32 / latitudes as f32;
        let (sin_t, cos_t) = theta.sin_cos();
        for j in 0..=longitudes {
            let phi = std::f32::consts::TAU * j as f32 / longitudes as f32;
            let (sin_p, cos_p) = phi.sin_cos();
            let n = Vec3::new(sin_t * cos_p, sin_t * sin_p, cos_t);
            vertices.push(vertex(n, n));
        }
    }
    let row = longitudes + 1;
    for i in 0..latitudes {
        for j in 0..longitudes {
            let a = i * row + j;
            let b = a + row;
            // From the north pole down: a (upper), b (lower); counter-clockwise seen from outside.
            indices.extend([a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    (vertices, indices)
}

fn cylinder(segments: u32) -> (Vec<MeshVertex>, Vec<u32>) {
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    // Side.
    for j in 0..=segments {
        let phi = std::f32::consts::TAU * j as f32 / segments as f32;
        let n = Vec3::new(phi.cos(), phi.sin(), 0.0);
        vertices.push(vertex(n - Vec3::Z, n));
        vertices.push(vertex(n + Vec3::Z, n));
    }
    for j in 0..segments {
        let a = 2 * j;
        indices.extend([a, a + 2, a + 1, a + 1, a + 2, a + 3]);
    }
    // Caps.
    for sign in [1.0_f32, -1.0] {
        let normal = Vec3::Z * sign;
        let centre = vertices.len() as u32;
        vertices.push(vertex(normal, normal));
        for j in 0..=segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            vertices.push(vertex(Vec3::new(phi.cos(), phi.sin(), sign), normal));
        }
        for j in 0..segments {
            let a = centre + 1 + j;
            if sign > 0.0 {
                indices.extend([centre, a, a + 1]);
            } else {
                indices.extend([centre, a + 1, a]);
            }
        }
    }
    (vertices, indices)
}

fn quad() -> (Vec<MeshVertex>, Vec<u32>) {
    let vertices = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .into_iter()
        .map(|(x, y)| vertex(Vec3::new(x, y, 0.0), Vec3::Z))
        .collect();
    (vertices, vec![0, 1, 2, 0, 2, 3])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle faces outwards: its geometric normal agrees with the vertex normals.
    #[test]
    fn triangles_are_counter_clockwise_from_outside() {
        let library = MeshLibrary::new(16);
        for kind in MeshKind::ALL {
            let range = library.range(kind);
            assert!(
                range.index_count > 0 && range.index_count % 3 == 0,
                "{kind:?}"
            );
            let start = range.first_index as usize;
            let end = start + range.index_count as usize;
            let Some(indices) = library.indices.get(start..end) else {
                panic!("range out of bounds for {kind:?}");
            };
            for tri in indices.chunks_exact(3) {
                let p = |k: usize| {
                    let i = (tri[k] as i32 + range.base_vertex) as usize;
                    let v = library.vertices[i];
                    (Vec3::from(v.position), Vec3::from(v.normal))
                };
                let ((a, na), (b, nb), (c, nc)) = (p(0), p(1), p(2));
                let face = (b - a).cross(c - a);
                if face.length() < 1e-7 {
                    continue; // degenerate triangle at a sphere pole
                }
                assert!(face.dot(na + nb + nc) > 0.0, "{kind:?} triangle {tri:?}");
            }
        }
    }
}
