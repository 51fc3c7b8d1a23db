//! Affine transforms of objects, lights and cameras.
//!
//! Matrices are composed in f64 at load time (`glam::DMat4`, long chains of instance transforms stay
//! accurate) and stored here in f32 with their inverse. Names read right to left, pbrt style:
//! `world_from_object` maps object-space points into the world. Normals use the inverse transpose.

use glam::{Affine3A, DMat4, Mat3A, Vec3};

/// Builders of the course's elementary transforms, in f64.
pub mod build {
    use glam::{DMat4, DVec3};

    pub fn translation(t: [f64; 3]) -> DMat4 {
        DMat4::from_translation(DVec3::from(t))
    }
    pub fn scaling(s: [f64; 3]) -> DMat4 {
        DMat4::from_scale(DVec3::from(s))
    }
    /// Counter-clockwise rotation by `degrees` about `axis` (need not be unit; zero axis gives identity).
    pub fn rotation(degrees: f64, axis: [f64; 3]) -> DMat4 {
        let a = DVec3::from(axis);
        if a.length_squared() == 0.0 {
            return DMat4::IDENTITY;
        }
        DMat4::from_axis_angle(a.normalize(), degrees.to_radians())
    }
    /// A 4x4 matrix given row by row (the course's `Composite`).
    pub fn composite_row_major(m: [f64; 16]) -> DMat4 {
        DMat4::from_cols_array(&m).transpose()
    }
}

/// An invertible affine transform with its inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    pub world_from_object: Affine3A,
    pub object_from_world: Affine3A,
    /// Inverse transpose of the linear part, for normals.
    normal_to_world: Mat3A,
}

impl Transform {
    /// `None` when the matrix is singular, not affine, or not finite.
    pub fn from_dmat4(m: DMat4) -> Option<Transform> {
        let affine_row = m.row(3);
        if !m.is_finite() || (affine_row - glam::DVec4::new(0.0, 0.0, 0.0, 1.0)).abs().max_element() > 1e-9 {
            return None;
        }
        let det = m.determinant();
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = m.inverse();
        let to_f32 = |m: DMat4| Affine3A::from_mat4(m.as_mat4());
        let world_from_object = to_f32(m);
        let object_from_world = to_f32(inv);
        let normal_to_world = object_from_world.matrix3.transpose();
        Some(Transform { world_from_object, object_from_world, normal_to_world })
    }

    pub fn is_identity(&self) -> bool {
        self.world_from_object == Affine3A::IDENTITY
    }

    #[inline]
    pub fn point_to_world(&self, p: Vec3) -> Vec3 {
        self.world_from_object.transform_point3(p)
    }
    #[inline]
    pub fn vector_to_world(&self, v: Vec3) -> Vec3 {
        self.world_from_object.transform_vector3(v)
    }
    #[inline]
    pub fn point_to_object(&self, p: Vec3) -> Vec3 {
        self.object_from_world.transform_point3(p)
    }
    #[inline]
    pub fn vector_to_object(&self, v: Vec3) -> Vec3 {
        self.object_from_world.transform_vector3(v)
    }
    /// Transforms a normal (not normalised).
    #[inline]
    pub fn normal_to_world(&self, n: Vec3) -> Vec3 {
        self.normal_to_world * n
    }
}

#[cfg(test)]
mod tests {
    use super::build::*;
    use super::*;
    use glam::DVec3;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).abs().max_element() < 1e-5
    }

    #[test]
    fn elementary_transforms() {
        let t = Transform::from_dmat4(translation([1.0, 2.0, 3.0])).unwrap();
        assert!(close(t.point_to_world(Vec3::ZERO), Vec3::new(1.0, 2.0, 3.0)));
        assert!(close(t.vector_to_world(Vec3::X), Vec3::X));
        let r = Transform::from_dmat4(rotation(90.0, [0.0, 0.0, 1.0])).unwrap();
        assert!(close(r.point_to_world(Vec3::X), Vec3::Y)); // counter-clockwise
        let s = Transform::from_dmat4(scaling([2.0, 1.0, 1.0])).unwrap();
        assert!(close(s.point_to_object(Vec3::new(4.0, 1.0, 0.0)), Vec3::new(2.0, 1.0, 0.0)));
    }

    #[test]
    fn composite_is_row_major() {
        let m = composite_row_major([1.0, 0.0, 0.0, 5.0, 0.0, 1.0, 0.0, 6.0, 0.0, 0.0, 1.0, 7.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(5.0, 6.0, 7.0));
    }

    #[test]
    fn normals_use_inverse_transpose() {
        // Squash y: a 45-degree plane's normal must tilt, not just scale.
        let s = Transform::from_dmat4(scaling([1.0, 0.5, 1.0])).unwrap();
        let tangent = s.vector_to_world(Vec3::new(1.0, -1.0, 0.0));
        let n = s.normal_to_world(Vec3::new(1.0, 1.0, 0.0));
        assert!(tangent.dot(n).abs() < 1e-6);
    }

    #[test]
    fn singular_and_projective_matrices_are_refused() {
        assert!(Transform::from_dmat4(scaling([1.0, 0.0, 1.0])).is_none());
        let mut m = DMat4::IDENTITY;
        m.x_axis.w = 1.0;
        assert!(Transform::from_dmat4(m).is_none());
        assert!(Transform::from_dmat4(DMat4::IDENTITY).unwrap().is_identity());
    }
}
