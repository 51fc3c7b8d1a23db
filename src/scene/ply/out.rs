//! The mesh being built from the records of a body, ascii or binary: vertex values checked and
//! stored, face indices checked and fan-triangulated, and the pieces of an element read in
//! parallel joined in order.

use super::header::Role;
use super::{BodyPos, MAX_VALUE, PlyError, PlyMesh};

/// The mesh being built.
pub(super) struct Out {
    pub(super) mesh: PlyMesh,
    /// The vertex element's count, once seen in the header.
    pub(super) vertex_count: Option<u64>,
    /// Validated indices of the face being read.
    pub(super) idx: Vec<u32>,
}

impl Out {
    /// An empty mesh of the same kind (the same vertex values present, the same vertex count),
    /// for one piece of an element read in parallel.
    pub(super) fn empty_like(&self) -> Out {
        let mesh = PlyMesh {
            normals: self.mesh.normals.as_ref().map(|_| Vec::new()),
            uvs: self.mesh.uvs.as_ref().map(|_| Vec::new()),
            ..PlyMesh::default()
        };
        Out { mesh, vertex_count: self.vertex_count, idx: Vec::new() }
    }

    /// Appends what `piece` read (after everything read so far).
    pub(super) fn append(&mut self, piece: Out) {
        let (m, p) = (&mut self.mesh, piece.mesh);
        m.positions.extend(p.positions);
        if let (Some(a), Some(b)) = (&mut m.normals, p.normals) {
            a.extend(b);
        }
        if let (Some(a), Some(b)) = (&mut m.uvs, p.uvs) {
            a.extend(b);
        }
        m.triangles.extend(p.triangles);
        m.skipped_faces += p.skipped_faces;
    }

    pub(super) fn reserve(&mut self, role: Role, n: usize) {
        let m = &mut self.mesh;
        match role {
            Role::Vertex => {
                m.positions.reserve(n);
                if let Some(v) = &mut m.normals {
                    v.reserve(n);
                }
                if let Some(v) = &mut m.uvs {
                    v.reserve(n);
                }
            }
            Role::Face => m.triangles.reserve(n),
            Role::Other => {}
        }
    }

    fn vertex(&mut self, v: &[f64; 8], vertex: u64, at: BodyPos) -> Result<(), PlyError> {
        let m = &mut self.mesh;
        let used = [
            (0..3, "coordinate", true),
            (3..6, "normal", m.normals.is_some()),
            (6..8, "texture coordinate", m.uvs.is_some()),
        ];
        for (range, what, present) in used {
            if let Some(&value) = v[range].iter().find(|x| !(x.is_finite() && x.abs() <= MAX_VALUE))
                && present
            {
                return Err(PlyError::NotFinite { at, vertex, what, value });
            }
        }
        m.positions.push([v[0] as f32, v[1] as f32, v[2] as f32]);
        if let Some(n) = &mut m.normals {
            n.push([v[3] as f32, v[4] as f32, v[5] as f32]);
        }
        if let Some(uv) = &mut m.uvs {
            uv.push([v[6] as f32, v[7] as f32]);
        }
        Ok(())
    }

    pub(super) fn index(&mut self, v: f64, face: u64, at: BodyPos) -> Result<(), PlyError> {
        let vertex_count = self.vertex_count.unwrap_or(0);
        if v >= 0.0 && v < vertex_count as f64 && v <= f64::from(u32::MAX) {
            self.idx.push(v as u32);
            return Ok(());
        }
        let index = v as i64;
        Err(PlyError::IndexOutOfRange { at, face, index, vertex_count })
    }

    pub(super) fn finish(&mut self, role: Role, v: &[f64; 8], index: u64, at: BodyPos) -> Result<(), PlyError> {
        match role {
            Role::Vertex => self.vertex(v, index, at)?,
            Role::Face => self.face(),
            Role::Other => {}
        }
        Ok(())
    }

    /// Fan-triangulates the indices in `idx` and clears it.
    fn face(&mut self) {
        let m = &mut self.mesh;
        match self.idx.as_slice() {
            [a, rest @ ..] if rest.len() >= 2 => {
                for w in rest.windows(2) {
                    if let [b, c] = *w {
                        if *a == b || b == c || *a == c {
                            m.skipped_faces += 1;
                        } else {
                            m.triangles.push([*a, b, c]);
                        }
                    }
                }
            }
            _ => m.skipped_faces += 1,
        }
        self.idx.clear();
    }
}
