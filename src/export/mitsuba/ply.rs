//! World-space triangle meshes for the export, and the binary little-endian PLY files Mitsuba 3
//! reads them from: `x y z` (float), `nx ny nz` when the mesh is smooth, `u v` when it has
//! texture coordinates, and faces as `list uchar int vertex_indices`.

use glam::{DMat3, DMat4, Vec2, Vec3};

/// Triangles placed in the world.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WorldMesh {
    pub positions: Vec<Vec3>,
    /// Per-vertex unit shading normals (smooth meshes).
    pub normals: Option<Vec<Vec3>>,
    pub uvs: Option<Vec<Vec2>>,
    pub tris: Vec<[u32; 3]>,
}

impl WorldMesh {
    /// `positions`, `normals` and `tris` of an object-space mesh carried to the world by
    /// `world_from_object`: normals by the inverse transpose, and a mirroring transform swaps two
    /// corners of each triangle so that its front (counter-clockwise) stays the transformed front.
    pub fn placed(
        positions: &[Vec3],
        normals: Option<&[Vec3]>,
        uvs: Option<&[Vec2]>,
        tris: &[[u32; 3]],
        world_from_object: &DMat4,
    ) -> WorldMesh {
        let x = *world_from_object;
        let normal_x = DMat3::from_mat4(x).inverse().transpose();
        let mirrored = DMat3::from_mat4(x).determinant() < 0.0;
        WorldMesh {
            positions: positions.iter().map(|p| x.transform_point3(p.as_dvec3()).as_vec3()).collect(),
            normals: normals
                .map(|ns| ns.iter().map(|n| (normal_x * n.as_dvec3()).normalize_or_zero().as_vec3()).collect()),
            uvs: uvs.map(<[Vec2]>::to_vec),
            tris: tris.iter().map(|&[a, b, c]| if mirrored { [a, c, b] } else { [a, b, c] }).collect(),
        }
    }

    /// The same triangles without per-vertex normals (faceted).
    pub fn flat(mut self) -> WorldMesh {
        self.normals = None;
        self
    }

    /// The mesh as a binary little-endian PLY file.
    pub fn to_ply(&self) -> Vec<u8> {
        let mut header = String::from("ply\nformat binary_little_endian 1.0\ncomment written by glint export\n");
        header += &format!("element vertex {}\n", self.positions.len());
        header += "property float x\nproperty float y\nproperty float z\n";
        if self.normals.is_some() {
            header += "property float nx\nproperty float ny\nproperty float nz\n";
        }
        if self.uvs.is_some() {
            header += "property float u\nproperty float v\n";
        }
        header += &format!("element face {}\nproperty list uchar int vertex_indices\nend_header\n", self.tris.len());
        let per_vertex = 3 + 3 * usize::from(self.normals.is_some()) + 2 * usize::from(self.uvs.is_some());
        let mut out = Vec::with_capacity(header.len() + self.positions.len() * per_vertex * 4 + self.tris.len() * 13);
        out.extend_from_slice(header.as_bytes());
        let put = |v: f32, out: &mut Vec<u8>| out.extend_from_slice(&v.to_le_bytes());
        for (i, p) in self.positions.iter().enumerate() {
            for v in p.to_array() {
                put(v, &mut out);
            }
            if let Some(n) = &self.normals {
                for v in n[i].to_array() {
                    put(v, &mut out);
                }
            }
            if let Some(uv) = &self.uvs {
                put(uv[i].x, &mut out);
                put(uv[i].y, &mut out);
            }
        }
        for t in &self.tris {
            out.push(3);
            for &i in t {
                out.extend_from_slice(&(i as i32).to_le_bytes());
            }
        }
        out
    }
}

/// A sphere as triangles (`rings` from pole to pole, `segments` around), in its own space, with
/// outward unit normals: for spheres Mitsuba cannot place (an ellipsoid is not a sphere).
pub fn tessellated_sphere(
    center: Vec3,
    radius: f32,
    rings: u32,
    segments: u32,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<[u32; 3]>) {
    let (mut positions, mut normals, mut tris) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..=segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            let n = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
            positions.push(center + n * radius);
            normals.push(n);
        }
    }
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (i * row + j, i * row + j + 1, (i + 1) * row + j, (i + 1) * row + j + 1);
            // Counter-clockwise seen from outside; the degenerate triangles at the poles are left out.
            if i != 0 {
                tris.push([a, c, b]);
            }
            if i != rings - 1 {
                tris.push([b, c, d]);
            }
        }
    }
    (positions, normals, tris)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::ply::parse_ply;

    #[test]
    fn ply_files_read_back() {
        let m = WorldMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: Some(vec![Vec3::Z; 3]),
            uvs: Some(vec![Vec2::ZERO, Vec2::X, Vec2::Y]),
            tris: vec![[0, 1, 2]],
        };
        let back = parse_ply(&m.to_ply()).expect("reads");
        assert_eq!(back.positions, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        assert_eq!(back.normals.expect("normals")[1], [0.0, 0.0, 1.0]);
        assert_eq!(back.uvs.expect("uvs")[2], [0.0, 1.0]);
        assert_eq!(back.triangles, [[0, 1, 2]]);
        let flat = parse_ply(&m.clone().flat().to_ply()).expect("reads");
        assert!(flat.normals.is_none());
    }

    #[test]
    fn mirroring_keeps_the_front() {
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let m = WorldMesh::placed(&tri, None, None, &[[0, 1, 2]], &DMat4::from_scale(glam::DVec3::new(1.0, 1.0, -1.0)));
        let [a, b, c] = m.tris[0].map(|i| m.positions[i as usize]);
        // The front was +z; mirrored in z it is -z, and the winding says so.
        assert!((b - a).cross(c - a).z < 0.0);
    }

    #[test]
    fn tessellated_spheres_face_out() {
        let (p, n, t) = tessellated_sphere(Vec3::ONE, 2.0, 8, 16);
        for &[a, b, c] in &t {
            let [a, b, c] = [a, b, c].map(|i| p[i as usize]);
            let face = (b - a).cross(c - a);
            assert!(face.length() > 0.0);
            assert!(face.dot((a + b + c) / 3.0 - Vec3::ONE) > 0.0, "outward");
        }
        assert!(n.iter().all(|v| (v.length() - 1.0).abs() < 1e-5));
    }
}
