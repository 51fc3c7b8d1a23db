//! OpenEXR files (the `exr` crate): a [`Film`] written as it is, linear and unclamped, as 32-bit
//! float R, G and B channels in scan lines with lossless run-length compression, so that reading
//! it back gives the same bits; and read back from any single-part EXR with R, G and B channels
//! (others, such as A, are ignored), half, float or unsigned int samples, with any compression
//! the crate reads (none, RLE, ZIP, PIZ, PXR24, B44, DWA; the course's reference EXRs are half-float PIZ).
//!
//! The image read is the first layer's data window at its largest resolution level.
//!
//! Why run lengths, not ZIP: the low bits of a sampled render's floats are noise, which leaves
//! ZIP little to find but the black regions, which runs find as well, and zipping was a fifth of
//! a one-sample render's instructions. The path-traced course Cornell box at 512 x 512, 1 spp:
//! 3.08 G instructions in all with ZIP (callgrind, one thread), 2.49 G with RLE, 2.44 G
//! uncompressed; its file 2.71, 3.15 and 3.15 MB. veach-ajar's path-traced camera (1280 x 720,
//! large black regions): 2.07, 3.51 and 11.07 MB.

use super::{ImageError, MAX_DECODED_BYTES, check_film, io_err, write_atomically};
use crate::film::Film;
use ::exr::block::UncompressedBlock;
use ::exr::block::writer::ChunksWriter;
use ::exr::image::write::layers::{LayersWriter, WritableLayers};
use ::exr::prelude::{
    Compression, Encoding, Image, Layer, LayerAttributes, ReadChannels, ReadLayers, SpecificChannels, Vec2,
};
use glam::Vec3;
use rayon::prelude::*;
use std::io::Cursor;
use std::path::Path;

/// Writes `film` as an OpenEXR file at `path`, atomically (a temporary file beside it, then a
/// rename). Values are stored as they are: negative, above any display range, NaN or infinite.
pub fn write_exr(path: &Path, film: &Film) -> Result<(), ImageError> {
    write_atomically(path, &encode_exr(path, film)?)
}

/// `film` as an OpenEXR file of half floats with ZIP compression (`path` names it in errors):
/// for images made to be read, such as the texture maps of `glint export --to mitsuba`, where a
/// half's 11 bits keep more than 8-bit texels had, and where ZIP finds what photographs repeat.
pub fn encode_half_exr(path: &Path, film: &Film) -> Result<Vec<u8>, ImageError> {
    encode_rgb(path, film, Compression::ZIP16, ::exr::prelude::f16::from_f32)
}

/// The bytes [`write_exr`] writes for `film` (`path` names it in errors).
fn encode_exr(path: &Path, film: &Film) -> Result<Vec<u8>, ImageError> {
    encode_rgb(path, film, Compression::RLE, |v: f32| v)
}

/// `film` as an OpenEXR file of R, G and B channels of the samples `sample` makes of its values,
/// in scan lines compressed by `compression`.
fn encode_rgb<T>(
    path: &Path,
    film: &Film,
    compression: Compression,
    sample: fn(f32) -> T,
) -> Result<Vec<u8>, ImageError>
where
    T: ::exr::prelude::IntoSample + Sync,
{
    check_film(film)?;
    let exr_err = |source| ImageError::Exr { path: path.to_path_buf(), writing: true, source };
    let w = film.width as usize;
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = film.pixels[y * w + x];
        (sample(p.x), sample(p.y), sample(p.z))
    });
    let layer = Layer::new(
        (w, film.height as usize),
        LayerAttributes { software_name: Some("glint".into()), ..LayerAttributes::default() },
        Encoding { compression, ..Encoding::SMALL_LOSSLESS },
        channels,
    );
    let mut encoded = Cursor::new(Vec::new());
    encode_on_pool(&Image::from_layer(layer), &mut encoded).map_err(exr_err)?;
    Ok(encoded.into_inner())
}

/// Encodes `image` into `out` as the `exr` crate's own writer does (the same blocks, compressed
/// the same way, written in the same order: the same bytes), but compresses its blocks side by
/// side on the current rayon pool, the render's: the crate's parallel writer starts a pool of
/// its own, of every core, whatever `--threads` says.
fn encode_on_pool<'i, L>(image: &'i Image<L>, out: &mut Cursor<Vec<u8>>) -> ::exr::error::UnitResult
where
    L: WritableLayers<'i>,
{
    let headers = image.layer_data.infer_headers(&image.attributes);
    let layers = image.layer_data.create_writer(&headers);
    ::exr::block::write(out, headers, true, |meta, chunks| {
        let blocks: Vec<(usize, UncompressedBlock)> =
            meta.collect_ordered_block_data(|index| layers.extract_uncompressed_block(&meta.headers, index)).collect();
        let compressed: Vec<_> = blocks
            .into_par_iter()
            .map(|(i, block)| block.compress_to_chunk(&meta.headers).map(|chunk| (i, chunk)))
            .collect();
        for result in compressed {
            let (i, chunk) = result?;
            chunks.write_chunk(i, chunk)?;
        }
        Ok(())
    })
}

/// Reads the R, G and B channels of the OpenEXR file at `path` into a film.
pub fn read_exr(path: &Path) -> Result<Film, ImageError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    let exr_err = |source| ImageError::Exr { path: path.to_path_buf(), writing: false, source };
    let malformed = |reason: String| ImageError::Malformed { path: path.to_path_buf(), format: "OpenEXR", reason };
    // The header first: refuse a size that would make the pixels an absurd allocation.
    let meta = ::exr::meta::MetaData::read_from_buffered(Cursor::new(&bytes), false).map_err(exr_err)?;
    for header in &meta.headers {
        let Vec2(w, h) = header.layer_size;
        if w.checked_mul(h).and_then(|n| n.checked_mul(size_of::<Vec3>())).is_none_or(|n| n > MAX_DECODED_BYTES) {
            return Err(malformed(format!("{w}x{h} image is too large")));
        }
    }
    let image = ::exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |size, _| Film::new(size.width() as u32, size.height() as u32),
            |film: &mut Film, Vec2(x, y), (r, g, b): (f32, f32, f32)| {
                let w = film.width as usize;
                film.pixels[y * w + x] = Vec3::new(r, g, b);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .from_buffered(Cursor::new(&bytes))
        .map_err(exr_err)?;
    Ok(image.layer_data.channel_data.pixels)
}

#[cfg(test)]
mod tests {
    use super::super::testing::{TempDir, hdr_film};
    use super::*;
    use ::exr::prelude::{WritableImage, f16};

    #[test]
    fn round_trip_is_bit_exact_and_leaves_no_temp_file() {
        let dir = TempDir::new("exr");
        let path = dir.0.join("out.exr");
        let mut film = hdr_film(37, 11);
        film.pixels[1] = Vec3::new(f32::NAN, f32::INFINITY, f32::NEG_INFINITY);
        film.pixels[2] = Vec3::new(-0.0, -1e-45, f32::MAX);
        write_exr(&path, &film).unwrap();
        let back = read_exr(&path).unwrap();
        assert_eq!((back.width, back.height), (37, 11));
        let bits = |f: &Film| f.pixels.iter().flat_map(|p| p.to_array().map(f32::to_bits)).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&film));
        assert_eq!(dir.entries(), ["out.exr"]);

        // Overwriting works and leaves nothing behind either.
        let small = Film::new(2, 3);
        write_exr(&path, &small).unwrap();
        assert_eq!(read_exr(&path).unwrap(), small);
        assert_eq!(dir.entries(), ["out.exr"]);
    }

    #[test]
    fn reads_half_float_rgba() {
        let dir = TempDir::new("exr-half");
        let path = dir.0.join("half.exr");
        let value = |x: usize, y: usize| (x as f32 * 0.25, y as f32 * 1024.0, -(x as f32) - 0.5);
        ::exr::prelude::write_rgba_file(&path, 5, 3, |x, y| {
            let (r, g, b) = value(x, y);
            (f16::from_f32(r), f16::from_f32(g), f16::from_f32(b), f16::ONE)
        })
        .unwrap();
        let film = read_exr(&path).unwrap();
        assert_eq!((film.width, film.height), (5, 3));
        for y in 0..3 {
            for x in 0..5 {
                let (r, g, b) = value(x, y);
                assert_eq!(film.get(x as u32, y as u32), Vec3::new(r, g, b), "({x}, {y})");
            }
        }
    }

    #[test]
    fn bad_files_and_images_are_errors_that_name_the_file() {
        let dir = TempDir::new("exr-bad");
        let path = dir.0.join("fake.exr");
        std::fs::write(&path, b"this is not an EXR file").unwrap();
        let err = read_exr(&path).unwrap_err();
        assert!(matches!(err, ImageError::Exr { writing: false, .. }), "{err:?}");
        assert!(err.to_string().starts_with("cannot decode OpenEXR ") && err.to_string().contains("fake.exr"), "{err}");

        // Only a luminance channel: no R, G and B.
        let gray = dir.0.join("gray.exr");
        let channels = SpecificChannels::build().with_channel("Y").with_pixel_fn(|_| (0.5f32,));
        let layer = Layer::new((2, 2), LayerAttributes::default(), Encoding::UNCOMPRESSED, channels);
        Image::from_layer(layer).write().to_file(&gray).unwrap();
        assert!(matches!(read_exr(&gray), Err(ImageError::Exr { .. })));

        let missing = dir.0.join("missing.exr");
        assert!(matches!(read_exr(&missing), Err(ImageError::Io { .. })));

        let mut short = Film::new(2, 2);
        short.pixels.pop();
        assert!(matches!(write_exr(&path, &short), Err(ImageError::BadBuffer { .. })));
        let err = write_exr(&dir.0.join("no-dir/x.exr"), &Film::new(1, 1)).unwrap_err();
        assert!(matches!(err, ImageError::Io { .. }), "{err:?}");
        assert_eq!(dir.entries(), ["fake.exr", "gray.exr"]);
    }
}
