//! Exporters: the scene as glint loads and builds it, written for other renderers, so that a
//! scene can be rendered in a trusted renderer and the images compared.
//!
//! - [`mitsuba`]: Mitsuba 3 (`glint export --to mitsuba`): an XML scene per camera and binary
//!   PLY meshes in world space.

pub mod mitsuba;
