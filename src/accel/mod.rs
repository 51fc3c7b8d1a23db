//! Acceleration structures: boxes, the binned SAH builder, and the wide BVH shared by both levels
//! of the scene.

pub mod aabb;
pub mod bvh;
pub mod lanes;
pub mod sah;
