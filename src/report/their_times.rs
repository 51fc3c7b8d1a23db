//! A student's render times (`--their-times FILE`), to show beside glint's: a CSV file of
//! `scene,seconds` lines, with an optional header line.
//!
//! A scene is a file name (`simple.json`: every scene of that name) or a path with `/`
//! (`hw1/inputs/simple.json`: the scenes whose paths end with those components, e.g. the path
//! relative to the scenes root); a path wins over a bare name. A field may be quoted (`"a,b.json"`,
//! quotes doubled inside); the seconds are the last field, so a scene name may hold a comma. Blank
//! lines and lines starting with `#` are skipped. A line that is not `scene,seconds` with a
//! finite number of seconds, 0 or more, is left out with a warning naming `FILE:LINE`; for a
//! scene given twice the later line counts, with a warning.

use crate::error::{Error, Result};
use std::collections::HashMap;
use std::path::{Component, Path};

/// Render seconds by scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TheirTimes {
    by_name: HashMap<String, f64>,
    /// Path components, in order, and the seconds.
    by_path: Vec<(Vec<String>, f64)>,
}

/// `s` without surrounding quotes (inner doubled quotes made single), trimmed.
fn unquote(s: &str) -> String {
    let s = s.trim();
    match s.strip_prefix('"').and_then(|t| t.strip_suffix('"')) {
        Some(inner) => inner.replace("\"\"", "\""),
        None => s.to_string(),
    }
}

fn components(p: &Path) -> Vec<String> {
    p.components()
        .filter_map(|c| match c {
            Component::Normal(n) => Some(n.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect()
}

impl TheirTimes {
    /// Reads the file at `path`; the warnings name its lines.
    pub fn read(path: &Path) -> Result<(TheirTimes, Vec<String>)> {
        let text = std::fs::read_to_string(path).map_err(|cause| Error::Io { path: path.to_path_buf(), cause })?;
        Ok(TheirTimes::parse(&text, &path.display().to_string()))
    }

    /// Parses CSV `text`; `source` names the file in the warnings (`source:LINE: ...`).
    pub fn parse(text: &str, source: &str) -> (TheirTimes, Vec<String>) {
        let mut times = TheirTimes::default();
        let mut warnings = Vec::new();
        let mut seen = HashMap::new();
        for (i, line) in text.lines().enumerate() {
            let n = i + 1;
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let Some((scene, seconds)) = line.rsplit_once(',') else {
                warnings.push(format!("{source}:{n}: expected \"scene,seconds\", found \"{line}\"; line skipped"));
                continue;
            };
            let (scene, seconds) = (unquote(scene), unquote(seconds));
            let value = seconds.parse::<f64>().ok().filter(|v| v.is_finite() && *v >= 0.0);
            let Some(value) = value else {
                // A first line whose seconds are not a number is the header.
                if n > 1 || seconds.parse::<f64>().is_ok() {
                    warnings.push(format!(
                        "{source}:{n}: \"{seconds}\" is not a number of seconds (0 or more); line skipped"
                    ));
                }
                continue;
            };
            if scene.is_empty() {
                warnings.push(format!("{source}:{n}: no scene before the comma; line skipped"));
                continue;
            }
            if let Some(first) = seen.insert(scene.clone(), n) {
                warnings.push(format!("{source}:{n}: {scene} was given on line {first} too; this line counts"));
            }
            if scene.contains(['/', '\\']) {
                let key = components(Path::new(&scene.replace('\\', "/")));
                times.by_path.retain(|(k, _)| *k != key);
                times.by_path.push((key, value));
            } else {
                times.by_name.insert(scene, value);
            }
        }
        (times, warnings)
    }

    /// The seconds given for `scene`: by the longest path whose components end its path, else by
    /// its file name.
    pub fn lookup(&self, scene: &Path) -> Option<f64> {
        let parts = components(scene);
        let by_path = (self.by_path.iter())
            .filter(|(k, _)| !k.is_empty() && parts.ends_with(k))
            .max_by_key(|(k, _)| k.len())
            .map(|&(_, v)| v);
        by_path.or_else(|| self.by_name.get(parts.last()?).copied())
    }

    /// Whether no line gave a time.
    pub fn is_empty(&self) -> bool {
        self.by_name.is_empty() && self.by_path.is_empty()
    }
}

/// `theirs` against glint's `ours` in words: `4.20 s (12.5x glint's)`.
pub fn versus(theirs: f64, ours: Option<f64>) -> String {
    match ours.filter(|o| *o > 0.0) {
        Some(o) => format!("{theirs:.3} s ({:.1}x glint's)", theirs / o),
        None => format!("{theirs:.3} s"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_paths_header_and_bad_lines() {
        let text = "scene,seconds\nsimple.json,1.5\nhw2/inputs/simple.json, 7\n\"a,b.json\",2\n\
                    broken line\nx.json,-1\nx.json,soon\n,3\n# comment\n\nsimple.json,2.5\n";
        let (t, w) = TheirTimes::parse(text, "times.csv");
        assert_eq!(t.lookup(Path::new("/c/scenes/hw1/inputs/simple.json")), Some(2.5));
        assert_eq!(t.lookup(Path::new("../scenes/hw2/inputs/simple.json")), Some(7.0));
        assert_eq!(t.lookup(Path::new("a,b.json")), Some(2.0));
        assert_eq!(t.lookup(Path::new("x.json")), None);
        assert_eq!(w.len(), 5, "{w:#?}");
        assert!(w[0].starts_with("times.csv:5: expected \"scene,seconds\""), "{}", w[0]);
        assert!(w[1].starts_with("times.csv:6: \"-1\" is not a number"), "{}", w[1]);
        assert!(w[2].starts_with("times.csv:7: \"soon\""), "{}", w[2]);
        assert!(w[3].starts_with("times.csv:8: no scene"), "{}", w[3]);
        assert!(w[4].starts_with("times.csv:11: simple.json was given on line 2 too"), "{}", w[4]);
    }

    #[test]
    fn a_first_line_of_numbers_is_data() {
        let (t, w) = TheirTimes::parse("a.json,1\n", "t.csv");
        assert_eq!((t.lookup(Path::new("a.json")), w.len()), (Some(1.0), 0));
        let (t, w) = TheirTimes::parse("a.json,soon\n", "t.csv");
        assert!(t.is_empty() && w.is_empty(), "a header: {w:?}");
        assert_eq!(versus(4.2, Some(0.336)), "4.200 s (12.5x glint's)");
        assert_eq!(versus(4.2, None), "4.200 s");
    }
}
