//! Acceleration structures: boxes and the BVH shared by both levels of the scene.

pub mod aabb;
pub mod bvh;
