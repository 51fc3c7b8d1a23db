//! The ray-throughput benchmark behind `glint bench-rays`: the renderer's own mesh BVH and
//! traversal on a dump of rays that Embree traces too (`../shared/bench/README.md`), so the two can
//! be compared ray for ray on one machine.
//!
//! A dump directory holds `mesh.ply` (any PLY [`crate::scene::ply`] reads) and one `<set>.bin` per
//! ray set, little endian: `int32 n`, `int32 occluded` (1 = any-hit query, 0 = closest hit), then
//! `float32 origins[n*3]`, `float32 directions[n*3]`. The sets of [`SET_NAMES`] that exist are
//! traced in that order; a dump without any is an error. Sizes are checked against the header
//! before anything is allocated from it.
//!
//! The mesh is built as the renderer builds a flat mesh ([`Mesh::new`], timed as `bvh_build_s`);
//! every ray goes through [`Mesh::intersect`] (closest hit) or [`Mesh::occluded`] (any hit) with
//! `t` in `(1e-6, inf)`, in 4096-ray chunks spread over a rayon pool of the requested size; the
//! best of `reps` repetitions is kept. With [`Mode::Packet8`] as well, every set is traced a
//! second time in packets of eight consecutive rays through [`Mesh::intersect_packet`] and
//! [`Mesh::occluded_packet`], the way the renderer traces camera and shadow rays (Embree's bench
//! reports the same two modes). [`BenchReport::json_lines`] gives the lines the CLI prints:
//!
//! ```text
//! {"tris": 100000, "threads": 2, "bvh_build_s": 0.0213, "bvh_build_Mtris_per_s": 4.69}
//! {"set": "primary_coherent", "mode": "single", "threads": 2, "rays": 1048576, "s": 0.041234, "Mrays_per_s": 25.43, "hits": 495973}
//! ```
//!
//! `hits` counts rays that hit (closest hit) or are occluded (any hit), for checking against
//! another implementation on the same dump.

use crate::accel::lanes::{Lanes, Ray8};
use crate::geometry::mesh::{Mesh, Shading};
use crate::geometry::packet::{F8, LANES, RayPacket};
use crate::geometry::{Ray, Tolerance};
use crate::scene::ply::{PlyError, read_ply};
use glam::Vec3;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The ray sets of a dump, in the order they are traced and reported.
pub const SET_NAMES: [&str; 5] =
    ["primary_coherent", "primary_shuffled", "random_incoherent", "diffuse_bounce", "shadow_occluded"];

/// Rays per unit of parallel work (as in the Embree side).
pub const CHUNK: usize = 4096;

/// The intersection tolerance every ray is traced with.
pub const EPSILON: f32 = 1e-6;

/// What can go wrong reading a dump or setting up the run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("{}: {cause}", .path.display())]
    Io { path: PathBuf, cause: std::io::Error },
    #[error("{}: {cause}", .path.display())]
    Ply { path: PathBuf, cause: Box<PlyError> },
    /// A ray-set file whose header or size is wrong.
    #[error("{}: {message}", .path.display())]
    BadRaySet { path: PathBuf, message: String },
    #[error("{}: no ray sets found (expected one of {}.bin)", .0.display(), SET_NAMES.join(".bin, "))]
    NoRaySets(PathBuf),
    #[error("cannot start {threads} worker threads: {message}")]
    ThreadPool { threads: usize, message: String },
}

/// One ray set: `origins[i] + t * directions[i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RaySet {
    pub name: String,
    /// Any-hit (shadow) query rather than closest hit.
    pub occluded: bool,
    pub origins: Vec<Vec3>,
    pub directions: Vec<Vec3>,
}

impl RaySet {
    pub fn len(&self) -> usize {
        self.origins.len()
    }

    pub fn is_empty(&self) -> bool {
        self.origins.is_empty()
    }

    /// Parses the bytes of a `<set>.bin` file; `path` only names it in errors.
    pub fn parse(name: &str, bytes: &[u8], path: &Path) -> Result<RaySet, BenchError> {
        let bad = |message: String| BenchError::BadRaySet { path: path.to_path_buf(), message };
        if bytes.len() < 8 {
            return Err(bad(format!("{} bytes, shorter than the 8-byte header", bytes.len())));
        }
        let word = |i: usize| i32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        let (n, occluded) = (word(0), word(4));
        let n = usize::try_from(n).map_err(|_| bad(format!("negative ray count {n}")))?;
        let occluded = match occluded {
            0 => false,
            1 => true,
            f => return Err(bad(format!("occluded flag is {f}; expected 0 (closest hit) or 1 (any hit)"))),
        };
        let expected = n.checked_mul(24).and_then(|b| b.checked_add(8));
        if expected != Some(bytes.len()) {
            return Err(bad(format!(
                "{} bytes, but a header of {n} rays needs 8 + {n} * 24 = {} bytes",
                bytes.len(),
                8u128 + n as u128 * 24
            )));
        }
        let floats = |from: usize| -> Vec<Vec3> {
            bytes[from..from + n * 12]
                .chunks_exact(12)
                .map(|c| {
                    let f = |k: usize| f32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
                    Vec3::new(f(0), f(4), f(8))
                })
                .collect()
        };
        Ok(RaySet { name: name.to_string(), occluded, origins: floats(8), directions: floats(8 + n * 12) })
    }

    /// Reads `path` as a ray set named `name`.
    pub fn read(name: &str, path: &Path) -> Result<RaySet, BenchError> {
        let bytes = std::fs::read(path).map_err(|cause| BenchError::Io { path: path.to_path_buf(), cause })?;
        RaySet::parse(name, &bytes, path)
    }

    /// The file bytes of this set (the inverse of [`RaySet::parse`]).
    pub fn encode(&self) -> Vec<u8> {
        assert_eq!(self.origins.len(), self.directions.len(), "one direction per origin");
        let n = i32::try_from(self.len()).expect("ray count fits the int32 header");
        let mut out = Vec::with_capacity(8 + self.len() * 24);
        out.extend_from_slice(&n.to_le_bytes());
        out.extend_from_slice(&i32::from(self.occluded).to_le_bytes());
        for v in self.origins.iter().chain(&self.directions) {
            for f in v.to_array() {
                out.extend_from_slice(&f.to_le_bytes());
            }
        }
        out
    }
}

/// The result of building the mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildResult {
    /// Triangles in the file.
    pub tris: usize,
    /// Of those, dropped as degenerate (zero area or non-finite).
    pub dropped: usize,
    pub threads: usize,
    pub bvh_build_s: f64,
}

/// How a set's rays are traced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// One ray per query.
    Single,
    /// Packets of eight consecutive rays of the set.
    Packet8,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Single => "single",
            Mode::Packet8 => "packet8",
        }
    }
}

/// The best time of one ray set.
#[derive(Debug, Clone, PartialEq)]
pub struct SetResult {
    pub set: String,
    pub mode: Mode,
    pub occluded: bool,
    pub threads: usize,
    pub rays: usize,
    /// Best wall time over the repetitions, seconds.
    pub s: f64,
    /// Rays that hit something (closest hit) or are occluded (any hit).
    pub hits: u64,
}

impl SetResult {
    pub fn mrays_per_s(&self) -> f64 {
        if self.s > 0.0 { self.rays as f64 / self.s / 1e6 } else { 0.0 }
    }
}

/// Everything one run over a dump measured.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchReport {
    pub build: BuildResult,
    pub sets: Vec<SetResult>,
}

impl BenchReport {
    /// One JSON object per line: the build, then each set (see the module documentation).
    pub fn json_lines(&self) -> Vec<String> {
        let b = &self.build;
        let mtris = if b.bvh_build_s > 0.0 { b.tris as f64 / b.bvh_build_s / 1e6 } else { 0.0 };
        let mut lines = vec![format!(
            "{{\"tris\": {}, \"threads\": {}, \"bvh_build_s\": {:.4}, \"bvh_build_Mtris_per_s\": {:.2}, \"dropped\": {}}}",
            b.tris, b.threads, b.bvh_build_s, mtris, b.dropped
        )];
        lines.extend(self.sets.iter().map(|s| {
            format!(
                "{{\"set\": \"{}\", \"mode\": \"{}\", \"threads\": {}, \"rays\": {}, \"s\": {:.6}, \"Mrays_per_s\": {:.2}, \"hits\": {}}}",
                json_escape(&s.set),
                s.mode.name(),
                s.threads,
                s.rays,
                s.s,
                s.mrays_per_s(),
                s.hits
            )
        }));
        lines
    }
}

fn json_escape(s: &str) -> String {
    s.chars()
        .flat_map(|c| match c {
            '"' | '\\' => vec!['\\', c],
            c if (c as u32) < 0x20 => format!("\\u{:04x}", c as u32).chars().collect(),
            c => vec![c],
        })
        .collect()
}

/// A rayon pool of `threads` workers (0: one per core).
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, BenchError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| BenchError::ThreadPool { threads, message: e.to_string() })
}

/// Builds the renderer's flat mesh (and its BVH) in `pool`; returns it with the build's result.
pub fn build_mesh(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>, pool: &rayon::ThreadPool) -> (Mesh, BuildResult) {
    let tris = triangles.len();
    let start = Instant::now();
    let (mesh, dropped) = pool.install(|| Mesh::new(positions, triangles, Shading::Flat, None));
    let bvh_build_s = start.elapsed().as_secs_f64();
    (mesh, BuildResult { tris, dropped, threads: pool.current_num_threads(), bvh_build_s })
}

/// Traces every ray of `set` once in `pool`, in `mode`; returns the number of hits.
pub fn trace_once(mesh: &Mesh, set: &RaySet, pool: &rayon::ThreadPool, mode: Mode) -> u64 {
    let tol = Tolerance::new(EPSILON);
    let occluded = set.occluded;
    pool.install(|| {
        set.origins
            .par_chunks(CHUNK)
            .zip(set.directions.par_chunks(CHUNK))
            .map(|(os, ds)| match mode {
                Mode::Single => os
                    .iter()
                    .zip(ds)
                    .filter(|&(&o, &d)| {
                        if occluded {
                            mesh.occluded(o, d, f32::INFINITY, tol)
                        } else {
                            mesh.intersect(o, d, f32::INFINITY, tol).is_some()
                        }
                    })
                    .count() as u64,
                Mode::Packet8 => os
                    .chunks(LANES)
                    .zip(ds.chunks(LANES))
                    .map(|(o8, d8)| {
                        let mut rays = [Ray::new(Vec3::ZERO, Vec3::Z); LANES];
                        for (r, (&o, &d)) in rays.iter_mut().zip(o8.iter().zip(d8)) {
                            *r = Ray::new(o, d);
                        }
                        let p = RayPacket::new(&rays[..o8.len()], u32::MAX);
                        u64::from(packet_hits(mesh, &p, occluded, tol).count_ones())
                    })
                    .sum(),
            })
            .sum()
    })
}

/// The lanes of `p` that hit `mesh` (or that it blocks), in the lanes the renderer's packets use
/// on this CPU (as `Scene::intersect_packet` chooses them).
fn packet_hits(mesh: &Mesh, p: &RayPacket, occluded: bool, tol: Tolerance) -> u32 {
    #[inline(always)]
    fn hits<L: Lanes>(mesh: &Mesh, p: &RayPacket, occluded: bool, tol: Tolerance) -> u32 {
        let (r, far) = (Ray8::<L>::of_packet(p), L::splat(f32::INFINITY));
        if occluded {
            mesh.occluded_packet(p, &r, p.active, far, tol)
        } else {
            mesh.intersect_packet(p, &r, p.active, far, tol).mask
        }
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn hits_avx2(mesh: &Mesh, p: &RayPacket, occluded: bool, tol: Tolerance) -> u32 {
        hits::<crate::accel::lanes::Avx8>(mesh, p, occluded, tol)
    }
    #[cfg(target_arch = "x86_64")]
    if crate::accel::bvh::has_avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA.
        return unsafe { hits_avx2(mesh, p, occluded, tol) };
    }
    hits::<F8>(mesh, p, occluded, tol)
}

/// Traces `set` `reps` times (at least once) in `mode` and keeps the best time.
pub fn trace_set(mesh: &Mesh, set: &RaySet, pool: &rayon::ThreadPool, reps: usize, mode: Mode) -> SetResult {
    let mut best = f64::INFINITY;
    let mut hits = 0;
    for _ in 0..reps.max(1) {
        let start = Instant::now();
        hits = trace_once(mesh, set, pool, mode);
        best = best.min(start.elapsed().as_secs_f64());
    }
    SetResult {
        set: set.name.clone(),
        mode,
        occluded: set.occluded,
        threads: pool.current_num_threads(),
        rays: set.len(),
        s: best,
        hits,
    }
}

/// Reads the dump in `dir`, builds the mesh and traces every set with `threads` workers (0: one
/// per core), best of `reps`, in each of `modes` (one after the other per set).
pub fn bench_dump(dir: &Path, threads: usize, reps: usize, modes: &[Mode]) -> Result<BenchReport, BenchError> {
    let ply_path = dir.join("mesh.ply");
    let ply = read_ply(&ply_path).map_err(|cause| BenchError::Ply { path: ply_path, cause: Box::new(cause) })?;
    let mut sets = Vec::new();
    for name in SET_NAMES {
        let path = dir.join(format!("{name}.bin"));
        if path.is_file() {
            sets.push(RaySet::read(name, &path)?);
        }
    }
    if sets.is_empty() {
        return Err(BenchError::NoRaySets(dir.to_path_buf()));
    }
    let pool = thread_pool(threads)?;
    // Start the workers before anything is timed.
    pool.install(|| (0..pool.current_num_threads() * 4).into_par_iter().for_each(|_| ()));
    let positions = ply.positions.iter().map(|&p| Vec3::from_array(p)).collect();
    let (mesh, build) = build_mesh(positions, ply.triangles, &pool);
    let sets = sets.iter().flat_map(|s| modes.iter().map(|&m| trace_set(&mesh, s, &pool, reps, m))).collect();
    Ok(BenchReport { build, sets })
}

/// [`bench_dump`], formatted as the lines `glint bench-rays` prints.
pub fn run_dump(dir: &Path, threads: usize, reps: usize, modes: &[Mode]) -> Result<Vec<String>, BenchError> {
    Ok(bench_dump(dir, threads, reps, modes)?.json_lines())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory under the system temp dir, removed on drop.
    struct TempDir(PathBuf);
    impl TempDir {
        fn new(tag: &str) -> TempDir {
            let p = std::env::temp_dir().join(format!("glint-bench-{tag}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&p);
            std::fs::create_dir_all(&p).unwrap();
            TempDir(p)
        }
    }
    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// A binary little-endian PLY as the dumps write it: float x y z, faces `list uchar int`.
    fn ply_bytes(v: &[Vec3], f: &[[u32; 3]]) -> Vec<u8> {
        let mut out = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
             property float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
            v.len(),
            f.len()
        )
        .into_bytes();
        for p in v {
            for x in p.to_array() {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        for t in f {
            out.push(3);
            for i in t {
                out.extend_from_slice(&(*i as i32).to_le_bytes());
            }
        }
        out
    }

    /// Two triangles making the unit square in z = 0 and a third one, the same square's lower
    /// half (x >= y), at z = -1; one degenerate (collinear) triangle.
    fn write_mesh(dir: &Path) {
        let v = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::Y,
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(1.0, 1.0, -1.0),
            Vec3::new(2.0, 0.0, 0.0),
        ];
        std::fs::write(dir.join("mesh.ply"), ply_bytes(&v, &[[0, 1, 2], [0, 2, 3], [4, 5, 6], [0, 1, 7]])).unwrap();
    }

    fn set(name: &str, occluded: bool, rays: &[(Vec3, Vec3)]) -> RaySet {
        RaySet {
            name: name.to_string(),
            occluded,
            origins: rays.iter().map(|r| r.0).collect(),
            directions: rays.iter().map(|r| r.1).collect(),
        }
    }

    #[test]
    fn a_tiny_dump_gives_known_hit_counts() {
        let dir = TempDir::new("known");
        write_mesh(&dir.0);
        let down = -Vec3::Z;
        // Closest hit: 3 of 5 rays hit (one from below, through the lower triangle first).
        let closest = set(
            "primary_coherent",
            false,
            &[
                (Vec3::new(0.25, 0.5, 1.0), down),
                (Vec3::new(0.75, 0.25, 1.0), down),
                (Vec3::new(0.75, 0.25, -2.0), Vec3::Z),
                (Vec3::new(2.0, 0.5, 1.0), down),
                (Vec3::new(0.5, 0.5, 1.0), Vec3::Z),
            ],
        );
        // Any hit: between the planes, one ray up into the square, one down into the lower
        // triangle, one down where the lower triangle is not, one sideways.
        let shadow = set(
            "shadow_occluded",
            true,
            &[
                (Vec3::new(0.25, 0.75, -0.5), Vec3::Z),
                (Vec3::new(0.75, 0.25, -0.5), down),
                (Vec3::new(0.25, 0.75, -0.5), down),
                (Vec3::new(0.5, 0.5, -0.5), Vec3::X),
            ],
        );
        for s in [&closest, &shadow] {
            std::fs::write(dir.0.join(format!("{}.bin", s.name)), s.encode()).unwrap();
        }
        let report = bench_dump(&dir.0, 2, 2, &[Mode::Single, Mode::Packet8]).unwrap();
        assert_eq!((report.build.tris, report.build.dropped, report.build.threads), (4, 1, 2));
        let got: Vec<(&str, Mode, bool, usize, u64)> =
            report.sets.iter().map(|s| (s.set.as_str(), s.mode, s.occluded, s.rays, s.hits)).collect();
        assert_eq!(
            got,
            [
                ("primary_coherent", Mode::Single, false, 5, 3),
                ("primary_coherent", Mode::Packet8, false, 5, 3),
                ("shadow_occluded", Mode::Single, true, 4, 2),
                ("shadow_occluded", Mode::Packet8, true, 4, 2)
            ]
        );

        let lines = run_dump(&dir.0, 1, 1, &[Mode::Single]).unwrap();
        assert_eq!(lines.len(), 3);
        assert!(lines[0].starts_with("{\"tris\": 4, \"threads\": 1, \"bvh_build_s\": "), "{}", lines[0]);
        assert!(
            lines[1].starts_with(
                "{\"set\": \"primary_coherent\", \"mode\": \"single\", \"threads\": 1, \"rays\": 5, \"s\": "
            )
        );
        assert!(lines[1].ends_with(", \"hits\": 3}"), "{}", lines[1]);
        assert!(lines[2].contains("\"Mrays_per_s\": ") && lines[2].ends_with("\"hits\": 2}"), "{}", lines[2]);
    }

    #[test]
    fn many_rays_spread_over_chunks_count_the_same_as_one_thread() {
        let dir = TempDir::new("chunks");
        write_mesh(&dir.0);
        // 3 * CHUNK + 17 rays on a grid over [-0.5, 1.5]^2 looking down, none on an edge.
        let n = 3 * CHUNK + 17;
        let rows = (n / 101 + 1) as f32;
        let rays: Vec<(Vec3, Vec3)> = (0..n)
            .map(|i| {
                let x = ((i % 101) as f32 + 0.5) / 50.0 - 0.5;
                let y = ((i / 101) as f32 + 0.5) / rows * 2.0 - 0.5;
                (Vec3::new(x, y, 1.0), -Vec3::Z)
            })
            .collect();
        std::fs::write(dir.0.join("random_incoherent.bin"), set("x", false, &rays).encode()).unwrap();
        let expected = rays.iter().filter(|(o, _)| (0.0..=1.0).contains(&o.x) && (0.0..=1.0).contains(&o.y)).count();
        let a = bench_dump(&dir.0, 1, 1, &[Mode::Single]).unwrap();
        let b = bench_dump(&dir.0, 3, 1, &[Mode::Packet8]).unwrap();
        assert_eq!(a.sets[0].rays, n);
        assert_eq!(a.sets[0].hits, b.sets[0].hits);
        assert!(expected > 1000);
        assert_eq!(a.sets[0].hits as usize, expected);
    }

    #[test]
    fn ray_sets_round_trip_and_bad_headers_are_rejected() {
        let p = Path::new("x.bin");
        let s = set("s", true, &[(Vec3::new(1.0, 2.0, 3.0), Vec3::new(-1.0, 0.5, 0.25))]);
        assert_eq!(RaySet::parse("s", &s.encode(), p).unwrap(), s);
        let empty = RaySet::parse("e", &set("e", false, &[]).encode(), p).unwrap();
        assert!(empty.is_empty());

        let header = |n: i32, occ: i32| [n.to_le_bytes(), occ.to_le_bytes()].concat();
        let err = |bytes: &[u8]| RaySet::parse("s", bytes, p).unwrap_err().to_string();
        assert!(err(&[1, 0, 0]).contains("shorter than the 8-byte header"));
        assert!(err(&header(-1, 0)).contains("negative ray count -1"));
        assert!(err(&header(0, 2)).contains("occluded flag is 2"));
        // A header that promises far more rays than the file holds fails without allocating.
        let e = err(&header(i32::MAX, 0));
        assert!(e.starts_with("x.bin: 8 bytes, but a header of 2147483647 rays needs"), "{e}");
        let mut truncated = s.encode();
        truncated.pop();
        assert!(err(&truncated).contains("31 bytes, but a header of 1 rays needs 8 + 1 * 24 = 32 bytes"));
        let mut long = s.encode();
        long.push(0);
        assert!(err(&long).contains("33 bytes"));
    }

    #[test]
    fn missing_or_empty_dumps_say_what_is_wrong() {
        let dir = TempDir::new("empty");
        let e = bench_dump(&dir.0, 1, 1, &[Mode::Single]).unwrap_err();
        assert!(matches!(e, BenchError::Ply { .. }), "{e}");
        assert!(e.to_string().contains("mesh.ply"));
        write_mesh(&dir.0);
        let e = bench_dump(&dir.0, 1, 1, &[Mode::Single]).unwrap_err();
        assert!(matches!(e, BenchError::NoRaySets(_)));
        assert!(e.to_string().contains("primary_coherent.bin"), "{e}");
        std::fs::write(dir.0.join("diffuse_bounce.bin"), [0u8; 5]).unwrap();
        let e = bench_dump(&dir.0, 1, 1, &[Mode::Single]).unwrap_err().to_string();
        assert!(e.contains("diffuse_bounce.bin: 5 bytes"), "{e}");
    }

    #[test]
    fn json_names_are_escaped() {
        assert_eq!(json_escape("a\"b\\c\n"), "a\\\"b\\\\c\\u000a");
    }
}
