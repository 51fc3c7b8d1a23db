//! Scenes: reading files (JSON or XML) into a tree, loading the tree into a description, and building the
//! renderable [`Scene`].

pub mod build;
pub mod convert;
pub mod desc;
pub mod dialect;
mod emitters;
pub mod json;
pub mod load;
mod merge;
pub mod packet;
pub mod ply;
pub mod source;
pub mod tree;
pub mod xml;

pub use crate::geometry::interaction::SurfaceInteraction;
pub use build::{GeometryCache, Hit, Scene, build};
