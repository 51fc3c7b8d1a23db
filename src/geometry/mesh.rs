//! Triangle meshes: shared, immutable geometry with its own BVH in object space.
//!
//! A mesh owns its vertex positions, optional per-vertex shading normals (smooth shading: the
//! area-weighted average of the faces around each vertex, or the normals a PLY file carries), and
//! its triangles stored in BVH leaf order next to a precomputed intersection layout. Mesh objects
//! and every `MeshInstance` of them hold an `Arc<Mesh>`: instancing never copies triangles.
//!
//! A mesh merged from a small scene's objects may also hold that scene's untransformed spheres
//! among its triangles, so that one BVH (one traversal per ray) covers the whole scene. Spheres
//! take the slots after the triangles.

use super::Tolerance;
use super::interaction::{LocalGeometry, triangle_tangents};
use super::sphere::{intersect_sphere, sphere_geometry, sphere_normal};
use super::transform::Transform;
use super::triangle::{Ray4, Tri4, TriAccel};
use crate::accel::aabb::Aabb;
use crate::accel::bvh::{Bvh, Leaf};
use crate::accel::lanes::{Lanes, Ray8};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

mod packet;

/// How a mesh's shading normal is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shading {
    Flat,
    Smooth,
}

#[derive(Debug)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    /// Per-vertex unit shading normals, when smooth.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates, when the mesh has them (PLY `u v`).
    pub uvs: Option<Vec<Vec2>>,
    /// Vertex indices, in BVH slot order.
    pub tris: Vec<[u32; 3]>,
    /// Per-slot material (triangles, then spheres), for meshes merged from several objects.
    materials: Option<Vec<u32>>,
    /// Spheres held among the triangles; sphere `k` has slot `tris.len() + k`.
    pub spheres: Vec<SpherePrim>,
    /// What the BVH leaves address: packets of triangles and single spheres.
    items: Vec<Item>,
    /// For a mesh merged from objects some of which had a space of their own (textured meshes
    /// under a transform): each slot's (see [`Mesh::space_at`]).
    spaces: Option<Box<SlotSpaces>>,
    /// Unit geometric normals per triangle slot, kept for meshes merged from a scene's objects
    /// (small scenes, where shading rather than traversal is the cost of a ray): a hit then
    /// reads its normal instead of computing it (the same value, computed at build).
    face_normals: Option<Vec<Vec3>>,
    pub bvh: Bvh,
}

/// The object spaces of a merged mesh's slots: `of_slot[i]` indexes `transforms`, or is
/// [`IN_WORLD`] for a slot whose object was already in the world.
#[derive(Debug)]
struct SlotSpaces {
    of_slot: Vec<u32>,
    transforms: Vec<Transform>,
}

/// Each triangle's material and space (an index into the transforms, or [`IN_WORLD`]), with the
/// spaces' transforms: what a merged mesh is built with.
type Tags = (Vec<(u32, u32)>, Vec<Transform>);

/// The space of a merged mesh's slot whose object had none of its own.
pub const IN_WORLD: u32 = u32::MAX;

/// Meshes with fewer triangles cost their leaves per triangle rather than per packet of four.
const PACKET_MIN_TRIANGLES: usize = 64;

/// A sphere stored in a merged mesh (in the mesh's space, which is the world's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpherePrim {
    pub center: Vec3,
    pub radius: f32,
    pub material: u32,
}

/// Where one BVH leaf's primitives go: slots `first..first + count` of the BVH order, the
/// first `tris` of them triangles; its items, triangle slots and sphere slots (counted from the
/// first sphere) start at `item`, `tri_slot` and `sphere_slot`.
struct LeafLayout {
    first: u32,
    count: u32,
    tris: u32,
    item: u32,
    tri_slot: u32,
    sphere_slot: u32,
}

impl LeafLayout {
    /// Packets of up to four triangles.
    fn packets(&self) -> u32 {
        self.tris.div_ceil(4)
    }
    /// Items: the packets, then one per sphere.
    fn items(&self) -> u32 {
        self.packets() + (self.count - self.tris)
    }
}

/// One entry of a leaf.
#[derive(Debug, Clone, Copy)]
enum Item {
    Triangles(Tri4),
    Sphere { center: Vec3, radius: f32, slot: u32 },
}

/// A single ray's closest-hit test at the leaves of a mesh's BVH.
struct Closest<'a> {
    items: &'a [Item],
    o: Vec3,
    d: Vec3,
    tol: Tolerance,
    best: Option<MeshHit>,
}

impl Leaf for Closest<'_> {
    #[inline(always)]
    fn visit<L: Lanes>(&mut self, first: usize, count: usize, tmax: &mut f32, r8: &Ray8<L>) -> bool {
        // Two packets in a row are tested as one, in eight lanes; the ray in four lanes is the
        // lower half of the walk's.
        let r4 = Ray4::from_lanes(r8);
        let items = &self.items[first..first + count];
        let mut k = 0;
        while let Some(item) = items.get(k) {
            match (item, items.get(k + 1)) {
                (Item::Triangles(a), Some(Item::Triangles(b))) => {
                    if let Some((lane, t, u, v)) = a.intersect_pair(b, r8, *tmax, self.tol) {
                        let slot = if lane < 4 { a.slot[lane] } else { b.slot[lane - 4] };
                        *tmax = t;
                        self.best = Some(MeshHit { t, slot, u, v });
                    }
                    k += 2;
                    continue;
                }
                (Item::Triangles(p), _) => {
                    if let Some((lane, t, u, v)) = p.intersect(&r4, *tmax, self.tol) {
                        *tmax = t;
                        self.best = Some(MeshHit { t, slot: p.slot[lane], u, v });
                    }
                }
                (Item::Sphere { center, radius, slot }, _) => {
                    if let Some(t) = intersect_sphere(*center, *radius, self.o, self.d, *tmax, self.tol) {
                        *tmax = t;
                        self.best = Some(MeshHit { t, slot: *slot, u: 0.0, v: 0.0 });
                    }
                }
            }
            k += 1;
        }
        false
    }

    const LOCATES_PRIMITIVES: bool = true;

    #[inline(always)]
    fn primitives_at(&self, first: usize) -> *const u8 {
        self.items.as_ptr().wrapping_add(first).cast()
    }
}

/// A single ray's any-hit test at the leaves of a mesh's BVH.
struct Blocked<'a> {
    items: &'a [Item],
    o: Vec3,
    d: Vec3,
    tol: Tolerance,
}

impl Leaf for Blocked<'_> {
    #[inline(always)]
    fn visit<L: Lanes>(&mut self, first: usize, count: usize, tmax: &mut f32, r8: &Ray8<L>) -> bool {
        let (o, d, tol) = (self.o, self.d, self.tol);
        let r4 = Ray4::from_lanes(r8);
        let items = &self.items[first..first + count];
        let mut k = 0;
        while let Some(item) = items.get(k) {
            let hit = match (item, items.get(k + 1)) {
                (Item::Triangles(a), Some(Item::Triangles(b))) => {
                    k += 1;
                    a.hits_pair(b, r8, *tmax, tol).0 != 0
                }
                (Item::Triangles(p), _) => p.occludes(&r4, *tmax, tol),
                (Item::Sphere { center, radius, .. }, _) => {
                    intersect_sphere(*center, *radius, o, d, *tmax, tol).is_some()
                }
            };
            if hit {
                return true;
            }
            k += 1;
        }
        false
    }

    const LOCATES_PRIMITIVES: bool = true;

    #[inline(always)]
    fn primitives_at(&self, first: usize) -> *const u8 {
        self.items.as_ptr().wrapping_add(first).cast()
    }
}

/// A hit on a mesh: distance, triangle slot and barycentrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshHit {
    pub t: f32,
    pub slot: u32,
    pub u: f32,
    pub v: f32,
}

impl Mesh {
    /// Builds a mesh. Triangles of zero area (or with non-finite vertices) are dropped; the count
    /// of dropped ones is returned so the loader can warn. Indices must be in range (the loader
    /// checks them); out-of-range triangles are dropped too rather than panicking.
    pub fn new(
        positions: Vec<Vec3>,
        tris: Vec<[u32; 3]>,
        shading: Shading,
        vertex_normals: Option<Vec<Vec3>>,
    ) -> (Mesh, usize) {
        let (tris, _, dropped) = keep_valid::<u32>(&positions, tris, None);
        let normals = match (shading, vertex_normals) {
            (_, Some(given)) if given.len() == positions.len() => {
                Some(given.into_iter().map(|v| v.normalize_or_zero()).collect())
            }
            (Shading::Smooth, _) => Some(area_weighted_normals(&positions, &tris)),
            (Shading::Flat, _) => None,
        };
        (Mesh::assemble(positions, tris, None, normals, Vec::new()), dropped)
    }

    /// A mesh whose triangles carry their own materials (several objects merged into one), with
    /// `spheres` among them. `normals`, when given, has one entry per vertex; a zero normal
    /// means "flat here".
    pub fn with_materials(
        positions: Vec<Vec3>,
        tris: Vec<[u32; 3]>,
        materials: Vec<u32>,
        normals: Option<Vec<Vec3>>,
        spheres: Vec<SpherePrim>,
    ) -> Mesh {
        let spaces = (vec![IN_WORLD; tris.len()], Vec::new());
        Mesh::with_materials_in_spaces(positions, tris, materials, spaces, normals, spheres)
    }

    /// [`Mesh::with_materials`] for triangles of which some were placed in the world from a space
    /// of their own: triangle `i` by `spaces.1[spaces.0[i]]` ([`IN_WORLD`]: none), which
    /// [`Mesh::space_at`] gives back for its slot. Spheres are in the world.
    pub fn with_materials_in_spaces(
        positions: Vec<Vec3>,
        tris: Vec<[u32; 3]>,
        materials: Vec<u32>,
        (spaces, transforms): (Vec<u32>, Vec<Transform>),
        normals: Option<Vec<Vec3>>,
        spheres: Vec<SpherePrim>,
    ) -> Mesh {
        let tags = materials.into_iter().zip(spaces).collect();
        let (tris, tags, _) = keep_valid(&positions, tris, Some(tags));
        Mesh::assemble(positions, tris, tags.map(|t| (t, transforms)), normals, spheres)
    }

    /// Builds the BVH over triangles and spheres and stores both in leaf order: within each
    /// leaf, its triangles become packets of four and its spheres single entries.
    /// `tags`: a merged mesh's (see [`Tags`]).
    fn assemble(
        positions: Vec<Vec3>,
        tris: Vec<[u32; 3]>,
        tags: Option<Tags>,
        normals: Option<Vec<Vec3>>,
        spheres: Vec<SpherePrim>,
    ) -> Mesh {
        let nt = tris.len();
        let box_of = |i: usize| match tris.get(i) {
            Some(t) => Aabb::from_points(&t.map(|v| positions[v as usize])),
            None => {
                let s = &spheres[i - nt];
                Aabb::new(s.center - s.radius, s.center + s.radius)
            }
        };
        // Leaves of big meshes hold packets of four triangles; a mesh of a few dozen triangles (a
        // Cornell box) has a BVH of one or two nodes, and there tight leaves save more than
        // packets do (cornellbox_area: 5% faster with leaves costed per triangle).
        let block = if nt < PACKET_MIN_TRIANGLES { 1 } else { 4 };
        let mut bvh = Bvh::build_blocks(nt + spheres.len(), box_of, block, |i| i >= nt);
        let mut order = std::mem::take(&mut bvh.order);
        // The leaves in slot order (they tile the slots), each with its triangles first: its
        // items are then packets of four of its triangles, followed by its spheres.
        let mut leaves = bvh.leaves();
        leaves.par_sort_unstable();
        let is_tri = |p: &u32| (*p as usize) < nt;
        if !spheres.is_empty() {
            for &(first, count) in &leaves {
                order[first as usize..(first + count) as usize].sort_by_key(|p| !is_tri(p));
            }
        }
        let range = |first: u32, count: u32| &order[first as usize..(first + count) as usize];
        // Per leaf: its triangles, and where its items, triangle slots and sphere slots start.
        let (mut n_items, mut n_tris, mut n_spheres) = (0u32, 0u32, 0u32);
        let layout: Vec<LeafLayout> = leaves
            .iter()
            .map(|&(first, count)| {
                let tris = if spheres.is_empty() { count } else { range(first, count).partition_point(is_tri) as u32 };
                let l = LeafLayout { first, count, tris, item: n_items, tri_slot: n_tris, sphere_slot: n_spheres };
                n_items += l.items();
                n_tris += tris;
                n_spheres += count - tris;
                l
            })
            .collect();
        // Item `j` of leaf `l`.
        let item = |l: &LeafLayout, j: u32| {
            let packets = l.packets();
            let leaf = range(l.first, l.count);
            if j < packets {
                let chunk = &leaf[4 * j as usize..(4 * j as usize + 4).min(l.tris as usize)];
                let mut lanes = [(0, TriAccel::new(Vec3::ZERO, Vec3::ZERO, Vec3::ZERO)); 4];
                for (k, &prim) in chunk.iter().enumerate() {
                    let [a, b, c] = tris[prim as usize].map(|i| positions[i as usize]);
                    lanes[k] = (l.tri_slot + 4 * j + k as u32, TriAccel::new(a, b, c));
                }
                Item::Triangles(Tri4::new(&lanes[..chunk.len()]))
            } else {
                let k = j - packets;
                let s = spheres[leaf[(l.tris + k) as usize] as usize - nt];
                Item::Sphere { center: s.center, radius: s.radius, slot: nt as u32 + l.sphere_slot + k }
            }
        };
        // Written once, in place, in parallel runs of items: each run looks up the leaf of its
        // first item (the last leaf whose items start at or before it), then walks on.
        const RUN: usize = 4096;
        let mut items: Vec<Item> = Vec::with_capacity(n_items as usize);
        items.spare_capacity_mut()[..n_items as usize].par_chunks_mut(RUN).enumerate().for_each(|(r, out)| {
            let first = (r * RUN) as u32;
            let mut l = layout.partition_point(|l| l.item <= first) - 1;
            for (i, slot) in (first..).zip(out) {
                while i >= layout[l].item + layout[l].items() {
                    l += 1;
                }
                slot.write(item(&layout[l], i - layout[l].item));
            }
        });
        // SAFETY: the runs cover the first `n_items` slots, each written above.
        unsafe { items.set_len(n_items as usize) };
        bvh.map_leaves(|first, _| {
            let l = &layout[layout.partition_point(|l| l.first < first)];
            (l.item, l.items())
        });
        let slot_tris: Vec<u32> = layout.par_iter().flat_map_iter(|l| range(l.first, l.tris).iter().copied()).collect();
        let slot_spheres: Vec<u32> =
            layout.par_iter().flat_map_iter(|l| range(l.first + l.tris, l.count - l.tris).iter().copied()).collect();
        bvh.order = slot_tris.iter().chain(&slot_spheres).copied().collect();
        let slot_tags = |m: &[(u32, u32)]| -> Vec<(u32, u32)> {
            bvh.order
                .par_iter()
                .map(|&p| if is_tri(&p) { m[p as usize] } else { (spheres[p as usize - nt].material, IN_WORLD) })
                .collect()
        };
        let (materials, spaces) = match tags {
            None => (None, None),
            Some((m, transforms)) => {
                let (materials, of_slot): (Vec<u32>, Vec<u32>) = slot_tags(&m).into_iter().unzip();
                let spaces = (!transforms.is_empty()).then(|| Box::new(SlotSpaces { of_slot, transforms }));
                (Some(materials), spaces)
            }
        };
        let tris: Vec<[u32; 3]> = slot_tris.par_iter().map(|&p| tris[p as usize]).collect();
        let spheres = slot_spheres.iter().map(|&p| spheres[p as usize - nt]).collect();
        let face_normals = materials.is_some().then(|| tris.par_iter().map(|t| face_normal(&positions, t)).collect());
        Mesh { positions, normals, uvs: None, tris, materials, spheres, items, bvh, spaces, face_normals }
    }

    /// The material of the triangle in `slot`, when the mesh carries per-triangle materials.
    #[inline]
    pub fn material_at(&self, slot: u32) -> Option<u32> {
        self.materials.as_ref().map(|m| m[slot as usize])
    }

    /// The transform that placed the object of `slot` in the world, for a merged mesh whose slot
    /// came from an object with a space of its own (see [`Mesh::with_materials_in_spaces`]).
    #[inline]
    pub fn space_at(&self, slot: u32) -> Option<&Transform> {
        let s = self.spaces.as_ref()?;
        s.transforms.get(s.of_slot[slot as usize] as usize)
    }

    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    pub fn bounds(&self) -> Aabb {
        self.bvh.bounds()
    }

    /// The closest hit with `t < tmax`.
    #[inline]
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32, tol: Tolerance) -> Option<MeshHit> {
        let mut leaf = Closest { items: &self.items, o, d, tol, best: None };
        self.bvh.traverse(o, d, tmax, &mut leaf);
        leaf.best
    }

    /// Whether anything lies on the ray before `tmax`.
    #[inline]
    pub fn occluded(&self, o: Vec3, d: Vec3, tmax: f32, tol: Tolerance) -> bool {
        self.bvh.traverse_any(o, d, tmax, &mut Blocked { items: &self.items, o, d, tol })
    }

    /// The mesh with per-vertex texture coordinates (ignored unless there is one per vertex).
    pub fn with_uvs(mut self, uvs: Option<Vec<Vec2>>) -> Mesh {
        self.uvs = uvs.filter(|uv| uv.len() == self.positions.len());
        self
    }

    /// The surface at a hit of the ray `o + t*d`, in object space (see
    /// [`crate::geometry::interaction`] for the parameterisations).
    #[inline(always)]
    pub fn geometry_at(&self, hit: &MeshHit, o: Vec3, d: Vec3) -> LocalGeometry {
        let slot = hit.slot as usize;
        if slot >= self.tris.len() {
            let s = &self.spheres[slot - self.tris.len()];
            return sphere_geometry(s.center, s.radius, o, d, hit.t);
        }
        let (ng, ns) = self.normals_at(hit, o, d);
        let tri = self.tris[slot];
        let [p0, p1, p2] = tri.map(|i| self.positions[i as usize]);
        let [uv0, uv1, uv2] = match &self.uvs {
            Some(uv) => tri.map(|i| uv[i as usize]),
            None => [Vec2::ZERO, Vec2::X, Vec2::Y],
        };
        let uv = uv0 * (1.0 - hit.u - hit.v) + uv1 * hit.u + uv2 * hit.v;
        let (dpdu, dpdv) = triangle_tangents(p1 - p0, p2 - p0, uv1 - uv0, uv2 - uv0);
        LocalGeometry { p: o + d * hit.t, ng, ns, uv, dpdu, dpdv }
    }

    /// Object-space geometric normal (unit, counter-clockwise front; outwards on a sphere) and
    /// shading normal at a hit of the ray `o + t*d`.
    #[inline(always)]
    pub fn normals_at(&self, hit: &MeshHit, o: Vec3, d: Vec3) -> (Vec3, Vec3) {
        let slot = hit.slot as usize;
        if slot >= self.tris.len() {
            let n = sphere_normal(self.spheres[slot - self.tris.len()].center, o, d, hit.t);
            return (n, n);
        }
        let ng = match &self.face_normals {
            Some(n) => n[slot],
            None => face_normal(&self.positions, &self.tris[slot]),
        };
        let ns = match &self.normals {
            Some(vn) => {
                let [a, b, c] = self.tris[slot].map(|i| vn[i as usize]);
                let n = a * (1.0 - hit.u - hit.v) + b * hit.u + c * hit.v;
                let n = n.normalize_or_zero();
                if n == Vec3::ZERO { ng } else { n }
            }
            None => ng,
        };
        (ng, ns)
    }
}

/// The unit geometric normal of triangle `t` (counter-clockwise front).
#[inline]
fn face_normal(positions: &[Vec3], t: &[u32; 3]) -> Vec3 {
    let [a, b, c] = t.map(|i| positions[i as usize]);
    TriAccel::new(a, b, c).normal().normalize()
}

/// Drops triangles with out-of-range indices, zero area or non-finite vertices (and their
/// materials); returns what is left and how many were dropped.
fn keep_valid<T: Copy>(
    positions: &[Vec3],
    tris: Vec<[u32; 3]>,
    materials: Option<Vec<T>>,
) -> (Vec<[u32; 3]>, Option<Vec<T>>, usize) {
    let n = positions.len();
    let valid = |t: &[u32; 3]| {
        t.iter().all(|&i| (i as usize) < n) && {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            let cross = (b - a).cross(c - a);
            cross.length_squared() > 0.0 && cross.is_finite()
        }
    };
    let before = tris.len();
    // Usually every triangle is fine: then nothing is copied.
    if tris.par_iter().all(valid) {
        return (tris, materials, 0);
    }
    let (tris, materials): (Vec<[u32; 3]>, Option<Vec<T>>) = match materials {
        None => (tris.into_par_iter().filter(|t| valid(t)).collect(), None),
        Some(m) => {
            let (t, m): (Vec<_>, Vec<_>) = tris.into_iter().zip(m).filter(|(t, _)| valid(t)).unzip();
            (t, Some(m))
        }
    };
    let dropped = before - tris.len();
    (tris, materials, dropped)
}

/// Per-vertex normals as the sum of adjacent face normals weighted by face area.
pub fn area_weighted_normals(positions: &[Vec3], tris: &[[u32; 3]]) -> Vec<Vec3> {
    let mut acc = vec![Vec3::ZERO; positions.len()];
    for t in tris {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let n = (b - a).cross(c - a); // length = 2 * area
        for &i in t {
            acc[i as usize] += n;
        }
    }
    acc.into_iter().map(|n| n.normalize_or_zero()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit quad in z = 0 split into two triangles, plus a degenerate one.
    fn quad() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y, Vec3::new(2.0, 0.0, 0.0)];
        (p, vec![[0, 1, 2], [0, 2, 3], [0, 1, 4]])
    }

    #[test]
    fn degenerate_triangles_are_dropped_and_counted() {
        let (p, t) = quad();
        let (mesh, dropped) = Mesh::new(p, t, Shading::Flat, None);
        assert_eq!((mesh.triangle_count(), dropped), (2, 1));
        assert_eq!(mesh.material_at(0), None);
    }

    #[test]
    fn merged_meshes_keep_per_triangle_materials_and_flat_parts() {
        // Two copies of a triangle in z = 0: the first smooth (tilted vertex normals), the
        // second flat (zero vertex normals, as merging writes for flat meshes); one degenerate.
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let p: Vec<Vec3> = tri.iter().copied().chain(tri.iter().map(|v| *v + Vec3::new(5.0, 0.0, 0.0))).collect();
        let tilted = Vec3::new(0.0, 1.0, 1.0).normalize();
        let normals = vec![tilted, tilted, tilted, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO];
        let ball = SpherePrim { center: Vec3::new(10.0, 0.0, 0.0), radius: 1.0, material: 11 };
        let mesh =
            Mesh::with_materials(p, vec![[0, 1, 2], [3, 3, 4], [3, 4, 5]], vec![7, 8, 9], Some(normals), vec![ball]);
        assert_eq!(mesh.triangle_count(), 2);
        let tol = Tolerance::new(1e-6);
        let a = mesh.intersect(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z, f32::INFINITY, tol).unwrap();
        let b = mesh.intersect(Vec3::new(5.2, 0.2, 1.0), -Vec3::Z, f32::INFINITY, tol).unwrap();
        assert_eq!((mesh.material_at(a.slot), mesh.material_at(b.slot)), (Some(7), Some(9)));
        assert!((mesh.normals_at(&a, Vec3::ZERO, Vec3::ZERO).1 - tilted).length() < 1e-6);
        assert_eq!(mesh.normals_at(&b, Vec3::ZERO, Vec3::ZERO).1, Vec3::Z);
        // The sphere sits among the triangles, after them in slot order, with its own material.
        let (o, d) = (Vec3::new(10.0, 0.0, 5.0), -Vec3::Z);
        let c = mesh.intersect(o, d, f32::INFINITY, tol).unwrap();
        assert!((c.t - 4.0).abs() < 1e-5);
        assert_eq!((c.slot, mesh.material_at(c.slot)), (2, Some(11)));
        assert!((mesh.normals_at(&c, o, d).0 - Vec3::Z).length() < 1e-5);
        assert!(mesh.occluded(o, d, 10.0, tol) && !mesh.occluded(o, d, 3.0, tol));
        assert!(mesh.bounds().contains(&Aabb::new(Vec3::new(9.0, -1.0, -1.0), Vec3::new(11.0, 1.0, 1.0))));
    }

    #[test]
    fn packets_and_spheres_in_leaves_agree_with_a_scan_of_every_primitive() {
        // A soup of triangles and spheres, each with its own material (its index), big enough
        // for packets of four and many leaves: the closest hit must be the primitive a scan of
        // all of them finds, by distance and by material.
        let mut seed = 11u64;
        let mut f = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 40) as f32) / (1u64 << 24) as f32
        };
        let (mut p, mut t) = (Vec::new(), Vec::new());
        for i in 0..3000u32 {
            let c = Vec3::new(f(), f(), f()) * 20.0;
            p.extend([c, c + Vec3::new(f(), f(), f()), c + Vec3::new(f(), f(), f())]);
            t.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        let balls: Vec<SpherePrim> = (0..40)
            .map(|k| SpherePrim { center: Vec3::new(f(), f(), f()) * 20.0, radius: 0.5, material: 10_000 + k })
            .collect();
        let materials = (0..t.len() as u32).collect();
        let mesh = Mesh::with_materials(p.clone(), t.clone(), materials, None, balls.clone());
        let tol = Tolerance::new(1e-6);
        let mut hits = 0;
        for _ in 0..3000 {
            let o = Vec3::new(f(), f(), f()) * 30.0 - 5.0;
            let d = (Vec3::new(f(), f(), f()) - 0.5).normalize();
            let tri_hits = t.iter().enumerate().filter_map(|(i, tri)| {
                let [a, b, c] = tri.map(|v| p[v as usize]);
                TriAccel::new(a, b, c).intersect(o, d, f32::INFINITY, tol).map(|h| (h.0, i as u32))
            });
            let ball_hits = balls.iter().filter_map(|s| {
                intersect_sphere(s.center, s.radius, o, d, f32::INFINITY, tol).map(|h| (h, s.material))
            });
            let scan = tri_hits.chain(ball_hits).min_by(|a, b| a.0.total_cmp(&b.0));
            let got = mesh.intersect(o, d, f32::INFINITY, tol).map(|h| (h.t, mesh.material_at(h.slot).unwrap()));
            assert_eq!(got, scan);
            assert_eq!(mesh.occluded(o, d, f32::INFINITY, tol), scan.is_some());
            hits += scan.is_some() as usize;
        }
        assert!(hits > 300, "{hits}");
    }

    #[test]
    fn closest_hit_and_occlusion() {
        let (p, t) = quad();
        let (mesh, _) = Mesh::new(p, t, Shading::Flat, None);
        let tol = Tolerance::new(1e-6);
        let h = mesh.intersect(Vec3::new(0.3, 0.6, 1.0), -Vec3::Z, f32::INFINITY, tol).unwrap();
        assert!((h.t - 1.0).abs() < 1e-6);
        assert!(mesh.occluded(Vec3::new(0.3, 0.6, 1.0), -Vec3::Z, 2.0, tol));
        assert!(!mesh.occluded(Vec3::new(0.3, 0.6, 1.0), -Vec3::Z, 0.5, tol));
        assert!(mesh.intersect(Vec3::new(1.3, 0.6, 1.0), -Vec3::Z, f32::INFINITY, tol).is_none());
        let (ng, ns) = mesh.normals_at(&h, Vec3::ZERO, Vec3::ZERO);
        assert_eq!(ng, Vec3::Z);
        assert_eq!(ns, Vec3::Z);
    }

    #[test]
    fn smooth_normals_weight_faces_by_area() {
        // Vertex 0 is shared by a big face in z=0 (normal +z) and a small one in x=0 (normal +x).
        let p = vec![Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 2.0, Vec3::Y * 0.5, Vec3::Z * 0.5];
        let n = area_weighted_normals(&p, &[[0, 1, 2], [0, 3, 4]]);
        let expected = Vec3::new(0.25, 0.0, 4.0).normalize();
        assert!((n[0] - expected).length() < 1e-6, "{:?}", n[0]);
        assert_eq!(n[1], Vec3::Z);
    }

    #[test]
    fn smooth_shading_interpolates_vertex_normals() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let vn = vec![Vec3::Z, Vec3::X, Vec3::Z];
        let (mesh, _) = Mesh::new(p, vec![[0, 1, 2]], Shading::Smooth, Some(vn));
        let h = mesh.intersect(Vec3::new(0.5, 0.0, 1.0), -Vec3::Z, f32::INFINITY, Tolerance::new(1e-6)).unwrap();
        let (_, ns) = mesh.normals_at(&h, Vec3::ZERO, Vec3::ZERO);
        assert!((ns - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-5);
    }

    #[test]
    fn hits_interpolate_vertex_uvs_and_their_tangents_invert_them() {
        let p = vec![Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 4.0, 0.0)];
        let uvs = vec![Vec2::new(0.1, 0.2), Vec2::new(0.9, 0.2), Vec2::new(0.1, 1.0)];
        let (mesh, _) = Mesh::new(p.clone(), vec![[0, 1, 2]], Shading::Flat, None);
        let (o, d) = (Vec3::new(0.5, 1.0, 1.0), -Vec3::Z);
        // Without uvs: the barycentric parameterisation, tangents along the edges.
        let h = mesh.intersect(o, d, f32::INFINITY, Tolerance::new(1e-6)).unwrap();
        let g = mesh.geometry_at(&h, o, d);
        assert!((g.p - Vec3::new(0.5, 1.0, 0.0)).length() < 1e-6);
        assert!((g.uv - Vec2::new(0.25, 0.25)).length() < 1e-6);
        assert_eq!((g.dpdu, g.dpdv), (p[1], p[2]));
        // With uvs: u grows along x (0.8 per 2 units), v along y (0.8 per 4 units).
        let mesh = mesh.with_uvs(Some(uvs));
        let g = mesh.geometry_at(&h, o, d);
        assert!((g.uv - Vec2::new(0.1 + 0.2, 0.2 + 0.2)).length() < 1e-6, "{}", g.uv);
        assert!(
            (g.dpdu - Vec3::new(2.5, 0.0, 0.0)).length() < 1e-5 && (g.dpdv - Vec3::new(0.0, 5.0, 0.0)).length() < 1e-5
        );
        // A uv list of the wrong length is not taken.
        assert!(mesh.with_uvs(Some(vec![Vec2::ZERO])).uvs.is_none());
    }
}
