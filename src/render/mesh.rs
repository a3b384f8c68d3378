//! Unit meshes of the 3D view, built once and scaled per instance: a sphere, a capped
//! cylinder, a cone, a disc and the ground quad. Positions and normals are in the mesh's own
//! frame; the shaders colour the shell from its object-space position, so no texture
//! coordinates are needed.

use std::f32::consts::{PI, TAU};

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// One mesh vertex: position and unit normal.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// An indexed triangle list.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    /// Counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}

impl Mesh {
    fn push(&mut self, position: Vec3, normal: Vec3) -> u32 {
        let index = self.vertices.len() as u32;
        self.vertices.push(Vertex {
            position: position.to_array(),
            normal: normal.to_array(),
        });
        index
    }

    fn triangle(&mut self, a: u32, b: u32, c: u32) {
        self.indices.extend([a, b, c]);
    }

    /// Appends `other`, returning the index range it occupies.
    pub fn append(&mut self, other: &Mesh) -> std::ops::Range<u32> {
        let base = self.vertices.len() as u32;
        let start = self.indices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.indices.extend(other.indices.iter().map(|i| i + base));
        start..self.indices.len() as u32
    }
}

/// Unit sphere at the origin with `rings` latitude bands and `segments` longitudes: one
/// vertex per pole, no seam, so every edge is shared by exactly two triangles.
pub fn sphere(rings: u32, segments: u32) -> Mesh {
    let (rings, segments) = (rings.max(2), segments.max(3));
    let mut mesh = Mesh::default();
    let top = mesh.push(Vec3::Z, Vec3::Z);
    for ring in 1..rings {
        let polar = PI * ring as f32 / rings as f32;
        for segment in 0..segments {
            let azimuth = TAU * segment as f32 / segments as f32;
            let p = Vec3::new(
                polar.sin() * azimuth.cos(),
                polar.sin() * azimuth.sin(),
                polar.cos(),
            );
            mesh.push(p, p);
        }
    }
    let bottom = mesh.push(-Vec3::Z, -Vec3::Z);
    let at = |ring: u32, segment: u32| 1 + (ring - 1) * segments + segment % segments;
    for s in 0..segments {
        mesh.triangle(top, at(1, s), at(1, s + 1));
        for ring in 1..rings - 1 {
            let (a, b) = (at(ring, s), at(ring, s + 1));
            let (c, d) = (at(ring + 1, s), at(ring + 1, s + 1));
            mesh.triangle(a, c, d);
            mesh.triangle(a, d, b);
        }
        mesh.triangle(bottom, at(rings - 1, s + 1), at(rings - 1, s));
    }
    mesh
}

/// Cylinder of radius 1 along +Z from z = 0 to z = 1, with flat caps.
pub fn cylinder(segments: u32) -> Mesh {
    let segments = segments.max(3);
    let mut mesh = Mesh::default();
    let ring = |s: u32| {
        let a = TAU * s as f32 / segments as f32;
        Vec3::new(a.cos(), a.sin(), 0.0)
    };
    for s in 0..segments {
        let (p, q) = (ring(s), ring(s + 1));
        let a = mesh.push(p, p);
        let b = mesh.push(q, q);
        let c = mesh.push(q + Vec3::Z, q);
        let d = mesh.push(p + Vec3::Z, p);
        mesh.triangle(a, b, c);
        mesh.triangle(a, c, d);
    }
    cap(&mut mesh, segments, 0.0, -Vec3::Z);
    cap(&mut mesh, segments, 1.0, Vec3::Z);
    mesh
}

/// Cone of base radius 1 at z = 0 with its apex at z = 1, base capped.
pub fn cone(segments: u32) -> Mesh {
    let segments = segments.max(3);
    let mut mesh = Mesh::default();
    for s in 0..segments {
        let (a0, a1) = (
            TAU * s as f32 / segments as f32,
            TAU * (s + 1) as f32 / segments as f32,
        );
        let p = Vec3::new(a0.cos(), a0.sin(), 0.0);
        let q = Vec3::new(a1.cos(), a1.sin(), 0.0);
        // The side's normal leans up by 45° (radius equals height).
        let normal = |v: Vec3| (v + Vec3::Z).normalize_or(Vec3::Z);
        let mid = (p + q).normalize_or(Vec3::X);
        let a = mesh.push(p, normal(p));
        let b = mesh.push(q, normal(q));
        let c = mesh.push(Vec3::Z, normal(mid));
        mesh.triangle(a, b, c);
    }
    cap(&mut mesh, segments, 0.0, -Vec3::Z);
    mesh
}

/// Disc of radius 1 in the plane z = 0, facing +Z.
pub fn disc(segments: u32) -> Mesh {
    let mut mesh = Mesh::default();
    cap(&mut mesh, segments.max(3), 0.0, Vec3::Z);
    mesh
}

/// Square from (−1, −1) to (1, 1) in the plane z = 0, facing +Z.
pub fn quad() -> Mesh {
    let mut mesh = Mesh::default();
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let [a, b, c, d] = corners.map(|(x, y)| mesh.push(Vec3::new(x, y, 0.0), Vec3::Z));
    mesh.triangle(a, b, c);
    mesh.triangle(a, c, d);
    mesh
}

/// A fan closing a unit circle at height `z`, facing `normal` (±Z).
fn cap(mesh: &mut Mesh, segments: u32, z: f32, normal: Vec3) {
    let centre = mesh.push(Vec3::new(0.0, 0.0, z), normal);
    let first = mesh.vertices.len() as u32;
    for s in 0..segments {
        let a = TAU * s as f32 / segments as f32;
        mesh.push(Vec3::new(a.cos(), a.sin(), z), normal);
    }
    for s in 0..segments {
        let (p, q) = (first + s, first + (s + 1) % segments);
        if normal.z > 0.0 {
            mesh.triangle(centre, p, q);
        } else {
            mesh.triangle(centre, q, p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// Every directed edge occurs once and its reverse once: each edge is shared by exactly
    /// two triangles, wound consistently (a closed, oriented surface).
    fn assert_closed(mesh: &Mesh) {
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for t in mesh.indices.chunks_exact(3) {
            for edge in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry(edge).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1, "edge {a}->{b} occurs {count} times");
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}->{b} has no twin");
        }
    }

    #[test]
    fn sphere_is_closed_with_unit_outward_normals() {
        let mesh = sphere(12, 24);
        assert_closed(&mesh);
        assert_eq!(mesh.indices.len() % 3, 0);
        for v in &mesh.vertices {
            let (p, n) = (Vec3::from(v.position), Vec3::from(v.normal));
            assert!((n.length() - 1.0).abs() < 1e-6, "normal {n} is not unit");
            assert!(
                (p.length() - 1.0).abs() < 1e-6,
                "vertex {p} is off the sphere"
            );
            assert!(p.dot(n) > 0.999, "normal {n} does not point outward at {p}");
        }
        // Outward winding: each triangle's geometric normal agrees with its vertices'.
        for t in mesh.indices.chunks_exact(3) {
            let [a, b, c] =
                [t[0], t[1], t[2]].map(|i| Vec3::from(mesh.vertices[i as usize].position));
            let face = (b - a).cross(c - a);
            assert!(face.dot(a + b + c) > 0.0, "triangle {t:?} faces inward");
        }
    }

    #[test]
    fn other_meshes_have_unit_normals_and_whole_triangles() {
        for mesh in [cylinder(16), cone(16), disc(16), quad()] {
            assert_eq!(mesh.indices.len() % 3, 0);
            assert!(
                mesh.indices
                    .iter()
                    .all(|&i| (i as usize) < mesh.vertices.len())
            );
            for v in &mesh.vertices {
                assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn append_offsets_indices() {
        let mut all = quad();
        let range = all.append(&disc(8));
        assert_eq!(range, 6..6 + 24);
        assert!(all.indices[6..].iter().all(|&i| i >= 4));
    }
}
