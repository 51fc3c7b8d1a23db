//! `build`: turns a [`SceneDesc`] into the immutable, `Sync` [`Scene`] that rendering reads.
//!
//! PLY files are read here (through a [`GeometryCache`], so that frames of an animation that name
//! the same file share one mesh and its BVH), per-mesh BVHs are built in parallel, and the
//! top-level BVH is built over every finite object. Infinite planes are kept beside it.

use super::desc::{GeometryDesc, GeometrySource, SceneDesc, Settings};
use super::ply;
use crate::accel::aabb::Aabb;
use crate::accel::bvh::Bvh;
use crate::camera::Camera;
use crate::error::{Diagnostic, Error, Result};
use crate::geometry::mesh::{Mesh, Shading};
use crate::geometry::object::{Object, ObjectHit, Shape};
use crate::geometry::plane::Plane;
use crate::geometry::transform::Transform;
use crate::geometry::{Ray, Tolerance};
use crate::light::Light;
use crate::material::Material;
use glam::{DMat4, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Meshes read from PLY files, shared between the scenes of one run.
#[derive(Default)]
pub struct GeometryCache {
    meshes: Mutex<HashMap<(PathBuf, bool), Arc<Mesh>>>,
}

impl GeometryCache {
    pub fn new() -> Self {
        Self::default()
    }
}

/// The renderable scene.
pub struct Scene {
    pub settings: Settings,
    pub tolerance: Tolerance,
    pub cameras: Vec<Camera>,
    pub ambient: Vec3,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    /// Finite objects, in top-level BVH slot order.
    pub objects: Vec<Object>,
    pub tlas: Bvh,
    pub planes: Vec<Plane>,
    /// Triangles as placed in the world (instances counted each time).
    pub triangle_count: usize,
}

/// The closest intersection of a ray with the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Index into `objects`, or into `planes` when `plane` is set.
    pub index: u32,
    pub plane: bool,
    pub local: ObjectHit,
}

/// The surface at a hit, in world space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interaction {
    pub p: Vec3,
    /// Unit geometric normal (the surface's front side, not flipped towards the ray).
    pub ng: Vec3,
    /// Unit shading normal (interpolated for smooth meshes), on the same side as `ng`.
    pub ns: Vec3,
    pub material: u32,
}

/// Builds the scene; also returns warnings found while reading meshes.
pub fn build(desc: &SceneDesc, cache: &GeometryCache) -> Result<(Scene, Vec<Diagnostic>)> {
    let built: Vec<Result<(Arc<Mesh>, Option<String>)>> =
        desc.geometries.par_iter().map(|g| geometry(g, cache)).collect();
    let mut meshes = Vec::with_capacity(built.len());
    let mut warnings = Vec::new();
    for (g, r) in desc.geometries.iter().zip(built) {
        let (mesh, warning) = r?;
        if let Some(message) = warning {
            warnings.push(Diagnostic {
                file: desc.file.clone(),
                loc: None,
                path: g.origin.clone(),
                message,
                help: None,
            });
        }
        meshes.push(mesh);
    }
    let transform = |m: &DMat4, origin: &str| -> Result<Option<Transform>> {
        if *m == DMat4::IDENTITY {
            return Ok(None);
        }
        match Transform::from_dmat4(*m) {
            Some(t) => Ok(Some(t)),
            None => Err(Error::Scene(vec![Diagnostic {
                file: desc.file.clone(),
                loc: None,
                path: origin.to_string(),
                message: "the composed transformation is singular".into(),
                help: None,
            }])),
        }
    };
    let mut objects = Vec::with_capacity(desc.meshes.len() + desc.spheres.len());
    for m in &desc.meshes {
        let mesh = meshes[m.geometry].clone();
        let transform = transform(&m.world_from_object, &desc.geometries[m.geometry].origin)?;
        objects.push(Object { shape: Shape::Mesh(mesh), material: m.material, transform });
    }
    let triangle_count: usize = objects.iter().map(Object::triangle_count).sum();
    if objects.len() > 1 && triangle_count <= MERGE_BUDGET {
        objects = vec![merge(&objects)];
    }
    for s in &desc.spheres {
        let transform = transform(&s.world_from_object, "Objects.Sphere")?;
        objects.push(Object {
            shape: Shape::Sphere { center: s.center, radius: s.radius },
            material: s.material,
            transform,
        });
    }
    let boxes: Vec<Aabb> = objects.iter().map(Object::bounds).collect();
    let tlas = Bvh::build(&boxes);
    let mut slots: Vec<Option<Object>> = objects.into_iter().map(Some).collect();
    let objects = tlas.order.iter().map(|&i| slots[i as usize].take().expect("BVH order is a permutation")).collect();
    let scene = Scene {
        settings: desc.settings.clone(),
        tolerance: Tolerance::new(desc.settings.intersection_epsilon),
        cameras: desc.cameras.clone(),
        ambient: desc.ambient,
        lights: desc.lights.clone(),
        materials: desc.materials.clone(),
        objects,
        tlas,
        planes: desc.planes.clone(),
        triangle_count,
    };
    Ok((scene, warnings))
}

/// Up to this many placed triangles, all mesh objects are merged into one world-space mesh with
/// one BVH: overlapping objects and instances then cost no more than their triangles, where a
/// two-level BVH would traverse every overlapping instance. Above it, instances keep sharing
/// their mesh (a thousand instances of one mesh never copy its triangles).
pub const MERGE_BUDGET: usize = 1 << 20;

/// Bakes mesh objects into one world-space mesh with per-triangle materials.
fn merge(objects: &[Object]) -> Object {
    let any_smooth = objects.iter().any(|o| matches!(&o.shape, Shape::Mesh(m) if m.normals.is_some()));
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut tris = Vec::new();
    let mut materials = Vec::new();
    for o in objects {
        let Shape::Mesh(m) = &o.shape else { continue };
        let base = positions.len() as u32;
        match &o.transform {
            None => positions.extend_from_slice(&m.positions),
            Some(x) => positions.extend(m.positions.iter().map(|&p| x.point_to_world(p))),
        }
        if any_smooth {
            match (&m.normals, &o.transform) {
                (None, _) => normals.extend(std::iter::repeat_n(Vec3::ZERO, m.positions.len())),
                (Some(n), None) => normals.extend_from_slice(n),
                (Some(n), Some(x)) => normals.extend(n.iter().map(|&v| x.normal_to_world(v).normalize_or_zero())),
            }
        }
        tris.extend(m.tris.iter().map(|t| t.map(|i| i + base)));
        materials.extend(std::iter::repeat_n(o.material, m.tris.len()));
    }
    let mesh = Mesh::with_materials(positions, tris, materials, any_smooth.then_some(normals));
    Object { shape: Shape::Mesh(Arc::new(mesh)), material: 0, transform: None }
}

/// Builds (or fetches from the cache) one geometry; the string is a warning worth showing.
fn geometry(g: &GeometryDesc, cache: &GeometryCache) -> Result<(Arc<Mesh>, Option<String>)> {
    match &g.source {
        GeometrySource::Inline { positions, triangles } => {
            let (mesh, dropped) = Mesh::new(positions.clone(), triangles.clone(), g.shading, None);
            let warning = (dropped > 0).then(|| format!("{dropped} zero-area triangle(s) skipped"));
            Ok((Arc::new(mesh), warning))
        }
        GeometrySource::Ply(path) => {
            let key = (std::fs::canonicalize(path).unwrap_or_else(|_| path.clone()), g.shading == Shading::Smooth);
            if let Some(m) = cache.meshes.lock().map_err(|_| Error::Render("geometry cache poisoned".into()))?.get(&key)
            {
                return Ok((m.clone(), None));
            }
            let ply = ply::read_ply(path).map_err(|cause| Error::Ply {
                path: path.clone(),
                context: format!("{}.Faces._plyFile", g.origin),
                cause: Box::new(cause),
            })?;
            let positions: Vec<Vec3> = ply.positions.iter().map(|&p| Vec3::from(p)).collect();
            let normals = ply.normals.map(|n| n.into_iter().map(Vec3::from).collect());
            // A PLY file that carries normals is smooth.
            let shading = if normals.is_some() { Shading::Smooth } else { g.shading };
            let (mesh, dropped) = Mesh::new(positions, ply.triangles, shading, normals);
            let mut notes = Vec::new();
            if ply.skipped_faces > 0 {
                notes.push(format!("{} degenerate face(s) skipped", ply.skipped_faces));
            }
            if dropped > 0 {
                notes.push(format!("{dropped} zero-area triangle(s) skipped"));
            }
            let warning = (!notes.is_empty()).then(|| format!("{}: {}", path.display(), notes.join(", ")));
            let mesh = Arc::new(mesh);
            if let Ok(mut c) = cache.meshes.lock() {
                c.insert(key, mesh.clone());
            }
            Ok((mesh, warning))
        }
    }
}

impl Scene {
    /// The closest hit along the ray before `tmax`; `cull` ignores back faces.
    #[inline]
    pub fn intersect(&self, ray: &Ray, tmax: f32, cull: bool) -> Option<Hit> {
        let tol = self.tolerance.culling(cull);
        let mut best: Option<Hit> = None;
        let mut tmax = tmax;
        for (i, p) in self.planes.iter().enumerate() {
            if let Some(t) = p.intersect(ray.o, ray.d, tmax, tol) {
                tmax = t;
                best = Some(Hit { t, index: i as u32, plane: true, local: ObjectHit { t, slot: 0, u: 0.0, v: 0.0 } });
            }
        }
        self.tlas.traverse(ray.o, ray.d, tmax, |first, count, tmax| {
            for slot in first..first + count {
                if let Some(h) = self.objects[slot].intersect(ray, *tmax, tol) {
                    *tmax = h.t;
                    best = Some(Hit { t: h.t, index: slot as u32, plane: false, local: h });
                }
            }
            false
        });
        best
    }

    /// Whether anything blocks the ray before `tmax`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, tmax: f32) -> bool {
        let tol = self.tolerance;
        if self.planes.iter().any(|p| p.intersect(ray.o, ray.d, tmax, tol).is_some()) {
            return true;
        }
        let mut hit = false;
        self.tlas.traverse(ray.o, ray.d, tmax, |first, count, tmax| {
            hit = (first..first + count).any(|slot| self.objects[slot].occluded(ray, *tmax, tol));
            hit
        });
        hit
    }

    /// The surface at a hit.
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> Interaction {
        let p = ray.at(hit.t);
        if hit.plane {
            let pl = &self.planes[hit.index as usize];
            return Interaction { p, ng: pl.normal, ns: pl.normal, material: pl.material };
        }
        let obj = &self.objects[hit.index as usize];
        let (ng, ns) = obj.normals(ray, &hit.local);
        Interaction { p, ng, ns, material: obj.material_at(hit.local.slot) }
    }
}
