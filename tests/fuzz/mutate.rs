//! Mutations for the fuzz targets: a tiny deterministic RNG and the ways an input is corrupted.
//!
//! Byte-level mutations (flips, insertions, truncation, deletion and duplication of spans, splices
//! of another seed) apply to any file; text mutations understand just enough JSON and PLY to hit
//! the interesting places: numbers become huge, negative, NaN or `1e400`, ids and indices are
//! swapped, values change kind, keys vanish, nesting goes deep, header counts lie.

/// xorshift64*: small, fast, and the same sequence everywhere.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        // Mix the seed (splitmix64 step) so that nearby seeds give unrelated streams; never zero.
        let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        Rng((z ^ (z >> 31)) | 1)
    }

    pub fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.next() % n as u64) as usize }
    }

    pub fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }

    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Numbers that break naive readers.
const NASTY_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-1",
    "-3",
    "0.5",
    "1e400",
    "-1e400",
    "1e-400",
    "1e39",
    "-1e39",
    "1e308",
    "3.4e38",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "Infinity",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "-9223372036854775808",
    "18446744073709551616",
    "65536",
    "65537",
    "100000",
    "1e9",
    "",
    "x",
    "1 2",
    "0x10",
    "1.5.3",
];

/// Applies 1 to 4 random mutations; `other` is another seed to splice from.
pub fn mutate(rng: &mut Rng, input: &[u8], other: &[u8], text: bool) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let choice = if text { rng.below(15) } else { rng.below(8) };
        out = match choice {
            0 => flip_byte(rng, out),
            1 => insert_bytes(rng, out),
            2 => truncate(rng, out),
            3 => delete_span(rng, out),
            4 => duplicate_span(rng, out),
            5 => splice(rng, out, other),
            6 => replace_number(rng, out),
            7 => swap_number_tokens(rng, out),
            8 => replace_quoted_value(rng, out),
            9 => change_value_kind(rng, out),
            10 => drop_key(rng, out),
            11 => deep_nesting(rng, out),
            12 => duplicate_element(rng, out),
            13 => rename_key(rng, out),
            _ => replace_number(rng, out),
        };
    }
    out
}

fn span(rng: &mut Rng, len: usize) -> (usize, usize) {
    let a = rng.below(len + 1);
    let max = if rng.chance(80) { 16 } else { 4096 };
    let b = (a + rng.below(max) + 1).min(len);
    (a, b)
}

fn flip_byte(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    if !v.is_empty() {
        let i = rng.below(v.len());
        v[i] = match rng.below(3) {
            0 => v[i] ^ (1 << rng.below(8)),
            1 => rng.next() as u8,
            _ => *rng.pick(b"{}[]\",:0-9 \n\\\0\xff"),
        };
    }
    v
}

fn insert_bytes(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let at = rng.below(v.len() + 1);
    let bytes: Vec<u8> = match rng.below(3) {
        0 => (0..1 + rng.below(8)).map(|_| rng.next() as u8).collect(),
        1 => rng.pick(&["{", "}", "[", "]", "\"", ",", ":", "null", "\\u", "\u{feff}", "\r\n"]).as_bytes().to_vec(),
        _ => rng.pick(NASTY_NUMBERS).as_bytes().to_vec(),
    };
    v.splice(at..at, bytes);
    v
}

fn truncate(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    v.truncate(rng.below(v.len() + 1));
    v
}

fn delete_span(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let (a, b) = span(rng, v.len());
    v.drain(a..b);
    v
}

fn duplicate_span(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let (a, b) = span(rng, v.len());
    let copy = v[a..b].to_vec();
    let at = rng.below(v.len() + 1);
    v.splice(at..at, copy);
    v
}

fn splice(rng: &mut Rng, v: Vec<u8>, other: &[u8]) -> Vec<u8> {
    let cut = rng.below(v.len() + 1);
    let from = rng.below(other.len() + 1);
    let mut out = v[..cut].to_vec();
    out.extend_from_slice(&other[from..]);
    out
}

/// Byte ranges of number-like tokens (digits, sign, dot, exponent).
fn number_spans(v: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < v.len() {
        if v[i].is_ascii_digit() {
            let mut a = i;
            if a > 0 && v[a - 1] == b'-' {
                a -= 1;
            }
            while i < v.len() && (v[i].is_ascii_digit() || matches!(v[i], b'.' | b'e' | b'E' | b'-' | b'+')) {
                i += 1;
            }
            spans.push((a, i));
        } else {
            i += 1;
        }
    }
    spans
}

fn replace_number(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let spans = number_spans(&v);
    if spans.is_empty() {
        return v;
    }
    let (a, b) = *rng.pick(&spans);
    let with = match rng.below(3) {
        0 => rng.pick(NASTY_NUMBERS).to_string(),
        1 => format!("{}", rng.below(10)),
        _ => format!("{}", rng.next() as i64 >> rng.below(63)),
    };
    v.splice(a..b, with.into_bytes());
    v
}

/// Two numbers trade places (ids, indices and coordinates get each other's values).
fn swap_number_tokens(rng: &mut Rng, v: Vec<u8>) -> Vec<u8> {
    let spans = number_spans(&v);
    if spans.len() < 2 {
        return v;
    }
    let (mut x, mut y) = (*rng.pick(&spans), *rng.pick(&spans));
    if x.0 > y.0 {
        std::mem::swap(&mut x, &mut y);
    }
    if x == y || x.1 > y.0 {
        return v;
    }
    let mut out = v[..x.0].to_vec();
    out.extend_from_slice(&v[y.0..y.1]);
    out.extend_from_slice(&v[x.1..y.0]);
    out.extend_from_slice(&v[x.0..x.1]);
    out.extend_from_slice(&v[y.1..]);
    out
}

/// Byte ranges of the insides of double-quoted strings (naively: no escapes).
fn string_spans(v: &[u8]) -> Vec<(usize, usize)> {
    let quotes: Vec<usize> = v.iter().enumerate().filter(|(_, b)| **b == b'"').map(|(i, _)| i).collect();
    quotes.chunks_exact(2).map(|q| (q[0] + 1, q[1])).collect()
}

fn replace_quoted_value(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let spans = string_spans(&v);
    if spans.is_empty() {
        return v;
    }
    let (a, b) = *rng.pick(&spans);
    let with: String = match rng.below(5) {
        0 => rng.pick(NASTY_NUMBERS).to_string(),
        1 => "../../../../etc/passwd".into(),
        2 => "/dev/zero".into(),
        3 => rng
            .pick(&["lookAt", "mirror", "dielectric", "conductor", "smooth", "true", "t1 s1 r1 c1", "..", "a/b"])
            .to_string(),
        _ => String::from_utf8_lossy(&v[rng.below(v.len())..]).chars().take(rng.below(20)).collect(),
    };
    v.splice(a..b, with.replace('"', "").into_bytes());
    v
}

/// A quoted value becomes an object, a list, null, a number or an empty object.
fn change_value_kind(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let spans = string_spans(&v);
    if spans.is_empty() {
        return v;
    }
    let (a, b) = *rng.pick(&spans);
    let with =
        *rng.pick(&["null", "{}", "[]", "[\"1\", \"2\"]", "{\"_data\": \"1 2 3\"}", "{\"_data\": null}", "7", "true"]);
    v.splice(a - 1..b + 1, with.bytes());
    v
}

/// Removes a `"key": value` pair's key and value up to the next comma (roughly).
fn drop_key(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let spans = string_spans(&v);
    if spans.is_empty() {
        return v;
    }
    let (a, _) = *rng.pick(&spans);
    let end = v[a..].iter().position(|&c| c == b',').map_or(v.len(), |i| a + i + 1);
    v.drain(a - 1..end);
    v
}

fn rename_key(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let spans = string_spans(&v);
    if spans.is_empty() {
        return v;
    }
    let (a, b) = *rng.pick(&spans);
    let names = [
        "Scene",
        "Camera",
        "Cameras",
        "Objects",
        "Mesh",
        "MeshInstance",
        "_baseMeshId",
        "_id",
        "Material",
        "Faces",
        "_plyFile",
        "_data",
        "Transformations",
        "VertexData",
        "ImageResolution",
        "NumSamples",
        "Radius",
        "Center",
        "Gaze",
        "Up",
        "_resetTransform",
        "_vertexOffset",
        "Unknown",
    ];
    v.splice(a..b, rng.pick(&names).bytes());
    v
}

fn deep_nesting(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let depth = *rng.pick(&[10, 200, 255, 256, 257, 300, 5000, 100_000]);
    let (open, close) = if rng.chance(50) { ("[", "]") } else { ("{\"a\":", "}") };
    let at = rng.below(v.len() + 1);
    let mut nest = open.repeat(depth).into_bytes();
    nest.extend_from_slice(b"\"1\"");
    if rng.chance(80) {
        nest.extend(close.repeat(depth).bytes());
    }
    v.splice(at..at, nest);
    v
}

/// Copies a `{...}` element (balanced braces) right after itself: repeated ids, many elements.
fn duplicate_element(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    let opens: Vec<usize> = v.iter().enumerate().filter(|(_, b)| **b == b'{').map(|(i, _)| i).collect();
    if opens.is_empty() {
        return v;
    }
    let a = *rng.pick(&opens);
    let mut depth = 0;
    for i in a..v.len() {
        match v[i] {
            b'{' => depth += 1,
            b'}' => {
                depth -= 1;
                if depth == 0 {
                    let mut copy = b",".to_vec();
                    copy.extend_from_slice(&v[a..=i]);
                    v.splice(i + 1..i + 1, copy);
                    return v;
                }
            }
            _ => {}
        }
    }
    v
}

/// PLY-specific: a header count, type or format line lies.
pub fn mutate_ply_header(rng: &mut Rng, v: Vec<u8>) -> Vec<u8> {
    let Some(end) = v.windows(10).position(|w| w == b"end_header") else { return v };
    let header = String::from_utf8_lossy(&v[..end]).into_owned();
    let mut lines: Vec<String> = header.lines().map(String::from).collect();
    if lines.is_empty() {
        return v;
    }
    let i = rng.below(lines.len());
    let words: Vec<&str> = lines[i].split_whitespace().collect();
    lines[i] = match words.as_slice() {
        ["element", name, _] => {
            let n = *rng.pick(&["0", "1", "2", "1000", "4294967295", "18446744073709551615", "-1", "99999999999"]);
            format!("element {name} {n}")
        }
        ["property", "list", _, _, name] => {
            let t = *rng.pick(&["uchar", "char", "int", "uint", "float", "double", "short"]);
            let u = *rng.pick(&["uchar", "char", "int", "uint", "float", "double", "short"]);
            format!("property list {t} {u} {name}")
        }
        ["property", _, name] => format!("property {} {name}", rng.pick(&["float", "double", "uchar", "int", "list"])),
        ["format", ..] => {
            format!("format {} 1.0", rng.pick(&["ascii", "binary_little_endian", "binary_big_endian", "binary"]))
        }
        _ => lines[i].clone(),
    };
    let mut out = lines.join("\n").into_bytes();
    out.push(b'\n');
    out.extend_from_slice(&v[end..]);
    out
}

/// XML snippets that stress the XML reader: entities known and unknown, character references,
/// CDATA, comments, stray and unclosed tags, a DTD with an entity, a byte-order mark, CR LF.
const XML_SNIPPETS: &[&str] = &[
    "&amp;",
    "&bogus;",
    "&#0;",
    "&#x10FFFF;",
    "&#xD800;",
    "&",
    "<![CDATA[1 2 3]]>",
    "<![CDATA[",
    "<!-- c -->",
    "<!--",
    "<X>",
    "</X>",
    "<X/>",
    "<Scene>",
    "</Scene>",
    "<?pi x?>",
    "<!DOCTYPE S [<!ENTITY e \"eeeeeeeeee\">]>",
    "\u{feff}",
    "\r\n",
    " id=\"1\"",
    " id=\"1\" id=\"2\"",
    "<Material id=\"9\" type=\"mirror\"><MirrorReflectance>1 1 1</MirrorReflectance></Material>",
    "<Transparency>1 1 1</Transparency><RefractionIndex>1.5</RefractionIndex>",
    "<ZeroBasedIndexing>true</ZeroBasedIndexing>",
];

/// Applies 1 to 3 XML-aware mutations: a snippet inserted at a tag boundary, deep nesting of
/// elements, or an element copied after itself.
pub fn mutate_xml(rng: &mut Rng, mut v: Vec<u8>) -> Vec<u8> {
    for _ in 0..1 + rng.below(3) {
        let tags: Vec<usize> = v.iter().enumerate().filter(|(_, b)| **b == b'<').map(|(i, _)| i).collect();
        let at = if tags.is_empty() { rng.below(v.len() + 1) } else { *rng.pick(&tags) };
        match rng.below(4) {
            0 | 1 => {
                let s = *rng.pick(XML_SNIPPETS);
                v.splice(at..at, s.bytes());
            }
            2 => {
                let depth = *rng.pick(&[10, 255, 256, 257, 5000, 100_000]);
                let mut nest = "<a>".repeat(depth).into_bytes();
                if rng.chance(80) {
                    nest.extend("</a>".repeat(depth).bytes());
                }
                v.splice(at..at, nest);
            }
            _ => {
                // From this '<' to the matching '>' of the next closing tag: often one element.
                let rest = &v[at..];
                if let Some(close) = rest.windows(2).position(|w| w == b"</")
                    && let Some(end) = rest[close..].iter().position(|&b| b == b'>')
                {
                    let element = rest[..close + end + 1].to_vec();
                    let after = at + element.len();
                    v.splice(after..after, element);
                }
            }
        }
    }
    v
}
