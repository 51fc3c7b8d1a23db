//! Acceleration structures: boxes, the binned SAH builder and its collapse into wide nodes, the
//! wide BVH shared by both levels of the scene, and the eight-lane arithmetic (SSE or AVX) of its
//! single-ray walk.
//!
//! The modules depend on each other in one direction only: [`aabb`], [`lanes`], [`node`] (the
//! wide node layout) and [`cost`] (the wide tree's cost model) at the bottom, then [`sah`] (the
//! binary builder), [`collapse`] (binary tree to wide nodes), and [`bvh`] (build and walks) on top.

pub mod aabb;
pub mod bvh;
pub mod collapse;
pub mod cost;
pub mod lanes;
pub mod node;
pub mod sah;
