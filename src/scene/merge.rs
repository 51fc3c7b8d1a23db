//! Merging a scene's static objects into fewer, larger meshes, so that the top-level BVH holds
//! fewer objects and a ray pays for the triangles it may meet rather than for every instance
//! whose box it enters.
//!
//! Untransformed objects and static meshes join one world-space mesh, meshes baked into the
//! world by their transforms. Textures read a transformed mesh in its own space: solid textures
//! (checkerboard, Perlin) the point there, and bump maps displace there (`Surface::textured`). So
//! the merged mesh keeps, for each triangle of a textured mesh that had a transform, that
//! transform ([`Mesh::space_at`]): a hit on it reports its point in that space, and bump maps
//! use its tangents and normal there. A hit then finds what it found on its own object up to
//! rounding: the ray meets the world-space triangle, not the object-space one, and the point,
//! uv and tangents are those of that triangle (an untextured mesh's shading reads nothing else,
//! and so changes no more than that). A textured mesh without uvs, a moving object and a sphere
//! under a transform stay objects of their own.

use crate::geometry::mesh::{IN_WORLD, Mesh, SpherePrim};
use crate::geometry::object::{Object, Shape};
use crate::geometry::transform::Transform;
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
            && (matches!(o.shape, Shape::Mesh(_)) || o.transform.is_none())
            && (!textured(o) || has_uvs(o))
    };
    let (still, mut out): (Vec<Object>, Vec<Object>) = objects.into_iter().partition(world);
    if still.len() > 1 {
        out.push(merge(&still, textured));
    } else {
        out.extend(still);
    }
    out
}

/// Bakes mesh objects and untransformed spheres into one world-space mesh with per-slot
/// materials (and per-vertex uvs where any mesh has them; zero for the others), and the
/// transforms of the textured ones among them (see the module doc). The merged mesh's object
/// space is the world: hits on it report world positions as `p_object`, but for those.
fn merge(objects: &[Object], textured: impl Fn(&Object) -> bool) -> Object {
    let any_smooth = objects.iter().any(|o| matches!(&o.shape, Shape::Mesh(m) if m.normals.is_some()));
    let any_uv = objects.iter().any(|o| matches!(&o.shape, Shape::Mesh(m) if m.uvs.is_some()));
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut tris = Vec::new();
    let mut materials = Vec::new();
    let mut spheres = Vec::new();
    let (mut spaces, mut transforms) = (Vec::new(), Vec::<Transform>::new());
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
        let space = match &o.transform {
            Some(x) if textured(o) => match transforms.iter().position(|t| t == x) {
                Some(k) => k as u32,
                None => {
                    transforms.push(*x);
                    transforms.len() as u32 - 1
                }
            },
            _ => IN_WORLD,
        };
        spaces.extend(std::iter::repeat_n(space, m.tris.len()));
    }
    let normals = any_smooth.then_some(normals);
    let mesh = Mesh::with_materials_in_spaces(positions, tris, materials, (spaces, transforms), normals, spheres)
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
    fn textured_meshes_merge_and_keep_their_spaces() {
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
        // The textured one without uvs alone, everything else in the world mesh.
        let mut seen: Vec<(usize, bool)> = merged.iter().map(|o| (o.triangle_count(), o.transform.is_some())).collect();
        seen.sort();
        assert_eq!(seen, vec![(1, false), (6, false)]);
        let world = merged.iter().find(|o| o.triangle_count() == 6).unwrap();
        let Shape::Mesh(m) = &world.shape else { panic!("a mesh") };
        // Each slot's space, by the height of its triangle: the textured ones under +2 (two of
        // them, one space) and +3 keep theirs; the untextured one under +5 needs none.
        for slot in 0..6u32 {
            let z = m.positions[m.tris[slot as usize][0] as usize].z;
            let shift = m.space_at(slot).map(|x| x.world_from_object.translation.x);
            let want = match z as u32 {
                4 | 5 => Some(2.0),
                6 => Some(3.0),
                _ => None,
            };
            assert_eq!(shift, want, "triangle at z {z}");
        }
    }
}
