//! Acceleration structures: boxes, the binned SAH builder and its collapse into wide nodes, the
//! wide BVH shared by both levels of the scene, and the eight-lane arithmetic (SSE or AVX) of its
//! single-ray walk.

pub mod aabb;
pub mod bvh;
pub mod collapse;
pub mod lanes;
pub mod sah;
