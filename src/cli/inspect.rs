//! The arguments of the commands that compare images with others: `compare` (two images),
//! `report` (a batch against the course references) and `check` (a student's images against the
//! references and glint's render).

use super::RenderFlags;
use clap::Args;
use std::path::PathBuf;

/// Where the course's references are and the student's times, for `report` and `check`.
#[derive(Args)]
pub struct CourseFlags {
    /// The course corpus (with hwN/reference folders) to find references in; default: inferred
    /// from the scene paths (.../hwN/inputs/...).
    #[arg(long, value_name = "DIR")]
    pub scenes_root: Option<PathBuf>,
    /// The student's render times, shown beside glint's (check: also in the JSON as
    /// their_render_s): a CSV file of scene,seconds lines (header optional), the scene a file name
    /// (simple.json) or a path ending the scene's (hw1/inputs/simple.json; a path wins over a name).
    #[arg(long, value_name = "FILE")]
    pub their_times: Option<PathBuf>,
}

#[derive(Args)]
pub struct CheckArgs {
    /// Scene files (.json or .xml), directories of them, or quoted patterns.
    #[arg(required = true, value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// The folder of the student's images, named as the cameras' ImageNames.
    #[arg(long, value_name = "DIR")]
    pub theirs: PathBuf,
    /// Also write the results as JSON (version 1, one record per image; see the README).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Also write an HTML page in the report's look: per image its scores, the findings as the
    /// console lists them, the worst regions, and theirs | reference | glint | FLIP map side by side.
    #[arg(long, value_name = "OUT.html")]
    pub html: Option<PathBuf>,
    #[command(flatten)]
    pub course: CourseFlags,
    #[command(flatten)]
    pub flags: RenderFlags,
}

#[derive(Args)]
pub struct ReportArgs {
    /// Scene files or directories of them.
    #[arg(required = true, value_name = "SCENE")]
    pub scenes: Vec<PathBuf>,
    /// The page to write.
    #[arg(short = 'o', long, value_name = "OUT.html", default_value = "report.html")]
    pub output: PathBuf,
    /// Where the rendered images go.
    #[arg(long, value_name = "DIR", default_value = "report-images")]
    pub images_out: PathBuf,
    /// Take images from DIR (DIR/<ImageName>) instead of rendering, where they exist.
    #[arg(long, value_name = "DIR")]
    pub images: Option<PathBuf>,
    #[command(flatten)]
    pub course: CourseFlags,
    #[command(flatten)]
    pub flags: RenderFlags,
}

#[derive(Args)]
pub struct CompareArgs {
    /// The image under test.
    pub a: PathBuf,
    /// The reference image.
    pub b: PathBuf,
    /// Write a difference heat map here, a PNG of the 8-bit images: pixels within 2 levels show a
    /// dim gray copy of the image under test, larger differences a ramp (blue: 8 levels; green:
    /// 16; yellow: 32; red: 64 or more). It may not be one of the inputs.
    #[arg(long, value_name = "OUT.png")]
    pub diff: Option<PathBuf>,
    /// Write the FLIP error map here (a PNG in the magma colour map: black where no difference is
    /// visible, yellow where it is most). It may not be one of the inputs.
    #[arg(long, value_name = "OUT.png")]
    pub flip_map: Option<PathBuf>,
    /// Exit with status 1 when the PSNR is below this many dB (a finite number).
    #[arg(long, value_name = "DB", value_parser = finite_db)]
    pub min_psnr: Option<f64>,
}

/// A `--min-psnr` value: a finite number of dB (NaN would pass every comparison).
pub fn finite_db(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err("not a finite number of dB (identical images score inf dB and pass any bar)".into())
    }
}
