//! Criterion benchmarks: BVH build and traversal (closest hit, any hit) on a size ladder of
//! generated meshes, and small full renders. `cargo bench --bench bvh` (a filter narrows it:
//! `cargo bench --bench bvh -- closest_hit/primary`).
//!
//! The meshes are bumpy spheres: an icosahedron whose faces are cut into k*k triangles, pushed
//! onto a sphere of radius 1 displaced by a few sinusoids (closer to a scanned mesh than a perfect
//! shell), 20 * k^2 triangles: 980, 100 820 and 1 048 820. The rays, 4096 per batch, fixed:
//! - `primary`: a 64 x 64 pinhole camera looking at the sphere (coherent, about 60% hit);
//! - `incoherent`: random origins in the bounding box, random directions (closest hit);
//! - `shadow`: from each primary hit (lifted off the surface) towards a point light, any hit.
//!
//! Traversal batches run on one thread (stable numbers on a shared machine); builds and renders
//! use rayon's global pool (all cores), as the renderer does.

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use glint::geometry::Tolerance;
use glint::geometry::mesh::{Mesh, Shading};
use std::hint::black_box;
use std::path::Path;
use std::sync::OnceLock;
use std::time::Duration;

/// The ladder: (label, k) for 20 * k^2 triangles.
const LADDER: [(&str, usize); 3] = [("1k", 7), ("100k", 71), ("1M", 229)];
const BATCH: usize = 4096;

/// A bumpy sphere of 20 * k^2 triangles.
fn bumpy_sphere(k: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let ico = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .map(Vec3::from_array);
    let faces: [[usize; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let bump = |p: Vec3| {
        let u = p.normalize();
        u * (1.0 + 0.08 * (7.0 * u.x).sin() * (5.0 * u.y).sin() * (6.0 * u.z + 1.0).sin())
    };
    let mut positions = Vec::with_capacity(20 * (k + 1) * (k + 2) / 2);
    let mut tris = Vec::with_capacity(20 * k * k);
    for f in faces {
        let [a, b, c] = f.map(|i| ico[i]);
        let base = positions.len() as u32;
        // Lattice point (i, j), i + j <= k, row by row in i.
        let row_start = |i: usize| (i * (k + 1) - i * (i.saturating_sub(1)) / 2) as u32;
        let at = |i: usize, j: usize| base + row_start(i) + j as u32;
        for i in 0..=k {
            for j in 0..=k - i {
                positions.push(bump(a + (b - a) * (i as f32 / k as f32) + (c - a) * (j as f32 / k as f32)));
            }
        }
        for i in 0..k {
            for j in 0..k - i {
                tris.push([at(i, j), at(i + 1, j), at(i, j + 1)]);
                if i + j + 1 < k {
                    tris.push([at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
                }
            }
        }
    }
    debug_assert_eq!(tris.len(), 20 * k * k);
    (positions, tris)
}

struct Lcg(u64);
impl Lcg {
    fn f(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    fn signed(&mut self) -> Vec3 {
        Vec3::new(self.f(), self.f(), self.f()) * 2.0 - Vec3::ONE
    }
}

struct Rig {
    tris: usize,
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    mesh: Mesh,
    primary: Vec<(Vec3, Vec3)>,
    incoherent: Vec<(Vec3, Vec3)>,
    shadow: Vec<(Vec3, Vec3)>,
}

const TOL: f32 = 1e-6;

fn rig(k: usize) -> Rig {
    let (positions, triangles) = bumpy_sphere(k);
    let (mesh, _) = Mesh::new(positions.clone(), triangles.clone(), Shading::Flat, None);
    let tol = Tolerance::new(TOL);
    let eye = Vec3::new(0.3, 0.2, 3.5);
    let side = (BATCH as f32).sqrt() as usize;
    let primary: Vec<(Vec3, Vec3)> = (0..BATCH)
        .map(|i| {
            let (x, y) = ((i % side) as f32 + 0.5, (i / side) as f32 + 0.5);
            let s = |v: f32| (v / side as f32 * 2.0 - 1.0) * 0.4;
            (eye, Vec3::new(s(x), -s(y), -1.0).normalize())
        })
        .collect();
    let mut r = Lcg(12345);
    let incoherent = (0..BATCH).map(|_| (r.signed() * 1.1, r.signed().normalize_or(Vec3::Z))).collect();
    let light = Vec3::new(3.0, 4.0, 2.0);
    let mut shadow: Vec<(Vec3, Vec3)> = primary
        .iter()
        .filter_map(|&(o, d)| {
            let h = mesh.intersect(o, d, f32::INFINITY, tol)?;
            let ng = mesh.normals_at(&h, o, d).0;
            let ng = if ng.dot(d) > 0.0 { -ng } else { ng };
            let p = o + d * h.t + ng * 1e-4;
            Some((p, (light - p).normalize()))
        })
        .collect();
    let hits = shadow.len();
    shadow = shadow.into_iter().cycle().take(BATCH).collect();
    assert!(hits > BATCH / 4, "the camera sees the sphere");
    Rig { tris: triangles.len(), positions, triangles, mesh, primary, incoherent, shadow }
}

/// The rigs, made once for all groups (the 1M one takes a couple of seconds).
fn rigs() -> &'static [(&'static str, Rig)] {
    static RIGS: OnceLock<Vec<(&'static str, Rig)>> = OnceLock::new();
    RIGS.get_or_init(|| LADDER.iter().map(|&(label, k)| (label, rig(k))).collect())
}

fn build(c: &mut Criterion) {
    let mut g = c.benchmark_group("build");
    g.sample_size(10).warm_up_time(Duration::from_millis(500));
    for (label, rig) in rigs() {
        g.throughput(Throughput::Elements(rig.tris as u64));
        g.measurement_time(Duration::from_secs(if rig.tris > 500_000 { 12 } else { 3 }));
        g.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter_batched(
                || (rig.positions.clone(), rig.triangles.clone()),
                |(p, t)| Mesh::new(p, t, Shading::Flat, None),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

fn closest_hit(c: &mut Criterion) {
    let tol = Tolerance::new(TOL);
    let mut g = c.benchmark_group("closest_hit");
    g.sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(BATCH as u64));
    for (label, rig) in rigs() {
        for (set, rays) in [("primary", &rig.primary), ("incoherent", &rig.incoherent)] {
            g.bench_function(BenchmarkId::new(set, label), |b| {
                b.iter(|| rays.iter().filter(|(o, d)| rig.mesh.intersect(*o, *d, f32::INFINITY, tol).is_some()).count())
            });
        }
    }
    g.finish();
}

fn any_hit(c: &mut Criterion) {
    let tol = Tolerance::new(TOL);
    let mut g = c.benchmark_group("any_hit");
    g.sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(BATCH as u64));
    for (label, rig) in rigs() {
        g.bench_function(BenchmarkId::new("shadow", label), |b| {
            b.iter(|| rig.shadow.iter().filter(|(o, d)| rig.mesh.occluded(*o, *d, f32::INFINITY, tol)).count())
        });
    }
    g.finish();
}

/// Load, build and render camera 0 of a scene file, as `glint render` does (less the PNG).
fn render_file(path: &Path) -> glint::render::Film {
    let desc = glint::scene::load::load_file(path).expect("scene loads");
    let (scene, _) = glint::scene::build(&desc, &glint::scene::GeometryCache::new()).expect("scene builds");
    glint::render::render(&scene, 0, &Default::default(), &|_| {}).0
}

fn renders(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut g = c.benchmark_group("render");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(4));
    let scenes = [
        ("showcase", root.join("examples/showcase.json")),
        // The course's bunny (HW1), when the corpus is beside the repository.
        ("bunny", root.join("../shared/scenes/hw1/inputs/bunny.json")),
    ];
    for (name, path) in scenes {
        if path.is_file() {
            g.bench_function(name, |b| b.iter(|| black_box(render_file(&path))));
        }
    }
    g.finish();
}

criterion_group!(benches, build, closest_hit, any_hit, renders);
criterion_main!(benches);
