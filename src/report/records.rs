//! One record per rendered image (`glint render --report FILE`): scene, camera image name,
//! resolution, samples per pixel, parse / build / render seconds, rays traced, Mrays/s and the
//! process's peak memory so far; a scene that failed gets a record with its `error`.
//!
//! Written as JSON (an array of objects, one per image; missing values are `null`) or CSV (a
//! header line, then one row per image; missing values are empty; fields with commas, quotes or
//! line breaks are quoted, quotes doubled), chosen by the file's extension:
//!
//! ```json
//! [
//!   {"scene": "hw1/inputs/bunny.json", "image": "bunny.png", "output": "out/bunny.png",
//!    "width": 512, "height": 512, "spp": 1, "parse_s": 0.001, "build_s": 0.004,
//!    "render_s": 0.025, "rays": 302512, "mrays_per_s": 12.1, "peak_memory_mib": 41.2, "error": null}
//! ]
//! ```

use super::atomic::write_atomic;
use crate::error::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Seconds spent on each stage of one image (parse and build are per scene, shared by its cameras).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timings {
    pub parse_s: f64,
    pub build_s: f64,
    pub render_s: f64,
}

/// What was measured while rendering one image.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measured {
    pub width: u32,
    pub height: u32,
    /// The camera's samples per pixel.
    pub spp: u32,
    pub timings: Timings,
    /// Rays traced, all kinds (`RayStats::total`).
    pub rays: u64,
}

impl Measured {
    /// Millions of rays per second of render time.
    pub fn mrays_per_s(&self) -> f64 {
        self.rays as f64 / self.timings.render_s.max(1e-9) / 1e6
    }
}

/// One image of a batch, or one scene that failed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImageRecord {
    pub scene: PathBuf,
    /// The camera's `ImageName` (`None` when the scene failed before its cameras were known).
    pub image: Option<String>,
    /// The file written.
    pub output: Option<PathBuf>,
    pub measured: Option<Measured>,
    /// Peak resident memory of the process when the record was made ([`peak_memory_mib`]).
    pub peak_memory_mib: Option<f64>,
    pub error: Option<String>,
}

impl ImageRecord {
    /// A rendered image; the peak memory is read now.
    pub fn rendered(scene: &Path, image: &str, output: &Path, measured: Measured) -> ImageRecord {
        ImageRecord {
            scene: scene.to_path_buf(),
            image: Some(image.to_string()),
            output: Some(output.to_path_buf()),
            measured: Some(measured),
            peak_memory_mib: peak_memory_mib(),
            error: None,
        }
    }

    /// A scene (or one of its images, when `image` is known) that could not be rendered or written.
    pub fn failed(scene: &Path, image: Option<&str>, error: impl Into<String>) -> ImageRecord {
        ImageRecord {
            scene: scene.to_path_buf(),
            image: image.map(str::to_string),
            peak_memory_mib: peak_memory_mib(),
            error: Some(error.into()),
            ..Default::default()
        }
    }
}

/// The process's peak resident set size in MiB (`VmHWM` of `/proc/self/status`; Linux only,
/// `None` elsewhere). It never goes down, so in a batch it is the peak up to that image.
pub fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    parse_vm_hwm(&status)
}

fn parse_vm_hwm(status: &str) -> Option<f64> {
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let mut words = line.split_whitespace().skip(1);
    let value: f64 = words.next()?.parse().ok()?;
    match words.next() {
        Some("kB") | None => Some(value / 1024.0),
        _ => None,
    }
}

/// The file formats of [`write_records`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordFormat {
    Json,
    Csv,
}

impl RecordFormat {
    /// By extension (`.json` or `.csv`, any case); `None` for anything else, so a command line
    /// can refuse a bad name before it renders anything.
    pub fn from_path(path: &Path) -> Option<RecordFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "json" => Some(RecordFormat::Json),
            "csv" => Some(RecordFormat::Csv),
            _ => None,
        }
    }
}

/// Writes `records` to `path` atomically, in the format its extension names.
pub fn write_records(path: &Path, records: &[ImageRecord]) -> Result<()> {
    let text = match RecordFormat::from_path(path) {
        Some(RecordFormat::Json) => to_json(records),
        Some(RecordFormat::Csv) => to_csv(records),
        None => {
            let why = "unknown report format: the file name must end in .json or .csv";
            let cause = std::io::Error::new(std::io::ErrorKind::InvalidInput, why);
            return Err(Error::Io { path: path.to_path_buf(), cause });
        }
    };
    write_atomic(path, text.as_bytes()).map_err(|cause| Error::Io { path: path.to_path_buf(), cause })
}

/// A value of one column.
enum Value {
    Text(String),
    Int(u64),
    /// A number shown with this many decimals.
    Real(f64, usize),
    Null,
}

const COLUMNS: [&str; 13] = [
    "scene",
    "image",
    "output",
    "width",
    "height",
    "spp",
    "parse_s",
    "build_s",
    "render_s",
    "rays",
    "mrays_per_s",
    "peak_memory_mib",
    "error",
];

fn values(r: &ImageRecord) -> [Value; 13] {
    let text = |s: Option<String>| s.map_or(Value::Null, Value::Text);
    let m = r.measured.as_ref();
    let int = |f: fn(&Measured) -> u64| m.map_or(Value::Null, |m| Value::Int(f(m)));
    let real = |f: fn(&Measured) -> f64, places| m.map_or(Value::Null, |m| Value::Real(f(m), places));
    [
        Value::Text(r.scene.to_string_lossy().into_owned()),
        text(r.image.clone()),
        text(r.output.as_ref().map(|p| p.to_string_lossy().into_owned())),
        int(|m| m.width.into()),
        int(|m| m.height.into()),
        int(|m| m.spp.into()),
        real(|m| m.timings.parse_s, 6),
        real(|m| m.timings.build_s, 6),
        real(|m| m.timings.render_s, 6),
        int(|m| m.rays),
        real(Measured::mrays_per_s, 3),
        r.peak_memory_mib.map_or(Value::Null, |v| Value::Real(v, 1)),
        text(r.error.clone()),
    ]
}

/// `s` as a JSON string literal ([`crate::scene::json::write_string`]).
pub fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    crate::scene::json::write_string(s, &mut out);
    out
}

/// The records as a JSON array, one object per line.
pub fn to_json(records: &[ImageRecord]) -> String {
    let mut out = String::from("[\n");
    for (i, r) in records.iter().enumerate() {
        out.push_str("  {");
        for (k, (name, v)) in COLUMNS.iter().zip(values(r)).enumerate() {
            let v = match v {
                Value::Text(s) => json_string(&s),
                Value::Int(n) => n.to_string(),
                Value::Real(x, places) if x.is_finite() => format!("{x:.places$}"),
                Value::Real(..) | Value::Null => "null".to_string(),
            };
            let sep = if k == 0 { "" } else { ", " };
            let _ = write!(out, "{sep}\"{name}\": {v}");
        }
        out.push_str(if i + 1 == records.len() { "}\n" } else { "},\n" });
    }
    out.push_str("]\n");
    out
}

/// One CSV field, quoted when it holds a comma, a quote or a line break (quotes doubled), or
/// starts or ends with a space.
pub fn csv_field(s: &str) -> String {
    let needs = s.contains([',', '"', '\n', '\r']) || s.starts_with(' ') || s.ends_with(' ');
    if needs { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// The records as CSV: a header line, then one line per record.
pub fn to_csv(records: &[ImageRecord]) -> String {
    let mut out = COLUMNS.join(",");
    out.push('\n');
    for r in records {
        let fields: Vec<String> = values(r)
            .into_iter()
            .map(|v| match v {
                Value::Text(s) => csv_field(&s),
                Value::Int(n) => n.to_string(),
                Value::Real(x, places) if x.is_finite() => format!("{x:.places$}"),
                Value::Real(..) | Value::Null => String::new(),
            })
            .collect();
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vm_hwm_in_kib() {
        assert_eq!(parse_vm_hwm("Name:\tx\nVmHWM:\t  2048 kB\nVmRSS: 1 kB\n"), Some(2.0));
        assert_eq!(parse_vm_hwm("VmRSS: 1 kB\n"), None);
        assert_eq!(parse_vm_hwm("VmHWM: lots kB\n"), None);
        if cfg!(target_os = "linux") {
            assert!(peak_memory_mib().is_some_and(|m| m > 0.0));
        }
    }

    #[test]
    fn json_escapes() {
        assert_eq!(json_string("a\"b\\c\nd\u{1}é"), "\"a\\\"b\\\\c\\nd\\u0001é\"");
    }

    #[test]
    fn csv_quotes_only_when_needed() {
        assert_eq!(csv_field("plain.png"), "plain.png");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_field("two\nlines"), "\"two\nlines\"");
        assert_eq!(csv_field(" padded"), "\" padded\"");
    }

    #[test]
    fn formats_by_extension() {
        assert_eq!(RecordFormat::from_path(Path::new("r.JSON")), Some(RecordFormat::Json));
        assert_eq!(RecordFormat::from_path(Path::new("dir.json/r.csv")), Some(RecordFormat::Csv));
        assert_eq!(RecordFormat::from_path(Path::new("r.txt")), None);
        assert_eq!(RecordFormat::from_path(Path::new("r")), None);
        let err = write_records(Path::new("r.txt"), &[]).unwrap_err();
        assert!(err.to_string().starts_with("r.txt: unknown report format"), "{err}");
    }

    #[test]
    fn mrays_per_second() {
        let m = Measured {
            rays: 3_000_000,
            timings: Timings { render_s: 1.5, ..Default::default() },
            ..Default::default()
        };
        assert!((m.mrays_per_s() - 2.0).abs() < 1e-12);
        // No division by zero.
        assert!(Measured::default().mrays_per_s().is_finite());
    }
}
