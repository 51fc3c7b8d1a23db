//! The files a camera's film becomes, as `glint render` writes them: its `ImageName` inside the
//! output directory (in the format its extension names, a PNG developed with the camera's first
//! `Tonemap` entry), then one PNG per further `Tonemap` entry. Every caller that writes a scene's
//! images (the binary, the Python package) goes through [`Outputs`], so that they write the same
//! files byte for byte.

use crate::camera::Camera;
use crate::develop::{DevelopOptions, main_tonemap, tonemapped_outputs};
use crate::film::Film;
use crate::image::{ImageError, output_file_name, write_film};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Where an image goes: only the file name of `ImageName` inside `dir`, so no scene can write
/// outside it; its extension picks the format (.png, .exr, .hdr, .pfm; anything else becomes
/// .png). An error, saying why, for a name without a file name. (The loader has already warned
/// about dropped parts and changed extensions.)
pub fn output_path(dir: &Path, image_name: &str) -> Result<PathBuf, String> {
    let name = output_file_name(image_name).map_err(|why| format!("ImageName \"{image_name}\" {why}"))?;
    Ok(dir.join(name.file_name))
}

/// The files one camera's film is written to, and how each is developed.
#[derive(Debug, Clone, PartialEq)]
pub struct Outputs {
    /// The camera's image (a PNG developed with `develop`, a float format as the film is).
    pub path: PathBuf,
    pub develop: DevelopOptions,
    /// The PNGs of the camera's further `Tonemap` entries.
    pub tonemapped: Vec<(PathBuf, DevelopOptions)>,
}

impl Outputs {
    /// The outputs of camera `cam` when its image goes to `path`; `develop` gives what no
    /// `Tonemap` entry sets (the quantization).
    pub fn new(path: PathBuf, cam: &Camera, develop: &DevelopOptions) -> Outputs {
        let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let main = DevelopOptions { tonemap: main_tonemap(&file_name, &cam.tonemaps), ..*develop };
        let tonemapped = tonemapped_outputs(&file_name, &cam.tonemaps)
            .into_iter()
            .map(|(name, tonemap)| (path.with_file_name(name), DevelopOptions { tonemap, ..*develop }))
            .collect();
        Outputs { path, develop: main, tonemapped }
    }

    /// Every file, the camera's image first.
    pub fn paths(&self) -> impl Iterator<Item = &Path> {
        self.files().map(|(path, _)| path)
    }

    /// Every file with how it is developed, the camera's image first.
    fn files(&self) -> impl Iterator<Item = (&Path, &DevelopOptions)> {
        std::iter::once((self.path.as_path(), &self.develop))
            .chain(self.tonemapped.iter().map(|(p, d)| (p.as_path(), d)))
    }

    /// Writes `film` to every file, each atomically (see [`write_film`]). The files are encoded
    /// side by side on the current rayon pool (an EXR's compression beside its PNG's tone
    /// mapping); the first error in the files' order is returned.
    pub fn write(&self, film: &Film) -> Result<(), ImageError> {
        let files: Vec<_> = self.files().collect();
        let results: Vec<Result<(), ImageError>> =
            files.into_par_iter().map(|(path, develop)| write_film(path, film, develop).map(|_| ())).collect();
        results.into_iter().collect()
    }
}
