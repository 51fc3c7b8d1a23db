//! `glint check`'s output: a console table per image, and the JSON records of `--json FILE`.
//!
//! The JSON document (version 1; fields are only ever added, and `version` changes when one
//! changes meaning):
//!
//! ```json
//! {"version": 1, "images": [
//!   {"scene": "...", "image": "a.png", "theirs": "...", "reference": "..." | null,
//!    "against": "reference" | "glint",
//!    "psnr_vs_reference": 31.2 | null, "flip_vs_reference": 0.05 | null,
//!    "psnr_vs_glint": 30.9, "flip_vs_glint": 0.06,
//!    "glint_psnr_vs_reference": 48.0 | null, "glint_flip_vs_reference": 0.01 | null,
//!    "render_s": 0.2, "their_render_s": 3.5 | null,
//!    "findings": [{"kind": "region" | "missing-object" | "shift" | "speckles" | "tone-curve"
//!                  | "rounding" | "flipped", "explains": 0.93, "object": 3 | null, "text": "..."}],
//!    "regions": [{"kind": "object" | "material" | "background" | "direct" | "specular" | "lit"
//!                 | "shadowed", "index": 2 | null, "name": "...", "pixels": 812,
//!                 "error_share": 0.9, "area_share": 0.1, "psnr_inside": 18.2, "psnr_outside": 47.0}],
//!    "error": null | "..."}]}
//! ```
//!
//! Findings are sorted by `explains` (highest first); regions by score (`error_share -
//! area_share`). Object ids in `object` and `index` count from 0; texts count from 1
//! (`object 3` is id 2). Infinite PSNRs (identical pixels) are written as `null`.
//! `their_render_s` (added in version 1; `null` without `--their-times` or a line for the scene)
//! is the student's time from `--their-times`.

use super::regions::Region;
use super::run::{Against, ImageCheck, Scores};
use crate::report::records::json_string;
use std::fmt::Write;

fn num(v: f64, digits: usize) -> String {
    if v.is_finite() { format!("{v:.digits$}") } else { "null".into() }
}

fn opt_text(s: Option<String>) -> String {
    s.map_or("null".into(), |s| json_string(&s))
}

/// The JSON document of `checks`.
pub fn to_json(checks: &[ImageCheck]) -> String {
    let mut out = String::from("{\"version\": 1, \"images\": [\n");
    for (i, c) in checks.iter().enumerate() {
        let scores = |s: Option<Scores>| {
            (s.map_or("null".into(), |s| num(s.psnr, 3)), s.map_or("null".into(), |s| num(f64::from(s.flip), 5)))
        };
        let (pr, fr) = scores(c.vs_reference);
        let (pg, fg) = scores(c.vs_glint);
        let (gr, gf) = scores(c.glint_vs_reference);
        let path = |p: &Option<std::path::PathBuf>| opt_text(p.as_ref().map(|p| p.display().to_string()));
        let _ = write!(
            out,
            "  {{\"scene\": {}, \"image\": {}, \"theirs\": {}, \"reference\": {}, \"against\": \"{}\", \
             \"psnr_vs_reference\": {pr}, \"flip_vs_reference\": {fr}, \"psnr_vs_glint\": {pg}, \"flip_vs_glint\": {fg}, \
             \"glint_psnr_vs_reference\": {gr}, \"glint_flip_vs_reference\": {gf}, \"render_s\": {}, \
             \"their_render_s\": {},\n    \"findings\": [",
            json_string(&c.scene.display().to_string()),
            json_string(&c.image_name),
            path(&c.theirs),
            path(&c.reference),
            match c.against {
                Against::Reference => "reference",
                Against::Glint => "glint",
            },
            num(c.render_s, 3),
            c.their_render_s.map_or("null".into(), |t| num(t, 3)),
        );
        for (k, f) in c.analysis.findings.iter().enumerate() {
            let _ = write!(
                out,
                "{}\n      {{\"kind\": \"{}\", \"explains\": {}, \"object\": {}, \"text\": {}}}",
                if k > 0 { "," } else { "" },
                f.word,
                num(f.explains, 4),
                f.object.map_or("null".into(), |o| o.to_string()),
                json_string(&f.text)
            );
        }
        out.push_str("],\n    \"regions\": [");
        for (k, r) in c.analysis.regions.iter().enumerate() {
            let _ = write!(
                out,
                "{}\n      {{\"kind\": \"{}\", \"index\": {}, \"name\": {}, \"pixels\": {}, \"error_share\": {}, \
                 \"area_share\": {}, \"psnr_inside\": {}, \"psnr_outside\": {}}}",
                if k > 0 { "," } else { "" },
                r.kind.word(),
                r.kind.index().map_or("null".into(), |i| i.to_string()),
                json_string(&r.name),
                r.pixels,
                num(r.error_share, 5),
                num(r.area_share, 5),
                num(r.psnr_inside, 3),
                num(r.psnr_outside, 3)
            );
        }
        let _ = write!(out, "],\n    \"error\": {}}}", opt_text(c.error.clone()));
        out.push_str(if i + 1 < checks.len() { ",\n" } else { "\n" });
    }
    out.push_str("]}\n");
    out
}

/// A PSNR in dB with one decimal, or `identical`.
pub fn db(v: f64) -> String {
    if v.is_finite() { format!("{v:.1} dB") } else { "identical".into() }
}

/// The lines on how their image scores: against the reference (or that there is none), against
/// glint, glint against the reference, and the render times when theirs is known.
pub fn score_lines(c: &ImageCheck) -> Vec<String> {
    let score = |s: Scores| format!("PSNR {}, FLIP {:.4}", db(s.psnr), s.flip);
    let mut lines = Vec::new();
    lines.push(match c.vs_reference {
        Some(s) => format!("theirs vs reference: {}", score(s)),
        None => "no reference image: the findings compare with glint's render".into(),
    });
    if let Some(s) = c.vs_glint {
        lines.push(format!("theirs vs glint:     {}", score(s)));
    }
    if let Some(s) = c.glint_vs_reference {
        lines.push(format!("glint vs reference:  {}", score(s)));
    }
    if let Some(t) = c.their_render_s {
        lines.push(format!(
            "render time:         glint {:.3} s, theirs {}",
            c.render_s,
            crate::report::their_times::versus(t, Some(c.render_s))
        ));
    }
    lines
}

/// The regions worth a line (score above 0.02), at most six, highest score first.
pub fn worst_regions(c: &ImageCheck) -> Vec<&Region> {
    c.analysis.regions.iter().filter(|r| r.score() > 0.02).take(6).collect()
}

/// The console text of one image: its scores, findings (numbered) and worst regions.
pub fn to_text(c: &ImageCheck) -> String {
    let mut out = format!("{} ({})\n", c.image_name, c.scene.display());
    if let Some(e) = &c.error {
        let _ = writeln!(out, "  error: {e}");
        return out;
    }
    for line in score_lines(c) {
        let _ = writeln!(out, "  {line}");
    }
    if c.analysis.findings.is_empty() {
        let _ = writeln!(out, "  {NO_FINDING}");
    }
    for (i, f) in c.analysis.findings.iter().enumerate() {
        let _ = writeln!(out, "  {}. [{} {:.0}%] {}", i + 1, f.word, 100.0 * f.explains, f.text);
    }
    let worst = worst_regions(c);
    if !worst.is_empty() {
        let _ = writeln!(out, "  {:<58} {:>7} {:>7} {:>10} {:>10}", "region", "error", "pixels", "inside", "elsewhere");
        for r in worst {
            let name: String = r.name.chars().take(58).collect();
            let _ = writeln!(
                out,
                "  {name:<58} {:>6.1}% {:>6.1}% {:>10} {:>10}",
                100.0 * r.error_share,
                100.0 * r.area_share,
                db(r.psnr_inside),
                db(r.psnr_outside)
            );
        }
    }
    out
}

/// What an image without findings says.
pub const NO_FINDING: &str = "no finding: the images agree, or differ evenly everywhere";
