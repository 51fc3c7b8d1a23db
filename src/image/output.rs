//! Formats by file name: which file an `ImageName` becomes ([`output_file_name`]), the format a
//! name's extension picks ([`ImageFormat`]), writing a film in it ([`write_film`]: PNG through
//! [`crate::develop`], EXR, HDR and PFM as linear floats) and reading any of them back
//! ([`read_image`], by the file's first bytes, else its extension).

use super::{ImageError, RgbImage, read_exr, read_hdr, read_pfm, read_png, write_exr, write_hdr, write_pfm, write_png};
use crate::develop::{DevelopOptions, develop};
use crate::film::Film;
use std::io::Read;
use std::path::Path;

/// An image file format glint writes and reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// 8-bit RGB, the film developed ([`crate::develop`]): the HW1-HW3 images.
    Png,
    /// OpenEXR, 32-bit float RGB: the film as it is, linear and unclamped.
    Exr,
    /// Radiance RGBE: the film with a shared exponent per pixel (about 1% precision).
    Hdr,
    /// Portable float map: the film as raw 32-bit floats.
    Pfm,
}

impl ImageFormat {
    /// Every format, in the order the messages list them.
    pub const ALL: [ImageFormat; 4] = [ImageFormat::Png, ImageFormat::Exr, ImageFormat::Hdr, ImageFormat::Pfm];
    /// The extensions, for messages.
    pub const LIST: &'static str = ".png, .exr, .hdr and .pfm";

    /// The format a file name's extension (any case) names, if glint knows it.
    pub fn from_path(path: &Path) -> Option<ImageFormat> {
        let ext = path.extension()?.to_str()?;
        Self::ALL.into_iter().find(|f| f.extension().eq_ignore_ascii_case(ext))
    }

    /// The extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Exr => "exr",
            ImageFormat::Hdr => "hdr",
            ImageFormat::Pfm => "pfm",
        }
    }

    /// Whether the format holds linear floats (the film itself) rather than 8-bit levels.
    pub fn is_float(self) -> bool {
        !matches!(self, ImageFormat::Png)
    }

    /// The format whose signature `head` (a file's first bytes) starts with.
    fn sniff(head: &[u8]) -> Option<ImageFormat> {
        if head.starts_with(b"\x89PNG") {
            Some(ImageFormat::Png)
        } else if head.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
            Some(ImageFormat::Exr)
        } else if head.starts_with(b"#?") {
            Some(ImageFormat::Hdr)
        } else if head.starts_with(b"PF") || head.starts_with(b"Pf") {
            Some(ImageFormat::Pfm)
        } else {
            None
        }
    }
}

/// The file a scene's `ImageName` is written to, inside the output directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputName {
    /// The last path component (`/` and `\\` both separate), ending in `.png`, `.exr`, `.hdr` or
    /// `.pfm` (any case).
    pub file_name: String,
    /// The name had directory parts (`../out/a.png`), which were dropped.
    pub dropped_dirs: bool,
    /// The name had no extension of a format glint writes (`a.jpg`, `a`); it was given `.png`.
    pub changed_extension: bool,
    /// The format `file_name` is written in.
    pub format: ImageFormat,
}

/// Where an `ImageName` goes: only its file name, so that no scene can write outside the output
/// directory; its extension picks the format (PNG, EXR, HDR, PFM), and a name with none of those
/// is given `.png`. An error (saying why) when there is no file name.
pub fn output_file_name(image_name: &str) -> Result<OutputName, String> {
    let name = image_name.trim();
    if let Some(c) = name.chars().find(|c| c.is_control()) {
        return Err(format!("contains the control character {c:?}"));
    }
    let last = name.rsplit(['/', '\\']).next().unwrap_or("");
    if last.is_empty() || last == "." || last == ".." {
        return Err("has no file name".to_string());
    }
    let dropped_dirs = last.len() != name.len();
    let (file_name, format, changed_extension) = match ImageFormat::from_path(Path::new(last)) {
        Some(format) => (last.to_string(), format, false),
        None => (Path::new(last).with_extension("png").to_string_lossy().into_owned(), ImageFormat::Png, true),
    };
    Ok(OutputName { file_name, dropped_dirs, changed_extension, format })
}

/// Writes `film` to `path` in the format its extension names, atomically: PNG developed with
/// `develop` (8-bit), EXR, HDR and PFM linear as they are (`develop` unused). Returns the format.
pub fn write_film(path: &Path, film: &Film, develop_opts: &DevelopOptions) -> Result<ImageFormat, ImageError> {
    let format = ImageFormat::from_path(path)
        .ok_or_else(|| ImageError::UnknownFormat { path: path.to_path_buf(), writing: true })?;
    match format {
        ImageFormat::Png => write_png(path, &develop(film, develop_opts))?,
        ImageFormat::Exr => write_exr(path, film)?,
        ImageFormat::Hdr => write_hdr(path, film)?,
        ImageFormat::Pfm => write_pfm(path, film)?,
    }
    Ok(format)
}

/// An image as read from a file: 8-bit levels, or linear floats.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyImage {
    Rgb8(RgbImage),
    Float(Film),
}

impl AnyImage {
    /// `(width, height)`.
    pub fn size(&self) -> (u32, u32) {
        match self {
            AnyImage::Rgb8(i) => (i.width, i.height),
            AnyImage::Float(f) => (f.width, f.height),
        }
    }

    /// The 8-bit image: as it is, or the float image developed with `opts`.
    pub fn into_rgb8(self, opts: &DevelopOptions) -> RgbImage {
        match self {
            AnyImage::Rgb8(i) => i,
            AnyImage::Float(f) => develop(&f, opts),
        }
    }
}

/// Reads a PNG, EXR, HDR or PFM file, recognised by its first bytes, else by its extension (so
/// that a damaged file gets its format's error).
pub fn read_image(path: &Path) -> Result<AnyImage, ImageError> {
    let mut head = [0u8; 4];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .map_err(|source| ImageError::Io { path: path.to_path_buf(), source })?;
    let format = ImageFormat::sniff(&head[..n])
        .or_else(|| ImageFormat::from_path(path))
        .ok_or_else(|| ImageError::UnknownFormat { path: path.to_path_buf(), writing: false })?;
    Ok(match format {
        ImageFormat::Png => AnyImage::Rgb8(read_png(path)?),
        ImageFormat::Exr => AnyImage::Float(read_exr(path)?),
        ImageFormat::Hdr => AnyImage::Float(read_hdr(path)?),
        ImageFormat::Pfm => AnyImage::Float(read_pfm(path)?),
    })
}

/// Reads any image [`read_image`] reads as 8 bits, developing a float image with `opts`.
pub fn read_rgb8(path: &Path, opts: &DevelopOptions) -> Result<RgbImage, ImageError> {
    Ok(read_image(path)?.into_rgb8(opts))
}

#[cfg(test)]
mod tests {
    use super::super::testing::{TempDir, gradient, hdr_film};
    use super::*;
    use crate::film::Quantize;

    #[test]
    fn output_names_stay_in_the_output_directory() {
        let ok = |n: &str| output_file_name(n).unwrap();
        assert_eq!(
            ok("a.png"),
            OutputName {
                file_name: "a.png".into(),
                dropped_dirs: false,
                changed_extension: false,
                format: ImageFormat::Png
            }
        );
        let up = ok("../../etc/x.PNG");
        assert_eq!((up.file_name.as_str(), up.dropped_dirs), ("x.PNG", true));
        assert_eq!(ok("/abs/dir/y.png").file_name, "y.png");
        assert_eq!(ok("..\\win\\z.png").file_name, "z.png");
        assert_eq!(ok("noext").file_name, "noext.png");
        for bad in ["", "..", ".", "dir/", "../..", "a/b/..", "x\0.png", "a\nb.png"] {
            assert!(output_file_name(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn float_names_keep_their_format_and_others_become_png() {
        let name = |n: &str| {
            let o = output_file_name(n).unwrap();
            (o.file_name, o.changed_extension, o.format)
        };
        assert_eq!(name("sub/hdr.exr"), ("hdr.exr".into(), false, ImageFormat::Exr));
        assert_eq!(name("A.EXR"), ("A.EXR".into(), false, ImageFormat::Exr));
        assert_eq!(name("sky.hdr"), ("sky.hdr".into(), false, ImageFormat::Hdr));
        assert_eq!(name("raw.pfm"), ("raw.pfm".into(), false, ImageFormat::Pfm));
        assert_eq!(name("photo.jpg"), ("photo.png".into(), true, ImageFormat::Png));
        assert_eq!(name("two.dots.tga"), ("two.dots.png".into(), true, ImageFormat::Png));
        assert_eq!(name("exr"), ("exr.png".into(), true, ImageFormat::Png));
        assert!(ImageFormat::Exr.is_float() && !ImageFormat::Png.is_float());
    }

    #[test]
    fn the_writer_is_chosen_by_extension() {
        let dir = TempDir::new("by-extension");
        let film = hdr_film(9, 4);
        let opts = DevelopOptions::default();
        for format in ImageFormat::ALL {
            let path = dir.0.join(format!("out.{}", format.extension().to_uppercase()));
            assert_eq!(write_film(&path, &film, &opts).unwrap(), format);
            let bytes = std::fs::read(&path).unwrap();
            assert_eq!(ImageFormat::sniff(&bytes), Some(format), "{}", path.display());
            match read_image(&path).unwrap() {
                AnyImage::Rgb8(img) => {
                    assert_eq!(format, ImageFormat::Png);
                    assert_eq!(img, develop(&film, &opts), "PNG is the developed film");
                }
                AnyImage::Float(back) => {
                    assert!(format.is_float());
                    assert_eq!((back.width, back.height), (9, 4));
                    if format != ImageFormat::Hdr {
                        assert_eq!(back.pixels, film.pixels, "{format:?} holds the film as it is");
                    }
                }
            }
        }
        let err = write_film(&dir.0.join("out.jpg"), &film, &opts).unwrap_err();
        assert_eq!(
            err.to_string(),
            format!(
                "{}: unknown image format (glint writes .png, .exr, .hdr and .pfm)",
                dir.0.join("out.jpg").display()
            )
        );
        assert_eq!(dir.entries(), ["out.EXR", "out.HDR", "out.PFM", "out.PNG"]);
    }

    #[test]
    fn images_are_read_by_content_then_by_name() {
        let dir = TempDir::new("read-any");
        // An EXR named .png is read as the EXR it is, and developed on request.
        let film =
            Film { width: 2, height: 1, pixels: vec![glam::Vec3::splat(300.0), glam::Vec3::new(1.5, 2.5, -1.0)] };
        let odd = dir.0.join("really-exr.png");
        write_exr(&odd, &film).unwrap();
        assert_eq!(read_image(&odd).unwrap(), AnyImage::Float(film.clone()));
        let round = DevelopOptions { quantize: Quantize::Round, ..Default::default() };
        assert_eq!(read_rgb8(&odd, &round).unwrap().data, [255, 255, 255, 2, 3, 0]);
        let png = dir.0.join("g.png");
        write_png(&png, &gradient(3, 2)).unwrap();
        assert_eq!(read_rgb8(&png, &round).unwrap(), gradient(3, 2));

        // Unknown content: the extension's reader gives its own error; no extension, none.
        std::fs::write(dir.0.join("bad.exr"), b"nonsense").unwrap();
        assert!(matches!(read_image(&dir.0.join("bad.exr")), Err(ImageError::Exr { .. })));
        std::fs::write(dir.0.join("bad.png"), b"nonsense").unwrap();
        assert!(matches!(read_image(&dir.0.join("bad.png")), Err(ImageError::Decode { .. })));
        std::fs::write(dir.0.join("bad.txt"), b"nonsense").unwrap();
        let err = read_image(&dir.0.join("bad.txt")).unwrap_err();
        assert!(err.to_string().ends_with("unknown image format (glint reads .png, .exr, .hdr and .pfm)"), "{err}");
        assert!(matches!(read_image(&dir.0.join("missing.png")), Err(ImageError::Io { .. })));
    }
}
