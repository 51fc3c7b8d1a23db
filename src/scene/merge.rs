//! Merging a scene's static objects into fewer, larger meshes, so that the top-level BVH holds
//! fewer objects and a ray pays for the triangles it may meet rather than for every instance
//! whose box it enters.
//!
//! Untransformed objects and untextured static meshes join one world-space mesh (untextured
//! meshes baked into the world by their transforms). Textured meshes read their uv and tangents,
//! and bump maps displace, in their own space: a transformed one merges only with the other
//! textured meshes under the same transform, into one mesh in that shared space that keeps the
//! transform. Either way a hit computes what it did on its own object (the same ray in the same
//! space meets the same triangle), so images do not change.

use crate::geometry::mesh::{Mesh, SpherePrim};
use crate::geometry::object::{Object, Shape};
use glam::{Vec2, Vec3};
use std::sync::Arc;

/// The objects after merging (see the module doc); `textured` tells whether an object's material
/// has textures.
pub(super) fn merge_objects(objects: Vec<Object>, textured: impl Fn(&Object) -> bool) -> Vec<Object> {
    let has_uvs = |o: &Object| match &o.shape {
        Shape::Mesh(m) => m.uvs.is_some(),
        Shape::Sphere { .. } => true,
    };
    // A textured mesh without uvs reads the default uvs of each triangle, which a merge with
    // meshes that have them (zeros for the others) would lose.
    let world = |o: &Object| {
        o.motion == Vec3::ZERO
            && if textured(o) {
                o.transform.is_none() && has_uvs(o)
            } else {
                matches!(o.shape, Shape::Mesh(_)) || o.transform.is_none()
            }
    };
    let local =
        |o: &Object| o.motion == Vec3::ZERO && o.transform.is_some() && matches!(o.shape, Shape::Mesh(_)) && has_uvs(o);
    let (still, rest): (Vec<Object>, Vec<Object>) = objects.into_iter().partition(world);
    let (mut shared, mut out): (Vec<Object>, Vec<Object>) = rest.into_iter().partition(|o| local(o) && textured(o));
    out.extend(merged(still));
    while let Some(first) = shared.first() {
        let x = first.transform;
        let (group, others): (Vec<Object>, Vec<Object>) = shared.into_iter().partition(|o| o.transform == x);
        shared = others;
        let in_own_space: Vec<Object> = group.into_iter().map(|o| Object { transform: None, ..o }).collect();
        out.extend(merged(in_own_space).into_iter().map(|o| Object { transform: x, ..o }));
    }
    out
}

/// `objects` merged into one ([`merge`]) when there are several.
fn merged(objects: Vec<Object>) -> Vec<Object> {
    if objects.len() > 1 { vec![merge(&objects)] } else { objects }
}

/// Bakes mesh objects and untransformed spheres into one world-space mesh with per-slot
/// materials (and per-vertex uvs where any mesh has them; zero for the others). The merged
/// mesh's object space is the world: hits on it report world positions as `p_object`.
fn merge(objects: &[Object]) -> Object {
    let any_smooth = objects.iter().any(|o| matches!(&o.shape, Shape::Mesh(m) if m.normals.is_some()));
    let any_uv = objects.iter().any(|o| matches!(&o.shape, Shape::Mesh(m) if m.uvs.is_some()));
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut tris = Vec::new();
    let mut materials = Vec::new();
    let mut spheres = Vec::new();
    for o in objects {
        let m = match &o.shape {
            Shape::Mesh(m) => m,
            &Shape::Sphere { center, radius } => {
                spheres.push(SpherePrim { center, radius, material: o.material });
                continue;
            }
        };
        let base = positions.len() as u32;
        match &o.transform {
            None => positions.extend_from_slice(&m.positions),
            Some(x) => positions.extend(m.positions.iter().map(|&p| x.point_to_world(p))),
        }
        if any_smooth {
            match (&m.normals, &o.transform) {
                (None, _) => normals.extend(std::iter::repeat_n(Vec3::ZERO, m.positions.len())),
                (Some(n), None) => normals.extend_from_slice(n),
                (Some(n), Some(x)) => normals.extend(n.iter().map(|&v| x.normal_to_world(v).normalize_or_zero())),
            }
        }
        if any_uv {
            match &m.uvs {
                Some(uv) => uvs.extend_from_slice(uv),
                None => uvs.extend(std::iter::repeat_n(Vec2::ZERO, m.positions.len())),
            }
        }
        // A mirroring transform reverses the winding; swap two corners so that the world-space
        // triangle's front stays the transformed front (the geometric normal decides shading).
        let mirrored = o.transform.as_ref().is_some_and(|x| x.world_from_object.matrix3.determinant() < 0.0);
        tris.extend(m.tris.iter().map(|t| {
            let [a, b, c] = t.map(|i| i + base);
            if mirrored { [a, c, b] } else { [a, b, c] }
        }));
        materials.extend(std::iter::repeat_n(o.material, m.tris.len()));
    }
    let mesh = Mesh::with_materials(positions, tris, materials, any_smooth.then_some(normals), spheres)
        .with_uvs(any_uv.then_some(uvs));
    Object { shape: Shape::Mesh(Arc::new(mesh)), material: 0, transform: None, motion: Vec3::ZERO }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Shading;
    use crate::geometry::transform::{Transform, build};

    /// A one-triangle mesh object at height `z`, with uvs or not, under a translation by `dx`
    /// (none for 0).
    fn triangle(z: f32, uvs: bool, dx: f64, material: u32) -> Object {
        let positions = vec![Vec3::new(0.0, 0.0, z), Vec3::new(1.0, 0.0, z), Vec3::new(0.0, 1.0, z)];
        let (mesh, _) = Mesh::new(positions, vec![[0, 1, 2]], Shading::Flat, None);
        let mesh = mesh.with_uvs(uvs.then(|| vec![Vec2::ZERO, Vec2::X, Vec2::Y]));
        let transform = (dx != 0.0).then(|| Transform::from_dmat4(build::translation([dx, 0.0, 0.0])).unwrap());
        Object { shape: Shape::Mesh(Arc::new(mesh)), material, transform, motion: Vec3::ZERO }
    }

    #[test]
    fn textured_meshes_merge_only_with_those_sharing_their_space() {
        // Materials 1 and up are textured.
        let objects = vec![
            triangle(0.0, false, 0.0, 0),
            triangle(1.0, true, 5.0, 0),
            triangle(2.0, true, 0.0, 1),
            triangle(3.0, false, 0.0, 1),
            triangle(4.0, true, 2.0, 2),
            triangle(5.0, true, 2.0, 1),
            triangle(6.0, true, 3.0, 1),
        ];
        let merged = merge_objects(objects, |o| o.material > 0);
        let count = |o: &Object| o.triangle_count();
        let shift = |o: &Object| o.transform.map(|x| x.world_from_object.translation.x);
        // The world mesh (the untextured two, baked, and the untransformed textured one with
        // uvs), the textured one without uvs alone, the two under +2 in one mesh keeping +2,
        // and the one under +3 alone.
        let mut seen: Vec<(usize, Option<f32>)> = merged.iter().map(|o| (count(o), shift(o))).collect();
        seen.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(seen, vec![(1, None), (1, Some(3.0)), (2, Some(2.0)), (3, None)]);
    }
}
