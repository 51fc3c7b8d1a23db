//! Materials of the course: a reflection model for light from the lights ([`Brdf`]: the course's
//! five of HW6, by default the HW1-HW3 Blinn-Phong), plus the specular part of mirrors,
//! conductors and dielectrics ([`specular`]).
//!
//! A [`Material`] holds what the scene file gives; at a hit, [`Material::bsdf`] resolves its
//! inputs (constants now, textures later) into the [`Bsdf`] that integrators evaluate and sample.
//!
//! Scene format (`Scene.Materials.Material`, `_type` absent = plain):
//! `AmbientReflectance`, `DiffuseReflectance`, `SpecularReflectance` (r g b, default 0),
//! `PhongExponent` (default 1), `MirrorReflectance` (mirror, conductor), `RefractionIndex`
//! (conductor n, dielectric eta), `AbsorptionIndex` (conductor k), `AbsorptionCoefficient`
//! (dielectric, per channel, Beer's law), `Roughness` (glossy, later homeworks), `_BRDF` (the
//! id of a `BRDFs` model, HW6; its `Exponent` replaces `PhongExponent`: `scene::load::brdfs`).

pub mod brdf;
pub mod fresnel;
pub mod specular;

pub use brdf::{Brdf, Bsdf, BsdfSample, Fresnel};
pub use specular::DeltaLobe;

use glam::Vec3;

/// The course's material types: what the specular part does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MaterialKind {
    Plain,
    Mirror,
    Conductor { eta: f32, k: f32 },
    Dielectric { eta: f32, absorption: Vec3 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub phong_exponent: f32,
    pub mirror: Vec3,
    pub roughness: f32,
    pub kind: MaterialKind,
    /// The reflection model of light from the lights.
    pub brdf: Brdf,
    /// The texture maps applied to objects of this material (an index into the scene's
    /// `texture_sets`): objects with `Textures` get a material of their own.
    pub textures: Option<u32>,
    /// What the surface emits: emissive objects (`LightMesh`, `LightSphere`) get a material of
    /// their own with it.
    pub emitter: Option<Emitter>,
}

/// The emission of an emissive object's surface: `radiance` leaves its front in every
/// direction, and `light` is the scene light (an index into its lights) that samples it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Emitter {
    pub radiance: Vec3,
    pub light: u32,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ambient: Vec3::ZERO,
            diffuse: Vec3::ZERO,
            specular: Vec3::ZERO,
            phong_exponent: 1.0,
            mirror: Vec3::ZERO,
            roughness: 0.0,
            kind: MaterialKind::Plain,
            brdf: Brdf::default(),
            textures: None,
            emitter: None,
        }
    }
}

impl Material {
    /// The material's reflection model around the unit normal `n`.
    #[inline(always)]
    pub fn bsdf(&self, n: Vec3) -> Bsdf {
        Bsdf { model: self.brdf, kd: self.diffuse, ks: self.specular, exponent: self.phong_exponent, n }
    }
}
