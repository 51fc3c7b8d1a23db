//! `glint check --html OUT.html`: one self-contained page in the report's look (its style;
//! images as `data:` URIs, nothing fetched) with a `glint check` section: per image checked, in
//! the order checked, its scores, the findings numbered and sorted as the console shows them,
//! the worst regions, and theirs | reference | glint | FLIP map side by side.

use super::output::{NO_FINDING, db, score_lines, worst_regions};
use super::run::{Against, ImageCheck};
use crate::error::{Error, Result};
use crate::image::RgbImage;
use crate::report::html::{STYLE, escape};
use crate::report::thumbnail::data_uri;
use std::fmt::Write as _;
use std::path::Path;

const CHECK_STYLE: &str = r#"
.check h3 { margin: 1.2em 0 .2em; font-size: 1.15em; }
.check .scores { white-space: pre; font-family: ui-monospace, monospace; font-size: .9em; margin: .2em 0; }
.check ol.findings li { margin: .15em 0; }
.check .kind { font-family: ui-monospace, monospace; color: #555; }
.check table.views td { border: none; padding: 0 6px 0 0; }
.check table.regions { margin: .4em 0; }
"#;

fn image_cell(img: Option<&RgbImage>, class: &str, caption: &str) -> String {
    match img.map(data_uri) {
        Some(Ok(uri)) => format!(
            "<td><img class=\"{class}\" src=\"{uri}\" alt=\"{caption}\"><div class=\"cap\">{caption}</div></td>"
        ),
        Some(Err(e)) => format!("<td><div class=\"note\">{}: {}</div></td>", caption, escape(&e.to_string())),
        None => format!("<td><div class=\"note\">no {caption}</div></td>"),
    }
}

fn image_html(c: &ImageCheck, scene_label: &str) -> String {
    let mut h = format!(
        "<div class=\"image-check\">\n<h3><span class=\"name\">{}</span> <span class=\"scene\">{}</span></h3>\n",
        escape(&c.image_name),
        escape(scene_label)
    );
    if let Some(e) = &c.error {
        let _ = writeln!(h, "<p class=\"error\">{}</p>\n</div>", escape(e));
        return h;
    }
    let lines: Vec<String> = score_lines(c).iter().map(|l| escape(l)).collect();
    let _ = writeln!(h, "<div class=\"scores\">{}</div>", lines.join("\n"));
    if c.analysis.findings.is_empty() {
        let _ = writeln!(h, "<p class=\"findings\">{NO_FINDING}</p>");
    } else {
        h.push_str("<ol class=\"findings\">\n");
        for f in &c.analysis.findings {
            let _ = writeln!(
                h,
                "<li><span class=\"kind\">[{} {:.0}%]</span> {}</li>",
                f.word,
                100.0 * f.explains,
                escape(&f.text)
            );
        }
        h.push_str("</ol>\n");
    }
    let worst = worst_regions(c);
    if !worst.is_empty() {
        h.push_str(
            "<table class=\"regions\"><thead><tr><th>region</th><th>error</th><th>pixels</th><th>inside</th>\
             <th>elsewhere</th></tr></thead><tbody>\n",
        );
        for r in worst {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td class=\"num\">{:.1}%</td><td class=\"num\">{:.1}%</td><td class=\"num\">{}</td>\
                 <td class=\"num\">{}</td></tr>",
                escape(&r.name),
                100.0 * r.error_share,
                100.0 * r.area_share,
                db(r.psnr_inside),
                db(r.psnr_outside)
            );
        }
        h.push_str("</tbody></table>\n");
    }
    if let Some(v) = &c.views {
        let against = match c.against {
            Against::Reference => "FLIP: theirs vs reference",
            Against::Glint => "FLIP: theirs vs glint",
        };
        h.push_str("<table class=\"views\"><tr>");
        h += &image_cell(Some(&v.theirs), "theirs", "theirs");
        h += &image_cell(v.reference.as_ref(), "ref", "reference");
        h += &image_cell(Some(&v.glint), "glint", "glint");
        h += &image_cell(v.flip_map.as_ref(), "flip", against);
        h.push_str("</tr></table>\n");
    }
    h.push_str("</div>\n");
    h
}

/// The page of `checks`; `scene_label` shortens a scene path.
pub fn page(title: &str, checks: &[ImageCheck], scene_label: &dyn Fn(&Path) -> String) -> String {
    let title = escape(title);
    let mut h = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n\
         <style>{STYLE}{CHECK_STYLE}</style>\n</head>\n<body>\n<h1>{title}</h1>\n"
    );
    let failed = checks.iter().filter(|c| c.error.is_some()).count();
    let with = checks.iter().filter(|c| c.error.is_none() && !c.analysis.findings.is_empty()).count();
    let _ = writeln!(
        h,
        "<section class=\"check\" id=\"check\">\n<h2>glint check</h2>\n<p class=\"summary\">{} image(s) checked: \
         {with} with findings, {failed} could not be checked</p>",
        checks.len()
    );
    h.push_str(
        "<p class=\"help\">Findings explain the difference of their image from the reference (or from glint's \
         render where there is none), most first; a region's percentage is its share of the error less its share \
         of the pixels. FLIP maps: black = no visible difference, yellow = the most.</p>\n",
    );
    for c in checks {
        h += &image_html(c, &scene_label(&c.scene));
    }
    h.push_str("</section>\n</body>\n</html>\n");
    h
}

/// Writes the page of `checks` to `out` (atomically, creating its folder); scene paths are shown
/// relative to `scenes_root` (or the root inferred from the course layout) when under it.
pub fn write_page(out: &Path, checks: &[ImageCheck], scenes_root: Option<&Path>) -> Result<()> {
    let root = scenes_root.and_then(|r| std::fs::canonicalize(r).ok());
    let label = |scene: &Path| crate::report::scene_label(scene, root.as_deref());
    let page = page("glint check", checks, &label);
    let io_err = |cause| Error::Io { path: out.to_path_buf(), cause };
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err)?;
    }
    crate::report::atomic::write_atomic(out, page.as_bytes()).map_err(io_err)
}
