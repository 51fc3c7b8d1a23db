//! Scenes: reading files into a tree, loading the tree into a description, and building the
//! renderable [`Scene`].

pub mod build;
pub mod desc;
pub mod json;
pub mod load;
pub mod packet;
pub mod ply;
pub mod tree;

pub use crate::geometry::interaction::SurfaceInteraction;
pub use build::{GeometryCache, Hit, Scene, build};
