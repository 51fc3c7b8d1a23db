//! Image textures: decoded PNG and JPEG files (through the `image` crate) with 8-bit texels, and
//! HDR images (OpenEXR through [`crate::image::read_exr`]: RGB or RGBA, half or float, alpha
//! dropped; Radiance `.hdr` through [`crate::image::read_hdr`]; PFM) with linear float texels,
//! looked up by uv as the course's references do (section 1.2): u runs along columns left to
//! right, v along rows from the top (never flipped); nearest is texel (floor(u W), floor(v H));
//! bilinear blends the four texels around (u W, v H) with no half-texel shift; texels past an
//! edge repeat the edge.
//!
//! Trilinear lookups read the image's mip pyramid ([`super::mip`]) by a footprint
//! ([`super::footprint`]).
//!
//! A texel's raw value is 0-255 for 8-bit images and the stored float for HDR ones; both are
//! divided by the map's `Normalizer` (the course's HDR textures set it to 1).

use super::mip::MipPyramid;
use glam::{Vec2, Vec3};
use std::path::Path;
use std::sync::Arc;

/// Largest image decoded (texels): 2^28, a 16k x 16k image, 768 MiB of RGB bytes.
pub const MAX_TEXELS: u64 = 1 << 28;

/// An RGB image, row 0 at the top.
#[derive(Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub texels: Texels,
}

/// The texels of an [`Image`], row-major.
#[derive(Clone, PartialEq)]
pub enum Texels {
    /// 8 bits per channel (PNG, JPEG).
    Ldr(Vec<[u8; 3]>),
    /// Linear float (EXR, HDR, PFM).
    Hdr(Vec<Vec3>),
}

impl std::fmt::Debug for Image {
    /// The size and kind, not the texels.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = if self.is_hdr() { "HDR" } else { "8-bit" };
        write!(f, "Image({} x {} {kind})", self.width, self.height)
    }
}

/// How an image texture is read between texel centres (`Interpolation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    #[default]
    Nearest,
    Bilinear,
    /// Mipmapped: bilinear lookups of the two levels of the image's [`MipPyramid`] around the
    /// lookup's footprint, blended.
    Trilinear,
}

impl Interpolation {
    /// The accepted `Interpolation` words.
    pub const NAMES: &'static str = "nearest, bilinear, trilinear";

    pub fn parse(s: &str) -> Option<Interpolation> {
        Some(match s.trim().to_ascii_lowercase().as_str() {
            "nearest" => Interpolation::Nearest,
            "bilinear" => Interpolation::Bilinear,
            "trilinear" => Interpolation::Trilinear,
            _ => return None,
        })
    }
}

/// An image bound to its lookup.
#[derive(Debug, Clone)]
pub struct ImageTexture {
    pub image: Arc<Image>,
    pub interpolation: Interpolation,
    /// The image's pyramid, built (once per run, shared like the image) for trilinear maps only;
    /// a trilinear map without one reads the image bilinearly.
    pub mips: Option<Arc<MipPyramid>>,
}

impl ImageTexture {
    /// The raw (0-255) value at `uv`, averaged over a footprint of `footprint` uv units where
    /// the map is trilinear (the others read no footprint).
    #[inline(always)]
    pub fn lookup(&self, uv: Vec2, footprint: f32) -> Vec3 {
        match self.interpolation {
            Interpolation::Nearest => self.image.nearest(uv),
            Interpolation::Bilinear => self.image.bilinear(uv),
            Interpolation::Trilinear => self.trilinear(uv, footprint),
        }
    }

    /// The trilinear lookup (out of the line of the other two).
    #[inline(never)]
    fn trilinear(&self, uv: Vec2, footprint: f32) -> Vec3 {
        match &self.mips {
            Some(m) => m.trilinear(&self.image, uv, footprint),
            None => self.image.bilinear(uv),
        }
    }

    /// Whether lookups read a footprint (only then is it worth working out).
    #[inline]
    pub fn wants_footprint(&self) -> bool {
        self.interpolation == Interpolation::Trilinear
    }
}

impl Image {
    /// Whether the texels are linear floats.
    pub fn is_hdr(&self) -> bool {
        matches!(self.texels, Texels::Hdr(_))
    }

    /// Decodes an image file: HDR by its extension (`.exr`, `.hdr`, `.pfm`: [`Image::read_hdr`]),
    /// otherwise PNG or JPEG ([`Image::read_ldr`]).
    pub fn read(path: &Path) -> Result<Image, String> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        if matches!(ext.as_str(), "exr" | "hdr" | "pfm") { Image::read_hdr(path) } else { Image::read_ldr(path) }
    }

    /// Decodes an HDR image file (EXR, Radiance HDR or PFM, chosen by its first bytes or its
    /// extension) into linear float texels; refuses images over [`MAX_TEXELS`].
    pub fn read_hdr(path: &Path) -> Result<Image, String> {
        let film = match crate::image::read_image(path).map_err(|e| format!("cannot be read: {e}"))? {
            crate::image::AnyImage::Float(f) => f,
            crate::image::AnyImage::Rgb8(_) => return Err("is not an HDR image (EXR, HDR or PFM)".into()),
        };
        if u64::from(film.width) * u64::from(film.height) > MAX_TEXELS {
            return Err(format!(
                "is {} x {} texels; glint reads textures up to {MAX_TEXELS} texels",
                film.width, film.height
            ));
        }
        if film.width == 0 || film.height == 0 {
            return Err("is an empty image".into());
        }
        Ok(Image { width: film.width, height: film.height, texels: Texels::Hdr(film.pixels) })
    }

    /// Decodes a PNG or JPEG file (grey, grey-alpha and RGBA become RGB; 16-bit channels keep
    /// their high byte); refuses images over [`MAX_TEXELS`] before decoding them.
    pub fn read_ldr(path: &Path) -> Result<Image, String> {
        let reader = ::image::ImageReader::open(path)
            .map_err(|e| format!("cannot be opened: {e}"))?
            .with_guessed_format()
            .map_err(|e| format!("cannot be read: {e}"))?;
        let (w, h) = reader.into_dimensions().map_err(|e| format!("is not a readable PNG or JPEG image: {e}"))?;
        if u64::from(w) * u64::from(h) > MAX_TEXELS {
            return Err(format!("is {w} x {h} texels; glint reads textures up to {MAX_TEXELS} texels"));
        }
        let reader = ::image::ImageReader::open(path)
            .map_err(|e| format!("cannot be opened: {e}"))?
            .with_guessed_format()
            .map_err(|e| format!("cannot be read: {e}"))?;
        let img = reader.decode().map_err(|e| format!("is not a readable PNG or JPEG image: {e}"))?;
        let rgb = img.into_rgb8();
        let (width, height) = rgb.dimensions();
        if width == 0 || height == 0 {
            return Err("is an empty image".into());
        }
        let texels = rgb.into_raw().chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Ok(Image { width, height, texels: Texels::Ldr(texels) })
    }

    /// The texel at column `x`, row `y` (clamped to the image): 0-255, or the float of an HDR
    /// image.
    #[inline(always)]
    pub fn texel(&self, x: i64, y: i64) -> Vec3 {
        self.texel_at(self.index(x, y))
    }

    /// The index of texel (x, y), edges repeated.
    #[inline(always)]
    fn index(&self, x: i64, y: i64) -> usize {
        self.row(y) + self.column(x)
    }

    /// Column `x` clamped to the image (edges repeated; `max` and `min` rather than `clamp`,
    /// which would check that the image is not empty on every lookup).
    #[inline(always)]
    fn column(&self, x: i64) -> usize {
        x.min(self.width as i64 - 1).max(0) as usize
    }

    /// The index of the first texel of row `y` clamped to the image (edges repeated).
    #[inline(always)]
    fn row(&self, y: i64) -> usize {
        y.min(self.height as i64 - 1).max(0) as usize * self.width as usize
    }

    #[inline(always)]
    fn texel_at(&self, i: usize) -> Vec3 {
        match &self.texels {
            Texels::Ldr(t) => {
                let [r, g, b] = t[i];
                Vec3::new(r as f32, g as f32, b as f32)
            }
            Texels::Hdr(t) => t[i],
        }
    }

    /// The texel (floor(u W), floor(v H)).
    #[inline(always)]
    pub fn nearest(&self, uv: Vec2) -> Vec3 {
        let (x, y) = (uv.x * self.width as f32, uv.y * self.height as f32);
        self.texel(to_index(x), to_index(y))
    }

    /// The texels [`Image::nearest`] gives at `uv`, a texel forward along u (at u + 1/W) and a
    /// texel forward along v (at v + 1/H), their rows and columns found once.
    #[inline(always)]
    pub fn nearest_and_forward(&self, uv: Vec2) -> [Vec3; 3] {
        let (w, h) = (self.width as f32, self.height as f32);
        let (x0, x1) = (self.column(to_index(uv.x * w)), self.column(to_index((uv.x + 1.0 / w) * w)));
        let (y0, y1) = (self.row(to_index(uv.y * h)), self.row(to_index((uv.y + 1.0 / h) * h)));
        [self.texel_at(y0 + x0), self.texel_at(y0 + x1), self.texel_at(y1 + x0)]
    }

    /// The four texels around (u W, v H), blended by the fractions (no half-texel shift).
    #[inline(always)]
    pub fn bilinear(&self, uv: Vec2) -> Vec3 {
        let (x, y) = (uv.x * self.width as f32, uv.y * self.height as f32);
        let (p, q) = (to_index(x), to_index(y));
        let (dx, dy) = (fraction(x, p), fraction(y, q));
        let (x0, x1, y0, y1) = (self.column(p), self.column(p + 1), self.row(q), self.row(q + 1));
        let [a, b, c, d] = [y0 + x0, y0 + x1, y1 + x0, y1 + x1];
        let corners = match &self.texels {
            Texels::Ldr(t) => [a, b, c, d].map(|i| {
                let [r, g, b] = t[i];
                Vec3::new(r as f32, g as f32, b as f32)
            }),
            Texels::Hdr(t) => [t[a], t[b], t[c], t[d]],
        };
        corners[0] * ((1.0 - dx) * (1.0 - dy))
            + corners[1] * (dx * (1.0 - dy))
            + corners[2] * ((1.0 - dx) * dy)
            + corners[3] * (dx * dy)
    }
}

/// A texel coordinate's integer part (NaN reads texel 0), clamped to +-1e9; also the lattice
/// cell of Perlin noise. Without `f32::floor`, which compiles to a call into libm where the
/// CPU's rounding instruction is not assumed (SSE4.1).
#[inline(always)]
pub(crate) fn to_index(x: f32) -> i64 {
    if x.is_nan() {
        return 0;
    }
    let c = x.clamp(-1e9, 1e9);
    // SAFETY: `c` is finite and within +-1e9, well inside i64 (a plain `as` would pay for
    // saturating NaN and out-of-range values on every lookup).
    let i = unsafe { c.to_int_unchecked::<i64>() };
    i - i64::from((i as f32) > c)
}

/// `x` less its integer part `i` (from [`to_index`]), in [0, 1); 0 for NaN.
#[inline(always)]
fn fraction(x: f32, i: i64) -> f32 {
    if x.is_nan() { 0.0 } else { (x - i as f32).clamp(0.0, 1.0) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Image {
        // 2 x 2: red, green / blue, white.
        Image { width: 2, height: 2, texels: Texels::Ldr(vec![[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 255]]) }
    }

    #[test]
    fn hdr_images_keep_their_floats_and_read_from_exr() {
        let dir = std::env::temp_dir().join(format!("glint-hdr-texture-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let film = crate::film::Film {
            width: 2,
            height: 1,
            pixels: vec![Vec3::new(0.25, 1e3, 0.0), Vec3::new(4.5, 0.125, 7.0)],
        };
        for name in ["t.exr", "t.pfm", "t.hdr"] {
            let path = dir.join(name);
            crate::image::write_film(&path, &film, &Default::default()).unwrap();
            let img = Image::read(&path).unwrap();
            assert!(img.is_hdr() && (img.width, img.height) == (2, 1), "{name}: {img:?}");
            // RGBE keeps about 1%; the others every bit.
            let tol = if name == "t.hdr" { 1e-2 } else { 0.0 };
            assert!((img.nearest(Vec2::new(0.1, 0.5)) - film.pixels[0]).abs().max_element() <= tol * 1e3, "{name}");
            let b = img.bilinear(Vec2::new(0.25, 0.0));
            assert!((b - (film.pixels[0] * 0.5 + film.pixels[1] * 0.5)).abs().max_element() <= tol * 1e3, "{name}");
        }
        std::fs::write(dir.join("bad.exr"), b"not an exr").unwrap();
        assert!(Image::read(&dir.join("bad.exr")).unwrap_err().contains("cannot be read"));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn nearest_reads_floor_of_u_w_with_v_from_the_top() {
        let g = grid();
        assert_eq!(g.nearest(Vec2::new(0.1, 0.1)), Vec3::new(255.0, 0.0, 0.0));
        assert_eq!(g.nearest(Vec2::new(0.6, 0.1)), Vec3::new(0.0, 255.0, 0.0));
        assert_eq!(g.nearest(Vec2::new(0.1, 0.9)), Vec3::new(0.0, 0.0, 255.0));
        // u = 1 and beyond repeat the edge.
        assert_eq!(g.nearest(Vec2::new(1.0, 1.0)), Vec3::splat(255.0));
        assert_eq!(g.nearest(Vec2::new(-0.5, f32::NAN)), Vec3::new(255.0, 0.0, 0.0));
    }

    #[test]
    fn bilinear_has_no_half_texel_shift() {
        let g = grid();
        // At a texel's corner (u W integer) the texel itself.
        assert_eq!(g.bilinear(Vec2::new(0.0, 0.0)), Vec3::new(255.0, 0.0, 0.0));
        // A quarter of the way from the first column's corner to the second's (x = u W = 0.25).
        let c = g.bilinear(Vec2::new(0.125, 0.0));
        assert!((c - Vec3::new(191.25, 63.75, 0.0)).length() < 1e-3, "{c}");
        // The last column blends with itself.
        assert_eq!(g.bilinear(Vec2::new(0.75, 0.0)), Vec3::new(0.0, 255.0, 0.0));
    }

    #[test]
    fn integer_parts_are_floors() {
        for x in [-2.5f32, -2.0, -0.25, 0.0, 0.75, 1.0, 3.999, 1e12, -1e12] {
            assert_eq!(to_index(x), x.floor().clamp(-1e9, 1e9) as i64, "{x}");
        }
        assert_eq!(to_index(f32::NAN), 0);
    }
}
