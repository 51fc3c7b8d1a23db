//! Tests of the PLY reader: both body formats and byte orders, every accepted type, the errors
//! (with their positions), and the parallel binary pieces against reading in one piece.

use super::*;

const SQUARE: [[f32; 3]; 4] = [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]];

/// Little binary writer for test bodies.
struct Bin {
    big: bool,
    out: Vec<u8>,
}

impl Bin {
    fn new(header: &str, big: bool) -> Bin {
        let out = header.as_bytes().to_vec();
        Bin { big, out }
    }
    fn put<const N: usize>(&mut self, le: [u8; N], be: [u8; N]) -> &mut Bin {
        self.out.extend_from_slice(if self.big { &be } else { &le });
        self
    }
    fn f32(&mut self, v: f32) -> &mut Bin {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }
    fn f64(&mut self, v: f64) -> &mut Bin {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }
    fn i32(&mut self, v: i32) -> &mut Bin {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }
    fn u8(&mut self, v: u8) -> &mut Bin {
        self.out.push(v);
        self
    }
    fn face(&mut self, idx: &[i32]) -> &mut Bin {
        self.u8(idx.len() as u8);
        idx.iter().for_each(|&i| _ = self.i32(i));
        self
    }
}

fn binary_square(big: bool) -> Vec<u8> {
    let order = if big { "big" } else { "little" };
    let header = format!(
        "ply\nformat binary_{order}_endian 1.0\ncomment made by hand\nelement vertex 4\n\
         property float x\nproperty float y\nproperty float z\nelement face 2\n\
         property list uchar int vertex_indices\nend_header\n"
    );
    let mut b = Bin::new(&header, big);
    for p in SQUARE {
        p.iter().for_each(|&c| _ = b.f32(c));
    }
    b.face(&[0, 1, 2]).face(&[0, 2, 3]);
    b.out
}

const ASCII_SQUARE: &str = "ply\nformat ascii 1.0\nobj_info x\nelement vertex 4\n\
    property float x\nproperty float y\nproperty float z\n\
    element face 2\nproperty list uchar int vertex_indices\nend_header\n\
    0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";

fn expected_square() -> PlyMesh {
    PlyMesh { positions: SQUARE.to_vec(), triangles: vec![[0, 1, 2], [0, 2, 3]], ..PlyMesh::default() }
}

fn ascii_with_faces(faces: &str, count: usize) -> String {
    format!(
        "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n\
         property float z\nelement face {count}\nproperty list uchar int vertex_indices\n\
         end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 2 0\n{faces}"
    )
}

fn parse_str(s: &str) -> Result<PlyMesh, PlyError> {
    parse_ply(s.as_bytes())
}

#[test]
fn ascii_triangles() {
    assert_eq!(parse_str(ASCII_SQUARE).unwrap(), expected_square());
}

#[test]
fn binary_little_endian() {
    assert_eq!(parse_ply(&binary_square(false)).unwrap(), expected_square());
}

#[test]
fn binary_big_endian_matches() {
    assert_eq!(parse_ply(&binary_square(true)).unwrap(), expected_square());
}

#[test]
fn quad_split_into_two_triangles() {
    let m = parse_str(&ascii_with_faces("4 0 1 2 3\n", 1)).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.skipped_faces, 0);
}

#[test]
fn pentagon_fan() {
    let m = parse_str(&ascii_with_faces("5 0 1 4 2 3\n", 1)).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 4], [0, 4, 2], [0, 2, 3]]);
}

#[test]
fn degenerate_faces_skipped_and_counted() {
    let faces = "1 0\n2 0 1\n3 1 1 2\n0\n3 0 1 2\n4 0 1 1 2\n";
    let m = parse_str(&ascii_with_faces(faces, 6)).unwrap();
    // 4 bad faces + one dropped fan triangle of the quad (0 1 1).
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 1, 2]]);
    assert_eq!(m.skipped_faces, 5);
}

#[test]
fn vertex_index_naming() {
    let s = ASCII_SQUARE.replace("vertex_indices", "vertex_index");
    assert_eq!(parse_str(&s).unwrap(), expected_square());
}

#[test]
fn normals_and_uvs() {
    let s = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
             property float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
             property float u\nproperty float v\nelement face 1\n\
             property list uchar uint vertex_indices\nend_header\n\
             0 0 0 0 0 1 0 0\n1 0 0 0 0 1 1 0\n0 1 0 0 0 1 0 1\n3 0 1 2\n";
    let m = parse_str(s).unwrap();
    assert_eq!(m.normals, Some(vec![[0., 0., 1.]; 3]));
    assert_eq!(m.uvs, Some(vec![[0., 0.], [1., 0.], [0., 1.]]));
    let st = s.replace("float u\n", "float s\n").replace("float v\n", "float t\n");
    assert_eq!(parse_str(&st).unwrap().uvs, m.uvs);
    let tex = s.replace("float u\n", "float texture_u\n");
    let tex = tex.replace("float v\n", "float texture_v\n");
    assert_eq!(parse_str(&tex).unwrap().uvs, m.uvs);
    // Without nx ny nz / u v: None.
    assert_eq!(parse_str(ASCII_SQUARE).unwrap().normals, None);
    assert_eq!(parse_str(ASCII_SQUARE).unwrap().uvs, None);
}

const EXTRA_HEADER: &str = "element edge 2\nproperty int a\nproperty int b\n\
    element vertex 4\nproperty double x\nproperty uchar red\nproperty double y\n\
    property uchar green\nproperty double z\nproperty uchar blue\n\
    property list uchar int tags\n\
    element face 2\nproperty int flags\nproperty list uchar int vertex_indices\n\
    property list int float extra\nelement edge2 2\nproperty int a\nproperty int b\n\
    element empty 3000000000\nend_header\n";

#[test]
fn extra_properties_and_elements_skipped_ascii() {
    let s = format!(
        "ply\nformat ascii 1.0\n{EXTRA_HEADER}1 2\n3 4\n\
         0 9 0 9 0 9 0\n1 9 0 9 0 9 2 7 7\n1 9 1 9 0 9 1 7\n0 9 1 9 0 9 0\n\
         5 3 0 1 2 1 0.5\n6 3 0 2 3 0\n1 2\n3 4\n"
    );
    assert_eq!(parse_str(&s).unwrap(), expected_square());
}

fn binary_extra(big: bool) -> Vec<u8> {
    let order = if big { "big" } else { "little" };
    let header = format!("ply\nformat binary_{order}_endian 1.0\n{EXTRA_HEADER}");
    let mut b = Bin::new(&header, big);
    b.i32(1).i32(2).i32(3).i32(4);
    for (k, p) in SQUARE.iter().enumerate() {
        p.iter().for_each(|&c| _ = b.f64(f64::from(c)).u8(200));
        b.u8(k as u8);
        (0..k).for_each(|_| _ = b.i32(7));
    }
    b.i32(5).face(&[0, 1, 2]).i32(2).f32(0.5).f32(1.5);
    b.i32(6).face(&[0, 2, 3]).i32(0);
    b.i32(1).i32(2).i32(3).i32(4);
    b.out
}

#[test]
fn extra_properties_and_elements_skipped_binary() {
    for big in [false, true] {
        let m = parse_ply(&binary_extra(big)).unwrap();
        assert_eq!(m, expected_square(), "big={big}");
    }
}

#[test]
fn crlf_header_and_body() {
    let s = ASCII_SQUARE.replace('\n', "\r\n");
    assert_eq!(parse_str(&s).unwrap(), expected_square());
    let bin = binary_square(false);
    let split = bin.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let mut crlf = String::from_utf8(bin[..split].to_vec()).unwrap().replace('\n', "\r\n").into_bytes();
    crlf.extend_from_slice(&bin[split..]);
    assert_eq!(parse_ply(&crlf).unwrap(), expected_square());
}

#[test]
fn error_not_ply() {
    assert!(matches!(parse_str("plyx\n"), Err(PlyError::NotPly)));
    assert!(matches!(parse_ply(b"\x89PNG"), Err(PlyError::NotPly)));
    assert!(matches!(parse_ply(b""), Err(PlyError::NotPly)));
}

#[test]
fn error_missing_end_header() {
    let s = ASCII_SQUARE.replace("end_header", "end_head");
    assert!(matches!(parse_str(&s), Err(PlyError::MissingEndHeader)));
    assert!(matches!(parse_str("ply\n"), Err(PlyError::MissingEndHeader)));
}

#[test]
fn error_unknown_format_and_type() {
    let s = ASCII_SQUARE.replace("ascii 1.0", "binary_middle_endian 1.0");
    let e = parse_str(&s).unwrap_err();
    assert!(matches!(e, PlyError::UnsupportedFormat { line: 2, .. }), "{e}");
    assert!(e.to_string().contains("binary_middle_endian"), "{e}");
    let s = ASCII_SQUARE.replace("float y", "float16 y");
    let e = parse_str(&s).unwrap_err();
    assert!(matches!(e, PlyError::UnknownType { line: 6, .. }), "{e}");
    let s = ASCII_SQUARE.replace("format ascii 1.0\n", "");
    assert!(matches!(parse_str(&s), Err(PlyError::MissingFormat)));
}

#[test]
fn error_missing_required_properties() {
    let s = ASCII_SQUARE.replace("float z", "float w");
    assert!(matches!(parse_str(&s), Err(PlyError::MissingVertexProperty("z"))));
    let s = ASCII_SQUARE.replace("vertex_indices", "indices");
    assert!(matches!(parse_str(&s), Err(PlyError::MissingFaceIndices)));
    let s = ASCII_SQUARE.replace("element vertex", "element vert");
    assert!(matches!(parse_str(&s), Err(PlyError::MissingVertexElement)));
}

#[test]
fn error_truncated_binary() {
    let full = binary_square(false);
    // Cut inside the vertices, inside the faces.
    let e = parse_ply(&full[..full.len() - 30]).unwrap_err();
    assert!(matches!(&e, PlyError::Truncated { element, index: 3, .. } if element == "vertex"));
    let e = parse_ply(&full[..full.len() - 2]).unwrap_err();
    assert!(matches!(&e, PlyError::Truncated { element, index: 1, .. } if element == "face"), "{e}");
    assert!(e.to_string().contains("face 1"), "{e}");
}

#[test]
fn error_truncated_ascii() {
    let s = ASCII_SQUARE.trim_end_matches("3 0 2 3\n");
    let e = parse_str(s).unwrap_err();
    assert!(matches!(&e, PlyError::Truncated { element, index: 1, .. } if element == "face"));
    let e = parse_str(&ASCII_SQUARE[..ASCII_SQUARE.len() - 25]).unwrap_err();
    assert!(matches!(&e, PlyError::Truncated { element, .. } if element == "vertex"));
}

#[test]
fn error_face_index_out_of_range() {
    let e = parse_str(&ascii_with_faces("3 0 1 2\n3 0 5 2\n", 2)).unwrap_err();
    assert!(matches!(e, PlyError::IndexOutOfRange { face: 1, index: 5, vertex_count: 5, .. }), "{e}");
    let e = parse_str(&ascii_with_faces("3 0 -1 2\n", 1)).unwrap_err();
    assert!(matches!(e, PlyError::IndexOutOfRange { index: -1, .. }), "{e}");
    let mut bin = binary_square(true);
    let n = bin.len();
    bin[n - 4..].copy_from_slice(&4i32.to_be_bytes());
    let e = parse_ply(&bin).unwrap_err();
    let at = BodyPos::Byte(n - 4);
    assert!(matches!(e, PlyError::IndexOutOfRange { face: 1, index: 4, at: a, .. } if a == at));
}

#[test]
fn error_huge_counts_fail_fast() {
    let start = std::time::Instant::now();
    let bin = binary_square(false);
    let bin = String::from_utf8_lossy(&bin).replace("vertex 4", "vertex 4000000000");
    let e = parse_ply(bin.as_bytes()).unwrap_err();
    assert!(matches!(e, PlyError::Truncated { .. }), "{e}");
    let mut bin = binary_square(false);
    let at = bin.windows(6).position(|w| w == b"face 2").unwrap();
    bin.splice(at..at + 6, b"face 4000000000".iter().copied());
    assert!(matches!(parse_ply(&bin), Err(PlyError::Truncated { .. })));
    let s = ASCII_SQUARE.replace("vertex 4", "vertex 4000000000");
    assert!(matches!(parse_str(&s), Err(PlyError::Truncated { index: 6, .. })));
    let s = ASCII_SQUARE.replace("face 2", "face 4000000000");
    assert!(matches!(parse_str(&s), Err(PlyError::Truncated { .. })));
    // A list count far beyond the data.
    let s = ascii_with_faces("255 0 1 2\n", 1);
    assert!(matches!(parse_str(&s), Err(PlyError::Truncated { .. })));
    assert!(start.elapsed().as_secs_f64() < 1.0);
}

#[test]
fn error_non_number_in_ascii() {
    let s = ASCII_SQUARE.replace("1 1 0", "1 banana 0");
    let e = parse_str(&s).unwrap_err();
    assert!(matches!(e, PlyError::BadNumber { line: 13, index: 2, .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("banana") && msg.contains("`y`") && msg.contains("line 13"));
    let s = ASCII_SQUARE.replace("3 0 2 3", "3 0 2.5 3");
    let e = parse_str(&s).unwrap_err();
    assert!(matches!(e, PlyError::BadNumber { line: 16, .. }), "{e}");
    let s = ASCII_SQUARE.replace("3 0 2 3", "-3 0 2 3");
    let e = parse_str(&s).unwrap_err();
    assert!(matches!(e, PlyError::BadNumber { .. }), "{e}"); // uchar count
}

#[test]
fn error_messages_are_specific() {
    let cases = [
        (ASCII_SQUARE.replace("element face 2", "element face two"), "line 8"),
        (ASCII_SQUARE.replace("property float y", "property list float int y"), "line 6"),
        (ASCII_SQUARE.replace("obj_info x", "colour red"), "unknown keyword `colour`"),
        (ASCII_SQUARE.replace("3 0 2 3", "3 0 2 7"), "face 1 (0-based) has vertex index 7"),
        (ASCII_SQUARE.replace("float z", "list uchar float z"), "must be a scalar"),
        (ASCII_SQUARE.replace("uchar int vertex", "uchar float vertex"), "integer type"),
        (ASCII_SQUARE.replace("3 0 2 3\n", ""), "line 16 while reading face 1"),
    ];
    for (text, needle) in cases {
        let msg = parse_str(&text).unwrap_err().to_string();
        println!("{msg}");
        assert!(msg.contains(needle), "`{msg}` lacks `{needle}`");
    }
    let bin = binary_square(false);
    let msg = parse_ply(&bin[..bin.len() - 1]).unwrap_err().to_string();
    println!("{msg}");
    assert!(msg.contains(&format!("byte {} while reading face 1", bin.len() - 1)));
}

#[test]
fn error_non_finite_vertices() {
    let nan = ASCII_SQUARE.replace("1 1 0", "1 nan 0");
    let e = parse_str(&nan).unwrap_err();
    assert!(matches!(e, PlyError::NotFinite { vertex: 2, what: "coordinate", .. }), "{e}");
    assert!(e.to_string().contains("line "), "{e}");
    let huge = ASCII_SQUARE.replace("1 1 0", "1 1e39 0");
    assert!(matches!(parse_str(&huge), Err(PlyError::NotFinite { .. })));
    let mut bin = binary_square(false);
    let body = bin.len() - 2 * 13 - 4 * 12;
    bin[body + 4..body + 8].copy_from_slice(&f32::INFINITY.to_le_bytes());
    let e = parse_ply(&bin).unwrap_err();
    assert!(matches!(e, PlyError::NotFinite { vertex: 0, at: BodyPos::Byte(_), .. }), "{e}");
}

#[test]
fn read_ply_io_error() {
    let e = read_ply(Path::new("/nonexistent/definitely/missing.ply")).unwrap_err();
    assert!(matches!(e, PlyError::Io(_)));
}

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

#[test]
fn random_mutations_never_panic() {
    let ascii_extra = format!(
        "ply\nformat ascii 1.0\n{EXTRA_HEADER}1 2\n3 4\n\
         0 9 0 9 0 9 0\n1 9 0 9 0 9 2 7 7\n1 9 1 9 0 9 1 7\n0 9 1 9 0 9 0\n\
         5 3 0 1 2 1 0.5\n6 4 0 2 3 1 0\n1 2\n3 4\n"
    );
    let seeds = [
        binary_square(false),
        binary_square(true),
        binary_extra(false),
        binary_extra(true),
        ASCII_SQUARE.as_bytes().to_vec(),
        ascii_extra.into_bytes(),
    ];
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let mut oks = 0;
    for _ in 0..50_000 {
        let seed = &seeds[rng.below(seeds.len())];
        let mut m = seed.clone();
        for _ in 0..1 + rng.below(4) {
            let i = rng.below(m.len());
            match rng.below(6) {
                0 => m.truncate(i),
                1 => m.insert(i, rng.next() as u8),
                2 if i < m.len() => _ = m.remove(i),
                3 => m.insert(i, b"0123456789 -\n."[rng.below(14)]),
                _ if i < m.len() => m[i] = rng.next() as u8,
                _ => {}
            }
        }
        if let Ok(mesh) = parse_ply(&m) {
            oks += 1;
            let n = mesh.positions.len();
            assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < n));
            assert!(mesh.normals.as_ref().is_none_or(|v| v.len() == n));
            assert!(mesh.uvs.as_ref().is_none_or(|v| v.len() == n));
        }
    }
    assert!(oks > 0);
}

/// `cargo test --release -- --ignored --nocapture timing`
#[test]
#[ignore = "a timing run for release mode, not a correctness check"]
fn timing_1m_vertices_2m_faces() {
    let side = 1000u32;
    let header = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\n\
         property float y\nproperty float z\nelement face {}\n\
         property list uchar int vertex_indices\nend_header\n",
        side * side,
        2 * (side - 1) * (side - 1)
    );
    let mut b = Bin::new(&header, false);
    for y in 0..side {
        for x in 0..side {
            b.f32(x as f32).f32(y as f32).f32(0.5);
        }
    }
    for y in 0..side - 1 {
        for x in 0..side - 1 {
            let i = (y * side + x) as i32;
            let s = side as i32;
            b.face(&[i, i + 1, i + s + 1]).face(&[i, i + s + 1, i + s]);
        }
    }
    let start = std::time::Instant::now();
    let m = parse_ply(&b.out).unwrap();
    let t = start.elapsed();
    println!(
        "parsed {} vertices, {} triangles ({} MB) in {:.1} ms",
        m.positions.len(),
        m.triangles.len(),
        b.out.len() / 1_000_000,
        t.as_secs_f64() * 1e3
    );
}

/// A binary mesh of `nv` vertices (position, normal, uv, and an ignored `float q`) and
/// `faces`, with an `edge` element between them (one list each, skipped).
fn binary_mesh(big: bool, nv: usize, faces: &[Vec<i32>], bad_vertex: Option<usize>) -> Vec<u8> {
    let order = if big { "big" } else { "little" };
    let header = format!(
        "ply\nformat binary_{order}_endian 1.0\nelement vertex {nv}\nproperty float x\n\
         property float y\nproperty float z\nproperty float q\nproperty float nx\n\
         property float ny\nproperty float nz\nproperty float u\nproperty float v\n\
         element edge 3\nproperty list uchar int ends\nelement face {}\n\
         property uchar flags\nproperty list uchar int vertex_indices\nend_header\n",
        faces.len()
    );
    let mut b = Bin::new(&header, big);
    for i in 0..nv {
        let x = if bad_vertex == Some(i) { f32::NAN } else { i as f32 };
        for c in [x, 1.0, 2.0, 9.0, 0.0, 0.0, 1.0, 0.5, i as f32 / 8.0] {
            b.f32(c);
        }
    }
    for _ in 0..3 {
        b.face(&[0, 1]);
    }
    for f in faces {
        b.u8(7).face(f);
    }
    b.out
}

#[test]
fn pieces_read_in_parallel_make_the_same_mesh_and_the_same_first_error() {
    let one_piece = Chunks { from: u64::MAX, records: 1 };
    let pieces = Chunks { from: 1, records: 7 };
    let tri = |i: i32| vec![i % 40, (i + 1) % 40, (i + 2) % 40];
    let mut faces: Vec<Vec<i32>> = (0..100).map(tri).collect();
    faces[13] = vec![5, 5, 6]; // skipped: repeats an index
    let quad = {
        let mut f = faces.clone();
        f[50] = vec![0, 1, 2, 3]; // lists of two lengths: read in one piece
        f
    };
    let bad_index = {
        let mut f = faces.clone();
        f[30] = vec![0, 1, 40];
        f[80] = vec![0, 99, 1];
        f
    };
    for big in [false, true] {
        for (faces, bad_vertex) in [(&faces, None), (&quad, None), (&bad_index, None), (&faces, Some(20))] {
            let data = binary_mesh(big, 40, faces, bad_vertex);
            let (a, b) = (parse_with(&data, one_piece), parse_with(&data, pieces));
            match (&a, &b) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a, b);
                    assert_eq!((a.positions.len(), a.skipped_faces), (40, 1));
                }
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                _ => panic!("{a:?} against {b:?}"),
            }
        }
        let bad = parse_with(&binary_mesh(big, 40, &bad_index, None), pieces).unwrap_err().to_string();
        assert!(bad.contains("face 30 ") && bad.contains("index 40"), "{bad}");
        // Cut short: the lists do not all fit, so the pieces are not tried.
        let data = binary_mesh(big, 40, &faces, None);
        let cut = &data[..data.len() - 5];
        let (a, b) = (parse_with(cut, one_piece).unwrap_err(), parse_with(cut, pieces).unwrap_err());
        assert_eq!(a.to_string(), b.to_string());
    }
}

#[test]
fn pieces_agree_with_one_piece_on_random_bodies() {
    // Headers of every kind the pieces read, bodies of random values: mostly valid, with
    // bad indices, bad vertices, a wrong list length or a cut-short end here and there.
    let mut state = 7u64;
    let mut next = move |n: u32| {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 33) as u32) % n
    };
    let (one_piece, pieces) = (Chunks { from: u64::MAX, records: 1 }, Chunks { from: 1, records: 3 });
    for case in 0..300 {
        let big = case % 2 == 1;
        let (nv, nf) = (1 + next(30) as usize, next(40) as usize);
        let order = if big { "big" } else { "little" };
        let header = format!(
            "ply\nformat binary_{order}_endian 1.0\nelement vertex {nv}\nproperty float x\n\
             property float y\nproperty float z\nproperty double nx\nproperty double ny\n\
             property double nz\nelement face {nf}\nproperty list uchar int vertex_indices\n\
             end_header\n"
        );
        let mut b = Bin::new(&header, big);
        for _ in 0..nv {
            for _ in 0..3 {
                b.f32(if next(200) == 0 { f32::INFINITY } else { next(100) as f32 });
            }
            for _ in 0..3 {
                b.f64(next(3) as f64);
            }
        }
        for _ in 0..nf {
            let n = if next(100) == 0 { 4 } else { 3 };
            let idx: Vec<i32> = (0..n)
                .map(|_| {
                    let past_the_end = u32::from(next(150) == 0);
                    next(nv as u32 + past_the_end) as i32
                })
                .collect();
            b.face(&idx);
        }
        let cut = if next(10) == 0 { next(b.out.len() as u32) as usize } else { b.out.len() };
        let data = &b.out[..cut];
        match (parse_with(data, one_piece), parse_with(data, pieces)) {
            (Ok(a), Ok(b)) => assert_eq!(a, b, "case {case}"),
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "case {case}"),
            (a, b) => panic!("case {case}: {a:?} against {b:?}"),
        }
    }
}
