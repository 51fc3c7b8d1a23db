//! The course's checkerboard on a flat mesh, for Mitsuba 3: baked into an image.
//!
//! The course's checkerboard is solid: it is read at the hit's point in the object's own space
//! (`texture::Checkerboard::at`), where Mitsuba's checkerboard is 2D. On a mesh whose points all
//! lie in one plane (a floor, a wall) the two agree once the plane has coordinates: the mesh gets
//! uvs that run across its extent in the plane (along the object's axes where the plane is square
//! to one, so that the image's texels line up with the cells), and the image holds the
//! checkerboard at each texel's centre, looked up `nearest`. A texel is an eighth of a cell (at
//! most 4096 texels a side), so the squares' edges move by at most a sixteenth of a cell.
//!
//! Only a map that replaces `kd` of a material that no other object uses is baked: the image
//! belongs to the one mesh's extent. The others, and curved meshes, are warned as before
//! ([`super::texture`]).

use crate::geometry::mesh::Mesh;
use crate::texture::Checkerboard;
use crate::texture::image::{Image, Texels};
use glam::{Vec2, Vec3};

/// Texels along a cell's side.
const TEXELS_PER_CELL: f32 = 8.0;
/// The most texels along the image's side.
const MAX_SIDE: u32 = 4096;

/// A flat mesh's plane with coordinates: `uv = ((p . e1 - s0) / ws, (p . e2 - t0) / wt)` for an
/// object-space point `p` of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneUv {
    e1: Vec3,
    e2: Vec3,
    /// The point in the plane at uv (0, 0), and the extent along e1 and e2.
    origin: Vec3,
    ws: f32,
    wt: f32,
}

impl PlaneUv {
    /// The plane of `mesh`'s points, where they all lie in one (to a millionth of the mesh's
    /// size and no less than its points' rounding); `None` for a curved mesh.
    pub fn of(mesh: &Mesh) -> Option<PlaneUv> {
        let p = &mesh.positions;
        // The normal of the largest triangle, and its longer side of the two beside its longest
        // (a rectangle's side where two triangles make one, not its diagonal).
        let (n, edge) = mesh
            .tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| p[i as usize]);
                let mut edges = [b - a, c - b, a - c];
                edges.sort_by(|x, y| x.length_squared().total_cmp(&y.length_squared()));
                ((b - a).cross(c - a), edges[1])
            })
            .max_by(|a, b| a.0.length_squared().total_cmp(&b.0.length_squared()))?;
        let n = n.try_normalize()?;
        let (lo, hi) = p.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &q| (lo.min(q), hi.max(q)));
        let size = (hi - lo).max_element();
        let tol = (1e-6 * size).max(4.0 * f32::EPSILON * lo.abs().max(hi.abs()).max_element());
        let d0 = n.dot(p[0]);
        if p.iter().any(|&q| (n.dot(q) - d0).abs() > tol) {
            return None;
        }
        // Along the object's axes where the plane is square to one, else along the largest
        // triangle's side found above.
        let axis = n.abs().max_position();
        let (e1, e2) = if n.abs()[axis] > 1.0 - 1e-6 {
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            (Vec3::AXES[a.min(b)], Vec3::AXES[a.max(b)])
        } else {
            let e1 = (edge - n * n.dot(edge)).try_normalize()?;
            (e1, n.cross(e1))
        };
        // The points' range along `e`.
        let range = |e: Vec3| {
            p.iter().map(|q| q.dot(e)).fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)))
        };
        let ((s0, s1), (t0, t1)) = (range(e1), range(e2));
        let (ws, wt) = (s1 - s0, t1 - t0);
        if !(ws > 0.0 && wt > 0.0) {
            return None;
        }
        Some(PlaneUv { e1, e2, origin: n * d0 + e1 * s0 + e2 * t0, ws, wt })
    }

    /// The uv of the object-space point `p` of the plane.
    pub fn uv(&self, p: Vec3) -> Vec2 {
        let d = p - self.origin;
        Vec2::new(d.dot(self.e1) / self.ws, d.dot(self.e2) / self.wt)
    }

    /// The object-space point of the plane at `uv`.
    fn point(&self, uv: Vec2) -> Vec3 {
        self.origin + self.e1 * (uv.x * self.ws) + self.e2 * (uv.y * self.wt)
    }

    /// The checkerboard over the plane's extent: each texel the colour at its centre (before
    /// the map's `Normalizer`, as `Checkerboard::at`), row 0 at uv v = 0.
    pub fn bake(&self, c: &Checkerboard) -> Image {
        let side = |w: f32| ((w * c.scale.abs() * TEXELS_PER_CELL).ceil() as u32).clamp(1, MAX_SIDE);
        let (w, h) = (side(self.ws), side(self.wt));
        let texels = (0..w * h)
            .map(|i| {
                let uv = Vec2::new(((i % w) as f32 + 0.5) / w as f32, ((i / w) as f32 + 0.5) / h as f32);
                c.at(self.point(uv))
            })
            .collect();
        Image { width: w, height: h, texels: Texels::Hdr(texels) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Shading;

    fn mesh(positions: Vec<Vec3>, tris: Vec<[u32; 3]>) -> Mesh {
        Mesh::new(positions, tris, Shading::Flat, None).0
    }

    #[test]
    fn a_baked_floor_looks_up_what_the_solid_checkerboard_gives() {
        // A floor at y = 0.35 from -1.1 to 2 in x and -0.5 to 0.7 in z, in two triangles.
        let floor = mesh(
            vec![
                Vec3::new(-1.1, 0.35, -0.5),
                Vec3::new(2.0, 0.35, -0.5),
                Vec3::new(2.0, 0.35, 0.7),
                Vec3::new(-1.1, 0.35, 0.7),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        let plane = PlaneUv::of(&floor).expect("flat");
        for &p in &floor.positions {
            let uv = plane.uv(p);
            assert!(uv.min_element() >= -1e-6 && uv.max_element() <= 1.0 + 1e-6, "{uv}");
        }
        let c = Checkerboard { scale: 5.0, offset: 0.1, black: Vec3::splat(0.02), white: Vec3::splat(0.98) };
        let image = plane.bake(&c);
        // An eighth of a cell a texel: 3.1 * 5 * 8 = 124 columns (x), 1.2 * 5 * 8 = 48 rows (z).
        assert_eq!((image.width, image.height), (124, 48));
        // Points of the floor, away from the cells' edges by more than half a texel, read the same
        // colour through the uvs and the image (nearest, as Mitsuba looks it up) as the
        // checkerboard gives at the point.
        let mut checked = 0;
        for i in 0..400 {
            let (x, z) = (-1.1 + 3.1 * ((i as f32 * 0.618) % 1.0), -0.5 + 1.2 * ((i as f32 * 0.414) % 1.0));
            let edge = |v: f32| {
                let f = ((v + c.offset) * c.scale).fract().abs();
                f.min(1.0 - f) < 0.1
            };
            if edge(x) || edge(z) {
                continue;
            }
            let p = Vec3::new(x, 0.35, z);
            assert_eq!(image.nearest(plane.uv(p)), c.at(p), "at {p}");
            checked += 1;
        }
        assert!(checked > 50, "{checked} points checked");
    }

    #[test]
    fn curved_and_tilted_meshes() {
        // Out of the plane by a hundredth: not flat.
        let bent = mesh(vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 0.01, 1.0), Vec3::Z], vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(PlaneUv::of(&bent), None);
        // A tilted square: flat, with uvs over [0, 1]^2 at its corners.
        let (a, b) = (Vec3::new(1.0, 1.0, 0.0).normalize(), Vec3::Z);
        let tilted = mesh(vec![Vec3::ZERO, a, a + b, b], vec![[0, 1, 2], [0, 2, 3]]);
        let plane = PlaneUv::of(&tilted).expect("flat");
        let uvs: Vec<Vec2> = tilted.positions.iter().map(|&p| plane.uv(p)).collect();
        for uv in &uvs {
            assert!(uv.min_element() > -1e-5 && uv.max_element() < 1.0 + 1e-5, "{uv}");
        }
        assert!((uvs[2] - uvs[0]).abs().min_element() > 0.99, "{uvs:?}");
    }
}
