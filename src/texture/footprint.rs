//! How much of a texture one lookup stands for: the footprint that trilinear maps
//! ([`super::mip`]) average over, from **ray cones** (Akenine-Moller et al., "Texture Level of
//! Detail Strategies for Real-Time Ray Tracing", Ray Tracing Gems, 2019, chapter 20).
//!
//! - **Why cones, not ray differentials.** A cone is two floats per ray (its width where the ray
//!   leaves, its spread angle), carried by the integrators beside the ray ([`RayCone`]); the
//!   [`crate::geometry::Ray`] that every BVH walk and shadow ray copies stays as it is, and so
//!   does the cost of scenes without trilinear maps. Differentials would carry four vectors per
//!   ray and need every material's reflection and refraction differentiated.
//! - **Camera rays.** The cone starts at the pinhole with width 0 and the spread of one pixel
//!   ([`crate::camera::Camera::pixel_spread`]: the pixel's size on the near plane over the near
//!   distance, the geometric mean of its width and height), scaled by `max(1/8, 1/sqrt(spp))`
//!   as pbrt-v4 scales its differentials: with many samples a pixel, each sample stands for a
//!   part of it and the pixel filter does the rest. A thin lens camera uses the same pinhole
//!   cone (its blur outside the focus plane is the lens's own).
//! - **Secondary rays.** The cone keeps its spread: its width grows by `spread * t` over every
//!   segment of the path, so a reflected or refracted ray sees the footprint of a camera ray that
//!   had travelled the whole path. That is exact for flat mirrors and an honest simplification
//!   elsewhere: curved mirrors and glass (which widen or focus the cone with their curvature) and
//!   diffuse or glossy bounces of the path tracer (whose cones would widen to a hemisphere)
//!   are not modelled, so such textures read finer levels than a full model would (sharper, and
//!   noisier, never blurrier than a camera ray there).
//! - **Cost.** Only texture sets with a trilinear map work a footprint out at a hit; a render of
//!   a scene without one carries no cones at all (the renderer gives it a spread of 0, and the
//!   Whitted integrator then runs a copy of its tracing compiled without them), so its images
//!   and its instruction counts stay as they were.
//! - **At a hit.** The cone of width `W` meets the surface at cosine `|n . d|` (the geometric
//!   normal): its footprint there is an ellipse with axes `W` and `W / |n . d|`; as the chapter
//!   does, the lookup takes the longer axis, `W / |n . d|` (isotropic filtering blurs along the
//!   shorter one rather than aliasing along the longer). In uv it is that length over
//!   `sqrt(|dp/du x dp/dv|)`, the world length of a unit of uv ([`uv_footprint`]); a texture of
//!   `w x h` texels takes `log2(footprint * sqrt(w h))` as its level of detail
//!   ([`super::mip::MipPyramid::lod`]).

use glam::Vec3;

/// The cone a ray stands for: its width where the ray starts and the angle it spreads by
/// (radians; the width grows by `spread` per unit of distance). The zero cone (no footprint)
/// reads trilinear maps at their finest level.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RayCone {
    pub width: f32,
    pub spread: f32,
}

impl RayCone {
    /// A camera ray's cone: width 0 at the pinhole, `spread` per unit of distance.
    #[inline(always)]
    pub fn camera(spread: f32) -> RayCone {
        RayCone { width: 0.0, spread }
    }

    /// The cone of a camera sample of a pixel spanning `pixel_spread` radians, at `spp` samples
    /// a pixel: the pixel's spread times `max(1/8, 1/sqrt(spp))` (see the module doc).
    pub fn camera_spread(pixel_spread: f32, spp: u32) -> f32 {
        pixel_spread * (1.0 / (spp.max(1) as f32).sqrt()).max(0.125)
    }

    /// The cone `t` along the ray: wider by `spread * t`, with the same spread (what a ray that
    /// leaves a hit at distance `t` starts with).
    #[inline(always)]
    pub fn at(self, t: f32) -> RayCone {
        RayCone { width: self.width + self.spread * t, spread: self.spread }
    }
}

/// The footprint, in uv units, of a cone of width `width` arriving along unit direction `d` at
/// a surface of unit geometric normal `ng` whose tangents are `dpdu`, `dpdv` (world space): the
/// cone's longer axis there, `width / |ng . d|`, over the world length of a unit of uv,
/// `sqrt(|dp/du x dp/dv|)`. 0 where the parameterisation is degenerate or the cone has no width.
#[inline]
pub fn uv_footprint(width: f32, d: Vec3, ng: Vec3, dpdu: Vec3, dpdv: Vec3) -> f32 {
    // Grazing hits are held at 1e-4 (a 10 000 times longer axis already reads the coarsest
    // level of any image glint reads).
    let cos = ng.dot(d).abs().max(1e-4);
    let area = dpdu.cross(dpdv).length();
    let f = width / (cos * area.sqrt());
    if f.is_finite() && f > 0.0 { f } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::mip::MipPyramid;
    use crate::texture::{Image, Texels};

    #[test]
    fn cones_grow_with_distance_and_keep_their_spread() {
        let c = RayCone::camera(0.01).at(100.0);
        assert!((c.width - 1.0).abs() < 1e-6 && c.spread == 0.01);
        let c = c.at(50.0);
        assert!((c.width - 1.5).abs() < 1e-6);
        assert_eq!(RayCone::default().at(1e9).width, 0.0);
    }

    /// A plane facing a camera at the distance where one pixel spans four texels reads level 2.
    #[test]
    fn a_pixel_of_four_texels_reads_level_2() {
        use crate::camera::Camera;
        // 200 pixels across a near plane 2 wide at distance 1: a pixel spans 0.01 radians. A 1024
        // texel image over a square of side 10.24 gives texels of 0.01; at distance 4 a pixel
        // spans 0.04, four texels.
        let cam =
            Camera::new("a.png".into(), (200, 200), Vec3::ZERO, -Vec3::Z, Vec3::Y, [-1.0, 1.0, -1.0, 1.0], 1.0, false)
                .unwrap();
        let spread = cam.pixel_spread();
        assert!((spread - 0.01).abs() < 1e-7, "{spread}");
        let ray = cam.ray(100.0, 100.0);
        let t = 4.0;
        let width = RayCone::camera(spread).at(t).width;
        // uv over the square: dp/du and dp/dv are its sides.
        let (dpdu, dpdv) = (Vec3::X * 10.24, -Vec3::Y * 10.24);
        let f = uv_footprint(width, ray.d, Vec3::Z, dpdu, dpdv);
        let img = Image { width: 1024, height: 1024, texels: Texels::Ldr(vec![[0; 3]; 1024 * 1024]) };
        let lod = MipPyramid::lod(&img, f);
        assert!((lod - 2.0).abs() < 1e-3, "level {lod}");
        // Twice as far, one level coarser; tilted by 60 degrees (cosine 1/2), one level too.
        assert!((MipPyramid::lod(&img, uv_footprint(2.0 * width, ray.d, Vec3::Z, dpdu, dpdv)) - 3.0).abs() < 1e-3);
        let tilted = Vec3::new(0.0, 3f32.sqrt() / 2.0, 0.5);
        assert!((MipPyramid::lod(&img, uv_footprint(width, ray.d, tilted, dpdu, dpdv)) - 3.0).abs() < 1e-3);
    }

    #[test]
    fn degenerate_surfaces_have_no_footprint() {
        assert_eq!(uv_footprint(1.0, Vec3::Z, Vec3::Z, Vec3::X, Vec3::X), 0.0);
        assert_eq!(uv_footprint(0.0, Vec3::Z, Vec3::Z, Vec3::X, Vec3::Y), 0.0);
        assert_eq!(uv_footprint(f32::NAN, Vec3::Z, Vec3::Z, Vec3::X, Vec3::Y), 0.0);
        // Grazing: held, finite.
        assert!(uv_footprint(1.0, Vec3::X, Vec3::Z, Vec3::X, Vec3::Y) == 1e4);
    }
}
