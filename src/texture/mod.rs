//! Textures of the course (HW4, `FORMAT-HW4-6.md` section 1): a closed set of kinds
//! ([`Texture`]: images, checkerboards, Perlin noise), each bound by a [`TextureMap`] to what it
//! changes at a hit ([`Decal`]). Images are decoded once per run and shared ([`std::sync::Arc`]).
//!
//! A map's value at a hit is `texel / Normalizer` for colour decals (images: raw 0-255 texels,
//! Normalizer default 255; checkerboard and Perlin values are used as they are). Normal maps read
//! `2 texel / 255 - 1` in the tangent frame of dp/du, dp/dv; bump maps displace along the
//! normal by `BumpFactor` times a height (an image's raw RGB mean, or the noise).
//!
//! Image maps read nearest, bilinear or trilinear (mipmapped: [`mip`]) lookups; trilinear ones
//! average over the footprint of the ray's cone at the hit ([`footprint`]), which [`Lookup`]
//! carries.

pub mod checkerboard;
pub mod footprint;
pub mod image;
pub mod mip;
pub mod perlin;

pub use checkerboard::Checkerboard;
pub use footprint::RayCone;
pub use image::{Image, ImageTexture, Interpolation, Texels};
pub use mip::MipPyramid;
pub use perlin::{NoiseConversion, Perlin};

use glam::{Vec2, Vec3};

/// The closed set of texture kinds.
#[derive(Debug, Clone)]
pub enum Texture {
    Image(ImageTexture),
    Checkerboard(Checkerboard),
    Perlin(Perlin),
}

/// What a texture changes (`DecalMode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decal {
    /// kd := t.
    ReplaceKd,
    /// kd := (kd + t) / 2.
    BlendKd,
    /// ks := t.
    ReplaceKs,
    /// The surface shows t itself: no lighting, no ambient, no shadows.
    ReplaceAll,
    /// Camera rays that hit nothing see the texture as the near plane's.
    ReplaceBackground,
    /// The shading normal from a normal map in the tangent frame.
    ReplaceNormal,
    /// The shading normal of the surface displaced by a height.
    BumpNormal,
}

impl Decal {
    /// The accepted `DecalMode` words.
    pub const NAMES: &'static str =
        "replace_kd, blend_kd, replace_ks, replace_all, replace_background, replace_normal, bump_normal";

    pub fn parse(s: &str) -> Option<Decal> {
        Some(match s.trim().to_ascii_lowercase().as_str() {
            "replace_kd" => Decal::ReplaceKd,
            "blend_kd" => Decal::BlendKd,
            "replace_ks" => Decal::ReplaceKs,
            "replace_all" => Decal::ReplaceAll,
            "replace_background" => Decal::ReplaceBackground,
            "replace_normal" => Decal::ReplaceNormal,
            "bump_normal" => Decal::BumpNormal,
            _ => return None,
        })
    }

    /// The `DecalMode` word of the mode ([`Decal::parse`] of it gives it back).
    pub fn name(self) -> &'static str {
        match self {
            Decal::ReplaceKd => "replace_kd",
            Decal::BlendKd => "blend_kd",
            Decal::ReplaceKs => "replace_ks",
            Decal::ReplaceAll => "replace_all",
            Decal::ReplaceBackground => "replace_background",
            Decal::ReplaceNormal => "replace_normal",
            Decal::BumpNormal => "bump_normal",
        }
    }

    /// Whether the map changes the normal rather than a colour.
    pub fn is_normal(self) -> bool {
        matches!(self, Decal::ReplaceNormal | Decal::BumpNormal)
    }
}

/// A texture bound to what it changes (`Textures.TextureMap`).
#[derive(Debug, Clone)]
pub struct TextureMap {
    pub texture: Texture,
    pub decal: Decal,
    /// Divisor of colour values (images default 255; 1 for the others).
    pub normalizer: f32,
    /// Multiplies bump heights (default 1).
    pub bump_factor: f32,
}

/// Where a texture is looked up: the surface parameters and the point in 3D.
#[derive(Debug, Clone, Copy)]
pub struct Lookup {
    pub uv: Vec2,
    /// The point that solid textures (checkerboard, Perlin) read.
    pub p: Vec3,
    /// The size in uv units of what the lookup stands for ([`footprint::uv_footprint`]); read
    /// by trilinear image maps only (0: their finest level).
    pub footprint: f32,
}

impl TextureMap {
    /// The colour the map gives (`t` of the decal modes).
    #[inline(always)]
    pub fn colour(&self, at: Lookup) -> Vec3 {
        match &self.texture {
            Texture::Image(t) => t.lookup(at.uv, at.footprint) / self.normalizer,
            Texture::Checkerboard(c) => c.at(at.p) / self.normalizer,
            Texture::Perlin(n) => Vec3::splat(n.at(at.p)) / self.normalizer,
        }
    }

    /// Whether the map's lookups read [`Lookup::footprint`] (trilinear image maps; bump maps
    /// read nearest texels whatever their interpolation).
    pub fn wants_footprint(&self) -> bool {
        matches!(&self.texture, Texture::Image(t) if t.wants_footprint()) && self.decal != Decal::BumpNormal
    }

    /// What a `replace_background` map shows: the raw texel (images: 0-255, the units of
    /// BackgroundColor; Normalizer is not used).
    #[inline]
    pub fn background(&self, at: Lookup) -> Vec3 {
        self.colour(at) * self.normalizer
    }

    /// The shading normal the map gives to a surface with unit normal `n` and tangents `dpdu`,
    /// `dpdv` (world space, not normalised); `n` itself for colour maps.
    #[inline(always)]
    pub fn normal(&self, at: Lookup, n: Vec3, dpdu: Vec3, dpdv: Vec3) -> Vec3 {
        let out = match (&self.texture, self.decal) {
            (Texture::Image(t), Decal::ReplaceNormal) => {
                // Normalizer is not used here: the references read 2 c / 255 - 1 (section 1.4).
                let c = t.lookup(at.uv, at.footprint) * (2.0 / 255.0) - Vec3::ONE;
                let (tu, tv) = (dpdu.normalize_or_zero(), dpdv.normalize_or_zero());
                (c.x * tu + c.y * tv + c.z * n).normalize_or_zero()
            }
            (Texture::Image(t), Decal::BumpNormal) => {
                // Heights are the raw RGB mean times BumpFactor, differenced a texel forward with
                // nearest lookups whatever the Interpolation (section 1.5).
                let [h0, hu, hv] =
                    t.image.nearest_and_forward(at.uv).map(|c| (c.x + c.y + c.z) / 3.0 * self.bump_factor);
                bump(n, dpdu, dpdv, hu - h0, hv - h0)
            }
            (Texture::Perlin(noise), Decal::BumpNormal) => {
                // The gradient of the height in 3D (analytic, one pass over the lattice); the
                // normal leans against its part along the surface (Mikkelsen 2010, as the
                // course's slides).
                let g = noise.at_with_gradient(at.p).1;
                let g_surface = g - g.dot(n) * n;
                (n - self.bump_factor * g_surface).normalize_or_zero()
            }
            (Texture::Checkerboard(_), Decal::BumpNormal) => n,
            _ => n,
        };
        if out == Vec3::ZERO || !out.is_finite() { n } else { out }
    }
}

/// The normal of a surface displaced along its unit normal `n` by a height whose forward
/// differences along u and v are `du`, `dv`: `(dp/dv + dv n) x (dp/du + du n)`, turned to `n`'s
/// side of the undisplaced frame.
#[inline]
fn bump(n: Vec3, dpdu: Vec3, dpdv: Vec3, du: f32, dv: f32) -> Vec3 {
    let (qu, qv) = (dpdu + du * n, dpdv + dv * n);
    let side = if dpdv.cross(dpdu).dot(n) < 0.0 { -1.0 } else { 1.0 };
    (side * qv.cross(qu)).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_decal_mode_parses_back_from_its_name() {
        let all = [
            Decal::ReplaceKd,
            Decal::BlendKd,
            Decal::ReplaceKs,
            Decal::ReplaceAll,
            Decal::ReplaceBackground,
            Decal::ReplaceNormal,
            Decal::BumpNormal,
        ];
        for d in all {
            assert_eq!(Decal::parse(d.name()), Some(d));
            assert!(Decal::NAMES.contains(d.name()));
        }
    }

    #[test]
    fn decal_modes_parse() {
        for w in Decal::NAMES.split(", ") {
            assert!(Decal::parse(w).is_some(), "{w}");
        }
        assert_eq!(Decal::parse(" Replace_KD "), Some(Decal::ReplaceKd));
        assert_eq!(Decal::parse("replace_color"), None);
    }

    #[test]
    fn a_flat_bump_keeps_the_normal() {
        let n = Vec3::Z;
        for (t, b) in [(Vec3::X, Vec3::Y), (Vec3::Y, Vec3::X), (2.0 * Vec3::X, -3.0 * Vec3::Y)] {
            assert!((bump(n, t, b, 0.0, 0.0) - n).length() < 1e-6);
        }
        // Heights growing along u tilt the normal against u.
        let m = bump(n, Vec3::X, Vec3::Y, 0.5, 0.0);
        assert!(m.x < 0.0 && m.z > 0.0, "{m}");
    }
}
