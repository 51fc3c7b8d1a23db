//! What a report found, in numbers and as a text table (one line per image, worst first) for the
//! command line to print.

use super::row::{Outcome, Row, THRESHOLD};
use std::fmt::Write as _;

/// The outcome of [`super::build_report`].
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Images in the report.
    pub count: usize,
    /// Images compared with a reference.
    pub compared: usize,
    /// Images with no reference found.
    pub without_reference: usize,
    /// Images that failed (not rendered, unreadable, or a size different from the reference's).
    pub failed: usize,
    /// Median PSNR of the compared images (`inf` for identical ones counts as the highest).
    pub median_psnr: Option<f64>,
    /// Lowest PSNR, and the image that has it.
    pub min_psnr: Option<f64>,
    pub worst: Option<String>,
    /// One line per image, worst first, under a header line.
    pub table: String,
}

impl Summary {
    /// One line: `23 images: 23 compared, median PSNR 60.12 dB, worst 38.40 dB (cornellbox.png)`.
    pub fn line(&self) -> String {
        let mut s = format!("{} image(s): {} compared", self.count, self.compared);
        if let (Some(median), Some(min)) = (self.median_psnr, self.min_psnr) {
            let _ = write!(s, ", median PSNR {} dB, worst {} dB", db(median), db(min));
            if let Some(w) = &self.worst {
                let _ = write!(s, " ({w})");
            }
        }
        if self.without_reference > 0 {
            let _ = write!(s, ", {} without reference", self.without_reference);
        }
        if self.failed > 0 {
            let _ = write!(s, ", {} failed", self.failed);
        }
        s
    }
}

/// A PSNR with two decimals, `inf` when the images are identical.
pub fn db(v: f64) -> String {
    if v.is_finite() { format!("{v:.2}") } else { "inf".to_string() }
}

/// The median of `values` (sorted in place); the mean of the middle two for an even count.
pub fn median(values: &mut [f64]) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(values[n / 2]),
        _ => Some((values[n / 2 - 1] + values[n / 2]) / 2.0),
    }
}

/// Summarises `rows`, which are in report order (worst first); `scene_label` shortens a scene path.
pub fn summarise(rows: &[Row], scene_label: &dyn Fn(&Row) -> String) -> Summary {
    let mut psnrs: Vec<f64> = rows.iter().filter_map(Row::psnr).collect();
    let worst = rows.iter().filter(|r| r.psnr().is_some()).min_by(|a, b| a.order_key().1.total_cmp(&b.order_key().1));
    let count = |f: fn(&Outcome) -> bool| rows.iter().filter(|r| f(&r.outcome)).count();
    Summary {
        count: rows.len(),
        compared: psnrs.len(),
        without_reference: count(|o| matches!(o, Outcome::NoReference)),
        failed: count(|o| matches!(o, Outcome::Failed(_))),
        median_psnr: median(&mut psnrs),
        min_psnr: worst.and_then(Row::psnr),
        worst: worst.map(|r| r.entry.image_name.clone()),
        table: table(rows, scene_label),
    }
}

fn table(rows: &[Row], scene_label: &dyn Fn(&Row) -> String) -> String {
    let name_w = rows.iter().map(|r| r.entry.image_name.chars().count()).max().unwrap_or(0).max(5);
    let share_head = format!(">{THRESHOLD} lv %");
    let mut out = format!("{:<name_w$}  {:>8}  {share_head:>8}  {:>9}  scene\n", "image", "PSNR dB", "render s");
    for r in rows {
        let (psnr, share) = match &r.outcome {
            Outcome::Compared { psnr_db, differing_share, .. } => {
                (db(*psnr_db), format!("{:.3}", differing_share * 100.0))
            }
            Outcome::NoReference => ("no ref".to_string(), "-".to_string()),
            Outcome::Failed(_) => ("FAILED".to_string(), "-".to_string()),
        };
        let render = r.entry.timings.map_or("-".to_string(), |t| format!("{:.3}", t.render_s));
        let _ = write!(out, "{:<name_w$}  {psnr:>8}  {share:>8}  {render:>9}  {}", r.entry.image_name, scene_label(r));
        if let Outcome::Failed(why) = &r.outcome {
            let _ = write!(out, "  ({})", why.lines().next().unwrap_or(""));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians() {
        assert_eq!(median(&mut []), None);
        assert_eq!(median(&mut [3.0]), Some(3.0));
        assert_eq!(median(&mut [5.0, 1.0, 3.0]), Some(3.0));
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&mut [f64::INFINITY, 1.0, 2.0]), Some(2.0));
        assert_eq!(db(f64::INFINITY), "inf");
        assert_eq!(db(40.126), "40.13");
    }
}
