//! glint: a ray tracer for the scene format of METU's CENG795 Advanced Ray Tracing course.
//!
//! The pipeline, one verb per stage: a scene file is **read** into a generic tree
//! ([`scene::tree`]), **loaded** into a typed description ([`scene::desc::SceneDesc`]), **built** into
//! an immutable, shareable [`scene::Scene`] (meshes read, BVHs built), and **rendered** per camera
//! ([`render`]) into a linear [`film::Film`], which is **developed** ([`develop`]: tone map,
//! quantize) into 8-bit images, and **written** ([`image`]: PNG developed, EXR, HDR and PFM as the
//! linear film is).
//!
//! The library never prints and never exits: everything returns [`error::Result`], warnings are
//! returned as values, and progress is reported through a callback.

pub mod accel;
pub mod aov;
pub mod bench;
pub mod camera;
pub mod check;
pub mod develop;
pub mod error;
pub mod export;
pub mod film;
pub mod geometry;
pub mod image;
pub mod integrator;
pub mod light;
pub mod material;
pub mod pipeline;
pub mod region;
pub mod render;
pub mod report;
pub mod sampling;
pub mod scene;
pub mod texture;
pub mod video;

pub use error::{Diagnostic, Error, Result};
