//! The terminal side of a render run: progress bars on stderr, result lines on stdout, warnings
//! and errors printed above the bars.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;

/// At most this many errors, and as many warnings, are printed per scene.
pub const MAX_SHOWN: usize = 50;

/// The terminal side of a render run: an overall bar over the scenes, a bar per image, and
/// messages printed above them.
pub struct Ui {
    pub multi: MultiProgress,
    overall: ProgressBar,
    quiet: bool,
}

impl Ui {
    pub fn new(quiet: bool, scenes: usize) -> Ui {
        let target = if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        let multi = MultiProgress::with_draw_target(target);
        let overall = if scenes > 1 { multi.add(ProgressBar::new(scenes as u64)) } else { ProgressBar::hidden() };
        overall.set_style(
            ProgressStyle::with_template("scenes {pos}/{len} [{bar:30}] {elapsed_precise} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        Ui { multi, overall, quiet }
    }

    pub fn image_bar(&self, name: &str, pixels: u64) -> ProgressBar {
        let bar = self.multi.add(ProgressBar::new(pixels));
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:30}] {percent:>3}% {elapsed_precise} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(name.to_string());
        bar
    }

    /// A warning or error line on stderr, above the bars.
    pub fn println(&self, line: &str) {
        self.multi.suspend(|| eprintln!("{line}"));
    }

    /// A result line on stdout, above the bars (a closed stdout is not an error).
    pub fn result(&self, line: &str) {
        if !self.quiet {
            self.multi.suspend(|| {
                let _ = writeln!(std::io::stdout(), "{line}");
            });
        }
    }

    /// Lines prefixed with `kind: `, at most [`MAX_SHOWN`] of them.
    pub fn report(&self, kind: &str, lines: &[String]) {
        for l in lines.iter().take(MAX_SHOWN) {
            self.println(&format!("{kind}: {l}"));
        }
        if lines.len() > MAX_SHOWN {
            self.println(&format!("{kind}: ... and {} more {kind}s", lines.len() - MAX_SHOWN));
        }
    }

    pub fn errors(&self, lines: &[String]) {
        self.report("error", lines);
    }

    /// Warnings already written as lines.
    pub fn warning_lines(&self, lines: &[String]) {
        self.report("warning", lines);
    }

    pub fn warnings(&self, warnings: &[glint::Diagnostic]) {
        self.report("warning", &warnings.iter().map(ToString::to_string).collect::<Vec<_>>());
    }

    pub fn scene_done(&self) {
        self.overall.inc(1);
    }

    pub fn finish(&self) {
        self.overall.finish_and_clear();
    }
}
