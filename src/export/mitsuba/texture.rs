//! Texture maps for Mitsuba 3. An image map that replaces the diffuse reflectance
//! (`replace_kd`) becomes a `bitmap` texture as the `reflectance` of the diffuse part
//! ([`super::bsdf`]). The other maps are named in warnings and left out.
//!
//! - **Values.** Mitsuba's `bitmap` has no scale, while the course's `kd` is the texel over the
//!   map's `Normalizer`, times what the exported BSDF's form needs (pi for the models without
//!   the Lambertian 1/pi, 2 for each `blendbsdf` level: [`super::bsdf::bsdf`] says how much).
//!   So the image is written again as a linear EXR of those values (half floats, whose 11 bits
//!   keep more than the 8-bit texels had), one per material, read `raw` (no sRGB decoding:
//!   glint reads a texel's bytes as they are).
//! - **Lookups.** Both renderers put uv (0, 0) at the top-left texel and repeat the edge texels
//!   beyond the image (`wrap_mode` clamp). Nearest lookups agree as they are (texel floor(u W)).
//!   Mitsuba's bilinear lookup puts texel centres at (i + 1/2) / W, glint's at i / W, so a
//!   `to_uv` translation by half a texel makes both blend the same texels at the same point.
//!   Checked with Mitsuba 3.x's own `bitmap.eval` on a 4 x 2 image.
//! - **Checkerboards.** The course's checkerboard is solid (read at the 3D point), Mitsuba's is
//!   2D: one that replaces `kd` on a flat mesh is baked into an image over the mesh's plane
//!   ([`super::checker`]) and exported as an image map is; elsewhere it is warned.
//! - **Left out.** Trilinear (mipmapped) maps are exported as bilinear ones (Mitsuba's `bitmap`
//!   has no mip maps), with a warning. Perlin textures (solid too) and the other decal modes
//!   (blend_kd, replace_ks, replace_all, normal and bump maps) are warned and not exported.

use super::xml::Element;
use crate::error::{Error, Result};
use crate::film::Film;
use crate::scene::GeometryCache;
use crate::scene::build::cached_image;
use crate::scene::desc::{SceneDesc, TextureDesc, TextureSource};
use crate::texture::image::{Image, Interpolation};
use crate::texture::{Checkerboard, Decal};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The map that replaces `kd` in the texture set `set`: an image map, else a checkerboard
/// (which [`super::checker`] may bake); every other map of the set is named in a warning.
pub fn diffuse_map<'d>(desc: &'d SceneDesc, set: u32, warn: &mut dyn FnMut(String)) -> Option<KdMap<'d>> {
    let maps: Vec<&TextureDesc> = desc
        .texture_sets
        .get(set as usize)
        .map(Vec::as_slice)
        .unwrap_or_default()
        .iter()
        .filter_map(|&i| desc.textures.get(i as usize))
        .collect();
    let image =
        maps.iter().position(|t| matches!(t.source, TextureSource::Image { .. }) && t.decal == Decal::ReplaceKd);
    let checker =
        maps.iter().position(|t| matches!(t.source, TextureSource::Checkerboard(_)) && t.decal == Decal::ReplaceKd);
    let found = image.or(checker);
    for (k, t) in maps.iter().enumerate() {
        if Some(k) == found {
            continue;
        }
        match &t.source {
            TextureSource::Image { .. } => {
                warn(format!("{}: the {} image map is not exported", t.origin, t.decal.name()))
            }
            TextureSource::Checkerboard(_) => warn(checkerboard_left_out(t, "")),
            TextureSource::Perlin(_) => warn(format!("{}: Perlin noise has no Mitsuba twin: not exported", t.origin)),
        }
    }
    let t = maps.get(found?)?;
    Some(match &t.source {
        TextureSource::Checkerboard(c) => KdMap::Checker(t, c),
        _ => KdMap::Image(t),
    })
}

/// A map that replaces `kd` ([`diffuse_map`]).
#[derive(Debug, Clone, Copy)]
pub enum KdMap<'d> {
    Image(&'d TextureDesc),
    Checker(&'d TextureDesc, &'d Checkerboard),
}

/// The warning for the checkerboard `t`, left out (`why`, appended: where it is not baked).
pub fn checkerboard_left_out(t: &TextureDesc, why: &str) -> String {
    format!(
        "{}: the {} checkerboard texture is solid (read at the 3D point), Mitsuba's is 2D: not exported{why}",
        t.origin,
        t.decal.name()
    )
}

/// An image map that replaces `kd`, with its image decoded.
pub struct DiffuseMap<'d> {
    map: &'d TextureDesc,
    interpolation: Interpolation,
    image: Arc<Image>,
}

impl<'d> DiffuseMap<'d> {
    /// The checkerboard `map` baked into `image` ([`super::checker`]), looked up nearest.
    pub fn baked(map: &'d TextureDesc, image: Image) -> DiffuseMap<'d> {
        DiffuseMap { map, interpolation: Interpolation::Nearest, image: Arc::new(image) }
    }

    /// Decodes the image of `map` (an image map that [`diffuse_map`] gave) as the renderer does, through
    /// `cache` (once per run, with the renderer's error for an unreadable image).
    pub fn read(desc: &SceneDesc, cache: &GeometryCache, map: &'d TextureDesc) -> Result<DiffuseMap<'d>> {
        let TextureSource::Image { path, interpolation } = &map.source else {
            unreachable!("diffuse_map gives image maps only")
        };
        let image = cached_image(desc, cache, path, &format!("{}.ImageId", map.origin))?;
        Ok(DiffuseMap { map, interpolation: *interpolation, image })
    }

    /// Mitsuba's `bitmap` of the map as the `reflectance` of a diffuse BSDF, reading `file`
    /// (relative to the scene file); a trilinear map is warned.
    pub fn bitmap(&self, file: &Path, warn: &mut dyn FnMut(String)) -> Element {
        let filter = match self.interpolation {
            Interpolation::Nearest => "nearest",
            Interpolation::Bilinear => "bilinear",
            Interpolation::Trilinear => {
                warn(format!(
                    "{}: the trilinear (mipmapped) map is exported as a bilinear one: Mitsuba's bitmap has no mip maps",
                    self.map.origin
                ));
                "bilinear"
            }
        };
        let e = Element::plugin("texture", "bitmap")
            .attr("name", "reflectance")
            .string("filename", &file.to_string_lossy())
            .string("filter_type", filter)
            .string("wrap_mode", "clamp")
            .boolean("raw", true);
        if filter == "nearest" {
            return e;
        }
        let (w, h) = (self.image.width as f32, self.image.height as f32);
        let shift = Vec3::new(0.5 / w, 0.5 / h, 0.0);
        e.child(Element::new("transform").attr("name", "to_uv").child(translate(shift)))
    }

    /// The EXR file of the map's values (texel over `Normalizer`) times `scale`; `file` names it
    /// in errors.
    pub fn exr(&self, file: &Path, scale: f32) -> Result<Vec<u8>> {
        let (w, h) = (self.image.width, self.image.height);
        let k = scale / self.map.normalizer;
        let texel = |i: u32| self.image.texel(i64::from(i % w), i64::from(i / w)) * k;
        let film = Film { width: w, height: h, pixels: (0..w * h).map(texel).collect() };
        crate::image::exr::encode_half_exr(file, &film).map_err(|e| Error::Render(e.to_string()))
    }
}

/// Where the diffuse map of material `k` is written, relative to the scene's directory.
pub fn diffuse_file(k: u32) -> PathBuf {
    PathBuf::from(format!("textures/mat{k}_kd.exr"))
}

fn translate(v: Vec3) -> Element {
    Element::new("translate")
        .attr("x", super::xml::num(v.x))
        .attr("y", super::xml::num(v.y))
        .attr("z", super::xml::num(v.z))
}
