//! Image textures end to end: trilinear (mipmapped) lookups on a scene of our own,
//! `tests/scenes/trilinear_plane.json` (a 512x512 checkerboard of 2-texel squares on a floor
//! that recedes to the horizon, painted with `replace_all` so that pixels are texels).

use glint::image::{RgbImage, compare};
use glint::render::{Quantize, RenderOptions, render_with};
use glint::scene::desc::{SceneDesc, TextureSource};
use glint::scene::{GeometryCache, build, load};
use glint::texture::{Interpolation, Texture};
use std::path::Path;

fn plane() -> SceneDesc {
    load::load_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/trilinear_plane.json")).unwrap()
}

/// The scene with every image map read by `filter`.
fn with_filter(mut desc: SceneDesc, filter: Interpolation) -> SceneDesc {
    for t in &mut desc.textures {
        if let TextureSource::Image { interpolation, .. } = &mut t.source {
            *interpolation = filter;
        }
    }
    desc
}

fn render(desc: &SceneDesc, spp: u32) -> RgbImage {
    let (scene, _) = build(desc, &GeometryCache::new()).unwrap();
    let opts = RenderOptions { spp: Some(spp), ..Default::default() };
    render_with(&scene, 0, &opts, &|_| {}).0.to_rgb8(Quantize::Truncate)
}

/// At one sample a pixel, trilinear lookups come closer to the converged image (many samples
/// of nearest lookups: the texture box-filtered over each pixel, without aliasing) than nearest
/// or bilinear lookups do, whose far squares alias into moire.
#[test]
fn trilinear_lookups_are_closer_to_the_converged_image_than_nearest_ones() {
    let desc = plane();
    assert!(desc.warnings.is_empty(), "{:?}", desc.warnings);
    let converged = render(&with_filter(desc.clone(), Interpolation::Nearest), 256);
    let psnr = |filter| compare(&render(&with_filter(desc.clone(), filter), 1), &converged, 8).unwrap().psnr_db;
    let (nearest, bilinear, trilinear) =
        (psnr(Interpolation::Nearest), psnr(Interpolation::Bilinear), psnr(Interpolation::Trilinear));
    // Measured: nearest 9.0 dB, bilinear 9.2 dB, trilinear 17.3 dB.
    assert!(trilinear > nearest + 5.0, "trilinear {trilinear:.2} dB, nearest {nearest:.2} dB");
    assert!(trilinear > bilinear + 5.0, "trilinear {trilinear:.2} dB, bilinear {bilinear:.2} dB");
}

/// Far squares average to the checkerboard's mean grey with trilinear lookups; nearest lookups
/// keep black and white pixels there.
#[test]
fn far_squares_average_to_grey() {
    let desc = plane();
    let img = render(&desc, 1);
    let near = render(&with_filter(desc, Interpolation::Nearest), 1);
    // The top rows show the floor 60-90 units away, where a pixel covers dozens of texels.
    let spread = |img: &RgbImage| {
        let row: Vec<u8> = (0..img.width).map(|x| img.get(x, 2)[0]).collect();
        (*row.iter().min().unwrap(), *row.iter().max().unwrap())
    };
    let (lo, hi) = spread(&img);
    assert!(lo >= 115 && hi <= 140, "trilinear row 2 spans {lo}..{hi}");
    assert_eq!(spread(&near), (0, 255));
}

/// Pyramids are built for trilinear maps only (scenes without them pay nothing), and a hit works
/// out a footprint only for the texture sets that read one.
#[test]
fn only_trilinear_maps_get_a_pyramid() {
    for (filter, wanted) in
        [(Interpolation::Nearest, false), (Interpolation::Bilinear, false), (Interpolation::Trilinear, true)]
    {
        let (scene, _) = build(&with_filter(plane(), filter), &GeometryCache::new()).unwrap();
        let Texture::Image(t) = &scene.textures[0].texture else { panic!("an image map") };
        assert_eq!(t.mips.is_some(), wanted, "{filter:?}");
        assert_eq!(scene.texture_sets.iter().map(|s| s.footprint).collect::<Vec<_>>(), vec![wanted], "{filter:?}");
        if let Some(m) = &t.mips {
            // 512 x 512 down to 1 x 1.
            assert_eq!(m.len(), 10);
        }
    }
}

/// The plane scene's file with `edits` (pairs of text and its replacement) made to it, loaded
/// from a folder of its own (named `name`) beside its image; and that folder, for the caller
/// to remove once the scene is built (images are read then).
fn edited(name: &str, edits: &[(&str, &str)]) -> (SceneDesc, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("glint-textures-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes");
    std::fs::copy(scenes.join("checker_high_freq.png"), dir.join("checker_high_freq.png")).unwrap();
    let mut text = std::fs::read_to_string(scenes.join("trilinear_plane.json")).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    let file = dir.join("plane.json");
    std::fs::write(&file, text).unwrap();
    (load::load_file(&file).unwrap(), dir)
}

/// `Interpolation` accepts the three words; another is a warning naming them.
#[test]
fn interpolation_words() {
    for (word, warned) in [("nearest", false), ("Bilinear", false), ("trilinear", false), ("cubic", true)] {
        let (desc, dir) = edited("words", &[("\"trilinear\"", &format!("\"{word}\""))]);
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(!desc.warnings.is_empty(), warned, "{word}: {:?}", desc.warnings);
        if warned {
            let w = &desc.warnings[0];
            assert!(w.message.contains("unknown interpolation \"cubic\""), "{}", w.message);
            assert_eq!(w.help.as_deref(), Some("accepted: nearest, bilinear, trilinear"));
        }
    }
}

/// A reflected ray's cone grows over the whole path: a flat mirror at y = 20 above the camera
/// (at y = 10, looking up as much as the plain scene's camera looks down) shows, footprints
/// included, what a camera at the camera's mirror image (y = 30, looking down) sees, upside down.
#[test]
fn a_flat_mirror_shows_the_footprints_of_its_mirror_image() {
    let (mirror, mirror_dir) = edited(
        "mirror",
        &[
            ("\"Gaze\": \"0 -0.3 -1\"", "\"Gaze\": \"0 0.3 -1\""),
            (
                "\"Material\": { \"_id\": \"1\", \"DiffuseReflectance\": \"1 1 1\" }",
                "\"Material\": [{ \"_id\": \"1\", \"DiffuseReflectance\": \"1 1 1\" }, \
                 { \"_id\": \"2\", \"_type\": \"mirror\", \"DiffuseReflectance\": \"0 0 0\", \"MirrorReflectance\": \"1 1 1\" }]",
            ),
            ("-50 0 -200\"", "-50 0 -200  0 20 0\""),
            (
                "\"Objects\": {",
                "\"MaxRecursionDepth\": \"1\", \"Objects\": { \"Plane\": { \"_id\": \"1\", \"Material\": \"2\", \"Point\": \"5\", \"Normal\": \"0 -1 0\" },",
            ),
        ],
    );
    assert!(mirror.warnings.is_empty(), "{:?}", mirror.warnings);
    let (direct, direct_dir) = edited("direct", &[("\"Position\": \"0 10 0\"", "\"Position\": \"0 30 0\"")]);
    let (m, d) = (render(&mirror, 1), render(&direct, 1));
    std::fs::remove_dir_all(&mirror_dir).ok();
    std::fs::remove_dir_all(&direct_dir).ok();
    // The floor's pixels (not the sky, which reflected rays see black).
    let (mut sse, mut n) = (0f64, 0usize);
    for y in 0..d.height {
        for x in 0..d.width {
            let (a, b) = (d.get(x, y), m.get(x, d.height - 1 - y));
            if a != [110, 150, 200] {
                sse += a.iter().zip(b).map(|(&p, q)| (p as f64 - q as f64).powi(2)).sum::<f64>();
                n += 3;
            }
        }
    }
    assert!(n > 3 * 160 * 60, "{n} floor channels");
    let psnr = 10.0 * (255f64.powi(2) / (sse / n as f64).max(1e-12)).log10();
    assert!(psnr > 35.0, "mirror against direct view: {psnr:.2} dB");
}
