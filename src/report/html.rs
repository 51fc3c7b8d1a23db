//! The report page: one self-contained HTML file (images as `data:` URIs, inline CSS and a few
//! lines of plain JavaScript; nothing is fetched). A summary line, then a table with one row per
//! image: ours | reference | difference map | FLIP map, PSNR, FLIP, share of differing pixels,
//! times (and the student's, with `--their-times`), features.
//! Clicking a column header sorts by it (the page opens sorted worst PSNR first); clicking our
//! image flips it with the reference in place. The script's last statement appends `: ok` to the
//! page title, so a headless browser can tell that it ran without an error.

use super::row::{Outcome, Row, THRESHOLD};
use super::summary::{Summary, db};
use super::their_times::{TheirTimes, versus};
use std::fmt::Write as _;

/// Text made safe for HTML content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The report's look, shared with `glint check --html`'s page.
pub const STYLE: &str = r#"
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; background: #fafafa; }
h1 { font-size: 1.4em; margin: 0 0 .3em; }
.summary { font-size: 1.1em; font-weight: 600; }
.help { color: #666; }
table { border-collapse: collapse; }
th, td { border: 1px solid #ccc; padding: 4px 6px; vertical-align: top; text-align: left; }
th { background: #eee; position: sticky; top: 0; }
th.sortable { cursor: pointer; user-select: none; }
th[data-dir="asc"]::after { content: " \25B2"; }
th[data-dir="desc"]::after { content: " \25BC"; }
td.num { text-align: right; white-space: nowrap; font-variant-numeric: tabular-nums; }
img { display: block; max-width: 240px; max-height: 240px; }
td:first-child { min-width: 9em; max-width: 13em; }
img.ours { cursor: pointer; }
.cap { color: #666; font-size: .85em; }
.name { font-weight: 600; overflow-wrap: anywhere; }
.scene, .size, .note { color: #666; font-size: .85em; word-break: break-all; }
.error { color: #b00; font-weight: 600; white-space: pre-wrap; max-width: 240px; }
.bad td.psnr { background: #fdd; }
.warn td.psnr { background: #ffd; }
.good td.psnr { background: #dfd; }
td.features { font-size: .85em; max-width: 11em; }
"#;

const SCRIPT: &str = r#"
(function () {
  const table = document.getElementById('report');
  const body = table.tBodies[0];
  const heads = Array.from(table.tHead.rows[0].cells);
  function key(row, col) {
    const cell = row.cells[col];
    return cell.dataset.v !== undefined ? cell.dataset.v : cell.textContent.trim();
  }
  heads.forEach(function (th, col) {
    if (!th.classList.contains('sortable')) return;
    th.addEventListener('click', function () {
      const dir = th.dataset.dir === 'asc' ? 'desc' : 'asc';
      heads.forEach(function (h) { delete h.dataset.dir; });
      th.dataset.dir = dir;
      const numeric = th.dataset.type === 'num';
      const rows = Array.from(body.rows);
      rows.sort(function (a, b) {
        const x = key(a, col), y = key(b, col);
        const c = numeric ? parseFloat(x) - parseFloat(y) : x.localeCompare(y);
        return dir === 'asc' ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
  document.querySelectorAll('img.ours').forEach(function (img) {
    img.addEventListener('click', function () {
      const ref = img.closest('tr').querySelector('img.ref');
      if (!ref) return;
      const cap = img.parentElement.querySelector('.cap');
      if (img.dataset.flipped) {
        img.src = img.dataset.ours;
        delete img.dataset.flipped;
        cap.textContent = 'ours (click: reference)';
      } else {
        img.dataset.ours = img.src;
        img.src = ref.src;
        img.dataset.flipped = '1';
        cap.textContent = 'reference (click: ours)';
      }
    });
  });
  // file:///.../report.html#selftest: sort by image name, flip the first flippable image, and
  // say what came out in the body's data-selftest (for the browser test).
  if (location.hash === '#selftest') {
    heads[0].click();
    const flip = document.querySelector('img.ours');
    if (flip) flip.click();
    const names = Array.from(body.rows).map(function (r) { return key(r, 0); });
    const ref = flip ? flip.closest('tr').querySelector('img.ref') : null;
    document.body.dataset.selftest = 'order=' + names.join(',') + ' flipped=' + (flip && ref && flip.src === ref.src);
  }
  document.title += ': ok';
})();
"#;

/// Sort value of the PSNR column: failures lowest, rows without reference highest.
fn psnr_sort_value(row: &Row) -> String {
    match row.outcome {
        Outcome::Failed(_) => "-1".to_string(),
        Outcome::Compared { psnr_db, .. } if psnr_db.is_finite() => format!("{psnr_db:.4}"),
        Outcome::Compared { .. } => "1e9".to_string(),
        Outcome::NoReference => "1e12".to_string(),
    }
}

fn image_cell(uri: &Option<String>, class: &str, alt: &str, caption: &str) -> String {
    match uri {
        Some(uri) => {
            format!("<td><img class=\"{class}\" src=\"{uri}\" alt=\"{alt}\"><div class=\"cap\">{caption}</div></td>")
        }
        None => "<td></td>".to_string(),
    }
}

fn row_html(row: &Row, scene_label: &str, their: Option<&TheirTimes>) -> String {
    let e = &row.entry;
    let class = match row.outcome {
        Outcome::Failed(_) => "bad",
        Outcome::Compared { psnr_db, .. } if psnr_db < 35.0 => "bad",
        Outcome::Compared { psnr_db, .. } if psnr_db < 45.0 => "warn",
        Outcome::Compared { .. } => "good",
        Outcome::NoReference => "",
    };
    let mut h = format!("<tr class=\"{class}\">");
    let _ = write!(
        h,
        "<td data-v=\"{}\"><div class=\"name\">{}</div><div class=\"scene\">{}</div>",
        escape(&e.image_name),
        escape(&e.image_name),
        escape(scene_label)
    );
    if let Some((w, ht)) = row.size {
        let _ = write!(h, "<div class=\"size\">{w} x {ht}</div>");
    }
    if let Some(note) = &row.note {
        let _ = write!(h, "<div class=\"note\">{}</div>", escape(note));
    }
    h.push_str("</td>");
    match &row.outcome {
        Outcome::Failed(why) if row.ours_uri.is_none() => {
            let _ = write!(h, "<td><div class=\"error\">{}</div></td>", escape(why));
        }
        _ => {
            let caption = if row.reference_uri.is_some() { "ours (click: reference)" } else { "ours" };
            h += &image_cell(&row.ours_uri, "ours", "our render", caption);
        }
    }
    h += &match (&row.reference_uri, &e.reference) {
        // A scene that failed before naming its image: no reference was looked for.
        (None, None) if matches!(row.outcome, Outcome::Failed(_)) && row.ours_uri.is_none() => {
            "<td><div class=\"error\">the scene failed: no image to look a reference up for</div></td>".to_string()
        }
        (None, None) => "<td><div class=\"note\">no reference found</div></td>".to_string(),
        _ => image_cell(&row.reference_uri, "ref", "reference", "reference"),
    };
    h += &match (&row.outcome, &row.diff_uri) {
        (Outcome::Failed(why), _) if row.ours_uri.is_some() => {
            format!("<td><div class=\"error\">{}</div></td>", escape(why))
        }
        (_, uri) => image_cell(uri, "diff", "difference map", "difference"),
    };
    h += &match &row.flip_uri {
        Some(_) => image_cell(&row.flip_uri, "flip", "FLIP error map", "FLIP"),
        None => "<td></td>".to_string(),
    };
    let (psnr, share) = match row.outcome {
        Outcome::Compared { psnr_db, differing_share, max_diff } => (
            format!("{} dB", db(psnr_db)),
            format!("{:.3}%<div class=\"cap\">max {max_diff}</div>", differing_share * 100.0),
        ),
        Outcome::NoReference => ("no reference".into(), "-".into()),
        Outcome::Failed(_) => ("failed".into(), "-".into()),
    };
    let share_v = match row.outcome {
        Outcome::Compared { differing_share, .. } => format!("{differing_share:.6}"),
        Outcome::Failed(_) => "2".into(),
        Outcome::NoReference => "-1".into(),
    };
    let _ = write!(h, "<td class=\"num psnr\" data-v=\"{}\">{psnr}</td>", psnr_sort_value(row));
    let _ = match row.flip {
        Some(f) => write!(h, "<td class=\"num\" data-v=\"{f:.6}\">{f:.4}</td>"),
        None => write!(h, "<td class=\"num\" data-v=\"-1\">-</td>"),
    };
    let _ = write!(h, "<td class=\"num\" data-v=\"{share_v}\">{share}</td>");
    match e.timings {
        Some(t) => {
            let _ = write!(
                h,
                "<td class=\"num\" data-v=\"{:.6}\">{:.3} s<div class=\"cap\">parse {:.3}<br>build {:.3}</div></td>",
                t.render_s, t.render_s, t.parse_s, t.build_s
            );
        }
        None => h.push_str("<td class=\"num\" data-v=\"-1\">-</td>"),
    }
    if let Some(their) = their {
        let _ = match their.lookup(&e.scene) {
            Some(t) => {
                let text = versus(t, e.timings.map(|t| t.render_s));
                write!(h, "<td class=\"num theirs\" data-v=\"{t:.6}\">{}</td>", escape(&text))
            }
            None => write!(h, "<td class=\"num theirs\" data-v=\"-1\">-</td>"),
        };
    }
    let features: Vec<String> = e.features.iter().map(|f| escape(f)).collect();
    let _ = writeln!(h, "<td class=\"features\">{}</td></tr>", features.join(", "));
    h
}

/// The whole page for `rows` (already in worst-first order); with `their`, a column of the
/// student's render times beside glint's.
pub fn page(
    title: &str,
    rows: &[Row],
    summary: &Summary,
    scene_label: &dyn Fn(&Row) -> String,
    their: Option<&TheirTimes>,
) -> String {
    let mut h = String::new();
    let title = escape(title);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n"
    );
    let _ = write!(h, "<h1>{title}</h1>\n<p class=\"summary\">{}</p>\n", escape(&summary.line()));
    let _ = writeln!(
        h,
        "<p class=\"help\">Click a column header to sort; click our image to flip it with the reference. \
         Difference maps: gray = equal, blue = {THRESHOLD} levels, green 16, yellow 32, red 64 or more \
         (shrunk thumbnails show each block's most different pixel). FLIP maps (NVIDIA's perceptual \
         difference): black = no visible difference, yellow = the most.</p>"
    );
    h.push_str("<table id=\"report\">\n<thead><tr>");
    for (name, class, kind, dir) in [
        ("Image", "sortable", "text", ""),
        ("Ours", "", "", ""),
        ("Reference", "", "", ""),
        ("Difference", "", "", ""),
        ("FLIP map", "", "", ""),
        ("PSNR", "sortable", "num", "asc"),
        ("FLIP", "sortable", "num", ""),
        ("Differing", "sortable", "num", ""),
        ("Render", "sortable", "num", ""),
        ("Theirs", "sortable", "num", ""),
        ("Features", "sortable", "text", ""),
    ] {
        if name == "Theirs" && their.is_none() {
            continue;
        }
        let dir = if dir.is_empty() { String::new() } else { format!(" data-dir=\"{dir}\"") };
        let _ = write!(h, "<th class=\"{class}\" data-type=\"{kind}\"{dir}>{name}</th>");
    }
    h.push_str("</tr></thead>\n<tbody>\n");
    for r in rows {
        h += &row_html(r, &scene_label(r), their);
    }
    let _ = write!(h, "</tbody>\n</table>\n<script>{SCRIPT}</script>\n</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup() {
        assert_eq!(escape("<a href=\"x\">&'</a>"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;");
    }
}
